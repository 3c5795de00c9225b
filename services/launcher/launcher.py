"""Start the hub, then the services of a manifest, run the setup commands; supervise them.

Order of events: the hub first, up once its TCP port accepts connections; then each service, up
once its liveliness token ``<prefix>/alive/<name>`` is visible; then the setup ``pbd`` commands,
each once every token is alive, retried when they fail. A child that dies is restarted with a
backoff (:mod:`.supervisor`) while the others keep running: the robot in particular is never
stopped because a neighbour died (it finishes its motion or stops under its own dead man's
switch, docs/reliability.md). Only SIGINT/SIGTERM (Ctrl-C, ``make down``) stops the stack:
every child gets SIGTERM in reverse start order, and SIGKILL if it is still alive after
``stop_timeout_s``; a second signal kills every child at once.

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
from collections.abc import Callable, Mapping
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from types import FrameType

import zenoh

from shared.contract.session import RUST_LOG_DEFAULT, load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics
from shared.recording import new_run_id, rerun_disabled

from .manifest import DEFAULT_MANIFEST, Manifest, Process
from .procs import Child, LineWriter, Output
from .supervisor import RestartPolicy, Slot, describe_exit
from .tokens import AliveSet

REPO = Path(__file__).resolve().parents[2]
NAME = "launcher"
#: How often the launcher looks at its children [s].
TICK_S = 0.05
#: Tries of one setup command before it is reported and left (the services keep running).
SETUP_ATTEMPTS = 5
#: Longest wait for one setup command's answer [s]: its service is up (its token) but may be
#: busy, e.g. compiling kernels on the first ``engine load`` of a cold start.
SETUP_QUERY_TIMEOUT_S = 600.0
#: How often the setup says which services it still waits for [s].
SETUP_NAG_S = 30.0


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
        robot_args: appended to the robot's arguments, where the last of a repeated option wins
            (``make up BACKEND=franka ROBOT_IP=... ARM=fr3``: ``--backend``, ``--robot-ip``,
            ``--arm``).
        identities: the directory of ``pbd secure init`` (``make up SECURE=1``): every process
            gets ``--identity <identities>/<name>``, the setup commands and the launcher's own
            session the operator's; None: plain TCP as before.
        env: extra environment of every child (the recording size policy,
            ``PBD_RECORDING_CAP_MB`` and ``PBD_RECORDING_SEGMENT_MB``).
        spares: keep a warm spare per service once the stack is up (services/launcher/
            spare.py): a restart then skips the interpreter's start and imports.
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
    robot_args: tuple[str, ...] = ()
    identities: Path | None = None
    env: Mapping[str, str] = field(default_factory=dict)
    spares: bool = True

    def identity(self, role: str) -> Path | None:
        """The identity directory of ``role`` (a process name, or ``operator``), if secure."""
        return None if self.identities is None else self.identities / role

    @property
    def pid_file(self) -> Path:
        """Where the running launcher writes its pid (``make down`` reads it)."""
        return self.recordings / "launcher.pid"

    @property
    def log_file(self) -> Path:
        """Every prefixed line of the last ``make up`` (``make logs`` follows it)."""
        return self.recordings / "up.log"


#: The hub's endpoint of a secure run (``make up SECURE=1``).
SECURE_ENDPOINT = "tls/127.0.0.1:7447"


def _host_port(endpoint: str) -> tuple[str, int]:
    # tcp/127.0.0.1:7447 → ("127.0.0.1", 7447)
    _proto, _, address = endpoint.partition("/")
    host, _, port = address.rpartition(":")
    return host.strip("[]"), int(port)


class Launcher:
    """The supervised children of one ``make up``, and the stop flag the signal handler sets."""

    def __init__(
        self,
        config: LaunchConfig,
        manifest: Manifest,
        output: Output,
        policy: RestartPolicy | None = None,
    ) -> None:
        self.config = config
        self.manifest = manifest
        self.output = output
        self.policy = policy or RestartPolicy()
        self.slots = [Slot(proc) for proc in manifest.started]
        self.stop = threading.Event()
        self.setup_done = threading.Event()
        self.alive: AliveSet | None = None
        if config.identities is None:
            # The setup commands run pbd in this process: an operator identity exported in
            # the shell must not turn them to TLS against this plain hub.
            os.environ.pop("PBD_IDENTITY", None)
        self._env = {
            **os.environ,
            "PYTHONUNBUFFERED": "1",  # lines arrive as they are written, not at exit
            "RUST_LOG": os.environ.get("RUST_LOG", RUST_LOG_DEFAULT),
            "PBD_CONNECT": config.endpoint,
            "PBD_RUN_ID": config.run_id,
            **config.env,
        }

    @property
    def children(self) -> list[Child]:
        """The children running now, in start order."""
        return [slot.child for slot in self.slots if slot.child is not None]

    def say(self, text: str) -> None:
        """A line of the launcher's own."""
        self.output.line(NAME, text)

    def on_signal(self, signum: int, _frame: FrameType | None) -> None:
        """First signal: stop in order. Second: kill every child now."""
        if self.stop.is_set():
            self.say("second signal: killing every child")
            for child in self.children:
                child.signal(signal.SIGKILL)
            for slot in self.slots:
                if slot.spare is not None:
                    slot.spare.signal(signal.SIGKILL)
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
        if proc.name == "robot":
            args += list(c.robot_args)
        identity = c.identity(proc.name)
        if identity is not None:
            args += ["--identity", str(identity)]
        return [sys.executable, "-m", str(proc.module), *args]

    def _start(self, slot: Slot) -> str:
        """Start ``slot``'s service: from its warm spare if it has one, else a new process;
        returns how (for the log)."""
        argv = self.argv(slot.proc)
        spare, slot.spare = slot.spare, None
        how = "a new process"
        if spare is not None and spare.alive():
            try:
                spare.activate(argv[3:])  # after: python -m <module>
                slot.child, how = spare, "its warm spare"
            except OSError:  # it died meanwhile: start cold
                spare.stop(0.0)
        if slot.child is None:
            slot.child = Child(slot.name, argv, self.output, REPO, self._env)
        slot.started_at = time.monotonic()
        slot.restart_at = None
        return how

    def _keep_spare(self, slot: Slot) -> None:
        """Give ``slot`` a warm spare once the stack is up and its service runs (not while a
        restarted one is still coming up: the two would share the CPU)."""
        if slot.spare is not None and not slot.spare.alive():
            status = slot.spare.stop(0.0)
            slot.spare, slot.spare_failed = None, True
            self.say(f"{slot.name}: its warm spare exited ({describe_exit(status)}); none more")
        ready = self.setup_done.is_set() and slot.child is not None and not slot.awaiting_token
        if not self.config.spares or not ready or slot.spare is not None or slot.spare_failed:
            return
        argv = [
            *(sys.executable, "-m", "services.launcher.spare", str(slot.proc.module)),
            *slot.proc.preload,
        ]
        slot.spare = Child(slot.name, argv, self.output, REPO, self._env, spare=True)

    def tick(self) -> None:
        """One round of supervision: note the dead, restart those whose delay is over, and say
        when a restarted one is back (its liveliness token). Never while stopping."""
        now = time.monotonic()
        for slot in self.slots:
            if self.stop.is_set():
                return
            if slot.child is not None and not slot.child.alive():
                self._on_death(slot, now)
            elif slot.child is None and slot.restart_at is not None and now >= slot.restart_at:
                how = self._start(slot)
                assert slot.child is not None
                self.say(
                    f"restarted {slot.name} (pid {slot.child.pid}, attempt {slot.failures}) "
                    f"from {how}"
                )
                slot.awaiting_token = True
            elif slot.awaiting_token and self.alive is not None and slot.name in self.alive:
                slot.awaiting_token = False
                self.alive.restarting(slot.name, False)
                self.say(f"{slot.name} is back ({now - slot.started_at:.1f} s after its start)")
            self._keep_spare(slot)

    def _on_death(self, slot: Slot, now: float) -> None:
        code, ran, delay = slot.died(now, self.policy)
        loop = ""
        if slot.failures >= self.policy.loop_after:
            loop = (
                f"; crash loop: {slot.failures} failures in a row, the delay doubles up to "
                f"{self.policy.max_delay_s:.0f} s"
            )
        self.say(
            f"{slot.name} died ({describe_exit(code)}) after {ran:.1f} s; restart attempt "
            f"{slot.failures} in {delay:.1f} s{loop}"
        )
        if self.alive is not None:
            self.alive.restarting(slot.name, True)

    def _pause(self, seconds: float) -> bool:
        """Supervise for ``seconds`` [s]; True once stopped."""
        deadline = time.monotonic() + seconds
        while not self.stop.wait(min(TICK_S, max(deadline - time.monotonic(), 0.0))):
            self.tick()
            if time.monotonic() >= deadline:
                return False
        return True

    def _hub_port_open(self) -> bool:
        host, port = _host_port(self.config.endpoint)
        try:
            socket.create_connection((host, port), timeout=0.2).close()
        except OSError:
            return False
        return True

    def _wait_ready(self, slot: Slot, ready: Callable[[], bool], what: str) -> None:
        """Supervise until ``ready()`` holds. After ``start_timeout_s`` say so once; a service
        is then left to come up on its own (the setup waits for every token anyway), the hub
        is waited for further (nothing works without it)."""
        deadline = time.monotonic() + self.config.start_timeout_s
        warned = False
        while not ready():
            if self._pause(TICK_S):
                return
            if not warned and time.monotonic() > deadline:
                warned = True
                self.say(
                    f"{slot.name}: no {what} within {self.config.start_timeout_s:.0f} s; "
                    "still waiting (it is restarted if it exits)"
                )
                if slot is not self.slots[0]:
                    return

    def start_all(self, session_for: Callable[[], zenoh.Session]) -> zenoh.Session | None:
        """Hub, then the services in order, each once it is ready; returns the launcher's own
        session of the hub (None when stopped before the hub was up)."""
        hub = self.slots[0]
        self._start(hub)
        assert hub.child is not None
        self.say(f"started {hub.name} (pid {hub.child.pid})")
        self._wait_ready(hub, self._hub_port_open, "open port")
        if self.stop.is_set():
            return None
        session = session_for()
        self.alive = alive = AliveSet(session, Topics(self.config.prefix))
        for slot in self.slots[1:]:
            if self.stop.is_set():
                break
            self._start(slot)
            assert slot.child is not None
            self.say(f"started {slot.name} (pid {slot.child.pid})")
            self._wait_ready(slot, partial(alive.__contains__, slot.name), "liveliness token")
        return session

    def setup(self) -> None:
        """The setup commands in order, in a worker thread; each waits until every service's
        token is alive, and a failed one is retried with the restart backoff, then reported;
        none ever stops the services."""
        for step in self.manifest.setup:
            if not self._setup_step(step):
                break
        if not self.stop.is_set():
            names = ", ".join(p.name for p in self.manifest.started)
            self.say(f"up: {names} on {self.config.endpoint}; Ctrl-C (or make down) stops them")
        self.setup_done.set()

    def _setup_step(self, step: tuple[str, ...]) -> bool:
        """Run ``pbd <step>`` until it succeeds; False when stopped."""
        text = f"pbd {' '.join(step)}"
        for attempt in range(1, SETUP_ATTEMPTS + 1):
            if not self._wait_every_token(text):
                return False
            status = self._run_setup(step)
            if status is None:
                return False
            if status == 0:
                return True
            if attempt == SETUP_ATTEMPTS:
                break
            delay = self.policy.delay(attempt)
            self.say(f"setup '{text}' failed (status {status}); retry {attempt} in {delay:.1f} s")
            if self.stop.wait(delay):
                return False
        self.say(
            f"setup '{text}' failed {SETUP_ATTEMPTS} times; the services keep running "
            f"(run it by hand: {text})"
        )
        return True

    def _wait_every_token(self, text: str) -> bool:
        """Wait, without a deadline, until every service's token is alive; False if stopped.
        Says every ``SETUP_NAG_S`` what it is still waiting for."""
        assert self.alive is not None
        names = [p.name for p in self.manifest.started]
        nag = time.monotonic() + SETUP_NAG_S
        while missing := self.alive.missing(names):
            if self.stop.wait(TICK_S):
                return False
            if time.monotonic() > nag:
                self.say(f"setup '{text}' waits for {', '.join(missing)} to be up")
                nag = time.monotonic() + SETUP_NAG_S
        return True

    def _run_setup(self, step: tuple[str, ...]) -> int | None:
        """Run ``pbd <step>`` in this process: the launcher has imported pbd already, and a new
        interpreter would take seconds to import it again. A worker thread runs it, so that a
        signal still stops the launcher while a query is under way (None then). The query may
        take up to ``SETUP_QUERY_TIMEOUT_S``: the service is up (its token), it is only busy,
        e.g. compiling its kernels on a cold start."""
        from shared.cli.main import main as pbd_main

        status: list[int] = []
        lines = LineWriter(self.output, "setup")
        argv = [*step, "--connect", self.config.endpoint, "--timeout", str(SETUP_QUERY_TIMEOUT_S)]
        operator = self.config.identity("operator")
        if operator is not None:
            argv += ["--identity", str(operator)]

        def target() -> None:
            with redirect_stdout(lines), redirect_stderr(lines):
                try:
                    status.append(pbd_main(argv))
                except SystemExit as exc:  # argparse refusing the step
                    status.append(exc.code if isinstance(exc.code, int) else 2)

        worker = threading.Thread(target=target, name="setup-step", daemon=True)
        worker.start()
        while worker.is_alive():
            if self.stop.wait(TICK_S):
                return None
        return status[0] if status else 1

    def supervise(self) -> int:
        """Restart what dies until a signal; 0 then."""
        while not self.stop.wait(TICK_S):
            self.tick()
        return 0

    def stop_all(self) -> None:
        """The spares, then reverse start order: SIGTERM, SIGKILL after the timeout."""
        for slot in self.slots:
            if slot.spare is not None:
                slot.spare.stop(self.config.stop_timeout_s)
                slot.spare = None
        for child in reversed(self.children):
            status = child.stop(self.config.stop_timeout_s)
            self.say(f"{child.name} stopped (status {status})")


def _hub_session(config: LaunchConfig) -> zenoh.Session:
    """The launcher's own client session (the hub's port is open already)."""
    zconf = load_config(
        "client",
        connect=[config.endpoint],
        connect_timeout_s=5.0,
        identity=config.identity("operator"),
    )
    return zenoh.open(zconf)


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
    operator = config.identity("operator")
    if operator is not None:
        launcher.say(
            f"secure: TLS with identities from {config.identities}/ and access control; for "
            f"pbd: export PBD_IDENTITY={operator} PBD_CONNECT={config.endpoint}"
        )
    session: zenoh.Session | None = None
    try:
        session = launcher.start_all(lambda: _hub_session(config))
        if session is not None and not launcher.stop.is_set():
            threading.Thread(target=launcher.setup, name="setup", daemon=True).start()
            status = launcher.supervise()
    except zenoh.ZError as exc:
        launcher.say(f"failed: {str(exc).split(' at /')[0]}")
        status = 1
    finally:
        launcher.stop_all()
        if launcher.alive is not None:
            launcher.alive.close()
        if session is not None:
            session.close()  # type: ignore[no-untyped-call]
        launcher.say("all stopped")
    return status
