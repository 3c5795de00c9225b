"""The latency cost of TLS, mutual authentication and access control on loopback.

Round trips through the real hub (a subprocess): this process, as the operator, puts a payload
on ``robot/command``; an echo subprocess, as the robot, answers each on ``robot/state`` (both
keys the access control allows those identities, so the secure runs check every message).
Configurations, each with its own hub and identities made for the run:

- ``tcp``: deploy/zenoh/hub.json5 and client.json5 (``make up``);
- ``mtls``: hub-secure.json5 without access control and limits (TLS and certificates only);
- ``mtls+acl``: with access control, without the size and rate limits;
- ``mtls+acl+limits``: hub-secure.json5 whole, the hub without its refusal log (--no-audit);
- ``secure``: as ``make up SECURE=1`` runs it: all of it and the refusal log;
- ``usrpwd+tls``: the alternative we did not choose: TLS that authenticates the hub only, and
  Zenoh's user/password authentication of each client.

Usage: ``python -m bench.security [--n 1000]``; the echo side is ``--echo MODE ENDPOINT DIR``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from bench.ports import free_port
from shared.contract.session import has_subscribers, load_config
from shared.contract.topics import Topics
from shared.security.init import init_identities

TOPICS = Topics()
REPO = Path(__file__).resolve().parent.parent
MODES = ("tcp", "mtls", "mtls+acl", "mtls+acl+limits", "secure", "usrpwd+tls")
SIZES = (1024, 65536)  # [bytes] a command-sized and a trajectory-sized payload
PASSWORD = "bench-only"  # a throwaway dictionary of this run's temporary directory


def _set(config: zenoh.Config, key: str, value: Any) -> None:
    config.insert_json5(key, json.dumps(value))


def hub_config(mode: str, endpoint: str, ids: Path) -> Path:
    """The hub's json5 for ``mode``, written into ``ids``'s directory (returned)."""
    secure = mode != "tcp"
    config = load_config("hub", listen=[endpoint], identity=(ids / "hub") if secure else None)
    if mode in ("mtls", "mtls+acl", "usrpwd+tls"):
        _set(config, "low_pass_filter", [])
        _set(config, "downsampling", [])
    if mode in ("mtls", "usrpwd+tls"):
        _set(config, "access_control/enabled", False)
    if mode == "usrpwd+tls":
        _set(config, "transport/link/tls/enable_mtls", False)
        users = ids / "users.txt"
        users.write_text(f"operator:{PASSWORD}\nrobot:{PASSWORD}\n")
        _set(config, "transport/auth/usrpwd/dictionary_file", str(users))
    path = ids / f"hub-{mode}.json5"
    path.write_text(str(config))
    return path


def client_config(mode: str, endpoint: str, ids: Path, role: str) -> zenoh.Config:
    """A client of the ``mode`` hub with ``role``'s identity (or user name)."""
    if mode == "tcp":
        return load_config("client", connect=[endpoint], connect_timeout_s=10.0)
    config = load_config("client", connect=[endpoint], connect_timeout_s=10.0, identity=ids / role)
    if mode == "usrpwd+tls":
        _set(config, "transport/link/tls/enable_mtls", False)
        for key in ("connect_private_key", "connect_certificate"):
            _set(config, f"transport/link/tls/{key}", None)
        _set(config, "transport/auth/usrpwd/user", role)
        _set(config, "transport/auth/usrpwd/password", PASSWORD)
    return config


def echo(mode: str, endpoint: str, ids: Path) -> None:
    """The robot's side: answer every ``robot/command`` on ``robot/state`` until SIGTERM."""
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with zenoh.open(client_config(mode, endpoint, ids, "robot")) as session:
        pub = session.declare_publisher(TOPICS.robot_state())
        sub = session.declare_subscriber(
            TOPICS.robot_command(), lambda s: pub.put(s.payload.to_bytes())
        )
        token = session.liveliness().declare_token(TOPICS.alive("robot"))
        stop.wait()
        token.undeclare()  # type: ignore[no-untyped-call]
        sub.undeclare()  # type: ignore[no-untyped-call]
        pub.undeclare()  # type: ignore[no-untyped-call]


