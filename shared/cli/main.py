"""``pbd``, the command-line tool: ``pbd <command> …`` (``pbd --help`` lists the commands).

Exit status: 0 on success, 2 on bad input of any kind (a file, a field, an option, an unknown
name, no hub or service), reported as exactly one line ``pbd: error: <file>: <field>: <what>`` on
stderr; 1 when the cell said no (the robot refused or stopped, a wait ran out); warnings are one
line each, ``pbd: warning: …``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from collections.abc import Sequence
from difflib import get_close_matches
from typing import NoReturn

from shared.contract.session import RUST_LOG_DEFAULT
from shared.errors import PbdError

from . import interrupt
from .console import UsageError, error
from .registry import COMMANDS, Command, load_command


class _Parser(argparse.ArgumentParser):
    """An argparse parser that raises instead of printing its usage and exiting.

    argparse would print a usage block plus a message; ``pbd`` promises one line.
    """

    def error(self, message: str) -> NoReturn:
        raise UsageError(
            f"{_suggest(message.removeprefix('argument '))} (see '{self.prog} --help')"
        )


def _suggest(message: str) -> str:
    """argparse's ``invalid choice: 'stauts' (choose from …)`` with a "did you mean" added."""
    match = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
    if match is None:
        return message
    choices = re.findall(r"'([^']*)'", match.group(2))
    close = get_close_matches(match.group(1), choices, n=1, cutoff=0.5)
    if not close:
        return message
    word, listed = match.group(1), match.group(2)
    head = message[: match.start()]
    return f"{head}invalid choice: {word!r}; did you mean {close[0]!r}? (choose from {listed})"


def build_parser(chosen: Command | None = None) -> argparse.ArgumentParser:
    """The ``pbd`` parser: every command listed, only ``chosen``'s arguments configured."""
    parser = _Parser(
        prog="pbd",
        description="One-shot robot programming by demonstration with oriented particles.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, entry in COMMANDS.items():
        command_parser = sub.add_parser(name, help=entry.help, description=entry.help)
        if chosen is not None and chosen.name == name:
            chosen.configure(command_parser)
            command_parser.set_defaults(run=chosen.run)
    return parser


def _chosen(argv: Sequence[str]) -> Command | None:
    """The command ``argv`` names (its first word that is not an option), loaded; None if none."""
    for word in argv:
        if not word.startswith("-"):
            return load_command(word) if word in COMMANDS else None
    return None


def _silence_stdout() -> None:
    # The reader of our stdout went away (``pbd adapt … | head``): nothing more can be said to
    # it, and Python's flush at exit must not complain either.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _since_start_s() -> float:
    """Seconds since this process started [s], from Linux's /proc (both clocks count from
    boot, in 10 ms ticks); 0 where that cannot be read."""
    try:
        with open("/proc/self/stat") as stat, open("/proc/uptime") as uptime:
            # Field 22 is the start time in clock ticks; fields 3… follow the ")" of the name.
            start_ticks = int(stat.read().rsplit(")", 1)[1].split()[19])
            up_s = float(uptime.read().split()[0])
    except (OSError, ValueError, IndexError):
        return 0.0
    return max(0.0, up_s - start_ticks / os.sysconf("SC_CLK_TCK"))


def main(argv: list[str] | None = None) -> int:
    """Run ``pbd`` with ``argv`` (default: the process's arguments) and return the exit status.

    ``args.started`` is when the command started (monotonic [s]): for the process's own
    command line its start, so that the interpreter's start and the imports count against a
    ``--timeout`` (``pbd watch --timeout 3`` from a shell ends ~3 s after it began); for an
    ``argv`` given by a caller, the call."""
    started = time.monotonic() - (_since_start_s() if argv is None else 0.0)
    if argv is None:  # the process's own command line (not a caller's in-process call)
        interrupt.install()
    # Before any command module imports rerun, which reads it then (RUST_LOG_DEFAULT says why).
    os.environ.setdefault("RUST_LOG", RUST_LOG_DEFAULT)
    words = sys.argv[1:] if argv is None else argv
    parser = build_parser(_chosen(words))
    try:
        args = parser.parse_args(words)
        args.started = started
        if args.command is None:
            names = ", ".join(COMMANDS)
            raise UsageError(f"a command is required ({names}); see 'pbd --help'")
        status: int = args.run(args)
        return status
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    except PbdError as exc:  # the project's errors: one line each
        error(str(exc))
        # The client's errors say which status (1: the cell did it, e.g. the robot refused).
        status = getattr(exc, "exit_status", 2)
        return status if isinstance(status, int) else 2
    except BrokenPipeError:
        _silence_stdout()
        return 1
    except KeyboardInterrupt:
        return 130
