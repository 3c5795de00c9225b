"""Inverse kinematics of one tool pose: damped least squares on SE(3) within joint limits.

The error is the twist ``e = log6(T_tool⁻¹ · T_target)`` expressed in the LOCAL (tool) frame, and
the Jacobian is the LOCAL frame Jacobian ``J`` premultiplied by ``Jlog6``, so that
``de/dq ≈ -Jlog6 · J`` holds for large errors too (not only near the solution). Each iteration
takes the damped least-squares step

    Δq = Aᵀ (A Aᵀ + λ I)⁻¹ e,   A = Jlog6(T_target⁻¹ · T_tool) · J,   λ = λ₀ + ½‖e‖²,

whose damping grows with the error (Levenberg–Marquardt style: far from the target the step is
short and safe, near it the iteration is Gauss–Newton and converges quadratically). Two guards
keep it inside the joint limits without stalling there:

- active set: a joint sitting on a limit whose step would push further out is frozen (its column
  is removed and the step recomputed), so the other joints take over the motion instead of the
  whole step being wasted on a clip;
- trust region: the step is scaled so that no joint moves by more than ``max_step`` [rad].

A failed attempt (iteration budget spent or no progress) is retried from random joint vectors
within the limits (seeded: results are reproducible).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from shared.conventions import check_pose

from .arm import ArmModel
from .errors import InvalidTrajectory

Array = NDArray[np.float64]

# Iterate until the errors are below this fraction of the acceptance tolerances: with quadratic
# convergence it costs about one more iteration and leaves margin for the next warm start.
_CONVERGENCE_FACTOR = 0.01
# An attempt stops when its error norm has not shrunk by this factor within _STALL_WINDOW steps.
_STALL_PROGRESS = 0.999
_STALL_WINDOW = 8
# Random restarts sample unlimited joints in [-π, π].
_SAMPLE_SPAN = math.pi
_EYE6 = np.eye(6)


@dataclass(frozen=True)
class IKOptions:
    """Settings of :func:`solve_pose` (defaults fit the bundled arm).

    Attributes:
        position_tolerance: a pose counts as reached within this distance [m].
        orientation_tolerance: ... and within this rotation angle [rad] (0.1°).
        max_iterations: iterations per attempt.
        damping: λ₀, the damping floor [dimensionless, as ‖e‖² mixes m² and rad²].
        max_step: largest joint motion per iteration [rad] (the trust region).
        restarts: random restarts after a failed first attempt.
        seed: seed of the random restarts.
    """

    position_tolerance: float = 1e-4
    orientation_tolerance: float = math.radians(0.1)
    max_iterations: int = 100
    damping: float = 1e-6
    max_step: float = 0.3
    restarts: int = 10
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_tolerance", "orientation_tolerance", "max_step"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"IKOptions.{name} must be a positive number, got {value!r}")
        if self.max_iterations < 1 or self.restarts < 0 or not self.damping >= 0.0:
            raise ValueError(
                "IKOptions: max_iterations must be ≥ 1, restarts ≥ 0 and damping ≥ 0, got "
                f"{self.max_iterations}, {self.restarts}, {self.damping}"
            )


@dataclass(frozen=True)
class IKResult:
    """The outcome of :func:`solve_pose`.

    Attributes:
        q: the best joint vector found [rad], always within the limits.
        position_error: distance from the tool to the target [m].
        orientation_error: rotation angle from the tool to the target orientation [rad].
        reached: both errors within the tolerances of the options.
        iterations: iterations over all attempts.
        attempts: 1 + the random restarts used.
    """

    q: Array
    position_error: float
    orientation_error: float
    reached: bool
    iterations: int
    attempts: int


def _active_set_step(A: Array, e: Array, q: Array, arm: ArmModel, damping: float) -> Array:
    """The damped least-squares step with the joints that push into a limit frozen."""
    damp = damping * _EYE6
    dq: Array = A.T @ np.linalg.solve(A @ A.T + damp, e)
    at_lo, at_hi = q <= arm.limits.lower, q >= arm.limits.upper
    if not (at_lo.any() or at_hi.any()):
        return dq  # the usual case: no joint on a limit, nothing to freeze
    # A frozen joint's column is zeroed (not removed): same result, fewer small allocations.
    free = np.ones(q.shape[0])
    # Each pass freezes at least one more joint, so this ends within n passes.
    for _ in range(q.shape[0]):
        pushing = ((at_lo & (dq < 0.0)) | (at_hi & (dq > 0.0))) & (free > 0.0)
        if not pushing.any():
            break
        free[pushing] = 0.0
        Af = A * free
        dq = Af.T @ np.linalg.solve(Af @ Af.T + damp, e)
    return dq


def _errors(arm: ArmModel, q: Array, target: Any) -> tuple[Array, float, float, Any]:
    """Twist error e, position error [m], angle error [rad] and T_tool⁻¹·T_target at ``q``."""
    pin.computeJointJacobians(arm._model, arm._data, q)
    placement = pin.updateFramePlacement(arm._model, arm._data, arm._tool_id)
    tool_to_target = placement.actInv(target)
    # A copy: .vector is a view into the temporary Motion, which dies at the end of this line.
    e: Array = np.array(pin.log6(tool_to_target).vector)
    # math.sqrt of a dot product: np.linalg.norm costs several times more on 3-vectors.
    p = tool_to_target.translation
    w = e[3:]
    return e, math.sqrt(float(p @ p)), math.sqrt(float(w @ w)), tool_to_target


def _descend(
    arm: ArmModel, target: Any, q0: Array, options: IKOptions
) -> tuple[Array, float, float, int]:
    """One attempt from ``q0``: the best (q, position error, angle error) and iterations used."""
    lo, hi = arm.limits.lower, arm.limits.upper
    p_tol = options.position_tolerance * _CONVERGENCE_FACTOR
    r_tol = options.orientation_tolerance * _CONVERGENCE_FACTOR
    q = np.minimum(np.maximum(q0, lo), hi)
    best = (q, math.inf, math.inf)
    best_norm = math.inf
    window_norm, window_start = math.inf, 0
    for it in range(options.max_iterations + 1):
        e, p_err, r_err, tool_to_target = _errors(arm, q, target)
        norm = float(e @ e)
        if norm < best_norm:
            best, best_norm = (q, p_err, r_err), norm
        if (p_err <= p_tol and r_err <= r_tol) or it == options.max_iterations:
            break
        if it - window_start >= _STALL_WINDOW:
            if best_norm > _STALL_PROGRESS * window_norm:
                break  # no progress: a local minimum or an unreachable target
            window_norm, window_start = best_norm, it
        J = pin.getFrameJacobian(arm._model, arm._data, arm._tool_id, pin.LOCAL)
        A = pin.Jlog6(tool_to_target.inverse()) @ J
        dq = _active_set_step(A, e, q, arm, options.damping + 0.5 * norm)
        largest = float(np.abs(dq).max())
        if largest > options.max_step:
            dq *= options.max_step / largest
        # np.minimum/maximum: np.clip costs several times more on 7-vectors.
        q = np.minimum(np.maximum(q + dq, lo), hi)
    return best[0], best[1], best[2], it


def _random_q(arm: ArmModel, rng: np.random.Generator) -> Array:
    lo = np.maximum(arm.limits.lower, -_SAMPLE_SPAN)
    hi = np.minimum(arm.limits.upper, _SAMPLE_SPAN)
    result: Array = rng.uniform(lo, hi)
    return result


def solve_pose(
    arm: ArmModel,
    target: ArrayLike,
    q_init: ArrayLike | None = None,
    options: IKOptions | None = None,
    restarts: int | None = None,
    seed: int | None = None,
    validate: bool = True,
) -> IKResult:
    """Joint vector that puts the tool at ``target`` ``[x, y, z, qx, qy, qz, qw]``.

    Starts from ``q_init`` (default: ``arm.home()``), then tries up to ``restarts`` (default
    ``options.restarts``) random starts drawn with ``seed`` (default ``options.seed``). Never
    raises for an unreachable target: the result says ``reached=False`` and carries the closest
    joint vector found, with its errors. ``validate=False`` skips checking ``target`` and
    ``q_init``, for callers that checked a whole trajectory at once (it costs more than a solve).
    """
    opts = options or IKOptions()
    if validate:
        pose = check_pose(target, "IK target", InvalidTrajectory)
        if pose.shape != (7,):
            raise InvalidTrajectory(f"IK target: one pose of 7 numbers, got shape {pose.shape}")
        q = arm.home() if q_init is None else arm.check_joints(q_init, "IK start")
    else:
        pose = np.asarray(target, dtype=np.float64)
        q = arm.home() if q_init is None else np.asarray(q_init, dtype=np.float64)
    placement = pin.XYZQUATToSE3(pose)
    n_restarts = opts.restarts if restarts is None else restarts
    rng: np.random.Generator | None = None  # made on the first restart: it costs a solve step
    best: IKResult | None = None
    total = 0
    for attempt in range(n_restarts + 1):
        if attempt == 0:
            start = q
        else:
            rng = rng or np.random.default_rng(opts.seed if seed is None else seed)
            start = _random_q(arm, rng)
        q_sol, p_err, r_err, its = _descend(arm, placement, start, opts)
        total += its
        result = IKResult(
            q_sol.copy(),
            p_err,
            r_err,
            p_err <= opts.position_tolerance and r_err <= opts.orientation_tolerance,
            total,
            attempt + 1,
        )
        if best is None or _score(result, opts) < _score(best, opts):
            best = result
        if result.reached:
            break
    assert best is not None
    # Iterations and attempts count everything spent, also when an earlier attempt was best.
    return replace(best, iterations=total, attempts=attempt + 1)


def _score(result: IKResult, options: IKOptions) -> float:
    """Error relative to the tolerances (≤ 1: reached), to compare metres with radians."""
    return max(
        result.position_error / options.position_tolerance,
        result.orientation_error / options.orientation_tolerance,
    )
