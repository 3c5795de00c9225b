"""The workspace: the box, in the robot base frame, that every pose the engine adapts to lies in.

A pose outside it is a mistake (a unit error, a marker misread, a hostile sender), never a
situation to adapt to: a cup at x = 1e300 m is a finite number, but the energy of the springs
pulling the trajectory to it overflows, and the simulation would turn to NaN. The engine refuses
a scene with any reference, obstacle or robot start outside the box, keeping the previous scene;
refuses a robot state outside it as a start; and refuses to load a demonstration outside it.

The default box holds the simulated cell with a wide margin (deploy/perception/world.yml: the
objects within 0.6 m of the base, the arm's reach ~1.2 m): ``|x|, |y| ≤ 2 m``,
``-0.5 ≤ z ≤ 2.5 m``, and object radii up to 1 m. ``python -m services.engine --workspace
XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX`` sets another one (write ``--workspace=-3,3,...``: a value
starting with ``-`` needs the ``=``).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from shared.contract.fields import Array
from shared.contract.messages import ReferenceEntry, SceneUpdate

_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned box [m] in the robot base frame and the largest object radius [m]."""

    low: tuple[float, float, float] = (-2.0, -2.0, -0.5)  # [m] x, y, z
    high: tuple[float, float, float] = (2.0, 2.0, 2.5)  # [m] x, y, z
    max_radius: float = 1.0  # [m] a bigger sphere is not an object of the cell

    def __post_init__(self) -> None:
        for axis, lo, hi in zip(_AXES, self.low, self.high, strict=True):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(
                    f"workspace {axis}: need finite {axis}min < {axis}max, got {lo}, {hi}"
                )
        if not (np.isfinite(self.max_radius) and self.max_radius > 0.0):
            raise ValueError(f"workspace radius: must be > 0 m, got {self.max_radius}")

    def describe(self) -> str:
        """The box as the log shows it: ``x -2..2, y -2..2, z -0.5..2.5 m``."""
        spans = (
            f"{a} {lo:g}..{hi:g}" for a, lo, hi in zip(_AXES, self.low, self.high, strict=True)
        )
        return ", ".join(spans) + f" m, radius ≤ {self.max_radius:g} m"

    def outside(self, what: str, position: Array) -> str | None:
        """Why ``position`` (3,) [m] of ``what`` is outside the box, or None when inside."""
        for axis, value, lo, hi in zip(_AXES, position, self.low, self.high, strict=True):
            if not lo <= value <= hi:
                return (
                    f"{what} {axis} = {value:.6g} m is outside the workspace "
                    f"({lo:g} ≤ {axis} ≤ {hi:g} m)"
                )
        return None

    def scene_violation(self, scene: SceneUpdate) -> str | None:
        """The first pose or radius of ``scene`` outside the workspace, or None."""
        found = self.objects_violation(scene.references, "reference")
        found = found or self.objects_violation(scene.obstacles, "obstacle")
        if found is None and scene.robot_start is not None:
            found = self.outside("robot_start", scene.robot_start[:3])
        return found

    def objects_violation(self, objects: Iterable[ReferenceEntry], kind: str) -> str | None:
        """The first object of ``objects`` outside the box or too big, or None."""
        for obj in objects:
            found = self.outside(f"{kind} {obj.id!r}", obj.pose[:3])
            if found is not None:
                return found
            if obj.radius > self.max_radius:
                return (
                    f"{kind} {obj.id!r} radius {obj.radius:.6g} m is larger than the "
                    f"workspace allows ({self.max_radius:g} m)"
                )
        return None

    def path_violation(self, what: str, poses: Array) -> str | None:
        """The first of ``poses`` (n, 7) outside the box, naming its row, or None."""
        low, high = np.asarray(self.low), np.asarray(self.high)
        bad = np.flatnonzero(np.any((poses[:, :3] < low) | (poses[:, :3] > high), axis=1))
        if bad.size == 0:
            return None
        return self.outside(f"{what} sample {int(bad[0])}", poses[int(bad[0]), :3])


def parse_workspace(text: str) -> Workspace:
    """``XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX`` [m] (commas or spaces) → a :class:`Workspace`;
    raises ``argparse.ArgumentTypeError`` (the option's error line) with the reason."""
    parts = text.replace(",", " ").split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 6:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected 6 numbers XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX [m]"
        )
    x0, x1, y0, y1, z0, z1 = values
    try:
        return Workspace(low=(x0, y0, z0), high=(x1, y1, z1))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
