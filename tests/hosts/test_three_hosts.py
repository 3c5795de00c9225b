"""Three hosts on real network links: camera PC, robot PC and workstation, TLS between them.

Each host is a network namespace running its script of deploy/hosts/ (workstation: hub,
demostore, engine; camera PC: perception with the synthetic camera; robot PC: the simulated
arm), with its own identity of ``pbd secure init`` and the hub's access control. The operator
runs ``pbd`` on the workstation. The test moves the cup and executes the adapted motion across
the links, then pulls the robot PC's cable for 5 s during an execution: the robot stops under
its watchdog, nothing is restarted, and the system works again within 3 s of the cable's return.

Run by ``make test-hosts`` (not part of ``make test``); it skips, saying why, where network
namespaces cannot be created. The figures it measured are printed (``-s`` shows them).
``PBD_HOSTS_PLAIN=1`` (``make test-hosts PLAIN=1``) runs the same cell on plain TCP without
identities (the hub ``--insecure``), to compare; the forger is then left out: without access
control nothing stops a stranger who reads the traffic (docs/messages.md, "Which trajectory").
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from netns import Cell, Proc, sweep, unavailable
from service_procs import wait_until

from shared.security.init import init_identities

REPO = Path(__file__).resolve().parents[2]
PBD = str(Path(sys.executable).with_name("pbd"))
HUB = Cell.address("workstation")
PLAIN = os.environ.get("PBD_HOSTS_PLAIN", "") not in ("", "0")
ENDPOINT = f"{'tcp' if PLAIN else 'tls'}/{HUB}:7447"
# [s] six interpreters starting on a loaded two-core machine, and the engine compiling its
# kernels when their cache is cold (a fresh clone, or fast.py changed: 89 s measured here)
UP_TIMEOUT_S = 180.0
LOAD_TIMEOUT_S = 150.0  # [s] the engine's first load compiles its kernels
CUT_S = 5.0  # [s] how long the robot PC's cable stays out
RECOVERY_S = 3.0  # [s] the system works again within this of the cable's return
SERVICES = ("hub", "demostore", "engine", "perception", "robot")

REASON = unavailable()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"three hosts: {REASON}")


@dataclass(frozen=True)
class Record:
    """One line of the probe: a robot message as the workstation received it."""

    t: float  # [s] Unix time of arrival
    kind: str  # "state", "status" or "ready"
    source: float = 0.0  # [s] the message's source_time (the robot's clock: the same machine)
    moving: bool = False  # states
    motion: str = ""  # statuses
    watchdog: int = 0  # statuses: the robot's count of watchdog stops
    lineage: int = 0  # statuses: trajectories the robot refused as not of its motion's lineage


@dataclass
class Running:
    """The cell, its host processes and the operator's environment."""

    cell: Cell
    hosts: dict[str, Proc]
    probe: Proc
    operator: dict[str, str]
    tmp: Path
    env: dict[str, str]  # what the host scripts were given (HUB, IDENTITIES, PYTHONPATH…)

    def pbd(self, *args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
        """``pbd args`` on the workstation, as the operator."""
        return self.cell.exec("workstation", [PBD, *args], self.operator, timeout_s)

    def pbd_ok(self, *args: str, timeout_s: float = 60.0) -> str:
        done = self.pbd(*args, timeout_s=timeout_s)
        assert done.returncode == 0, f"pbd {' '.join(args)}: {done.stderr}{done.stdout}"
        return done.stdout

    def logs(self) -> str:
        return "\n".join(f"== {p.name}\n{p.text()[-3000:]}" for p in (*self.hosts.values(),))

    def records(self, kind: str, after: float = 0.0) -> list[Record]:
        """The probe's records of ``kind`` so far, of messages sent after Unix time ``after``
        [s] (messages sent earlier and delivered late, after an outage, are left out)."""
        lines = self.probe.text().splitlines()
        found = (Record(**json.loads(line)) for line in lines if line.endswith("}"))
        return [r for r in found if r.kind == kind and r.source > after]


def wait_for(
    condition: Callable[[], bool],
    timeout_s: float,
    what: str,
    poll_s: float,
    logs: Callable[[], str] = str,
) -> float:
    """Poll ``condition`` until it holds; the monotonic time it did. Fails after ``timeout_s``
    [s] with ``logs()``."""
    try:
        wait_until(condition, timeout_s, what, poll_s)
    except pytest.fail.Exception as exc:
        pytest.fail(f"{exc}\n{logs()}")
    return time.monotonic()


@pytest.fixture
def running(tmp_path: Path) -> Iterator[Running]:
    ids = tmp_path / "identities"
    init_identities(ids, hub_names=[HUB])
    secure = {} if PLAIN else {"IDENTITIES": str(ids)}
    sweep()  # what a killed earlier run could not remove
    cell = Cell(str(os.getpid()))
    try:
        cell.build()
        env = {
            "HUB": HUB,
            **secure,
            "PYTHON": sys.executable,
            "DATA": str(tmp_path / "data"),
            "PYTHONPATH": str(REPO),
        }
        scripts = {
            "workstation": "workstation.sh",
            "camera": "camera-pc.sh",
            "robot": "robot-pc.sh",
        }
        hosts = {
            host: cell.run(
                host,
                host,
                ["bash", str(REPO / "deploy/hosts" / script)],
                tmp_path / f"{host}.log",
                env,
            )
            for host, script in scripts.items()
        }
        operator = {"PBD_CONNECT": ENDPOINT}
        if not PLAIN:
            operator["PBD_IDENTITY"] = str(ids / "operator")
        probe_argv = [sys.executable, str(REPO / "tests/hosts/probe.py"), ENDPOINT]
        probe_argv += [operator["PBD_IDENTITY"]] if not PLAIN else []
        probe = cell.run("workstation", "probe", probe_argv, tmp_path / "probe.log", env)
        yield Running(cell, hosts, probe, operator, tmp_path, env)
    finally:
        cell.close()
    leftover = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert cell.ns("workstation") not in leftover


def test_a_scene_move_executes_across_three_hosts_and_survives_a_pulled_cable(
    running: Running,
) -> None:
    def all_up() -> bool:
        done = running.pbd("status", timeout_s=30.0)
        return done.returncode == 0 and all(f"{s} " in done.stdout for s in SERVICES)

    t0 = time.monotonic()
    what = f"{', '.join(SERVICES)} on three hosts"
    wait_for(all_up, UP_TIMEOUT_S, what, poll_s=0.5, logs=running.logs)
    up_s = time.monotonic() - t0
    running.pbd_ok("demo", "import", "shared/examples/pick_place.json")
    running.pbd_ok(
        "engine",
        "load",
        "pick_place",
        "--timeout",
        str(LOAD_TIMEOUT_S),
        timeout_s=LOAD_TIMEOUT_S + 10,
    )

    # A scene move on the workstation: the camera PC sees the cup move, the engine adapts, the
    # robot PC executes what the operator approved.
    t1 = time.monotonic()
    first_s = _move_and_execute(running, ("0.59", "-0.03", "0.045"))
    cycle_s = time.monotonic() - t1

    # Pull the robot PC's cable during an execution, put it back after CUT_S.
    pids = {name: proc.popen.pid for name, proc in running.hosts.items()}
    running.pbd_ok("scene", "move", "cup", "--xyz", "0.53", "-0.12", "0.045")
    running.pbd_ok("watch", "--until-converged", "--timeout", "30")
    watchdogs = running.records("status")[-1].watchdog
    execute = running.cell.run(
        "workstation",
        "execute",
        [PBD, "robot", "execute"],
        running.tmp / "execute.log",
        running.operator,
    )

    def moving() -> bool:
        return any(r.moving for r in running.records("state", time.time() - 0.2))

    wait_for(moving, 30.0, "the execution under way", poll_s=0.05, logs=running.logs)
    running.cell.cable("robot", up=False)
    cut_at = time.time()
    time.sleep(CUT_S)  # not a wait for a result: the outage is the stimulus under test
    running.cell.cable("robot", up=True)
    back_at = time.time()
    wait_for(
        lambda: bool(running.records("status", back_at) and running.records("state", back_at)),
        RECOVERY_S + 10.0,
        "the robot's status again on the workstation",
        poll_s=0.02,
        logs=running.logs,
    )
    state_back_s = running.records("state", back_at)[0].t - back_at
    last_before = _last_before(running, back_at)
    after = running.records("status", back_at)[0]
    assert after.motion == "watchdog", (after, running.logs())
    assert after.watchdog == watchdogs + 1
    tripped = _watchdog_log_time(running.hosts["robot"])
    assert tripped is not None, running.logs()
    trip_s = tripped - cut_at
    try:
        code = execute.popen.wait(30.0)
    except subprocess.TimeoutExpired:
        pytest.fail(f"pbd robot execute hung after the outage:\n{execute.text()}")
    assert code == 1 and "finished" not in execute.text(), execute.text()
    # One line saying what happened, no traceback: the robot lost (its status query timed out
    # in the outage) or, if that query was answered after the cable's return, the watchdog.
    said = execute.text().splitlines()[-1]
    assert said.startswith("pbd: error: robot") and ("lost" in said or "watchdog" in said), said

    # Nothing restarted: the same processes, and the whole chain works again.
    assert all(proc.popen.poll() is None for proc in running.hosts.values()), running.logs()
    assert {name: proc.popen.pid for name, proc in running.hosts.items()} == pids
    t2 = time.monotonic()
    done = running.pbd("robot", "state", timeout_s=30.0)
    state_query_s = time.monotonic() - t2
    assert done.returncode == 0, done.stderr
    # A stranger on the camera PC (perception's identity) forges children of the engine's
    # trajectories throughout the next execution: the hub's access control drops them all.
    forger = None if PLAIN else _forge(running)
    again_s = _move_and_execute(running, ("0.55", "0.02", "0.045"))
    published = 0
    if forger is not None:
        running.cell.stop(forger)
        published = json.loads(forger.text().splitlines()[-1])["published"]
        assert published > 0, forger.text()
        assert running.records("status")[-1].lineage == after.lineage  # none reached the robot
        refusal = "refused: perception may not put on pbd/engine/trajectory"
        assert refusal in running.hosts["workstation"].text(), running.logs()

    print(
        f"\nthree hosts ({'plain TCP' if PLAIN else 'TLS, ACL'}): up in {up_s:.1f} s; "
        f"scene move to finished motion "
        f"{cycle_s:.1f} s (execution {first_s:.1f} s)\n"
        f"cable out {CUT_S:g} s: last robot state {last_before - cut_at:+.2f} s after the cut, "
        f"watchdog {trip_s:.2f} s after it; robot state back {state_back_s:.2f} s after the "
        f"cable; pbd robot state {state_query_s:.2f} s; next execution {again_s:.1f} s, "
        f"{published} forged trajectories dropped by the hub meanwhile; the robot PC's link "
        f"opened {_links_opened(running, 'robot')} time(s)"
    )
    assert state_back_s <= RECOVERY_S, running.logs()
    # Tripped by the cut (not before it): 0.5 s watchdog, plus a loaded machine's lag.
    assert 0.0 < trip_s <= 2.0, running.logs()


def _move_and_execute(running: Running, xyz: tuple[str, str, str]) -> float:
    """Move the cup, wait for convergence, execute; the execution's duration [s]."""
    running.pbd_ok("scene", "move", "cup", "--xyz", *xyz)
    running.pbd_ok("watch", "--until-converged", "--timeout", "30")
    t = time.monotonic()
    out = running.pbd_ok("robot", "execute", timeout_s=60.0)
    assert "finished trajectory" in out, out
    return time.monotonic() - t


def _forge(running: Running) -> Proc:
    """The forger of tests/hosts/forge.py on the camera PC, once it forges."""
    identity = str(Path(running.env["IDENTITIES"]) / "perception")
    argv = [sys.executable, str(REPO / "tests/hosts/forge.py"), ENDPOINT, identity]
    forger = running.cell.run("camera", "forge", argv, running.tmp / "forge.log", running.env)
    wait_for(lambda: '"ready"' in forger.text(), 30.0, "the forger's session", poll_s=0.05)
    return forger


def _links_opened(running: Running, host: str) -> int:
    """How often the hub logged a link opened from ``host`` (1: it survived every outage)."""
    lines = running.hosts["workstation"].text().splitlines()
    return sum("session opened" in line and f"/{Cell.address(host)}:" in line for line in lines)


def _last_before(running: Running, t: float) -> float:
    """The Unix time [s] of the last robot state the workstation received before ``t``."""
    return max(r.t for r in running.records("state") if r.t < t)


def _watchdog_log_time(robot: Proc) -> float | None:
    """The Unix time of the robot's watchdog line (its log stamps local time to the ms)."""
    for line in robot.text().splitlines():
        if "watchdog: no execute command" in line:
            stamp, ms = line[:23].split(",")
            return time.mktime(time.strptime(stamp, "%Y-%m-%d %H:%M:%S")) + int(ms) / 1000.0
    return None
