"""The services a benchmark runs, as ``make up`` runs them: real processes on a free loopback port.

``with services(tmp) as cell: cell.start("hub", "--listen", cell.endpoint)`` starts each service
as ``python -m services.NAME`` from the project root, its output in ``tmp/NAME.log``, without
Rerun recordings; leaving the block stops them one by one with SIGINT (the last started first),
killing one that has not ended 5 s later.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

from bench.ports import free_port

REPO = Path(__file__).resolve().parent.parent


class Cell:
    """Running service processes by name, and the hub endpoint they connect to."""

    def __init__(
        self, tmp: Path, env: Mapping[str, str] | None = None, stop_timeout_s: float = 5.0
    ) -> None:
        self.tmp = tmp
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self._env = {**os.environ, "RUST_LOG": "error", "RERUN": "off", **(env or {})}
        self._stop_timeout_s = stop_timeout_s

    def start(self, name: str, *args: str) -> subprocess.Popen[bytes]:
        """Start ``python -m services.NAME ARGS…``; its output goes to ``tmp/NAME.log``."""
        if name in self.procs:
            raise ValueError(f"{name} is already started in this cell")
        with (self.tmp / f"{name}.log").open("wb") as log:
            proc = subprocess.Popen(
                [sys.executable, "-m", f"services.{name}", *args],
                cwd=REPO,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=self._env,
            )
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> str:
        """What service ``name`` has written so far."""
        return (self.tmp / f"{name}.log").read_text(encoding="utf-8", errors="replace")

    def stop(self) -> None:
        """SIGINT to each service in turn, the last started first (the hub last, so that the
        others close their sessions and write their last lines), each killed after the stop
        timeout (5 s by default)."""
        for proc in reversed(self.procs.values()):
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(self._stop_timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@contextlib.contextmanager
def services(
    tmp: Path, env: Mapping[str, str] | None = None, stop_timeout_s: float = 5.0
) -> Iterator[Cell]:
    """A :class:`Cell` whose processes are stopped when the block is left; ``env`` adds to the
    services' environment."""
    cell = Cell(tmp, env, stop_timeout_s)
    try:
        yield cell
    finally:
        cell.stop()
