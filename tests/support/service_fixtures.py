"""Fixtures of the integration and end-to-end tests over real Zenoh: a hub, client sessions, service
subprocesses, and the compiled kernels in the cache before any engine starts (helpers in
service_procs.py). tests/integration/conftest.py and tests/e2e/conftest.py take them from here:
unit tests never load them (nor Zenoh)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from service_procs import (
    START_TIMEOUT_S,
    Router,
    Service,
    StartService,
    client_session,
    free_port,
    wait_until,
)
from service_procs import start as start_process

from shared.contract.session import load_config, wait_for_token
from shared.contract.topics import Topics
from shared.engine.params import EngineParams
from shared.engine.simulation import prepare_kernels


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """The engine's kernels in numba's disk cache before any engine process starts: a first
    compilation (seconds, after an edit of shared/engine/fast.py) happens here, once, not inside
    an engine's start, which the tests wait for only ``START_TIMEOUT_S``."""
    prepare_kernels(EngineParams())


@pytest.fixture
def start_service(tmp_path: Path) -> Iterator[StartService]:
    """``start_service(module, *args) -> Service``; every service left running is killed."""
    started: list[Service] = []

    def start(module: str, *args: str) -> Service:
        log = tmp_path / f"{module.rsplit('.', 1)[-1]}-{len(started)}.log"
        service = start_process(module, args, log)
        started.append(service)
        return service

    yield start
    for service in started:
        service.kill()


@pytest.fixture
def endpoint() -> str:
    """A fresh loopback endpoint for this test's hub."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def hub(start_service: StartService, endpoint: str) -> Iterator[Service]:
    """A running hub subprocess at ``endpoint`` (stopped with SIGINT at the end)."""
    service = start_service("services.hub", "--listen", endpoint)
    wait_until(lambda: "hub ready" in service.log_text(), START_TIMEOUT_S, "the hub to listen")
    yield service
    if service.proc.poll() is None:
        service.stop()


@pytest.fixture
def client(hub: Service, endpoint: str) -> Iterator[zenoh.Session]:
    """A client session connected to ``hub`` once the hub's token is visible."""
    with client_session(endpoint) as session:
        wait_for_token(session, Topics().alive("hub"), START_TIMEOUT_S)
        yield session


@pytest.fixture
def router() -> Iterator[Router]:
    """A router session in this process, on a free loopback port, and its endpoint."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with zenoh.open(load_config("hub", listen=[endpoint])) as session:
        yield session, endpoint


@pytest.fixture
def router_client(router: Router) -> Iterator[zenoh.Session]:
    """A client session of ``router``, in this process."""
    with client_session(router[1], timeout_s=5.0) as session:
        yield session
