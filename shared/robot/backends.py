"""The registry of driver backends: a name → a factory taking a :class:`DriverConfig`.

The robot service picks its backend by name from its configuration; a real arm's driver registers
itself with :func:`register_backend` and must pass the same contract (the clocked backends:
``tests/unit/robot/test_robot_contract.py``; the franka backend against franky-sim, in real
time: ``tests/hwsim/test_franka_contract.py``).
"""

from __future__ import annotations

from collections.abc import Callable

from .driver import DriverConfig, RobotDriver
from .errors import UnknownBackend
from .franka import franka_driver
from .mock import MockDriver
from .sim import SimDriver

DriverFactory = Callable[[DriverConfig], RobotDriver]

BACKENDS: dict[str, DriverFactory] = {"sim": SimDriver, "mock": MockDriver, "franka": franka_driver}

#: Backends that follow the injected clock (a ManualClock steps them): the contract suite of
#: tests/unit/robot runs on these; the real-time ones (``franka``) have theirs in tests/hwsim.
CLOCKED = ("mock", "sim")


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
