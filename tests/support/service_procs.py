"""Helpers for tests over real Zenoh: free loopback ports, service subprocesses, client sessions.

Services run as real subprocesses (``python -m services.<name>``) with their log in a file that
failing assertions print; every wait has a deadline, and every process and session is closed.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import pytest
import zenoh

from shared.contract.codec import Message, decode
from shared.contract.session import load_config

M = TypeVar("M", bound=Message)

REPO = Path(__file__).resolve().parents[2]
START_TIMEOUT_S = 15.0  # [s] generous: two cores, several Python interpreters starting at once

zenoh.init_log_from_env_or("error")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class Service:
    """A service subprocess and its log file."""

    proc: subprocess.Popen[bytes]
    log: Path

    def log_text(self) -> str:
        return self.log.read_text(errors="replace")

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 5.0) -> float:
        """Send ``sig`` and return how long the process took to exit [s]; fail after timeout
        (a service that hangs at exit never ends; 5 s leaves room for two test workers on two
        cores, where a TLS hub took over 2 s to close its sessions)."""
        start = time.monotonic()
        self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5.0)
            pytest.fail(f"no exit within {timeout_s} s of {sig!r}; log:\n{self.log_text()}")
        return time.monotonic() - start

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5.0)


def start(module: str, args: Sequence[str], log: Path) -> Service:
    """``python -m module args`` from the repository, its output in ``log``."""
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", module, *args],
            cwd=REPO,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, "RUST_LOG": "error"},
        )
    return Service(proc, log)


StartService = Callable[..., Service]

#: A router session in the test process and its endpoint.
Router = tuple[zenoh.Session, str]


def client_session(endpoint: str, timeout_s: float = START_TIMEOUT_S) -> zenoh.Session:
    """A client session of the hub at ``endpoint``; fails after ``timeout_s`` without a hub."""
    return zenoh.open(load_config("client", connect=[endpoint], connect_timeout_s=timeout_s))


def first_message(session: zenoh.Session, key: str, cls: type[M], timeout_s: float, what: str) -> M:
    """The first ``cls`` message published on ``key`` after the call; fails the test after
    ``timeout_s`` [s]."""
    with session.declare_subscriber(key, zenoh.handlers.RingChannel(1)) as sub:
        found: list[M] = []

        def got() -> bool:
            sample = sub.try_recv()
            if sample is not None:
                found.append(decode(sample.payload.to_bytes(), cls))
            return bool(found)

        wait_until(got, timeout_s, what)
        return found[0]


def wait_until(
    condition: Callable[[], bool], timeout_s: float, what: str, poll_s: float = 0.01
) -> None:
    """Poll ``condition`` until it holds; fail the test after ``timeout_s`` [s]."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(poll_s)  # the poll interval of this deadline-bounded wait: the only one
