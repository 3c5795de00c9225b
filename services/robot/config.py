"""The robot service's configuration, parsed once in ``__main__`` and passed down."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from shared.service.lifecycle import ClientConfig


@dataclass(frozen=True)
class RobotConfig(ClientConfig):
    """How the robot service runs.

    Attributes (besides the hub options of :class:`ClientConfig`):
        backend: driver backend of :data:`shared.robot.BACKENDS` (``sim``, ``mock``, ``franka``).
        arm: the arm model, a name of :data:`shared.robot.arms.ARMS` or a URDF path.
        tool_frame: the model's frame the tool poses are of.
        robot_ip: the arm's address, for a backend that talks to a real arm (``franka``).
        realtime: a real arm's driver insists on a real-time kernel; False (``--no-realtime``)
            for a simulator of the arm's protocol (franky-sim).
        rate_hz: RobotState publication (and driver polling) rate [Hz].
        follow: execute every converged adapted trajectory without a command.
        retime: slow down the segments that would exceed a joint's velocity limit at the
            demonstrated timing; False refuses such trajectories instead.
        watchdog_s: longest gap between two ``execute`` commands for the running trajectory
            before the arm stops [s] (the commanding side renews its command).
        follow_watchdog_s: with ``follow``, longest gap between two engine messages (status
            heartbeat at 1 Hz, trajectories) before the arm stops [s].
        status_period_s: RobotStatus heartbeat period while nothing changes [s].
        teach_max_s: longest recording [s]; the recording stops there (and says so).
        query_timeout_s: how long a query to the engine may take [s].
        require_digest: refuse an execute command that names no trajectory digest
            (services/robot/approval.py); ``__main__`` turns it on with an identity.
        run_id: the run to record into (``recordings/<run-id>/robot.rrd``); None: no recording.
        recordings: root folder of the recordings.
        viewer: a live Rerun viewer to stream to as well (``host:port``); None: the file only.
    """

    backend: str = "sim"
    arm: str = "lwr7"
    tool_frame: str = "tcp"
    robot_ip: str | None = None
    realtime: bool = True
    rate_hz: float = 100.0
    follow: bool = False
    retime: bool = True
    watchdog_s: float = 0.5
    follow_watchdog_s: float = 3.0
    status_period_s: float = 1.0
    teach_max_s: float = 600.0
    query_timeout_s: float = 2.0
    require_digest: bool = False
    run_id: str | None = None
    recordings: Path = Path("recordings")
    viewer: str | None = None

    def __post_init__(self) -> None:
        for name in ("rate_hz", "watchdog_s", "follow_watchdog_s", "status_period_s"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if self.backend == "franka" and not self.robot_ip:
            raise ValueError("--backend franka needs the arm's address: --robot-ip IP")
