"""The robot library's exceptions: every message says what is wrong and how to fix it.

This module imports only the project's base error (:mod:`shared.errors`, which imports
nothing), so that every other module can raise these. The
one error that carries a result, :class:`~shared.robot.feasibility.InfeasibleTrajectory`, lives
beside the report it carries.
"""

from __future__ import annotations

from collections.abc import Iterable

from shared.errors import PbdError


class RobotError(PbdError):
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
