"""Every script of examples/ runs against the launched stack (one stack for all of them, started
as ``make up`` starts it), as a user runs it: a fresh interpreter, the hub's endpoint on its
command line, exit status 0 and the lines it promises."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from launched_stack import Up
from service_procs import REPO

EXAMPLES = REPO / "examples"
RUN_TIMEOUT_S = 120.0  # [s] a fresh interpreter and a motion of a few seconds on a busy machine


@pytest.fixture
def stack(shared_stack: Up) -> Up:
    """The launched stack the e2e tests share (tests/e2e/conftest.py)."""
    return shared_stack


def run_example(up: Up, script: str, *args: str) -> str:
    """Run ``examples/<script>`` against ``up``; its stdout (the test fails on a non-zero exit)."""
    env = {**os.environ, "PBD_CONNECT": up.endpoint}
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        check=False,
    )
    assert done.returncode == 0, f"{script}: {done.stdout}\n{done.stderr}\n{up.output()[-3000:]}"
    return done.stdout


def test_the_wire_alone_moves_the_cup_and_reads_the_trajectory(stack: Up) -> None:
    out = run_example(stack, "raw_wire.py", "--connect", stack.endpoint)
    moved, back = re.findall(
        r"scene \d+ \(cup ([+-]\d\.\d+) m in x\): converged, (\d+) samples", out
    )
    assert moved == ("+0.020", "291") and back == ("+0.000", "291"), out


def test_a_circle_at_30_hz_prints_the_latency_of_each_answered_update(stack: Up) -> None:
    out = run_example(stack, "circle.py", "--connect", stack.endpoint, "--seconds", "2")
    latencies = [float(ms) for ms in re.findall(r"latency ([\d.]+) ms", out)]
    counts = re.search(r"(\d+)/(\d+) updates answered", out)
    assert counts is not None, out
    answered, sent = int(counts.group(1)), int(counts.group(2))
    assert sent == 60 and answered >= 1 and len(latencies) == answered + 1, out  # + the median
    assert all(0.0 < ms < 5000.0 for ms in latencies), out


def test_the_notebook_snippet_runs_as_a_script(stack: Up) -> None:
    out = run_example(stack, "notebook.py")
    assert "'engine'" in out and "converged" in out, out


def test_adapt_plot_and_execute(stack: Up, tmp_path: Path) -> None:
    png = tmp_path / "adapted.png"
    out = run_example(stack, "adapt_plot_execute.py", "--connect", stack.endpoint, "-o", str(png))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert re.search(r"converged: 291 samples", out), out
    assert re.search(r"executed trajectory \d+: the arm at", out), out
    clearance = re.search(r"clearance to box: (\d+) mm", out)
    assert clearance is not None and int(clearance.group(1)) > 10, out


def test_teach_along_a_csv_path_stores_a_demonstration(stack: Up) -> None:
    out = run_example(stack, "teach_csv.py", "--connect", stack.endpoint, "--name", "swept")
    stored = re.search(r"stored swept version 1: (\d+) samples over ([\d.]+) s", out)
    assert stored is not None and int(stored.group(1)) > 100, out
