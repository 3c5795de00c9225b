"""The subcommands of ``pbd``.

Each subcommand lives in its own module, which defines a module-level ``COMMAND`` (a
:class:`Command`). Adding one is a new module plus one line in :data:`COMMAND_MODULES`.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    """A subcommand: ``pbd <name> …``.

    Attributes:
        name: the word on the command line.
        help: one line for ``pbd --help``; also the subcommand's description.
        configure: adds the subcommand's arguments to its parser.
        run: does the work with the parsed arguments and returns the exit status. Bad input is
            raised, not printed: :class:`shared.formats.FormatError` for files,
            :class:`shared.cli.console.UsageError` for options; ``main`` reports both.
    """

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: Modules defining a ``COMMAND``, in the order ``pbd --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "shared.cli.adapt",
    "shared.cli.eval",
    "shared.cli.scene",
    "shared.cli.demo",
    "shared.cli.engine",
    "shared.cli.watch",
    "shared.cli.status",
    "shared.cli.perceive",
    "shared.cli.calibrate",
    "shared.cli.robot",
    "shared.cli.teach",
    "shared.cli.guide",
)


def load_commands(modules: Sequence[str] = COMMAND_MODULES) -> list[Command]:
    """The commands of ``modules``; a module without a proper ``COMMAND`` is a programming error."""
    commands = []
    for name in modules:
        command = getattr(importlib.import_module(name), "COMMAND", None)
        if not isinstance(command, Command):
            raise TypeError(f"{name} does not define COMMAND = Command(...)")
        commands.append(command)
    names = [c.name for c in commands]
    if len(set(names)) != len(names):
        raise TypeError(f"two commands share a name: {names}")
    return commands
