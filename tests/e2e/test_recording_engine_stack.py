"""The engine service records a run: the real hub, demostore and engine (simulate mode), a scene
move, Ctrl-C, then ``<recordings>/<run-id>/engine.rrd`` read back with rerun's own reader."""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
from engine_stack import Collector, publish_scene, running_stack, store_and_load
from recording_readback import entity_paths, recording_ids, rows, strip_points
from scenes import example, moved_scene
from service_procs import wait_until

from shared.contract.messages import AdaptedTrajectory
from shared.engine.model import Demonstration
from shared.recording import new_run_id, paths, recording_id

F32_TOL = 1e-6  # [m] float32 keeps ~7 significant digits of coordinates below 1 m
CONVERGE_TIMEOUT_S = 25.0  # [s] the RK4 relaxation of the example on a loaded 2-core machine


def _record_one_scene_move(
    tmp_path: Path, run_id: str, mode: str = "simulate", wait_for: str | None = None
) -> tuple[Demonstration, AdaptedTrajectory]:
    """Load the example, move the cup once, wait for convergence (and for ``wait_for`` in the
    engine's log), Ctrl-C the engine."""
    recordings = tmp_path / "recordings"
    args = ["--mode", mode, "--run-id", run_id, "--recordings", str(recordings)]
    demo = example()
    with running_stack(tmp_path, args) as stack:
        store_and_load(stack.session, demo)
        collector = Collector(stack.session)
        publish_scene(stack.session, moved_scene(demo, "cup", (0.59, -0.03, 0.045), 120.0, 1))
        final = collector.converged(1, CONVERGE_TIMEOUT_S)
        collector.close()
        if wait_for is not None:
            engine = stack.services["engine"]
            wait_until(lambda: wait_for in engine.log_text(), CONVERGE_TIMEOUT_S, wait_for)
        # Ctrl-C: the engine must send its pending rows and close the file on the way out.
        stack.services["engine"].stop(signal.SIGINT, timeout_s=10.0)
        assert stack.services["engine"].proc.returncode == 0, stack.logs()
    return demo, final


def test_a_simulated_adaptation_is_recorded_iteration_by_iteration(tmp_path: Path) -> None:
    run_id = new_run_id()
    demo, final = _record_one_scene_move(tmp_path, run_id)
    path = tmp_path / "recordings" / run_id / "engine.rrd"
    assert path.is_file()
    assert recording_ids(path) == {recording_id(run_id)}

    # One row per RK4 step on the iteration timeline, none missing, none twice: the engine
    # loaded one demonstration (total_steps from 0) and took final.iteration steps.
    adapted = rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips")
    assert adapted.iterations == list(range(1, final.iteration + 1))
    energy = rows(path, paths.ENGINE_ENERGY, "Scalars:scalars")
    assert energy.iterations == adapted.iterations

    # The last row is what the engine published as converged.
    last = strip_points(adapted.values[-1])
    np.testing.assert_allclose(last, final.poses[:, :3], atol=F32_TOL)
    first = strip_points(adapted.values[0])
    assert np.max(np.abs(first - last)) > 0.01, "the cup moved: the trajectory should have too"

    demonstration = rows(path, paths.ENGINE_DEMONSTRATION, "LineStrips3D:strips", static=True)
    assert len(demonstration.values) == 1
    np.testing.assert_allclose(
        strip_points(demonstration.values[0]), demo.poses[:, :3], atol=F32_TOL
    )
    assert paths.reference("cup") in entity_paths(path)

    events = rows(path, paths.ENGINE_EVENTS, "TextLog:text")
    texts = [str(t) for v in events.values for t in (v if isinstance(v, list) else [v])]
    assert any(t.startswith("demonstration 'pick_place'") for t in texts), texts
    assert "scene 1 applied" in texts, texts
    assert f"scene 1 converged after {final.iteration} steps" in texts, texts
    # The events sit on the iteration timeline where they happened.
    assert events.iterations[-1] == final.iteration


def test_a_solved_scene_is_answered_at_once_and_its_relaxation_recorded(tmp_path: Path) -> None:
    run_id = new_run_id()
    _, final = _record_one_scene_move(tmp_path, run_id, "solve", "relaxation recorded")
    path = tmp_path / "recordings" / run_id / "engine.rrd"
    adapted = rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips")
    assert len(adapted.values) > 10  # RK4 rows, not a single jump
    np.testing.assert_allclose(strip_points(adapted.values[-1]), final.poses[:, :3], atol=F32_TOL)
    first = strip_points(adapted.values[0])
    assert np.max(np.abs(first - final.poses[:, :3])) > 0.01
    texts = [str(t) for t in rows(path, paths.ENGINE_EVENTS, "TextLog:text").values]
    assert any("relaxation recorded" in t for t in texts), texts
