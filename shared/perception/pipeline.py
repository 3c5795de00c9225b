"""The perception pipeline: frames in, reference poses in the robot base frame out.

Per frame: detect the markers (:mod:`.detect`), solve each marker's pose and resolve its planar
ambiguity (:mod:`.solve`), optionally correct its distance with depth (:mod:`.depth`), move it into
the base frame with the camera's extrinsics and onto the object with the map's offset, and update
that reference's filter (:mod:`.smoothing`). Markers that are not in the map are ignored (and
listed). When several markers of one reference are seen, the largest in the image is used (its
pose is the most accurate). Every reference of the map is reported every frame: ``seen`` with a
fresh pose, ``unconfirmed`` while a jump waits for confirmation, ``not_seen`` otherwise — the last
pose is then kept with its old stamp, never moved.

The class does no I/O, holds no thread and never imports a middleware: a service feeds it frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from shared.engine import pose_one
from shared.engine.model import Reference

from .camera import CameraModel
from .depth import refine_with_depth
from .detect import DetectorConfig, MarkerDetection, MarkerDetector
from .errors import FrameError
from .extrinsics import IDENTITY
from .frames import Array, rotation_of
from .markermap import MarkerSpec, ReferenceMap
from .smoothing import FilterConfig, PoseFilter
from .solve import AMBIGUITY_RATIO, ChosenBy, choose, solve_candidates
from .sources import Frame

Status = Literal["seen", "unconfirmed", "not_seen"]


@dataclass(frozen=True)
class PipelineConfig:
    """Everything the pipeline needs, parsed once.

    Attributes:
        camera: intrinsics.
        references: the marker → reference map (its dictionary is the detector's).
        pose_base_camera: the camera frame in the robot base frame (extrinsics) [m, xyzw].
        detector: detection options (None: defaults, with the map's dictionary).
        filter: smoothing and outlier rejection.
        ambiguity_ratio: reprojection-error ratio below which a prior resolves the ambiguity.
        prior_max_age_s: a marker's previous pose older than this [s] is not used as a prior.
        use_depth: correct distances with the frame's depth image when it has one.
    """

    camera: CameraModel
    references: ReferenceMap
    pose_base_camera: Array = field(default_factory=lambda: IDENTITY.copy())
    detector: DetectorConfig | None = None
    filter: FilterConfig = field(default_factory=FilterConfig)
    ambiguity_ratio: float = AMBIGUITY_RATIO
    prior_max_age_s: float = 1.0
    use_depth: bool = True


@dataclass(frozen=True)
class MarkerObservation:
    """One mapped marker measured in one frame (before filtering).

    ``pose_base_object`` is the reference's pose it implies [m, xyzw]; ``error_px`` the RMS
    reprojection error, ``ratio``/``ambiguous``/``chosen_by`` as in :class:`.solve.MarkerPose`.
    """

    marker_id: int
    reference_id: str
    pose_base_object: Array
    error_px: float
    ratio: float
    ambiguous: bool
    chosen_by: ChosenBy
    area_px: float
    corners: Array | None = None  # (4, 2) [px] the detected corners (TL, TR, BR, BL)


@dataclass(frozen=True)
class ReferenceEstimate:
    """What the pipeline knows about one reference after a frame.

    Attributes:
        reference_id, radius [m]: from the map.
        status: ``seen`` (updated this frame), ``unconfirmed`` (seen far from the estimate, waiting
            for confirmation) or ``not_seen``.
        pose: the filtered pose in the base frame [m, xyzw]; for ``unconfirmed``/``not_seen`` the
            last accepted one; None if never seen.
        stamp: source time of the last accepted measurement [s], None if never seen.
        observation: this frame's measurement, if the reference's marker was detected.
    """

    reference_id: str
    radius: float
    status: Status
    pose: Array | None
    stamp: float | None
    observation: MarkerObservation | None

    @property
    def seen(self) -> bool:
        """Whether the pose was updated from this frame."""
        return self.status == "seen"

    def reference(self) -> Reference:
        """As the engine's :class:`Reference` (raises ValueError if never seen)."""
        if self.pose is None:
            raise ValueError(f"reference {self.reference_id!r} has not been seen")
        return Reference(self.reference_id, self.pose, self.radius)


@dataclass(frozen=True)
class PerceptionResult:
    """The output of one frame: every reference of the map, in map order."""

    source: str
    index: int
    stamp: float
    references: tuple[ReferenceEstimate, ...]
    ignored_markers: tuple[int, ...]

    def seen(self) -> list[Reference]:
        """The references seen in this frame, as engine references (for a scene)."""
        return [r.reference() for r in self.references if r.seen]


def _area(corners: Array) -> float:
    return float(abs(cv2.contourArea(corners.astype(np.float32))))


class PerceptionPipeline:
    """Turns frames into :class:`PerceptionResult`; keeps per-reference filters between frames."""

    def __init__(self, config: PipelineConfig) -> None:
        self.config = config
        detector = config.detector or DetectorConfig(dictionary=config.references.dictionary)
        self._detector = MarkerDetector(detector, config.camera)
        self._pose_base_camera = np.array(config.pose_base_camera, dtype=np.float64)
        self._pose_camera_base = pose_one.inverse(self._pose_base_camera)
        self._rotation_camera_base = rotation_of(self._pose_camera_base)
        self._radii: dict[str, float] = {}  # a reference's radius: its first marker's
        for spec in config.references.markers.values():
            self._radii.setdefault(spec.reference_id, spec.radius)
        self._filters: dict[str, PoseFilter] = {}
        self._previous: dict[int, tuple[Array, float]] = {}  # marker → (pose_base_marker, stamp)
        self.reset()

    @property
    def edge_fit(self) -> bool:
        """Whether the detector refines its corners with the edge fit."""
        return self._detector.config.edge_fit

    def reset(self) -> None:
        """Forget every estimate (a new scene)."""
        self._filters = {
            ref: PoseFilter(self.config.filter) for ref in self.config.references.reference_ids
        }
        self._previous = {}

    def _check(self, frame: Frame) -> None:
        height, width = frame.image.shape[:2]
        camera = self.config.camera
        if (width, height) != camera.size or frame.image.ndim != 3:
            raise FrameError(
                frame.source,
                None,
                f"image is {width}x{height}, the calibration is for "
                f"{camera.width}x{camera.height} (BGR): wrong camera or resolution?",
            )

    def observe(
        self, detection: MarkerDetection, spec: MarkerSpec, frame: Frame
    ) -> MarkerObservation | None:
        """One mapped marker's measurement in ``frame`` (None if its pose cannot be solved)."""
        candidates = solve_candidates(detection.corners, spec.size, self.config.camera)
        if not candidates:
            return None
        previous = self._previous.get(spec.marker_id)
        prior = None
        # A prior from the future (a stream restarted) or from long ago is no prior.
        if previous is not None and 0.0 <= frame.stamp - previous[1] <= self.config.prior_max_age_s:
            prior = pose_one.compose(self._pose_camera_base, previous[0])
        normal = None
        if spec.normal is not None:
            normal = self._rotation_camera_base @ np.asarray(spec.normal)
        chosen = choose(candidates, prior, normal, self.config.ambiguity_ratio)
        pose_camera_marker = chosen.pose_camera_marker
        if frame.depth is not None and self.config.use_depth:
            pose_camera_marker = refine_with_depth(
                pose_camera_marker, frame.depth, detection.corners
            )
        pose_base_marker = pose_one.compose(self._pose_base_camera, pose_camera_marker)
        return MarkerObservation(
            spec.marker_id,
            spec.reference_id,
            pose_one.compose(pose_base_marker, spec.offset),
            chosen.error_px,
            chosen.ratio,
            chosen.ambiguous,
            chosen.chosen_by,
            _area(detection.corners),
            np.asarray(detection.corners, dtype=np.float64).reshape(4, 2),
        )

    def process(self, frame: Frame) -> PerceptionResult:
        """Detect, solve, filter; the state of every reference after ``frame``."""
        self._check(frame)
        best: dict[str, MarkerObservation] = {}
        ignored: list[int] = []
        for detection in self._detector.detect(frame.image):
            spec = self.config.references.spec(detection.marker_id)
            if spec is None:
                ignored.append(detection.marker_id)
                continue
            observation = self.observe(detection, spec, frame)
            if observation is None:
                continue
            current = best.get(spec.reference_id)
            if current is None or observation.area_px > current.area_px:
                best[spec.reference_id] = observation
        estimates = tuple(self._update(ref, best.get(ref), frame) for ref in self._filters)
        return PerceptionResult(frame.source, frame.index, frame.stamp, estimates, tuple(ignored))

    def _update(
        self, ref: str, observation: MarkerObservation | None, frame: Frame
    ) -> ReferenceEstimate:
        pose_filter = self._filters[ref]
        status: Status = "not_seen"
        if observation is not None:
            outcome = pose_filter.update(observation.pose_base_object, frame.stamp)
            status = "seen" if outcome == "accepted" else "unconfirmed"
            if outcome == "accepted":
                spec = self.config.references.markers[observation.marker_id]
                # Store the marker's own pose for the ambiguity prior of the next frames.
                pose_base_marker = pose_one.compose(
                    observation.pose_base_object, pose_one.inverse(spec.offset)
                )
                self._previous[observation.marker_id] = (pose_base_marker, frame.stamp)
        radius = self._radii[ref]
        pose = None if pose_filter.pose is None else pose_filter.pose.copy()
        return ReferenceEstimate(ref, radius, status, pose, pose_filter.stamp, observation)
