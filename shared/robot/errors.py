"""The robot library's exceptions: every message says what is wrong and how to fix it."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .feasibility import FeasibilityReport


class RobotError(Exception):
    """Base class of every error raised by :mod:`shared.robot`."""


class RobotModelError(RobotError):
    """A robot description that cannot be loaded or used (missing file, bad URDF, odd joints)."""


class UnknownFrame(RobotModelError):
    """The tool frame named by the caller is not in the robot description."""

    def __init__(self, frame: str, known: Iterable[str]) -> None:
        self.frame = frame
        self.known = sorted(set(known))
        super().__init__(
            f"frame {frame!r} is not in the robot model; pass one of: {', '.join(self.known)}"
        )


class InvalidTrajectory(RobotError, ValueError):
    """A trajectory with bad shapes or numbers (see the message for the field)."""


class DriverError(RobotError):
    """A driver call that cannot be served in the driver's current state."""


class NotConnected(DriverError):
    """A driver call made before ``connect()`` or after ``disconnect()``."""


class UnknownBackend(DriverError):
    """A driver backend name that is not registered."""

    def __init__(self, name: str, known: Iterable[str]) -> None:
        self.name = name
        self.known = sorted(known)
        super().__init__(f"robot backend {name!r} is unknown; known: {', '.join(self.known)}")


class InfeasibleTrajectory(DriverError):
    """A trajectory refused by a driver: samples out of reach or in an obstacle, joints too fast.

    The full :class:`~shared.robot.feasibility.FeasibilityReport` is in ``report``; the robot
    keeps doing what it did before the refused command.
    """

    def __init__(self, report: FeasibilityReport, start_index: int = 0) -> None:
        self.report = report
        self.start_index = start_index
        super().__init__(report.summary(start_index))
