"""``pbd status``: which services are alive (liveliness tokens), and what the engine is doing:
its state, what it refused (each counter with its meaning), and the references its trajectory
rests on, with any lost or stale one and its age."""

from __future__ import annotations

import argparse
import time

from shared.client import ClientError

from . import hub
from .references import other_lost_lines, state_lines
from .registry import Command
from .watch import status_lines


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd status``."""
    hub.add_arguments(parser)
    parser.set_defaults(timeout=2.0)


def run(args: argparse.Namespace) -> int:
    """List the live services; exit status 1 when the engine is not among them."""
    with hub.connected(args) as cell:
        names = cell.alive()
        for name in names:
            print(f"{name:<12} alive")
        # The launcher's token while it restarts a service that died (make logs says why).
        for name in cell.restarting():
            print(f"{name:<12} restarting (it died; make logs says why)")
        if "engine" not in names:
            return 1
        try:
            status = cell.engine.status()
        except ClientError as exc:
            print(f"engine: {exc}")
            return 1
        print("\n".join(status_lines(status)))
        try:  # for the lost objects nothing rests on (the scene lists every lost one)
            scene = cell.scene.show()
        except ClientError:
            scene = None  # no scene yet: nothing is lost either
        now = time.time()
        for line in state_lines(status.references, now) + other_lost_lines(
            scene, status.references, now
        ):
            print(line)
    return 0


COMMAND = Command(
    name="status",
    configure=configure,
    run=run,
)
