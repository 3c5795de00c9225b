"""The client's errors: one hierarchy, each error one line, the line ``pbd`` prints.

Every error the client raises is a :class:`ClientError` (a :class:`~shared.errors.PbdError`), and
its text is the one line ``pbd`` prints after ``pbd: error:``. ``exit_status`` is the status
``pbd`` exits with: 2 for what the caller can fix (no hub, no service, a refused request, an
unknown name), 1 for what the cell did (the robot refused or stopped, a wait that ran out).

    ClientError
    ├── HubUnreachable      no hub at the endpoint, or not for this identity
    ├── Unavailable         no service answers a query (not running, or access control)
    │   └── Timeout         a service or a condition did not answer within the timeout
    ├── Refused             a service refused the request (``code``: bad_request, not_found …)
    │   └── UnknownName     a name the cell does not know (``known``, ``suggestions``)
    ├── NotConverged        the engine's trajectory has not converged (and one was required)
    └── RobotFailed         the robot refused, stopped or lost the motion (``status``)
"""

from __future__ import annotations

from collections.abc import Sequence
from difflib import get_close_matches
from typing import TYPE_CHECKING

from shared.errors import PbdError

if TYPE_CHECKING:
    from shared.contract.robot_api import RobotStatus


class ClientError(PbdError):
    """Base of every error of the client; ``str(error)`` is one line for the operator."""

    exit_status = 2


class HubUnreachable(ClientError):
    """No hub answers at the endpoint (not started, another port, or it refused the identity)."""


class Unavailable(ClientError):
    """No service answered a query: it is not running, the hub is gone, or the hub's access
    control refused the query to this identity (it refuses without a word)."""


class Timeout(Unavailable):
    """A service received the query, or a condition was awaited, and the time ran out."""


class Refused(ClientError):
    """A service refused the request; ``code`` is its :class:`ErrorReply` code."""

    def __init__(self, code: str, message: str) -> None:
        self.code = code
        self.message = message
        super().__init__(message if code in ("bad_request", "not_found") else f"{code}: {message}")


class UnknownName(Refused):
    """A name (a demonstration, a reference) the cell does not know, with the close ones."""

    def __init__(self, what: str, name: str, known: Sequence[str]) -> None:
        self.name = name
        self.known = tuple(known)
        self.suggestions = tuple(get_close_matches(name, self.known, n=3, cutoff=0.5))
        super().__init__("not_found", f"{what} {name!r}: {did_you_mean(name, self.known)}")


class NotConverged(ClientError):
    """The engine's current trajectory has not converged, and the call wanted a converged one."""


class RobotFailed(ClientError):
    """The robot did not run the motion to its end: refused, stopped, watchdog, or lost.

    ``status`` is the robot's last status (None when its link was lost).
    """

    exit_status = 1

    def __init__(self, message: str, status: RobotStatus | None = None) -> None:
        self.status = status
        super().__init__(message)


def did_you_mean(name: str, known: Sequence[str]) -> str:
    """``not known; did you mean 'cup'? (known: cup, tray)``, or ``... (nothing is known)``."""
    if not known:
        return "not known (none is)"
    close = get_close_matches(name, list(known), n=3, cutoff=0.5)
    hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
    return f"not known; {hint}(known: {', '.join(known)})"
