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
Only atan2, sin and cos differ: libm's or a Taylor series cut below rounding for small arguments
(:func:`_log_scale`, :func:`_exp_scale`), against numpy's own implementations; both are within an
ulp or two of the true value, so the two kernels agree to ~1e-15 after hundreds of steps, not
bitwise (tests/engine/test_fast.py checks 1e-9).

Compilation and caching: the kernels are compiled on first use (a few seconds) and cached on disk
(``cache=True``), next to this file in ``__pycache__`` or, where the package directory is read
only, in numba's user-wide cache directory; ``NUMBA_CACHE_DIR`` chooses another place. When no
cache location works the kernels are compiled in memory for each process (a warning says so).
When numba is missing, disabled (``NUMBA_DISABLE_JIT=1``) or fails to compile, :func:`available`
returns False after logging a warning, and the simulation keeps the numpy step.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .links import SUCCESSOR, Links
from .params import EngineParams
from .potentials import Obstacles

Array = NDArray[np.float64]
_F = TypeVar("_F", bound=Callable[..., Any])

logger = logging.getLogger(__name__)

# The same constants as :mod:`.pose` and :mod:`.potentials` (not imported: numba freezes globals
# at compile time, and an explicit literal shows what the compiled code uses).
_SMALL_ANGLE = 1e-8
_MIN_OBSTACLE_D2 = 1e-12

try:
    import numba

    _NUMBA_IMPORT_ERROR: str | None = None
except Exception as exc:  # pragma: no cover - numba is a pinned dependency
    numba = None  # type: ignore[assignment]
    _NUMBA_IMPORT_ERROR = f"{type(exc).__name__}: {exc}"


def _jit(func: _F) -> _F:
    """``numba.njit`` with the disk cache when a cache location is usable, without it otherwise.

    ``error_model="numpy"``: a division by zero gives inf/nan as in numpy instead of raising,
    which also spares the compiled code a zero test per division.
    """
    if numba is None:
        return func
    options: dict[str, Any] = {"fastmath": False, "error_model": "numpy", "nogil": True}
    try:
        return numba.njit(cache=True, **options)(func)  # type: ignore[no-any-return]
    except RuntimeError as exc:
        # numba raises at decoration when neither __pycache__ nor the user-wide cache directory
        # can be written (read-only installs, no home directory).
        logger.warning("numba cache unavailable (%s); compiling in memory (NUMBA_CACHE_DIR)", exc)
        return numba.njit(cache=False, **options)(func)  # type: ignore[no-any-return]


# -- kernels ---------------------------------------------------------------------------------

# Series of the transcendental functions for small arguments. atan2, sin and cos cost ~10 ns
# each and sit in every link and every particle of every RK4 stage, more than all the other
# arithmetic together. For a small argument the Taylor series, cut where the first dropped term is
# below 1e-19 relative, is the same function to rounding: a result within an ulp or two of libm's
# (and of numpy's). Larger arguments, rare near equilibrium, take the library functions.
_ATAN_SERIES_MAX = 0.03  # x = s/w, first dropped term x¹²/13 < 5e-20
_SINCOS_SERIES_MAX = 0.03  # θ/2, first dropped terms (θ/2)¹⁰/10! and /11! < 2e-22


@_jit
def _log_scale(s: float, w: float) -> float:
    """``angle / s`` with ``angle = 2·atan2(s, w)``, for the vector part's norm ``s`` ≥ 0 and
    ``w`` ≥ 0 of a unit quaternion (:func:`.pose.quat_log`); ``2/w`` below 1e-8 as there."""
    if s <= _SMALL_ANGLE:
        return 2.0 / w
    if s < _ATAN_SERIES_MAX * w:
        x = s / w
        x2 = x * x
        # atan(x)/x = 1 − x²/3 + x⁴/5 − x⁶/7 + x⁸/9 − x¹⁰/11
        series = 1.0 - x2 * (
            1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0 - x2 * (1.0 / 9.0 - x2 * (1.0 / 11.0))))
        )
        return 2.0 * series / w
    return float((2.0 * np.arctan2(s, w)) / s)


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


