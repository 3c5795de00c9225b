"""Classic RK4 on the particle state, orientations integrated on the quaternion manifold (III-D).

The printed RK4 stages use the mass ``m`` where the step size belongs; this is the classic scheme on
the state (p, q, v, ω) with step dt, a = F/m and α = I⁻¹τ (unit masses and inertias). Positions and
velocities are vectors and follow RK4 exactly. An orientation cannot be added to: every stage moves
it from the step's start by ``exp(h·ω)`` (world-frame ω, applied on the left), and the step ends at
``exp(dt/6 · (ω1 + 2ω2 + 2ω3 + ω4)) ⊗ q``, renormalised. This is exact for a constant ω and
accurate enough for an equilibrium search, which is what the engine integrates for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .pose import quat_exp, quat_mul, quat_normalize

Array = NDArray[np.float64]


@dataclass(frozen=True)
class State:
    """Particle state: positions [m], unit quaternions, velocities [m/s], angular velocities
    [rad/s], all in the world frame."""

    p: Array
    q: Array
    v: Array
    w: Array

    def kinetic_energy(self) -> float:
        """E = Σ ½ m v² + Σ ½ I ω² with m = I = 1 (III-D) [J]."""
        return 0.5 * float(np.sum(self.v * self.v) + np.sum(self.w * self.w))


#: Accelerations (linear (n, 3), angular (n, 3)) of a state.
Dynamics = Callable[[State], tuple[Array, Array]]


def _advance(s: State, h: float, v: Array, w: Array, a: Array, alpha: Array) -> State:
    """The state ``h`` seconds on from ``s`` along the rates (v, w, a, alpha)."""
    return State(
        p=s.p + h * v,
        q=quat_mul(quat_exp(h * w), s.q),
        v=s.v + h * a,
        w=s.w + h * alpha,
    )


def rk4_step(s: State, dt: float, dynamics: Dynamics, k1: tuple[Array, Array]) -> State:
    """One RK4 step of ``dt`` [s]; ``k1`` are the accelerations at ``s`` (computed by the caller,
    which already has them from the previous step's end)."""
    a1, b1 = k1
    s2 = _advance(s, 0.5 * dt, s.v, s.w, a1, b1)
    a2, b2 = dynamics(s2)
    s3 = _advance(s, 0.5 * dt, s2.v, s2.w, a2, b2)
    a3, b3 = dynamics(s3)
    s4 = _advance(s, dt, s3.v, s3.w, a3, b3)
    a4, b4 = dynamics(s4)
    v = (s.v + 2.0 * s2.v + 2.0 * s3.v + s4.v) / 6.0
    w = (s.w + 2.0 * s2.w + 2.0 * s3.w + s4.w) / 6.0
    a = (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
    alpha = (b1 + 2.0 * b2 + 2.0 * b3 + b4) / 6.0
    end = _advance(s, dt, v, w, a, alpha)
    return State(p=end.p, q=quat_normalize(end.q), v=end.v, w=end.w)
