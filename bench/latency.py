"""End-to-end latency over Zenoh: scene update published → converged adapted trajectory received.

The real processes run as ``make up`` runs them (hub, demostore, engine in its default ``solve``
mode) on a free loopback port with a temporary store. A client imports the example task with
n = 1,000 samples, loads it, then publishes scene updates at 30 Hz, as a camera would, moving the
target back and forth (15 cm, 90°), and times each one until the converged trajectory answering
it arrives (an update superseded by the next before the engine took it is not answered: latest
wins). A second phase goes on at 30 Hz for a while and samples the engine's resident memory, to
show that updates do not queue and memory stays flat. A third sends updates at 100 Hz, faster
than the engine publishes (at most 30 trajectories a second): latest wins, so most updates are
superseded, and what matters is how fresh the answers stay. Each update's freshness is the time
until a converged trajectory answering it or a newer update arrives.
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import zenoh

from bench.stack import Cell, load, services
from shared.contract.codec import decode, encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.messages import AdaptedTrajectory, ReferenceEntry, SceneUpdate
from shared.contract.session import has_subscribers, load_config, wait_for_token
from shared.contract.topics import Topics
from shared.engine.examples import moved_target_scene, pick_and_place

TOPICS = Topics()


def _stack(cell: Cell) -> None:
    """The hub, the store and the engine in its default ``solve`` mode, with its state file as
    ``make up`` runs it (the engine writes the newest scene to it)."""
    cell.start_store()
    state = str(cell.tmp / "engine.state")
    cell.start("engine", "--connect", cell.endpoint, "--mode", "solve", "--state", state)


class _Answers:
    """Arrival time [s] of the first converged trajectory answering each scene sequence number."""

    def __init__(self) -> None:
        self.arrived: dict[int, float] = {}
        self.in_engine: dict[int, float] = {}  # publish_time − source_time [s]
        self.cond = threading.Condition()

    def __call__(self, sample: zenoh.Sample) -> None:
        now = time.perf_counter()
        msg = decode(sample.payload.to_bytes(), AdaptedTrajectory)
        if msg.converged:
            with self.cond:
                self.arrived.setdefault(msg.scene_seq, now)
                self.in_engine.setdefault(msg.scene_seq, msg.publish_time - msg.source_time)
                self.cond.notify_all()

    def wait(self, seq: int, timeout_s: float) -> float | None:
        with self.cond:
            self.cond.wait_for(lambda: seq in self.arrived, timeout_s)
            return self.arrived.get(seq)


def _scenes(n: int) -> tuple[Any, list[SceneUpdate]]:
    demo = pick_and_place(n)
    out = []
    for k, shift in enumerate((0.15, 0.0)):
        scene = moved_target_scene(demo, shift=shift, yaw_deg=90.0 if shift else 0.0)
        refs = tuple(ReferenceEntry(r.id, r.pose, r.radius) for r in scene.references.values())
        out.append(SceneUpdate(references=refs, source_time=0.0, seq=k, robot_start=demo.poses[0]))
    return demo, out


def _freshness(sent_at: dict[int, float], arrived: dict[int, float]) -> list[float]:
    """For each sent sequence number, seconds until the answer to it or to a newer one arrived
    (latest wins); updates that nothing answered after are left out."""
    first_after = float("inf")  # the earliest arrival among the sequence numbers ≥ k
    out = []
    for k in sorted(sent_at, reverse=True):
        first_after = min(first_after, arrived.get(k, float("inf")))
        if first_after < float("inf"):
            out.append(first_after - sent_at[k])
    return out


def _percentile(values: np.ndarray[Any, Any], q: float) -> float:
    """The ``q``-th percentile of ``values``; NaN when nothing was answered (a failed target,
    not a crashed bench)."""
    return float(np.percentile(values, q)) if values.size else float("nan")


def _paced(
    pub: zenoh.Publisher, scenes: list[SceneUpdate], seq: int, hz: float, count: int
) -> dict[int, float]:
    """Publish ``count`` updates at ``hz``, alternating ``scenes``, numbered from ``seq``; the
    perf_counter time each was sent."""
    sent_at: dict[int, float] = {}
    t_start = time.perf_counter()
    for i in range(count):
        base = scenes[i % 2]
        time.sleep(max(0.0, t_start + i / hz - time.perf_counter()))
        msg = SceneUpdate(base.references, time.time(), seq + i, base.robot_start)
        sent_at[seq + i] = time.perf_counter()
        pub.put(encode(msg))
    return sent_at


def run(
    n: int = 1_000, updates: int = 200, soak_s: float = 60.0, fast_s: float = 5.0
) -> list[dict[str, Any]]:
    """Latency percentiles over ``updates`` updates at 30 Hz, a 30 Hz soak of ``soak_s``
    seconds, then ``fast_s`` seconds of updates at 100 Hz."""
    demo, scenes = _scenes(n)
    with tempfile.TemporaryDirectory() as tmp, services(Path(tmp)) as cell:
        _stack(cell)
        config = load_config("client", connect=(cell.endpoint,))
        with zenoh.open(config) as session:
            for name in ("demostore", "engine"):
                wait_for_token(session, TOPICS.alive(name), 30.0)
            load(session, demonstration_to_msg(demo))
            answers = _Answers()
            sub = session.declare_subscriber(TOPICS.adapted_trajectory(), answers)
            pub = session.declare_publisher(TOPICS.scene_update())
            deadline = time.monotonic() + 10.0
            while not has_subscribers(pub) and time.monotonic() < deadline:
                time.sleep(0.01)
            # Updates at 30 Hz, as a camera sends them; each answer is matched by its sequence.
            sent_at = _paced(pub, scenes, 1, 30.0, updates + 5)
            seq = 1 + len(sent_at)
            answers.wait(seq - 1, 10.0)
            latencies = [
                answers.arrived[k] - sent_at[k]
                for k in sorted(sent_at)[5:]  # the first few warm the caches
                if k in answers.arrived
            ]
            unanswered = updates + 5 - len(latencies) - 5
            engine_side = [
                answers.in_engine[k] for k in sorted(sent_at)[5:] if k in answers.in_engine
            ]
            engine = psutil.Process(cell.procs["engine"].pid)
            rss, sent, t_start = [], 0, time.monotonic()
            while time.monotonic() - t_start < soak_s:
                base = scenes[sent % 2]
                pub.put(encode(SceneUpdate(base.references, time.time(), seq, base.robot_start)))
                seq += 1
                sent += 1
                if sent % 30 == 0:
                    rss.append(engine.memory_info().rss / 2**20)
                time.sleep(max(0.0, t_start + sent / 30.0 - time.monotonic()))
            last = answers.wait(seq - 1, 10.0)
            # Faster than the engine publishes: latest wins; how fresh do the answers stay?
            fast_at = _paced(pub, scenes, seq, 100.0, int(fast_s * 100.0))
            seq += len(fast_at)
            fast_last = answers.wait(seq - 1, 10.0)
            with answers.cond:
                arrived = dict(answers.arrived)
            fresh = np.array(_freshness(fast_at, arrived)) * 1e3
            fast_answers = sum(1 for k in fast_at if k in arrived)
            sub.undeclare()  # type: ignore[no-untyped-call]
            pub.undeclare()  # type: ignore[no-untyped-call]
    lat = np.array(latencies) * 1e3
    return [
        {
            "n": demo.n,
            "updates_30hz": int(lat.size),
            "superseded": unanswered,
            "p50_ms": _percentile(lat, 50),
            "p99_ms": _percentile(lat, 99),
            "max_ms": _percentile(lat, 100),
            "p50_in_engine_ms": _percentile(np.array(engine_side) * 1e3, 50),
            "soak_updates_30hz": sent,
            "soak_last_answered": last is not None,
            "rss_first_mib": rss[0] if rss else float("nan"),
            "rss_last_mib": rss[-1] if rss else float("nan"),
            "updates_100hz": len(fast_at),
            "answered_100hz": fast_answers,
            "answers_per_s_100hz": fast_answers / fast_s,
            "fresh_p50_ms_100hz": _percentile(fresh, 50),
            "fresh_p99_ms_100hz": _percentile(fresh, 99),
            "fresh_max_ms_100hz": _percentile(fresh, 100),
            "last_answered_100hz": fast_last is not None,
        }
    ]
