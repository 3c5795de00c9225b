"""Moved object → converged trajectory, counted in camera frames from the frame that shows it.

The real processes as ``make up`` runs them: hub, store, engine in its default ``solve`` mode,
and perception with its simulated camera at ``--rate-hz`` R; the bundled example (cup and tray,
shared/examples/pick_place.json) is imported and loaded. The client then moves the simulated
cup back and forth between two poses 15 cm and 105° apart, one move at a time, and for each:

- the first camera frame taken after the move was asked for: its capture time is the
  ``source_time`` of perception's per-frame ``ReferencePoses``, and the simulated camera stamps a
  frame just before it reads the world (services/perception/simworld.py);
- the arrival of the first converged trajectory answering a scene taken after the move.

The latency is the time between the two, in milliseconds and in frame periods (1/R). A frame
taken in the millisecond the move request itself takes may not show the move yet; the figure
is then one frame too long, never too short. What it contains: the filter's confirming frame
(a jump is published when the next frame agrees: one period), that frame's detection and pose,
the scene's way through the hub, the engine's solve, the trajectory's way back.
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import zenoh
from scipy.spatial.transform import Rotation

from bench.stack import REPO, Cell, load, services
from shared.contract.codec import decode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import AdaptedTrajectory, ReferenceEntry, ReferencePoses, SceneUpdate
from shared.contract.session import load_config, request, wait_for_token
from shared.contract.topics import Topics
from shared.formats.demonstration import read_demonstration

TOPICS = Topics()
EXAMPLE = REPO / "shared" / "examples" / "pick_place.json"
#: The two cup poses the moves alternate between: position [m], yaw about the vertical [deg].
CUP_POSES = (((0.50, -0.15, 0.045), 15.0), ((0.59, -0.03, 0.045), 120.0))


def _cup(position: tuple[float, float, float], yaw_deg: float) -> np.ndarray:
    """The pose [m, xyzw] at ``position`` turned ``yaw_deg`` about the vertical."""
    q = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
    return np.concatenate((np.asarray(position, dtype=np.float64), q))


class _Watch:
    """Capture times of perception's frames and arrivals of converged trajectories [Unix s]."""

    def __init__(self) -> None:
        self.frames: list[float] = []  # source_time of each ReferencePoses
        self.answers: list[tuple[float, float]] = []  # (arrival, source_time) when converged
        self.cond = threading.Condition()

    def frame(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), ReferencePoses)
        with self.cond:
            self.frames.append(msg.source_time)
            self.cond.notify_all()

    def trajectory(self, sample: zenoh.Sample) -> None:
        arrival = time.time()
        msg = decode(sample.payload.to_bytes(), AdaptedTrajectory)
        if msg.converged:
            with self.cond:
                self.answers.append((arrival, msg.source_time))
                self.cond.notify_all()

    def after(self, t: float, timeout_s: float) -> tuple[float, float] | None:
        """(first frame taken at or after ``t``, first converged answer to a scene taken at or
        after it); None when either is missing after ``timeout_s``."""

        def found() -> tuple[float, float] | None:
            frame = min((s for s in self.frames if s >= t), default=None)
            if frame is None:
                return None
            answer = min((a for a, source in self.answers if source >= t), default=None)
            return None if answer is None else (frame, answer)

        with self.cond:
            self.cond.wait_for(lambda: found() is not None, timeout_s)
            return found()


def _stack(cell: Cell, rate_hz: float) -> None:
    cell.start_store()
    cell.start("engine", "--connect", cell.endpoint, "--mode", "solve")
    cell.start("perception", "--connect", cell.endpoint, "--rate-hz", f"{rate_hz:g}")


def _place(session: zenoh.Session, pose: np.ndarray) -> None:
    move = SceneUpdate((ReferenceEntry("cup", pose, 0.0),), time.time(), 0)
    request(session, TOPICS.sim_world_set(), move, SceneUpdate, 5.0)


def measure(rate_hz: float, moves: int = 12) -> dict[str, Any]:
    """``moves`` moves of the simulated cup with the camera at ``rate_hz``."""
    period_s = 1.0 / rate_hz
    latencies: list[float] = []
    with tempfile.TemporaryDirectory() as tmp, services(Path(tmp)) as cell:
        _stack(cell, rate_hz)
        with zenoh.open(load_config("client", connect=(cell.endpoint,))) as session:
            for name in ("demostore", "engine", "perception", "simworld"):
                wait_for_token(session, TOPICS.alive(name), 60.0)
            load(session, demonstration_to_msg(read_demonstration(EXAMPLE)))
            watch = _Watch()
            subs = [
                session.declare_subscriber(TOPICS.reference_poses(), watch.frame),
                session.declare_subscriber(TOPICS.adapted_trajectory(), watch.trajectory),
            ]
            for k in range(moves + 2):  # the first two settle the scene and warm the caches
                position, yaw = CUP_POSES[(k + 1) % 2]
                asked = time.time()
                _place(session, _cup(position, yaw))
                found = watch.after(asked, 5.0)
                if found is not None and k >= 2:
                    latencies.append(found[1] - found[0])
                time.sleep(10 * period_s)  # the scene at rest before the next move
            for sub in subs:
                sub.undeclare()  # type: ignore[no-untyped-call]
    ms = np.array(latencies) * 1e3
    frames = ms / (period_s * 1e3)
    return {
        "rate_hz": rate_hz,
        "moves": moves,
        "answered": int(ms.size),
        "p50_ms": float(np.median(ms)) if ms.size else float("nan"),
        "max_ms": float(ms.max()) if ms.size else float("nan"),
        "p50_frames": float(np.median(frames)) if ms.size else float("nan"),
        "max_frames": float(frames.max()) if ms.size else float("nan"),
    }


def run(rates_hz: tuple[float, ...] = (15.0, 30.0)) -> list[dict[str, Any]]:
    """One row per camera rate: 15 Hz (``make up``'s) and 30 Hz."""
    return [measure(rate) for rate in rates_hz]
