"""The integration level: real Zenoh sessions on loopback, real SQLite, service processes
started one by one by the tests (fixtures shared with tests/e2e: tests/support/service_fixtures.py).
"""

from service_fixtures import (
    client,
    compiled_kernels,
    endpoint,
    hub,
    router,
    router_client,
    start_service,
)

__all__ = [
    "client",
    "compiled_kernels",
    "endpoint",
    "hub",
    "router",
    "router_client",
    "start_service",
]
