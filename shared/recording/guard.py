"""The rule every recording service follows: recording never stops or blocks the service.

:class:`GuardedRecording` owns one :class:`Recorder`. :meth:`GuardedRecording.run` calls a
logging function only while recording works; the first exception (a full disk, a bug in a
logger) is logged once as a warning and switches recording off, and the service goes on.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path

from .recorder import Recorder, open_recording


class GuardedRecording:
    """A service's recorder, or None (no run id, ``RERUN=off``, or after a failure).

    Thread-safe: :meth:`run` holds a lock, because rerun's loggers keep state of their own
    (the tool path, the last calibration) and are not.
    """

    def __init__(self, recorder: Recorder | None, log: logging.Logger) -> None:
        self.recorder = recorder if recorder is not None and recorder.enabled else None
        self.log = log
        self._lock = threading.Lock()

    @classmethod
    def open_for(
        cls, service: str, run_id: str | None, root: Path, viewer: str | None, log: logging.Logger
    ) -> Recorder | None:
        """``<root>/<run_id>/<service>.rrd``, or None with a log line (no run id, or it cannot
        be opened: the service then runs without a recording)."""
        if run_id is None:
            log.info("no --run-id: not recording")
            return None
        try:
            # append: a service the launcher restarted continues the run in a new segment.
            recorder = open_recording(service, run_id, root, viewer, append=True)
        except Exception as exc:
            log.warning(
                "cannot record run %s under %s (%s); running without recording", run_id, root, exc
            )
            return None
        if recorder.enabled:
            log.info("recording to %s", recorder.path)
        return recorder

    @property
    def enabled(self) -> bool:
        """Whether anything is still being recorded."""
        return self.recorder is not None

    def recorder_or_raise(self) -> Recorder:
        """The recorder, for a logger made inside :meth:`run` (raises once it is closed)."""
        if self.recorder is None:
            raise RuntimeError("the recording is closed")
        return self.recorder

    def run(self, fn: Callable[[], None]) -> None:
        """Call ``fn`` if recording is on; an exception from it switches recording off."""
        with self._lock:
            if self.recorder is None:
                return
            try:
                fn()
            except Exception as exc:  # never let the recording take the service down
                self._fail(exc)

    def close(self) -> None:
        """Send what is pending and close the file (at shutdown); later calls do nothing."""
        with self._lock:
            recorder, self.recorder = self.recorder, None
        if recorder is None:
            return
        try:
            recorder.close()
        except Exception as exc:
            self.log.warning("closing the recording: %s", exc)

    def _fail(self, exc: BaseException) -> None:
        self.log.warning(
            "recording failed (%s: %s); the service continues without it", type(exc).__name__, exc
        )
        recorder, self.recorder = self.recorder, None
        if recorder is not None:
            try:
                recorder.close()
            except Exception as close_exc:  # the file may be what broke; nothing more to do
                self.log.warning("closing the broken recording: %s", close_exc)
