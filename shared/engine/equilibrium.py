"""Direct solution of the rest state the particle simulation relaxes to (beyond the paper, III).

The RK4 simulation (III-D) ends where every trajectory particle feels zero net force and torque.
This module finds that state with Newton's method instead, in a few iterations of O(n) each.
Only the linear law (``params.law == "linear"``) is supported: with the paper's cubic law the
Jacobian vanishes wherever a link is satisfied, so Newton's method degenerates exactly where the
trajectory keeps its shape (:class:`InvalidParameters` is raised for it).

The structure that makes the direct solution cheap (unit masses and inertias, gains w per link:
``k_shape``/``k_shape_rot`` for successor links, ``ψ·k_ref``/``ψ·k_ref_rot`` for reference links):

**Orientations first.** A link l pulls its receiver i towards the target orientation
``g_l = q_src ⊗ q_off``; its error is the world-frame rotation vector ``r_l = log(g_l ⊗ q_i⁻¹)``
and its torque ``w_l·r_l`` (III-B, with the rotation vector for the printed quaternion "torque").
The torques depend on orientations only. For the two links of a successor pair, i ← j and j ← i,
``r_ji = −r_ij`` exactly (the two products are inverses of each other), and with the left
perturbations ``q ← exp(δ) ⊗ q`` one has ``∂/∂δ_i ½|r_ij|² = −r_ij`` and ``∂/∂δ_j ½|r_ij|² = r_ij``
(``J_r⁻¹(r)ᵀ r = J_l⁻¹(r)ᵀ r = r``). So the torques are ``τ = −∇U`` of

    U(q) = Σ_successor pairs k_shape_rot·|r_ij|²/2 + Σ_reference links ψ·k_ref_rot·|r|²/2,

each pair counted once although the code evaluates both of its links. Torque balance τ(q) = 0 is
solved by Newton's method on the manifold: per link, with ``E = exp(δ_src) ⊗ E ⊗ exp(−δ_i)``,

    ∂r/∂δ_i = −J_r⁻¹(r),    ∂r/∂δ_src = J_l⁻¹(r) = J_r⁻¹(r)ᵀ,
    J_r⁻¹(r) = I + ½[r]× + (1/θ² − (1 + cos θ)/(2θ sin θ))·[r]×²,   θ = |r|,

so −∂τ/∂δ is block-tridiagonal with 3×3 blocks (successor links couple i with i ± 1 only,
reference links add to the diagonal), a 3n×3n band matrix with 5 sub- and 5 super-diagonals.
At an equilibrium it is symmetric (the antisymmetric parts of the diagonal blocks add up to
½[τ_i]× = 0, and the (j, i) block is the transpose of the (i, j) block), and it is the Hessian of
U; a Cholesky factorisation of it tells whether the equilibrium is a minimum, the only kind of
rest state a damped simulation ends in.

**Then positions.** With orientations fixed, a link's position error is
``e_l = p_src + R_src·d_off − p_i`` (or ``t_ref − p_i``), linear in p, so the link forces are
``F = b − A·p`` with

    A = k_shape·L_chain + diag(k_ref·Σψ),

the same symmetric tridiagonal n×n matrix for x, y and z (:mod:`shared.engine.stiffness`). Without
obstacles the positions are one banded Cholesky solve with three right-hand sides. Obstacles
(III-B, III-C) add the central force ``F_c = k_c·s(d)·(p − p_o)`` of each candidate obstacle within
2R, ``s = 1/d²`` (paper) or ``1/d² − 1/(2R·d)`` (shifted); its Jacobian is the 3×3 block
``k_c·(s·I + s'(d)/d·(p − p_o)(p − p_o)ᵀ)`` per sample, so Newton's method on
``F_links + F_obstacles = 0`` again solves a 3n×3n band system (bandwidth 5) per iteration.

Globalisation. The orientation iteration backtracks on the squared torque (the Newton direction
always descends it) and checks at the end that −∂τ/∂δ has no negative curvature. The position
iteration minimises the energy Φ(p) = ½pᵀAp − bᵀp + Σφ_c (F = −∇Φ) with an Armijo line search,
and where an obstacle makes the Hessian indefinite it steps with the obstacle's sideways
softening left out: an obstacle's flank is a saddle of Φ, where the force vanishes but no damped
simulation stays. Steps are not otherwise limited near obstacles: with the default k_c the 1/d
force is weak against the links and the simulation itself passes through an obstacle on its way
(measured: ten scenes with a ball on, or between, the demonstrated and the adapted path; all
agree with RK4 to < 1 µm).

Cost. One iteration is a few passes over the links plus one band solve, O(n). This module is
the NumPy reference (``EngineParams(kernel="numpy")``, and the fallback where numba is unusable):
scipy's band solvers, sparse scatter matrices, some forty temporary arrays per iteration, ~28 ms
at n = 100 and ~78 ms at n = 1,000 on a loaded 2-core machine. :func:`solve_equilibrium` runs the
same iterations compiled in one call (:mod:`.solve_fast`) whenever the compiled RK4 kernel is in
use: ~0.3 ms at n = 100 and ~1.3 ms at n = 1,000 on the same machine, 1.5–1.6× one LAPACK band
solve of the position system's size (docs/performance.md). Obstacles that touch the adapted
path take more iterations (measured 9–36), as the active set and the 1/d curvature change from
step to step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.linalg import LinAlgError, solve_banded, solveh_banded

from . import solve_fast
from .errors import InvalidParameters
from .links import SUCCESSOR
from .pose import quat_conj, quat_exp, quat_log, quat_mul, quat_normalize, quat_rotate
from .potentials import Obstacles, obstacle_forces
from .simulation import ParticleSimulation
from .stiffness import bending_band

Array = NDArray[np.float64]

#: Half-bandwidth of the 3n×3n system: coordinate c of sample i couples with those of i ± 1.
_BAND = 5
#: … and with the bending terms, which couple sample i with i ± 2, for the positions.
_BAND_BEND = 8
#: Armijo constant of the line search on the squared residual.
_ARMIJO = 1e-4
#: Halvings of the step before the line search gives up.
_MAX_HALVINGS = 30
#: Below this rotation angle [rad] the series of the inverse-Jacobian coefficient is used.
_SMALL_ANGLE = 1e-4
#: Smallest squared obstacle distance [m²], as in :mod:`shared.engine.potentials`.
_MIN_OBSTACLE_D2 = 1e-12


@dataclass(frozen=True)
class SolveReport:
    """How a direct equilibrium solve went.

    Attributes:
        iterations: Newton iterations in all (orientation phase plus position phase).
        rotation_iterations: Newton iterations of the torque balance.
        position_iterations: Newton iterations of the force balance (0 when nothing moved).
        converged: both residuals are below ``tol`` and the equilibrium is no saddle of the
            energy (its Hessians have no negative curvature), i.e. a state the simulation rests
            in.
        max_force: largest net force on a particle at the end [N, unit masses: m/s²].
        max_torque: largest net torque on a particle at the end [N·m].
        seconds: wall-clock time of the solve [s].
    """

    iterations: int
    rotation_iterations: int
    position_iterations: int
    converged: bool
    max_force: float
    max_torque: float
    seconds: float


def _max_norm(x: Array) -> float:
    return float(np.max(np.linalg.norm(x, axis=1))) if x.size else 0.0


def _inv_jacobian_right(r: Array) -> Array:
    """J_r⁻¹(r) (…, 3, 3) of SO(3) for rotation vectors r: ``log(exp(r)·exp(δ)) ≈ r + J_r⁻¹·δ``."""
    theta2 = np.sum(r * r, axis=-1)
    theta = np.sqrt(theta2)
    small = theta < _SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    # 1/θ² − (1 + cos θ)/(2θ sin θ) → 1/12 + θ²/720 as θ → 0 (0/0 otherwise).
    coef = np.where(
        small,
        1.0 / 12.0 + theta2 / 720.0,
        1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * np.sin(safe)),
    )
    # J_r⁻¹ = (1 − coef·θ²)·I + ½[r]× + coef·r·rᵀ, using [r]×² = r·rᵀ − θ²·I; written into
    # one array because batched 3×3 products and stacks cost more than the arithmetic.
    result: Array = (coef[..., None] * r)[..., :, None] * r[..., None, :]
    diag = 1.0 - coef * theta2
    half = 0.5 * r
    for i in range(3):
        result[..., i, i] += diag
    result[..., 0, 1] -= half[..., 2]
    result[..., 0, 2] += half[..., 1]
    result[..., 1, 0] += half[..., 2]
    result[..., 1, 2] -= half[..., 0]
    result[..., 2, 0] -= half[..., 1]
    result[..., 2, 1] += half[..., 0]
    return result


def _band_from_blocks(
    diag: Array,
    upper: Array,
    lower: Array,
    upper2: Array | None = None,
    lower2: Array | None = None,
) -> Array:
    """LAPACK band storage of the block-banded matrix with 3×3 blocks ``diag`` (n, 3, 3),
    ``upper`` (n−1, 3, 3) at (i, i+1), ``lower`` (n−1, 3, 3) at (i+1, i) and, if given,
    ``upper2``/``lower2`` (n−2, 3, 3) at (i, i+2)/(i+2, i): (11, 3n) for a block-tridiagonal
    matrix (5 sub- and super-diagonals), (17, 3n) for a block-pentadiagonal one (8)."""
    n = diag.shape[0]
    band = _BAND if upper2 is None else _BAND_BEND
    ab = np.zeros((2 * band + 1, 3 * n))
    for a in range(3):
        for c in range(3):
            # Element (3I + a, 3J + c) sits at ab[band + 3I + a − 3J − c, 3J + c].
            ab[band + a - c, c::3] = diag[:, a, c]
            ab[band + a - c - 3, 3 + c :: 3] = upper[:, a, c]
            ab[band + a - c + 3, c : 3 * (n - 1) : 3] = lower[:, a, c]
            if upper2 is not None and lower2 is not None and n > 2:
                ab[band + a - c - 6, 6 + c :: 3] = upper2[:, a, c]
                ab[band + a - c + 6, c : 3 * (n - 2) : 3] = lower2[:, a, c]
    return ab


def _symmetric_part(ab: Array) -> tuple[Array, float]:
    """Upper band storage (b+1, 3n) of (M + Mᵀ)/2 for M in band storage ``ab`` (2b+1 rows), and
    the largest |M − Mᵀ| element."""
    band = ab.shape[0] // 2
    up = ab[: band + 1].copy()
    asym = 0.0
    for k in range(1, band + 1):
        # Element (i, i+k) sits at ab[band − k, i+k], its mirror (i+k, i) at ab[band + k, i].
        above = ab[band - k, k:]
        below = ab[band + k, :-k]
        asym = max(asym, float(np.max(np.abs(above - below), initial=0.0)))
        up[band - k, k:] = 0.5 * (above + below)
    return up, asym


def _solve_band(ab: Array, rhs: Array) -> Array:
    """Solve the band system ``ab`` (LAPACK storage, b sub- and super-diagonals, 2b+1 rows).

    A symmetric matrix is tried with Cholesky first (half the work of LU); an indefinite or
    non-symmetric one falls back to LU with partial pivoting.
    """
    band = ab.shape[0] // 2
    up, asym = _symmetric_part(ab)
    if asym <= 1e-14 * float(np.max(np.abs(ab[band]), initial=1.0)):
        try:
            x: Array = solveh_banded(up, rhs, check_finite=False)
            return x
        except LinAlgError:
            pass
    x = solve_banded((band, band), ab, rhs, check_finite=False)
    return x


def _is_positive_semidefinite(ab: Array) -> bool:
    """Whether the symmetric part of the band matrix ``ab`` has no negative curvature.

    Cholesky of M + 10⁻¹⁰·max|M_ii|·I: a minimum passes, and so does a neutral direction (a chain
    that nothing holds may turn freely, and rests anywhere), but a saddle fails.
    """
    up, _ = _symmetric_part(ab)
    up[-1] += 1e-10 * float(np.max(np.abs(up[-1]), initial=0.0))
    try:
        # The factorisation is the test; a zero right-hand side keeps the solve trivial.
        solveh_banded(up, np.zeros(ab.shape[1]), check_finite=False)
    except LinAlgError:
        return False
    return True


def _shifted_cholesky_solve(up: Array, rhs: Array) -> tuple[Array, bool]:
    """Solve (M + μI)·x = rhs for a symmetric band matrix M (upper storage), with μ = 0 if M is
    positive definite, else the first of 10⁻³·max|M_ii|·2^k that makes it so; also say
    whether μ = 0 (the step is then the exact Newton step)."""
    scale = float(np.max(np.abs(up[-1]), initial=0.0)) or 1.0
    mu = 0.0
    for _ in range(64):
        shifted = up.copy()
        shifted[-1] += mu
        try:
            x: Array = solveh_banded(shifted, rhs, check_finite=False)
            return x, mu == 0.0
        except LinAlgError:
            mu = 1e-3 * scale if mu == 0.0 else 2.0 * mu
    raise LinAlgError("no shift makes the position Hessian positive definite")


class _Problem:
    """The links of a simulation, rearranged for Newton's method."""

    def __init__(self, sim: ParticleSimulation) -> None:
        params = sim.params
        links = sim.links
        n = links.n
        self.n = n
        is_succ = links.kind == SUCCESSOR
        gain = np.where(is_succ, params.k_shape, params.k_ref * links.psi)
        gain_rot = np.where(is_succ, params.k_shape_rot, params.k_ref_rot * links.psi)
        recv = links.receiver
        src = links.source
        inner = src < n
        if np.any(np.abs(src[inner] - recv[inner]) != 1):
            raise InvalidParameters(
                "equilibrium solve needs particle links between chain neighbours only"
            )
        self.recv = recv
        self.src = src
        self.inner = inner
        self.offset = links.offset
        # Slot poses (references, robot start) of the current scene; they do not move.
        self.slots = sim.slot_poses
        cols = np.arange(recv.size)
        shape = (n, recv.size)
        self.scatter = sparse.csr_matrix((gain, (recv, cols)), shape=shape)
        self.scatter_rot = sparse.csr_matrix((gain_rot, (recv, cols)), shape=shape)
        # Off-diagonal blocks: link i ← i+1 lands in block (i, i+1), link i+1 ← i in (i+1, i).
        up = inner & (src == recv + 1)
        lo = inner & (src == recv - 1)
        m = max(n - 1, 0)
        self.scatter_up_rot = sparse.csr_matrix(
            (gain_rot[up], (recv[up], cols[up])), shape=(m, recv.size)
        )
        self.scatter_lo_rot = sparse.csr_matrix(
            (gain_rot[lo], (src[lo], cols[lo])), shape=(m, recv.size)
        )
        # Position stiffness A: diagonal Σw over the receiver's links, −w off it (tridiagonal),
        # plus the bending terms' k_bend·D₂ᵀD₂ on the diagonal, the first and second
        # off-diagonals (pentadiagonal).
        self.k_bend = params.k_bend if n >= 3 else 0.0
        self.bend = links.bend
        bending = bending_band(n, self.k_bend)
        self.a_diag: Array = np.bincount(recv, weights=gain, minlength=n) + bending[2]
        self.a_up: Array = (
            -np.bincount(recv[up], weights=gain[up], minlength=m)[:m] + bending[1, 1:]
        )
        self.a_lo: Array = -np.bincount(src[lo], weights=gain[lo], minlength=m)[:m] + bending[1, 1:]
        self.a_up2: Array = bending[0, 2:]
        self.obstacles: Obstacles = sim.obstacles
        self.k_collision = params.k_collision
        self.shifted = params.collision_law == "shifted"

    # -- orientations ------------------------------------------------------------------------

    def rotation_errors(self, q: Array) -> Array:
        """r_l = log(q_src ⊗ q_off ⊗ q_i⁻¹) of every link (L, 3) [rad]."""
        src_q = np.concatenate((q, self.slots[:, 3:]))[self.src]
        target = quat_mul(src_q, self.offset[:, 3:])
        return quat_log(quat_mul(target, quat_conj(q[self.recv])))

    def torque(self, r: Array) -> Array:
        result: Array = self.scatter_rot @ r
        return result

    def rotation_hessian(self, r: Array) -> Array:
        """Band storage of −∂τ/∂δ (3n × 3n) at link errors r."""
        n = self.n
        inv_jr = _inv_jacobian_right(r)
        jr = inv_jr.reshape(-1, 9)
        jl = inv_jr.transpose(0, 2, 1).reshape(-1, 9)  # J_l⁻¹(r) = J_r⁻¹(r)ᵀ
        diag = (self.scatter_rot @ jr).reshape(n, 3, 3)
        upper = -(self.scatter_up_rot @ jl).reshape(-1, 3, 3)
        lower = -(self.scatter_lo_rot @ jl).reshape(-1, 3, 3)
        return _band_from_blocks(diag, upper, lower)

    # -- positions ---------------------------------------------------------------------------

    def position_rhs(self, q: Array) -> Array:
        """b of F_links = b − A·p for orientations q (n, 3) [N]."""
        poses = np.concatenate((np.concatenate((np.zeros((self.n, 3)), q), axis=1), self.slots))
        src = poses[self.src]
        # At p = 0 a particle source's target is R_src·d_off, a slot's is its re-projection.
        const = src[:, :3] + quat_rotate(src[:, 3:], self.offset[:, :3])
        result: Array = self.scatter @ const
        if self.k_bend != 0.0:
            # k_bend·D₂ᵀ·(R(q_i)·δ_i): the bend targets, turned with the particles.
            r = self.k_bend * quat_rotate(q[1:-1], self.bend[1:-1])
            result[1:-1] -= r
            result[:-2] += 0.5 * r
            result[2:] += 0.5 * r
        return result

    def a_times(self, p: Array) -> Array:
        """A·p for (n, 3) positions."""
        result = self.a_diag[:, None] * p
        result[:-1] += self.a_up[:, None] * p[1:]
        result[1:] += self.a_lo[:, None] * p[:-1]
        if self.k_bend != 0.0:
            result[:-2] += self.a_up2[:, None] * p[2:]
            result[2:] += self.a_up2[:, None] * p[:-2]
        return result

    def obstacle_force(self, p: Array) -> Array:
        return obstacle_forces(p, self.obstacles, self.k_collision, self.shifted)

    def obstacle_energy(self, p: Array) -> Array:
        """φ_c [J] of every (sample, obstacle) pair (n, M), 0 where the link is off.

        φ_c = k·log(2R/d) for the printed force k/d, plus k·(d/(2R) − 1) for the shifted one;
        both vanish at the cut-off d = 2R, so links that switch on or off do not jump Φ.
        """
        obs = self.obstacles
        if obs.positions.size == 0 or self.k_collision == 0.0:
            return np.zeros((p.shape[0], 0))
        diff = p[:, None, :] - obs.positions[None, :, :]
        d = np.sqrt(np.maximum(np.sum(diff * diff, axis=-1), _MIN_OBSTACLE_D2))
        cutoff = 2.0 * obs.radii
        active = obs.candidate & (d < cutoff)
        ratio = d / cutoff
        phi = -np.log(ratio)
        if self.shifted:
            phi = phi + ratio - 1.0
        result: Array = np.where(active, self.k_collision * phi, 0.0)
        return result

    def obstacle_jacobian(self, p: Array, convex: bool = False) -> Array | None:
        """∂F_c/∂p per sample (n, 3, 3), or None when no obstacle acts on any sample.

        ``∂F_c/∂p = k·(s·(I − uuᵀ) + (s + s'·d)·uuᵀ)`` with u the unit vector from the obstacle:
        radially the obstacle stiffens the chain, sideways (s > 0) it softens it, which can make
        the Hessian indefinite. ``convex`` drops the sideways part, which keeps the Hessian of Φ
        positive definite (a modified Newton step that still descends Φ).
        """
        obs = self.obstacles
        if obs.positions.size == 0 or self.k_collision == 0.0:
            return None
        diff = p[:, None, :] - obs.positions[None, :, :]
        d2 = np.maximum(np.sum(diff * diff, axis=-1), _MIN_OBSTACLE_D2)
        cutoff = 2.0 * obs.radii
        active = obs.candidate & (d2 < cutoff**2)
        if not active.any():
            return None
        d = np.sqrt(d2)
        k = self.k_collision
        s = k / d2
        ds_over_d = -2.0 * k / (d2 * d2)  # s'(d)/d of k/d²
        if self.shifted:
            s = s - k / (d * cutoff)
            ds_over_d = ds_over_d + k / (d2 * d * cutoff)
        s = np.where(active, s, 0.0)
        ds_over_d = np.where(active, ds_over_d, 0.0)
        outer = diff[..., :, None] * diff[..., None, :]
        if convex:
            radial = (s + ds_over_d * d2) / d2  # (s + s'·d)·uuᵀ = (s + s'·d)/d²·diff·diffᵀ
            jac: Array = np.sum(radial[..., None, None] * outer, axis=1)
        else:
            jac = np.sum(
                s[..., None, None] * np.eye(3) + ds_over_d[..., None, None] * outer, axis=1
            )
        return jac

    def position_hessian(self, obstacle_jac: Array | None) -> Array:
        """Band storage of −∂F/∂p = A ⊗ I₃ − ∂F_c/∂p (3n × 3n)."""
        eye = np.eye(3)
        diag = self.a_diag[:, None, None] * eye
        if obstacle_jac is not None:
            diag = diag - obstacle_jac
        upper = self.a_up[:, None, None] * eye
        lower = self.a_lo[:, None, None] * eye
        if self.k_bend == 0.0:
            return _band_from_blocks(diag, upper, lower)
        upper2 = self.a_up2[:, None, None] * eye
        return _band_from_blocks(diag, upper, lower, upper2, upper2)


