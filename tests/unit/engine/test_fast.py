"""The compiled RK4 step (shared/engine/fast.py) against the numpy reference (III-B, III-D).

The two kernels implement the same formulas in the same order; they may differ only by the last
bit of a transcendental function, so after hundreds of steps their states agree to ~1e-15. The
tests allow 1e-9 [m, and unit-quaternion components], far above rounding and far below anything
a wrong formula, a wrong summation partner or a missed term would give.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from shared.engine import (
    EngineParams,
    InvalidParameters,
    ParticleSimulation,
    Reference,
    Scene,
    adapt,
    fast,
)
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.model import Demonstration
from shared.engine.params import KERNELS

TOLERANCE = 1e-9
#: Step counts at which the states are compared (cumulative): a wrong term shows at the first,
#: state carried wrongly from step to step by the tenth; by the last the particles moved > 1 cm.
CHECKPOINTS = (1, 10, 40)


@pytest.fixture(scope="module")
def demo_1000() -> Demonstration:
    """The benchmark's case: the example task with n = 1,000 samples and three references."""
    return pick_and_place(1000)


@pytest.fixture(scope="module")
def demo_300() -> Demonstration:
    """The example task with n = 300 samples: the law-by-law comparisons (the NumPy reference
    costs ~8 ms a step at n = 1,000; the scene-change test below keeps that size)."""
    return pick_and_place(300)


def _with_obstacle(demo: Demonstration, scene: Scene) -> Scene:
    """``scene`` plus an obstacle (R = 4 cm) 1 cm beside the approach path, which the
    demonstration passes through: the obstacle force acts from the first step."""
    centre = demo.poses[demo.n // 5, :3] + np.array([0.01, 0.0, 0.0])
    obstacle = Reference("obstacle", np.concatenate((centre, [0.0, 0.0, 0.0, 1.0])), 0.04)
    return Scene.of(list(scene.references.values()), scene.robot_start, [obstacle])


def _pair(
    demo: Demonstration, scene: Scene, **changes: object
) -> tuple[ParticleSimulation, ParticleSimulation]:
    """A numpy and a numba simulation of ``scene`` with the same parameters."""
    base = EngineParams().with_(**changes)
    sims = []
    for kernel in ("numpy", "numba"):
        sim = ParticleSimulation(demo, base.with_(kernel=kernel))
        sim.set_scene(scene)
        sims.append(sim)
    return sims[0], sims[1]


def _difference(a: ParticleSimulation, b: ParticleSimulation) -> float:
    """Largest difference of positions [m], quaternion components and velocities."""
    sa, sb = a.state, b.state
    pairs = ((sa.p, sb.p), (sa.q, sb.q), (sa.v, sb.v), (sa.w, sb.w))
    return max(float(np.max(np.abs(x - y))) for x, y in pairs)


def test_numba_is_available_here() -> None:
    # numba is a pinned dependency: on the project's machines the fast kernel must compile, else
    # every other test here would silently compare numpy with itself.
    assert fast.available()
    sim = ParticleSimulation(pick_and_place(20), EngineParams(kernel="numba"))
    assert sim._fast is not None


@pytest.mark.parametrize("obstacle", [False, True], ids=["no-obstacle", "obstacle"])
@pytest.mark.parametrize(
    ("law", "collision_law"),
    [("linear", "shifted"), ("paper", "shifted"), ("linear", "paper")],
)
def test_same_states_as_the_numpy_reference(
    demo_300: Demonstration, law: str, collision_law: str, obstacle: bool
) -> None:
    scene = moved_target_scene(demo_300)
    if obstacle:
        scene = _with_obstacle(demo_300, scene)
    ref, fst = _pair(demo_300, scene, law=law, collision_law=collision_law)
    done = 0
    for steps in CHECKPOINTS:
        for _ in range(steps - done):
            ref.step()
            fst.step()
        done = steps
        diff = _difference(ref, fst)
        assert diff <= TOLERANCE, f"after {steps} steps the kernels differ by {diff:.3g}"
        assert fst.residual == pytest.approx(ref.residual, rel=1e-9, abs=1e-15)
        assert fst.distance_to_equilibrium == pytest.approx(
            ref.distance_to_equilibrium, rel=1e-9, abs=1e-15
        )
    # The comparison means something only if the particles did move, and far.
    moved = np.max(np.linalg.norm(ref.state.p - demo_300.poses[:, :3], axis=1))
    assert moved > 0.01


def test_a_scene_change_mid_flight_reaches_the_fast_kernel(demo_1000: Demonstration) -> None:
    # The kernel keeps contiguous copies of the obstacles; a new scene must replace them, and the
    # first step after it recomputes the accelerations.
    first = moved_target_scene(demo_1000)
    ref, fst = _pair(demo_1000, first)
    for _ in range(10):
        ref.step()
        fst.step()
    # The obstacle lies 1 cm beside the path: a kernel that kept the old scene's obstacles (none)
    # differs from the first step on.
    second = _with_obstacle(demo_1000, moved_target_scene(demo_1000, shift=0.05, yaw_deg=30.0))
    for sim in (ref, fst):
        sim.set_scene(second)
    for _ in range(25):
        ref.step()
        fst.step()
    assert _difference(ref, fst) <= TOLERANCE
    assert fst.converged == ref.converged


def test_adaptation_converges_to_the_same_result() -> None:
    demo = pick_and_place(60)
    scene = _with_obstacle(demo, moved_target_scene(demo))
    results = {k: adapt(demo, scene, EngineParams(kernel=k)) for k in KERNELS}
    ref, fst = results["numpy"], results["numba"]
    assert ref.stats.converged and fst.stats.converged
    # The stop test sees the same forces to rounding, so it fires at the same step (or, at a
    # knife's edge, one later or earlier).
    assert abs(fst.stats.iterations - ref.stats.iterations) <= 1
    diff = np.max(np.abs(fst.demonstration.poses - ref.demonstration.poses))
    assert diff <= 1e-6  # one step of a converged run moves the samples by ~1e-7 at most
    if fst.stats.iterations == ref.stats.iterations:
        assert diff <= TOLERANCE


def test_kernel_parameter_is_validated() -> None:
    assert EngineParams().kernel == "numba"
    assert EngineParams(kernel="numpy").kernel == "numpy"
    with pytest.raises(InvalidParameters, match="kernel must be one of numpy, numba"):
        EngineParams(kernel="cuda")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameters, match="kernel"):
        EngineParams().with_(kernel=1)
    assert ParticleSimulation(pick_and_place(20), EngineParams(kernel="numpy"))._fast is None


