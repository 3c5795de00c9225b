"""``python tests/hosts/probe.py ENDPOINT [IDENTITY]``: the robot's traffic, one JSON line each.

Run inside a host's namespace by the three-host test (it cannot open a session there itself):
each ``robot/state`` prints ``{"t": <Unix time of arrival>, "source": <its source_time>, "kind":
"state", "moving": …}`` and
each ``robot/status`` ``{"t": …, "kind": "status", "motion": …, "watchdog": <count>,
"lineage": <count>}`` (the robot's refusals of those kinds), so the
test measures when the robot's messages stopped and came back. Stops on SIGTERM or SIGINT.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from pathlib import Path
from types import FrameType

import zenoh

from shared.contract.codec import decode
from shared.contract.messages import RobotState
from shared.contract.robot_api import RobotStatus
from shared.contract.session import load_config
from shared.contract.topics import Topics

_lock = threading.Lock()


def _emit(record: dict[str, object]) -> None:
    with _lock:  # two callback threads: whole lines only
        sys.stdout.write(json.dumps(record) + "\n")
        sys.stdout.flush()


def _on_state(sample: zenoh.Sample) -> None:
    state = decode(sample.payload.to_bytes(), RobotState)
    _emit({"t": time.time(), "source": state.source_time, "kind": "state", "moving": state.moving})


def _on_status(sample: zenoh.Sample) -> None:
    status = decode(sample.payload.to_bytes(), RobotStatus)
    counts = {kind: status.errors.get(kind, 0) for kind in ("watchdog", "lineage")}
    record = {"t": time.time(), "source": status.source_time, "kind": "status"}
    _emit({**record, "motion": status.motion, **counts})


def main(endpoint: str, identity: Path | None) -> None:
    """Print the robot's traffic until SIGTERM/SIGINT."""
    done = threading.Event()

    def stop(_signum: int, _frame: FrameType | None) -> None:
        done.set()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    topics = Topics()
    config = load_config("client", connect=[endpoint], identity=identity)
    with zenoh.open(config) as session:
        session.declare_subscriber(topics.robot_state(), _on_state)
        session.declare_subscriber(topics.robot_status(), _on_status)
        _emit({"t": time.time(), "kind": "ready"})
        done.wait()


if __name__ == "__main__":
    main(sys.argv[1], Path(sys.argv[2]) if len(sys.argv) > 2 else None)
