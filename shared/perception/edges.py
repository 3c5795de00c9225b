"""Corner refinement by fitting lines to the marker's four outer edges.

``CORNER_REFINE_SUBPIX`` (``cornerSubPix``) finds the corner of a black square on white about
0.15–0.2 px *inside* the square, because the window around an L-shaped corner is not symmetric;
the square looks smaller and the marker ~0.3 % farther than it is (≈2 mm at 0.6 m). Every edge is
symmetric across itself, though: here each edge is located at many points along the side — the
centroid of the intensity gradient across it — a line is fitted through them, and adjacent lines
are intersected. On rendered images this removed the bias (corner errors ≲ 0.05 px).

The refinement starts from the detector's corners and keeps a corner when anything looks wrong
(too few edge samples, a move beyond :data:`MAX_SHIFT_PX`). With lens distortion the edge points
are undistorted before fitting, so that the edges are straight, and the corners distorted back.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from . import edge_kernel
from .camera import CameraModel
from .frames import Array

#: A refined corner farther than this from the detector's [px] means the fit went wrong.
MAX_SHIFT_PX = 1.5
#: Fraction of each side kept clear of the corners (where the neighbouring edge interferes).
END_MARGIN = 0.15


def _profiles(gray: NDArray[np.float32], points: Array, normals: Array, offsets: Array) -> Array:
    """Bilinear samples at ``points + offset·normal``: (sides, n, 2) → (sides, n, offsets)."""
    xy = points[:, :, None, :] + offsets[None, None, :, None] * normals[:, None, None, :]
    map_x = np.ascontiguousarray(xy[..., 0].reshape(-1, offsets.size), dtype=np.float32)
    map_y = np.ascontiguousarray(xy[..., 1].reshape(-1, offsets.size), dtype=np.float32)
    sampled = cv2.remap(gray, map_x, map_y, cv2.INTER_LINEAR)
    return np.asarray(sampled, dtype=np.float64).reshape(*points.shape[:2], offsets.size)


def _edge_points(gray: NDArray[np.float32], corners: Array) -> list[Array | None]:
    """Sub-pixel points [px] on each edge k (corner k to k + 1), or None where too few were found.

    All four edges are sampled in one batch (one ``remap`` per pass): per-edge calls cost more in
    Python overhead than in arithmetic.
    """
    sides = np.roll(corners, -1, axis=0) - corners  # (4, 2)
    lengths = np.linalg.norm(sides, axis=1)
    if np.min(lengths) < 8.0:
        return [None] * 4
    directions = sides / lengths[:, None]
    normals = np.stack((-directions[:, 1], directions[:, 0]), axis=1)
    outward = np.einsum("ij,ij->i", normals, corners - corners.mean(axis=0)) > 0.0
    normals = np.where(outward[:, None], normals, -normals)  # dark inside, bright outside
    # The black border is 1/6 of the side; stay within half of it so inner bits do not intrude.
    half = float(np.clip(np.min(lengths) / 12.0 - 0.5, 1.5, 4.0))
    n = int(np.clip(np.min(lengths) / 2.0, 6, 60))
    along = np.linspace(END_MARGIN, 1.0 - END_MARGIN, n)
    points = corners[:, None, :] + along[None, :, None] * sides[:, None, :]  # (4, n, 2)
    offsets = np.arange(-half, half + 1e-9, 0.25)
    mid = (offsets[:-1] + offsets[1:]) / 2.0
    shift = np.zeros((4, n))
    total = np.zeros((4, n))
    for _ in range(2):  # re-centre the window on the edge found, then measure again
        prof = _profiles(gray, points + shift[..., None] * normals[:, None, :], normals, offsets)
        grad = np.clip(np.diff(prof, axis=2), 0.0, None)  # dark → bright only
        total = grad.sum(axis=2)
        shift = np.where(total > 1e-6, shift + (grad @ mid) / np.maximum(total, 1e-6), shift)
    edges: list[Array | None] = []
    for k in range(4):
        strong = total[k] > 0.5 * np.median(total[k])  # drop faint or occluded samples
        found = points[k] + shift[k][:, None] * normals[k]
        edges.append(found[strong] if np.count_nonzero(strong) >= 4 else None)
    return edges


def _undistort(points: Array, camera: CameraModel | None) -> Array:
    if camera is None or not np.any(camera.distortion):
        return points
    out = cv2.undistortPoints(
        points.reshape(-1, 1, 2), camera.matrix, camera.distortion, P=camera.matrix
    )
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _distort(points: Array, camera: CameraModel | None) -> Array:
    if camera is None or not np.any(camera.distortion):
        return points
    ones = np.ones((len(points), 1))
    rays = np.hstack((points, ones)) @ np.linalg.inv(camera.matrix).T
    zero = np.zeros(3)
    out, _ = cv2.projectPoints(rays, zero, zero, camera.matrix, camera.distortion)
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _intersect(line_a: Array, line_b: Array) -> Array | None:
    """Intersection of two lines given as (vx, vy, x0, y0), or None when nearly parallel."""
    da, pa, db, pb = line_a[:2], line_a[2:], line_b[:2], line_b[2:]
    det = da[0] * (-db[1]) - da[1] * (-db[0])
    if abs(det) < 1e-6:
        return None
    rhs = pb - pa
    s = (rhs[0] * (-db[1]) - rhs[1] * (-db[0])) / det
    point: Array = pa + s * da
    return point


def refine_corners(
    gray: NDArray[np.uint8], corners: Array, camera: CameraModel | None = None
) -> Array:
    """Corners TL, TR, BR, BL (4, 2) [px] moved onto the intersections of the fitted edges.

    ``camera`` is only needed for its lens distortion (None: treat the image as distortion-free).
    Runs the compiled edge fit (:mod:`.edge_kernel`) where numba works, the NumPy one otherwise.
    """
    if edge_kernel.available():
        return refine_corners_compiled(gray, corners, camera)
    return refine_corners_numpy(gray, corners, camera)


def refine_corners_compiled(
    gray: NDArray[np.uint8], corners: Array, camera: CameraModel | None = None
) -> Array:
    """:func:`refine_corners` with the compiled kernels of :mod:`.edge_kernel`."""
    # numba types a read-only array apart: it would compile a second kernel (seconds) here.
    corners = np.array(corners, dtype=np.float64)  # a copy, writeable and contiguous
    image = np.ascontiguousarray(gray, dtype=np.uint8)
    if not image.flags.writeable:
        image = image.copy()
    points = np.zeros((4, edge_kernel.MAX_SAMPLES, 2))
    counts = np.zeros(4, dtype=np.intp)
    edge_kernel.edge_points(image, corners, points, counts)
    start = corners
    distorted = camera is not None and bool(np.any(camera.distortion))
    if distorted:
        # The edges are straight only without the lens's distortion: fit them undistorted.
        points = _undistort(points.reshape(-1, 2), camera).reshape(points.shape)
        start = _undistort(corners, camera)
    fitted = np.empty((4, 2))
    edge_kernel.fit_corners(points, counts, start, fitted)
    moved = np.any(fitted != start, axis=1)
    if distorted and np.any(moved):
        fitted[moved] = _distort(fitted[moved], camera)
    # Written so that a NaN shift keeps the detector's corner too, as the reference does.
    keep = ~moved | ~(np.linalg.norm(fitted - corners, axis=1) <= MAX_SHIFT_PX)
    fitted[keep] = corners[keep]
    return fitted


def refine_corners_numpy(
    gray: NDArray[np.uint8], corners: Array, camera: CameraModel | None = None
) -> Array:
    """:func:`refine_corners` in NumPy and OpenCV: the reference of the compiled edge fit."""
    # Work on the marker's neighbourhood only: converting a whole 720p frame per marker cost more
    # than the fit itself.
    margin = 8
    x0, y0 = np.maximum(np.floor(corners.min(axis=0)).astype(int) - margin, 0)
    x1, y1 = np.ceil(corners.max(axis=0)).astype(int) + margin + 1
    image = gray[y0:y1, x0:x1].astype(np.float32)
    origin = np.array([x0, y0], dtype=np.float64)
    local = corners - origin
    lines: list[Array | None] = []
    for points in _edge_points(image, local):
        if points is None:
            lines.append(None)
            continue
        undistorted = _undistort(points + origin, camera).astype(np.float32)
        fitted = cv2.fitLine(undistorted, cv2.DIST_HUBER, 0, 0.01, 0.01)
        lines.append(np.asarray(fitted, dtype=np.float64).reshape(4))
    refined = corners.copy()
    for k in range(4):
        before, after = lines[(k - 1) % 4], lines[k]  # the edges meeting at corner k
        if before is None or after is None:
            continue
        point = _intersect(before, after)
        if point is None:
            continue
        point = _distort(point.reshape(1, 2), camera).reshape(2)
        if np.linalg.norm(point - corners[k]) <= MAX_SHIFT_PX:
            refined[k] = point
    return refined
