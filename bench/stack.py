"""The services a benchmark runs, as ``make up`` runs them: real processes on a free loopback port.

``with services(tmp) as cell: cell.start("hub", "--listen", cell.endpoint)`` starts each service
as ``python -m services.NAME`` from the project root, its output in ``tmp/NAME.log``, without
Rerun recordings; leaving the block stops them one by one with SIGINT (the last started first),
killing one that has not ended 5 s later. :func:`load` stores a demonstration and loads it into
the engine.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

import zenoh

from bench.ports import free_port
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import DemonstrationMsg
from shared.contract.session import request
from shared.contract.topics import Topics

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

    def start_store(self) -> None:
        """The hub, listening on :attr:`endpoint`, and the demonstration store on a fresh SQLite
        file in :attr:`tmp`: what every bench that loads a demonstration starts first."""
        self.start("hub", "--listen", self.endpoint)
        self.start("demostore", "--db", str(self.tmp / "demos.sqlite"), "--connect", self.endpoint)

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


def load(session: zenoh.Session, demo: DemonstrationMsg, timeout_s: float = 30.0) -> DemoRef:
    """Put ``demo`` into the store and load it into the engine; the stored reference."""
    topics = Topics()
    ref = request(session, topics.demostore("put"), demo, DemoRef)
    request(session, topics.engine_load(), DemoRef(ref.name), DemoRef, timeout_s)
    return ref
