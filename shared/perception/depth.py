"""RGB-D: correcting a marker's distance with the depth image.

A single marker's distance comes from its apparent size, the least certain part of its pose (the
error grows with the square of the distance). When the camera also gives a depth image — aligned
with the colour image (same intrinsics and size), values in metres along the optical axis (z, as
RGB-D drivers deliver it), 0 or NaN where there is no measurement — the marker's position is moved
along its viewing ray so that its z equals the median depth of the valid pixels inside the
marker's quadrilateral (shrunk a little, so that edge pixels mixing marker and background do not
count). The orientation is kept. With too few valid pixels the pose is left as it was.
"""

from __future__ import annotations

import cv2
import numpy as np

from .frames import Array

#: Fewer valid depth pixels than this inside a marker leaves its pose unchanged.
MIN_DEPTH_PIXELS = 12
#: The quadrilateral is shrunk toward its centre by this factor before sampling.
SHRINK = 0.8


def marker_depth(depth: Array, corners: Array) -> float | None:
    """Median depth [m] inside the marker's corners (4, 2) [px], or None without enough pixels."""
    centre = corners.mean(axis=0)
    quad = centre + SHRINK * (corners - centre)
    mask = np.zeros(depth.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.rint(quad).astype(np.int32), 1)
    values = depth[mask > 0]
    values = values[np.isfinite(values) & (values > 0.0)]
    if values.size < MIN_DEPTH_PIXELS:
        return None
    return float(np.median(values))


def refine_with_depth(pose_camera_marker: Array, depth: Array, corners: Array) -> Array:
    """The marker pose with its position scaled along the viewing ray to the measured depth."""
    measured = marker_depth(depth, corners)
    z = float(pose_camera_marker[2])
    if measured is None or z <= 0.0:
        return pose_camera_marker
    refined = pose_camera_marker.copy()
    refined[:3] *= measured / z  # the ray through the camera centre and the marker centre
    return refined
