"""A headless rerun server standing in for the viewer in tests; it saves what it receives."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from recording_readback import entity_paths
from service_procs import wait_until

from shared.recording.recorder import viewer_listening, viewer_url

START_TIMEOUT_S = 10.0


@contextmanager
def headless_viewer(port: int, save: Path) -> Iterator[None]:
    """``rerun --serve-grpc`` on ``port``, saving to ``save``, until the block ends.

    The ``rerun`` script starts the viewer binary as its child, so the server runs in a session
    of its own and the whole process group is stopped at the end: terminating only the script
    would leave the binary running after the tests.
    """
    rerun = str(Path(sys.executable).with_name("rerun"))
    server = subprocess.Popen(
        [rerun, "--serve-grpc", "--port", str(port), "--save", str(save)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        url = viewer_url(f"127.0.0.1:{port}")
        wait_until(lambda: viewer_listening(url, 0.1), START_TIMEOUT_S, "the rerun server", 0.05)
        yield
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(10.0)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait(10.0)


def received_entities(save: Path) -> set[str]:
    """The entities in the server's file so far; empty while it has not written a whole frame.

    The server writes as it receives: a read can meet a frame cut in the middle, which rerun
    reports as a RuntimeError ("payload exceeds file size"), or no file yet.
    """
    try:
        return entity_paths(save) if save.exists() else set()
    except (OSError, ValueError, RuntimeError):
        return set()
