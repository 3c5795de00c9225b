"""Teach a demonstration by guiding the simulated arm along a CSV path, and store it.

    .venv/bin/python examples/teach_csv.py [--connect ENDPOINT] [--path services/robot/sweep.csv]

The path is ``t,x,y,z,qx,qy,qz,qw[,gripper]`` (seconds, metres, quaternion xyzw in the robot
base frame, gripper opening in metres). The hand first brings the arm to the path's start, the
recording starts (with the scene's objects as the references), the hand moves the arm along
the path, and the recording is stored as a new version of NAME in the demostore.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shared.client import connect
from shared.client.paths import read_path

SWEEP = Path(__file__).resolve().parent.parent / "services" / "robot" / "sweep.csv"


def main(endpoint: str | None, path: Path, name: str) -> int:
    route = read_path(str(path))  # a bad file: one line naming the file, line and column
    with connect(endpoint) as cell:
        cell.robot.guide(route, to_start=True)  # before recording: only the path is taught
        refs = cell.robot.teach_start(name)
        print(f"recording {name} with references {[r.id for r in refs]}")
        cell.robot.guide(route)  # returns once the arm has finished the path
        demo, stored = cell.robot.teach_stop()
        assert stored is not None
        print(
            f"stored {stored.name} version {stored.version}: {demo.times.size} samples over "
            f"{demo.times[-1] - demo.times[0]:.2f} s"
        )
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", metavar="ENDPOINT", help="the hub (default: make up's)")
    parser.add_argument("--path", type=Path, default=SWEEP, help="the CSV path to guide along")
    parser.add_argument("--name", default="sweep", help="store it under this name")
    args = parser.parse_args()
    raise SystemExit(main(args.connect, args.path, args.name))
