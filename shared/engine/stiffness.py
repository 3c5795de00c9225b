"""The stiffness spectrum of the linked chain, which sets the automatic damping and step size.

With the linear law and the orientations held fixed, the net force on the positions is
``F = −A·(p − p*)`` around the equilibrium p*, with

    A = k_shape · L + diag(k_ref · Σ_r ψ_ir),

L the Laplacian of the successor chain (every sample is pulled by its two neighbours, III-C) and
the reference links only on the diagonal (references do not move). The bending terms add
``k_bend·D₂ᵀD₂`` (D₂ the rows ``[½, −1, ½]`` of the second differences), so A is symmetric
pentadiagonal, or tridiagonal without them; its extreme eigenvalues cost O(n). The rotations obey
the tridiagonal structure with the rotational gains.

- The slowest mode (λ_min) is why an explicit simulation of a long chain needs many steps; damping
  it critically, ``s_VD = 2·√λ_min``, gives the fastest decay every mode shares.
- The stiffest mode (λ_max) bounds the RK4 step: ``dt·√λ_max`` must stay below ≈ 2.8.
For the paper's cubic law the stiffness of a link grows as ``3·k·|e|²``, from zero at rest to its
largest at the largest error; the automatic values take that largest stiffness, at a position
error of d_max and a rotation error of π (docs/algorithm.md, "Force law"), so the step is stable
from the first step after a change, when the errors are largest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import eig_banded, eigvalsh_tridiagonal

from .links import REFERENCE, Links
from .params import EngineParams

#: Fraction of the RK4 stability limit (dt·√λ ≈ 2.8) used by the automatic step.
STEP_SAFETY = 0.7
#: RK4's stability limit on the imaginary axis, dt·√λ_max.
RK4_LIMIT = 2.8


@dataclass(frozen=True)
class Spectrum:
    """Extreme stiffness eigenvalues [1/s², with unit masses] of positions and of rotations."""

    pos_min: float
    pos_max: float
    rot_min: float
    rot_max: float


def _extremes(n: int, k_chain: float, diag_extra: np.ndarray) -> tuple[float, float]:
    if n == 1:
        value = float(diag_extra[0])
        return value, value
    degree = np.full(n, 2.0)
    degree[[0, -1]] = 1.0
    d = k_chain * degree + diag_extra
    e = np.full(n - 1, -k_chain)
    lo = eigvalsh_tridiagonal(d, e, select="i", select_range=(0, 0))[0]
    hi = eigvalsh_tridiagonal(d, e, select="i", select_range=(n - 1, n - 1))[0]
    return max(float(lo), 0.0), float(hi)


def bending_band(n: int, k_bend: float) -> NDArray[np.float64]:
    """Upper band storage (3, n) of ``k_bend·D₂ᵀD₂``, the Hessian of the bending energy
    ``Σ ½·k_bend·|(u_{i−1} + u_{i+1})/2 − u_i|²`` over the interior samples, per coordinate:
    rows are the second super-diagonal, the first, and the diagonal."""
    band = np.zeros((3, n))
    if n < 3 or k_bend == 0.0:
        return band
    centre = np.arange(1, n - 1)
    np.add.at(band[2], centre, k_bend)
    np.add.at(band[2], centre - 1, 0.25 * k_bend)
    np.add.at(band[2], centre + 1, 0.25 * k_bend)
    # (c − 1, c) and (c, c + 1): −½·k; (c − 1, c + 1): ¼·k. Upper storage puts (i, j) at column j.
    np.add.at(band[1], centre, -0.5 * k_bend)
    np.add.at(band[1], centre + 1, -0.5 * k_bend)
    band[0, centre + 1] += 0.25 * k_bend
    return band


def _extremes_banded(band: NDArray[np.float64]) -> tuple[float, float]:
    """Smallest (clipped at 0) and largest eigenvalue of a symmetric band matrix (upper storage)."""
    n = band.shape[1]
    lo = eig_banded(band, eigvals_only=True, select="i", select_range=(0, 0))[0]
    hi = eig_banded(band, eigvals_only=True, select="i", select_range=(n - 1, n - 1))[0]
    return max(float(lo), 0.0), float(hi)


def spectrum(n: int, links: Links, params: EngineParams) -> Spectrum:
    """Extreme eigenvalues of the position and rotation stiffness matrices A (linear law)."""
    linear = params.law == "linear"
    pos_scale = 1.0 if linear else 3.0 * links.d_max**2
    rot_scale = 1.0 if linear else 3.0 * math.pi**2
    refs = links.kind == REFERENCE
    weight = np.bincount(links.receiver[refs], weights=links.psi[refs], minlength=n)
    if params.k_bend != 0.0 and n >= 3:
        band = bending_band(n, pos_scale * params.k_bend)
        degree = np.full(n, 2.0)
        degree[[0, -1]] = 1.0
        band[2] += pos_scale * (params.k_shape * degree + params.k_ref * weight)
        band[1, 1:] -= pos_scale * params.k_shape
        pos = _extremes_banded(band)
    else:
        pos = _extremes(n, pos_scale * params.k_shape, pos_scale * params.k_ref * weight)
    rot = _extremes(n, rot_scale * params.k_shape_rot, rot_scale * params.k_ref_rot * weight)
    return Spectrum(pos_min=pos[0], pos_max=pos[1], rot_min=rot[0], rot_max=rot[1])


def auto_damping(s: Spectrum) -> float:
    """Critical damping of the slowest linked mode, 2·√λ_min [1/s]."""
    lam = min((v for v in (s.pos_min, s.rot_min) if v > 0.0), default=0.0)
    return 2.0 * math.sqrt(lam)


def auto_dt(s: Spectrum, k_collision: float, min_radius: float | None) -> float:
    """A step [s] at :data:`STEP_SAFETY` of RK4's limit for the stiffest mode.

    An obstacle adds the stiffness of its 1/d force at its own surface, k_c / R².
    """
    lam = max(s.pos_max, s.rot_max)
    if min_radius is not None and min_radius > 0.0:
        lam += k_collision / min_radius**2
    return STEP_SAFETY * RK4_LIMIT / math.sqrt(max(lam, 1e-12))
