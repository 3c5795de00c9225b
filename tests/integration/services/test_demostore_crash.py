"""SIGKILL in the middle of writes: the database reopens consistent, no acknowledged write lost."""

from __future__ import annotations

import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from demostore_writer import NAME, height
from service_procs import REPO

from services.demostore.store import DemoStore

SAMPLES = 5000  # per version: ~280 kB payload, so a kill usually lands inside a write
# Acknowledgements before each kill; each round resumes the same file after the previous kill.
# Primes, so that a store that batched commits (every k puts) could not pass by coincidence.
ACKS_PER_ROUND = (13, 17, 23)
SOAK_KILLS = 100  # make soak


def write_until_killed(db: Path, acks_wanted: int) -> list[int]:
    """Run the writer, SIGKILL it after ``acks_wanted`` acknowledgements; return all it acked."""
    writer = subprocess.Popen(
        [
            sys.executable,
            str(Path(__file__).resolve().parents[2] / "support" / "demostore_writer.py"),
            str(db),
            str(SAMPLES),
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
    )
    acks: queue.Queue[int] = queue.Queue()

    def read_acks() -> None:
        assert writer.stdout is not None
        for line in writer.stdout:
            acks.put(int(line))

    reader = threading.Thread(target=read_acks, daemon=True)
    reader.start()
    acked: list[int] = []
    try:
        while len(acked) < acks_wanted:
            try:
                acked.append(acks.get(timeout=60.0))  # a loaded machine starts slowly
            except queue.Empty:
                raise AssertionError(f"writer stalled after {acked}") from None
    finally:
        writer.send_signal(signal.SIGKILL)
        writer.wait(5.0)
        reader.join(5.0)
    while not acks.empty():  # acknowledged between the last read and the kill
        acked.append(acks.get_nowait())
    assert writer.returncode == -signal.SIGKILL
    return acked


def kill_rounds(db: Path, acks_per_round: Sequence[int]) -> tuple[int, int]:
    """One writer per round, SIGKILLed after its acknowledgements, the store checked after each
    kill; returns (acknowledged versions, kills that landed after a commit, before its ack)."""
    acked: list[int] = []
    unacked_commits = 0
    for acks in acks_per_round:
        acked += write_until_killed(db, acks)
        with DemoStore(db) as store:
            assert store.integrity_ok()
            stored = store.versions(NAME)
            # Every acknowledged version; beyond them, only versions committed before their ack
            # was printed (at most one per kill).
            assert acked == list(range(1, len(acked) + 1))
            assert stored[: len(acked)] == acked
            assert len(stored) - len(acked) in (0, 1)
            unacked_commits += len(stored) - len(acked)
            for version in stored:
                msg = store.get(NAME, version).message()
                assert msg.version == version and msg.poses.shape == (SAMPLES, 7)
                np.testing.assert_array_equal(msg.poses[:, 2], height(version))
            acked = stored  # the next writer resumes after the last committed version
    with DemoStore(db) as store:
        assert store.put(store.get(NAME).message()) == acked[-1] + 1
    return len(acked), unacked_commits


def test_sigkill_during_writes_loses_no_acknowledged_version(tmp_path: Path) -> None:
    kill_rounds(tmp_path / "demos.sqlite", ACKS_PER_ROUND)


@pytest.mark.soak
def test_a_hundred_sigkills_during_writes_lose_no_acknowledged_version(tmp_path: Path) -> None:
    # Short rounds of different lengths (primes again), 100 kills on the same file.
    rounds = [(2, 3, 5, 7)[k % 4] for k in range(SOAK_KILLS)]
    start = time.monotonic()
    versions, unacked = kill_rounds(tmp_path / "demos.sqlite", rounds)
    print(
        f"demostore: {SOAK_KILLS} SIGKILLs mid-write, {versions} versions stored, 0 acknowledged "
        f"lost, {unacked} kills between a commit and its ack, {time.monotonic() - start:.0f} s"
    )
