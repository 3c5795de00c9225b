"""The direct equilibrium solve compiled end to end, with numba (beyond the paper, III).

The same Newton iterations as the NumPy reference :mod:`.equilibrium` (its docstring has the
maths): orientations first (Newton on the torque balance τ(q) = 0 on SO(3)ⁿ, Armijo backtracking
on |τ|², a Cholesky test for a minimum at the end), then positions (Newton on the force balance
with an Armijo line search on the energy Φ, the obstacles' sideways softening dropped where it
makes the Hessian indefinite). One call does all of it: the link errors, the Jacobians assembled
straight into band storage, the band factorisations (:mod:`.band`), the line searches, and the
forces at the rest state that the stop test then reads. The reference builds sparse scatter
matrices, LAPACK band storage and a few dozen temporary arrays per iteration; at n = 1,000 that
Python around NumPy was ~6 ms of a ~7 ms solve, the arithmetic a few hundred microseconds.

The links reach ``reach`` samples along the chain (1 for the successor links; the blocks' band
half-width), found from the links themselves: the Jacobians are assembled link by link from each
link's receiver and source, so links between samples further apart only widen the band.

Arguments cross into numba as plain tuples of :class:`.fast.LinkModel` and
:class:`.fast.SceneArrays` (see :mod:`.fast` for why), and the kernels share its obstacle
forces and quaternion series; the residual at the rest state is each phase's own (the RK4 step's
forces there to rounding; tests/unit/engine/test_equilibrium.py steps on from it).
"""

from __future__ import annotations

import functools
import logging
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from shared.jit import jit as _jit
from shared.jit import jit_restrict as _jit_restrict

from . import fast
from .band import (
    block_cholesky_factor,
    block_cholesky_solve,
    block_is_symmetric,
    block_largest_diagonal,
    block_lu_factor,
    block_lu_solve,
    cholesky_factor,
    cholesky_solve,
    largest_diagonal,
    lu_factor,
    lu_solve,
    storage_width,
)
from .examples import moved_target_scene, pick_and_place
from .fast import (
    LinkModel,
    SceneArrays,
    Wrench,
    _add_obstacle_forces,
    _copy,
    _exp_scale,
    _kernel_array,
    _link_rotation,
    _log_scale,
)
from .links import build_links
from .near import BLOCK, near_obstacles
from .params import EngineParams
from .potentials import Obstacles
from .solve_work import SolveWork, fits, link_reach_of, solve_reach

__all__ = ["Solution", "SolveWork", "available", "link_reach", "solve"]

Array = NDArray[np.float64]

logger = logging.getLogger(__name__)

# The reference's constants (:mod:`.equilibrium`), as literals: numba freezes globals.
_ARMIJO = 1e-4
_MAX_HALVINGS = 30
_SERIES_MAX = 0.03  # [rad] below it, the series of J_r⁻¹'s coefficient
_MIN_OBSTACLE_D2 = 1e-12
_SYMMETRIC_RTOL = 1e-14  # a Jacobian this symmetric is factored by Cholesky
_PSD_SHIFT = 1e-10  # relative shift of the minimum test (a free rotation is neutral, not a saddle)
_MAX_SHIFTS = 64


@_jit
def _max_row_norm(x: Array) -> float:
    """Largest Euclidean norm of a row of (n, 3) ``x``."""
    largest = 0.0
    for i in range(x.shape[0]):
        largest = max(largest, (x[i, 0] * x[i, 0] + x[i, 1] * x[i, 1]) + x[i, 2] * x[i, 2])
    return float(np.sqrt(largest))


@_jit
def _subtract_from(a: Array, x: Array) -> None:
    """``x ← a − x`` elementwise."""
    af, xf = a.reshape(-1), x.reshape(-1)
    for k in range(af.size):
        xf[k] = af[k] - xf[k]


@_jit
def _along(x: Array, direction: Array, alpha: float, out: Array) -> None:
    """``out = x + α·direction`` elementwise."""
    xf, df, of = x.reshape(-1), direction.reshape(-1), out.reshape(-1)
    for k in range(xf.size):
        of[k] = xf[k] + alpha * df[k]


@_jit
def _dot(a: Array, b: Array) -> float:
    """Σ a·b over two arrays of one shape."""
    af, bf = a.reshape(-1), b.reshape(-1)
    s = 0.0
    for k in range(af.size):
        s += af[k] * bf[k]
    return s


# -- orientations ------------------------------------------------------------------------------


# The rotation phase's pass over the links, in three loops as the RK4 step's (fast.py, "The
# link loop in three passes"): gather each link's orientations in row order, compute its torque
# and Jacobian terms in a loop LLVM vectorises (jit_restrict; the logarithm and J_r⁻¹'s
# coefficient without a library call), then add them into the torques and the block band matrix
# receiver by receiver, in row order. Measured in docs/performance.md ("Direct solver").


