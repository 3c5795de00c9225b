"""The unit level: pure functions, cores and handlers; no sockets, no processes, no Zenoh session.

A test here that opens a socket fails (the guard below): such a test belongs in tests/integration.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from typing import Any

import pytest


@pytest.fixture(autouse=True)
def no_sockets(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Refuse network sockets (AF_INET, AF_INET6) in unit tests; Unix socket pairs stay allowed."""
    real = socket.socket

    class GuardedSocket(real):  # type: ignore[misc,valid-type]
        def __init__(self, family: Any = -1, *args: Any, **kwargs: Any) -> None:
            if family in (socket.AF_INET, socket.AF_INET6):
                raise AssertionError(
                    "a unit test opened a network socket: move it to tests/integration"
                )
            super().__init__(family, *args, **kwargs)

    monkeypatch.setattr(socket, "socket", GuardedSocket)
    yield
