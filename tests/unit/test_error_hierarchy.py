"""One error hierarchy: every exception class the project defines derives from PbdError, so that
``except PbdError`` catches the project's errors and only those (shared/errors.py)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import services
import shared
from shared.errors import PbdError

#: Exceptions that carry control flow, not an error: the end of a video or an image folder.
SIGNALS = {"services.perception.frames.EndOfStream"}
#: Modules of the optional franka group (make franka): walked when franky is installed.
OPTIONAL = {f"shared.robot.franka.{name}": "franky" for name in ("driver", "gripper", "figures")}


def _project_exceptions() -> list[type[BaseException]]:
    found: list[type[BaseException]] = []
    for package in (shared, services):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            try:
                module = importlib.import_module(info.name)
            except ModuleNotFoundError as exc:
                if OPTIONAL.get(info.name) == exc.name:
                    continue  # the optional group is not installed here
                raise
            for _, obj in inspect.getmembers(module, inspect.isclass):
                private = obj.__name__.startswith("_")  # a module's own control flow
                if (
                    issubclass(obj, BaseException)
                    and obj.__module__ == module.__name__
                    and not private
                ):
                    found.append(obj)
    return found


def test_every_project_exception_is_a_pbd_error() -> None:
    exceptions = _project_exceptions()
    assert len(exceptions) > 20  # the walk did reach the packages' modules
    strays = sorted(
        f"{e.__module__}.{e.__qualname__}" for e in exceptions if not issubclass(e, PbdError)
    )
    strays = [name for name in strays if name not in SIGNALS]
    assert not strays, f"not rooted in PbdError: {strays}"
