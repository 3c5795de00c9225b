"""Perception: reference poses in the robot base frame from ArUco markers seen by a camera.

The paper (Section IV-A) locates the objects of a scene with AR markers seen by an overhead
RGB-D camera; this package does that with OpenCV's ArUco module. The pieces, one per module:

- :mod:`.sources` — frame sources (V4L2 camera, video file, image folder) behind
  :class:`FrameSource`; :mod:`.synthetic` renders simulated markers (:mod:`.render`);
  :mod:`.source_kinds` is the one registry of kinds (``SOURCE_KINDS``, ``open_source``);
- :mod:`.camera` (intrinsics, OpenCV calibration YAML), :mod:`.extrinsics` (camera pose in the
  base frame), :mod:`.markermap` (marker → reference map);
- :mod:`.detect` + :mod:`.edges` (markers and sub-pixel corners), :mod:`.solve` (pose and planar
  ambiguity), :mod:`.depth` (RGB-D distance correction), :mod:`.smoothing` (filter, outliers);
- :mod:`.pipeline` — :class:`PerceptionPipeline`, pure: frame in, :class:`PerceptionResult` out;
  :mod:`.records` turns results into JSON; :mod:`.calibration` computes intrinsics.

Units: metres, seconds, pixels; poses ``[x, y, z, qx, qy, qz, qw]``. See docs/perception.md.
"""

from .camera import CameraModel, read_calibration, write_calibration
from .detect import DetectorConfig, MarkerDetection, MarkerDetector
from .errors import FrameError, PerceptionError, SourceUnavailable
from .extrinsics import parse_extrinsics
from .markermap import MarkerSpec, ReferenceMap, read_reference_map
from .pipeline import (
    MarkerObservation,
    PerceptionPipeline,
    PerceptionResult,
    PipelineConfig,
    ReferenceEstimate,
)
from .records import result_to_json, result_to_scene
from .smoothing import FilterConfig, PoseFilter
from .source_kinds import SOURCE_KINDS, open_source
from .sources import Frame, FrameSource, ImageFolder, V4L2Camera, VideoFile
from .synthetic import SyntheticCamera

__all__ = [
    "SOURCE_KINDS",
    "CameraModel",
    "DetectorConfig",
    "FilterConfig",
    "Frame",
    "FrameError",
    "FrameSource",
    "ImageFolder",
    "MarkerDetection",
    "MarkerDetector",
    "MarkerObservation",
    "MarkerSpec",
    "PerceptionError",
    "PerceptionPipeline",
    "PerceptionResult",
    "PipelineConfig",
    "PoseFilter",
    "ReferenceEstimate",
    "ReferenceMap",
    "SourceUnavailable",
    "SyntheticCamera",
    "V4L2Camera",
    "VideoFile",
    "open_source",
    "parse_extrinsics",
    "read_calibration",
    "read_reference_map",
    "result_to_json",
    "result_to_scene",
    "write_calibration",
]
