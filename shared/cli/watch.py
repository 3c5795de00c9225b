"""``pbd watch [--once | --until-converged] [--timeout S]``: follow the engine's answers.

Prints one line per adapted trajectory (iteration, energy, residual, converged, latency = arrival
time − the scene's observation time) and one per change of the engine's status. It starts with
the engine's current trajectory (asked on the trajectory's key), so ``--until-converged`` after
``pbd scene move`` ends as soon as the moved scene converged, even if that happened first.
``--timeout S`` ends it S seconds after ``pbd`` started (the process, from a shell).
"""

from __future__ import annotations

import argparse
import queue
import time

from shared.client import EngineStatus, Refused, Trajectory, Unavailable
from shared.client.counters import ENGINE, explain

from . import hub
from .console import error, warn
from .registry import Command

Event = Trajectory | EngineStatus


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


def trajectory_line(traj: Trajectory) -> str:
    """One line about ``traj``; latency is its arrival − the scene's source time [ms]
    ("current" for the engine's current trajectory, asked for, whose latency says nothing)."""
    msg = traj.message
    state = "converged" if msg.converged else "adapting"
    latency = "current" if traj.latency_s is None else f"latency {traj.latency_s * 1000.0:.1f} ms"
    if msg.solve_iterations is not None and msg.iteration == 0:
        # Solve mode's answer: the direct solver's figures, not the RK4 step's (which are 0).
        seconds = msg.solve_seconds or 0.0
        work = (
            f"solved in {msg.solve_iterations} Newton iterations, {seconds * 1000.0:.1f} ms, "
            f"residual {msg.residual:.3g}"
        )
    else:
        work = f"iteration {msg.iteration}, energy {msg.energy:.3g} J, residual {msg.residual:.3g}"
    return f"trajectory {msg.demo_name} scene {msg.scene_seq}: {state}, {work}, {latency}"


def status_lines(msg: EngineStatus) -> list[str]:
    """The engine's status: one line, then one per refusal counter with its meaning."""
    head = (
        f"status {msg.state}: demo {msg.demo_name or '-'}, scene {msg.scene_seq}, "
        f"iteration {msg.iteration}, scenes {msg.scenes_applied}/{msg.scenes_received} applied"
    )
    if not msg.errors:
        return [head + ", nothing refused"]
    return [head + ", refused:"] + [
        f"  {explain(kind, count, ENGINE)}" for kind, count in sorted(msg.errors.items())
    ]


def _status_key(msg: EngineStatus) -> tuple[object, ...]:
    # The heartbeat repeats itself; print only what changed, iteration counts aside.
    return (msg.state, msg.demo_name, msg.scene_seq, tuple(sorted(msg.errors.items())))


def _watch(args: argparse.Namespace, deadline: float | None) -> bool:
    """Print until done; True when the wanted trajectory came (or nothing was wanted)."""
    events: queue.Queue[Event] = queue.Queue()
    seen: list[tuple[object, ...]] = []
    with hub.connected(args) as cell:
        cell.engine.updates(callback=events.put)
        cell.engine.status_updates(callback=events.put)
        try:
            left = 2.0 if deadline is None else max(0.1, min(2.0, deadline - time.monotonic()))
            now = cell.engine.trajectory(extras=False, timeout_s=left)
            print(trajectory_line(now), flush=True)
            if args.once or (args.until_converged and now.converged):
                return True
        except Refused as exc:  # no scene yet: wait for one
            print(f"engine: {exc.message}", flush=True)
        except Unavailable:
            warn("no engine answers yet; waiting for it")
        while deadline is None or time.monotonic() < deadline:
            try:
                event = events.get(timeout=0.05)
            except queue.Empty:
                continue
            if isinstance(event, EngineStatus):
                if not seen or seen[-1] != _status_key(event):
                    seen.append(_status_key(event))
                    print("\n".join(status_lines(event)), flush=True)
                continue
            print(trajectory_line(event), flush=True)
            if args.once or (args.until_converged and event.converged):
                return True
    return not (args.once or args.until_converged)


def run(args: argparse.Namespace) -> int:
    """Print events until done (``--once``/``--until-converged``), timeout or Ctrl-C."""
    # From the start of the command (pbd's main: the process's start), not of this function.
    started = getattr(args, "started", time.monotonic())
    deadline = None if args.timeout is None else started + args.timeout
    if _watch(args, deadline):
        return 0
    what = "trajectory" if args.once else "converged trajectory"
    error(f"no {what} within {args.timeout} s")
    return 1


COMMAND = Command(
    name="watch",
    configure=configure,
    run=run,
)
