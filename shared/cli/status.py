"""``pbd status``: which services are alive (liveliness tokens), and what the engine is doing:
its state, and the references its trajectory rests on, with any lost or stale one and its age."""

from __future__ import annotations

import argparse
import time

from shared.contract.messages import EngineStatus, SceneUpdate
from shared.contract.session import ServiceError, request

from . import hub
from .references import other_lost_lines, state_lines
from .registry import Command
from .watch import status_line


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd status``."""
    hub.add_arguments(parser)
    parser.set_defaults(timeout=2.0)


def run(args: argparse.Namespace) -> int:
    """List the live services; exit status 1 when the engine is not among them."""
    with hub.connected(args) as (session, topics):
        prefix = topics.alive("x")[: -len("x")]
        names = sorted(
            str(reply.ok.key_expr).removeprefix(prefix)
            for reply in session.liveliness().get(topics.alive_any(), timeout=args.timeout)
            if reply.ok is not None
        )
        for name in names:
            print(f"{name:<12} alive")
        # The launcher's token while it restarts a service that died (make logs says why).
        restart_prefix = topics.restarting("x")[: -len("x")]
        for reply in session.liveliness().get(topics.restarting_any(), timeout=args.timeout):
            if reply.ok is not None:
                name = str(reply.ok.key_expr).removeprefix(restart_prefix)
                print(f"{name:<12} restarting (it died; make logs says why)")
        if "engine" not in names:
            return 1
        try:
            status = request(session, topics.engine_status(), None, EngineStatus, args.timeout)
        except ServiceError as exc:
            print(f"engine: {exc}")
            return 1
        print(status_line(status))
        try:  # for the lost objects nothing rests on (the scene lists every lost one)
            scene = request(session, topics.engine_scene(), None, SceneUpdate, args.timeout)
        except ServiceError:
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
