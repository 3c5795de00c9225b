"""A compiled RK4 step of the particle simulation (III-B forces, III-D integration), with numba.

The numpy implementation (:mod:`.potentials`, :mod:`.integrator`) is the simple reference: a
force evaluation there is a few dozen array operations, each allocating and walking an (L, 3) or
(n, 3) array, which costs ~0.5–1 ms at n = 1,000 whatever the arithmetic. Here one call does a
whole step: the four force evaluations (pose composition, quaternion log, the law, the scatter
into the receivers), the obstacle forces, the damping, the manifold updates ``exp(h·ω) ⊗ q`` and
the final renormalisation, with scratch arrays allocated once per simulation.

Measured (bench/engine.py, the example task after a 15 cm / 90° target move, medians, on a
loaded 2-core machine): ~70 µs against ~0.9 ms per step at n = 100, ~0.4 ms against ~4 ms at
n = 1,000, ~5 ms against ~50 ms at n = 10,000. The code is scalar: ~20 ns per link and force
evaluation, four evaluations per step. LLVM does not vectorise the link loop because it would need
more run-time aliasing checks than its default limit between the many arrays it reads.

The maths is the reference's, operation for operation, so that the two agree to rounding:

- every expression keeps the reference's operand order (``(a + b) + c`` where numpy adds three
  terms left to right, ``a − c·v`` for the damping, RK4's ``((x1 + 2x2) + 2x3) + x4``, ``/ 6``);
- the scatter-add of the link forces visits each receiver's links in increasing link index, the
  order in which ``scipy.sparse`` CSR accumulates them (``y_i = 0; y_i += g_l · f_l``);
- the obstacle repulsion of a sample sums the obstacles in order, and adds it to the link force
  afterwards, as ``forces()`` does;
- no fast-math: LLVM may then neither reassociate nor contract into FMAs, so each ``+`` and ``·``
  rounds as numpy's does.
Only atan2, sin and cos differ: a Taylor series cut below rounding for small arguments, else
Cephes' rational atan written out (:func:`_log_scale`) or libm's sin and cos (:func:`_exp_scale`),
against numpy's own implementations; all are within an ulp or two of the true value, so the two
kernels agree to ~1e-15 after hundreds of steps, not bitwise (tests/unit/engine/test_fast.py
checks 1e-9).

Arguments travel in named bundles, the constant part apart from the changing ones as in
Pinocchio's Model/Data split: :class:`LinkModel` (the links and force laws of one demonstration
and its parameters), :class:`SceneArrays` (slot poses, obstacles), :class:`StateArrays` and
:class:`Accelerations` (where a step starts), :class:`Scratch` (one simulation's working arrays)
and :class:`Step` (what a step writes). Every call site names what it passes; a field is read by
name. Measured against the former positional kernel (31 arrays) in one process, interleaved:
the same states bit for bit, ~1.5 µs more per step at n = 100 (~99 against ~98 µs: the typing of
the bundles at the call), none measurable at n = 1,000 (~0.7 ms).

Compilation and caching: the kernels are compiled on first use and cached on disk
(``cache=True``) in numba's default place: ``__pycache__`` next to this file (a clean clone's
tree is writable), or, where the package directory is read only (an installed package), numba's
user-wide cache directory; ``NUMBA_CACHE_DIR`` chooses another place for the whole process, so
the project leaves it to the user (only bench/cold_start.py sets it, for the engine it starts,
to measure an empty cache). A cache entry is keyed by this file's stamp and numba's version: an
edit here compiles once again. Measured (bench/cold_start.py, a fresh engine process, loaded
2-core machine): compiling ~12 s of CPU (more wall time under load), loading the cache
~1–3 s, numba's import included. The engine compiles or loads them before it declares itself
ready (:func:`.simulation.prepare_kernels`), and ``make``'s bootstrap runs
``python -m shared.engine.warm`` when this file changes, so that no demonstration load waits for
a compilation. When no cache location works the kernels are compiled in memory for each process
(a warning says so). When numba is missing, disabled (``NUMBA_DISABLE_JIT=1``) or fails to
compile, :func:`available` returns False after logging a warning, and the simulation keeps the
numpy step.
"""

from __future__ import annotations

import functools
import logging
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from shared.jit import jit as _jit
from shared.jit import jit_inline as _jit_inline
from shared.jit import jit_restrict as _jit_restrict
from shared.jit import warmed_up

from .links import SUCCESSOR, Links
from .near import BLOCK, near_obstacles
from .params import EngineParams
from .potentials import Obstacles
from .solve_work import SolveWork

Array = NDArray[np.float64]

logger = logging.getLogger(__name__)

# The same constant as :mod:`.potentials` (not imported: numba freezes globals at compile time,
# and an explicit literal shows what the compiled code uses).
_MIN_OBSTACLE_D2 = 1e-12

# -- bundles ----------------------------------------------------------------------------------
# The kernels' arguments, named: the constant model apart from the scene and from the scratch
# data, as Pinocchio's Model and Data. Named tuples, because numba compiles them to plain structs
# (a field is read at no cost) and caches functions that take them; a structref's constructor
# is compiled anew in every process, a jitclass is not cached.


class LinkModel(NamedTuple):
    """What one demonstration and its parameters fix: the links and the force laws (III-B).

    Links in per-receiver rows (CSR): receiver i's links are ``row_link[row_ptr[i]:row_ptr[i+1]]``
    in increasing index (the reference's summation order).
    """

    source: NDArray[np.intp]  # (L,) a particle (< n) or n + a reference slot
    offset: Array  # (L, 7) the link's target pose in its source's frame [m, xyzw]
    row_ptr: NDArray[np.intp]  # (n + 1,)
    row_link: NDArray[np.intp]  # (L,)
    gain: Array  # (L,) position gain [N/m]
    gain_rot: Array  # (L,) rotation gain [N·m/rad]
    paper_law: bool  # the paper's cubic law, else linear
    k_collision: float  # obstacle gain [N·m]
    shifted: bool  # obstacle force shifted to zero at 2R, else the printed k/d
    bend: Array  # (n, 3) demonstrated second differences in the samples' frames [m]
    k_bend: float  # bending gain [N/m], 0: no bending terms
    # The link constants again in row order, one row of the array per quantity (structure of
    # arrays): link jj of the rows is row_link[jj]. The vectorised loop reads them in sequence.
    row_source: NDArray[np.intp]  # (L,) source[row_link]
    row_offset: Array  # (7, L) offset[row_link] [m, xyzw]
    row_gain: Array  # (2, L) gain[row_link], gain_rot[row_link]


