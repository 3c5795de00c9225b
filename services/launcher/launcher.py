"""Start the hub, then the services of a manifest, run the setup commands; stop all on a signal.

Order of events: the hub first, up once its TCP port accepts connections; then each service, up
once its liveliness token ``<prefix>/alive/<name>`` is visible; then the setup ``pbd`` commands.
On SIGINT/SIGTERM every child gets SIGTERM in reverse start order, and SIGKILL if it is still
alive after ``stop_timeout_s``; a second signal kills every child at once. A child that exits
on its own stops the others too: a half-running system is worse than a stopped one.

Every ``make up`` is one run with one run id (:func:`shared.recording.new_run_id`): it reaches
the services through the ``{run_id}`` placeholder of their manifest args (and ``PBD_RUN_ID`` in
their environment), so each records to ``<recordings>/<run-id>/<service>.rrd`` under the same
Rerun recording id (docs/recording.md).
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType

import zenoh

from shared.contract.session import RUST_LOG_DEFAULT, load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics
from shared.recording import new_run_id, rerun_disabled

from .manifest import DEFAULT_MANIFEST, Manifest, Process
from .procs import Child, LineWriter, Output

REPO = Path(__file__).resolve().parents[2]
NAME = "launcher"


class LaunchFailed(Exception):
    """A child did not come up, exited early, or a setup command failed."""


@dataclass(frozen=True)
class LaunchConfig:
    """How ``make up`` runs.

    Attributes:
        endpoint: the hub's endpoint, ``tcp/HOST:PORT``.
        recordings: directory of the store, the log (up.log) and the pid file (launcher.pid).
        manifest: the declarative service list.
        start_timeout_s: longest wait for one child to come up [s].
        stop_timeout_s: SIGTERM to SIGKILL delay per child [s].
        prefix: topic prefix of the system.
        run_id: this run's id, the ``{run_id}`` of the manifest (a new one per ``make up``).
        viewer: a live Rerun viewer (``host:port``) for the services, the ``{viewer}`` of the
            manifest; None gives ``""`` (record to files only).
        engine_mode: overrides the engine's ``--mode`` (``make up MODE=simulate``); None keeps
            the manifest's.
    """

    endpoint: str = "tcp/127.0.0.1:7447"
    recordings: Path = Path("recordings")
    manifest: Path = DEFAULT_MANIFEST
    start_timeout_s: float = 30.0
    stop_timeout_s: float = 5.0
    prefix: str = DEFAULT_PREFIX
    run_id: str = field(default_factory=new_run_id)
    viewer: str | None = None
    engine_mode: str | None = None

    @property
    def pid_file(self) -> Path:
        """Where the running launcher writes its pid (``make down`` reads it)."""
        return self.recordings / "launcher.pid"

    @property
    def log_file(self) -> Path:
        """Every prefixed line of the last ``make up`` (``make logs`` follows it)."""
        return self.recordings / "up.log"


def _host_port(endpoint: str) -> tuple[str, int]:
    # tcp/127.0.0.1:7447 → ("127.0.0.1", 7447)
    _proto, _, address = endpoint.partition("/")
    host, _, port = address.rpartition(":")
    return host.strip("[]"), int(port)


class Launcher:
    """The children of one ``make up``, and the stop flag the signal handler sets."""

    def __init__(self, config: LaunchConfig, manifest: Manifest, output: Output) -> None:
        self.config = config
        self.manifest = manifest
        self.output = output
        self.children: list[Child] = []
        self.stop = threading.Event()
        self._env = {
            **os.environ,
            "PYTHONUNBUFFERED": "1",  # lines arrive as they are written, not at exit
            "RUST_LOG": os.environ.get("RUST_LOG", RUST_LOG_DEFAULT),
            "PBD_CONNECT": config.endpoint,
            "PBD_RUN_ID": config.run_id,
        }

    def say(self, text: str) -> None:
        """A line of the launcher's own."""
        self.output.line(NAME, text)

    def on_signal(self, signum: int, _frame: FrameType | None) -> None:
        """First signal: stop in order. Second: kill every child now."""
        if self.stop.is_set():
            self.say("second signal: killing every child")
            for child in self.children:
                child.signal(signal.SIGKILL)
            return
        self.say(f"received {signal.Signals(signum).name}, stopping")
        self.stop.set()

    def argv(self, proc: Process) -> list[str]:
        """The command line of ``proc``: its manifest args with the placeholders filled in."""
        c = self.config
        values = {
            "endpoint": c.endpoint,
            "recordings": str(c.recordings),
            "run_id": c.run_id,
            "viewer": c.viewer or "",
        }
        args = [a.format(**values) for a in proc.args]
        if proc.name == "engine" and c.engine_mode is not None:
            args += ["--mode", c.engine_mode]  # argparse: the last --mode wins
        return [sys.executable, "-m", str(proc.module), *args]

    def _start(self, proc: Process) -> Child:
        child = Child(proc.name, self.argv(proc), self.output, REPO, self._env)
        self.children.append(child)
        self.say(f"started {proc.name} (pid {child.pid})")
        return child

    def _wait(self, child: Child, ready: threading.Event | None, what: str) -> None:
        """Wait until ``ready`` is set (None: the hub's port accepts connections)."""
        deadline = time.monotonic() + self.config.start_timeout_s
        host, port = _host_port(self.config.endpoint)
        while not self.stop.is_set():
            if ready is not None and ready.wait(0.05):
                return
            if ready is None:
                try:
                    socket.create_connection((host, port), timeout=0.2).close()
                    return
                except OSError:
                    time.sleep(0.05)
            if not child.alive():
                raise LaunchFailed(f"{child.name} exited with status {child.proc.returncode}")
            if time.monotonic() > deadline:
                raise LaunchFailed(
                    f"{child.name}: no {what} within {self.config.start_timeout_s} s"
                )

    def _run_setup(self, step: tuple[str, ...]) -> None:
        """Run ``pbd <step>`` in this process: the launcher has imported pbd already, and a new
        interpreter would take seconds to import it again. A worker thread runs it, so that a
        signal still stops the launcher while a query is under way."""
        from shared.cli.main import main as pbd_main

        status: list[int] = []
        lines = LineWriter(self.output, "setup")

        def target() -> None:
            with redirect_stdout(lines), redirect_stderr(lines):
                status.append(pbd_main([*step, "--connect", self.config.endpoint]))

        worker = threading.Thread(target=target, name="setup", daemon=True)
        worker.start()
        while worker.is_alive():
            if self.stop.wait(0.05):
                return
        if status != [0]:
            raise LaunchFailed(f"setup 'pbd {' '.join(step)}' failed")

    def start_all(self) -> None:
        """Hub, services, setup; raises LaunchFailed, returns early when stopped."""
        self._wait(self._start(self.manifest.hub), None, "open port")
        topics = Topics(self.config.prefix)
        zconf = load_config("client", connect=[self.config.endpoint], connect_timeout_s=5.0)
        with zenoh.open(zconf) as session:
            for proc in self.manifest.services:
                if self.stop.is_set():
                    return
                ready = threading.Event()

                def on_token(_sample: zenoh.Sample, ready: threading.Event = ready) -> None:
                    ready.set()

                # history=True: a token declared before the subscriber counts too.
                with session.liveliness().declare_subscriber(
                    topics.alive(proc.name), on_token, history=True
                ):
                    self._wait(self._start(proc), ready, "liveliness token")
        for step in self.manifest.setup:
            if self.stop.is_set():
                return
            self._run_setup(step)

    def supervise(self) -> int:
        """Wait for a signal or for a child to exit by itself; 0 for a signal."""
        while not self.stop.wait(0.1):
            for child in self.children:
                if not child.alive():
                    self.say(f"{child.name} exited with status {child.proc.returncode}")
                    return 1
        return 0

    def stop_all(self) -> None:
        """Reverse start order: SIGTERM, SIGKILL after the timeout."""
        for child in reversed(self.children):
            status = child.stop(self.config.stop_timeout_s)
            self.say(f"{child.name} stopped (status {status})")


def run(config: LaunchConfig, manifest: Manifest, output: Output) -> int:
    """``make up``: start everything, supervise, stop everything; returns the exit status."""
    launcher = Launcher(config, manifest, output)
    signal.signal(signal.SIGINT, launcher.on_signal)
    signal.signal(signal.SIGTERM, launcher.on_signal)
    status = 0
    if rerun_disabled():
        launcher.say(f"run {config.run_id}: RERUN=off, not recording")
    else:
        folder = config.recordings / config.run_id
        launcher.say(
            f"run {config.run_id}: recording to {folder}/ (make replay RUN={config.run_id})"
        )
    try:
        launcher.start_all()
        if not launcher.stop.is_set():
            names = ", ".join(p.name for p in manifest.started)
            launcher.say(f"up: {names} on {config.endpoint}; Ctrl-C (or make down) stops them")
        status = launcher.supervise()
    except (LaunchFailed, zenoh.ZError) as exc:
        launcher.say(f"failed: {str(exc).split(' at /')[0]}")
        status = 1
    finally:
        launcher.stop_all()
        launcher.say("all stopped")
    return status
