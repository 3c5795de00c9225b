"""Cost of recording: how much the engine service's Rerun recording slows its loop at n = 1,000.

Two engine cores adapt the same move in simulate mode, one recording every RK4 step as the
service does (:class:`services.engine.recording.EngineRecording`), one not. Their work alternates
in short chunks so that a change in the machine's load hits both alike; the overhead is the
ratio of the time per step. The budget of the issue is 20 %.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from services.engine.core import EngineCore
from services.engine.recording import EngineRecording
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg, scene_to_msg
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.recording import new_run_id


def run(n: int = 1_000, chunks: int = 40, chunk_s: float = 0.02) -> list[dict[str, Any]]:
    """One row: step times with and without recording, and the overhead."""
    demo = pick_and_place(n)
    msg = demonstration_to_msg(demo)
    scene = encode(scene_to_msg(moved_target_scene(demo), time.time(), 1))
    plain, recorded = EngineCore(mode="simulate"), EngineCore(mode="simulate")
    with tempfile.TemporaryDirectory() as tmp:
        rec = EngineRecording.open(new_run_id(), Path(tmp), None, per_step=True)
        for core in (plain, recorded):
            core.load(msg)
            core.handle_scene(scene)
        rec.demonstration_loaded(msg, recorded.simulation)
        rec.scene_applied(recorded.scene, recorded.simulation)
        t_plain = t_rec = 0.0
        steps_plain = steps_rec = 0
        for _ in range(chunks):
            t0 = time.perf_counter()
            steps_plain += plain.advance(chunk_s)
            t1 = time.perf_counter()
            steps_rec += recorded.advance(chunk_s, rec.stepped)
            sim = recorded.simulation
            assert sim is not None
            rec.advanced(sim, recorded.converged, recorded.exhausted)
            t_rec += time.perf_counter() - t1
            t_plain += t1 - t0
        rec.close()
    plain_us = 1e6 * t_plain / max(steps_plain, 1)
    rec_us = 1e6 * t_rec / max(steps_rec, 1)
    return [
        {
            "n": n,
            "steps": steps_rec,
            "step_us": plain_us,
            "step_recorded_us": rec_us,
            "overhead_pct": 100.0 * (rec_us / plain_us - 1.0),
        }
    ]
