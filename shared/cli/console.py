"""What ``pbd`` prints: its output (stdout or a file) and one-line warnings and errors on stderr."""

from __future__ import annotations

import sys

from shared.errors import PbdError


class UsageError(PbdError):
    """Bad command-line use (an option's value, a missing argument): exit status 2."""


def warn(message: str) -> None:
    """Print ``pbd: warning: <message>`` as one line on stderr."""
    print(f"pbd: warning: {' '.join(message.split())}", file=sys.stderr)


def error(message: str) -> None:
    """Print ``pbd: error: <message>`` as one line on stderr."""
    print(f"pbd: error: {' '.join(message.split())}", file=sys.stderr)


def emit(text: str, output: str | None) -> None:
    """Write a command's result to the file ``output``, or to stdout when it is None or ``-``."""
    if output is None or output == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        # Imported here: the formats pull in the engine's model (SciPy), which a command that
        # prints to stdout should not wait for.
        from shared.formats.json_io import write_text

        write_text(output, text)
