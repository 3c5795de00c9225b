"""A service stops on a signal that one of its other threads received, not only its main one.

The kernel hands a signal sent to a process to any thread that does not block it; Python runs
the handler on its main thread at the next bytecode. A hub or a store whose main thread slept in
``Event.wait()`` ignored such a SIGINT (a CI run: a hub still up 5 s after it). ``tgkill`` sends
the signal to one chosen thread, the way the kernel sometimes does by itself.
"""

from __future__ import annotations

import ctypes
import os
import signal
import time

import pytest
from service_procs import START_TIMEOUT_S, Service, StartService, wait_until

_LIBC = ctypes.CDLL(None, use_errno=True)


def _tgkill(pid: int, tid: int, sig: int) -> None:
    if not hasattr(_LIBC, "tgkill"):
        pytest.skip("no tgkill in this C library (glibc ≥ 2.30 has it)")
    if _LIBC.tgkill(pid, tid, sig) != 0:
        raise OSError(ctypes.get_errno(), f"tgkill({pid}, {tid}, {sig})")


def _other_thread(service: Service) -> int:
    """A thread of ``service`` other than its main one (the newest: one of Zenoh's)."""
    pid = service.proc.pid
    threads = sorted(int(t) for t in os.listdir(f"/proc/{pid}/task") if int(t) != pid)
    assert threads, "a service with a Zenoh session has more than one thread"
    return threads[-1]


def _stopped_within(service: Service, sig: int, limit_s: float) -> float:
    started = time.monotonic()
    _tgkill(service.proc.pid, _other_thread(service), sig)
    wait_until(lambda: service.proc.poll() is not None, limit_s, "the service to exit")
    assert service.proc.returncode == 0, service.log_text()
    return time.monotonic() - started


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_the_hub_stops_on_a_signal_to_another_thread(hub: Service, sig: int) -> None:
    assert _stopped_within(hub, sig, 3.0) < 3.0
    assert "hub stopped" in hub.log_text()


def test_a_client_service_stops_on_a_sigint_to_another_thread(
    hub: Service, start_service: StartService, endpoint: str, tmp_path: os.PathLike[str]
) -> None:
    store = start_service(
        "services.demostore", "--db", f"{tmp_path}/demos.sqlite", "--connect", endpoint
    )
    wait_until(lambda: "demostore ready" in store.log_text(), START_TIMEOUT_S, "the store")
    assert _stopped_within(store, signal.SIGINT, 3.0) < 3.0
    assert "demostore stopped" in store.log_text()
