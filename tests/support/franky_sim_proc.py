"""franky-sim (the libfranka protocol served from a MuJoCo FR3) started by a test, by pid.

Each simulator binds its own loopback address (127.0.0.0/8 has room: the robot and hand ports,
1337 and 1338, are fixed by libfranka), so that two runs on one machine do not meet. It is ready
when it prints its "Connect to the server" line, which it does once both ports listen.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from service_procs import wait_until

#: franky-sim loads MuJoCo and Pinocchio and builds its scene: ~10 s here, more when loaded.
READY_TIMEOUT_S = 120.0
READY_LINE = "Connect to the server using"


def require_franky() -> None:
    """Skip (one line) when the optional group is not installed."""
    pytest.importorskip(
        "franky", reason="the optional group .[franka] is not installed (make franka)"
    )
    pytest.importorskip("franky_sim", reason="franky-sim is not installed (make franka)")


@dataclass
class FrankySim:
    """A running franky-sim: its address, process and output."""

    address: str
    proc: subprocess.Popen[str]
    lines: list[str] = field(default_factory=list)

    def output(self) -> str:
        return "".join(self.lines)

    def pause(self) -> None:
        """SIGSTOP its process group: the arm's state stops arriving (a frozen link)."""
        os.killpg(self.proc.pid, signal.SIGSTOP)

    def resume(self) -> None:
        """SIGCONT after :meth:`pause`."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGCONT)

    def kill(self) -> None:
        """SIGKILL its process group (a test of a lost arm)."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10.0)


def loopback_address() -> str:
    """A loopback address of its own for one simulator."""
    return f"127.0.{random.randint(20, 250)}.{random.randint(2, 250)}"


@contextmanager
def franky_sim() -> Iterator[FrankySim]:
    """Start franky-sim (MuJoCo) on a loopback address, wait until it listens, stop it after."""
    require_franky()
    address = loopback_address()
    executable = Path(sys.executable).parent / "franky-sim"
    proc = subprocess.Popen(
        [str(executable), "--hostname", address, "-s", "mujoco"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        start_new_session=True,  # its own process group: stopped, or killed, as a whole
    )
    sim = FrankySim(address, proc)
    assert proc.stdout is not None
    stdout = proc.stdout
    threading.Thread(target=lambda: sim.lines.extend(stdout), daemon=True).start()
    try:
        wait_until(
            lambda: READY_LINE in sim.output() or proc.poll() is not None,
            READY_TIMEOUT_S,
            "franky-sim to listen",
            poll_s=0.05,
        )
        assert proc.poll() is None, f"franky-sim exited: {sim.output()[-2000:]}"
        yield sim
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(15.0)
            except subprocess.TimeoutExpired:
                sim.kill()