def _solve_rotations(
    prob: _Problem, q: Array, max_iterations: int, tol: float
) -> tuple[Array, int, bool]:
    """Newton's method on τ(q) = 0; returns orientations, iterations, and whether the result is a
    minimum of U with all torques below ``tol``."""
    r = prob.rotation_errors(q)
    tau = prob.torque(r)
    iterations = 0
    while _max_norm(tau) > tol and iterations < max_iterations:
        iterations += 1
        try:
            delta = _solve_band(prob.rotation_hessian(r), tau.reshape(-1)).reshape(-1, 3)
        except LinAlgError:
            break  # singular: nothing holds some rotation, and it is not at rest either
        merit = float(np.sum(tau * tau))
        alpha = 1.0
        for _ in range(_MAX_HALVINGS):
            q_new = quat_normalize(quat_mul(quat_exp(alpha * delta), q))
            r_new = prob.rotation_errors(q_new)
            tau_new = prob.torque(r_new)
            if float(np.sum(tau_new * tau_new)) <= (1.0 - 2.0 * _ARMIJO * alpha) * merit:
                break
            alpha *= 0.5
        else:
            break  # no decrease along the Newton direction: a rounding floor or a bad start
        q, r, tau = q_new, r_new, tau_new
    ok = _max_norm(tau) <= tol and _is_positive_semidefinite(prob.rotation_hessian(r))
    return q, iterations, ok


