"""What perception records: the camera image, its calibration, markers, projected trajectories.

Trajectories are projected into the image *here* (:func:`project_points`) and logged as 2-D line
strips under the pinhole, rather than logged in 3-D under the camera entity for the viewer to
project: the 2-D overlay is then exactly what the pixel maths of perception would give, it can
be tested without a viewer, and it shows in the 2-D camera view as well as on the frustum.

Conventions: intrinsics ``K`` is the 3×3 pixel-from-camera matrix of OpenCV; the camera frame is
OpenCV's (x right, y down, z forward: rerun's ``RDF``); ``pose_base_camera`` is the camera's pose
``[x, y, z, qx, qy, qz, qw]`` in the robot base frame (it maps camera coordinates to base).
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np
import rerun as rr
from numpy.typing import ArrayLike, NDArray

from shared.engine.pose import quat_conj, quat_rotate

from . import paths
from .recorder import Recorder

F64 = NDArray[np.float64]

MARKER_COLOR = (255, 0, 255)
DEMO_COLOR = (40, 180, 60)
ADAPTED_COLOR = (220, 40, 40)
#: Points closer to the camera plane than this [m] are not projected (behind or at the lens).
MIN_DEPTH = 1e-3


def project_points(
    points_base: ArrayLike, K: ArrayLike, pose_base_camera: ArrayLike
) -> tuple[F64, NDArray[np.bool_]]:
    """Pixel coordinates (N, 2) of base-frame points (N, 3) [m], and which are in front.

    ``u = K · p_cam / z_cam`` with ``p_cam = R⁻¹ (p_base − t)`` for the camera pose (t, R) in the
    base frame. Points behind the camera get NaN pixels and False in the mask.
    """
    p = np.asarray(points_base, dtype=np.float64).reshape(-1, 3)
    pose = np.asarray(pose_base_camera, dtype=np.float64).reshape(7)
    p_cam = quat_rotate(np.broadcast_to(quat_conj(pose[3:]), (p.shape[0], 4)), p - pose[:3])
    front = p_cam[:, 2] > MIN_DEPTH
    uvw = p_cam @ np.asarray(K, dtype=np.float64).reshape(3, 3).T
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = uvw[:, :2] / uvw[:, 2:3]
    uv[~front] = np.nan
    return uv, front


def visible_runs(uv: F64, front: NDArray[np.bool_]) -> list[F64]:
    """Split a projected polyline where it passes behind the camera: runs of ≥ 2 points."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], front.astype(np.int8), [0]))))
    return [uv[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= 2]


class CameraLogger:
    """Logs one camera: calibration, frames, detected markers and projected trajectories.

    :meth:`log_calibration` must come before :meth:`log_trajectories` (projection needs it).
    """

    def __init__(self, recorder: Recorder) -> None:
        self.recorder = recorder
        self._K: F64 | None = None
        self._pose: F64 | None = None

    def log_calibration(
        self,
        K: ArrayLike,
        resolution: tuple[int, int],
        pose_base_camera: ArrayLike,
        source_time: float,
    ) -> None:
        """Intrinsics ``K`` (3×3) [px], ``resolution`` (width, height) [px], camera pose in the
        base frame; logged as a Transform3D on ``camera`` and a Pinhole on ``camera/image``."""
        self._K = np.asarray(K, dtype=np.float64).reshape(3, 3)
        self._pose = np.asarray(pose_base_camera, dtype=np.float64).reshape(7)
        rec = self.recorder
        if not rec.enabled:
            return
        rec.set_time(source_time=source_time)
        rec.log(
            paths.CAMERA,
            rr.Transform3D(
                translation=self._pose[:3], quaternion=rr.Quaternion(xyzw=self._pose[3:])
            ),
            carry=True,
        )
        rec.log(
            paths.CAMERA_IMAGE,
            rr.Pinhole(
                image_from_camera=self._K,
                resolution=[float(resolution[0]), float(resolution[1])],
                camera_xyz=rr.ViewCoordinates.RDF,
            ),
            carry=True,
        )

    def log_image(
        self,
        image: NDArray[np.uint8],
        source_time: float,
        bgr: bool = True,
        jpeg_quality: int | None = None,
    ) -> None:
        """One camera frame (H, W) grey or (H, W, 3) colour; OpenCV frames are BGR.

        ``jpeg_quality`` (1–100) stores it JPEG-encoded (with OpenCV: ~1.6 ms for 1280×720 at
        75, 4× faster than rerun's own ``compress``) instead of raw (~1.1 MiB a frame).
        """
        rec = self.recorder
        if not rec.enabled:
            return
        rec.set_time(source_time=source_time)
        colour = image.ndim == 3 and image.shape[2] == 3
        if jpeg_quality is not None:
            # imencode takes BGR (or grey); an RGB frame is swapped first.
            bgr_image = image if bgr or not colour else cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
            ok, data = cv2.imencode(".jpg", bgr_image, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
            if not ok:
                raise ValueError(f"cannot JPEG-encode an image of shape {image.shape}")
            rec.log(
                paths.CAMERA_IMAGE,
                rr.EncodedImage(contents=data.tobytes(), media_type="image/jpeg"),
            )
            return
        model: Literal["BGR", "RGB", "L"] = ("BGR" if bgr else "RGB") if colour else "L"
        rec.log(paths.CAMERA_IMAGE, rr.Image(image, color_model=model))

    def log_markers(self, corners: ArrayLike, ids: ArrayLike, source_time: float) -> None:
        """Detected marker corners (M, 4, 2) [px] (TL, TR, BR, BL as OpenCV gives them) and ids."""
        rec = self.recorder
        if not rec.enabled:
            return
        c = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
        labels = [str(int(i)) for i in np.asarray(ids).reshape(-1) for _ in range(4)]
        rec.set_time(source_time=source_time)
        rec.log(
            paths.CAMERA_MARKERS,
            rr.Points2D(c, labels=labels, colors=[MARKER_COLOR], radii=3.0, show_labels=False),
        )

    def log_trajectories(
        self,
        source_time: float,
        demonstration: ArrayLike | None = None,
        adapted: ArrayLike | None = None,
    ) -> None:
        """Base-frame trajectory positions (n, 3) [m] projected into the image as 2-D strips."""
        if self._K is None or self._pose is None:
            raise RuntimeError("log_calibration() first: projecting needs intrinsics and pose")
        rec = self.recorder
        if not rec.enabled:
            return
        rec.set_time(source_time=source_time)
        for path, points, colour in (
            (paths.CAMERA_DEMONSTRATION, demonstration, DEMO_COLOR),
            (paths.CAMERA_ADAPTED, adapted, ADAPTED_COLOR),
        ):
            if points is None:
                continue
            runs = visible_runs(*project_points(points, self._K, self._pose))
            strips = [r.astype(np.float32) for r in runs]
            rec.log(path, rr.LineStrips2D(strips, colors=[colour]))
