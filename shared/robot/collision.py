"""Clearance between the whole arm and spherical obstacles, with the URDF's collision geometry.

The engine keeps the *tool point* away from obstacles (III-B); the paper names collision
avoidance with the complete robot model as future work. This module checks it: for every sample
of a joint trajectory, the smallest distance between any collision body of the arm (the URDF's
``<collision>`` shapes, the gripper included) and any obstacle sphere, computed by coal through
Pinocchio (``computeDistances``). The feasibility report counts a distance below
:data:`shared.robot.feasibility.COLLISION_MARGIN` as a collision.

Obstacles are spheres in the base frame: the bounding spheres of the scene's ``obstacles``, the
objects that are not part of the demonstration. The demonstration's references (the cup that the
gripper grasps) are not checked: touching them is the task.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .arm import ArmModel
from .errors import RobotModelError
from .trajectory import Sphere

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Clearances:
    """Per sample, the closest pair of arm body and obstacle.

    Attributes:
        distance: (n,) smallest distance [m] between the arm and any obstacle; negative where
            they overlap (coal's signed distance: the depth for shallow overlaps, more than the
            depth for deep ones).
        body: (n,) name of the arm's collision body of that pair.
        obstacle: (n,) name of the obstacle of that pair.
        nearest: per obstacle, the smallest distance [m] of any arm body to it over all the
            samples (``pbd robot execute`` reports it).
    """

    distance: Array
    body: tuple[str, ...]
    obstacle: tuple[str, ...]
    nearest: Mapping[str, float] = field(default_factory=dict)


class ArmCollision:
    """The arm's collision bodies (from its URDF file) against a set of spheres."""

    def __init__(self, arm: ArmModel, spheres: Sequence[Sphere]) -> None:
        if not spheres:
            raise ValueError("ArmCollision needs at least one obstacle")
        source = Path(arm.source)
        if not source.is_file():
            raise RobotModelError(
                f"{arm.source}: the collision check needs the arm's URDF file for its geometry"
            )
        self._model = arm._model  # the package-private Pinocchio model (ArmModel says so)
        self._data = self._model.createData()
        geometry = pin.buildGeomFromUrdf(self._model, str(source), pin.GeometryType.COLLISION)
        n_bodies = geometry.ngeoms
        if n_bodies == 0:
            raise RobotModelError(f"{arm.source}: no <collision> geometry to check against")
        self._bodies = tuple(str(g.name) for g in geometry.geometryObjects)
        self._names = tuple(s.name for s in spheres)
        for sphere in spheres:
            placement = pin.SE3(np.eye(3), sphere.center)
            # Fixed in the world: parent frame 0 and parent joint 0 (the universe).
            obj = pin.GeometryObject(
                f"obstacle:{sphere.name}", 0, 0, placement, coal.Sphere(sphere.radius)
            )
            obstacle_id = geometry.addGeometryObject(obj)
            for body in range(n_bodies):
                geometry.addCollisionPair(pin.CollisionPair(body, obstacle_id))
        self._geometry = geometry
        self._geometry_data = pin.GeometryData(geometry)
        self._pairs = [(p.first, p.second - n_bodies) for p in geometry.collisionPairs]

    def distance(self, q: Array) -> float:
        """The smallest arm-obstacle distance [m] at one joint vector ``q`` [rad]."""
        pin.computeDistances(self._model, self._data, self._geometry, self._geometry_data, q)
        return float(min(r.min_distance for r in self._geometry_data.distanceResults))

    def clearances(self, q: ArrayLike) -> Clearances:
        """The closest arm-obstacle pair at every row of ``q`` (n, joints) [rad]."""
        qs = np.atleast_2d(np.asarray(q, dtype=np.float64))
        distance = np.empty(qs.shape[0])
        bodies, obstacles = [], []
        nearest = dict.fromkeys(self._names, float("inf"))
        for i, qi in enumerate(qs):
            pin.computeDistances(self._model, self._data, self._geometry, self._geometry_data, qi)
            results = [r.min_distance for r in self._geometry_data.distanceResults]
            for (_, obstacle_index), d in zip(self._pairs, results, strict=True):
                name = self._names[obstacle_index]
                nearest[name] = min(nearest[name], float(d))
            k = int(np.argmin(results))
            distance[i] = results[k]
            body, obstacle = self._pairs[k]
            bodies.append(self._bodies[body])
            obstacles.append(self._names[obstacle])
        return Clearances(distance, tuple(bodies), tuple(obstacles), nearest)
