"""Synthetic camera images of textured planes (ArUco markers, calibration boards): no hardware.

Each plane is a greyscale texture of known physical size at a pose in the base frame. It is drawn
by warping the texture with the homography of its projected corners into a canvas supersampled
``supersample``× and then shrunk with ``INTER_AREA``; without the supersampling the detected
corners were biased by up to 0.5 px. The canvas keeps OpenCV's pixel-centre convention: output
pixel ``u`` covers canvas pixels ``s·u … s·u + s − 1``, so ``u_canvas = s·u + (s − 1)/2``.

Lens distortion is not rendered (the pinhole part of the camera model is used), planes are drawn
far to near (no per-pixel occlusion test) and planes seen from behind are skipped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from shared.engine.pose import pose_compose, pose_inverse

from .camera import CameraModel
from .charuco import CharucoSpec
from .frames import Array, rotation_of

Image = NDArray[np.uint8]

#: Texture pixels per marker cell: enough that the warp never magnifies much.
CELL_PX = 40
#: Grey level of the empty table.
BACKGROUND = 110


@dataclass(frozen=True)
class Plane:
    """A flat textured rectangle.

    Attributes:
        texture: greyscale image; its row 0 is the top (+y) edge, column 0 the left (−x) edge.
        width, height: physical size of the whole texture [m].
        pose: the plane frame in the base frame; the texture is centred on its origin, in its
            x–y plane, seen from +z.
    """

    texture: Image
    width: float
    height: float
    pose: Array


def marker_texture(dictionary: cv2.aruco.Dictionary, marker_id: int, quiet_cells: int = 1) -> Image:
    """The marker's image (with its one-cell black border) framed by a white quiet zone."""
    cells = dictionary.markerSize + 2
    tile = np.asarray(
        cv2.aruco.generateImageMarker(dictionary, marker_id, cells * CELL_PX, None, 1), np.uint8
    )
    pad = quiet_cells * CELL_PX
    framed = np.asarray(
        cv2.copyMakeBorder(tile, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255), np.uint8
    )
    return framed


def marker_plane(
    dictionary: cv2.aruco.Dictionary, marker_id: int, size: float, pose: Array, quiet_cells: int = 1
) -> Plane:
    """A marker whose black square has edge ``size`` [m], at ``pose`` (its OpenCV marker frame)."""
    cells = dictionary.markerSize + 2
    full = size * (cells + 2 * quiet_cells) / cells
    return Plane(marker_texture(dictionary, marker_id, quiet_cells), full, full, np.asarray(pose))


def chessboard_plane(cols: int, rows: int, square: float, pose: Array) -> Plane:
    """A chessboard of ``cols``×``rows`` squares of edge ``square`` [m] with a one-square margin."""
    px = CELL_PX
    board = np.full(((rows + 2) * px, (cols + 2) * px), 255, np.uint8)
    for r in range(rows):
        for c in range(cols):
            if (r + c) % 2 == 0:
                board[(r + 1) * px : (r + 2) * px, (c + 1) * px : (c + 2) * px] = 0
    return Plane(board, (cols + 2) * square, (rows + 2) * square, np.asarray(pose))


def charuco_plane(spec: CharucoSpec, pose: Array) -> Plane:
    """The ChArUco board ``spec`` with a one-square white margin, centred on ``pose``."""
    px = CELL_PX * 4  # a square spans several marker cells; keep each cell CELL_PX wide or more
    size = ((spec.cols + 2) * px, (spec.rows + 2) * px)
    texture = np.asarray(spec.board().generateImage(size, marginSize=px, borderBits=1), np.uint8)
    return Plane(texture, (spec.cols + 2) * spec.square, (spec.rows + 2) * spec.square, pose)


def _corners_in_camera(plane: Plane, pose_camera_base: Array) -> Array:
    """The plane's corners TL, TR, BR, BL in the camera frame [m], shape (4, 3)."""
    w, h = plane.width / 2.0, plane.height / 2.0
    local = np.array([[-w, h, 0.0], [w, h, 0.0], [w, -h, 0.0], [-w, -h, 0.0]])
    pose_camera_plane = pose_compose(pose_camera_base, plane.pose)
    corners: Array = local @ rotation_of(pose_camera_plane).T + pose_camera_plane[:3]
    return corners


def _visible(plane: Plane, pose_camera_base: Array, corners: Array) -> bool:
    pose_camera_plane = pose_compose(pose_camera_base, plane.pose)
    normal = rotation_of(pose_camera_plane)[:, 2]
    # Behind the camera, or its printed face turned away from it.
    return bool(np.all(corners[:, 2] > 1e-3) and normal @ pose_camera_plane[:3] < 0.0)


