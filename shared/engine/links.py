"""Particle links (III-C): which particles pull on which, with what weight and offset.

Links are fixed by the demonstration: successor links along the chain, reference links to every
reference within d_max of a sample, and the robot start pose linked to the first samples. Obstacle
links are dynamic (made and dropped by distance during the simulation); this module only decides
which (sample, reference) pairs may ever become one.

Every link stores the demonstrated relative pose ``(t_j^D)⁻¹ t_i^D`` once, so that the re-projection
``t_i^j = t_j · (t_j^D)⁻¹ t_i^D`` (III-B) costs one pose composition per step.

Beyond the paper (docs/algorithm.md, "Reach and curvature"): a reference's weight ψ is measured from
the demonstration's closest approach to it (``psi_from="closest"``), and every interior sample keeps
its demonstrated second difference, the *bend* ``δ_i = (p_{i−1} + p_{i+1})/2 − p_i``, stored in the
sample's own demonstrated frame so that it turns with the particle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidParameters
from .model import Demonstration
from .pose import quat_conj, quat_rotate, relative_pose

Array = NDArray[np.float64]

#: Slot id of the robot start pose among the reference slots.
START_SLOT_ID = "__robot_start__"


#: Kinds of link.
SUCCESSOR, REFERENCE = 0, 1


@dataclass(frozen=True)
class Links:
    """The static link structure of one demonstration, every link in one list.

    A link pulls its *receiver* sample i towards the re-projection ``source · offset`` of the
    demonstrated relation, with ``offset = (t_source^D)⁻¹ t_i^D``. A source index ``< n`` is a
    trajectory particle; ``n + k`` is reference slot ``k``. Reference slots are the
    demonstration's references in order, then (if linked) the robot start pose.

    Attributes:
        n: number of trajectory particles.
        d_max: link range [m] actually used.
        slot_ids: id of each reference slot.
        slot_poses_demo: (m, 7) demonstrated pose of each slot.
        receiver: (L,) sample pulled by each link.
        source: (L,) particle (< n) or reference slot (n + k) it is pulled towards.
        offset: (L, 7) demonstrated pose of the receiver in the source's frame.
        kind: (L,) :data:`SUCCESSOR` or :data:`REFERENCE`.
        psi: (L,) weight ψ of a reference link (III-B), 1 for successor links.
        obstacle_candidate: (n, m_refs) True where the demonstration reference may act on the
            sample as an obstacle: it is not linked to it, and the demonstration did not already
            pass within the obstacle distance of it.
        bend: (n, 3) demonstrated bend of each sample in its own demonstrated frame,
            ``R(q_i^D)ᵀ·((p_{i−1}^D + p_{i+1}^D)/2 − p_i^D)`` [m]; rows 0 and n − 1 (no two
            neighbours) are zero and carry no bending term.
    """

    n: int
    d_max: float
    slot_ids: tuple[str, ...]
    slot_poses_demo: Array
    receiver: NDArray[np.intp]
    source: NDArray[np.intp]
    offset: Array
    kind: NDArray[np.intp]
    psi: Array
    obstacle_candidate: NDArray[np.bool_]
    bend: Array

    @property
    def start_slot(self) -> int | None:
        """Slot index of the robot start pose, or None when it is not linked."""
        return self.slot_ids.index(START_SLOT_ID) if START_SLOT_ID in self.slot_ids else None

    def reference_links(self, slot: int) -> tuple[NDArray[np.intp], Array]:
        """Samples linked to reference slot ``slot``, and their weights ψ."""
        mask = self.source == self.n + slot
        return self.receiver[mask], self.psi[mask]


def default_d_max(demo: Demonstration) -> float:
    """d_max = 2·s_max, s_max the largest bounding-sphere *diameter* of the references (III-C)."""
    radii = [r.radius for r in demo.references]
    return 2.0 * (2.0 * max(radii)) if radii else 0.0


def psi(distance: Array, d_max: float) -> Array:
    """Weight ψ = (d_max − |p_i^D − p_j^D|)/d_max of a link at demonstrated distance [m] (III-B)."""
    result: Array = (d_max - distance) / d_max
    return result


def demonstrated_bends(poses: Array) -> Array:
    """(n, 3) second differences ``(p_{i−1} + p_{i+1})/2 − p_i`` of the positions of ``poses``
    (n, 7) [m], each in its own sample's frame (``R(q_i)ᵀ·…``); zero at both ends."""
    n = poses.shape[0]
    bend = np.zeros((n, 3))
    if n >= 3:
        p = poses[:, :3]
        world = 0.5 * (p[:-2] + p[2:]) - p[1:-1]
        bend[1:-1] = quat_rotate(quat_conj(poses[1:-1, 3:]), world)
    return bend