class _Pinger:
    """The operator's side of one configuration: a publisher and the echo's arrival."""

    def __init__(self, session: zenoh.Session) -> None:
        self.back = threading.Event()
        self.sub = session.declare_subscriber(TOPICS.robot_state(), lambda _s: self.back.set())
        self.pub = session.declare_publisher(TOPICS.robot_command())
        deadline = time.monotonic() + 10.0
        while not has_subscribers(self.pub) and time.monotonic() < deadline:
            time.sleep(0.01)

    def times(self, payload: bytes, n: int) -> list[float]:
        """``n`` round trips [µs]."""
        out = []
        for _ in range(n):
            self.back.clear()
            start = time.perf_counter()
            self.pub.put(payload)
            if not self.back.wait(2.0):
                raise RuntimeError("no echo within 2 s")
            out.append((time.perf_counter() - start) * 1e6)
        return out

    def close(self) -> None:
        """Undeclare (before the session closes)."""
        self.sub.undeclare()  # type: ignore[no-untyped-call]
        self.pub.undeclare()  # type: ignore[no-untyped-call]


def _start(mode: str, tmp: Path) -> tuple[str, Path, list[subprocess.Popen[bytes]]]:
    ids = tmp / mode.replace("+", "-")
    init_identities(ids)
    endpoint = f"{'tcp' if mode == 'tcp' else 'tls'}/127.0.0.1:{free_port()}"
    env = {**os.environ, "RUST_LOG": "error"}
    hub_args = ["--config", str(hub_config(mode, endpoint, ids))]
    if mode != "tcp":
        hub_args += ["--identity", str(ids / "hub")]
    if mode != "secure":
        hub_args += ["--no-audit"]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", *argv],
            cwd=REPO,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for argv in (
            ["bench.security", "--echo", mode, endpoint, str(ids)],
            ["services.hub", *hub_args],
        )
    ]
    return endpoint, ids, procs


def _wait_for_echo(session: zenoh.Session, mode: str) -> None:
    deadline = time.monotonic() + 60.0
    while not any(
        r.ok is not None for r in session.liveliness().get(TOPICS.alive("robot"), timeout=1.0)
    ):
        if time.monotonic() > deadline:
            raise RuntimeError(f"{mode}: the echo did not come up")


def run(n: int = 1000, rounds: int = 10) -> list[dict[str, Any]]:
    """Round-trip percentiles [µs] per configuration and payload size, and the cost over tcp.

    Every configuration runs at once and they take turns (``rounds`` turns of ``n / rounds``
    round trips each), so that a load change on the machine spreads over all of them.
    """
    samples: dict[tuple[str, int], list[float]] = {(m, b): [] for m in MODES for b in SIZES}
    with tempfile.TemporaryDirectory() as tmp, contextlib.ExitStack() as stack:
        pingers: dict[str, _Pinger] = {}
        for mode in MODES:
            endpoint, ids, procs = _start(mode, Path(tmp))
            stack.callback(_stop, procs)
            session = stack.enter_context(
                zenoh.open(client_config(mode, endpoint, ids, "operator"))
            )
            _wait_for_echo(session, mode)
            pingers[mode] = _Pinger(session)
            stack.callback(pingers[mode].close)
        for size in SIZES:
            payload = os.urandom(size)
            for pinger in pingers.values():
                pinger.times(payload, 50)  # warm-up
            for _ in range(rounds):
                for mode, pinger in pingers.items():
                    samples[(mode, size)] += pinger.times(payload, max(1, n // rounds))
    rows: list[dict[str, Any]] = []
    for (mode, size), us in samples.items():
        arr = np.array(us)
        rows.append(
            {
                "mode": mode,
                "bytes": size,
                "n": arr.size,
                "p50_us": float(np.percentile(arr, 50)),
                "p99_us": float(np.percentile(arr, 99)),
            }
        )
    plain = {r["bytes"]: float(r["p50_us"]) for r in rows if r["mode"] == "tcp"}
    for row in rows:
        row["p50_over_tcp_us"] = float(row["p50_us"]) - plain[row["bytes"]]
    return rows


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()


def main() -> None:
    """Print the table (or run the echo side)."""
    parser = argparse.ArgumentParser(prog="python -m bench.security")
    parser.add_argument("--n", type=int, default=1000, help="round trips per size and mode")
    parser.add_argument("--echo", nargs=3, metavar=("MODE", "ENDPOINT", "DIR"))
    args = parser.parse_args()
    zenoh.init_log_from_env_or("error")
    if args.echo:
        echo(args.echo[0], args.echo[1], Path(args.echo[2]))
        return
    for row in run(args.n):
        print(
            f"{row['mode']:<11} {row['bytes']:>6} B  p50 {row['p50_us']:7.0f} µs  "
            f"p99 {row['p99_us']:7.0f} µs  p50 over tcp {row['p50_over_tcp_us']:+6.0f} µs"
        )


if __name__ == "__main__":
    main()
