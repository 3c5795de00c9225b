"""A synthetic camera: a :class:`FrameSource` that renders a simulated scene of markers.

The scene is a list of :class:`~shared.perception.render.Plane` (markers, chessboards) in the base
frame, or a function of time [s] returning one (moving objects). Frames are stamped
``index / fps``; noise and blur are drawn from a seeded generator, so a run is repeatable. With
``with_depth`` each frame also carries the exact depth image of the planes.
:func:`read_synthetic_scene` builds one from a YAML file: the ``synthetic`` source kind, so that
``pbd perceive sim.yml …`` and a service run with no camera at all.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .camera import CameraModel, read_calibration
from .detect import DEFAULT_DICTIONARY, aruco_dictionary
from .errors import PerceptionError
from .extrinsics import pose_value
from .frames import Array
from .render import Plane, marker_plane, render, render_depth
from .sources import Frame, FrameSource
from .yamlfile import read_yaml

Scene = Sequence[Plane] | Callable[[float], Sequence[Plane]]


class SyntheticCamera(FrameSource):
    """Renders ``scene`` seen by ``camera`` at ``pose_base_camera`` [m, xyzw].

    Args:
        frames: how many frames until the end of the stream (None: endless).
        fps: frame rate of the stamps [Hz].
        noise, blur_px: image noise σ [grey levels] and Gaussian blur σ [px].
        seed: of the noise generator.
        with_depth: attach the depth image [m] to every frame.
    """

    def __init__(
        self,
        camera: CameraModel,
        pose_base_camera: Array,
        scene: Scene,
        frames: int | None = 1,
        fps: float = 30.0,
        noise: float = 0.0,
        blur_px: float = 0.0,
        seed: int = 0,
        with_depth: bool = False,
    ) -> None:
        self.camera, self.pose_base_camera, self.scene = camera, pose_base_camera, scene
        self.frames, self.fps, self.noise, self.blur_px = frames, fps, noise, blur_px
        self.seed, self.with_depth = seed, with_depth
        self.name = "synthetic"
        self._rng = np.random.default_rng(seed)
        self._count = 0

    def open(self) -> None:
        self._rng, self._count = np.random.default_rng(self.seed), 0

    def planes_at(self, stamp: float) -> Sequence[Plane]:
        """The scene at time ``stamp`` [s]."""
        return self.scene(stamp) if callable(self.scene) else self.scene

    def read(self) -> Frame | None:
        if self.frames is not None and self._count >= self.frames:
            return None
        stamp = self._count / self.fps
        planes = self.planes_at(stamp)
        image = render(
            self.camera,
            self.pose_base_camera,
            planes,
            blur_px=self.blur_px,
            noise=self.noise,
            rng=self._rng,
        )
        depth = (
            render_depth(self.camera, self.pose_base_camera, planes) if self.with_depth else None
        )
        frame = Frame(image, stamp, self._count, f"synthetic[{self._count}]", depth)
        self._count += 1
        return frame

    def close(self) -> None:
        self._count = 0


def _camera_from(value: Any, source: str, base: Path) -> CameraModel:
    if isinstance(value, str):
        return read_calibration(base / value)
    if isinstance(value, dict) and set(value) == {"width", "height", "focal_px"}:
        try:
            return CameraModel.pinhole(
                int(value["width"]), int(value["height"]), float(value["focal_px"])
            )
        except (TypeError, ValueError) as exc:
            raise PerceptionError(source, "camera", str(exc)) from exc
    raise PerceptionError(source, "camera", "a calibration file or {width, height, focal_px}")


def _number(doc: dict[str, Any], key: str, default: float, source: str) -> float:
    value = doc.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
        raise PerceptionError(source, key, f"must be a number ≥ 0, got {value!r}")
    return float(value)


def read_synthetic_scene(path: str | Path) -> SyntheticCamera:
    """A synthetic camera from a YAML file (the ``synthetic`` source kind)::

    camera: cam.yml                 # calibration file (relative to this file) or
                                    # {width: 1280, height: 720, focal_px: 900}
    extrinsics: [x, y, z, qx, qy, qz, qw]   # camera pose in the base frame
    dictionary: DICT_4X4_50         # optional
    markers:                        # marker poses in the base frame
      - {marker: 1, size: 0.05, pose: [0.45, 0.0, 0.0, 0, 0, 0, 1]}
    frames: 30                      # optional (1), fps (30), noise (0), blur_px (0), depth
    """
    source = str(path)
    doc = read_yaml(path)
    if isinstance(doc, dict) and "references" in doc and "markers" not in doc:
        raise PerceptionError(
            source,
            "references",
            "a world file of the perception service (--source synthetic --world FILE), not a "
            "synthetic scene; its view is shared/examples/camera/table.png",
        )
    if not isinstance(doc, dict) or not isinstance(doc.get("markers"), list):
        raise PerceptionError(source, "markers", "missing: a synthetic scene lists its markers")
    camera = _camera_from(doc.get("camera"), source, Path(path).parent)
    extrinsics = pose_value(doc.get("extrinsics"), source, "extrinsics")
    try:
        dictionary = aruco_dictionary(str(doc.get("dictionary", DEFAULT_DICTIONARY)))
    except ValueError as exc:
        raise PerceptionError(source, "dictionary", str(exc)) from exc
    planes = []
    for index, entry in enumerate(doc["markers"]):
        where = f"markers[{index}]"
        if not isinstance(entry, dict) or not isinstance(entry.get("marker"), int):
            raise PerceptionError(source, where, "needs marker (an id), size [m] and pose")
        size = _number(entry, "size", 0.0, source)
        if size <= 0.0:
            raise PerceptionError(source, f"{where}.size", "must be > 0 m")
        pose = pose_value(entry.get("pose"), source, f"{where}.pose")
        planes.append(marker_plane(dictionary, entry["marker"], size, pose))
    frames = int(_number(doc, "frames", 1, source))
    fps = _number(doc, "fps", 30.0, source) or 30.0
    noise, blur = _number(doc, "noise", 0.0, source), _number(doc, "blur_px", 0.0, source)
    depth = bool(doc.get("depth", False))
    return SyntheticCamera(camera, extrinsics, planes, max(frames, 1), fps, noise, blur, 0, depth)
