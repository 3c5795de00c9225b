"""The Experiment 1 metrics (IV-A) against hand-computed values, and the Hermite resampling."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from shared.evaluation.metrics import Metrics, compare, msd, r_squared, resample

Array = NDArray[np.float64]


def line(n: int, start: tuple[float, float, float], end: tuple[float, float, float]) -> Array:
    """``n`` samples at constant speed from ``start`` to ``end`` [m]."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    result: Array = np.asarray(start) + s * (np.asarray(end) - np.asarray(start))
    return result


def helix(n: int) -> Array:
    t = np.linspace(0.0, 3.0 * np.pi, n)
    return np.stack((0.1 * np.cos(t), 0.1 * np.sin(t), 0.02 * t), axis=1)


# --- MSD and R² ------------------------------------------------------------------------------


def test_parallel_lines_one_centimetre_apart() -> None:
    ref = line(50, (0.0, 0.0, 0.0), (0.5, 0.0, 0.0))
    rep = ref + np.array([0.0, 0.01, 0.0])
    assert msd(rep, ref) == pytest.approx(0.01, abs=1e-15)
    assert r_squared(rep, ref) == pytest.approx(1.0, abs=1e-15)


def test_trajectory_against_itself_is_zero_and_one() -> None:
    p = helix(120)
    assert msd(p, p) == 0.0
    assert r_squared(p, p) == pytest.approx(1.0, abs=1e-15)
    result = compare(p, p)
    assert isinstance(result, Metrics)
    assert result.msd == 0.0
    assert result.r2 == pytest.approx(1.0, abs=1e-15)


def test_reversed_line_has_r_squared_minus_one() -> None:
    p = line(30, (0.1, 0.2, 0.3), (0.4, -0.2, 0.5))
    assert r_squared(p[::-1], p) == pytest.approx(-1.0, abs=1e-14)


def test_reversed_curve_has_negative_r_squared() -> None:
    p = helix(80)
    assert r_squared(p[::-1], p) < 0.0


def test_hand_worked_three_point_example() -> None:
    # ref: (0,0,0) (1,0,0) (2,0,0); rep moves the middle point 1 up in y.
    # MSD = (0 + 1 + 0) / 3. Deviations: ref (−1,0,0) (0,0,0) (1,0,0), Σ|·|² = 2;
    # rep mean (1, 1/3, 0): (−1,−1/3,0) (0,2/3,0) (1,−1/3,0), Σ|·|² = 8/3; Σ dot = 2.
    # R² = 2 / sqrt(2 · 8/3) = √3 / 2.
    ref = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    rep = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    result = compare(rep, ref)
    assert result.msd == pytest.approx(1.0 / 3.0, abs=1e-15)
    assert result.r2 == pytest.approx(np.sqrt(3.0) / 2.0, abs=1e-15)


def test_msd_is_a_mean_distance_not_squared() -> None:
    # Offsets of 0 m and 0.02 m: mean distance 0.01 (a mean of squares would be 0.0002).
    ref = np.zeros((2, 3))
    rep = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.02]])
    assert msd(rep, ref) == pytest.approx(0.01, abs=1e-15)


def test_offset_curve_msd_is_the_offset_and_r_squared_one() -> None:
    p = helix(200)
    offset = np.array([0.003, -0.004, 0.0])  # 5 mm
    assert msd(p + offset, p) == pytest.approx(0.005, abs=1e-15)
    assert r_squared(p + offset, p) == pytest.approx(1.0, abs=1e-14)


def test_r_squared_ignores_scale_about_the_mean() -> None:
    p = helix(90)
    scaled = p.mean(axis=0) + 2.5 * (p - p.mean(axis=0))
    assert r_squared(scaled, p) == pytest.approx(1.0, abs=1e-14)


