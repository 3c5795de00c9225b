"""One Rerun recording per run, one ``.rrd`` file per service.

Every service of a run calls :func:`open_recording` with the same ``run_id``; each writes
``<root>/<run-id>/<service>.rrd`` and all use the same application and recording id, so
``rerun <root>/<run-id>/*.rrd`` shows the run as *one* recording.

Choices, measured with rerun-sdk 0.41 (docs/recording.md):
- the file sink has no footer (``write_footer=False``): with a footer the sink keeps per-chunk
  metadata for the whole run, so memory grows with the run's length; without, it stays flat and
  the file is still a valid RRD (``rerun rrd optimize`` adds the footer afterwards);
- a gRPC sink to a viewer is added only when an address is configured *and* something accepts a
  TCP connection there: with nothing listening, ``set_sinks`` with a ``GrpcSink`` blocks 5 s and
  closing waits 5 s more, which a service must not do at start-up;
- ``RERUN=off`` (also ``0``, ``false``, as rerun reads it) gives a recorder that does nothing and
  writes no file, and the loggers skip their work;
- the size is bounded (:mod:`.segments`): the file is cut into numbered segments, each starting
  with the recording's static data again, and a service keeps at most a cap of them per run.
"""

from __future__ import annotations

import logging
import os
import re
import socket
import time
from collections.abc import Callable, Iterable
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from urllib.parse import urlsplit

import rerun as rr
import rerun.blueprint as rrb

from .blueprint import default_blueprint
from .paths import ITERATION, SOURCE_TIME
from .segments import MIB, SegmentPolicy, next_index, prune, segment_path

log = logging.getLogger(__name__)

#: Application id shared by every service: the viewer groups recordings by it.
APPLICATION_ID = "pbd"
#: Default root folder of the recordings (relative to the working directory).
DEFAULT_ROOT = Path("recordings")
#: Values of the ``RERUN`` environment variable with which rerun 0.41 disables logging.
DISABLED_VALUES = frozenset({"0", "off", "false"})
#: How long the viewer probe waits for a TCP connection [s].
VIEWER_PROBE_TIMEOUT = 0.3
#: How long closing waits for the sinks to take the last data [s].
CLOSE_FLUSH_TIMEOUT = 2.0

# Run ids: UTC time to the millisecond, so that their names sort as they were made.
_RUN_ID = re.compile(r"\d{8}T\d{6}\.\d{3}Z")
_SERVICE = re.compile(r"[A-Za-z0-9_\-]+")


def new_run_id(now: datetime | None = None) -> str:
    """A run id from the UTC time ``now`` (default: the current time): ``20261213T222300.123Z``.

    Ids sort lexicographically in time order, and are valid file names and Zenoh key chunks.
    """
    t = (now or datetime.now(UTC)).astimezone(UTC)
    return f"{t:%Y%m%dT%H%M%S}.{t.microsecond // 1000:03d}Z"


def is_run_id(name: str) -> bool:
    """Whether ``name`` has the form of :func:`new_run_id`'s ids."""
    return _RUN_ID.fullmatch(name) is not None


def latest_run(root: Path = DEFAULT_ROOT) -> Path | None:
    """The folder of the newest run under ``root``, or None if there is none.

    Only folders named like :func:`new_run_id` count (``recordings/bench`` and the like are not
    runs); their names sort in time order, which unlike modification times survives a copy.
    """
    if not root.is_dir():
        return None
    runs = sorted(p for p in root.iterdir() if p.is_dir() and is_run_id(p.name))
    return runs[-1] if runs else None


def rerun_disabled() -> bool:
    """True when the ``RERUN`` environment variable switches logging off (read at call time)."""
    return os.environ.get("RERUN", "").strip().lower() in DISABLED_VALUES


def viewer_url(address: str) -> str:
    """The gRPC URL of a viewer given as ``host:port`` or as a full ``rerun+http://…/proxy`` URL."""
    if "://" in address:
        return address
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"viewer address {address!r}: give host:port, e.g. 127.0.0.1:9876")
    return f"rerun+http://{host}:{port}/proxy"


def viewer_listening(url: str, timeout: float = VIEWER_PROBE_TIMEOUT) -> bool:
    """Whether something accepts TCP connections at the viewer ``url`` within ``timeout`` [s]."""
    parts = urlsplit(url)
    default_port = 443 if parts.scheme.endswith("https") else 9876
    try:
        with socket.create_connection(
            (parts.hostname or "127.0.0.1", parts.port or default_port), timeout=timeout
        ):
            return True
    except OSError:
        return False