def _solve_positions(
    prob: _Problem, p: Array, q: Array, max_iterations: int, tol: float
) -> tuple[Array, int, bool]:
    """Minimise the position energy Φ(p) = ½pᵀAp − bᵀp + Σφ_c(p) for fixed orientations ``q``:
    Newton's method on F_links(p) + F_c(p) = −∇Φ = 0, with an Armijo line search on Φ.

    Minimising (rather than zeroing the residual) matters with obstacles: their negative
    sideways stiffness creates saddles (a sample balanced on an obstacle's ridge) where the force
    vanishes but the simulation would not stay. Where the Hessian is indefinite, the obstacles'
    sideways softening is left out of it (see :meth:`_Problem.obstacle_jacobian`), so every step
    descends Φ.
    """
    b = prob.position_rhs(q)
    F_links = b - prob.a_times(p)
    F = F_links + prob.obstacle_force(p)
    phi_c = prob.obstacle_energy(p)
    iterations = 0
    while _max_norm(F) > tol and iterations < max_iterations:
        iterations += 1
        jac = prob.obstacle_jacobian(p)
        if jac is None:
            # Links only: A is the same band matrix for x, y and z (penta- with bending).
            band = np.zeros((3, prob.n))
            band[0, 2:] = prob.a_up2
            band[1, 1:] = prob.a_up
            band[2] = prob.a_diag
            step, definite = _shifted_cholesky_solve(band, F)
        else:
            up, _ = _symmetric_part(prob.position_hessian(jac))
            try:
                flat = solveh_banded(up, F.reshape(-1), check_finite=False)
                definite = True
            except LinAlgError:
                # Indefinite (a sample on an obstacle's flank): step with the convexified
                # Hessian instead, which the links keep positive definite.
                convex = prob.obstacle_jacobian(p, convex=True)
                up, _ = _symmetric_part(prob.position_hessian(convex))
                flat, _ = _shifted_cholesky_solve(up, F.reshape(-1))
                definite = False
            step = flat.reshape(-1, 3)
        a_step = prob.a_times(step)
        slope = -float(np.sum(F * step))  # ∇Φ·step, negative for a descent direction
        norm2 = float(np.sum(F * F))
        alpha = 1.0
        for _ in range(_MAX_HALVINGS):
            p_new = p + alpha * step
            F_links_new = F_links - alpha * a_step
            F_new = F_links_new + prob.obstacle_force(p_new)
            phi_c_new = prob.obstacle_energy(p_new)
            # ΔΦ of the quadratic link part in closed form: no cancellation between large Φ.
            change = (
                -alpha * float(np.sum(step * F_links))
                + 0.5 * alpha**2 * float(np.sum(step * a_step))
                + float(np.sum(phi_c_new - phi_c))
            )
            if change <= _ARMIJO * alpha * slope:
                break
            # Near a minimum ΔΦ drowns in rounding before the force does; a full step of an
            # unshifted Newton iteration that halves the force is then the quadratic regime.
            quadratic = definite and alpha == 1.0
            if quadratic and float(np.sum(F_new * F_new)) <= 0.25 * norm2:
                break
            alpha *= 0.5
        else:
            break  # no descent left: a rounding floor or no minimum to find
        p, F_links, F, phi_c = p_new, F_links_new, F_new, phi_c_new
    # The force was updated incrementally; recompute it afresh for the convergence test.
    F = b - prob.a_times(p) + prob.obstacle_force(p)
    ok = _max_norm(F) <= tol
    if ok:
        jac = prob.obstacle_jacobian(p)
        # Links alone are positive definite whenever a reference holds the chain; only an
        # obstacle's negative sideways stiffness can make the rest state a saddle.
        ok = jac is None or _is_positive_semidefinite(prob.position_hessian(jac))
    return p, iterations, ok


