"""The edge fit of :mod:`.edges`, compiled with numba: one marker's corners in ~20 µs.

The NumPy implementation in :mod:`.edges` is the reference. It costs ~1 ms per marker, nearly all
of it Python around a few dozen small array operations, which made the edge fit the larger half
of perception's per-frame cost (docs/performance.md, "Perception"). Here the same steps run as
loops over one marker's four edges:

1. :func:`edge_points`: along each edge, the centroid of the dark → bright intensity gradient
   across it, measured twice (the window re-centred on the edge found the first time), and the
   samples kept whose gradient is strong (> half the edge's median);
2. the caller undistorts those points when the lens has distortion (OpenCV does that);
3. :func:`fit_corners`: a line through each edge's points (total least squares with Huber
   weights, as ``cv2.fitLine(DIST_HUBER)``), and each corner the intersection of its two edges.

Three things differ from the reference. Two are below the edge fit's own error (corner errors
≲ 0.05 px on rendered images, tests/unit/perception/test_perception_edge_kernel.py): the image
is sampled by exact bilinear interpolation on the whole frame, where ``cv2.remap`` rounds the
sample positions to 1/32 px on a crop; and the Huber fit is iterated from the least-squares line
to convergence, where ``cv2.fitLine`` also tries random restarts and stops at 0.01 px. The third
is on a flat patch (no edge at all): a sample without any gradient is not an edge point here, so
the detector's corners stay, where the reference fits lines through the window positions.
"""

from __future__ import annotations

import functools
import logging

import numpy as np
from numpy.typing import NDArray

from shared.jit import jit, warmed_up

from .frames import Array

logger = logging.getLogger(__name__)

#: Samples per edge at most (the reference's cap).
MAX_SAMPLES = 60
#: Fraction of each side kept clear of the corners (as :data:`.edges.END_MARGIN`).
_END_MARGIN = 0.15
#: Spacing of the samples across an edge [px].
_STEP = 0.25
#: cv2.fitLine's Huber constant for ``param = 0`` [px].
_HUBER = 1.345
_HUBER_ITERATIONS = 20


@jit
def _bilinear(image: NDArray[np.uint8], x: float, y: float) -> float:
    """The image at (x, y) [px] by bilinear interpolation; pixels outside the image count as 0
    (``cv2.remap``'s constant border)."""
    height, width = image.shape
    x0 = int(np.floor(x))
    y0 = int(np.floor(y))
    fx = x - x0
    fy = y - y0
    total = 0.0
    for dy in range(2):
        yy = y0 + dy
        if yy < 0 or yy >= height:
            continue
        wy = fy if dy == 1 else 1.0 - fy
        for dx in range(2):
            xx = x0 + dx
            if xx < 0 or xx >= width:
                continue
            wx = fx if dx == 1 else 1.0 - fx
            total += wx * wy * float(image[yy, xx])
    return total


@jit
def edge_points(
    image: NDArray[np.uint8], corners: Array, points: Array, counts: NDArray[np.intp]
) -> None:
    """Sub-pixel points on each edge k (corner k to k + 1) of a marker.

    Args:
        image: the greyscale frame (H, W).
        corners: the detector's corners TL, TR, BR, BL (4, 2) [px].
        points: out (4, MAX_SAMPLES, 2): edge k's points in ``points[k, :counts[k]]`` [px].
        counts: out (4,): how many were found; 0 where fewer than 4 were (the corner stays).
    """
    counts[:] = 0
    sides = np.empty((4, 2))
    lengths = np.empty(4)
    for k in range(4):
        nxt = (k + 1) % 4
        sides[k, 0] = corners[nxt, 0] - corners[k, 0]
        sides[k, 1] = corners[nxt, 1] - corners[k, 1]
        lengths[k] = np.sqrt(sides[k, 0] ** 2 + sides[k, 1] ** 2)
    shortest = lengths.min()
    if shortest < 8.0:
        return
    cx = (corners[0, 0] + corners[1, 0] + corners[2, 0] + corners[3, 0]) / 4.0
    cy = (corners[0, 1] + corners[1, 1] + corners[2, 1] + corners[3, 1]) / 4.0
    # The black border is 1/6 of the side; stay within half of it so inner bits do not intrude.
    half = min(max(shortest / 12.0 - 0.5, 1.5), 4.0)
    n = int(min(max(shortest / 2.0, 6.0), float(MAX_SAMPLES)))
    m = int(np.floor((2.0 * half + 1e-9) / _STEP)) + 1  # offsets -half, -half + step, …
    profile = np.empty(m)
    shift = np.zeros(n)
    total = np.zeros(n)
    for k in range(4):
        dx, dy = sides[k, 0] / lengths[k], sides[k, 1] / lengths[k]
        nx, ny = -dy, dx
        if nx * (corners[k, 0] - cx) + ny * (corners[k, 1] - cy) <= 0.0:
            nx, ny = -nx, -ny  # dark inside, bright outside
        for j in range(n):
            along = _END_MARGIN + (1.0 - 2.0 * _END_MARGIN) * j / (n - 1)
            px = corners[k, 0] + along * sides[k, 0]
            py = corners[k, 1] + along * sides[k, 1]
            s = 0.0
            t = 0.0
            for _ in range(2):  # re-centre the window on the edge found, then measure again
                for o in range(m):
                    offset = s - half + o * _STEP
                    profile[o] = _bilinear(image, px + offset * nx, py + offset * ny)
                t = 0.0
                moment = 0.0
                for o in range(m - 1):
                    g = profile[o + 1] - profile[o]
                    if g > 0.0:  # dark → bright only
                        t += g
                        moment += g * (-half + (o + 0.5) * _STEP)
                if t > 1e-6:
                    s += moment / t
            shift[j] = s
            total[j] = t
            points[k, j, 0] = px + s * nx
            points[k, j, 1] = py + s * ny
        # Drop faint or occluded samples; one without any gradient is no edge (on a flat patch
        # the bilinear weights' rounding leaves ~1e-13 of "gradient" that the median would pass).
        threshold = max(0.5 * np.median(total[:n]), 1e-6)
        kept = 0
        for j in range(n):
            if total[j] > threshold:
                points[k, kept, 0] = points[k, j, 0]
                points[k, kept, 1] = points[k, j, 1]
                kept += 1
        counts[k] = kept if kept >= 4 else 0