class Recorder:
    """The recording stream of one service in one run; a no-op when ``stream`` is None.

    Loggers call :meth:`set_time` then :meth:`log`; :meth:`close` (or the ``with`` block) flushes
    and ends the stream. Methods never raise because a viewer went away. With a ``policy`` the
    file is cut into segments (:mod:`.segments`); ``path`` is the segment being written.
    """

    def __init__(
        self,
        service: str,
        run_id: str,
        stream: rr.RecordingStream | None,
        path: Path | None,
        *,
        policy: SegmentPolicy | None = None,
        index: int = 0,
        viewer: str | None = None,
    ) -> None:
        self.service = service
        self.run_id = run_id
        self.path = path
        self._stream = stream
        self._before_close: list[Callable[[], None]] = []
        self._policy = policy
        self._index = index
        self._viewer = viewer  # a gRPC URL that listened at open: every segment streams to it
        self._next_check = 0.0
        # What each new segment starts with: static data by entity path, imported files, layout.
        self._statics: dict[str, tuple[rr.AsComponents, ...]] = {}
        self._files: dict[tuple[Path, str], None] = {}
        self._blueprint: rrb.Blueprint | None = None
        self._layout: Path | None = None  # the layout saved as a file, once a segment needs it
        self._pruned = False

    @property
    def enabled(self) -> bool:
        """False for the no-op recorder (``RERUN=off``, or after :meth:`close`)."""
        return self._stream is not None

    def set_time(self, *, iteration: int | None = None, source_time: float | None = None) -> None:
        """Set the time of the following :meth:`log` calls; a timeline left None is *cleared*.

        Clearing matters: the stream's time is sticky, so a robot state logged after an engine
        iteration would otherwise carry that iteration too.
        """
        if self._stream is None:
            return
        self._stream.reset_time()
        if iteration is not None:
            self._stream.set_time(ITERATION, sequence=iteration)
        if source_time is not None:
            self._stream.set_time(SOURCE_TIME, timestamp=source_time)

    def log(
        self, entity_path: str, *data: rr.AsComponents, static: bool = False, carry: bool = False
    ) -> None:
        """Log archetypes at ``entity_path`` at the current time (or for all times if static).

        ``carry``: also log them, static, at the start of every later segment (the camera's
        calibration: a segment without it could not place its images).
        """
        if self._stream is None or not data:
            return
        self._stream.log(entity_path, data[0], *data[1:], static=static)
        if static or carry:
            self._statics[entity_path] = data
        self._check_size()

    def send_columns(
        self,
        entity_path: str,
        indexes: Iterable[rr.TimeColumn],
        columns: rr.ComponentColumnList,
    ) -> None:
        """Send several rows of ``entity_path`` at once, at the times in ``indexes``."""
        if self._stream is not None:
            self._stream.send_columns(entity_path, indexes, columns)
            self._check_size()

    def before_close(self, hook: Callable[[], None]) -> None:
        """Call ``hook`` when the recorder closes, before the final flush (loggers send what
        they still hold)."""
        self._before_close.append(hook)

    def log_file(self, file_path: Path, *, entity_path_prefix: str, static: bool = True) -> None:
        """Import a file rerun understands (here: a URDF) below ``entity_path_prefix``."""
        if self._stream is None:
            return
        self._stream.log_file_from_path(
            file_path, entity_path_prefix=entity_path_prefix, static=static
        )
        if static:
            self._files[(file_path, entity_path_prefix)] = None
        self._check_size()

    def send_blueprint(self, blueprint: rrb.Blueprint) -> None:
        """Send the viewer layout (the recorder sends :func:`default_blueprint` when opened).

        Every new segment starts with it too, so that a segment opens alone: logged from
        ``<service>.rbl`` beside the segments (written at the first new segment), not sent
        again. rerun-sdk 0.41's ``send_blueprint`` builds a new in-memory blueprint stream on
        each call and never frees it (0.35–1.7 MiB a call, measured); at a segment a second, as
        a 1 kHz scene flood into 2 MiB segments makes them, the engine grew by ~0.9 MiB/s. The
        file holds the same blueprint store and activation command (make active, make
        default) as ``send_blueprint`` sends.
        """
        if self._stream is None:
            return
        self._stream.send_blueprint(blueprint, make_active=True, make_default=True)
        self._blueprint, self._layout = blueprint, None

    def _check_size(self) -> None:
        """Start a new segment once this one has reached the policy's size (looked at once per
        ``check_period_s`` of the policy: a ``stat`` per call would cost at 1 kHz)."""
        if self._policy is None or self.path is None:
            return
        now = time.monotonic()
        if now < self._next_check:
            return
        self._next_check = now + self._policy.check_period_s
        try:
            size = self.path.stat().st_size
        except OSError:  # deleted under us: rerun goes on writing the open file
            return
        if size >= self._policy.segment_bytes:
            self._rotate()

    def _rotate(self) -> None:
        """Go on in the next segment, starting it with the static data; prune the oldest."""
        assert self._stream is not None and self.path is not None and self._policy is not None
        folder = self.path.parent
        self._index = max(self._index + 1, next_index(folder, self.service))
        path = segment_path(folder, self.service, self._index)
        self._stream.set_sinks(*_sinks(path, self._viewer))  # flushes and closes the old file
        self.path = path
        self._stream.send_recording_name(f"{self.run_id} {self.service}")
        if self._blueprint is not None:
            if self._layout is None or not self._layout.is_file():
                self._layout = folder / f"{self.service}.rbl"
                self._blueprint.save(APPLICATION_ID, str(self._layout))
            self._stream.log_file_from_path(self._layout)
        for entity_path, data in self._statics.items():
            self._stream.log(entity_path, data[0], *data[1:], static=True)
        for file_path, prefix in self._files:
            self._stream.log_file_from_path(file_path, entity_path_prefix=prefix, static=True)
        log.info("recording of %s continues in %s", self.service, path)
        deleted = prune(folder, self.service, self._policy.max_segments)
        if deleted and not self._pruned:
            self._pruned = True
            log.warning(
                "recording of %s reached its cap of %.0f MiB in run %s: from now on its oldest "
                "segment is deleted for each new one (first: %s)",
                self.service,
                self._policy.max_bytes / MIB,
                self.run_id,
                deleted[0].name,
            )

    def flush(self, timeout: float = CLOSE_FLUSH_TIMEOUT) -> None:
        """Push what is logged so far to the sinks, waiting at most ``timeout`` [s]."""
        if self._stream is None:
            return
        try:
            self._stream.flush(timeout_sec=timeout)
        except RuntimeError as exc:  # a viewer sink that stopped answering; the file is fine
            log.warning("rerun flush of %s: %s", self.service, exc)

    def close(self) -> None:
        """Flush and end the stream; the recorder is a no-op afterwards."""
        if self._stream is None:
            return
        for hook in self._before_close:
            hook()
        self.flush()
        self._stream.disconnect()
        self._stream = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def recording_id(run_id: str) -> str:
    """The rerun recording id of run ``run_id``: the same in every service of the run."""
    return f"{APPLICATION_ID}-{run_id}"