@_jit
def _link_forces(
    p: Array,
    q: Array,
    slots: Array,
    source: NDArray[np.intp],
    offset: Array,
    row_ptr: NDArray[np.intp],
    row_link: NDArray[np.intp],
    gain: Array,
    gain_rot: Array,
    paper_law: bool,
    F: Array,
    tau: Array,
) -> None:
    """Net link force ``F`` (n, 3) [N] and torque ``tau`` (n, 3) [N·m] at poses (p, q) (III-B).

    For each receiver i, its links l in increasing index: target ``t = t_src · offset_l``,
    ``e = p_t − p_i``, ``r = log(q_t ⊗ q_i⁻¹)`` on the shortest arc, ``F_i += g_l · f(e)``,
    ``tau_i += g_rot_l · f(r)``. Sources ``≥ n`` are reference slots (rows of ``slots``).
    """
    n = p.shape[0]
    for i in range(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        pix = p[i, 0]
        piy = p[i, 1]
        piz = p[i, 2]
        # q_i⁻¹: the conjugate (the reference multiplies by [-1, -1, -1, 1], an exact negation).
        cx = -q[i, 0]
        cy = -q[i, 1]
        cz = -q[i, 2]
        cw = q[i, 3]
        for jj in range(row_ptr[i], row_ptr[i + 1]):
            link = row_link[jj]
            j = source[link]
            if j < n:
                apx, apy, apz = p[j, 0], p[j, 1], p[j, 2]
                ax, ay, az, aw = q[j, 0], q[j, 1], q[j, 2], q[j, 3]
            else:
                k = j - n
                apx, apy, apz = slots[k, 0], slots[k, 1], slots[k, 2]
                ax, ay, az, aw = slots[k, 3], slots[k, 4], slots[k, 5], slots[k, 6]
            bvx, bvy, bvz = offset[link, 0], offset[link, 1], offset[link, 2]
            bx, by, bz, bw = offset[link, 3], offset[link, 4], offset[link, 5], offset[link, 6]
            # quat_rotate(a, b_p) = v + w·t + u × t with t = 2·(u × v).
            t1 = 2.0 * (ay * bvz - az * bvy)
            t2 = 2.0 * (az * bvx - ax * bvz)
            t3 = 2.0 * (ax * bvy - ay * bvx)
            ex = apx + ((bvx + aw * t1) + (ay * t3 - az * t2)) - pix
            ey = apy + ((bvy + aw * t2) + (az * t1 - ax * t3)) - piy
            ez = apz + ((bvz + aw * t3) + (ax * t2 - ay * t1)) - piz
            # q_t = q_a ⊗ q_offset.
            qx = aw * bx + ax * bw + ay * bz - az * by
            qy = aw * by - ax * bz + ay * bw + az * bx
            qz = aw * bz + ax * by - ay * bx + az * bw
            qw = aw * bw - ax * bx - ay * by - az * bz
            # d = q_t ⊗ q_i⁻¹.
            dx = qw * cx + qx * cw + qy * cz - qz * cy
            dy = qw * cy - qx * cz + qy * cw + qz * cx
            dz = qw * cz + qx * cy - qy * cx + qz * cw
            dw = qw * cw - qx * cx - qy * cy - qz * cz
            # log on the shortest arc: q and −q are one rotation, take w ≥ 0.
            if dw < 0.0:
                dx, dy, dz, dw = -dx, -dy, -dz, -dw
            s = np.sqrt((dx * dx + dy * dy) + dz * dz)
            scale = _log_scale(s, dw)
            rx = dx * scale
            ry = dy * scale
            rz = dz * scale
            g = gain[link]
            gr = gain_rot[link]
            if paper_law:
                m = (ex * ex + ey * ey) + ez * ez
                ex, ey, ez = m * ex, m * ey, m * ez
                m = (rx * rx + ry * ry) + rz * rz
                rx, ry, rz = m * rx, m * ry, m * rz
            fx += g * ex
            fy += g * ey
            fz += g * ez
            tx += gr * rx
            ty += gr * ry
            tz += gr * rz
        F[i, 0] = fx
        F[i, 1] = fy
        F[i, 2] = fz
        tau[i, 0] = tx
        tau[i, 1] = ty
        tau[i, 2] = tz


@_jit
def _add_obstacle_forces(
    p: Array,
    obs_pos: Array,
    obs_radius: Array,
    candidate: NDArray[np.bool_],
    k_collision: float,
    shifted: bool,
    F: Array,
) -> None:
    """Add the repulsion of the obstacles acting on each sample now (III-B, III-C) to ``F``.

    Magnitude ``k/d`` (printed) or ``k·(1/d − 1/(2R))`` (shifted) while ``d < 2R``, as
    :func:`.potentials.obstacle_forces`; the per-sample sum is formed first, then added, as there.
    """
    m = obs_pos.shape[0]
    if m == 0 or k_collision == 0.0:
        return
    for i in range(p.shape[0]):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for o in range(m):
            dx = p[i, 0] - obs_pos[o, 0]
            dy = p[i, 1] - obs_pos[o, 1]
            dz = p[i, 2] - obs_pos[o, 2]
            d2 = max((dx * dx + dy * dy) + dz * dz, _MIN_OBSTACLE_D2)
            cutoff = 2.0 * obs_radius[o]
            if candidate[i, o] and d2 < cutoff * cutoff:
                scale = k_collision / d2
                if shifted:
                    scale = scale - k_collision / (np.sqrt(d2) * cutoff)
                sx += dx * scale
                sy += dy * scale
                sz += dz * scale
        F[i, 0] = F[i, 0] + sx
        F[i, 1] = F[i, 1] + sy
        F[i, 2] = F[i, 2] + sz


@_jit
def _forces(
    p: Array,
    q: Array,
    slots: Array,
    source: NDArray[np.intp],
    offset: Array,
    row_ptr: NDArray[np.intp],
    row_link: NDArray[np.intp],
    gain: Array,
    gain_rot: Array,
    paper_law: bool,
    obs_pos: Array,
    obs_radius: Array,
    candidate: NDArray[np.bool_],
    k_collision: float,
    shifted: bool,
    F: Array,
    tau: Array,
) -> None:
    """Conservative force and torque (no damping): links, then obstacles."""
    _link_forces(p, q, slots, source, offset, row_ptr, row_link, gain, gain_rot, paper_law, F, tau)
    _add_obstacle_forces(p, obs_pos, obs_radius, candidate, k_collision, shifted, F)


@_jit
def _advance(
    p: Array,
    q: Array,
    v: Array,
    w: Array,
    h: float,
    rv: Array,
    rw: Array,
    ra: Array,
    ralpha: Array,
    out_p: Array,
    out_q: Array,
    out_v: Array,
    out_w: Array,
) -> None:
    """The state ``h`` [s] on from (p, q, v, w) along the rates: ``p + h·v``,
    ``exp(h·ω) ⊗ q`` (world-frame ω, left), ``v + h·a``, ``ω + h·α`` (III-D)."""
    for i in range(p.shape[0]):
        for c in range(3):
            out_p[i, c] = p[i, c] + h * rv[i, c]
        # quat_exp(h·ω), with sin(θ/2)/θ → 1/2 − θ²/48 near 0.
        x = h * rw[i, 0]
        y = h * rw[i, 1]
        z = h * rw[i, 2]
        k, aw = _exp_scale(np.sqrt((x * x + y * y) + z * z))
        ax, ay, az = x * k, y * k, z * k
        bx, by, bz, bw = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        out_q[i, 0] = aw * bx + ax * bw + ay * bz - az * by
        out_q[i, 1] = aw * by - ax * bz + ay * bw + az * bx
        out_q[i, 2] = aw * bz + ax * by - ay * bx + az * bw
        out_q[i, 3] = aw * bw - ax * bx - ay * by - az * bz
        for c in range(3):
            out_v[i, c] = v[i, c] + h * ra[i, c]
            out_w[i, c] = w[i, c] + h * ralpha[i, c]


@_jit
def _damped(F: Array, tau: Array, v: Array, w: Array, c: float, a: Array, alpha: Array) -> None:
    """Accelerations ``F − c·v``, ``τ − c·ω``: the drag opposes the velocities (III-B; unit mass
    and inertia). Flat loops over the (n, 3) buffers: no 2-D index arithmetic."""
    f, t, vf, wf = F.reshape(-1), tau.reshape(-1), v.reshape(-1), w.reshape(-1)
    af, bf = a.reshape(-1), alpha.reshape(-1)
    for k in range(f.size):
        af[k] = f[k] - c * vf[k]
    for k in range(t.size):
        bf[k] = t[k] - c * wf[k]


@_jit
def _accumulate(acc: Array, x: Array, weight: float) -> None:
    """``acc ← acc + weight·x`` elementwise (RK4's running weighted sum)."""
    af, xf = acc.reshape(-1), x.reshape(-1)
    for k in range(af.size):
        af[k] = af[k] + weight * xf[k]


@_jit
def _rk4_step(
    p: Array,
    q: Array,
    v: Array,
    w: Array,
    a1: Array,
    b1: Array,
    dt: float,
    damping: float,
    slots: Array,
    source: NDArray[np.intp],
    offset: Array,
    row_ptr: NDArray[np.intp],
    row_link: NDArray[np.intp],
    gain: Array,
    gain_rot: Array,
    paper_law: bool,
    obs_pos: Array,
    obs_radius: Array,
    candidate: NDArray[np.bool_],
    k_collision: float,
    shifted: bool,
    work: Array,
    work_q: Array,
    out_p: Array,
    out_q: Array,
    out_v: Array,
    out_w: Array,
    out_F: Array,
    out_tau: Array,
    out_a: Array,
    out_alpha: Array,
) -> tuple[float, float, float]:
    """One classic RK4 step of ``dt`` [s] from (p, q, v, w) with accelerations (a1, b1) there
    (III-D, as :func:`.integrator.rk4_step`), then the forces at the new state.

    Writes the new state, its conservative force/torque (out_F, out_tau) and its damped
    accelerations (out_a, out_alpha, the next step's k1). Returns the stop test's inputs: the
    largest per-sample |F| or |τ|, and the Frobenius norms ‖F‖, ‖τ‖ [N, N·m].
    ``work`` is (11, n, 3) and ``work_q`` (1, n, 4) scratch.
    """
    n = p.shape[0]
    sp, sv, sw = work[0], work[1], work[2]
    sa, sb = work[3], work[4]
    acc_v, acc_w, acc_a, acc_b = work[5], work[6], work[7], work[8]
    fF, ftau = work[9], work[10]
    sq = work_q[0]
    half = 0.5 * dt
    # Running sums in RK4's order ((x1 + 2·x2) + 2·x3) + x4, started from stage 1.
    acc_v[:] = v
    acc_w[:] = w
    acc_a[:] = a1
    acc_b[:] = b1
    # Stages 2 and 3 from the step's start along the previous stage's rates, stage 4 a full step.
    # The stage velocities may overwrite the rates they are computed from: _advance reads a
    # particle's rates before it writes that particle's velocities.
    _advance(p, q, v, w, half, v, w, a1, b1, sp, sq, sv, sw)
    for stage in range(3):
        if stage > 0:
            _advance(p, q, v, w, dt if stage == 2 else half, sv, sw, sa, sb, sp, sq, sv, sw)
        _forces(
            sp, sq, slots, source, offset, row_ptr, row_link, gain, gain_rot, paper_law,
            obs_pos, obs_radius, candidate, k_collision, shifted, fF, ftau,
        )  # fmt: skip
        _damped(fF, ftau, sv, sw, damping, sa, sb)
        weight = 1.0 if stage == 2 else 2.0
        _accumulate(acc_v, sv, weight)
        _accumulate(acc_w, sw, weight)
        _accumulate(acc_a, sa, weight)
        _accumulate(acc_b, sb, weight)
    for acc in (acc_v, acc_w, acc_a, acc_b):
        flat = acc.reshape(-1)
        for k in range(flat.size):
            flat[k] = flat[k] / 6.0
    _advance(p, q, v, w, dt, acc_v, acc_w, acc_a, acc_b, out_p, out_q, out_v, out_w)
    # Renormalise: the products of unit quaternions drift off unit length by rounding.
    for i in range(n):
        norm = np.sqrt(
            ((out_q[i, 0] * out_q[i, 0] + out_q[i, 1] * out_q[i, 1]) + out_q[i, 2] * out_q[i, 2])
            + out_q[i, 3] * out_q[i, 3]
        )
        for c in range(4):
            out_q[i, c] = out_q[i, c] / norm
    _forces(
        out_p, out_q, slots, source, offset, row_ptr, row_link, gain, gain_rot, paper_law,
        obs_pos, obs_radius, candidate, k_collision, shifted, out_F, out_tau,
    )  # fmt: skip
    _damped(out_F, out_tau, out_v, out_w, damping, out_a, out_alpha)
    largest = 0.0
    sum_f = 0.0
    sum_t = 0.0
    for i in range(n):
        fx, fy, fz = out_F[i, 0], out_F[i, 1], out_F[i, 2]
        tx, ty, tz = out_tau[i, 0], out_tau[i, 1], out_tau[i, 2]
        f2 = (fx * fx + fy * fy) + fz * fz
        t2 = (tx * tx + ty * ty) + tz * tz
        largest = max(largest, f2, t2)
        sum_f += f2
        sum_t += t2
    return np.sqrt(largest), np.sqrt(sum_f), np.sqrt(sum_t)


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


#: What :meth:`FastKernel.step` returns: state (p, q, v, w), forces (F, τ), damped accelerations
#: (a, α), the largest per-sample |F| or |τ|, and ‖F‖, ‖τ‖.
StepResult = tuple[
    tuple[Array, Array, Array, Array], tuple[Array, Array], tuple[Array, Array], float, float, float
]


class FastKernel:
    """The compiled step for one demonstration's links and parameters (III-B, III-D).

    The links are reordered once into per-receiver rows (CSR, links in increasing index within a
    row: the reference's summation order); the gains are computed with the reference's
    expressions. Obstacle arrays are refreshed when the simulation's obstacles object changes.
    """

    def __init__(self, links: Links, params: EngineParams) -> None:
        n = links.n
        is_succ = links.kind == SUCCESSOR
        # The same expressions as LinkForces, so the same gain values to the bit.
        self._gain = _kernel_array(np.where(is_succ, params.k_shape, params.k_ref * links.psi))
        self._gain_rot = _kernel_array(
            np.where(is_succ, params.k_shape_rot, params.k_ref_rot * links.psi)
        )
        self._row_link = np.argsort(links.receiver, kind="stable").astype(np.intp)
        counts = np.bincount(links.receiver, minlength=n)
        self._row_ptr = np.concatenate(([0], np.cumsum(counts))).astype(np.intp)
        self._source = _kernel_array(links.source, dtype=np.intp)
        self._offset = _kernel_array(links.offset, dtype=np.float64)
        self._paper = params.law == "paper"
        self._shifted = params.collision_law == "shifted"
        self._k_collision = float(params.k_collision)
        self._work = np.empty((11, n, 3))
        self._work_q = np.empty((1, n, 4))
        self._obstacles_src: Obstacles | None = None
        self._obs_pos = np.zeros((0, 3))
        self._obs_radius = np.zeros(0)
        self._candidate = np.zeros((n, 0), dtype=np.bool_)

    def _use_obstacles(self, obstacles: Obstacles) -> None:
        """Contiguous copies of the scene's obstacles, made once per scene (frozen object)."""
        if obstacles is self._obstacles_src:
            return
        self._obs_pos = _kernel_array(obstacles.positions, dtype=np.float64).reshape(-1, 3)
        self._obs_radius = _kernel_array(obstacles.radii, dtype=np.float64)
        self._candidate = _kernel_array(obstacles.candidate, dtype=np.bool_)
        self._obstacles_src = obstacles

    def forces(
        self,
        p: Array,
        q: Array,
        slots: Array,
        obstacles: Obstacles,
    ) -> tuple[Array, Array]:
        """Conservative force and torque (n, 3) at (p, q), as ``ParticleSimulation.forces``."""
        self._use_obstacles(obstacles)
        F = np.empty((p.shape[0], 3))
        tau = np.empty((p.shape[0], 3))
        _forces(
            _kernel_array(p), _kernel_array(q), _kernel_array(slots),
            self._source, self._offset, self._row_ptr, self._row_link, self._gain, self._gain_rot,
            self._paper, self._obs_pos, self._obs_radius, self._candidate, self._k_collision,
            self._shifted, F, tau,
        )  # fmt: skip
        return F, tau

    def step(
        self,
        state: tuple[Array, Array, Array, Array],
        accel: tuple[Array, Array],
        dt: float,
        damping: float,
        slots: Array,
        obstacles: Obstacles,
    ) -> StepResult:
        """One RK4 step: the new (p, q, v, w), its forces (F, τ), its damped accelerations, and
        the largest per-sample |F| or |τ| with the norms ‖F‖, ‖τ‖ (for the stop test)."""
        self._use_obstacles(obstacles)
        p, q, v, w = (_kernel_array(x) for x in state)
        n = p.shape[0]
        # Fresh outputs: a State handed out earlier must not change under its holder.
        out = np.empty((7, n, 3))
        out_q = np.empty((n, 4))
        largest, norm_f, norm_t = _rk4_step(
            p, q, v, w, _kernel_array(accel[0]), _kernel_array(accel[1]),
            float(dt), float(damping), _kernel_array(slots), self._source, self._offset,
            self._row_ptr, self._row_link, self._gain, self._gain_rot, self._paper,
            self._obs_pos, self._obs_radius, self._candidate, self._k_collision, self._shifted,
            self._work, self._work_q, out[0], out_q, out[1], out[2], out[3], out[4], out[5],
            out[6],
        )  # fmt: skip
        return (
            (out[0], out_q, out[1], out[2]),
            (out[3], out[4]),
            (out[5], out[6]),
            largest,
            norm_f,
            norm_t,
        )


def _warm_up() -> None:
    """Compile (or load from the cache) every kernel on a two-particle problem with the argument
    types of real calls, and check the result is finite."""
    p = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    q = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]])
    zeros = np.zeros((2, 3))
    slots = np.array([[0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 1.0]])
    source = np.array([1, 0, 2], dtype=np.intp)
    offset = np.array([[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                       [0.0, -0.04, 0.0, 0.0, 0.0, 0.0, 1.0]])  # fmt: skip
    row_ptr = np.array([0, 2, 3], dtype=np.intp)
    row_link = np.array([0, 2, 1], dtype=np.intp)
    gain = np.ones(3)
    obs_pos = np.array([[0.0, -0.02, 0.0]])
    obs_radius = np.array([0.02])
    candidate = np.ones((2, 1), dtype=np.bool_)
    work = np.empty((11, 2, 3))
    work_q = np.empty((1, 2, 4))
    out = np.empty((7, 2, 3))
    out_q = np.empty((2, 4))
    for paper in (False, True):
        result = _rk4_step(
            p, q, zeros, zeros, zeros, zeros, 0.01, 1.0, slots, source, offset, row_ptr,
            row_link, gain, gain, paper, obs_pos, obs_radius, candidate, 0.02, True, work,
            work_q, out[0], out_q, out[1], out[2], out[3], out[4], out[5], out[6],
        )  # fmt: skip
        if not (np.all(np.isfinite(out)) and np.all(np.isfinite(result))):
            raise FloatingPointError("the compiled step gave a non-finite result")
    _forces(
        p, q, slots, source, offset, row_ptr, row_link, gain, gain, False, obs_pos, obs_radius,
        candidate, 0.02, True, out[0], out[1],
    )  # fmt: skip


@functools.cache
def available() -> bool:
    """Whether the compiled kernel can be used here; compiles it on the first call (seconds,
    once per machine thanks to the cache). Logs a warning and returns False when not."""
    if numba is None:
        logger.warning("numba is not importable (%s): using the numpy step", _NUMBA_IMPORT_ERROR)
        return False
    if numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
        logger.warning("NUMBA_DISABLE_JIT is set: using the numpy step")
        return False
    try:
        _warm_up()
    except Exception as exc:
        logger.warning("numba kernel failed to compile (%s: %s): using the numpy step",
                       type(exc).__name__, exc)  # fmt: skip
        return False
    return True


def compiled_versions() -> int:
    """How many argument-type versions of the step kernel this process has compiled or loaded
    (1 in normal use; a diagnostic for unexpected recompilations)."""
    return len(getattr(_rk4_step, "signatures", ()))
