"""A service's stop event hears a SIGINT that another of its threads received."""

from __future__ import annotations

import linecache
import signal
import sys
import threading
import time
from collections.abc import Iterator

import pytest

from shared.service.lifecycle import SIGNAL_POLL_S, SignalStop, stop_on_signals


@pytest.fixture
def handlers() -> Iterator[None]:
    """Restore the process's SIGINT and SIGTERM handlers after the test."""
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    yield
    for sig, handler in saved.items():
        signal.signal(sig, handler)


@pytest.mark.usefixtures("handlers")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_delivered_to_another_thread_stops_the_main_threads_wait(sig: int) -> None:
    assert threading.current_thread() is threading.main_thread()
    stop = stop_on_signals()

    main = threading.main_thread().ident
    assert main is not None

    def send_to_myself() -> None:
        # Once the main thread is blocked inside the event's wait (a signal sent before would
        # be handled at its next bytecode, and prove nothing), to this thread, not the main one.
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            frame = sys._current_frames().get(main)
            line = (
                "" if frame is None else linecache.getline(frame.f_code.co_filename, frame.f_lineno)
            )
            if ".acquire(" in line:  # threading's Condition.wait, in its blocking lock call
                break
            threading.Event().wait(0.001)
        signal.pthread_kill(threading.get_ident(), sig)

    sender = threading.Thread(target=send_to_myself)
    started = time.monotonic()
    sender.start()
    # A plain Event.wait() here would sleep the whole 10 s: the handler runs only on the main
    # thread, at its next bytecode.
    assert stop.wait(10.0)
    assert time.monotonic() - started < 0.1 + SIGNAL_POLL_S + 1.0
    sender.join()


def test_the_wait_keeps_its_timeout_and_its_result() -> None:
    stop = SignalStop()
    started = time.monotonic()
    assert stop.wait(0.45) is False
    assert 0.45 <= time.monotonic() - started < 0.45 + 1.0
    stop.set()
    assert stop.wait(0.0) is True and stop.wait() is True


def test_off_the_main_thread_it_is_a_plain_event() -> None:
    stop = SignalStop()
    results: list[bool] = []
    waiter = threading.Thread(target=lambda: results.append(stop.wait(5.0)))
    waiter.start()
    stop.set()
    waiter.join(5.0)
    assert results == [True]
