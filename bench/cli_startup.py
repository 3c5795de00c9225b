"""``pbd`` start-up: how long a command takes before it talks to the hub.

Each row runs one command in a fresh interpreter, as a shell would, against a port where no hub
listens (``--connect tcp/127.0.0.1:<closed port>``): the time is the interpreter's start, the
command's imports, the argument parsing and a refused connection, which is what every call of
``pbd`` from a script pays before its real work. ``import_s`` is the command's imports alone
(``python -X importtime``'s cumulative figure for ``shared.cli.main`` and the command module).
Median of ``repeats`` runs, so a busy machine's outliers weigh less.
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from bench.ports import free_port

PBD = str(Path(sys.executable).with_name("pbd"))

#: The commands measured: the ones scripts call most.
COMMANDS = (("status",), ("scene", "show"), ("robot", "state"), ("demo", "list"))


def _wall_s(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, capture_output=True, timeout=120, check=False)
    return time.perf_counter() - start


def _import_s(words: tuple[str, ...]) -> float:
    """Seconds spent importing ``pbd``'s modules for ``words`` (fresh interpreter)."""
    code = f"from shared.cli.main import _chosen; import shared.cli.main; _chosen({list(words)!r})"
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    total_us = 0
    for line in done.stderr.splitlines():
        # "import time: self | cumulative | name": top-level imports have no indentation.
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \| (\S.*)$", line)
        if match and not match.group(2).startswith(" "):
            total_us += int(match.group(1))
    return total_us / 1e6


def run(repeats: int = 5) -> list[dict[str, Any]]:
    """One row per command: median wall time and import time [s]."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"  # nothing listens there
    rows = []
    for words in COMMANDS:
        argv = [PBD, *words, "--connect", endpoint]
        wall = statistics.median(_wall_s(argv) for _ in range(repeats))
        imports = statistics.median(_import_s(words) for _ in range(repeats))
        rows.append({"command": "pbd " + " ".join(words), "wall_s": wall, "import_s": imports})
    return rows