@_jit
def _gather_link_rotations(model: LinkModel, slots: Array, q: Array, rot: Array) -> None:
    """``rot`` (8, L) in row order: the source's orientation (rows 0–3; a particle's or a
    reference slot's) and the receiver's inverse, the conjugate (4–7)."""
    source = model.row_source
    n = q.shape[0]
    for i in range(n):
        for jj in range(model.row_ptr[i], model.row_ptr[i + 1]):
            j = source[jj]
            if j < n:
                rot[0, jj], rot[1, jj], rot[2, jj], rot[3, jj] = q[j, 0], q[j, 1], q[j, 2], q[j, 3]
            else:
                k = j - n
                rot[0, jj], rot[1, jj] = slots[k, 3], slots[k, 4]
                rot[2, jj], rot[3, jj] = slots[k, 5], slots[k, 6]
            rot[4, jj], rot[5, jj], rot[6, jj], rot[7, jj] = -q[i, 0], -q[i, 1], -q[i, 2], q[i, 3]


@_jit_restrict
def _rotation_link_terms(rot: Array, offset: Array, gains: Array, terms: Array) -> None:
    """Every link's torque term ``g_rot·r`` (rows 0–2 of ``terms`` (12, L)) and Jacobian term
    ``g_rot·J_r⁻¹(r)`` (rows 3–11, row-major), ``r = log(q_src ⊗ q_off ⊗ q_i⁻¹)`` on the
    shortest arc, from :func:`_gather_link_rotations`' ``rot`` and the row-ordered offsets and
    gains.

    ``J_r⁻¹(r) = (1 − c·θ²)·I + ½[r]× + c·r·rᵀ`` with ``c = 1/θ² − (1 + cos θ)/(2θ sin θ)``,
    which for the unit quaternion (v, w) of r (|v| = sin(θ/2), w = cos(θ/2)) is
    ``1/θ² − w/(2θ|v|) = (2 − w·k)/(2k²|v|²)``, k = θ/|v| the logarithm's scale: no cos or
    sin, which no vectorised loop can call, and one division. Below θ = 0.03 rad
    (most links near a rest state) its series ``1/12 + θ²/720 + θ⁴/30240 + θ⁶/1209600``, where
    the first dropped term is below 10⁻¹⁹ relative and the closed form loses digits."""
    for jj in range(rot.shape[1]):
        ax, ay, az, aw = rot[0, jj], rot[1, jj], rot[2, jj], rot[3, jj]
        cx, cy, cz, cw = rot[4, jj], rot[5, jj], rot[6, jj], rot[7, jj]
        bx, by, bz, bw = offset[3, jj], offset[4, jj], offset[5, jj], offset[6, jj]
        dx, dy, dz, dw = _link_rotation(ax, ay, az, aw, bx, by, bz, bw, cx, cy, cz, cw)
        s2 = (dx * dx + dy * dy) + dz * dz
        scale = _log_scale(s2, dw)
        rx, ry, rz = dx * scale, dy * scale, dz * scale
        theta2 = (rx * rx + ry * ry) + rz * rz
        series = 1.0 / 12.0 + theta2 * (1.0 / 720.0 + theta2 * (1.0 / 30240.0 + theta2 / 1209600.0))
        # 1/θ² − w/(2θ|v|) with θ = scale·|v|, over one division (nan at rest: not kept).
        closed = (2.0 - dw * scale) / ((2.0 * scale * scale) * s2)
        c = series if theta2 < _SERIES_MAX * _SERIES_MAX else closed
        d = 1.0 - c * theta2
        g = gains[1, jj]
        terms[0, jj], terms[1, jj], terms[2, jj] = g * rx, g * ry, g * rz
        # g·J_r⁻¹(r), the symmetric c·r·rᵀ formed once for both triangles: 24 operations.
        gd, gc, gh = g * d, g * c, 0.5 * g
        gcx, gcy, gcz = gc * rx, gc * ry, gc * rz
        ghx, ghy, ghz = gh * rx, gh * ry, gh * rz
        sxy, sxz, syz = gcx * ry, gcx * rz, gcy * rz
        terms[3, jj], terms[4, jj], terms[5, jj] = gd + gcx * rx, sxy - ghz, sxz + ghy
        terms[6, jj], terms[7, jj], terms[8, jj] = sxy + ghz, gd + gcy * ry, syz - ghx
        terms[9, jj], terms[10, jj], terms[11, jj] = sxz - ghy, syz + ghx, gd + gcz * rz