def test_an_unusable_numba_falls_back_to_numpy_with_a_warning(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def broken() -> None:
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(fast, "_warm_up", broken)
    with caplog.at_level(logging.WARNING, logger="shared.engine.fast"):
        assert fast.available.__wrapped__() is False
    assert "no LLVM today" in caplog.text and "numpy" in caplog.text

    # The simulation then keeps the numpy step: the same states bit for bit.
    monkeypatch.setattr(fast, "available", lambda: False)
    demo = pick_and_place(40)
    scene = moved_target_scene(demo)
    ref, fallback = _pair(demo, scene)
    assert fallback._fast is None
    for _ in range(5):
        ref.step()
        fallback.step()
    assert _difference(ref, fallback) == 0.0


def test_read_only_and_fortran_ordered_states_need_no_new_compilation() -> None:
    # A rest state handed over from elsewhere (a decoded message is read-only) must be copied,
    # not trigger a compilation of seconds in the online loop; the result is the same.
    demo = pick_and_place(60)
    ref, fst = _pair(demo, moved_target_scene(demo))
    for _ in range(3):
        ref.step()
        fst.step()
    p = np.asfortranarray(ref.state.p)
    q = ref.state.q.copy()
    q.flags.writeable = False
    compiled = fast.compiled_versions()
    assert compiled >= 1
    for sim in (ref, fst):
        sim.set_rest_state(p, q)
        sim.step()
    assert fast.compiled_versions() == compiled
    assert _difference(ref, fst) <= TOLERANCE


def test_a_swapped_bundle_does_not_compile() -> None:
    # The complaint about positional kernels: a swapped argument compiled silently. A
    # bundle is named again inside the kernel by its own constructor, so a swap fails typing.
    from numba.core.errors import TypingError

    assert fast.available()
    demo = pick_and_place(20)
    sim = ParticleSimulation(demo, EngineParams(kernel="numba"))
    sim.set_scene(moved_target_scene(demo))
    kernel = sim._fast
    assert kernel is not None
    s = sim.state
    scene = kernel.scene(sim.slot_poses, sim.obstacles)
    compiled = len(getattr(fast._forces_at, "signatures", ()))
    with pytest.raises((TypeError, TypingError), match="LinkModel"):
        fast._forces_at(scene, kernel._model, (s.p, s.q))
    assert len(getattr(fast._forces_at, "signatures", ())) == compiled  # nothing for the swap


def test_the_written_out_atan_is_numpys_to_two_ulp() -> None:
    # The link loop's rotation logarithm computes atan in arithmetic (a libm call would keep
    # the loop from vectorising): over random angles of a unit quaternion's half-angle range,
    # and at the range reduction's seams, it must be numpy's arctan2 to the last bits.
    rng = np.random.default_rng(5)
    seams = [0.0, np.arctan(0.66), np.arctan(2.41421356237309504880), 0.5 * np.pi]
    angle = np.concatenate((rng.uniform(0.0, 0.5 * np.pi, 20_000), seams, np.nextafter(seams, 1)))
    s, w = np.sin(angle), np.cos(angle)
    got = np.array([fast._atan2_positive(a, b) for a, b in zip(s, w, strict=True)])
    want = np.arctan2(s, w)
    assert np.all(np.abs(got - want) <= 2.0 * np.spacing(np.maximum(want, np.finfo(float).tiny)))


def test_the_rotation_log_is_the_references_on_both_sides_of_the_series() -> None:
    # log(q) / |v| for small and large angles, branch-free (the link loops): the same function
    # as pose.quat_log's, to rounding; at rest (v = 0) 2/w, at a half turn (w = 0)
    # π/|v|.
    from shared.engine.pose import quat_log

    rng = np.random.default_rng(6)
    angle = np.concatenate((rng.uniform(0.0, np.pi, 2_000), 10.0 ** rng.uniform(-12, -1, 2_000)))
    axis = rng.normal(size=(angle.size, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    v, w = axis * np.sin(0.5 * angle)[:, None], np.cos(0.5 * angle)
    want = quat_log(np.concatenate((v, w[:, None]), axis=1))
    s2 = np.sum(v * v, axis=1)
    scale = fast._log_scale
    got = v * np.array([scale(a, b) for a, b in zip(s2, w, strict=True)])[:, None]
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-300)
    assert scale(0.0, 1.0) == 2.0  # at rest: finite, the series' limit
    assert abs(scale(1.0, 0.0) - np.pi) <= 4e-16  # a half turn: angle π over |v| = 1
