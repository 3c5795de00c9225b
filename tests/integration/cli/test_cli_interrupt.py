"""Ctrl-C ends pbd even when the cleanup it starts hangs (shared/cli/interrupt.py): a real
process, a real SIGINT."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from shared.cli import interrupt

#: A process that installs the guard and then, once interrupted, cleans up for ever.
HANGING = """
import sys, time
from shared.cli import interrupt
interrupt.install(grace_s=0.5)
try:
    print("ready", flush=True)  # inside: the interrupt may come at once
    time.sleep(60)
finally:
    time.sleep(60)  # a session close that never returns
"""

#: A process whose cleanup ends in time: the usual unwinding, the usual status.
PROMPT = """
import sys, time
from shared.cli import interrupt
interrupt.install(grace_s=5.0)
try:
    print("ready", flush=True)
    time.sleep(60)
except KeyboardInterrupt:
    print("cleaned up", flush=True)
    sys.exit(3)
"""


def _interrupted(code: str) -> tuple[int, str, float]:
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30.0)
    return proc.returncode, out, time.monotonic() - sent


def test_a_cleanup_that_hangs_is_ended_after_the_grace_time() -> None:
    status, _, took = _interrupted(HANGING)
    assert status == interrupt.STATUS
    assert took < 10.0  # the sleeps would take 60 s


def test_a_prompt_cleanup_ends_the_process_as_it_chooses() -> None:
    status, out, _ = _interrupted(PROMPT)
    assert status == 3 and "cleaned up" in out
