"""Adapt to a moved cup, read the trajectory as arrays, plot it against the demonstration, execute.

    .venv/bin/python examples/adapt_plot_execute.py [--connect ENDPOINT] [-o adapted.png]

The plot has two views of the tool's path in the robot base frame: from above (x, y) and from
the side (x, z), the demonstration dashed, the adapted trajectory solid, the objects as circles
of their radius. Executing holds the dead man's switch until the arm is done.
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")  # no display needed: the figure goes to a file
import matplotlib.pyplot as plt
from matplotlib.patches import Circle

from shared.client import RobotFailed, connect


def main(endpoint: str | None, output: str, xyz: tuple[float, float, float]) -> int:
    with connect(endpoint) as cell:
        moved = cell.scene.move("cup", xyz, rpy_deg=(0.0, 0.0, 60.0))  # metres, degrees
        traj = cell.engine.wait_converged(timeout_s=20.0, scene_seq=moved.scene.seq)
        demo = cell.demos.get(traj.demo_name)
        print(
            f"converged: {traj.times.size} samples over {traj.times[-1]:.2f} s, ends at "
            f"{traj.positions[-1].round(3)} m, gripper {traj.gripper is not None}, "
            f"{len(traj.extras)} extras"
        )
        figure, (top, side) = plt.subplots(1, 2, figsize=(10, 4.5))
        for view, (i, j), label in ((top, (0, 1), "y"), (side, (0, 2), "z")):
            view.plot(demo.poses[:, i], demo.poses[:, j], "--", label="demonstration")
            view.plot(traj.positions[:, i], traj.positions[:, j], label="adapted")
            for obj in moved.scene.objects:
                centre = (float(obj.pose[i]), float(obj.pose[j]))
                view.add_patch(Circle(centre, obj.radius, fill=False))
                view.annotate(obj.id, centre)
            view.set(xlabel="x [m]", ylabel=f"{label} [m]", aspect="equal")
        top.legend()
        figure.savefig(output, dpi=80)
        print(f"plot: {output}")
        try:
            done = cell.robot.execute(traj)
        except RobotFailed as exc:
            print(f"not executed: {exc}")
            return 1
        arm = "unknown" if done.tool_pose is None else done.tool_pose[:3].round(4)
        print(f"executed trajectory {done.status.trajectory_seq}: the arm at {arm} m")
        for obstacle, distance in done.clearances.items():
            print(f"clearance to {obstacle}: {distance * 1000:.0f} mm")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", metavar="ENDPOINT", help="the hub (default: make up's)")
    parser.add_argument("-o", "--output", default="adapted.png", help="the plot (PNG)")
    parser.add_argument("--xyz", type=float, nargs=3, default=(0.55, -0.08, 0.045))
    args = parser.parse_args()
    raise SystemExit(main(args.connect, args.output, tuple(args.xyz)))
