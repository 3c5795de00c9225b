"""A marker's pose from its four corners, with the planar ambiguity resolved.

``solvePnPGeneric(..., SOLVEPNP_IPPE_SQUARE)`` returns the two poses a square can have under
(near-)affine projection, each with its RMS reprojection error. For a large, close marker the true
one reprojects clearly better; for a small or far marker both fit the noisy corners about equally
well and the wrong one is tilted the other way (by 2× the angle between marker normal and line of
sight, often 90°+). We therefore take the better-fitting solution only when the other's error is at
least ``ambiguity_ratio`` times larger, and otherwise ask a prior, in this order:

1. the previous orientation of the same marker (the one closest in rotation angle wins);
2. the expected direction of the marker's z axis (the table normal for a marker lying flat, or
   "toward the camera"): the solution whose z axis is closest to it wins.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from shared.engine import pose_one

from .camera import CameraModel
from .frames import Array

#: Default error ratio below which the two solutions count as equally plausible.
AMBIGUITY_RATIO = 2.0

ChosenBy = Literal["reprojection", "previous", "normal"]


@dataclass(frozen=True)
class PoseCandidate:
    """One solution: the marker frame in the camera frame [m, xyzw] and its RMS error [px]."""

    pose_camera_marker: Array
    error_px: float


@dataclass(frozen=True)
class MarkerPose:
    """The chosen solution of one marker.

    Attributes:
        pose_camera_marker: the marker frame in the camera frame.
        error_px: its RMS reprojection error [px].
        ratio: the worse solution's error over the better one's (∞ with only one); near 1
            means the corners alone could not tell the solutions apart.
        ambiguous: whether ``ratio`` was below the threshold (so the prior decided).
        chosen_by: what decided.
        candidates: all solutions, best-fitting first.
    """

    pose_camera_marker: Array
    error_px: float
    ratio: float
    ambiguous: bool
    chosen_by: ChosenBy
    candidates: tuple[PoseCandidate, ...]


def marker_object_points(size: float) -> Array:
    """The corners TL, TR, BR, BL of a square of edge ``size`` [m] in its marker frame (4, 3)."""
    h = size / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def solve_candidates(corners: Array, size: float, camera: CameraModel) -> list[PoseCandidate]:
    """Both IPPE solutions for one marker's corners (4, 2) [px], best-fitting first."""
    ok, rvecs, tvecs, errors = cv2.solvePnPGeneric(
        marker_object_points(size),
        np.asarray(corners, dtype=np.float64).reshape(4, 1, 2),
        camera.matrix,
        camera.distortion,
        flags=cv2.SOLVEPNP_IPPE_SQUARE,
    )
    if not ok:
        return []
    errs = np.asarray(errors, dtype=np.float64).reshape(-1)
    found = [
        PoseCandidate(
            pose_one.from_rotvec(np.asarray(r, np.float64), np.asarray(t, np.float64)), float(e)
        )
        for r, t, e in zip(rvecs, tvecs, errs, strict=True)
    ]
    return sorted(found, key=lambda c: c.error_px)


def _z_axis(candidate: PoseCandidate) -> Array:
    return pose_one.z_axis(candidate.pose_camera_marker[3:7])


def choose(
    candidates: list[PoseCandidate],
    previous_camera_marker: Array | None = None,
    normal_camera: Array | None = None,
    ambiguity_ratio: float = AMBIGUITY_RATIO,
) -> MarkerPose:
    """Pick one of ``candidates`` (non-empty, best-fitting first).

    Args:
        previous_camera_marker: the marker's last accepted pose in the camera frame, if any.
        normal_camera: the expected marker z axis in the camera frame (unit); None means "toward
            the camera" (from the marker to the camera centre).
        ambiguity_ratio: error ratio (other / best) below which the prior decides.
    """
    best = candidates[0]
    if len(candidates) == 1:
        return MarkerPose(
            best.pose_camera_marker, best.error_px, np.inf, False, "reprojection", (best,)
        )
    # A perfect fit (0 px) of the best with a worse alternative is unambiguous, not 0/0.
    ratio = candidates[1].error_px / max(best.error_px, 1e-12)
    ambiguous = ratio < ambiguity_ratio
    chosen: PoseCandidate = best
    chosen_by: ChosenBy = "reprojection"
    if ambiguous and previous_camera_marker is not None:
        previous_q = np.asarray(previous_camera_marker[3:7], dtype=np.float64)
        angles = [pose_one.quat_angle(previous_q, c.pose_camera_marker[3:7]) for c in candidates]
        chosen, chosen_by = candidates[int(np.argmin(angles))], "previous"
    elif ambiguous:
        if normal_camera is None:
            position = best.pose_camera_marker[:3]
            normal_camera = -position / np.linalg.norm(position)
        alignment = [float(_z_axis(c) @ normal_camera) for c in candidates]
        chosen, chosen_by = candidates[int(np.argmax(alignment))], "normal"
    return MarkerPose(
        chosen.pose_camera_marker,
        chosen.error_px,
        float(ratio),
        ambiguous,
        chosen_by,
        tuple(candidates),
    )
