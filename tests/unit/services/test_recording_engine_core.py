"""The engine's recording without Zenoh: the core driven as the service drives it.

Solve mode records one row per solve, a broken recording never stops the engine, and recording
can be off. What recording costs the loop is measured by ``make bench`` (section ``recording``).
"""

from __future__ import annotations

import itertools
import logging
import time
from pathlib import Path

import numpy as np
import pytest
from recording_readback import rows, strip_points

from services.engine.core import EngineCore, Mode
from services.engine.recording import EngineRecording
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg, scene_to_msg
from shared.contract.messages import DemonstrationMsg
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.model import Scene
from shared.recording import new_run_id, paths

F32_TOL = 1e-6  # [m]
STEP_BUDGET = 20_000  # RK4 steps allowed per scene before a test gives up


def _example(n: int = 150) -> tuple[DemonstrationMsg, list[bytes]]:
    """The example demonstration and two scene payloads: target moved 15 cm, then 10 cm back."""
    demo = pick_and_place(n)
    first = moved_target_scene(demo, shift=0.15)
    second = moved_target_scene(demo, shift=0.05, yaw_deg=45.0)
    scenes: list[Scene] = [first, second]
    return demonstration_to_msg(demo), [
        encode(scene_to_msg(s, time.time(), seq)) for seq, s in enumerate(scenes, start=1)
    ]


def _serve(core: EngineCore, rec: EngineRecording, scene: bytes) -> None:
    """Apply ``scene`` and work until the core rests, calling the recording as the service does."""
    assert core.handle_scene(scene).applied
    rec.scene_applied(core.scene, core.simulation)
    on_step = rec.stepped if rec.enabled and rec.per_step else None
    for _ in range(STEP_BUDGET):
        if not core.needs_work:
            return
        core.advance(0.02, on_step)
        sim = core.simulation
        assert sim is not None
        rec.advanced(sim, core.converged, core.exhausted)
    pytest.fail("the core did not come to rest")


def _relax(core: EngineCore, rec: EngineRecording) -> None:
    """Record the relaxation in idle chunks, as the service does in ``solve`` mode."""
    sim = core.simulation
    assert sim is not None
    for _ in range(STEP_BUDGET):
        if not rec.relaxing:
            return
        rec.relax(sim, 0.02)
    pytest.fail("the relaxation was not recorded to its end")


def _start(mode: Mode, root: Path, run_id: str, n: int = 150) -> tuple[EngineCore, EngineRecording]:
    demo, _ = _example(n)
    core = EngineCore(mode=mode)
    rec = EngineRecording.open(run_id, root, None, per_step=mode == "simulate")
    assert rec.enabled
    core.load(demo)
    rec.demonstration_loaded(demo, core.simulation)
    return core, rec


def test_solve_mode_records_the_relaxation_and_ends_each_scene_on_the_solve(
    tmp_path: Path,
) -> None:
    run_id = new_run_id()
    core, rec = _start("solve", tmp_path, run_id, n=60)  # a row per RK4 step of the relaxation
    finals, starts = [], []
    for scene in _example(60)[1]:
        sim = core.simulation
        assert sim is not None
        starts.append(sim.state.p.copy())  # where the relaxation of this scene begins
        _serve(core, rec, scene)
        traj = core.trajectory(time.time())
        assert traj is not None and traj.converged  # published before anything is recorded
        finals.append(traj.poses[:, :3])
        _relax(core, rec)
    rec.close()

    path = tmp_path / run_id / "engine.rrd"
    adapted = rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips")
    iterations = adapted.iterations
    assert all(b is not None and a is not None and b > a for a, b in itertools.pairwise(iterations))
    points = [strip_points(v) for v in adapted.values]
    # Each scene: RK4 rows that leave the previous state and approach the answer, then the answer.
    ends = [i for i, p in enumerate(points) if any(np.allclose(p, f, atol=F32_TOL) for f in finals)]
    assert len(points) > 20 and len(ends) >= 2
    np.testing.assert_allclose(points[-1], finals[-1], atol=F32_TOL)
    first_step = points[0]
    assert np.max(np.linalg.norm(first_step - starts[0], axis=1)) < 0.03  # one step from the start
    assert np.max(np.linalg.norm(first_step - finals[0], axis=1)) > 0.05  # far from the answer
    texts = [str(t) for t in rows(path, paths.ENGINE_EVENTS, "TextLog:text").values]
    assert sum("converged" in t for t in texts) == 2, texts
    assert sum("relaxation recorded" in t for t in texts) == 2, texts


def test_a_failing_recording_is_switched_off_and_the_engine_goes_on(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    core, rec = _start("simulate", tmp_path, new_run_id())
    recorder = rec.recorder
    assert recorder is not None

    def broken(*_args: object, **_kwargs: object) -> None:
        raise OSError("No space left on device")

    recorder.send_columns = broken  # type: ignore[method-assign]
    recorder.log = broken  # type: ignore[method-assign]
    with caplog.at_level(logging.WARNING, logger="services.engine.recording"):
        _serve(core, rec, _example()[1][0])
    assert core.converged, "the adaptation must finish although recording broke"
    assert not rec.enabled
    failures = [r for r in caplog.records if "recording failed" in r.getMessage()]
    assert len(failures) == 1, caplog.text  # once, not once per step
    assert "No space left on device" in failures[0].getMessage()
    rec.close()  # idempotent once off


def test_a_recording_that_cannot_be_opened_leaves_the_engine_running(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    not_a_folder = tmp_path / "recordings"
    not_a_folder.write_text("a file where the recordings folder should be")
    with caplog.at_level(logging.WARNING, logger="services.engine.recording"):
        rec = EngineRecording.open(new_run_id(), not_a_folder, None, per_step=True)
    assert not rec.enabled
    assert "running without recording" in caplog.text
    demo, scenes = _example(50)
    core = EngineCore(mode="simulate")
    core.load(demo)
    rec.demonstration_loaded(demo, core.simulation)  # no-ops, no exception
    _serve(core, rec, scenes[0])
    assert core.converged


@pytest.mark.parametrize("why", ["no run id", "RERUN=off"])
def test_recording_off_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, why: str
) -> None:
    run_id: str | None = None
    if why == "RERUN=off":
        monkeypatch.setenv("RERUN", "off")
        run_id = new_run_id()
    rec = EngineRecording.open(run_id, tmp_path, None, per_step=True)
    assert not rec.enabled
    rec.close()
    assert list(tmp_path.iterdir()) == []