def test_r_squared_of_perpendicular_motions_is_zero() -> None:
    ref = line(11, (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    rep = line(11, (0.0, -1.0, 0.0), (0.0, 1.0, 0.0))
    assert r_squared(rep, ref) == pytest.approx(0.0, abs=1e-15)


def test_metrics_are_symmetric_for_equal_lengths() -> None:
    rng = np.random.default_rng(1)
    a = helix(60) + rng.normal(0.0, 0.01, (60, 3))
    b = helix(60)
    assert msd(a, b) == pytest.approx(msd(b, a), abs=1e-15)
    assert r_squared(a, b) == pytest.approx(r_squared(b, a), abs=1e-15)
    assert -1.0 <= r_squared(a, b) <= 1.0


def test_unequal_lengths_resample_the_shorter() -> None:
    # The same constant-speed line sampled at 20 and 37 points: resampling is exact on a line.
    long = line(37, (0.0, 0.0, 0.0), (0.3, 0.1, -0.2))
    short = line(20, (0.0, 0.0, 0.0), (0.3, 0.1, -0.2))
    for rep, ref in ((short, long), (long, short)):
        result = compare(rep, ref)
        assert result.msd == pytest.approx(0.0, abs=1e-15)
        assert result.r2 == pytest.approx(1.0, abs=1e-14)


def test_poses_are_accepted_and_only_positions_count() -> None:
    p = helix(40)
    rng = np.random.default_rng(2)
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    poses = np.concatenate((p + 0.01, q), axis=1)
    assert compare(poses, p) == compare(p + 0.01, p)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.zeros((5, 2)), "shape"),
        (np.zeros(5), "shape"),
        (np.zeros((1, 3)), "at least 2"),
        (np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]), "NaN"),
    ],
)
def test_bad_input_is_a_clear_value_error(bad: Array, message: str) -> None:
    good = helix(10)
    for call in (msd, r_squared, compare):
        with pytest.raises(ValueError, match=message):
            call(bad, good)
        with pytest.raises(ValueError, match=message):
            call(good, bad)


def test_r_squared_of_a_trajectory_that_does_not_move_is_an_error() -> None:
    still = np.tile([0.5, 0.0, 0.2], (10, 1))
    with pytest.raises(ValueError, match="one position"):
        r_squared(still, helix(10))
    assert msd(still, still) == 0.0  # the distance is still defined


# --- resampling -------------------------------------------------------------------------------


def test_resample_length_and_exact_endpoints() -> None:
    p = helix(57)
    for n_out in (2, 13, 57, 58, 300):
        out = resample(p, n_out)
        assert out.shape == (n_out, 3)
        assert np.array_equal(out[0], p[0])
        assert np.array_equal(out[-1], p[-1])


def test_resample_is_exact_on_a_straight_line_at_constant_speed() -> None:
    p = line(7, (0.2, -0.1, 0.4), (0.6, 0.3, 0.1))
    for n_out in (4, 23, 101):
        expected = line(n_out, (0.2, -0.1, 0.4), (0.6, 0.3, 0.1))
        np.testing.assert_allclose(resample(p, n_out), expected, rtol=0.0, atol=1e-15)


def test_resample_is_exact_on_constant_acceleration() -> None:
    # Finite-difference (second-order) tangents are exact for quadratics, and a cubic Hermite with
    # exact tangents reproduces a quadratic; PCHIP's limited tangents would not.
    def quadratic(n: int) -> Array:
        u = np.linspace(0.0, 1.0, n)[:, None]
        a, b, c = np.array([0.1, 0.2, 0.3]), np.array([0.4, -0.2, 0.1]), np.array([-0.3, 0.5, 0.2])
        result: Array = a + u * b + u**2 * c
        return result

    np.testing.assert_allclose(resample(quadratic(9), 40), quadratic(40), rtol=0.0, atol=1e-15)


def test_resample_passes_through_the_original_samples() -> None:
    p = helix(30)
    out = resample(p, 2 * 30 - 1)  # every other output sample falls on an original one
    np.testing.assert_allclose(out[::2], p, rtol=0.0, atol=1e-14)


def test_resample_commutes_with_rigid_motions() -> None:
    rng = np.random.default_rng(3)
    p = helix(45) + rng.normal(0.0, 0.005, (45, 3))
    angle = 0.7
    R = np.array(
        [[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0.0, 0.0, 1.0]]
    )
    t = np.array([0.3, -0.2, 0.1])
    np.testing.assert_allclose(
        resample(p @ R.T + t, 101), resample(p, 101) @ R.T + t, rtol=0.0, atol=1e-14
    )


def test_resample_of_two_samples_is_linear() -> None:
    p = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    np.testing.assert_allclose(resample(p, 5), line(5, (0, 0, 0), (1, 2, 3)), atol=1e-15)


def test_resample_to_the_same_length_is_a_copy() -> None:
    p = helix(12)
    out = resample(p, 12)
    assert np.array_equal(out, p)
    assert out is not p


@pytest.mark.parametrize("n_out", [1, 0, -3])
def test_resample_rejects_fewer_than_two_outputs(n_out: int) -> None:
    with pytest.raises(ValueError, match="n_out"):
        resample(helix(10), n_out)


def test_resample_rejects_poses_and_short_input() -> None:
    with pytest.raises(ValueError, match="shape"):
        resample(np.zeros((10, 7)), 20)
    with pytest.raises(ValueError, match="at least 2"):
        resample(np.zeros((1, 3)), 20)