class SceneArrays(NamedTuple):
    """What the scene sets: the reference slots' poses and the obstacles."""

    slots: Array  # (m, 7) reference slots, then the robot start [m, xyzw]
    obs_pos: Array  # (o, 3) obstacle centres [m]
    obs_radius: Array  # (o,) [m]
    candidate: NDArray[np.bool_]  # (n, o) whether obstacle o may act on sample i


class Poses(NamedTuple):
    """Positions (n, 3) [m] and orientations (n, 4) [xyzw] of the particles."""

    p: Array
    q: Array


class StateArrays(NamedTuple):
    """Poses, velocities (n, 3) [m/s] and world-frame angular velocities (n, 3) [rad/s]."""

    p: Array
    q: Array
    v: Array
    w: Array


class Accelerations(NamedTuple):
    """Damped accelerations (n, 3) [m/s²] and angular accelerations (n, 3) [rad/s²]."""

    a: Array
    alpha: Array


class Rates(NamedTuple):
    """What a state moves along: velocity and angular velocity for the pose, accelerations for
    them (the rates of :class:`StateArrays`)."""

    v: Array
    w: Array
    a: Array
    alpha: Array


class Wrench(NamedTuple):
    """Net force (n, 3) [N] and torque (n, 3) [N·m] on each particle."""

    F: Array
    tau: Array


class Scratch(NamedTuple):
    """One simulation's working arrays for a step (as Pinocchio's Data), all (n, 3) but
    ``stage_q`` (n, 4): an RK4 stage's state and accelerations, its forces, the running sums;
    and the link loop's ``link_poses`` (14, L) and ``link_terms`` (6, L) (:func:`_link_forces`).

    They cross into numba as four blocks (:meth:`blocks`; four arrays are typed faster than
    fourteen) and are named again inside by :func:`_scratch`.
    """

    stage_p: Array
    stage_q: Array
    stage_v: Array
    stage_w: Array
    stage_a: Array
    stage_alpha: Array
    F: Array
    tau: Array
    sum_v: Array
    sum_w: Array
    sum_a: Array
    sum_alpha: Array
    link_poses: Array
    link_terms: Array

    @staticmethod
    def blocks(n: int, links: int) -> tuple[Array, Array, Array, Array]:
        """Uninitialised scratch for ``n`` particles and ``links`` links: the (n, 3) arrays as
        one (11, n, 3) block, ``stage_q`` (n, 4), ``link_poses`` and ``link_terms``."""
        vectors = np.empty((len(Scratch._fields) - 3, n, 3))
        return vectors, np.empty((n, 4)), np.empty((14, links)), np.empty((6, links))


class Step(NamedTuple):
    """What a step writes: the new state (p, q, v, w), its conservative force and torque, and its
    damped accelerations (the next step's start); (n, 3) but ``q`` (n, 4)."""

    p: Array
    q: Array
    v: Array
    w: Array
    F: Array
    tau: Array
    a: Array
    alpha: Array

    @classmethod
    def empty(cls, n: int) -> Step:
        """New, uninitialised outputs for ``n`` particles (two allocations)."""
        block, q = np.empty((7, n, 3)), np.empty((n, 4))
        return cls(block[0], q, block[1], block[2], block[3], block[4], block[5], block[6])

    @property
    def state(self) -> StateArrays:
        """The new state."""
        return StateArrays(self.p, self.q, self.v, self.w)

    @property
    def wrench(self) -> Wrench:
        """Its conservative force and torque."""
        return Wrench(self.F, self.tau)

    @property
    def accel(self) -> Accelerations:
        """Its damped accelerations."""
        return Accelerations(self.a, self.alpha)


# -- kernels ---------------------------------------------------------------------------------

# Series of the transcendental functions for small arguments. atan2, sin and cos cost ~10 ns
# each and sit in every link and every particle of every RK4 stage, more than all the other
# arithmetic together. For a small argument the Taylor series, cut where the first dropped term is
# below 1e-19 relative, is the same function to rounding: a result within an ulp or two of libm's
# (and of numpy's). Larger arguments, rare near equilibrium, take the library functions.
_ATAN_SERIES_MAX = 0.03  # x = s/w, first dropped term x¹²/13 < 5e-20
_ATAN_SERIES_MAX2 = _ATAN_SERIES_MAX * _ATAN_SERIES_MAX
# Cephes' atan: tan(3π/8), the low bits of π/2, and the rational approximation's coefficients.
_T3P8 = 2.41421356237309504880
_MOREBITS = 6.123233995736765886130e-17
_ATAN_P0 = -8.750608600031904122785e-1
_ATAN_P1 = -1.615753718733365076637e1
_ATAN_P2 = -7.500855792314704667340e1
_ATAN_P3 = -1.228866684490136173410e2
_ATAN_P4 = -6.485021904942025371773e1
_ATAN_Q0 = 2.485846490142306297962e1
_ATAN_Q1 = 1.650270098316988542046e2
_ATAN_Q2 = 4.328810604912902668951e2
_ATAN_Q3 = 4.853903996359136964868e2
_ATAN_Q4 = 1.945506571482613964425e2
_SINCOS_SERIES_MAX = 0.03  # θ/2, first dropped terms (θ/2)¹⁰/10! and /11! < 2e-22


