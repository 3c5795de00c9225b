"""``python tests/hosts/forge.py ENDPOINT IDENTITY``: a stranger on the cell network forging.

Run on the camera PC by the three-host test with an identity that may not publish trajectories
(perception's). It reads the engine's trajectories and publishes the most convincing forgery it
can every 50 ms: a converged child of the newest genuine one (same session, its digest as
parent, the next seq and scene), ending 5 cm lower. Without access control the robot would join
it (docs/messages.md, "Which trajectory"); with it the hub drops every one. Prints
``{"published": N}`` on SIGTERM or SIGINT.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
from dataclasses import replace
from pathlib import Path
from types import FrameType

import numpy as np
import zenoh

from shared.contract.codec import decode, encode
from shared.contract.lineage import trajectory_digest
from shared.contract.messages import AdaptedTrajectory
from shared.contract.session import load_config
from shared.contract.topics import Topics

PERIOD_S = 0.05  # [s]
DROP_M = 0.05  # [m] how much lower the forged motion ends


def forged(genuine: AdaptedTrajectory) -> AdaptedTrajectory:
    """A converged child of ``genuine`` in its lineage, ending :data:`DROP_M` lower."""
    poses = genuine.poses.copy()
    poses[:, 2] -= np.linspace(0.0, DROP_M, poses.shape[0])
    return replace(
        genuine,
        poses=poses,
        converged=True,
        scene_seq=genuine.scene_seq + 1,
        seq=(genuine.seq or 0) + 1,
        parent=trajectory_digest(genuine),
    )


def main(endpoint: str, identity: Path) -> None:
    """Forge until SIGTERM/SIGINT; print how many forgeries were published."""
    done = threading.Event()
    latest: list[AdaptedTrajectory] = []
    ours: set[str] = set()  # a session receives its own puts: never forge from a forgery

    def stop(_signum: int, _frame: FrameType | None) -> None:
        done.set()

    def on_trajectory(sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), AdaptedTrajectory)
        if msg.converged and trajectory_digest(msg) not in ours:
            latest[:] = [msg]

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    topics = Topics()
    published = 0
    with zenoh.open(load_config("client", connect=[endpoint], identity=identity)) as session:
        session.declare_subscriber(topics.adapted_trajectory(), on_trajectory)
        with session.declare_publisher(topics.adapted_trajectory()) as pub:
            print(json.dumps({"ready": True}), flush=True)
            while not done.wait(PERIOD_S):
                if latest:
                    forgery = forged(latest[0])
                    ours.add(trajectory_digest(forgery))
                    pub.put(encode(forgery))
                    published += 1
                    if published == 1:
                        print(json.dumps({"first": forgery.scene_seq}), flush=True)
    print(json.dumps({"published": published}), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], Path(sys.argv[2]))
