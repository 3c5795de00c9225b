"""The end-to-end level: the stack as `make up` launches it (services.launcher), or every service
of it started by the test, driven by pbd and real clients (fixtures: tests/support/).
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