@_jit
def _series_log_scale(s2: float, w: float) -> float:
    """:func:`_log_scale` by the series of atan(x)/x, x = s/w, right for s < 0.03·w only: from
    s² and with one division (no square root, no second division in a link's chain)."""
    inv_w = 1.0 / w
    x2 = s2 * (inv_w * inv_w)
    # atan(x)/x = 1 − x²/3 + x⁴/5 − x⁶/7 + x⁸/9 − x¹⁰/11
    series = 1.0 - x2 * (
        1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0 - x2 * (1.0 / 9.0 - x2 * (1.0 / 11.0))))
    )
    return 2.0 * series * inv_w


@_jit
def _atan2_positive(s: float, w: float) -> float:
    """``atan2(s, w)`` [rad] for s, w ≥ 0 (not both 0) in arithmetic and selects only, so that a
    loop calling it vectorises (libm's atan2 is a call LLVM cannot vectorise).

    The rational approximation of atan on [0, 0.66] of the Cephes library (S. L. Moshier), with
    its range reduction: x = s/w, or (s − w)/(s + w) + π/4, or −w/s + π/2. Within 2 ulp of
    numpy's arctan2 over 2·10⁶ random angles in [0, π/2] (tests/unit/engine/test_fast.py)."""
    low = s <= 0.66 * w
    high = s > _T3P8 * w
    num = s if low else (-w if high else s - w)
    den = w if low else (s if high else s + w)
    base = 0.0 if low else (0.5 * np.pi if high else 0.25 * np.pi)
    extra = 0.0 if low else (_MOREBITS if high else 0.5 * _MOREBITS)
    x = num / den
    z = x * x
    p = (((_ATAN_P0 * z + _ATAN_P1) * z + _ATAN_P2) * z + _ATAN_P3) * z + _ATAN_P4
    q = ((((z + _ATAN_Q0) * z + _ATAN_Q1) * z + _ATAN_Q2) * z + _ATAN_Q3) * z + _ATAN_Q4
    return base + ((x + x * (z * p / q)) + extra)


@_jit_inline
def _log_scale(s2: float, w: float) -> float:
    """``angle / s`` with ``angle = 2·atan2(s, w)``, for the squared norm ``s2 = s²`` of a unit
    quaternion's vector part and its ``w`` ≥ 0 (:func:`.pose.quat_log`); 2/w at s = 0, as there.

    The series of atan(x)/x, x = s/w, below x = 0.03 (nearly every link near a rest state), and
    :func:`_atan2_positive` above; without a branch, for the link loops that are to vectorise:
    both are computed and a select keeps one (the general one is nan at s = 0, where the series
    is kept)."""
    series = _series_log_scale(s2, w)
    s = np.sqrt(s2)
    general = (2.0 * _atan2_positive(s, w)) / s
    return series if s2 < _ATAN_SERIES_MAX2 * (w * w) else general


@_jit
def _exp_scale(theta: float) -> tuple[float, float]:
    """``(sin(θ/2)/θ, cos(θ/2))`` of a rotation angle θ ≥ 0 [rad] (:func:`.pose.quat_exp`)."""
    half = 0.5 * theta
    if half < _SINCOS_SERIES_MAX:
        h2 = half * half
        # sin(x)/(2x) = ½(1 − x²/3! + x⁴/5! − x⁶/7! + x⁸/9!), cos(x) = 1 − x²/2! + … + x⁸/8!
        k = 0.5 * (
            1.0
            - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0 - h2 * (1.0 / 362880.0))))
        )
        c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0 - h2 * (1.0 / 40320.0))))
        return k, c
    return np.sin(half) / theta, np.cos(half)


# The link loop in three passes, so that its arithmetic runs on vectors (AVX2: four links at a
# time). In one loop over receivers and their links, LLVM vectorises nothing: each link reads
# its source through an index, and the per-receiver sums are chains. So: (1) gather each link's
# source and receiver poses into a structure of arrays in row order; (2) compute every link's
# force and torque terms in a loop of independent iterations over those arrays, compiled with
# its arrays declared non-overlapping (shared.jit.jit_restrict: without it LLVM gives up on the
# overlap checks that two dozen streams would need); (3) sum each receiver's terms in row order,
# the reference's order. The rotation error's logarithm is branch-free (_log_scale), its
# atan written out: libm's is a call, which no loop around it can vectorise. Measured at
# n = 1,000 (docs/performance.md, "RK4 simulation"): the link forces 62 → 42 µs (the gather
# 17 µs, the terms 20 µs, the sums 5 µs), the RK4 step 339 → 265 µs.


@_jit
def _gather_link_poses(model: LinkModel, slots: Array, at: Poses, poses: Array) -> None:
    """``poses`` (14, L) in row order: the source pose (p, q: rows 0–6; a particle or a
    reference slot), the receiver's position (7–9) and its inverse orientation, the conjugate
    (10–13)."""
    p, q, source = at.p, at.q, model.row_source
    n = p.shape[0]
    for i in range(n):
        for jj in range(model.row_ptr[i], model.row_ptr[i + 1]):
            j = source[jj]
            if j < n:
                poses[0, jj], poses[1, jj], poses[2, jj] = p[j, 0], p[j, 1], p[j, 2]
                poses[3, jj], poses[4, jj] = q[j, 0], q[j, 1]
                poses[5, jj], poses[6, jj] = q[j, 2], q[j, 3]
            else:
                for c in range(7):
                    poses[c, jj] = slots[j - n, c]
            poses[7, jj], poses[8, jj], poses[9, jj] = p[i, 0], p[i, 1], p[i, 2]
            # q_i⁻¹: the conjugate (the reference multiplies by [-1, -1, -1, 1], an exact negation).
            poses[10, jj], poses[11, jj] = -q[i, 0], -q[i, 1]
            poses[12, jj], poses[13, jj] = -q[i, 2], q[i, 3]


