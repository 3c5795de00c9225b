"""The subcommands of ``pbd``.

Each subcommand lives in its own module, which defines a module-level ``COMMAND`` (a
:class:`Command`); this table names the module and the one-line help of each. Adding one is a
new module plus one entry in :data:`COMMANDS`.

``pbd`` imports only the module of the command it runs: the modules pull in the engine, numba,
scipy, matplotlib, OpenCV or Rerun, and importing all of them made every ``pbd scene move``
wait over a second before it did anything.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Command:
    """A subcommand: ``pbd <name> …``.

    Attributes:
        name: the word on the command line (as in :data:`COMMANDS`).
        configure: adds the subcommand's arguments to its parser.
        run: does the work with the parsed arguments and returns the exit status. Bad input is
            raised, not printed: :class:`shared.formats.FormatError` for files,
            :class:`shared.cli.console.UsageError` for options; ``main`` reports both.
    """

    name: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


@dataclass(frozen=True)
class Entry:
    """Where a command lives and what ``pbd --help`` says of it."""

    module: str
    help: str


#: Every command by name, in the order ``pbd --help`` lists them.
COMMANDS: dict[str, Entry] = {
    "adapt": Entry("shared.cli.adapt", "adapt a demonstration to a new scene"),
    "eval": Entry(
        "shared.cli.eval",
        "the paper's Experiment 1 (cross-validation) with baselines, and Experiment 2",
    ),
    "scene": Entry(
        "shared.cli.scene", "show the engine's scene, send a new one or move one reference"
    ),
    "demo": Entry("shared.cli.demo", "list, show, import and export the stored demonstrations"),
    "engine": Entry("shared.cli.engine", "control the running engine (load a demonstration)"),
    "watch": Entry(
        "shared.cli.watch", "print the engine's adapted trajectories and status as they arrive"
    ),
    "trajectory": Entry(
        "shared.cli.trajectory",
        "export the engine's current trajectory (JSON, CSV) or plot it against the demonstration",
    ),
    "status": Entry("shared.cli.status", "list the live services and the engine's status"),
    "perceive": Entry(
        "shared.cli.perceive",
        "detect ArUco markers in an image or video and print the reference poses",
    ),
    "calibrate": Entry(
        "shared.cli.calibrate",
        "compute camera intrinsics from chessboard images (OpenCV calibration YAML)",
    ),
    "robot": Entry(
        "shared.cli.robot", "the robot: print its state, execute the adapted trajectory, stop"
    ),
    "teach": Entry(
        "shared.cli.teach", "record a demonstration from the robot's motion (start NAME, stop)"
    ),
    "guide": Entry(
        "shared.cli.guide",
        "move the simulated robot along a path (CSV t,x,y,z,qx,qy,qz,qw[,gripper])",
    ),
    "secure": Entry(
        "shared.cli.secure", "make a local CA and the identities of the services and the operator"
    ),
}


def command_names() -> frozenset[str]:
    """The names of every command, without importing any of them."""
    return frozenset(COMMANDS)


def load_command(name: str) -> Command:
    """The command called ``name`` (a key of :data:`COMMANDS`), importing its module.

    A module without a ``COMMAND`` of that name is a programming error (TypeError).
    """
    module = COMMANDS[name].module
    command = getattr(importlib.import_module(module), "COMMAND", None)
    if not isinstance(command, Command) or command.name != name:
        raise TypeError(f"{module} does not define COMMAND = Command({name!r}, ...)")
    return command
