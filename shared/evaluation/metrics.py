"""The performance metrics of Experiment 1 (Section IV-A), exactly as printed in the paper.

For a reproduced trajectory ``p^r`` (the adapted output) and the human-demonstrated reference ``p``
(the input), both N positions [m]:

- ``MSD = (1/N) Σ ‖p_i^r − p_i‖`` — called "mean squared difference", but the printed formula is a
  mean *Euclidean distance*, not squared; its unit is metres. Implemented as printed.
- ``R² = Σ (p_i − p̄)·(p_i^r − p̄^r) / sqrt(Σ |p_i − p̄|² · Σ |p_i^r − p̄^r|²)`` — a vector
  correlation coefficient with dot products of 3-vectors (again not squared despite the name):
  1 for identical shapes, negative for a trajectory run backwards, in [−1, 1] by Cauchy–Schwarz.

"Both metrics require that the input vectors being the same length. To guarantee that, we
interpolated the shorter trajectory using a Hermite spline." — :func:`resample` does that; see its
docstring for the spline and parameter chosen, since the paper names neither.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicHermiteSpline

Array = NDArray[np.float64]

# RMS spread [m] below which a trajectory counts as not moving (R² undefined).
_STILL_RMS = 1e-9


@dataclass(frozen=True)
class Metrics:
    """The two metrics of one (reproduction, reference) pair.

    Attributes:
        msd: mean Euclidean distance between corresponding samples [m] (the paper's "MSD").
        r2: vector correlation coefficient, dimensionless, in [−1, 1] (the paper's "R²").
    """

    msd: float
    r2: float


def _positions(values: ArrayLike, what: str, allow_poses: bool) -> Array:
    """``values`` as an (n, 3) float array of positions, or a ValueError saying what is wrong."""
    arr = np.asarray(values, dtype=np.float64)
    widths = (3, 7) if allow_poses else (3,)
    if arr.ndim != 2 or arr.shape[1] not in widths:
        expected = "(n, 3) positions or (n, 7) poses" if allow_poses else "(n, 3) positions"
        raise ValueError(f"{what}: expected {expected} [m], got shape {arr.shape}")
    if arr.shape[0] < 2:
        raise ValueError(f"{what}: needs at least 2 samples, has {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: contains NaN or infinite numbers")
    # A pose row is [x, y, z, qx, qy, qz, qw]; the metrics only use the position.
    return arr[:, :3]


def resample(positions: ArrayLike, n_out: int) -> Array:
    """Resample a trajectory of positions [m] to ``n_out`` samples with a cubic Hermite spline.

    Spline: :class:`scipy.interpolate.CubicHermiteSpline` with finite-difference tangents
    (``numpy.gradient``, second-order accurate, one-sided at the ends). The paper says only
    "a Hermite spline"; finite-difference tangents are the textbook (Catmull-Rom-like) choice, and
    unlike PCHIP, whose tangent limiter works per coordinate and is non-linear, they make the
    resampling *linear in the data*: translating or rotating a trajectory and resampling gives the
    same result as resampling and then transforming. Metrics of a rotated scene (series S2) must
    not depend on the axes the scene happens to be expressed in.

    Parameter: the normalised sample index ``u_i = i / (n − 1)``, evaluated at
    ``j / (n_out − 1)``. The metrics pair sample ``i`` of one trajectory with sample ``i`` of the
    other, so the resampled trajectory must keep the sample-to-sample structure of the original
    (at a constant sampling rate, as in the paper's 100 Hz-like recordings and in RAIL, this is
    normalised time); an arc-length parameter would instead redistribute samples evenly along the
    path and erase the speed profile that the comparison is meant to see.

    The first and last samples are kept exactly; a straight line sampled at constant speed is
    reproduced exactly (the tangents are then exact and a cubic Hermite reproduces lines).

    Args:
        positions: (n, 3) positions [m], n ≥ 2.
        n_out: number of output samples, ≥ 2.

    Returns:
        (n_out, 3) positions [m].
    """
    p = _positions(positions, "resample: positions", allow_poses=False)
    if isinstance(n_out, bool) or not isinstance(n_out, (int, np.integer)) or n_out < 2:
        raise ValueError(f"resample: n_out must be an integer ≥ 2, got {n_out!r}")
    n = p.shape[0]
    if n_out == n:
        return p.copy()
    u = np.linspace(0.0, 1.0, n)
    # edge_order=2 needs three samples; with two, the segment is a line and first order is exact.
    slopes = np.gradient(p, u, axis=0, edge_order=2 if n >= 3 else 1)
    spline = CubicHermiteSpline(u, p, slopes, axis=0)
    out: Array = np.asarray(spline(np.linspace(0.0, 1.0, int(n_out))), dtype=np.float64)
    # Evaluating at u = 1 goes through the last polynomial piece and may be off by an ulp; the
    # endpoints are the start and goal of a demonstration and must stay exact.
    out[0] = p[0]
    out[-1] = p[-1]
    return out


def _equal_length(reproduced: ArrayLike, reference: ArrayLike) -> tuple[Array, Array]:
    """Both trajectories as (N, 3) positions, the shorter one resampled to the longer's length."""
    rep = _positions(reproduced, "reproduced trajectory", allow_poses=True)
    ref = _positions(reference, "reference trajectory", allow_poses=True)
    if rep.shape[0] < ref.shape[0]:
        rep = resample(rep, ref.shape[0])
    elif ref.shape[0] < rep.shape[0]:
        ref = resample(ref, rep.shape[0])
    return rep, ref


def _msd(rep: Array, ref: Array) -> float:
    return float(np.mean(np.linalg.norm(rep - ref, axis=1)))


def _r_squared(rep: Array, ref: Array) -> float:
    d_ref = ref - ref.mean(axis=0)
    d_rep = rep - rep.mean(axis=0)
    var_ref = float(np.sum(d_ref * d_ref))
    var_rep = float(np.sum(d_rep * d_rep))
    # Σ|p_i − p̄|² = 0 is a trajectory that never moves, and its correlation is 0/0. The mean of
    # equal numbers is not always exactly that number in floating point, so "never moves" is
    # an RMS spread below a nanometre rather than exactly zero.
    still = _STILL_RMS**2 * ref.shape[0]
    if var_ref <= still or var_rep <= still:
        raise ValueError(
            "r_squared: a trajectory whose samples are all at one position has no correlation"
        )
    return float(np.sum(d_ref * d_rep) / np.sqrt(var_ref * var_rep))


def msd(reproduced: ArrayLike, reference: ArrayLike) -> float:
    """The paper's MSD = (1/N) Σ ‖p_i^r − p_i‖ [m] (a mean distance, not squared; IV-A).

    Args:
        reproduced: (n, 3) positions or (n, 7) poses of the reproduced (adapted) trajectory.
        reference: (m, 3) positions or (m, 7) poses of the demonstrated trajectory.
            The shorter of the two is resampled to the longer's length (:func:`resample`).
    """
    return _msd(*_equal_length(reproduced, reference))


def r_squared(reproduced: ArrayLike, reference: ArrayLike) -> float:
    """The paper's R², a vector correlation coefficient in [−1, 1] (IV-A); arguments as :func:`msd`.

    Raises ValueError if either trajectory does not move at all (the formula is then 0/0).
    """
    return _r_squared(*_equal_length(reproduced, reference))


def compare(reproduced: ArrayLike, reference: ArrayLike) -> Metrics:
    """MSD and R² of a reproduction against its reference; arguments as :func:`msd`."""
    rep, ref = _equal_length(reproduced, reference)
    return Metrics(msd=_msd(rep, ref), r2=_r_squared(rep, ref))
