"""The registry of driver backends: a name → a factory taking a :class:`DriverConfig`.

The robot service picks its backend by name from its configuration; a real arm's driver registers
itself with :func:`register_backend` and must pass the same contract tests
(``tests/unit/robot/test_robot_contract.py``).
"""

from __future__ import annotations

from collections.abc import Callable

from .driver import DriverConfig, RobotDriver
from .errors import UnknownBackend
from .mock import MockDriver
from .sim import SimDriver

DriverFactory = Callable[[DriverConfig], RobotDriver]

BACKENDS: dict[str, DriverFactory] = {"sim": SimDriver, "mock": MockDriver}


def register_backend(name: str, factory: DriverFactory) -> None:
    """Make ``factory`` available as :func:`make_driver` ``(name)``; names are unique."""
    if name in BACKENDS:
        raise ValueError(f"robot backend {name!r} is already registered")
    BACKENDS[name] = factory


def make_driver(name: str, config: DriverConfig | None = None) -> RobotDriver:
    """A new, not yet connected driver of backend ``name``."""
    try:
        factory = BACKENDS[name]
    except KeyError:
        raise UnknownBackend(name, BACKENDS) from None
    return factory(config or DriverConfig())