def build_links(
    demo: Demonstration,
    d_max: float | None,
    start_link: bool,
    d_start: float | None = None,
    psi_from: str = "reference",
    psi_power: float = 1.0,
) -> Links:
    """The links of ``demo`` with range ``d_max`` [m] (None: :func:`default_d_max`).

    The robot start pose, if ``start_link``, is linked over ``d_start`` [m] (None: ``d_max``).
    ``psi_from="reference"`` measures a reference link's distance from the reference's origin, as
    printed (III-B, III-C); ``"closest"`` from the demonstration's closest approach to it when that
    is within d_max, so the samples where the tool works nearest to an object weigh ψ = 1 and the
    link reaches d_max beyond them, however far from the object's marker the tool works (the
    pushing tool stays 10 cm from the marker of the object it pushes).
    """
    d = default_d_max(demo) if d_max is None else float(d_max)
    if not d > 0.0:
        why = "its references all have radius 0" if demo.references else "it has no references"
        raise InvalidParameters(
            f"d_max: the default 2·s_max is 0 because {why}; set d_max explicitly (--dmax)"
        )
    poses = demo.poses
    slot_ids = [r.id for r in demo.references]
    slot_poses = [r.pose for r in demo.references]

    samples, slots, weights = [], [], []
    dist_to_refs = np.zeros((demo.n, len(demo.references)))
    for k, ref in enumerate(demo.references):
        dist = np.linalg.norm(poses[:, :3] - ref.pose[:3], axis=1)
        dist_to_refs[:, k] = dist
        # How far the link reaches is measured from where the tool comes nearest (III-C's range,
        # derived from the demonstration), or from the marker as printed. A reference that the
        # demonstration never comes within d_max of stays unlinked either way: the tool did not
        # work near it.
        nearest = float(np.min(dist))
        reach = dist - nearest if psi_from == "closest" and nearest < d else dist
        linked = np.flatnonzero(reach < d)
        samples.append(linked)
        slots.append(np.full(linked.size, k))
        weights.append(psi(reach[linked], d) ** psi_power)

    if start_link:
        # The start pose is linked to the *leading* run of samples within d_start: a task that
        # returns to where it started must not be tied to the robot's new start at its end. Its
        # range is its own: the start is not an object, and moving the first d_max of a
        # demonstration rigidly with it fits real demonstrations worse (docs/algorithm.md).
        reach = d if d_start is None else float(d_start)
        dist = np.linalg.norm(poses[:, :3] - poses[0, :3], axis=1)
        outside = np.flatnonzero(dist >= reach)
        run = np.arange(outside[0] if outside.size else demo.n)
        samples.append(run)
        slots.append(np.full(run.size, len(slot_ids)))
        weights.append(psi(dist[run], reach))
        slot_ids.append(START_SLOT_ID)
        slot_poses.append(poses[0])

    m = len(demo.references)
    n = demo.n
    ref_sample = np.concatenate(samples).astype(np.intp) if samples else np.zeros(0, np.intp)
    ref_slot = np.concatenate(slots).astype(np.intp) if slots else np.zeros(0, np.intp)
    ref_weight = np.concatenate(weights) if weights else np.zeros(0)
    slot_array = np.array(slot_poses, dtype=np.float64).reshape(-1, 7)

    linked = np.zeros((n, m), dtype=bool)
    in_refs = ref_slot < m
    linked[ref_sample[in_refs], ref_slot[in_refs]] = True
    radii = np.array([r.radius for r in demo.references], dtype=np.float64)
    near_in_demo = dist_to_refs < 2.0 * radii

    # Successor links both ways (symmetric, III-C): i ← i+1, then i+1 ← i, then the references.
    chain = np.arange(n - 1, dtype=np.intp)
    receiver = np.concatenate((chain, chain + 1, ref_sample))
    source = np.concatenate((chain + 1, chain, n + ref_slot))
    source_poses = np.concatenate((poses, slot_array))[source]
    return Links(
        n=n,
        d_max=d,
        slot_ids=tuple(slot_ids),
        slot_poses_demo=slot_array,
        receiver=receiver,
        source=source,
        offset=relative_pose(source_poses, poses[receiver]),
        kind=np.concatenate(
            (np.full(2 * (n - 1), SUCCESSOR, np.intp), np.full(ref_sample.size, REFERENCE, np.intp))
        ),
        psi=np.concatenate((np.ones(2 * (n - 1)), ref_weight)),
        obstacle_candidate=np.logical_and(~linked, ~near_in_demo),
        bend=demonstrated_bends(poses),
    )
