"""``pbd trajectory export [-o FILE] [--format json|csv] | plot -o FILE.png``: the live adapted
trajectory without a viewer.

``export`` writes the engine's current trajectory as a ``pbd.demonstration/1`` document (the
scene's objects as its references, the demonstration's extras; docs/formats.md) or as CSV
``t,x,y,z,qx,qy,qz,qw[,gripper]`` (chosen by ``--format``, else by the file's extension).
``plot`` draws the demonstration and the adapted trajectory from above (x, y) and from the side
(x, z) in the robot base frame, with every object of the scene as a circle of its radius
(matplotlib, headless).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shared.client import Cell

from . import hub
from .console import UsageError, emit
from .registry import Command

FORMATS = ("json", "csv")


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd trajectory``."""
    actions = parser.add_subparsers(
        dest="action", metavar="ACTION", required=True, parser_class=type(parser)
    )
    export = actions.add_parser("export", help="write the engine's current trajectory")
    export.add_argument("-o", "--output", metavar="FILE", help="write to FILE (default: stdout)")
    export.add_argument(
        "--format", choices=FORMATS, help="json (pbd.demonstration/1) or csv (default: by FILE)"
    )
    plot = actions.add_parser("plot", help="plot demonstration vs adapted to a PNG")
    plot.add_argument("-o", "--output", metavar="FILE.png", required=True, help="the image")
    for sub in (export, plot):
        hub.add_arguments(sub)


def _format(args: argparse.Namespace) -> str:
    if args.format is not None:
        return str(args.format)
    return "csv" if args.output and Path(args.output).suffix.lower() == ".csv" else "json"


def _export(cell: Cell, args: argparse.Namespace) -> None:
    traj = cell.engine.trajectory()
    if _format(args) == "csv":
        emit(traj.to_csv(), args.output)
        return
    from shared.client.demos import to_json

    emit(to_json(traj.as_demonstration(cell.scene.show().objects)), args.output)


def _plot(cell: Cell, args: argparse.Namespace) -> None:
    if Path(args.output).suffix.lower() != ".png":
        raise UsageError(f"-o: {args.output!r}: a .png file")
    traj = cell.engine.trajectory(extras=False)
    demo = cell.demos.get(traj.demo_name)
    scene = cell.scene.show()
    from .plot import plot_views

    plot_views(demo.poses, traj.poses, scene.objects, args.output, traj.demo_name)
    print(
        f"{args.output}: {traj.demo_name} demonstrated and adapted to scene {traj.scene_seq} "
        f"({'converged' if traj.converged else 'not converged'}), top and side views"
    )


def run(args: argparse.Namespace) -> int:
    """Export or plot the engine's current trajectory."""
    with hub.connected(args) as cell:
        (_export if args.action == "export" else _plot)(cell, args)
    return 0


COMMAND = Command(name="trajectory", configure=configure, run=run)