@_jit_inline
def _link_error(poses: Array, offset: Array, jj: int) -> tuple[float, float, float, float, float,
                                                                float, float]:  # fmt: skip
    """Link jj's position error ``e = p_t − p_i`` [m] and ``d = q_t ⊗ q_i⁻¹`` on the shortest
    arc (w ≥ 0), the target ``t = t_src · offset`` (``poses`` and ``offset`` in row order)."""
    apx, apy, apz = poses[0, jj], poses[1, jj], poses[2, jj]
    ax, ay, az, aw = poses[3, jj], poses[4, jj], poses[5, jj], poses[6, jj]
    cx, cy, cz, cw = poses[10, jj], poses[11, jj], poses[12, jj], poses[13, jj]
    bvx, bvy, bvz = offset[0, jj], offset[1, jj], offset[2, jj]
    bx, by, bz, bw = offset[3, jj], offset[4, jj], offset[5, jj], offset[6, jj]
    # quat_rotate(a, b_p) = v + w·t + u × t with t = 2·(u × v).
    t1 = 2.0 * (ay * bvz - az * bvy)
    t2 = 2.0 * (az * bvx - ax * bvz)
    t3 = 2.0 * (ax * bvy - ay * bvx)
    ex = apx + ((bvx + aw * t1) + (ay * t3 - az * t2)) - poses[7, jj]
    ey = apy + ((bvy + aw * t2) + (az * t1 - ax * t3)) - poses[8, jj]
    ez = apz + ((bvz + aw * t3) + (ax * t2 - ay * t1)) - poses[9, jj]
    dx, dy, dz, dw = _link_rotation(ax, ay, az, aw, bx, by, bz, bw, cx, cy, cz, cw)
    return ex, ey, ez, dx, dy, dz, dw


