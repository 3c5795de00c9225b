"""The stack as ``make up`` starts it (``python -m services.launcher`` on a free port, recordings
in a temporary folder), and a watcher of its liveliness tokens, for the fault tests.

Every wait has a deadline; whatever a failed test leaves running is killed.
"""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import psutil
import pytest
import zenoh
from service_procs import REPO, client_session, free_port, wait_until

from shared.contract.demostore_api import DemoCatalog
from shared.contract.messages import EngineStatus, SceneUpdate
from shared.contract.robot_api import RobotStatus
from shared.contract.session import ServiceError, request
from shared.contract.topics import Topics

UP_TIMEOUT_S = 240.0  # [s] five interpreters and a cold engine load (compiling) on 2 busy cores
TOPICS = Topics()
#: Every liveliness token of the launched stack (perception also declares ``simworld``).
TOKENS = ("hub", "demostore", "engine", "perception", "simworld", "robot")
#: The warm spares of the launched stack once it is up: one per started process.
SPARES = 5


@dataclass
class Up:
    """A running launcher, its endpoint, recordings folder and output lines."""

    proc: subprocess.Popen[str]
    endpoint: str
    recordings: Path
    lines: list[str] = field(default_factory=list)

    def output(self) -> str:
        return "".join(self.lines)

    def pid(self, service: str) -> int:
        """The pid of the running service, as the launcher's last start of it says (a warm
        spare of it runs beside it under a similar command line)."""
        starts = re.findall(rf"launcher  \| (?:re)?started {service} \(pid (\d+)", self.output())
        if not starts:
            raise LookupError(f"no start of {service}; launcher output:\n{self.output()[-3000:]}")
        pid = int(starts[-1])
        if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
            raise LookupError(f"{service} (pid {pid}) is not running:\n{self.output()[-3000:]}")
        return pid

    def spares_ready(self, service: str) -> int:
        """How many warm spares of ``service`` have said they are ready so far."""
        return self.output().count(f"{service:<10}| warm spare ready")

    def await_spare(self, service: str) -> None:
        """Wait until ``service`` has an unused warm spare (each restart uses one; the next is
        ready seconds later): a restart is quick from then on."""
        used = self.output().count(f"restarted {service} (")
        self.wait(lambda: self.spares_ready(service) > used, 60.0, f"a spare of {service}")

    def wait(self, condition: Callable[[], bool], timeout_s: float, what: str) -> None:
        """:func:`wait_until`, failing with the tail of the launcher's output."""
        try:
            wait_until(condition, timeout_s, what)
        except pytest.fail.Exception as exc:
            pytest.fail(f"{exc}; launcher output:\n{self.output()[-4000:]}")

    def kill(self, service: str) -> int:
        """SIGKILL the service's process; returns the pid it had."""
        pid = self.pid(service)
        psutil.Process(pid).send_signal(signal.SIGKILL)
        return pid


def spawn_launcher(recordings: Path, *extra: str, scheme: str = "tcp") -> Up:
    """``python -m services.launcher`` on a free loopback port with ``recordings`` and ``extra``
    arguments; its output (stdout and stderr) is collected line by line in ``up.lines``."""
    endpoint = f"{scheme}/127.0.0.1:{free_port()}"
    proc = subprocess.Popen(
        [
            *(sys.executable, "-m", "services.launcher", "--endpoint", endpoint),
            *("--recordings", str(recordings), *extra),
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    up = Up(proc, endpoint, recordings)
    assert proc.stdout is not None
    stdout = proc.stdout
    threading.Thread(target=lambda: up.lines.extend(stdout), daemon=True).start()
    return up


@contextmanager
def launched(recordings: Path, *extra: str, scheme: str = "tcp", spares: int = 0) -> Iterator[Up]:
    """Start the launcher and wait for its ``up:`` line and for ``spares`` warm spares to be
    ready (:data:`SPARES`: one per started process); Ctrl-C it (and check it stops) after.
    ``scheme`` is the hub endpoint's protocol (``tls`` with ``--identities``)."""
    up = spawn_launcher(recordings, *extra, scheme=scheme)
    proc = up.proc
    try:
        wait_until(lambda: "launcher  | up: " in up.output(), UP_TIMEOUT_S, "make up")
        up.wait(lambda: up.output().count("| warm spare ready") >= spares, 60.0, "the spares")
        yield up
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60.0) == 0, up.output()[-3000:]
    finally:
        if proc.poll() is None:
            for child in psutil.Process(proc.pid).children(recursive=True):
                child.kill()
            proc.kill()
            proc.wait(10.0)


class Tokens:
    """The liveliness tokens seen by a client session: which are alive, and since when."""

    def __init__(self, session: zenoh.Session) -> None:
        self._prefix = TOPICS.alive("x")[: -len("x")]
        self._lock = threading.Lock()
        self.since: dict[str, float] = {}  # name → monotonic time its token (re)appeared [s]
        self._sub = session.liveliness().declare_subscriber(
            TOPICS.alive_any(), self._on_sample, history=True
        )

    def _on_sample(self, sample: zenoh.Sample) -> None:
        name = str(sample.key_expr).removeprefix(self._prefix)
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self.since[name] = time.monotonic()
            else:
                self.since.pop(name, None)

    def alive(self, *names: str) -> bool:
        with self._lock:
            return all(n in self.since for n in names)

    def gone(self, name: str) -> bool:
        with self._lock:
            return name not in self.since


@contextmanager
def watching(up: Up) -> Iterator[tuple[zenoh.Session, Tokens]]:
    """A client session of the stack's hub and its token watcher, every token alive."""
    with client_session(up.endpoint) as session:
        tokens = Tokens(session)
        up.wait(lambda: tokens.alive(*TOKENS), 60.0, f"the tokens {TOKENS}")
        yield session, tokens


SERVICES = ("demostore", "engine", "perception", "robot")
BACK_S = 3.0  # [s] from the SIGKILL to the restarted service's token
HUB_CLIENTS_BACK_S = 2.0  # [s] from the restarted hub's open port to every client's token
PBD = str(Path(sys.executable).with_name("pbd"))

#: A query each service answers, to check that it works.
PROBES: dict[str, Callable[[zenoh.Session], object]] = {
    "demostore": lambda s: request(s, TOPICS.demostore("list"), None, DemoCatalog, 5.0),
    "engine": lambda s: request(s, TOPICS.engine_status(), None, EngineStatus, 5.0),
    "perception": lambda s: request(s, TOPICS.sim_world(), None, SceneUpdate, 5.0),
    "robot": lambda s: request(s, TOPICS.robot_status(), None, RobotStatus, 5.0),
}


def tokens_of(service: str) -> tuple[str, ...]:
    """The liveliness tokens a service declares (perception also answers the simulated world)."""
    return ("perception", "simworld") if service == "perception" else (service,)


def answering(session: zenoh.Session, service: str) -> bool:
    """Whether ``service`` answers its probe query now."""
    try:
        PROBES[service](session)
    except ServiceError:
        return False
    return True


def port_open(endpoint: str) -> bool:
    """Whether the hub's TCP port accepts connections."""
    host, _, port = endpoint.removeprefix("tcp/").rpartition(":")
    try:
        socket.create_connection((host, int(port)), timeout=0.2).close()
    except OSError:
        return False
    return True
