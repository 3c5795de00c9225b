"""Move the cup along a circle at 30 Hz and print the latency of the engine's answer to each update.

The circle (radius 3 cm by default) starts and ends where the cup is, in the table plane; every
update is published at once (``cell.scene.stream()``: latest wins, nothing waits), and the
engine's first trajectory answering it is timed from the update's ``source_time``::

    .venv/bin/python examples/circle.py [--connect tcp/127.0.0.1:7447] [--seconds 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
import threading
import time

import numpy as np

from shared.client import Trajectory, connect


def main(
    endpoint: str | None,
    ref: str = "cup",
    radius_m: float = 0.03,
    hz: float = 30.0,
    seconds: float = 3.0,
) -> list[float]:
    """Stream the circle; returns the latencies [s] of the updates the engine answered."""
    answered: dict[int, float] = {}  # scene seq → arrival of its first trajectory [s]
    lock = threading.Lock()

    def on_update(traj: Trajectory) -> None:  # on Zenoh's thread: keep it short
        with lock:
            answered.setdefault(traj.scene_seq, time.time())

    with connect(endpoint) as cell:
        cell.engine.updates(callback=on_update)
        with cell.scene.stream() as stream:
            start = next(r for r in stream.scene.objects if r.id == ref).pose[:3].copy()
            centre = start - np.array([radius_m, 0.0, 0.0])
            sent: dict[int, float] = {}
            steps = int(seconds * hz)
            for k in range(1, steps + 1):
                angle = 2.0 * math.pi * k / steps  # ends at 2π: back where it started
                xyz = centre + radius_m * np.array([math.cos(angle), math.sin(angle), 0.0])
                update = stream.move(ref, xyz)
                sent[update.seq] = update.source_time
                time.sleep(max(0.0, 1.0 / hz - 0.001))
        time.sleep(0.5)  # the last answers on their way
    latencies = []
    for seq, sent_at in sorted(sent.items()):
        with lock:
            arrived = answered.get(seq)
        if arrived is None:
            print(f"scene {seq}: superseded (the engine adapted to a newer one first)")
            continue
        latencies.append(arrived - sent_at)
        print(f"scene {seq}: latency {(arrived - sent_at) * 1000:.1f} ms")
    if latencies:
        print(
            f"{len(latencies)}/{len(sent)} updates answered, median latency "
            f"{statistics.median(latencies) * 1000:.1f} ms"
        )
    return latencies


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", metavar="ENDPOINT", help="the hub (default: make up's)")
    parser.add_argument("--ref", default="cup", help="the object to move")
    parser.add_argument("--radius", type=float, default=0.03, help="circle radius [m]")
    parser.add_argument("--hz", type=float, default=30.0, help="updates per second")
    parser.add_argument("--seconds", type=float, default=3.0, help="one lap takes this long [s]")
    args = parser.parse_args()
    main(args.connect, args.ref, args.radius, args.hz, args.seconds)
