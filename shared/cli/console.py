"""What ``pbd`` says besides its output: one-line warnings and errors on stderr."""

from __future__ import annotations

import sys


class UsageError(Exception):
    """Bad command-line use (an option's value, a missing argument): exit status 2."""


def warn(message: str) -> None:
    """Print ``pbd: warning: <message>`` as one line on stderr."""
    print(f"pbd: warning: {' '.join(message.split())}", file=sys.stderr)


def error(message: str) -> None:
    """Print ``pbd: error: <message>`` as one line on stderr."""
    print(f"pbd: error: {' '.join(message.split())}", file=sys.stderr)