@_jit_inline
def _link_rotation(
    ax: float, ay: float, az: float, aw: float, bx: float, by: float, bz: float, bw: float,
    cx: float, cy: float, cz: float, cw: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    """``d = (q_a ⊗ q_b) ⊗ q_c`` on the shortest arc (w ≥ 0): a link's rotation error before
    its logarithm, with q_a the source's orientation, q_b the offset's and q_c the receiver's
    inverse. The sign is a select, not a branch, for the vectorised loops that call it."""
    qx = aw * bx + ax * bw + ay * bz - az * by
    qy = aw * by - ax * bz + ay * bw + az * bx
    qz = aw * bz + ax * by - ay * bx + az * bw
    qw = aw * bw - ax * bx - ay * by - az * bz
    dx = qw * cx + qx * cw + qy * cz - qz * cy
    dy = qw * cy - qx * cz + qy * cw + qz * cx
    dz = qw * cz + qx * cy - qy * cx + qz * cw
    dw = qw * cw - qx * cx - qy * cy - qz * cz
    # log on the shortest arc: q and −q are one rotation, take w ≥ 0.
    sign = 1.0 if dw >= 0.0 else -1.0
    return sign * dx, sign * dy, sign * dz, sign * dw


@_jit_inline
def _link_terms_of(
    ex: float, ey: float, ez: float, rx: float, ry: float, rz: float, g: float, gr: float,
    paper_law: bool,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """``g·f(e)`` and ``g_rot·f(r)``: f the identity (linear law) or ``|x|²·x`` (the paper's)."""
    if paper_law:
        m = (ex * ex + ey * ey) + ez * ez
        ex, ey, ez = m * ex, m * ey, m * ez
        m = (rx * rx + ry * ry) + rz * rz
        rx, ry, rz = m * rx, m * ry, m * rz
    return g * ex, g * ey, g * ez, gr * rx, gr * ry, gr * rz


@_jit_restrict
def _link_terms(poses: Array, offset: Array, gains: Array, paper_law: bool, terms: Array) -> None:
    """Every link's force and torque terms (rows 0–2, 3–5 of ``terms`` (6, L), row order) from
    ``poses`` (:func:`_gather_link_poses`) and the row-ordered offsets and gains."""
    for jj in range(poses.shape[1]):
        ex, ey, ez, dx, dy, dz, dw = _link_error(poses, offset, jj)
        scale = _log_scale((dx * dx + dy * dy) + dz * dz, dw)
        fx, fy, fz, tx, ty, tz = _link_terms_of(
            ex, ey, ez, dx * scale, dy * scale, dz * scale, gains[0, jj], gains[1, jj], paper_law
        )
        terms[0, jj], terms[1, jj], terms[2, jj] = fx, fy, fz
        terms[3, jj], terms[4, jj], terms[5, jj] = tx, ty, tz


@_jit
def _link_forces(
    model: LinkModel, slots: Array, at: Poses, out: Wrench, poses: Array, terms: Array
) -> None:
    """Net link force ``out.F`` (n, 3) [N] and torque ``out.tau`` (n, 3) [N·m] at poses ``at``
    (III-B), the reference slots at ``slots`` (m, 7); ``poses`` (14, L) and ``terms`` (6, L)
    the scratch of the passes above.

    For each receiver i, its links l in increasing index: target ``t = t_src · offset_l``,
    ``e = p_t − p_i``, ``r = log(q_t ⊗ q_i⁻¹)`` on the shortest arc, ``F_i += g_l · f(e)``,
    ``tau_i += g_rot_l · f(r)``. Sources ``≥ n`` are reference slots (rows of ``slots``).
    """
    _gather_link_poses(model, slots, at, poses)
    _link_terms(poses, model.row_offset, model.row_gain, model.paper_law, terms)
    F, tau = out.F, out.tau
    for i in range(F.shape[0]):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        for jj in range(model.row_ptr[i], model.row_ptr[i + 1]):
            fx += terms[0, jj]
            fy += terms[1, jj]
            fz += terms[2, jj]
            tx += terms[3, jj]
            ty += terms[4, jj]
            tz += terms[5, jj]
        F[i, 0] = fx
        F[i, 1] = fy
        F[i, 2] = fz
        tau[i, 0] = tx
        tau[i, 1] = ty
        tau[i, 2] = tz


@_jit
def _add_obstacle_forces(
    model: LinkModel, scene: SceneArrays, p: Array, F: Array, with_energy: bool
) -> tuple[float, bool]:
    """Add the repulsion of the obstacles acting on each sample now (III-B, III-C) to ``F``;
    return their potential Σφ_c [J] (0 unless ``with_energy``: the direct solve's line search
    needs it, the RK4 step does not) and whether any acts (the solve's Newton system).

    Magnitude ``k/d`` (printed) or ``k·(1/d − 1/(2R))`` (shifted) while ``d < 2R``, as
    :func:`.potentials.obstacle_forces`; the per-sample sum is formed first, then added, as there.
    ``φ_c = k·log(2R/d)``, plus ``k·(d/(2R) − 1)`` for the shifted law (both 0 at d = 2R). The
    pairs are tested only for the obstacles near each run of samples (:mod:`.near`).
    """
    obs_pos, obs_radius, candidate = scene.obs_pos, scene.obs_radius, scene.candidate
    k_collision = model.k_collision
    m = obs_pos.shape[0]
    if m == 0 or k_collision == 0.0:
        return 0.0, False
    n = p.shape[0]
    near = np.empty(m, dtype=np.bool_)
    energy = 0.0
    acting = False
    for start in range(0, n, BLOCK):
        stop = min(start + BLOCK, n)
        if not near_obstacles(p, start, stop, obs_pos, obs_radius, near):
            continue  # no obstacle acts on these samples: their sums would be 0
        for i in range(start, stop):
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for o in range(m):
                if not near[o]:
                    continue
                dx = p[i, 0] - obs_pos[o, 0]
                dy = p[i, 1] - obs_pos[o, 1]
                dz = p[i, 2] - obs_pos[o, 2]
                d2 = max((dx * dx + dy * dy) + dz * dz, _MIN_OBSTACLE_D2)
                cutoff = 2.0 * obs_radius[o]
                if candidate[i, o] and d2 < cutoff * cutoff:
                    acting = True
                    scale = k_collision / d2
                    if model.shifted:
                        scale = scale - k_collision / (np.sqrt(d2) * cutoff)
                    if with_energy:
                        ratio = np.sqrt(d2) / cutoff
                        phi = -np.log(ratio)
                        if model.shifted:
                            phi = phi + ratio - 1.0
                        energy += k_collision * phi
                    sx += dx * scale
                    sy += dy * scale
                    sz += dz * scale
            F[i, 0] = F[i, 0] + sx
            F[i, 1] = F[i, 1] + sy
            F[i, 2] = F[i, 2] + sz
    return energy, acting


@_jit
def _bend_force(model: LinkModel, at: Poses, c: int) -> tuple[float, float, float]:
    """``k_bend·f(ℓ_c)`` of interior sample c, ``ℓ_c = (p_{c−1} + p_{c+1})/2 − p_c − R(q_c)·δ_c``
    (:func:`.potentials.bend_errors`)."""
    p, q, bend = at.p, at.q, model.bend
    ax, ay, az, aw = q[c, 0], q[c, 1], q[c, 2], q[c, 3]
    vx, vy, vz = bend[c, 0], bend[c, 1], bend[c, 2]
    t1 = 2.0 * (ay * vz - az * vy)
    t2 = 2.0 * (az * vx - ax * vz)
    t3 = 2.0 * (ax * vy - ay * vx)
    rx = (vx + aw * t1) + (ay * t3 - az * t2)
    ry = (vy + aw * t2) + (az * t1 - ax * t3)
    rz = (vz + aw * t3) + (ax * t2 - ay * t1)
    lx = (0.5 * (p[c - 1, 0] + p[c + 1, 0]) - p[c, 0]) - rx
    ly = (0.5 * (p[c - 1, 1] + p[c + 1, 1]) - p[c, 1]) - ry
    lz = (0.5 * (p[c - 1, 2] + p[c + 1, 2]) - p[c, 2]) - rz
    if model.paper_law:
        m = (lx * lx + ly * ly) + lz * lz
        lx, ly, lz = m * lx, m * ly, m * lz
    k = model.k_bend
    return k * lx, k * ly, k * lz


@_jit
def _add_bend_forces(model: LinkModel, at: Poses, F: Array) -> None:
    """Add the bending forces to ``F``: ``F_i += f_i − ½·f_{i+1} − ½·f_{i−1}`` over the interior
    terms that exist, in :func:`.potentials.bend_forces`' order, each sample's sum formed first."""
    n = at.p.shape[0]
    if model.k_bend == 0.0 or n < 3:
        return
    for i in range(n):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        if 1 <= i <= n - 2:
            fx, fy, fz = _bend_force(model, at, i)
            sx, sy, sz = sx + fx, sy + fy, sz + fz
        if i + 1 <= n - 2:
            fx, fy, fz = _bend_force(model, at, i + 1)
            sx, sy, sz = sx - 0.5 * fx, sy - 0.5 * fy, sz - 0.5 * fz
        if i - 1 >= 1:
            fx, fy, fz = _bend_force(model, at, i - 1)
            sx, sy, sz = sx - 0.5 * fx, sy - 0.5 * fy, sz - 0.5 * fz
        F[i, 0] = F[i, 0] + sx
        F[i, 1] = F[i, 1] + sy
        F[i, 2] = F[i, 2] + sz


@_jit
def _forces(
    model: LinkModel, scene: SceneArrays, at: Poses, out: Wrench, link_poses: Array,
    link_terms: Array,
) -> None:  # fmt: skip
    """Conservative force and torque (no damping) at poses ``at``: links, bending, obstacles
    (``link_poses``, ``link_terms``: the link loop's scratch, :class:`Scratch`)."""
    _link_forces(model, scene.slots, at, out, link_poses, link_terms)
    _add_bend_forces(model, at, out.F)
    _add_obstacle_forces(model, scene, at.p, out.F, False)


@_jit
def _advance(start: StateArrays, h: float, rate: Rates, out: StateArrays) -> None:
    """The state ``h`` [s] on from ``start`` along ``rate``: ``p + h·v``, ``exp(h·ω) ⊗ q``
    (world-frame ω, left), ``v + h·a``, ``ω + h·α`` (III-D)."""
    p, q, v, w = start.p, start.q, start.v, start.w
    for i in range(p.shape[0]):
        for c in range(3):
            out.p[i, c] = p[i, c] + h * rate.v[i, c]
        # quat_exp(h·ω), with sin(θ/2)/θ → 1/2 − θ²/48 near 0.
        x = h * rate.w[i, 0]
        y = h * rate.w[i, 1]
        z = h * rate.w[i, 2]
        k, aw = _exp_scale(np.sqrt((x * x + y * y) + z * z))
        ax, ay, az = x * k, y * k, z * k
        bx, by, bz, bw = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        out.q[i, 0] = aw * bx + ax * bw + ay * bz - az * by
        out.q[i, 1] = aw * by - ax * bz + ay * bw + az * bx
        out.q[i, 2] = aw * bz + ax * by - ay * bx + az * bw
        out.q[i, 3] = aw * bw - ax * bx - ay * by - az * bz
        for c in range(3):
            out.v[i, c] = v[i, c] + h * rate.a[i, c]
            out.w[i, c] = w[i, c] + h * rate.alpha[i, c]


@_jit
def _damped(wrench: Wrench, v: Array, w: Array, c: float, out: Accelerations) -> None:
    """Accelerations ``F − c·v``, ``τ − c·ω``: the drag opposes the velocities (III-B; unit mass
    and inertia). Flat loops over the (n, 3) buffers: no 2-D index arithmetic."""
    f, t, vf, wf = wrench.F.reshape(-1), wrench.tau.reshape(-1), v.reshape(-1), w.reshape(-1)
    af, bf = out.a.reshape(-1), out.alpha.reshape(-1)
    for k in range(f.size):
        af[k] = f[k] - c * vf[k]
    for k in range(t.size):
        bf[k] = t[k] - c * wf[k]


@_jit
def _copy(dst: Array, src: Array) -> None:
    """``dst[:] = src`` for two arrays of one shape, as a flat loop: numba's slice assignment
    also compiles the formatting of its shape-mismatch message: ~8 s of CPU, 40 % of a cold
    start."""
    d, x = dst.reshape(-1), src.reshape(-1)
    for k in range(d.size):
        d[k] = x[k]


@_jit
def _accumulate(acc: Array, x: Array, weight: float) -> None:
    """``acc ← acc + weight·x`` elementwise (RK4's running weighted sum)."""
    af, xf = acc.reshape(-1), x.reshape(-1)
    for k in range(af.size):
        af[k] = af[k] + weight * xf[k]


@_jit
def _rk4(
    model: LinkModel,
    scene: SceneArrays,
    start: StateArrays,
    accel: Accelerations,
    dt: float,
    damping: float,
    scratch: Scratch,
    out: Step,
) -> tuple[float, float, float]:
    """One classic RK4 step of ``dt`` [s] from ``start`` with accelerations ``accel`` there
    (III-D, as :func:`.integrator.rk4_step`), then the forces at the new state.

    Writes ``out``: the new state, its conservative force/torque and its damped accelerations
    (the next step's k1). Returns the stop test's inputs: the largest per-sample |F| or |τ|, and
    the Frobenius norms ‖F‖, ‖τ‖ [N, N·m].
    """
    n = start.p.shape[0]
    stage = StateArrays(p=scratch.stage_p, q=scratch.stage_q, v=scratch.stage_v, w=scratch.stage_w)
    stage_accel = Accelerations(a=scratch.stage_a, alpha=scratch.stage_alpha)
    # A stage's rates: its own velocities and accelerations.
    stage_rate = Rates(v=stage.v, w=stage.w, a=stage_accel.a, alpha=stage_accel.alpha)
    wrench = Wrench(F=scratch.F, tau=scratch.tau)
    link_poses, link_terms = scratch.link_poses, scratch.link_terms
    # Running sums in RK4's order ((x1 + 2·x2) + 2·x3) + x4, started from stage 1.
    sums = Rates(v=scratch.sum_v, w=scratch.sum_w, a=scratch.sum_a, alpha=scratch.sum_alpha)
    _copy(sums.v, start.v)
    _copy(sums.w, start.w)
    _copy(sums.a, accel.a)
    _copy(sums.alpha, accel.alpha)
    # Stages 2 and 3 from the step's start along the previous stage's rates, stage 4 a full step.
    # The stage velocities may overwrite the rates they are computed from: _advance reads a
    # particle's rates before it writes that particle's velocities.
    half = 0.5 * dt
    _advance(start, half, Rates(v=start.v, w=start.w, a=accel.a, alpha=accel.alpha), stage)
    for k in range(3):
        if k > 0:
            _advance(start, dt if k == 2 else half, stage_rate, stage)
        _forces(model, scene, Poses(p=stage.p, q=stage.q), wrench, link_poses, link_terms)
        _damped(wrench, stage.v, stage.w, damping, stage_accel)
        weight = 1.0 if k == 2 else 2.0
        _accumulate(sums.v, stage.v, weight)
        _accumulate(sums.w, stage.w, weight)
        _accumulate(sums.a, stage_accel.a, weight)
        _accumulate(sums.alpha, stage_accel.alpha, weight)
    for acc in (sums.v, sums.w, sums.a, sums.alpha):
        flat = acc.reshape(-1)
        for k in range(flat.size):
            flat[k] = flat[k] / 6.0
    new = StateArrays(p=out.p, q=out.q, v=out.v, w=out.w)
    _advance(start, dt, sums, new)
    # Renormalise: the products of unit quaternions drift off unit length by rounding.
    out_q = new.q
    for i in range(n):
        norm = np.sqrt(
            ((out_q[i, 0] * out_q[i, 0] + out_q[i, 1] * out_q[i, 1]) + out_q[i, 2] * out_q[i, 2])
            + out_q[i, 3] * out_q[i, 3]
        )
        for c in range(4):
            out_q[i, c] = out_q[i, c] / norm
    wrench_new = Wrench(F=out.F, tau=out.tau)
    _forces(model, scene, Poses(p=new.p, q=new.q), wrench_new, link_poses, link_terms)
    _damped(wrench_new, new.v, new.w, damping, Accelerations(a=out.a, alpha=out.alpha))
    largest = 0.0
    sum_f = 0.0
    sum_t = 0.0
    F, tau = out.F, out.tau
    for i in range(n):
        fx, fy, fz = F[i, 0], F[i, 1], F[i, 2]
        tx, ty, tz = tau[i, 0], tau[i, 1], tau[i, 2]
        f2 = (fx * fx + fy * fy) + fz * fz
        t2 = (tx * tx + ty * ty) + tz * tz
        largest = max(largest, f2, t2)
        sum_f += f2
        sum_t += t2
    return np.sqrt(largest), np.sqrt(sum_f), np.sqrt(sum_t)


@_jit
def _scratch(vectors: Array, stage_q: Array, link_poses: Array, link_terms: Array) -> Scratch:
    """Named views of :meth:`Scratch.blocks` (any rows will do, as long as each is used once)."""
    return Scratch(
        stage_p=vectors[0],
        stage_q=stage_q,
        stage_v=vectors[1],
        stage_w=vectors[2],
        stage_a=vectors[3],
        stage_alpha=vectors[4],
        F=vectors[5],
        tau=vectors[6],
        sum_v=vectors[7],
        sum_w=vectors[8],
        sum_a=vectors[9],
        sum_alpha=vectors[10],
        link_poses=link_poses,
        link_terms=link_terms,
    )


# -- entry points: plain tuples in, bundles inside ---------------------------------------------
# Across the boundary numba types a plain tuple of arrays in C but a named tuple in Python (~20 µs
# per step here), and an array made inside costs ~2 µs to hand out: so the entry points take each
# bundle as ``tuple(bundle)`` and name it again at once with the bundle's own constructor (no
# argument is matched by position by hand), and the caller allocates the outputs.


@_jit
def _rk4_step(
    model: tuple[Any, ...],
    scene: tuple[Any, ...],
    start: tuple[Any, ...],
    accel: tuple[Any, ...],
    dt: float,
    damping: float,
    scratch: tuple[Array, Array, Array, Array],
    out: tuple[Any, ...],
) -> tuple[float, float, float]:
    """:func:`_rk4` from plain tuples of :class:`LinkModel`, :class:`SceneArrays`,
    :class:`StateArrays`, :class:`Accelerations` and :class:`Step`, and the two blocks of
    :meth:`Scratch.blocks`."""
    return _rk4(
        LinkModel(*model),
        SceneArrays(*scene),
        StateArrays(*start),
        Accelerations(*accel),
        dt,
        damping,
        _scratch(scratch[0], scratch[1], scratch[2], scratch[3]),
        Step(*out),
    )


@_jit
def _forces_at(
    model: tuple[Any, ...], scene: tuple[Any, ...], at: tuple[Any, ...]
) -> tuple[Array, Array]:
    """:func:`_forces` at new arrays, from plain tuples of :class:`LinkModel`,
    :class:`SceneArrays` and :class:`Poses`."""
    n = at[0].shape[0]
    links = LinkModel(*model)
    out = Wrench(F=np.empty((n, 3)), tau=np.empty((n, 3)))
    count = links.source.shape[0]
    _forces(links, SceneArrays(*scene), Poses(*at), out, np.empty((14, count)),
            np.empty((6, count)))  # fmt: skip
    return out.F, out.tau


# -- Python side -----------------------------------------------------------------------------


def _kernel_array(x: NDArray[Any], dtype: type = np.float64) -> NDArray[Any]:
    """``x`` itself when it is C-contiguous, writeable and of ``dtype``, else such a copy.

    numba compiles one version of a kernel per array type, and layout and read-only-ness are part
    of the type: a Fortran-ordered or read-only (e.g. decoded from a message) array would trigger a
    compilation of seconds in the middle of the online loop, instead of a copy of microseconds.
    """
    if x.dtype == dtype and x.flags.c_contiguous and x.flags.writeable:
        return x
    return np.array(x, dtype=dtype, order="C")


#: What :meth:`FastKernel.step` returns: what the step wrote, the largest per-sample |F| or |τ|,
#: and ‖F‖, ‖τ‖.
StepResult = tuple[Step, float, float, float]


def link_model(links: Links, params: EngineParams) -> LinkModel:
    """The kernels' model of ``links`` under ``params``."""
    return _link_model(links.n, links.receiver, links.source, links.offset, links.kind == SUCCESSOR,
                       links.psi, params, links.bend)  # fmt: skip


def _link_model(
    n: int,
    receiver: NDArray[np.intp],
    source: NDArray[np.intp],
    offset: Array,
    is_successor: NDArray[np.bool_],
    psi: Array,
    params: EngineParams,
    bend: Array,
) -> LinkModel:
    """The links (see :class:`~.links.Links`) reordered once into per-receiver rows (CSR, links
    in increasing index within a row: the reference's summation order), the gains computed with
    the reference's expressions (the same values to the bit)."""
    counts = np.bincount(receiver, minlength=n)
    row_link = np.argsort(receiver, kind="stable").astype(np.intp)
    gain = _kernel_array(np.where(is_successor, params.k_shape, params.k_ref * psi))
    gain_rot = _kernel_array(np.where(is_successor, params.k_shape_rot, params.k_ref_rot * psi))
    return LinkModel(
        source=_kernel_array(source, dtype=np.intp),
        offset=_kernel_array(offset),
        row_ptr=np.concatenate(([0], np.cumsum(counts))).astype(np.intp),
        row_link=row_link,
        gain=gain,
        gain_rot=gain_rot,
        paper_law=params.law == "paper",
        k_collision=float(params.k_collision),
        shifted=params.collision_law == "shifted",
        bend=_kernel_array(bend),
        k_bend=float(params.k_bend),
        row_source=_kernel_array(np.asarray(source)[row_link], dtype=np.intp),
        row_offset=np.ascontiguousarray(np.asarray(offset, dtype=np.float64)[row_link].T),
        row_gain=np.ascontiguousarray(np.stack((gain[row_link], gain_rot[row_link]))),
    )


def scene_arrays(slots: Array, obstacles: Obstacles) -> SceneArrays:
    """Contiguous, writeable arrays of the slot poses (m, 7) and the scene's obstacles."""
    return SceneArrays(
        slots=_kernel_array(slots),
        obs_pos=_kernel_array(obstacles.positions).reshape(-1, 3),
        obs_radius=_kernel_array(obstacles.radii),
        candidate=_kernel_array(obstacles.candidate, dtype=np.bool_),
    )


class FastKernel:
    """The compiled step for one demonstration's links and parameters (III-B, III-D).

    Holds the constant :class:`LinkModel`, one :class:`Scratch` and, from the first direct
    solve on, that solve's working arrays (:meth:`solve_work`); the scene's arrays are made again
    only when the simulation hands over other slots or obstacles.
    """

    def __init__(self, links: Links, params: EngineParams) -> None:
        self.model = link_model(links, params)
        self.scratch = Scratch.blocks(links.n, links.receiver.size)
        self._solve_work: SolveWork | None = None
        # The plain tuple handed to the entry points (see there), made once.
        self._model = tuple(self.model)
        self._scene_of: tuple[Array, Obstacles, tuple[Any, ...]] | None = None

    def scene(self, slots: Array, obstacles: Obstacles) -> tuple[Any, ...]:
        """The plain :class:`SceneArrays` tuple, made again only for another slots array or
        obstacles object: the simulation replaces them with the scene, never changes them."""
        known = self._scene_of
        if known is None or known[0] is not slots or known[1] is not obstacles:
            known = self._scene_of = (slots, obstacles, tuple(scene_arrays(slots, obstacles)))
        return known[2]

    def solve_work(self) -> SolveWork:
        """The direct solve's working arrays for this demonstration's links (:mod:`.solve_work`),
        made at the first call and kept (~0.7 MB at n = 1,000, ~70 MB at n = 100,000)."""
        if self._solve_work is None:
            model = self.model
            self._solve_work = SolveWork.for_links(model.row_ptr, model.row_source, model.k_bend)
        return self._solve_work

    def forces(self, p: Array, q: Array, slots: Array, obstacles: Obstacles) -> Wrench:
        """Conservative force and torque (n, 3) at (p, q), as ``ParticleSimulation.forces``."""
        at = Poses(p=_kernel_array(p), q=_kernel_array(q))
        return Wrench._make(_forces_at(self._model, self.scene(slots, obstacles), tuple(at)))

    def step(
        self,
        state: tuple[Array, Array, Array, Array],
        accel: tuple[Array, Array],
        dt: float,
        damping: float,
        slots: Array,
        obstacles: Obstacles,
    ) -> StepResult:
        """One RK4 step from ``state`` (p, q, v, w) with accelerations ``accel`` (a, α) there: the
        new state, its forces, its damped accelerations, and the largest per-sample |F| or |τ|
        with the norms ‖F‖, ‖τ‖ (for the stop test). The returned arrays are new."""
        # Fresh outputs: a State handed out earlier must not change under its holder.
        out = Step.empty(state[0].shape[0])
        largest, norm_f, norm_t = _rk4_step(
            self._model,
            self.scene(slots, obstacles),
            tuple(map(_kernel_array, state)),  # a StateArrays in the kernel
            tuple(map(_kernel_array, accel)),  # Accelerations
            float(dt),
            float(damping),
            self.scratch,
            tuple(out),
        )
        return out, largest, norm_f, norm_t


def _warm_up() -> None:
    """Compile (or load from the cache) every kernel on a two-particle problem, its arguments
    built by the functions that build real calls' (so of the same types), and check the result
    is finite."""
    p = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    q = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]])
    zeros = np.zeros((2, 3))
    offset = np.array([[0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], [-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                       [0.0, -0.04, 0.0, 0.0, 0.0, 0.0, 1.0]])  # fmt: skip
    scene = scene_arrays(
        np.array([[0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 1.0]]),
        Obstacles(
            positions=np.array([[0.0, -0.02, 0.0]]),
            radii=np.array([0.02]),
            candidate=np.ones((2, 1), dtype=np.bool_),
        ),
    )
    for law in ("linear", "paper"):
        params = EngineParams(law=law, k_collision=0.02)
        receiver, source = np.array([0, 1, 0], dtype=np.intp), np.array([1, 0, 2], dtype=np.intp)
        successor = np.array([True, True, False])
        model = _link_model(2, receiver, source, offset, successor, np.ones(3), params,
                            np.zeros((2, 3)))  # fmt: skip
        out = Step.empty(2)
        norms = _rk4_step(
            tuple(model), tuple(scene), (p, q, zeros, zeros), (zeros, zeros), 0.01, 1.0,
            Scratch.blocks(2, 3), tuple(out),
        )  # fmt: skip
        forces = _forces_at(tuple(model), tuple(scene), (p, q))
        arrays = (*out, *forces)
        if not (all(np.all(np.isfinite(x)) for x in arrays) and np.all(np.isfinite(norms))):
            raise FloatingPointError("the compiled step gave a non-finite result")


@functools.cache
def available() -> bool:
    """Whether the compiled kernel can be used here; compiles it on the first call (seconds,
    once per machine thanks to the cache). Logs a warning and returns False when not."""
    return warmed_up(_warm_up, logger, "using the numpy step")


def compiled_versions() -> int:
    """How many argument-type versions of the step kernel this process has compiled or loaded
    (1 in normal use; a diagnostic for unexpected recompilations)."""
    return len(getattr(_rk4_step, "signatures", ()))
