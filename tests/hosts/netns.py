"""Three hosts on one machine: network namespaces on a bridged cell network, and their processes.

The workstation's namespace holds the cell's switch (a bridge) and its own address; the camera
PC and the robot PC each have one veth "cable" plugged into that switch:

    camera PC  10.77.0.2 ──┐
                           br0 (workstation 10.77.0.1)
    robot PC   10.77.0.3 ──┘

Every interface and address lives inside the namespaces created here (nothing is added to the
machine's own namespace), and :meth:`Cell.close` removes them and every process in them.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

SUBNET = "10.77.0"
HOSTS = {"workstation": 1, "camera": 2, "robot": 3}  # host → last byte of its address
CABLES = ("camera", "robot")  # hosts plugged into the workstation's switch


def unavailable() -> str | None:
    """Why namespaces cannot be made here (one line), or None."""
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2) to create network namespaces"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = f"pbd-probe-{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f"ip netns add failed: {made.stderr.strip() or made.returncode}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def sweep() -> list[str]:
    """Remove the namespaces (and their processes) of earlier runs whose test process is gone
    (killed before its teardown); the names removed."""
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    removed = []
    for line in listed.splitlines():
        found = re.fullmatch(rf"pbd(\d+)-({'|'.join(HOSTS)})", line.split(" ")[0])
        if found is None or _alive(int(found.group(1))):
            continue
        pids = subprocess.run(
            ["ip", "netns", "pids", found.group(0)], capture_output=True, text=True
        )
        for pid in pids.stdout.split():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid), signal.SIGKILL)
        subprocess.run(["ip", "netns", "del", found.group(0)], capture_output=True)
        removed.append(found.group(0))
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {done.stderr.strip()}")


@dataclass
class Proc:
    """A process started in a host's namespace (its own process group), its log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log: Path

    def text(self) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""


@dataclass
class Cell:
    """The namespaces of one test run; :meth:`close` always removes all of it."""

    tag: str  # the test process's pid: namespace names are pbd<pid>-<host> (see sweep)
    procs: list[Proc] = field(default_factory=list)
    made: list[str] = field(default_factory=list)

    def ns(self, host: str) -> str:
        return f"pbd{self.tag}-{host}"

    @staticmethod
    def address(host: str) -> str:
        return f"{SUBNET}.{HOSTS[host]}"

    def build(self) -> None:
        """The namespaces, the switch and the cables, all up."""
        for host in HOSTS:
            _ip("netns", "add", self.ns(host))
            self.made.append(self.ns(host))
            _ip("-n", self.ns(host), "link", "set", "lo", "up")
        ws = self.ns("workstation")
        _ip("-n", ws, "link", "add", "br0", "type", "bridge")
        _ip("-n", ws, "addr", "add", f"{self.address('workstation')}/24", "dev", "br0")
        _ip("-n", ws, "link", "set", "br0", "up")
        for host in CABLES:
            # Made inside the workstation's namespace, the far end moved straight into the
            # host's: no interface ever appears in the machine's own namespace.
            _ip(
                "-n",
                ws,
                "link",
                "add",
                host,
                "type",
                "veth",
                "peer",
                "eth0",
                "netns",
                self.ns(host),
            )
            _ip("-n", ws, "link", "set", host, "master", "br0")
            _ip("-n", ws, "link", "set", host, "up")
            _ip("-n", self.ns(host), "addr", "add", f"{self.address(host)}/24", "dev", "eth0")
            _ip("-n", self.ns(host), "link", "set", "eth0", "up")

    def cable(self, host: str, up: bool) -> None:
        """Plug (``up``) or pull the cable of ``host`` at the workstation's switch."""
        _ip("-n", self.ns("workstation"), "link", "set", host, "up" if up else "down")

    def run(
        self, host: str, name: str, argv: Sequence[str], log: Path, env: dict[str, str]
    ) -> Proc:
        """Start ``argv`` in ``host``'s namespace, its output in ``log``."""
        with log.open("wb") as out:
            popen = subprocess.Popen(
                ["ip", "netns", "exec", self.ns(host), *argv],
                stdout=out,
                stderr=subprocess.STDOUT,
                env={**os.environ, "RUST_LOG": "error", **env},
                start_new_session=True,  # its own process group: stopped as one
            )
        proc = Proc(name, popen, log)
        self.procs.append(proc)
        return proc

    def exec(
        self, host: str, argv: Sequence[str], env: dict[str, str], timeout_s: float
    ) -> subprocess.CompletedProcess[str]:
        """Run ``argv`` in ``host``'s namespace to its end (fails after ``timeout_s`` [s])."""
        return subprocess.run(
            ["ip", "netns", "exec", self.ns(host), *argv],
            capture_output=True,
            text=True,
            timeout=timeout_s,
            env={**os.environ, "RUST_LOG": "error", **env},
        )

    def stop(self, proc: Proc, timeout_s: float = 5.0) -> int | None:
        """SIGTERM then, after ``timeout_s`` [s], SIGKILL to ``proc``'s group; its exit code."""
        if proc.popen.poll() is None:
            _signal_group(proc.popen.pid, signal.SIGTERM)
            try:
                proc.popen.wait(timeout_s)
            except subprocess.TimeoutExpired:
                _signal_group(proc.popen.pid, signal.SIGKILL)
                proc.popen.wait(5.0)
        _signal_group(proc.popen.pid, signal.SIGKILL)  # anything its script left behind
        return proc.popen.returncode

    def close(self) -> None:
        """Stop every process, then delete the namespaces (also after a failure)."""
        for proc in reversed(self.procs):
            self.stop(proc)
        for name in reversed(self.made):
            subprocess.run(["ip", "netns", "del", name], capture_output=True)
        self.made.clear()


def _signal_group(pid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):  # the group is gone already
        os.killpg(pid, sig)
