"""What the perception service records to Rerun: the camera, its frames, markers, trajectories.

``recordings/<run-id>/perception.rrd`` (docs/recording.md), all stamped with the frame's Unix
source time so they line up with the engine and the robot:

- the calibration once at start: intrinsics, resolution (Pinhole) and extrinsics (Transform3D);
- the image at most :data:`IMAGE_RATE_HZ` times a second, JPEG-encoded at
  :data:`JPEG_QUALITY`: a raw 1280×720 frame is ~1.1 MiB in the file (~17 MiB/s at 15 Hz) and
  takes ~5 ms to log, a JPEG ~1.6 ms and, for the synthetic scene, ~6 KiB (a real camera's
  richer images compress less). Full resolution is kept, because a downscaled image would not
  line up with the pinhole, the marker corners and the projected trajectories, all in pixels of
  the calibrated size;
- the corners of the mapped markers measured in every processed frame (cheap: a few points);
- the engine's latest adapted trajectory (``engine/trajectory``, latest wins) projected into the
  image, once per new trajectory, with the frame that follows it.

The demonstration is not projected: it is not in the engine's trajectory message, and fetching
it from the demostore would make perception depend on a third service (and a query on its frame
worker) for an overlay the engine's recording already has in 3-D
(``engine/trajectory/demonstration``).

Everything goes through :class:`GuardedRecording`: the first failure is one warning and
recording stops; perception goes on publishing.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shared.contract.messages import AdaptedTrajectory
from shared.perception.pipeline import PerceptionResult, PipelineConfig
from shared.recording import CameraLogger
from shared.recording.guard import GuardedRecording
from shared.recording.recorder import Recorder

log = logging.getLogger("services.perception.recording")

#: The service's file in the run folder: ``<recordings>/<run-id>/perception.rrd``.
SERVICE = "perception"
#: Most images logged per second [Hz] (a third of the 15 Hz frames).
IMAGE_RATE_HZ = 5.0
#: JPEG quality of the logged images (1–100).
JPEG_QUALITY = 75


class PerceptionRecording:
    """Perception's recording in one run; a no-op without a recorder.

    Args:
        recorder: the run's recorder, or None to record nothing.
        pipeline: the pipeline's configuration (intrinsics, resolution, extrinsics).
        image_rate_hz: most images logged per second [Hz]; markers and trajectories are
            logged with every processed frame regardless.
    """

    def __init__(
        self,
        recorder: Recorder | None,
        pipeline: PipelineConfig,
        image_rate_hz: float = IMAGE_RATE_HZ,
    ) -> None:
        self.guard = GuardedRecording(recorder, log)
        self.pipeline = pipeline
        self.image_period_s = 1.0 / image_rate_hz
        self.logger: CameraLogger | None = None
        self.images = 0  # images logged so far
        self.trajectories = 0  # adapted trajectories projected so far
        self._image_at = -float("inf")  # time.monotonic() of the last image [s]
        self._latest: AdaptedTrajectory | None = None  # set by the Zenoh callback
        self._projected: AdaptedTrajectory | None = None

    @classmethod
    def open(
        cls, run_id: str | None, root: Path, viewer: str | None, pipeline: PipelineConfig
    ) -> PerceptionRecording:
        """Open ``<root>/<run_id>/perception.rrd``; without a run id, or if it fails, a no-op."""
        return cls(GuardedRecording.open_for(SERVICE, run_id, root, viewer, log), pipeline)

    @property
    def enabled(self) -> bool:
        """Whether anything is still being recorded."""
        return self.guard.enabled

    def start(self) -> None:
        """Log the calibration (once: perception's calibration does not change in a run)."""
        self.guard.run(self._log_calibration)

    def trajectory(self, msg: AdaptedTrajectory) -> None:
        """The engine published ``msg`` (from a Zenoh callback: one assignment, latest wins)."""
        self._latest = msg

    def frame(self, image: NDArray[np.uint8], result: PerceptionResult, source_time: float) -> None:
        """One processed frame taken at ``source_time`` [s, Unix time] (the frame worker)."""
        self.guard.run(lambda: self._log_frame(image, result, source_time))

    def close(self) -> None:
        """Close the file (at shutdown)."""
        self.guard.close()

    def _log_calibration(self) -> None:
        self.logger = CameraLogger(self.guard.recorder_or_raise())
        camera = self.pipeline.camera
        self.logger.log_calibration(
            camera.matrix, camera.size, self.pipeline.pose_base_camera, time.time()
        )

    def _log_frame(
        self, image: NDArray[np.uint8], result: PerceptionResult, source_time: float
    ) -> None:
        assert self.logger is not None
        now = time.monotonic()
        if now - self._image_at >= self.image_period_s:
            self.logger.log_image(image, source_time, jpeg_quality=JPEG_QUALITY)
            self._image_at = now
            self.images += 1
        observations = [r.observation for r in result.references if r.observation is not None]
        corners = [o.corners for o in observations if o.corners is not None]
        ids = [o.marker_id for o in observations if o.corners is not None]
        # Logged even when empty, so that markers that left the view disappear from the image.
        self.logger.log_markers(np.reshape(corners, (-1, 4, 2)), np.asarray(ids), source_time)
        latest = self._latest
        if latest is not None and latest is not self._projected:
            self._projected = latest
            self.logger.log_trajectories(source_time, adapted=latest.poses[:, :3])
            self.trajectories += 1