@jit
def _fit_line(points: Array, count: int, line: Array) -> bool:
    """A line (vx, vy, x0, y0) through ``points[:count]`` by total least squares with Huber
    weights; False when the points do not define one."""
    weights = np.ones(count)
    for _ in range(_HUBER_ITERATIONS):
        w_sum = 0.0
        mx = 0.0
        my = 0.0
        for i in range(count):
            w_sum += weights[i]
            mx += weights[i] * points[i, 0]
            my += weights[i] * points[i, 1]
        if w_sum <= 0.0:
            return False
        mx /= w_sum
        my /= w_sum
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        for i in range(count):
            ex = points[i, 0] - mx
            ey = points[i, 1] - my
            sxx += weights[i] * ex * ex
            sxy += weights[i] * ex * ey
            syy += weights[i] * ey * ey
        # The direction is the covariance's major eigenvector: at angle ½·atan2(2 sxy, sxx − syy).
        angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
        vx, vy = np.cos(angle), np.sin(angle)
        moved = abs(vx - line[0]) + abs(vy - line[1]) + abs(mx - line[2]) + abs(my - line[3])
        line[0], line[1], line[2], line[3] = vx, vy, mx, my
        if moved < 1e-9:
            break
        for i in range(count):
            d = abs(-vy * (points[i, 0] - mx) + vx * (points[i, 1] - my))
            weights[i] = 1.0 if d <= _HUBER else _HUBER / d
    return True


@jit
def fit_corners(points: Array, counts: NDArray[np.intp], corners: Array, out: Array) -> None:
    """Each corner k moved to the intersection of the lines fitted to edges k − 1 and k.

    ``points``/``counts`` as :func:`edge_points` leaves them (undistorted by the caller when the
    lens has distortion); ``out`` (4, 2) starts as ``corners`` and keeps a corner whose edges
    were not found or are nearly parallel.
    """
    lines = np.zeros((4, 4))
    found = np.zeros(4, dtype=np.bool_)
    for k in range(4):
        if counts[k] >= 4:
            found[k] = _fit_line(points[k], counts[k], lines[k])
    out[:, :] = corners
    for k in range(4):
        before = (k + 3) % 4
        if not (found[before] and found[k]):
            continue
        ax, ay, px, py = lines[before, 0], lines[before, 1], lines[before, 2], lines[before, 3]
        bx, by, qx, qy = lines[k, 0], lines[k, 1], lines[k, 2], lines[k, 3]
        det = ax * (-by) - ay * (-bx)
        if abs(det) < 1e-6:
            continue
        s = ((qx - px) * (-by) - (qy - py) * (-bx)) / det
        out[k, 0] = px + s * ax
        out[k, 1] = py + s * ay


def _warm_up() -> None:
    """Compile (or load from the disk cache) both kernels on a drawn marker; raise on failure."""
    image = np.full((64, 64), 255, dtype=np.uint8)
    image[16:48, 16:48] = 0
    corners = np.array([[16.0, 16.0], [47.0, 16.0], [47.0, 47.0], [16.0, 47.0]])
    points = np.empty((4, MAX_SAMPLES, 2))
    counts = np.zeros(4, dtype=np.intp)
    edge_points(image, corners, points, counts)
    out = np.empty((4, 2))
    fit_corners(points, counts, corners, out)
    if not np.all(np.isfinite(out)):
        raise FloatingPointError("the compiled edge fit gave a non-finite corner")


@functools.cache
def available() -> bool:
    """Whether the compiled edge fit can be used here; compiles it on the first call. Logs a
    warning and returns False when not (the pipeline then uses the NumPy edge fit)."""
    return warmed_up(_warm_up, logger, "perception uses the numpy edge fit")
