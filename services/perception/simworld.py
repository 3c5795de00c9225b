"""The simulated world of ``--source synthetic``: objects that ``pbd scene move`` moves, and a
camera that renders their markers.

:class:`SimWorld` is the ground truth of the simulation: the pose of every object of the marker
map in the robot base frame [m, xyzw], changed by :meth:`SimWorld.place` (the ``sim/world/set``
queryable) and read by :meth:`SimWorld.snapshot`. :class:`SimWorldCamera` is a
:class:`~shared.perception.sources.FrameSource` that renders each object's markers where the
world puts them (``pose_base_marker = pose_base_object · offset⁻¹``, the inverse of what the
pipeline computes), so the perception pipeline measures the simulated objects exactly as it
would measure real ones: moving an object moves its *rendered marker*, never a reported pose.

The world file (``deploy/perception/world.yml``)::

    references: {cup: [x, y, z, qx, qy, qz, qw], tray: [...]}   # start poses; others: absent
    noise: 1.0      # image noise σ [grey levels]
    blur_px: 0.5    # Gaussian blur σ [px]
    seed: 0         # of the noise generator

No Zenoh here: the service wires the queryables (service.py).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.engine.pose import pose_compose, pose_inverse
from shared.errors import PbdError
from shared.perception.camera import CameraModel
from shared.perception.detect import aruco_dictionary
from shared.perception.errors import PerceptionError
from shared.perception.extrinsics import pose_value
from shared.perception.frames import Array
from shared.perception.markermap import ReferenceMap
from shared.perception.render import Image, Plane, marker_plane, render
from shared.perception.sources import Frame, FrameSource
from shared.perception.yamlfile import read_yaml


class UnknownObject(PbdError, ValueError):
    """A placement names an object the marker map does not know."""


@dataclass(frozen=True)
class WorldConfig:
    """The start of a simulated world, as read from its file.

    Attributes:
        poses: start pose of each object by reference id [m, xyzw]; objects of the map that are
            missing here are not in the world (not rendered) until placed.
        noise: image noise σ [grey levels, 0–255].
        blur_px: Gaussian blur σ [px].
        seed: of the noise generator.
    """

    poses: dict[str, Array] = field(default_factory=dict)
    noise: float = 1.0
    blur_px: float = 0.5
    seed: int = 0


def _nonnegative(doc: dict[str, Any], key: str, default: float, source: str) -> float:
    value = doc.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise PerceptionError(source, key, f"must be a number ≥ 0, got {value!r}")
    return float(value)


def read_world(path: str | Path) -> WorldConfig:
    """Read a world file (see the module docstring); errors name the file and the entry."""
    source = str(path)
    doc = read_yaml(path)
    if not isinstance(doc, dict) or not isinstance(doc.get("references"), dict):
        raise PerceptionError(source, "references", "missing: a map of reference id to pose")
    poses = {
        str(ref): pose_value(pose, source, f"references.{ref}")
        for ref, pose in doc["references"].items()
    }
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise PerceptionError(source, "seed", f"must be a whole number ≥ 0, got {seed!r}")
    return WorldConfig(
        poses,
        _nonnegative(doc, "noise", 1.0, source),
        _nonnegative(doc, "blur_px", 0.5, source),
        seed,
    )


class SimWorld:
    """The simulated objects' poses; thread-safe (queryables write, the camera thread reads).

    ``revision`` grows by one per :meth:`place`, so the camera re-renders only after a change.
    """

    def __init__(self, references: ReferenceMap, start: dict[str, Array]) -> None:
        self.references = references
        self._radius = {s.reference_id: s.radius for s in references.markers.values()}
        self._check(start)
        self._poses = {ref: np.array(pose, dtype=np.float64) for ref, pose in start.items()}
        self._lock = threading.Lock()
        self.revision = 0
        self.changed_at = time.time()  # [s] Unix time of the last change

    def _check(self, ids: Iterable[str]) -> None:
        unknown = [ref for ref in ids if ref not in self._radius]
        if unknown:
            raise UnknownObject(
                f"unknown object {unknown[0]!r} (the marker map has {', '.join(self._radius)})"
            )

    def place(self, update: SceneUpdate) -> SceneUpdate:
        """Move the objects ``update`` names to its poses (the others stay); the new world.

        Radii, ``robot_start`` and obstacles of ``update`` are ignored: the map's radii are the
        truth and the simulated camera sees only the map's markers. Raises :class:`UnknownObject`
        (nothing moves) when a reference is not in the map.
        """
        self._check([r.id for r in update.references])
        with self._lock:
            for ref in update.references:
                self._poses[ref.id] = np.array(ref.pose, dtype=np.float64)
            self.revision += 1
            self.changed_at = time.time()
        return self.snapshot()

    def poses(self) -> tuple[int, dict[str, Array]]:
        """The revision and a copy of every object's pose, taken together."""
        with self._lock:
            return self.revision, {ref: pose.copy() for ref, pose in self._poses.items()}

    def snapshot(self) -> SceneUpdate:
        """The world as a scene: every object placed, ``seq`` = revision, the change time."""
        with self._lock:
            refs = tuple(
                ReferenceEntry(ref, pose, self._radius[ref]) for ref, pose in self._poses.items()
            )
            return SceneUpdate(references=refs, source_time=self.changed_at, seq=self.revision)


