"""The end-to-end level: the stack as `make up` launches it (services.launcher), or every service
of it started by the test, driven by pbd and real clients (fixtures: tests/support/).

``shared_stack`` is one launched stack for the tests that leave it as they found it, or in a
state the next one accepts (the examples, then the lost cup): starting a stack costs about a
minute of ``make test`` on a loaded 2-core machine.
"""

from collections.abc import Iterator

import pytest
from launched_stack import Up, launched
from service_fixtures import (
    client,
    compiled_kernels,
    endpoint,
    hub,
    router,
    router_client,
    start_service,
)


@pytest.fixture(scope="session")
def shared_stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Up]:
    """The stack as ``make up`` starts it, shared by the tests that ask for it."""
    with launched(tmp_path_factory.mktemp("shared") / "recordings") as up:
        yield up


__all__ = [
    "client",
    "compiled_kernels",
    "endpoint",
    "hub",
    "router",
    "router_client",
    "shared_stack",
    "start_service",
]
