"""The perception service's frame worker: read, process, publish, paced to ``rate_hz``.

A camera read blocks up to a frame period and the pipeline takes ~10–30 ms per 720p frame, so
this runs on its own thread (a daemon: a camera stuck in a driver call must not keep the
process alive). A bad frame is a throttled warning and counted; a failed source is reopened
after ``reopen_s``; a file source gives up after :data:`MAX_BAD_IN_A_ROW` bad frames in a row
and stops at its end. With no usable frame the lost timer runs on the wall clock.
"""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from shared.contract.codec import encode
from shared.contract.session import has_subscribers
from shared.perception.errors import FrameError, SourceUnavailable
from shared.perception.sources import Frame, FrameSource
from shared.service.throttle import Throttle

from .config import PerceptionConfig
from .core import FrameOutcome, PerceptionCore
from .recording import PerceptionRecording
from .sources import SourceSpec

log = logging.getLogger("services.perception")

#: File sources give up after this many bad frames in a row (a video that decodes nothing).
MAX_BAD_IN_A_ROW = 50


class EndOfStream(Exception):
    """The source has no more frames (a video or an image folder ended)."""


class FrameWorker:
    """The frame worker thread; :meth:`start`, then :meth:`shutdown`.

    Args:
        core, source, spec: the pipeline, the open frame source and what it is.
        config: rate, summary and reopen settings.
        recording: the recording the processed frames go to, or None.
        poses_pub, scene_pub: where the reference poses and the scene go.
        throttle: the service's throttled warnings.
    """

    def __init__(
        self,
        core: PerceptionCore,
        source: FrameSource,
        spec: SourceSpec,
        config: PerceptionConfig,
        recording: PerceptionRecording | None,
        poses_pub: zenoh.Publisher,
        scene_pub: zenoh.Publisher,
        throttle: Throttle,
    ) -> None:
        self.core, self.source, self.spec = core, source, spec
        self.config, self.recording = config, recording
        self._poses_pub, self._scene_pub = poses_pub, scene_pub
        self._throttle = throttle
        self._stop = threading.Event()
        self._opened_at = time.time()  # [s] Unix time of stamp 0 of a file source
        # A daemon: a camera stuck in a driver call must not keep the process alive.
        self._thread = threading.Thread(target=self._work, name="perception-worker", daemon=True)

    def start(self) -> None:
        """Start the worker."""
        self._thread.start()

    def shutdown(self, timeout_s: float) -> None:
        """Stop the worker, waiting at most ``timeout_s`` [s] (a camera read may hang)."""
        self._stop.set()
        self._thread.join(timeout_s)

    def _work(self) -> None:
        period_s = 1.0 / self.config.rate_hz if self.config.rate_hz > 0 else 0.0
        next_at = time.monotonic()
        last_summary = time.monotonic()
        bad_in_a_row = 0
        while not self._stop.is_set():
            try:
                frame = self._read()
                if frame is not None:
                    bad_in_a_row = 0 if self._handle(frame) else bad_in_a_row + 1
                else:
                    bad_in_a_row += 1
                    self._tick()
            except EndOfStream:
                log.info("%s: end of stream; no more poses. %s", self.spec, self.core.summary())
                return
            except Exception:  # a bug: say so, count it, keep serving
                self.core.count("internal")
                log.exception("perception worker failed on a frame")
            if not self.spec.live and bad_in_a_row >= MAX_BAD_IN_A_ROW:
                log.error("%s: %d bad frames in a row; giving up", self.spec, bad_in_a_row)
                return
            now = time.monotonic()
            if self.config.summary_s > 0 and now - last_summary >= self.config.summary_s:
                log.info("%s", self.core.summary())
                last_summary = now
            next_at = max(next_at + period_s, now)  # late: do not try to catch up in a burst
            self._stop.wait(next_at - now)

    def _read(self) -> Frame | None:
        """The next frame, None after a bad one; raises EndOfStream at the end."""
        try:
            frame = self.source.read()
        except FrameError as exc:
            count = self.core.count("bad_frame")
            self._throttle.warn("bad_frame", f"bad frame ({count} so far): {exc}")
            return None
        except SourceUnavailable as exc:
            count = self.core.count("source")
            self._throttle.warn("source", f"source failed ({count} so far): {exc}; reopening")
            self._reopen()
            return None
        if frame is None:
            raise EndOfStream
        return frame

    def _reopen(self) -> None:
        self.source.close()
        if self._stop.wait(self.config.reopen_s):
            return
        try:
            self.source.open()
            self._opened_at = time.time()
        except SourceUnavailable as exc:
            self._throttle.warn("reopen", f"cannot reopen: {exc}")

    def _handle(self, frame: Frame) -> bool:
        """Process and publish one frame; False if it was refused."""
        stamp = frame.stamp if self.spec.wall_clock else self._opened_at + frame.stamp
        outcome = self.core.handle_frame(frame, stamp)
        if outcome.error is not None:
            self._throttle.warn("bad_frame", outcome.error)
            self._tick()
            return False
        self._publish(outcome)
        if self.recording is not None and outcome.result is not None:
            self.recording.frame(frame.image, outcome.result, stamp)  # after publishing
        return True

    def _tick(self) -> None:
        """No usable frame: run the lost timer on the wall clock (a failed camera loses all)."""
        self._publish(self.core.tick(time.time()))

    def _publish(self, outcome: FrameOutcome) -> None:
        for note in outcome.notes:  # a reference lost or found again: worth a line each time
            log.warning("%s", note)
        if outcome.poses is not None:
            self._poses_pub.put(encode(outcome.poses))
        if outcome.scene is not None:
            self._scene_pub.put(encode(outcome.scene))
            if not has_subscribers(self._scene_pub):
                # Nobody heard it (no engine yet, or its subscriber not routed): say it again.
                self.core.request_scene()
