"""Rigid transfer of a demonstration onto a new situation: the common core of the baselines.

Experiment 1 (Section IV-A) adapts an *output* demonstration to the references of an *input*
demonstration. The simplest answer moves the whole output trajectory with its object: the rigid
transform ``T = t_obj^input · (t_obj^output)⁻¹`` maps the output's object pose onto the input's,
and applying it to every sample keeps the demonstrated relation to the object exactly (and
ignores the new start pose). The ``rigid``, ``dmp`` and ``laplacian`` baselines all start from it.

The *anchor* is the reference that plays "the object": among the references both demonstrations
know, the one the output demonstration ends closest to (a grasp ends at its target; an obstacle
of series S5 is passed on the way). Poses are ``[x, y, z, qx, qy, qz, qw]`` [m] in the robot base
frame, as everywhere in the project.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from shared.engine.model import Demonstration, Reference
from shared.engine.pose import pose_compose, pose_inverse

Array = NDArray[np.float64]


def anchor_reference(demo: Demonstration, known: Mapping[str, Reference]) -> str:
    """Id of the reference of ``demo`` (also in ``known``) nearest to the demonstration's end.

    Raises:
        ValueError: ``demo`` shares no reference with ``known``.
    """
    common = [r for r in demo.references if r.id in known]
    if not common:
        have = ", ".join(r.id for r in demo.references) or "none"
        raise ValueError(
            f"{demo.name}: no reference in common with the new scene "
            f"(demonstration has {have}; scene has {', '.join(known) or 'none'})"
        )
    end = demo.poses[-1, :3]
    distances = [float(np.linalg.norm(r.pose[:3] - end)) for r in common]
    return common[int(np.argmin(distances))].id


def transform_demo_to_scene(demo_pose: Array, scene_pose: Array) -> Array:
    """The rigid transform (a pose, 7 numbers) taking ``demo_pose`` onto ``scene_pose``.

    ``T = scene_pose · demo_pose⁻¹``, so that ``T · demo_pose = scene_pose``.
    """
    result: Array = pose_compose(scene_pose, pose_inverse(demo_pose))
    return result


def apply_transform(transform: Array, poses: Array) -> Array:
    """``transform · pose`` for each row of ``poses`` (…, 7)."""
    result: Array = pose_compose(np.broadcast_to(transform, poses.shape), poses)
    return result


def object_transform(demo: Demonstration, references: Mapping[str, Reference]) -> Array:
    """The rigid transform moving ``demo``'s anchor reference to its pose in ``references``."""
    anchor = anchor_reference(demo, references)
    return transform_demo_to_scene(demo.reference(anchor).pose, references[anchor].pose)


def rigid_copy(demo: Demonstration, transform: Array, name: str | None = None) -> Demonstration:
    """``demo`` with every sample and every reference moved by ``transform`` (e.g. S2-like data)."""
    refs = [
        Reference(r.id, apply_transform(transform, r.pose[None, :])[0], r.radius)
        for r in demo.references
    ]
    return demo.with_poses(apply_transform(transform, demo.poses), refs, name)
