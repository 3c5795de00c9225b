"""``pbd demo list | show NAME | import FILE | export NAME``: the demostore of a running system.

Files are ``pbd.demonstration/1`` JSON documents (docs/formats.md), the format ``pbd adapt``
reads and writes, so a demonstration can go from a file to the store and back unchanged.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import zenoh

from shared.contract.codec import encode
from shared.contract.convert import demonstration_from_msg, demonstration_to_msg
from shared.contract.demostore_api import DemoCatalog, DemoRef
from shared.contract.messages import DemonstrationMsg
from shared.contract.session import RemoteError, request
from shared.contract.topics import Topics
from shared.formats import dumps_demonstration, read_demonstration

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
    for sub in (listing, show, importing, export):
        hub.add_arguments(sub)


def _get(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> DemonstrationMsg:
    ref = DemoRef(args.name, args.version)
    return request(session, topics.demostore("get"), ref, DemonstrationMsg, args.timeout)


def _list(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> None:
    catalog = request(session, topics.demostore("list"), None, DemoCatalog, args.timeout)
    if not catalog.demos:
        print("no demonstrations stored (pbd demo import FILE)")
    for info in catalog.demos:
        stored = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info.created_at))
        print(
            f"{info.name:<24} version {info.latest_version:<4} "
            f"({info.versions} live)  stored {stored}"
        )


def _show(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> None:
    demo = _get(session, topics, args)
    n = demo.times.size
    duration = float(demo.times[-1] - demo.times[0]) if n else 0.0
    gripper = "no" if demo.gripper is None else "yes"
    print(f"{demo.name} version {demo.version}: {n} samples over {duration:.2f} s, ", end="")
    print(f"gripper {gripper}")
    for ref in demo.references:
        x, y, z = (float(v) for v in ref.pose[:3])
        print(f"  reference {ref.id:<12} at ({x:.3f}, {y:.3f}, {z:.3f}) m, radius {ref.radius} m")


def _same_data(a: DemonstrationMsg, b: DemonstrationMsg) -> bool:
    # The encoding is canonical for equal data (raw float64 bytes, fields in order).
    return encode(dataclasses.replace(a, version=0)) == encode(dataclasses.replace(b, version=0))


def _import(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> None:
    demo = read_demonstration(args.file)
    if args.name is not None:
        demo = dataclasses.replace(demo, name=args.name)
    msg = demonstration_to_msg(demo)
    if args.if_changed:
        try:
            latest = request(session, topics.demostore("get"), DemoRef(msg.name), DemonstrationMsg)
        except RemoteError as exc:
            if exc.code != "not_found":
                raise
        else:
            if _same_data(latest, msg):
                print(f"{msg.name} unchanged (version {latest.version})")
                return
    ref = request(session, topics.demostore("put"), msg, DemoRef, args.timeout)
    print(f"stored {ref.name} version {ref.version} ({msg.times.size} samples)")


def _export(session: zenoh.Session, topics: Topics, args: argparse.Namespace) -> None:
    text = dumps_demonstration(demonstration_from_msg(_get(session, topics, args)))
    emit(text, args.output)


_ACTIONS = {"list": _list, "show": _show, "import": _import, "export": _export}


def run(args: argparse.Namespace) -> int:
    """Run one demostore action."""
    if args.action == "import":
        read_demonstration(args.file)  # a bad file is reported before connecting
    with hub.connected(args) as (session, topics):
        _ACTIONS[args.action](session, topics, args)
    return 0


COMMAND = Command(
    name="demo",
    configure=configure,
    run=run,
)
