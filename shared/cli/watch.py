"""``pbd watch [--once | --until-converged] [--timeout S]``: follow the engine's answers.

Prints one line per adapted trajectory (iteration, energy, residual, converged, latency = arrival
time − the scene's observation time) and one per change of the engine's status. It starts with
the engine's current trajectory (asked on the trajectory's key), so ``--until-converged`` after
``pbd scene move`` ends as soon as the moved scene converged, even if that happened first.
"""

from __future__ import annotations

import argparse
import queue
import time
from collections.abc import Callable

import zenoh

from shared.contract.codec import DecodeError, decode
from shared.contract.messages import AdaptedTrajectory, EngineStatus
from shared.contract.session import RemoteError, ServiceUnavailable, request

from . import hub
from .console import error, warn
from .registry import Command

Event = tuple[str, bytes, float]  # (topic kind, payload, arrival Unix time [s])


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd watch``."""
    until = parser.add_mutually_exclusive_group()
    until.add_argument("--once", action="store_true", help="stop after the first trajectory")
    until.add_argument(
        "--until-converged", action="store_true", help="stop at the first converged trajectory"
    )
    hub.add_arguments(parser, timeout=False)
    parser.add_argument(
        "--timeout",
        type=float,
        metavar="S",
        help="give up after S seconds, exit status 1 (default: watch until Ctrl-C)",
    )


def trajectory_line(msg: AdaptedTrajectory, arrived: float | None) -> str:
    """One line about ``msg``; latency is ``arrived`` − the scene's source time [ms] (None: the
    engine's current trajectory, asked for, whose latency says nothing)."""
    state = "converged" if msg.converged else "adapting"
    if arrived is None:
        latency = "current"
    else:
        latency = f"latency {(arrived - msg.source_time) * 1000.0:.1f} ms"
    return (
        f"trajectory {msg.demo_name} scene {msg.scene_seq}: {state}, iteration {msg.iteration}, "
        f"energy {msg.energy:.3g} J, residual {msg.residual:.3g}, {latency}"
    )


def status_line(msg: EngineStatus) -> str:
    """One line about the engine's status."""
    errors = ", ".join(f"{k} {v}" for k, v in sorted(msg.errors.items())) or "none"
    return (
        f"status {msg.state}: demo {msg.demo_name or '-'}, scene {msg.scene_seq}, "
        f"iteration {msg.iteration}, scenes {msg.scenes_applied}/{msg.scenes_received} applied, "
        f"errors: {errors}"
    )


def _status_key(msg: EngineStatus) -> tuple[object, ...]:
    # The heartbeat repeats itself; print only what changed, iteration counts aside.
    return (msg.state, msg.demo_name, msg.scene_seq, tuple(sorted(msg.errors.items())))


def _show(kind: str, payload: bytes, arrived: float, seen: list[tuple[object, ...]]) -> bool:
    """Print an event; True if it is a converged trajectory."""
    if kind == "status":
        status = decode(payload, EngineStatus)
        if not seen or seen[-1] != _status_key(status):
            seen.append(_status_key(status))
            print(status_line(status), flush=True)
        return False
    traj = decode(payload, AdaptedTrajectory)
    print(trajectory_line(traj, arrived), flush=True)
    return traj.converged


def run(args: argparse.Namespace) -> int:
    """Print events until done (``--once``/``--until-converged``), timeout or Ctrl-C."""
    events: queue.Queue[Event] = queue.Queue()
    deadline = None if args.timeout is None else time.monotonic() + args.timeout
    seen: list[tuple[object, ...]] = []
    with hub.connected(args) as (session, topics):

        def listener(kind: str) -> Callable[[zenoh.Sample], None]:
            def on_sample(sample: zenoh.Sample) -> None:
                events.put((kind, sample.payload.to_bytes(), time.time()))

            return on_sample

        session.declare_subscriber(topics.adapted_trajectory(), listener("trajectory"))
        session.declare_subscriber(topics.engine_status(), listener("status"))
        try:
            now = request(session, topics.adapted_trajectory(), None, AdaptedTrajectory, 2.0)
            print(trajectory_line(now, None), flush=True)
            if args.once or (args.until_converged and now.converged):
                return 0
        except RemoteError as exc:  # no scene yet: wait for one
            print(f"engine: {exc.message}", flush=True)
        except ServiceUnavailable:
            warn("no engine answers yet; waiting for it")
        while deadline is None or time.monotonic() < deadline:
            try:
                kind, payload, arrived = events.get(timeout=0.1)
            except queue.Empty:
                continue
            try:
                converged = _show(kind, payload, arrived, seen)
            except DecodeError as exc:
                warn(f"{kind}: {exc}")
                continue
            if kind == "trajectory" and (args.once or (args.until_converged and converged)):
                return 0
    if not (args.once or args.until_converged):
        return 0  # watched for --timeout seconds, as asked
    what = "trajectory" if args.once else "converged trajectory"
    error(f"no {what} within {args.timeout} s")
    return 1


COMMAND = Command(
    name="watch",
    configure=configure,
    run=run,
)
