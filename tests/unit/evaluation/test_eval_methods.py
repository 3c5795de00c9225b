"""The methods of Experiment 1 (IV-A): playback, exactness of the rigid transfer, the baselines."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from numpy.typing import NDArray

from shared.engine.adapt import METHODS as ENGINE_METHODS
from shared.engine.adapt import Method as EngineMethod
from shared.engine.adapt import adapt
from shared.engine.model import Demonstration, Reference, Scene
from shared.engine.pose import pose_compose, quat_exp
from shared.evaluation.baselines import dmp, identity, laplacian, laplacian_matrix, rigid
from shared.evaluation.methods import (
    METHOD_NAMES,
    MethodOptions,
    build_method,
    per_sample,
)
from shared.evaluation.metrics import compare
from shared.evaluation.protocol import pair_case
from shared.evaluation.synthetic import generate_series
from shared.evaluation.transfer import anchor_reference, apply_transform, rigid_copy

Array = NDArray[np.float64]

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # tool z-axis along −z (xyzw)


def arc_demo(n: int = 40, name: str = "arc", repeat_every: int = 0) -> Demonstration:
    """A bowed reach from (0.4, −0.2, 0.35) to a target at (0.6, 0.15, 0.03), tool down.

    With ``repeat_every`` k > 0, every k-th sample repeats the previous one exactly (a pose stream
    slower than the clock, as in RAIL).
    """
    s = np.linspace(0.0, 1.0, n)[:, None]
    start, goal = np.array([0.4, -0.2, 0.35]), np.array([0.6, 0.15, 0.03])
    bow = 0.05 * np.sin(np.pi * s) * np.array([0.0, 0.0, 1.0])
    p = np.asarray(start + s * (goal - start) + bow, dtype=np.float64)
    if repeat_every:
        for i in range(repeat_every, n, repeat_every):
            p[i] = p[i - 1]
    poses = np.concatenate((p, np.tile(DOWN, (n, 1))), axis=1)
    target = Reference("target", np.array([0.6, 0.15, 0.03, 0.0, 0.0, 0.0, 1.0]), 0.04)
    return Demonstration(name, np.linspace(0.0, 0.01 * (n - 1), n), poses, (target,))


#: A rigid motion: a turn of 40° about (0.2, 0.3, 1) and a shift of (5, −8, 2) cm.
AXIS = np.array([0.2, 0.3, 1.0]) / np.linalg.norm([0.2, 0.3, 1.0])
TRANSFORM = np.concatenate(([0.05, -0.08, 0.02], quat_exp(np.deg2rad(40.0) * AXIS)))


@cache
def two_grasps() -> tuple[Demonstration, ...]:
    return tuple(generate_series("S1", 2, seed=3))


def playback(
    method: str, demo: Demonstration, engine: EngineMethod | None = None
) -> tuple[float, float]:
    out, scene = pair_case(demo, demo)
    chosen = build_method(method, MethodOptions(engine_method=engine))
    m = compare(chosen.reproduce(out, scene), demo.poses)
    return m.msd, m.r2


@pytest.mark.parametrize("method", ["identity", "rigid", "laplacian"])
def test_self_pairs_are_playback(method: str) -> None:
    msd, r2 = playback(method, two_grasps()[0])
    assert msd < 1e-12
    assert r2 == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("engine", ENGINE_METHODS)
def test_self_pairs_are_playback_for_the_engine(engine: EngineMethod) -> None:
    msd, r2 = playback("particles", two_grasps()[0], engine)
    assert msd < 1e-12
    assert r2 == pytest.approx(1.0, abs=1e-12)


def test_particles_playback_keeps_every_sample_of_a_demo_with_repeats() -> None:
    demo = arc_demo(40, repeat_every=3)
    # The engine drops the repeated samples before linking; per_sample puts them back.
    adapted = adapt(demo, Scene.of_demonstration(demo)).demonstration
    assert adapted.n < demo.n
    msd, r2 = playback("particles", demo, "simulate")
    assert msd < 1e-12
    assert r2 == pytest.approx(1.0, abs=1e-12)


def test_per_sample_repeats_the_last_kept_sample() -> None:
    demo = arc_demo(10, repeat_every=4)  # samples 4 and 8 repeat 3 and 7
    kept = np.delete(demo.poses[:, :3], [4, 8], axis=0) + 1.0
    expanded = per_sample(demo, kept, 1e-9)
    assert expanded.shape == (10, 3)
    np.testing.assert_array_equal(expanded[4], expanded[3])
    np.testing.assert_array_equal(expanded[8], expanded[7])
    np.testing.assert_array_equal(expanded[[0, 1, 2, 3, 5, 6, 7, 9]], kept)


def test_dmp_playback_is_close() -> None:
    msd, r2 = playback("dmp", two_grasps()[0])
    assert msd < 0.01  # [m] a DMP approximates; it does not replay
    assert r2 > 0.999


def test_rigid_is_exact_on_a_rigid_copy() -> None:
    out = two_grasps()[1]
    inp = rigid_copy(out, TRANSFORM, "moved")
    demo, scene = pair_case(out, inp)
    reproduced = rigid(demo, scene)
    np.testing.assert_allclose(reproduced, inp.poses[:, :3], atol=1e-12)
    assert compare(reproduced, inp.poses).msd < 1e-12
    # The identity, for contrast, is far off.
    assert compare(identity(demo, scene), inp.poses).msd > 0.05


def test_dmp_starts_at_the_new_start_and_ends_at_the_moved_goal() -> None:
    out = two_grasps()[1]
    inp = rigid_copy(out, TRANSFORM, "moved")
    demo, scene = pair_case(out, inp)
    reproduced = dmp(demo, scene)
    np.testing.assert_allclose(reproduced[0], inp.poses[0, :3], atol=1e-9)
    np.testing.assert_allclose(reproduced[-1], inp.poses[-1, :3], atol=0.01)


def test_laplacian_meets_its_constraints_and_keeps_the_shape() -> None:
    demo = arc_demo(60)
    moved_target = Reference("target", pose_compose(TRANSFORM, demo.references[0].pose), 0.04)
    new_start = demo.poses[0] + np.array([0.03, 0.02, -0.01, 0, 0, 0, 0])
    scene = Scene.of([moved_target], new_start)
    reproduced = laplacian(demo, scene)
    np.testing.assert_allclose(reproduced[0], new_start[:3], atol=1e-5)
    # The end of the reach is within d_max = 0.16 m of the target: moved with it.
    end = apply_transform(TRANSFORM, demo.poses[-1:])[0, :3]
    np.testing.assert_allclose(reproduced[-1], end, atol=1e-5)
    # The shape is kept: the displacement is spread smoothly, its Laplacian is a thousandth of it.
    displacement = reproduced - demo.poses[:, :3]
    bending = np.linalg.norm(laplacian_matrix(60) @ displacement, axis=1)[1:-1]
    assert bending.max() < 0.002 * np.linalg.norm(displacement, axis=1).max()


def test_laplacian_matrix_rows_annihilate_lines() -> None:
    L = laplacian_matrix(6)
    assert L.shape == (6, 6)
    line = np.linspace(0.0, 1.0, 6)[:, None] * np.array([1.0, 2.0, 3.0])
    interior = (L @ line)[1:-1]
    np.testing.assert_allclose(interior, 0.0, atol=1e-15)
    np.testing.assert_allclose(L @ np.ones(6), 0.0)  # translations are free


def test_anchor_is_the_reference_the_demo_ends_at() -> None:
    demo = arc_demo(20)
    far = Reference("obstacle", np.array([0.5, 0.0, 0.2, 0.0, 0.0, 0.0, 1.0]), 0.05)
    both = demo.with_poses(demo.poses, [far, *demo.references])
    assert anchor_reference(both, {r.id: r for r in both.references}) == "target"
    with pytest.raises(ValueError, match="no reference in common"):
        anchor_reference(demo, {"other": far})


def test_registry_builds_every_method_and_refuses_unknown_names() -> None:
    assert [build_method(name).name for name in METHOD_NAMES] == list(METHOD_NAMES)
    with pytest.raises(ValueError, match="unknown method 'spline'"):
        build_method("spline")
