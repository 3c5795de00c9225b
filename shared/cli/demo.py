"""``pbd demo list | show NAME | import FILE | export NAME | delete NAME``: the demostore.

Files are ``pbd.demonstration/1`` JSON documents (docs/formats.md), the format ``pbd adapt``
reads and writes, so a demonstration can go from a file to the store and back unchanged. Every
action is a call of the client (:class:`shared.client.Demos`).
"""

from __future__ import annotations

import argparse
import time

from shared.client import Cell

from . import hub
from .console import emit
from .registry import Command


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd demo``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    listing = actions.add_parser("list", help="the stored demonstrations")
    show = actions.add_parser("show", help="a summary of one stored demonstration")
    show.add_argument("name", metavar="NAME")
    show.add_argument("--version", type=int, help="a stored version (default: the latest)")
    importing = actions.add_parser("import", help="store a demonstration file as a new version")
    importing.add_argument("file", metavar="FILE", help="a pbd.demonstration/1 .json file")
    importing.add_argument("--name", help="store it under this name (default: the file's)")
    importing.add_argument(
        "--if-changed",
        action="store_true",
        help="store nothing when the latest version holds the same data",
    )
    export = actions.add_parser("export", help="write a stored demonstration as JSON")
    export.add_argument("name", metavar="NAME")
    export.add_argument("--version", type=int, help="a stored version (default: the latest)")
    export.add_argument("-o", "--output", metavar="FILE", help="write to FILE (default: stdout)")
    delete = actions.add_parser("delete", help="delete a stored demonstration (soft)")
    delete.add_argument("name", metavar="NAME")
    delete.add_argument("--version", type=int, help="one version (default: every version)")
    for sub in (listing, show, importing, export, delete):
        hub.add_arguments(sub)


def _list(cell: Cell, args: argparse.Namespace) -> None:
    demos = cell.demos.list()
    if not demos:
        print("no demonstrations stored (pbd demo import FILE)")
    for info in demos:
        stored = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info.created_at))
        print(
            f"{info.name:<24} version {info.latest_version:<4} "
            f"({info.versions} live)  stored {stored}"
        )


def _show(cell: Cell, args: argparse.Namespace) -> None:
    demo = cell.demos.get(args.name, args.version)
    n = demo.times.size
    duration = float(demo.times[-1] - demo.times[0]) if n else 0.0
    gripper = "no" if demo.gripper is None else "yes"
    print(f"{demo.name} version {demo.version}: {n} samples over {duration:.2f} s, ", end="")
    print(f"gripper {gripper}")
    for ref in demo.references:
        x, y, z = (float(v) for v in ref.pose[:3])
        print(f"  reference {ref.id:<12} at ({x:.3f}, {y:.3f}, {z:.3f}) m, radius {ref.radius} m")


def _import(cell: Cell, args: argparse.Namespace) -> None:
    stored = cell.demos.put(args.file, name=args.name, if_changed=args.if_changed)
    if stored.unchanged:
        print(f"{stored.ref.name} unchanged (version {stored.ref.version})")
    else:
        print(f"stored {stored.ref.name} version {stored.ref.version} ({stored.samples} samples)")


def _export(cell: Cell, args: argparse.Namespace) -> None:
    emit(cell.demos.export(args.name, version=args.version), args.output)


def _delete(cell: Cell, args: argparse.Namespace) -> None:
    deleted = cell.demos.delete(args.name, args.version)
    versions = ", ".join(str(v) for v in deleted.versions) or "none"
    print(f"deleted {deleted.name} version(s) {versions}")


_ACTIONS = {
    "list": _list,
    "show": _show,
    "import": _import,
    "export": _export,
    "delete": _delete,
}


def run(args: argparse.Namespace) -> int:
    """Run one demostore action."""
    if args.action == "import":
        from shared.formats import read_demonstration

        read_demonstration(args.file)  # a bad file is reported before connecting
    with hub.connected(args) as cell:
        _ACTIONS[args.action](cell, args)
    return 0


COMMAND = Command(
    name="demo",
    configure=configure,
    run=run,
)
