"""Forces and torques of the potentials of Section III-B, for all particles at once.

For a link that re-projects particle i to the target pose t_i^j = t_j · (t_j^D)⁻¹ t_i^D:
- position error ``e = p_i^j − p_i`` [m], force ``k · f(e)``;
- orientation error ``r = log(q_i^j ⊗ q_i⁻¹)`` [rad] (world-frame rotation vector, shortest arc),
  torque ``k_rot · f(r)``; the printed torque ``|q_i^j q_i⁻¹|² · (q_i^j q_i⁻¹)`` is a quaternion,
  not a torque, so the rotation vector takes its place (docs/algorithm.md, "Torque");
- ``f(x) = |x|²·x`` for the paper's law, ``f(x) = x`` for the linear law.
Reference links carry the weight ψ (III-B). Obstacles push with ``k_c · (p_i − p_o)/|p_i − p_o|²``
while closer than twice their bounding radius (III-B, III-C), optionally shifted to vanish at that
distance. Damping is added by the integrator.

Beyond the paper, the bending terms (docs/algorithm.md, "Reach and curvature"): every interior
sample i keeps its demonstrated second difference, turned with the particle,
``ℓ_i = (p_{i−1} + p_{i+1})/2 − p_i − R(q_i)·δ_i`` [m], with the energy ``½·k_bend·|ℓ_i|²``
(linear law), so ``F_i += k_bend·ℓ_i`` and ``F_{i±1} −= ½·k_bend·ℓ_i``. Like the links' position
errors they depend on orientations but give no torque: orientations relax on their own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from .links import SUCCESSOR, Links
from .params import EngineParams, ForceLaw
from .pose import pose_compose, quat_conj, quat_log, quat_mul, quat_rotate

Array = NDArray[np.float64]

#: Smallest squared distance [m²] used in the obstacle force, so a sample exactly at an
#: obstacle's centre gets a large finite push instead of a division by zero.
_MIN_OBSTACLE_D2 = 1e-12


@dataclass(frozen=True)
class Obstacles:
    """Everything that may repel the samples in the current scene.

    Attributes:
        positions: (M, 3) obstacle centres [m].
        radii: (M,) bounding-sphere radii [m].
        candidate: (n, M) which samples each obstacle may act on.
    """

    positions: Array
    radii: Array
    candidate: NDArray[np.bool_]


def law(x: Array, kind: ForceLaw) -> Array:
    """``f(x)`` of the chosen law, row-wise over (…, 3) errors."""
    if kind == "linear":
        return x
    result: Array = np.sum(x * x, axis=-1, keepdims=True) * x
    return result


class LinkForces:
    """Forces and torques of all links (successor and reference) for given gains.

    Every link contributes ``gain · f(error)`` to its receiver; the sum over links is one sparse
    matrix product (the gains sit in the matrix), so a force evaluation is a handful of array
    operations whatever the number of links.
    """

    def __init__(self, links: Links, params: EngineParams) -> None:
        self.links = links
        self.law: ForceLaw = params.law
        is_succ = links.kind == SUCCESSOR
        gain = np.where(is_succ, params.k_shape, params.k_ref * links.psi)
        gain_rot = np.where(is_succ, params.k_shape_rot, params.k_ref_rot * links.psi)
        shape = (links.n, links.receiver.size)
        cols = np.arange(links.receiver.size)
        self._scatter = sparse.csr_matrix((gain, (links.receiver, cols)), shape=shape)
        self._scatter_rot = sparse.csr_matrix((gain_rot, (links.receiver, cols)), shape=shape)
        self.k_bend = params.k_bend

    def __call__(self, p: Array, q: Array, slot_poses: Array) -> tuple[Array, Array]:
        """Net force (n, 3) and torque (n, 3) on every sample for particle poses (p, q)."""
        links = self.links
        poses = np.concatenate((np.concatenate((p, q), axis=1), slot_poses))
        targets = pose_compose(poses[links.source], links.offset)
        receiver = links.receiver
        e = targets[:, :3] - p[receiver]
        r = quat_log(quat_mul(targets[:, 3:], quat_conj(q[receiver])))
        F: Array = self._scatter @ law(e, self.law)
        tau: Array = self._scatter_rot @ law(r, self.law)
        if self.k_bend != 0.0 and p.shape[0] >= 3:
            F = F + bend_forces(p, q, links.bend, self.k_bend, self.law)
        return F, tau


def bend_errors(p: Array, q: Array, bend: Array) -> Array:
    """``ℓ_i = (p_{i−1} + p_{i+1})/2 − p_i − R(q_i)·δ_i`` (n − 2, 3) [m] of the interior samples,
    ``bend`` (n, 3) the demonstrated second differences in the samples' frames."""
    result: Array = 0.5 * (p[:-2] + p[2:]) - p[1:-1] - quat_rotate(q[1:-1], bend[1:-1])
    return result


def bend_forces(p: Array, q: Array, bend: Array, k_bend: float, kind: ForceLaw) -> Array:
    """Forces (n, 3) of the bending terms: ``−∇`` of ``Σ ½·k_bend·|ℓ_i|²`` (linear law), or of
    ``Σ ¼·k_bend·|ℓ_i|⁴`` (the paper's cubic law, for consistency), for fixed orientations."""
    f = k_bend * law(bend_errors(p, q, bend), kind)
    result = np.zeros_like(p)
    result[1:-1] += f
    result[:-2] -= 0.5 * f
    result[2:] -= 0.5 * f
    return result


def obstacle_forces(p: Array, obstacles: Obstacles, k_collision: float, shifted: bool) -> Array:
    """Repulsion (n, 3) of the obstacles linked to each sample right now (dynamic links, III-C).

    The printed force ``k·(p_i − p_o)/d²`` (magnitude k/d) jumps from k/(2R) to 0 where the link
    is dropped, at d = 2R, so a sample pushed out to that distance chatters across it forever.
    ``shifted`` subtracts the value at the cut-off, magnitude ``k·(1/d − 1/(2R))``: the same
    singular repulsion near the obstacle, continuous where the link ends (docs/algorithm.md).
    """
    if obstacles.positions.size == 0 or k_collision == 0.0:
        return np.zeros_like(p)
    diff = p[:, None, :] - obstacles.positions[None, :, :]
    d2 = np.maximum(np.sum(diff * diff, axis=-1), _MIN_OBSTACLE_D2)
    cutoff = 2.0 * obstacles.radii
    active = obstacles.candidate & (d2 < cutoff**2)
    scale = k_collision / d2
    if shifted:
        scale = scale - k_collision / (np.sqrt(d2) * cutoff)
    result: Array = np.sum(diff * np.where(active, scale, 0.0)[..., None], axis=1)
    return result


def clearance(p: Array, obstacles: Obstacles) -> float | None:
    """Smallest distance [m] from a sample to the surface of an obstacle that may act on it."""
    if obstacles.positions.size == 0 or not obstacles.candidate.any():
        return None
    d = np.linalg.norm(p[:, None, :] - obstacles.positions[None, :, :], axis=-1)
    gap = d - obstacles.radii[None, :]
    return float(np.min(gap[obstacles.candidate]))