@_jit
def _rotation_state(
    model: LinkModel, slots: Array, q: Array, rot: Array, terms: Array, tau: Array, blocks: Array
) -> tuple[float, float, float]:
    """The rotation phase's pass over the links at orientations ``q`` (n, 4): the torques
    ``τ_i = Σ_l g_rot,l·r_l`` over receiver i's links into ``tau`` (n, 3) [N·m], −∂τ/∂δ
    (3n × 3n) into block band storage ``blocks`` (:mod:`.band`); ``rot`` (8, L) and ``terms``
    (12, L) its scratch. Returns Σ|τ|², the largest |M_ii| and the largest |M_rc − M_cr|
    within a diagonal block.

    A link l with receiver i adds ``g·J_r⁻¹(r_l)`` to block (i, i) and, from a particle source
    j, ``−g·J_r⁻¹(r_l)ᵀ`` to block (i, j) (III-B's torque differentiated on the manifold). One
    pass for the errors and the Jacobian: the Jacobian at an accepted step is the next Newton
    step's, or the minimum test's at the rest state (measured in docs/performance.md).

    A diagonal block's antisymmetric part is ½[τ_i]× (the links' ½[r]× terms summed): away
    from rest the Jacobian is not symmetric, and the asymmetry returned says so without
    :func:`.band.block_is_symmetric` scanning the blocks (:func:`_newton_step`).
    """
    _gather_link_rotations(model, slots, q, rot)
    _rotation_link_terms(rot, model.row_offset, model.row_gain, terms)
    n, width = blocks.shape[0], blocks.shape[1]
    reach = width // 2
    source = model.row_source
    total = 0.0
    largest = 0.0
    asymmetry = 0.0
    for i in range(n):
        row = blocks[i]
        for b in range(width):
            for a in range(3):
                for e in range(3):
                    row[b, a, e] = 0.0
        tx = ty = tz = 0.0
        # The diagonal block in scalars: summed in registers, stored once.
        m00 = m01 = m02 = m10 = m11 = m12 = m20 = m21 = m22 = 0.0
        for jj in range(model.row_ptr[i], model.row_ptr[i + 1]):
            tx += terms[0, jj]
            ty += terms[1, jj]
            tz += terms[2, jj]
            j00, j01, j02 = terms[3, jj], terms[4, jj], terms[5, jj]
            j10, j11, j12 = terms[6, jj], terms[7, jj], terms[8, jj]
            j20, j21, j22 = terms[9, jj], terms[10, jj], terms[11, jj]
            m00, m01, m02 = m00 + j00, m01 + j01, m02 + j02
            m10, m11, m12 = m10 + j10, m11 + j11, m12 + j12
            m20, m21, m22 = m20 + j20, m21 + j21, m22 + j22
            j = source[jj]
            if j == i:  # a link from a sample to itself: its −g·J_r⁻¹(r)ᵀ is on the diagonal
                m00, m01, m02 = m00 - j00, m01 - j10, m02 - j20
                m10, m11, m12 = m10 - j01, m11 - j11, m12 - j21
                m20, m21, m22 = m20 - j02, m21 - j12, m22 - j22
            elif j < n:
                off = row[j - i + reach]  # −g·J_r⁻¹(r)ᵀ
                off[0, 0] -= j00
                off[0, 1] -= j10
                off[0, 2] -= j20
                off[1, 0] -= j01
                off[1, 1] -= j11
                off[1, 2] -= j21
                off[2, 0] -= j02
                off[2, 1] -= j12
                off[2, 2] -= j22
        diagonal = row[reach]
        diagonal[0, 0], diagonal[0, 1], diagonal[0, 2] = m00, m01, m02
        diagonal[1, 0], diagonal[1, 1], diagonal[1, 2] = m10, m11, m12
        diagonal[2, 0], diagonal[2, 1], diagonal[2, 2] = m20, m21, m22
        tau[i, 0], tau[i, 1], tau[i, 2] = tx, ty, tz
        total += (tx * tx + ty * ty) + tz * tz
        largest = max(largest, abs(diagonal[0, 0]), abs(diagonal[1, 1]), abs(diagonal[2, 2]))
        asymmetry = max(
            asymmetry,
            abs(diagonal[0, 1] - diagonal[1, 0]),
            abs(diagonal[0, 2] - diagonal[2, 0]),
            abs(diagonal[1, 2] - diagonal[2, 1]),
        )
    return total, largest, asymmetry


@_jit
def _minimum(blocks: Array, chol: Array) -> bool:
    """Whether the symmetric part of the block band matrix ``blocks`` has no negative curvature:
    Cholesky of it plus 10⁻¹⁰·max|M_ii|·I (a minimum or a neutral direction passes, a saddle
    fails)."""
    return block_cholesky_factor(blocks, _PSD_SHIFT * block_largest_diagonal(blocks), chol)


