"""The size policy of recordings: numbered segments, and a cap per service per run.

A service records ``<run>/<service>.rrd`` until the file reaches ``segment_bytes``; it then goes
on in ``<service>.1.rrd``, ``<service>.2.rrd``, … and once a service's segments in the run
exceed ``max_bytes`` the oldest are deleted, so a run keeps the newest ``max_bytes`` of each
service however long it lasts. A service restarted in the same run (the launcher restarts a
dead one) continues with the next free number instead of overwriting what its predecessor
recorded. Each new segment starts with the static data of the recording (the robot's model,
the demonstration, colours, the camera calibration, the layout), so every segment opens on its
own; together (``rerun <run>/*.rrd``) they are one recording, as every file of a run is.

Defaults: 64 MiB segments, 512 MiB per service per run (docs/recording.md: an idle ``make up``
writes ~230 MB an hour over all services, the 1 kHz scene flood ~1.5 MB/s into the engine's).
``PBD_RECORDING_CAP_MB`` and ``PBD_RECORDING_SEGMENT_MB`` in the environment change them (the
launcher's ``--recording-cap`` and ``--recording-segment`` set them for its services); both are
read when a recording is opened.
"""

from __future__ import annotations

import contextlib
import os
import re
from dataclasses import dataclass
from pathlib import Path

from shared.errors import PbdError

MIB = 1024 * 1024
#: Default size of one segment [bytes].
DEFAULT_SEGMENT_BYTES = 64 * MIB
#: Default cap of one service's segments in one run [bytes].
DEFAULT_MAX_BYTES = 512 * MIB
CAP_ENV = "PBD_RECORDING_CAP_MB"
SEGMENT_ENV = "PBD_RECORDING_SEGMENT_MB"
#: How often the recorder looks at the size of its segment [s]: the overshoot of a segment is
#: what a service writes in this time (~1.5 MB under the 1 kHz flood).
CHECK_PERIOD_S = 1.0


class PolicyError(PbdError, ValueError):
    """A size setting that is not a positive number, or a cap smaller than a segment."""


@dataclass(frozen=True)
class SegmentPolicy:
    """Segment size and per-service cap [bytes]; the cap holds at least one segment.

    ``check_period_s``: how often the recorder looks at its segment's size [s].
    """

    segment_bytes: int = DEFAULT_SEGMENT_BYTES
    max_bytes: int = DEFAULT_MAX_BYTES
    check_period_s: float = CHECK_PERIOD_S

    def __post_init__(self) -> None:
        if self.segment_bytes <= 0 or self.max_bytes <= 0:
            raise PolicyError(f"recording sizes must be positive, got {self}")
        if self.max_bytes < self.segment_bytes:
            raise PolicyError(
                f"recording cap {self.max_bytes / MIB:g} MiB is smaller than one segment "
                f"({self.segment_bytes / MIB:g} MiB)"
            )

    @property
    def max_segments(self) -> int:
        """How many segments of one service a run keeps (the current one included)."""
        return max(1, self.max_bytes // self.segment_bytes)

    @classmethod
    def from_env(cls, env: dict[str, str] | None = None) -> SegmentPolicy:
        """The policy of :data:`CAP_ENV` and :data:`SEGMENT_ENV` [MiB], else the defaults."""
        env = dict(os.environ) if env is None else env
        return cls(
            segment_bytes=_mib(env, SEGMENT_ENV, DEFAULT_SEGMENT_BYTES),
            max_bytes=_mib(env, CAP_ENV, DEFAULT_MAX_BYTES),
        )


def _mib(env: dict[str, str], name: str, default: int) -> int:
    text = env.get(name, "").strip()
    if not text:
        return default
    try:
        value = float(text)
    except ValueError:
        raise PolicyError(f"{name}={text!r}: expected a size in MiB, e.g. 512") from None
    if not value > 0 or value == float("inf"):
        raise PolicyError(f"{name}={text!r}: expected a positive size in MiB")
    return int(value * MIB)


def segment_path(folder: Path, service: str, index: int) -> Path:
    """Segment ``index`` of ``service``: ``service.rrd`` for 0, ``service.<index>.rrd`` after."""
    return folder / (f"{service}.rrd" if index == 0 else f"{service}.{index}.rrd")


def segments(folder: Path, service: str) -> list[tuple[int, Path]]:
    """The segments of ``service`` in ``folder``, oldest first."""
    pattern = re.compile(rf"{re.escape(service)}(?:\.(\d+))?\.rrd")
    found = []
    if folder.is_dir():
        for path in folder.iterdir():
            match = pattern.fullmatch(path.name)
            if match:
                found.append((int(match.group(1) or 0), path))
    return sorted(found)


def next_index(folder: Path, service: str) -> int:
    """The number of the next segment of ``service`` (0 when it has none)."""
    existing = segments(folder, service)
    return existing[-1][0] + 1 if existing else 0


def prune(folder: Path, service: str, keep: int) -> list[Path]:
    """Delete the oldest segments of ``service`` so that ``keep`` remain; returns the deleted."""
    existing = segments(folder, service)
    doomed = [path for _, path in existing[: max(0, len(existing) - keep)]]
    for path in doomed:
        path.unlink(missing_ok=True)
    return doomed


def total_bytes(folder: Path, service: str) -> int:
    """The size of every segment of ``service`` in ``folder`` [bytes]."""
    total = 0
    for _, path in segments(folder, service):
        with contextlib.suppress(FileNotFoundError):  # pruned meanwhile
            total += path.stat().st_size
    return total