def _canvas_matrix(camera: CameraModel, s: int) -> Array:
    scale = np.array([[s, 0.0, (s - 1) / 2.0], [0.0, s, (s - 1) / 2.0], [0.0, 0.0, 1.0]])
    result: Array = scale @ camera.matrix
    return result


def render(
    camera: CameraModel,
    pose_base_camera: Array,
    planes: Sequence[Plane],
    supersample: int = 4,
    blur_px: float = 0.0,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Image:
    """A BGR image (uint8) of ``planes`` seen by ``camera`` at ``pose_base_camera``.

    ``blur_px`` is the σ [px] of a Gaussian blur (defocus), ``noise`` the σ of additive Gaussian
    noise [grey levels, 0–255], drawn from ``rng`` (seeded by the caller for repeatable tests).
    """
    s = int(supersample)
    canvas = np.full((camera.height * s, camera.width * s), BACKGROUND, np.uint8)
    K = _canvas_matrix(camera, s)
    pose_camera_base = pose_inverse(np.asarray(pose_base_camera, dtype=np.float64))
    drawable = []
    for plane in planes:
        corners = _corners_in_camera(plane, pose_camera_base)
        if _visible(plane, pose_camera_base, corners):
            drawable.append((float(np.mean(corners[:, 2])), plane, corners))
    for _, plane, corners in sorted(drawable, key=lambda d: -d[0]):  # far first
        _warp_into(canvas, plane.texture, (corners / corners[:, 2:3]) @ K.T)
    image = np.asarray(cv2.resize(canvas, camera.size, interpolation=cv2.INTER_AREA), np.uint8)
    if blur_px > 0.0:
        image = np.asarray(cv2.GaussianBlur(image, (0, 0), blur_px), np.uint8)
    if noise > 0.0:
        rng = rng if rng is not None else np.random.default_rng(0)
        noisy = image.astype(np.float64) + rng.normal(0.0, noise, image.shape)
        image = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
    bgr = np.asarray(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR), np.uint8)
    return bgr


def _warp_into(canvas: Image, texture: Image, projected: Array) -> None:
    """Warp ``texture`` onto ``canvas`` where its corners project to ``projected`` (4×3, homog.)."""
    dst = projected[:, :2]
    x0, y0 = np.floor(dst.min(axis=0)).astype(int) - 1
    x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 2
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(x1, canvas.shape[1]), min(y1, canvas.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    th, tw = texture.shape
    # Texture corners are the outer edges of its corner pixels (pixel centres are integers).
    src = np.array([[-0.5, -0.5], [tw - 0.5, -0.5], [tw - 0.5, th - 0.5], [-0.5, th - 0.5]])
    H = cv2.getPerspectiveTransform(src.astype(np.float32), (dst - [x0, y0]).astype(np.float32))
    roi = np.ascontiguousarray(canvas[y0:y1, x0:x1])
    # BORDER_TRANSPARENT leaves the pixels outside the texture as they were: free compositing.
    cv2.warpPerspective(
        texture,
        H,
        (x1 - x0, y1 - y0),
        dst=roi,
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_TRANSPARENT,
    )
    canvas[y0:y1, x0:x1] = roi


def render_depth(camera: CameraModel, pose_base_camera: Array, planes: Sequence[Plane]) -> Array:
    """The depth image [m] (z along the optical axis, 0 where nothing is) of ``planes``."""
    depth = np.zeros((camera.height, camera.width), np.float64)
    pose_camera_base = pose_inverse(np.asarray(pose_base_camera, dtype=np.float64))
    u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
    rays = np.stack((u, v, np.ones_like(u)), axis=-1) @ np.linalg.inv(camera.matrix).T
    order = []
    for plane in planes:
        corners = _corners_in_camera(plane, pose_camera_base)
        if _visible(plane, pose_camera_base, corners):
            order.append((float(np.mean(corners[:, 2])), corners))
    for _, corners in sorted(order, key=lambda d: -d[0]):
        normal = np.cross(corners[1] - corners[0], corners[3] - corners[0])
        # Ray (u, v, 1)·z meets the plane n·x = n·c0 at z = n·c0 / n·ray.
        z = (normal @ corners[0]) / (rays @ normal)
        mask = np.zeros(depth.shape, np.uint8)
        pixels = (corners / corners[:, 2:3]) @ camera.matrix.T
        cv2.fillConvexPoly(mask, np.rint(pixels[:, :2]).astype(np.int32), 1)
        depth[mask > 0] = z[mask > 0]
    return depth