def solve_equilibrium(
    sim: ParticleSimulation, max_iterations: int = 50, tol: float = 1e-10
) -> SolveReport:
    """Move ``sim`` to its equilibrium in the current scene by Newton's method (linear law).

    Starts from the simulation's current poses, sets ``sim.state`` to the equilibrium poses with
    zero velocities, so that the simulation can continue online from there (the next
    :meth:`ParticleSimulation.step` starts at rest).

    Args:
        sim: a simulation with ``params.law == "linear"`` and its scene set.
        max_iterations: Newton iterations allowed per phase (orientations, then positions).
        tol: largest net force [N] and torque [N·m] on any particle accepted as equilibrium.

    Raises:
        InvalidParameters: for the paper's cubic law, or a non-positive budget or tolerance.
    """
    if sim.params.law != "linear":
        raise InvalidParameters(
            f"solve_equilibrium supports law='linear' only, got {sim.params.law!r}; "
            "use method='simulate' for the paper's cubic law"
        )
    if max_iterations < 1 or not tol > 0.0:
        raise InvalidParameters(
            f"need max_iterations ≥ 1 and tol > 0, got {max_iterations!r} and {tol!r}"
        )
    # Loading (or compiling) the compiled solve is the process's, not this solve's: before t0.
    compiled = sim.kernel is not None
    kernel = sim.kernel if compiled and solve_fast.available() else None
    # So is the simulation's workspace, made at its first solve and kept (.solve_work).
    work = kernel.solve_work() if kernel is not None else None
    t0 = time.perf_counter()
    if kernel is not None:
        # Compiled end to end (:mod:`.solve_fast`): the same iterations in one call.
        found = solve_fast.solve(
            kernel.model,
            kernel.scene(sim.slot_poses, sim.obstacles),
            sim.state.p,
            sim.state.q,
            max_iterations,
            tol,
            work,
        )
        largest = max(found.max_force, found.max_torque)
        norms = (largest, found.norm_force, found.norm_torque)
        sim.set_rest_state(found.p, found.q, (found.F, found.tau), norms)
        rot_iterations, pos_iterations = found.rotation_iterations, found.position_iterations
        rot_ok, pos_ok = found.rotation_ok, found.position_ok
        max_force, max_torque = found.max_force, found.max_torque
    else:
        prob = _Problem(sim)
        q, rot_iterations, rot_ok = _solve_rotations(prob, sim.state.q.copy(), max_iterations, tol)
        p, pos_iterations, pos_ok = _solve_positions(
            prob, sim.state.p.copy(), q, max_iterations, tol
        )
        F, tau = sim.set_rest_state(p, q)
        max_force, max_torque = _max_norm(F), _max_norm(tau)
    seconds = time.perf_counter() - t0
    return SolveReport(
        iterations=rot_iterations + pos_iterations,
        rotation_iterations=rot_iterations,
        position_iterations=pos_iterations,
        converged=rot_ok and pos_ok and max(max_force, max_torque) <= tol,
        max_force=max_force,
        max_torque=max_torque,
        seconds=seconds,
    )