@_jit
def _newton_step(
    blocks: Array, rhs: Array, inverses: Array, chol: Array, largest: float, asymmetry: float
) -> bool:
    """Solve the block band system ``blocks·x = rhs`` (rhs (n, 3)) in place: Cholesky when it is
    symmetric and positive definite (half the work), else block LU; False when that needs
    pivoting between samples or the matrix is singular (``blocks`` is then overwritten).

    ``largest`` and ``asymmetry`` are :func:`_rotation_state`'s: a diagonal block asymmetric
    beyond :func:`.band.block_is_symmetric`'s limit decides its answer (False) without its scan
    (22 µs at n = 1,000, on every step away from rest)."""
    symmetric_diagonal = asymmetry <= _SYMMETRIC_RTOL * max(largest, 1.0)
    if (
        symmetric_diagonal
        and block_is_symmetric(blocks, _SYMMETRIC_RTOL)
        and block_cholesky_factor(blocks, 0.0, chol)
    ):
        block_cholesky_solve(chol, rhs)
        return True
    if not block_lu_factor(blocks, inverses):
        return False
    block_lu_solve(blocks, inverses, rhs)
    return True


@_jit
def _pivoted_step(blocks: Array, rhs: Array) -> bool:
    """Solve ``blocks·x = rhs`` in place by scalar band LU with partial pivoting (LAPACK's
    ``dgbtrf`` way): the fallback where block LU finds a singular diagonal block."""
    n, reach = blocks.shape[0], blocks.shape[1] // 2
    b = 3 * reach + 2
    m = np.zeros((3 * n, storage_width(b)))
    for i in range(n):
        for j in range(max(0, i - reach), min(i + reach, n - 1) + 1):
            block = blocks[i, j - i + reach]
            for a in range(3):
                for c in range(3):
                    m[3 * i + a, 3 * (j - i) + c - a + b] = block[a, c]
    pivots, lower = np.empty(3 * n, dtype=np.intp), np.empty((3 * n, b))
    if not lu_factor(m, b, pivots, lower):
        return False
    lu_solve(m, b, pivots, lower, rhs.reshape((3 * n, 1)))
    return True


@_jit
def _turn(q: Array, delta: Array, alpha: float, out: Array) -> None:
    """``out = normalise(exp(α·δ) ⊗ q)`` per sample (left perturbation, world frame)."""
    for i in range(q.shape[0]):
        x, y, z = alpha * delta[i, 0], alpha * delta[i, 1], alpha * delta[i, 2]
        k, aw = _exp_scale(np.sqrt((x * x + y * y) + z * z))
        ax, ay, az = x * k, y * k, z * k
        bx, by, bz, bw = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        ox = aw * bx + ax * bw + ay * bz - az * by
        oy = aw * by - ax * bz + ay * bw + az * bx
        oz = aw * bz + ax * by - ay * bx + az * bw
        ow = aw * bw - ax * bx - ay * by - az * bz
        norm = np.sqrt(((ox * ox + oy * oy) + oz * oz) + ow * ow)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = ox / norm, oy / norm, oz / norm, ow / norm


@_jit
def _solve_rotations(
    model: LinkModel,
    slots: Array,
    q: Array,
    max_iterations: int,
    tol: float,
    work: SolveWork,
    torque: Array,
) -> tuple[int, bool]:
    """Newton's method on τ(q) = 0, ``q`` (n, 4) updated in place and the torques there written
    to ``torque`` (n, 3) [N·m]; returns the iterations and
    whether the result is a minimum of U with every torque below ``tol``."""
    blocks, inverses, chol, q_new = work.blocks, work.inverses, work.chol, work.q_new
    tau, tau_new, delta = work.vectors[0], work.vectors[1], work.vectors[2]
    rot, terms = work.link_rot, work.link_terms
    merit, largest, asymmetry = _rotation_state(model, slots, q, rot, terms, tau, blocks)
    iterations = 0
    while _max_row_norm(tau) > tol and iterations < max_iterations:
        iterations += 1
        _copy(delta, tau)
        if not _newton_step(blocks, delta, inverses, chol, largest, asymmetry):
            _rotation_state(model, slots, q, rot, terms, tau_new, blocks)  # the LU overwrote it
            _copy(delta, tau)
            if not _pivoted_step(blocks, delta):
                break  # singular: nothing holds some rotation, and it is not at rest either
        # The step is solved: each trial writes its Jacobian over the factors, and the
        # accepted one's is the next step's (or the minimum test's).
        alpha = 1.0
        accepted = False
        for _ in range(_MAX_HALVINGS):
            _turn(q, delta, alpha, q_new)
            merit_new, largest, asymmetry = _rotation_state(
                model, slots, q_new, rot, terms, tau_new, blocks
            )
            if merit_new <= (1.0 - 2.0 * _ARMIJO * alpha) * merit:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            break  # no decrease along the Newton direction: a rounding floor or a bad start
        _copy(q, q_new)
        tau, tau_new = tau_new, tau
        merit = merit_new
    _copy(torque, tau)
    if _max_row_norm(tau) > tol:
        return iterations, False
    return iterations, _minimum(blocks, chol)  # the Jacobian at the rest state


# -- positions ---------------------------------------------------------------------------------


