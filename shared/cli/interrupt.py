"""Ctrl-C always ends ``pbd``: the interrupt unwinds the command as usual (its sessions close,
exit status 130), and should that cleanup hang, the process ends anyway after
:data:`GRACE_S`.

Why a deadline: a Zenoh session's close, or a subscriber's undeclare, can block on the network
or on a callback thread; a user pressing Ctrl-C must not be left with a command that waits on
them (seen once in CI: ``pbd watch`` still running 30 s after its SIGINT).
"""

from __future__ import annotations

import os
import signal
import threading
from types import FrameType

#: How long the cleanup after Ctrl-C may take before the process ends regardless [s].
GRACE_S = 5.0
#: The exit status of a command ended by Ctrl-C (128 + SIGINT, as a shell reports it).
STATUS = 130


def install(grace_s: float = GRACE_S) -> None:
    """Make SIGINT raise KeyboardInterrupt and arm a deadline of ``grace_s`` [s] for the rest."""

    def interrupted(signum: int, frame: FrameType | None) -> None:
        deadline = threading.Timer(grace_s, os._exit, args=(STATUS,))
        deadline.daemon = True  # a cleanup that ends in time ends the process as usual
        deadline.start()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupted)
