"""Child processes of the launcher: each in its own process group, its output prefixed.

A child in its own process group does not receive the terminal's Ctrl-C: the launcher alone
decides the order of shutdown (reverse start order), and a killed group takes any grandchildren
with it.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO


class Output:
    """Where every line goes: the launcher's stdout and the log file, one writer at a time."""

    def __init__(self, stream: TextIO, log: TextIO | None, width: int = 10) -> None:
        self.stream = stream
        self.log = log
        self.width = width
        self._lock = threading.Lock()

    def line(self, name: str, text: str) -> None:
        """Write ``text`` as one line prefixed with ``name``."""
        line = f"{name:<{self.width}}| {text.rstrip()}\n"
        with self._lock:
            for out in (self.stream, self.log):
                if out is not None:
                    out.write(line)
                    out.flush()


class LineWriter(io.TextIOBase):
    """A text stream whose complete lines go to an :class:`Output` under ``name``."""

    def __init__(self, output: Output, name: str) -> None:
        self.output = output
        self.name = name
        self._partial = ""

    def write(self, text: str) -> int:
        *lines, self._partial = (self._partial + text).split("\n")
        for line in lines:
            self.output.line(self.name, line)
        return len(text)

    def flush(self) -> None:
        if self._partial:
            self.output.line(self.name, self._partial)
            self._partial = ""


class Child:
    """A running child process whose output lines are copied to an :class:`Output`."""

    def __init__(
        self,
        name: str,
        argv: Sequence[str],
        output: Output,
        cwd: Path,
        env: dict[str, str],
        spare: bool = False,
    ) -> None:
        self.name = name
        self.spare = spare  # a warm spare (services/launcher/spare.py) until :meth:`activate`
        self.proc = subprocess.Popen(
            list(argv),
            cwd=cwd,
            env=env,
            stdin=subprocess.PIPE if spare else subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            process_group=0,  # its own group: the terminal's Ctrl-C reaches the launcher only
        )
        self._pump = threading.Thread(target=self._copy, args=(output,), name=f"log-{name}")
        self._pump.start()

    @property
    def pid(self) -> int:
        """The child's process id (also its process group id)."""
        return self.proc.pid

    def _copy(self, output: Output) -> None:
        assert self.proc.stdout is not None
        for raw in self.proc.stdout:
            output.line(self.name, raw.decode("utf-8", "replace"))

    def activate(self, args: Sequence[str]) -> None:
        """Make a warm spare run its service with ``args`` (one JSON line on its stdin)."""
        assert self.spare and self.proc.stdin is not None
        self.proc.stdin.write((json.dumps(list(args)) + "\n").encode())
        self.proc.stdin.close()
        self.spare = False

    def alive(self) -> bool:
        """Whether the process is still running."""
        return self.proc.poll() is None

    def signal(self, sig: int) -> None:
        """Send ``sig`` to the child's whole process group (no error if it is gone)."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, sig)

    def stop(self, timeout_s: float) -> int:
        """SIGTERM, then SIGKILL after ``timeout_s`` [s]; returns the exit status."""
        if self.alive():
            self.signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.signal(signal.SIGKILL)
        status = self.proc.wait()
        self._pump.join(5.0)
        return status