@_jit
def _position_system(
    model: LinkModel, slots: Array, q: Array, reach: int, a: Array, rhs: Array
) -> None:
    """The link forces ``F = rhs − A·p`` as A into band storage ``a`` (n × n, half-bandwidth
    ``reach``, the same for x, y, z) and rhs into ``rhs`` (n, 3) [N], for fixed orientations
    ``q``.

    A link l of receiver i with gain g adds g to A_ii, −g to A_ij for a particle source j, and
    ``g·(p_src + R_src·d_off)`` to rhs_i with p_src = 0 for a particle (its p is in A).
    """
    n = q.shape[0]
    a[:] = 0.0
    rhs[:] = 0.0
    source, offset = model.source, model.offset
    for i in range(n):
        for jj in range(model.row_ptr[i], model.row_ptr[i + 1]):
            link = model.row_link[jj]
            g = model.gain[link]
            j = source[link]
            a[i, reach] += g
            if j < n:
                a[i, j - i + reach] -= g
                ux, uy, uz, uw = q[j, 0], q[j, 1], q[j, 2], q[j, 3]
                px = py = pz = 0.0
            else:
                s = slots[j - n]
                px, py, pz, ux, uy, uz, uw = s[0], s[1], s[2], s[3], s[4], s[5], s[6]
            vx, vy, vz = offset[link, 0], offset[link, 1], offset[link, 2]
            t1 = 2.0 * (uy * vz - uz * vy)
            t2 = 2.0 * (uz * vx - ux * vz)
            t3 = 2.0 * (ux * vy - uy * vx)
            rhs[i, 0] += g * (px + (vx + uw * t1) + (uy * t3 - uz * t2))
            rhs[i, 1] += g * (py + (vy + uw * t2) + (uz * t1 - ux * t3))
            rhs[i, 2] += g * (pz + (vz + uw * t3) + (ux * t2 - uy * t1))
    if model.k_bend != 0.0 and n >= 3:
        _add_bending_system(model, q, reach, a, rhs)


@_jit
def _add_bending_system(model: LinkModel, q: Array, reach: int, a: Array, rhs: Array) -> None:
    """Add the bending terms (beyond the paper, docs/algorithm.md "Reach and curvature") to
    ``F = rhs − A·p``: their energy ``Σ ½·k_bend·|ℓ_c|²``, ``ℓ_c = (p_{c−1} + p_{c+1})/2 − p_c
    − R(q_c)·δ_c`` over the interior samples c, is quadratic in p for fixed q, so A gains
    ``k_bend·D₂ᵀD₂`` (pentadiagonal: ``reach`` ≥ 2) and rhs ``k_bend·D₂ᵀ·(R(q_c)·δ_c)``, as the
    reference's :meth:`.equilibrium._Problem.position_rhs` and ``a_times``."""
    k = model.k_bend
    bend = model.bend
    n = q.shape[0]
    for c in range(1, n - 1):
        # D₂'s row c: ½ at c − 1 and c + 1, −1 at c; k·(row)ᵀ(row) into A.
        weights = (0.5, -1.0, 0.5)
        for u in range(3):
            for v in range(3):
                a[c - 1 + u, (c - 1 + v) - (c - 1 + u) + reach] += k * weights[u] * weights[v]
        ux, uy, uz, uw = q[c, 0], q[c, 1], q[c, 2], q[c, 3]
        vx, vy, vz = bend[c, 0], bend[c, 1], bend[c, 2]
        t1 = 2.0 * (uy * vz - uz * vy)
        t2 = 2.0 * (uz * vx - ux * vz)
        t3 = 2.0 * (ux * vy - uy * vx)
        rx = k * ((vx + uw * t1) + (uy * t3 - uz * t2))
        ry = k * ((vy + uw * t2) + (uz * t1 - ux * t3))
        rz = k * ((vz + uw * t3) + (ux * t2 - uy * t1))
        # D₂ᵀ·r: −r at c, +½r at c ± 1 (ℓ's sign: F = −∇ pulls p_c towards the bend target).
        rhs[c, 0] -= rx
        rhs[c, 1] -= ry
        rhs[c, 2] -= rz
        for side in (c - 1, c + 1):
            rhs[side, 0] += 0.5 * rx
            rhs[side, 1] += 0.5 * ry
            rhs[side, 2] += 0.5 * rz


@_jit
def _band_times(a: Array, reach: int, p: Array, out: Array) -> None:
    """``out = A·p`` for A (n × n) in band storage and (n, 3) ``p``."""
    n = p.shape[0]
    for i in range(n):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for j in range(max(0, i - reach), min(i + reach, n - 1) + 1):
            w = a[i, j - i + reach]
            sx += w * p[j, 0]
            sy += w * p[j, 1]
            sz += w * p[j, 2]
        out[i, 0], out[i, 1], out[i, 2] = sx, sy, sz


