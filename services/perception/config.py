"""The perception service's configuration, parsed once in ``__main__`` and passed down."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from shared.service.lifecycle import ClientConfig

from .core import LOST_AFTER_S

#: The default files: the bundled example's camera, marker map and simulated world.
DEPLOY = Path(__file__).resolve().parents[2] / "deploy" / "perception"


@dataclass(frozen=True)
class PerceptionConfig(ClientConfig):
    """How the perception service runs.

    Attributes (besides the hub options of :class:`ClientConfig`):
        camera: OpenCV calibration YAML (intrinsics).
        markers: the marker → reference map (YAML).
        extrinsics: the camera pose in the robot base frame: a file or seven numbers.
        source: ``synthetic`` (the simulated world), ``camera:N``, ``video:PATH`` or
            ``images:DIR``.
        world: the simulated world's start (``--source synthetic`` only).
        rate_hz: most frames processed per second [Hz]; ≤ 0: as fast as the source delivers.
        deadband_m, deadband_rad: a scene update is published when a reference moved farther
            than this [m] or turned more than this [rad] since the last one (or appeared):
            the engine re-adapts on every update, and must not chase pixel noise.
        lost_after_s: a reference not seen for longer than this is reported lost [s]
            (docs/perception.md, "Lost references"); at least two frame periods.
        reopen_s: pause before reopening a source that stopped delivering [s].
        summary_s: period of the log line with frame rate and timing [s]; ≤ 0: never.
        run_id: the run to record into (``recordings/<run-id>/perception.rrd``); None: none.
        recordings: root folder of the recordings.
        viewer: a live Rerun viewer to stream to as well (``host:port``); None: the file only.
    """

    camera: Path = DEPLOY / "camera.yml"
    markers: Path = DEPLOY / "markers.yml"
    extrinsics: str = str(DEPLOY / "extrinsics.yml")
    source: str = "synthetic"
    world: Path = DEPLOY / "world.yml"
    rate_hz: float = 15.0
    deadband_m: float = 0.001
    deadband_rad: float = math.radians(0.5)
    lost_after_s: float = LOST_AFTER_S
    reopen_s: float = 1.0
    summary_s: float = 30.0
    run_id: str | None = None
    recordings: Path = Path("recordings")
    viewer: str | None = None


def lost_after_error(lost_after_s: float, rate_hz: float) -> str | None:
    """Why ``--lost-after`` is unusable at ``--rate-hz``, or None: the timer can only tell a lost
    reference from one missed in a single frame if it spans at least two frame periods."""
    if not math.isfinite(lost_after_s) or lost_after_s <= 0.0:
        return f"--lost-after: must be a time > 0 s, got {lost_after_s:g}"
    if rate_hz > 0.0 and lost_after_s < 2.0 / rate_hz:
        return (
            f"--lost-after: {lost_after_s:g} s is less than two frames at --rate-hz {rate_hz:g} "
            f"(at least {2.0 / rate_hz:g} s): every reference would be lost between two frames"
        )
    return None
