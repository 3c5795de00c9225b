"""The ``franka`` backend: a Franka FR3 or Panda through franky-control (:mod:`.driver`).

franky is an optional dependency (``make franka``, the ``.[franka]`` group): this package's
:func:`franka_driver` imports it only when a franka driver is built, and says how to install it
when it is missing, so that ``--backend franka`` is always listed and the default install stays
light. :mod:`.faults` and :mod:`.waypoints` are pure and import nothing of franky.
"""

from __future__ import annotations

from ..driver import DriverConfig, RobotDriver
from ..errors import DriverError

#: What to do when franky is missing.
INSTALL_HINT = "make franka (pip install '.[franka]', pinned in requirements-franka.lock)"


def franka_driver(config: DriverConfig) -> RobotDriver:
    """A not yet connected :class:`~.driver.FrankaDriver` (registered as ``"franka"``)."""
    if not config.address:
        raise DriverError("the franka backend needs the arm's address: --robot-ip IP")
    try:
        from .driver import FrankaDriver
    except ImportError as exc:
        raise DriverError(
            f"the franka backend needs franky, which is not installed ({exc}): {INSTALL_HINT}"
        ) from None
    return FrankaDriver(config)