@_jit
def _position_jacobian(
    model: LinkModel, scene: SceneArrays, p: Array, a: Array, convex: bool, blocks: Array
) -> bool:
    """−∂F/∂p = A ⊗ I₃ − ∂F_c/∂p (3n × 3n) into block band storage ``blocks``; False
    (``blocks`` holding A ⊗ I₃ only) when no obstacle acts on any sample.

    ``∂F_c/∂p = k·(s·I + s'/d·(p − p_o)(p − p_o)ᵀ)`` per acting pair, s = 1/d² (− 1/(2R·d)
    shifted); ``convex`` keeps only its radial part ``(s + s'·d)·uuᵀ`` (see
    :meth:`.equilibrium._Problem.obstacle_jacobian`).
    """
    n, reach = blocks.shape[0], blocks.shape[1] // 2
    blocks[:] = 0.0
    for i in range(n):
        for j in range(max(0, i - reach), min(i + reach, n - 1) + 1):
            w = a[i, j - i + reach]
            for c in range(3):
                blocks[i, j - i + reach, c, c] = w
    k = model.k_collision
    obs = scene.obs_pos
    if obs.shape[0] == 0 or k == 0.0:
        return False
    acting = False
    near = np.empty(obs.shape[0], dtype=np.bool_)
    for start in range(0, n, BLOCK):
        stop = min(start + BLOCK, n)
        if not near_obstacles(p, start, stop, obs, scene.obs_radius, near):
            continue
        for i in range(start, stop):
            diagonal = blocks[i, reach]
            for o in range(obs.shape[0]):
                if not near[o]:
                    continue
                diff = (p[i, 0] - obs[o, 0], p[i, 1] - obs[o, 1], p[i, 2] - obs[o, 2])
                d2 = max(
                    (diff[0] * diff[0] + diff[1] * diff[1]) + diff[2] * diff[2], _MIN_OBSTACLE_D2
                )
                cutoff = 2.0 * scene.obs_radius[o]
                if not (scene.candidate[i, o] and d2 < cutoff * cutoff):
                    continue
                acting = True
                d = np.sqrt(d2)
                s = k / d2
                ds_over_d = -2.0 * k / (d2 * d2)
                if model.shifted:
                    s = s - k / (d * cutoff)
                    ds_over_d = ds_over_d + k / (d2 * d * cutoff)
                for e in range(3):
                    for c in range(3):
                        if convex:
                            jac = (s + ds_over_d * d2) / d2 * diff[e] * diff[c]
                        else:
                            jac = ds_over_d * diff[e] * diff[c] + (s if e == c else 0.0)
                        diagonal[e, c] -= jac
    return acting


@_jit
def _shifted_scale(largest: float) -> float:
    """The first shift of :func:`_shifted_solve`: 10⁻³·max|M_ii| (10⁻³ for a zero diagonal)."""
    return 1e-3 * (largest if largest != 0.0 else 1.0)


@_jit
def _shifted_solve(a: Array, reach: int, rhs: Array, chol: Array) -> tuple[bool, bool]:
    """Solve ``(A + μI)·x = rhs`` in place (A n × n in scalar band storage), μ = 0 if A is
    positive definite, else the first 10⁻³·max|A_ii|·2^k that makes it so. Returns whether a
    shift worked and whether μ = 0 (the exact Newton step)."""
    first = _shifted_scale(largest_diagonal(a, reach))
    mu = 0.0
    for _ in range(_MAX_SHIFTS):
        if cholesky_factor(a, reach, mu, chol):
            cholesky_solve(chol, reach, rhs)
            return True, mu == 0.0
        mu = first if mu == 0.0 else 2.0 * mu
    return False, False


@_jit
def _shifted_block_solve(blocks: Array, rhs: Array, chol: Array) -> bool:
    """:func:`_shifted_solve` for a block band matrix (its symmetric part) and rhs (n, 3)."""
    first = _shifted_scale(block_largest_diagonal(blocks))
    mu = 0.0
    for _ in range(_MAX_SHIFTS):
        if block_cholesky_factor(blocks, mu, chol):
            block_cholesky_solve(chol, rhs)
            return True
        mu = first if mu == 0.0 else 2.0 * mu
    return False


