"""Keep the arm clear of obstacles with its redundancy, the tool pose unchanged.

A 7-joint arm reaching a 6-D tool pose has one degree of freedom left: the elbow can swing about
the line from shoulder to wrist without moving the tool. Where an IK solution brings an arm body
closer than :data:`CLEARANCE_GOAL` to an obstacle (:mod:`.collision`), this module moves the
joints along that self-motion, up the gradient of the clearance (the trajectory solver uses it
only for a trajectory that collides without it: swinging the elbow costs joint speed):

    Δq = N ∇d(q),   N = I − J⁺J   (J: the tool's 6×n Jacobian, J⁺ its pseudo-inverse),

so to first order the tool does not move, and after each step a few IK iterations from the new
joints remove the drift that remains. ∇d is a finite difference of the clearance (n + 1
distance queries, ~15 µs each). It stops when the goal is reached, when the self-motion no
longer increases the clearance (an obstacle on the shoulder or in the tool's own way cannot be
avoided like this), or after :data:`MAX_STEPS`; a result that lost the tool pose is discarded.

Solving a trajectory sample by sample with warm starts (:mod:`.trajectory_ik`), the swung elbow
is the start of the next sample, so the arm stays on the avoiding side along the way. The swing
per sample is capped (:data:`MAX_STEPS` · :data:`STEP_RAD`): between two samples the driver
interpolates the joints, and only the samples themselves are checked, so a large jump could
carry the tool off its path or the arm through the obstacle in between. Clearing an obstacle
therefore takes several samples of a densely sampled trajectory (a demonstration at 100 Hz), and
on a sparse one what cannot be cleared within the cap stays a collision, which is refused.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .arm import ArmModel
from .collision import ArmCollision
from .ik import IKOptions, IKResult, solve_pose

Array = NDArray[np.float64]

#: Where avoidance aims [m]: well beyond the feasibility report's collision margin (10 mm).
CLEARANCE_GOAL = 0.03
#: Null-space steps per sample at most: with STEP_RAD, at most 0.05 rad of swing per sample.
#: Measured (docs/robot.md): one step clears a densely sampled trajectory with the gentlest
#: joint speeds (1,000 samples: 2.3× the limits where it swings, 4.5× with two steps).
MAX_STEPS = 1
#: Largest joint motion of one step [rad].
STEP_RAD = 0.05
#: Finite-difference step of the clearance gradient [rad].
_FD_RAD = 1e-4


def _gradient(collision: ArmCollision, q: Array, d0: float) -> Array:
    grad = np.empty(q.shape[0])
    for j in range(q.shape[0]):
        dq = np.zeros(q.shape[0])
        dq[j] = _FD_RAD
        grad[j] = (collision.distance(q + dq) - d0) / _FD_RAD
    return grad


def _null_space(arm: ArmModel, q: Array) -> Array:
    model, data = arm._model, arm._data  # the package's Pinocchio objects (see ArmModel)
    J = pin.computeFrameJacobian(model, data, q, arm._tool_id, pin.LOCAL)
    result: Array = np.eye(q.shape[0]) - np.linalg.pinv(J) @ J
    return result


def avoid(
    arm: ArmModel,
    collision: ArmCollision,
    solution: IKResult,
    target: Array,
    options: IKOptions,
) -> IKResult:
    """``solution`` (of tool pose ``target``) moved along the self-motion until no arm body is
    within :data:`CLEARANCE_GOAL` of an obstacle, or as far as one sample may (module docstring).

    Returns ``solution`` itself when it is clear already, unreached, or cannot be improved.
    """
    if not solution.reached:
        return solution
    q = solution.q.copy()
    d = collision.distance(q)
    if d >= CLEARANCE_GOAL:
        return solution
    best = solution
    lo, hi = arm.limits.lower, arm.limits.upper
    for _ in range(MAX_STEPS):
        step = _null_space(arm, q) @ _gradient(collision, q, d)
        largest = float(np.abs(step).max())
        if largest < 1e-9:
            break  # the self-motion does not change the clearance here
        q_try = np.minimum(np.maximum(q + step * (STEP_RAD / largest), lo), hi)
        fixed = solve_pose(arm, target, q_try, options, restarts=0, validate=False)
        if not fixed.reached:
            break
        d_try = collision.distance(fixed.q)
        if d_try <= d:
            break  # no progress: a joint limit, or the obstacle is not one the elbow can dodge
        q, d, best = fixed.q, d_try, fixed
        if d >= CLEARANCE_GOAL:
            break
    return best
