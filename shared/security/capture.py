"""Zenoh's own log (Rust, written to file descriptor 1) read back line by line in Python.

The secure hub needs the access control's TRACE lines (shared/security/audit.py), which only
Zenoh's Rust logger writes. :func:`capture_stdout` puts a pipe in place of descriptor 1 and a
daemon thread hands every line to a callback; lines the callback does not keep go on to the
original standard output. The pipe is enlarged so that a burst of lines does not make Zenoh's
writer wait on the reader.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import threading
from collections.abc import Callable

#: fcntl's F_SETPIPE_SZ (Linux): the pipe's buffer size.
_F_SETPIPE_SZ = 1031
PIPE_BYTES = 1 << 20  # [bytes] ~5,000 lines of Zenoh's TRACE log


def capture_stdout(keep: Callable[[str], bool]) -> threading.Thread:
    """Route descriptor 1 through ``keep(line)``; a line it returns False for is passed on to
    the original standard output. Returns the reader thread (a daemon)."""
    read_fd, write_fd = os.pipe()
    # Not Linux, or above the system's limit: the default size still works.
    with contextlib.suppress(OSError):
        fcntl.fcntl(write_fd, _F_SETPIPE_SZ, PIPE_BYTES)
    original = os.dup(1)
    os.dup2(write_fd, 1)
    os.close(write_fd)

    def pump() -> None:
        with os.fdopen(read_fd, "r", errors="replace") as lines, os.fdopen(original, "w") as out:
            for line in lines:
                try:
                    kept = keep(line)
                except Exception:  # the reader must never stop: Zenoh's writer would block
                    kept = False
                if not kept:
                    out.write(line)
                    out.flush()

    thread = threading.Thread(target=pump, name="zenoh-log", daemon=True)
    thread.start()
    return thread