@_jit
def _solve_positions(
    model: LinkModel,
    scene: SceneArrays,
    p: Array,
    q: Array,
    reach: int,
    max_iterations: int,
    tol: float,
    work: SolveWork,
    force_out: Array,
) -> tuple[int, bool]:
    """Minimise Φ(p) = ½pᵀAp − rhsᵀp + Σφ_c(p) for fixed ``q``: Newton on F = −∇Φ = 0 with an
    Armijo line search on Φ (:func:`.equilibrium._solve_positions`); ``p`` (n, 3) updated in
    place and the net forces there written to ``force_out`` (n, 3) [N]. Returns the iterations
    and whether the result is a minimum with |F| ≤ ``tol``."""
    a, blocks, chol, chol_a = work.band, work.blocks, work.chol, work.chol_band
    v = work.vectors
    rhs, f_links, force, f_links_new = v[0], v[1], v[2], v[3]
    force_new, step, a_step, p_new = v[4], v[5], v[6], v[7]
    _position_system(model, scene.slots, q, reach, a, rhs)
    _band_times(a, reach, p, f_links)
    _subtract_from(rhs, f_links)
    _copy(force, f_links)
    phi, acting = _add_obstacle_forces(model, scene, p, force, True)
    iterations = 0
    while _max_row_norm(force) > tol and iterations < max_iterations:
        iterations += 1
        _copy(step, force)
        if not acting:
            # Links only: A is the same n × n band matrix for x, y and z.
            solved, definite = _shifted_solve(a, reach, step, chol_a)
        else:
            _position_jacobian(model, scene, p, a, False, blocks)
            if block_cholesky_factor(blocks, 0.0, chol):
                block_cholesky_solve(chol, step)
                solved, definite = True, True
            else:
                # Indefinite (a sample on an obstacle's flank): the convexified Hessian instead.
                _position_jacobian(model, scene, p, a, True, blocks)
                solved, definite = _shifted_block_solve(blocks, step, chol), False
        if not solved:
            break
        _band_times(a, reach, step, a_step)
        slope = -_dot(force, step)
        norm2 = _dot(force, force)
        step_links = _dot(step, f_links)
        curvature = _dot(step, a_step)
        alpha = 1.0
        accepted = False
        for _ in range(_MAX_HALVINGS):
            _along(p, step, alpha, p_new)
            _along(f_links, a_step, -alpha, f_links_new)
            _copy(force_new, f_links_new)
            phi_new, acting_new = _add_obstacle_forces(model, scene, p_new, force_new, True)
            # ΔΦ of the quadratic link part in closed form: no cancellation between large Φ.
            change = -alpha * step_links + 0.5 * alpha * alpha * curvature + (phi_new - phi)
            if change <= _ARMIJO * alpha * slope:
                accepted = True
                break
            # Near a minimum ΔΦ drowns in rounding before the force does (see the reference).
            if definite and alpha == 1.0 and _dot(force_new, force_new) <= 0.25 * norm2:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            break
        _copy(p, p_new)
        _copy(f_links, f_links_new)
        _copy(force, force_new)
        phi, acting = phi_new, acting_new
    # The force was updated incrementally; recompute it afresh for the convergence test.
    _band_times(a, reach, p, force)
    _subtract_from(rhs, force)
    _, acting = _add_obstacle_forces(model, scene, p, force, False)
    _copy(force_out, force)
    if _max_row_norm(force) > tol:
        return iterations, False
    # Links alone are positive definite whenever a reference holds the chain; only an
    # obstacle's negative sideways stiffness can make the rest state a saddle.
    if not acting:
        return iterations, True
    _position_jacobian(model, scene, p, a, False, blocks)
    return iterations, _minimum(blocks, chol)


# -- entry point -------------------------------------------------------------------------------


@_jit
def _norms(x: Array) -> tuple[float, float]:
    """Largest row norm and Frobenius norm of (n, 3) ``x``."""
    largest = 0.0
    total = 0.0
    for i in range(x.shape[0]):
        x2 = (x[i, 0] * x[i, 0] + x[i, 1] * x[i, 1]) + x[i, 2] * x[i, 2]
        largest = max(largest, x2)
        total += x2
    return np.sqrt(largest), np.sqrt(total)


@_jit
def _rotation_work(work: SolveWork, reach: int) -> SolveWork:
    """``work`` with its block matrix and factor as the rotation phase's, of the links' own
    ``reach``: the bending terms widen only the position system (to 2), and the rotations keep
    the written-out tridiagonal block LU (:func:`.band.block_lu_factor_tridiagonal`). Views of
    the first entries of the same arrays, which the position phase then overwrites."""
    n = work.blocks.shape[0]
    if work.blocks.shape[1] == 2 * reach + 1:
        return work
    blocks = work.blocks.reshape(-1)[: n * (2 * reach + 1) * 9].reshape((n, 2 * reach + 1, 3, 3))
    chol = work.chol.reshape(-1)[: n * (reach + 1) * 9].reshape((n, reach + 1, 3, 3))
    return SolveWork(
        blocks=blocks,
        inverses=work.inverses,
        chol=chol,
        band=work.band,
        chol_band=work.chol_band,
        vectors=work.vectors,
        q_new=work.q_new,
        link_rot=work.link_rot,
        link_terms=work.link_terms,
    )