def _sinks(path: Path, viewer: str | None) -> list[rr.FileSink | rr.GrpcSink]:
    """A footer-less file sink at ``path``, and the viewer's gRPC sink if there is one."""
    sinks: list[rr.FileSink | rr.GrpcSink] = [rr.FileSink(path, write_footer=False)]
    if viewer is not None:
        sinks.append(rr.GrpcSink(viewer))
    return sinks


def open_recording(
    service: str,
    run_id: str,
    root: Path = DEFAULT_ROOT,
    viewer: str | None = None,
    blueprint: rrb.Blueprint | None = None,
    *,
    append: bool = False,
    policy: SegmentPolicy | None = None,
) -> Recorder:
    """Open the recording of ``service`` in run ``run_id``: ``<root>/<run_id>/<service>.rrd``.

    ``viewer`` (``host:port`` or a ``rerun+http://…/proxy`` URL) also streams live to a viewer,
    if one is listening there; otherwise a warning is logged and only the file is written.
    ``blueprint`` replaces :func:`default_blueprint`. With ``RERUN=off`` nothing is written.
    ``append``: a service restarted in the same run starts a new segment after those of its
    predecessor instead of overwriting ``<service>.rrd``. ``policy`` bounds the size
    (default: :meth:`SegmentPolicy.from_env`; raises :class:`~.segments.PolicyError` if bad).
    """
    if not _SERVICE.fullmatch(service):
        raise ValueError(f"service name {service!r}: letters, digits, '_' or '-' only")
    if not run_id or "/" in run_id or run_id in {".", ".."}:
        raise ValueError(f"run id {run_id!r}: one folder name, e.g. from new_run_id()")
    if rerun_disabled():
        return Recorder(service, run_id, None, None)
    policy = policy or SegmentPolicy.from_env()
    folder = root / run_id
    folder.mkdir(parents=True, exist_ok=True)
    index = next_index(folder, service) if append else 0
    path = segment_path(folder, service, index)
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(run_id))
    url = None
    if viewer is not None:
        url = viewer_url(viewer)
        if not viewer_listening(url):
            log.warning("no rerun viewer at %s: recording to %s only", url, path)
            url = None
    stream.set_sinks(*_sinks(path, url))
    stream.send_recording_name(f"{run_id} {service}")
    recorder = Recorder(service, run_id, stream, path, policy=policy, index=index, viewer=url)
    recorder.send_blueprint(blueprint or default_blueprint())
    if append:
        prune(folder, service, policy.max_segments)  # a restart counts against the same cap
    return recorder
