"""The engine's recording, read back from the .rrd file: rows per iteration, final poses, links."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from recording_readback import entity_paths, rows, strip_points

from shared.engine import EngineParams, ParticleSimulation, Reference
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.recording import EngineLogger, Recorder, new_run_id, open_recording, paths
from shared.recording.engine import obstacle_segments, reference_segments

# Not a multiple of the batch size: the last rows must still reach the file when it closes.
ITERATIONS = 37
F32_TOL = 1e-6  # [m] float32 keeps ~7 digits of coordinates below 1 m


def _sim(n: int = 150) -> ParticleSimulation:
    sim = ParticleSimulation(pick_and_place(n), EngineParams())
    sim.set_scene(moved_target_scene(sim.demonstration))
    return sim


@pytest.fixture(scope="module")
def engine_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ParticleSimulation]:
    root = tmp_path_factory.mktemp("recordings")
    sim = _sim()
    run = new_run_id()
    with open_recording("engine", run, root) as rec:
        logger = EngineLogger(rec, heavy_every=10, batch=10)
        logger.log_demonstration(sim.demonstration)
        logger.log_event("scene changed", 0, time.time())
        for i in range(ITERATIONS):
            sim.step()
            logger.log_iteration(i, time.time(), sim)
        logger.log_event("converged", ITERATIONS - 1, time.time())
    return root / run / "engine.rrd", sim


def test_one_row_per_iteration(engine_run: tuple[Path, ParticleSimulation]) -> None:
    path, _ = engine_run
    adapted = rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips")
    assert adapted.iterations == list(range(ITERATIONS))
    energy = rows(path, paths.ENGINE_ENERGY, "Scalars:scalars")
    assert energy.iterations == list(range(ITERATIONS))


def test_last_trajectory_is_the_final_state(engine_run: tuple[Path, ParticleSimulation]) -> None:
    path, sim = engine_run
    last = strip_points(rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips").values[-1])
    np.testing.assert_allclose(last, sim.poses()[:, :3], atol=F32_TOL)
    first = strip_points(rows(path, paths.ENGINE_ADAPTED, "LineStrips3D:strips").values[0])
    assert np.max(np.abs(first - last)) > 1e-4, "the particles should have moved"
    energy = rows(path, paths.ENGINE_ENERGY, "Scalars:scalars").values[-1]
    assert energy == pytest.approx([sim.energy], rel=1e-12)


def test_demonstration_is_static(engine_run: tuple[Path, ParticleSimulation]) -> None:
    path, sim = engine_run
    demo = rows(path, paths.ENGINE_DEMONSTRATION, "LineStrips3D:strips", static=True)
    assert len(demo.values) == 1
    np.testing.assert_allclose(
        strip_points(demo.values[0]), sim.demonstration.poses[:, :3], atol=F32_TOL
    )
    # Its label on a point of its own at the first sample, not mid-strip under the adapted's.
    label = rows(path, paths.ENGINE_DEMONSTRATION_LABEL, "Points3D:labels", static=True)
    at = rows(path, paths.ENGINE_DEMONSTRATION_LABEL, "Points3D:positions", static=True)
    assert label.values == [["demonstration"]]
    np.testing.assert_allclose(at.array(0)[0], sim.demonstration.poses[0, :3], atol=F32_TOL)


def test_heavy_parts_every_kth_iteration(engine_run: tuple[Path, ParticleSimulation]) -> None:
    path, _ = engine_run
    for entity, component in (
        (paths.ENGINE_PARTICLES, "Points3D:positions"),
        (paths.ENGINE_FRAMES, "Arrows3D:vectors"),
        (paths.ENGINE_REFERENCE_LINKS, "LineStrips3D:strips"),
    ):
        assert rows(path, entity, component).iterations == [0, 10, 20, 30], entity


def test_references_and_events(engine_run: tuple[Path, ParticleSimulation]) -> None:
    path, sim = engine_run
    found = entity_paths(path)
    for ref in sim.references:
        assert paths.reference(ref.id) in found
        centre = rows(path, paths.reference(ref.id), "Transform3D:translation")
        assert len(centre.values) == 1, "a reference that does not move is logged once"
        np.testing.assert_allclose(centre.array(0), [ref.pose[:3]], atol=F32_TOL)
    events = rows(path, paths.ENGINE_EVENTS, "TextLog:text")
    assert events.values == [["scene changed"], ["converged"]]
    assert events.iterations == [0, ITERATIONS - 1]


def test_reference_segments_end_at_their_reference() -> None:
    sim = _sim()
    sim.step()
    seg = reference_segments(sim)
    centres = np.array([r.pose[:3] for r in sim.references])
    assert seg.shape[0] > 0 and seg.shape[1:] == (2, 3)
    # Every segment starts at a sample and ends at one of the references.
    d_end = np.min(np.linalg.norm(seg[:, 1, None, :] - centres[None], axis=-1), axis=1)
    assert np.max(d_end) < F32_TOL
    d_start = np.min(np.linalg.norm(seg[:, 0, None, :] - sim.state.p[None], axis=-1), axis=1)
    assert np.max(d_start) < F32_TOL


def test_obstacle_segments_follow_the_distance_rule() -> None:
    sim = _sim()
    sample = sim.state.p[75]
    near = Reference(
        "pillar", np.concatenate((sample + np.array([0.0, 0.0, 0.01]), [0, 0, 0, 1.0])), 0.02
    )
    far = Reference("far", np.array([5.0, 5.0, 5.0, 0, 0, 0, 1.0]), 0.02)
    seg = obstacle_segments(sim, [near, far])
    to_pillar = seg[np.linalg.norm(seg[:, 1] - near.pose[:3], axis=1) < F32_TOL]
    # Exactly the samples within 2·radius of the pillar are linked to it, and none to "far".
    expected = np.linalg.norm(sim.state.p - near.pose[:3], axis=1) < 2 * near.radius
    assert to_pillar.shape[0] == int(expected.sum()) > 0
    assert not np.any(np.linalg.norm(seg[:, 1] - far.pose[:3], axis=1) < 1.0)


def test_frame_axes_are_orthonormal() -> None:
    sim = _sim()
    # Computing the arrows needs no recording: a no-op recorder will do.
    logger = EngineLogger(Recorder("engine", "test", None, None), max_frames=20, axis_length=0.05)
    origins, vectors = logger.frame_arrows(sim)
    assert origins.shape == vectors.shape and origins.shape[0] <= 3 * 20
    axes = vectors.reshape(-1, 3, 3) / 0.05
    gram = np.einsum("fij,fkj->fik", axes, axes)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-5)


def test_closing_sends_the_pending_rows(tmp_path: Path) -> None:
    sim = _sim(50)
    run = new_run_id()
    with open_recording("engine", run, tmp_path) as rec:
        logger = EngineLogger(rec, batch=10)
        for i in range(13):  # one full batch and three pending rows, no event to flush them
            sim.step()
            logger.log_iteration(i, time.time(), sim)
    adapted = rows(tmp_path / run / "engine.rrd", paths.ENGINE_ADAPTED, "LineStrips3D:strips")
    assert adapted.iterations == list(range(13))