@_jit
def _solve(
    model: tuple[Any, ...], scene: tuple[Any, ...], p0: Array, q0: Array, max_iterations: int,
    tol: float, work: tuple[Any, ...],
) -> tuple[Array, Array, Array, Array, tuple[int, int, bool, bool], tuple[float, float, float,
           float]]:  # fmt: skip
    """Both phases from poses (p0, q0), and the conservative forces at the rest state: see
    :class:`Solution`."""
    links = LinkModel(*model)
    arrays = SceneArrays(*scene)
    scratch = SolveWork(*work)
    p, q = p0.copy(), q0.copy()
    n = p.shape[0]
    link_reach = link_reach_of(links.row_ptr, links.row_source)
    reach = solve_reach(link_reach, links.k_bend, n)
    if not fits(scratch, n, reach, links.source.shape[0]):
        raise ValueError("the solve's working arrays do not fit its samples and links")
    out = Wrench(F=np.empty((n, 3)), tau=np.empty((n, 3)))
    # Each phase ends with its own residual at the rest state: the torques depend on q only,
    # and the forces are the links' (linear in p for that q) plus the obstacles', so these are
    # the forces the RK4 step would evaluate there, to rounding (a force evaluation less).
    rot_iterations, rot_ok = _solve_rotations(
        links, arrays.slots, q, max_iterations, tol, _rotation_work(scratch, link_reach), out.tau
    )
    pos_iterations, pos_ok = _solve_positions(
        links, arrays, p, q, reach, max_iterations, tol, scratch, out.F
    )
    max_force, norm_force = _norms(out.F)
    max_torque, norm_torque = _norms(out.tau)
    return (
        p,
        q,
        out.F,
        out.tau,
        (rot_iterations, pos_iterations, rot_ok, pos_ok),
        (max_force, max_torque, norm_force, norm_torque),
    )


class Solution(NamedTuple):
    """What :func:`solve` returns: the rest poses, the forces there, how each phase went."""

    p: Array  # (n, 3) [m]
    q: Array  # (n, 4) [xyzw]
    F: Array  # (n, 3) net force [N]
    tau: Array  # (n, 3) net torque [N·m]
    rotation_iterations: int
    position_iterations: int
    rotation_ok: bool  # torques ≤ tol at a minimum of the rotation energy
    position_ok: bool  # forces ≤ tol at a minimum of the position energy
    max_force: float  # largest |F| of a sample [N]
    max_torque: float  # largest |τ| of a sample [N·m]
    norm_force: float  # ‖F‖ [N]
    norm_torque: float  # ‖τ‖ [N·m]


def solve(
    model: LinkModel,
    scene: tuple[Any, ...],
    p: Array,
    q: Array,
    max_iterations: int,
    tol: float,
    work: SolveWork | None = None,
) -> Solution:
    """The equilibrium from poses ``p`` (n, 3), ``q`` (n, 4) in one compiled call (``scene`` a
    plain :class:`SceneArrays` tuple, as :meth:`.fast.FastKernel.scene` makes it), in the
    working arrays ``work`` (:meth:`.fast.FastKernel.solve_work`; None: new ones)."""
    if work is None:
        work = SolveWork.for_links(model.row_ptr, model.row_source, model.k_bend)
    p_rest, q_rest, F, tau, phases, norms = _solve(
        tuple(model),
        scene,
        _kernel_array(p),  # one array type: no compilation for a read-only or strided input
        _kernel_array(q),
        int(max_iterations),
        float(tol),
        tuple(work),
    )
    return Solution(p_rest, q_rest, F, tau, *phases, *norms)


def link_reach(model: LinkModel) -> int:
    """How many samples along the chain the furthest link between particles reaches (≥ 1)."""
    return int(link_reach_of(model.row_ptr, model.row_source))


@functools.cache
def available() -> bool:
    """Whether the compiled solve can be used here; compiles it (or loads it from numba's disk
    cache) on the first call by solving a small scene with an obstacle, its arguments built as a
    real solve builds them (so of the same types), so that a service's first real solve does
    neither. Logs a warning and returns False when it fails (the numpy solve is then used)."""
    try:
        if not fast.available():
            return False
        demo = pick_and_place(30)
        params = EngineParams()
        links = build_links(demo, params.d_max, params.start_link, params.d_start)
        refs = moved_target_scene(demo).references
        slots = links.slot_poses_demo.copy()
        for k, ref in enumerate(demo.references):
            slots[k] = refs[ref.id].pose
        # A ball on the path: the obstacle code runs too.
        obstacles = Obstacles(
            positions=np.array([[0.5, -0.15, 0.36]]),
            radii=np.array([0.03]),
            candidate=np.ones((links.n, 1), dtype=np.bool_),
        )
        model = fast.link_model(links, params)
        scene = tuple(fast.scene_arrays(slots, obstacles))
        p, q = demo.poses[:, :3], demo.poses[:, 3:]
        found = solve(model, scene, p, q, 50, 1e-10)
        if not all(np.all(np.isfinite(x)) for x in found[:4]):
            raise FloatingPointError("the compiled solve gave a non-finite result")
    except Exception as exc:
        logger.warning("numba solver failed to compile (%s: %s): using the numpy solve",
                       type(exc).__name__, exc)  # fmt: skip
        return False
    return True