class SimWorldCamera(FrameSource):
    """A camera at ``pose_base_camera`` [m, xyzw] looking at a :class:`SimWorld`.

    Frames are stamped with the Unix time at which they are rendered [s]. The noise-free image
    is rendered again only when the world changed (it costs ~40 ms at 1280×720); each frame then
    gets fresh noise, so consecutive measurements jitter as a real camera's do.
    """

    def __init__(
        self,
        world: SimWorld,
        camera: CameraModel,
        pose_base_camera: Array,
        noise: float = 1.0,
        blur_px: float = 0.5,
        seed: int = 0,
    ) -> None:
        self.world, self.camera = world, camera
        self.pose_base_camera = np.asarray(pose_base_camera, dtype=np.float64)
        self.noise, self.blur_px, self.seed = noise, blur_px, seed
        self.name = "synthetic world"
        self._dictionary = aruco_dictionary(world.references.dictionary)
        self._rng = np.random.default_rng(seed)
        self._clean: tuple[int, Image] | None = None  # (world revision, grey image)
        self._count = 0

    def open(self) -> None:
        self._rng, self._count, self._clean = np.random.default_rng(self.seed), 0, None

    def planes(self, poses: dict[str, Array]) -> list[Plane]:
        """The marker planes of the objects at ``poses``."""
        planes = []
        for spec in self.world.references.markers.values():
            pose = poses.get(spec.reference_id)
            if pose is not None:
                pose_base_marker = pose_compose(pose, pose_inverse(spec.offset))
                planes.append(
                    marker_plane(self._dictionary, spec.marker_id, spec.size, pose_base_marker)
                )
        return planes

    def _grey(self) -> Image:
        revision, poses = self.world.poses()
        if self._clean is None or self._clean[0] != revision:
            planes = self.planes(poses)
            bgr = render(self.camera, self.pose_base_camera, planes, blur_px=self.blur_px)
            self._clean = (revision, np.ascontiguousarray(bgr[:, :, 0]))
        return self._clean[1]

    def read(self) -> Frame:
        stamp = time.time()
        grey = self._grey()
        if self.noise > 0.0:
            noise = self._rng.standard_normal(grey.shape, dtype=np.float32) * self.noise
            grey = np.clip(np.rint(grey + noise), 0, 255).astype(np.uint8)
        image = np.asarray(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), np.uint8)
        frame = Frame(image, stamp, self._count, f"synthetic[{self._count}]")
        self._count += 1
        return frame

    def close(self) -> None:
        self._clean = None
