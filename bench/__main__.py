"""``make bench``: every benchmark of the project, printed as tables and written as JSON.

Usage: ``python -m bench [--budget-s S] [--out DIR] [--only NAME ...]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench import (
    cli_startup,
    cold_start,
    defaults,
    engine,
    latency,
    move_latency,
    perception_service,
    recording,
    scale,
    security,
    targets,
    versus,
)
from shared.perception import bench as perception_bench
from shared.robot import bench as robot_bench

#: name → (title, run(args) → rows)
SECTIONS: dict[str, tuple[str, Callable[[argparse.Namespace], list[dict[str, Any]]]]] = {
    "engine": (
        "RK4 simulation: step cost and convergence after a 15 cm / 90° target move",
        lambda a: engine.run(a.budget_s),
    ),
    "solve": (
        "direct equilibrium solver (Newton, O(n) per iteration) on the same move",
        lambda a: engine.run_solve(),
    ),
    "solve_first_call": (
        "a fresh process per row (disk cache filled): load the kernels, then two solves",
        lambda a: engine.run_first_call(),
    ),
    "scale": (
        "long demonstrations (100 Hz) and a crowded scene through the direct solver",
        lambda a: scale.run(),
    ),
    "latency": (
        "scene update → converged trajectory over Zenoh (n = 1,000), a 30 Hz soak, then 100 Hz",
        lambda a: latency.run(soak_s=a.soak_s),
    ),
    "cold_start": (
        "a fresh engine: start to ready, then its first load, with an empty and a filled cache",
        lambda a: cold_start.run(),
    ),
    "recording": (
        "the engine service's Rerun recording: cost per RK4 step at n = 1,000",
        lambda a: recording.run(),
    ),
    "versus_dmp": (
        "adaptation time: the direct solver against movement_primitives' Cartesian DMP",
        lambda a: versus.run(a.rail),
    ),
    "defaults": (
        "one parameter varied from the defaults, n = 300, 15 cm / 90° target move",
        lambda a: defaults.run(),
    ),
    "robot_ik": (
        "inverse kinematics of a 1,000-sample trajectory on the bundled arm",
        lambda a: [robot_bench.run()],
    ),
    "perception": (
        "ArUco detection and pose, 1280×720 frames with 5 markers",
        lambda a: [perception_bench.run()],
    ),
    "perception_service": (
        "the perception service reading a 1280×720 video at 60 fps, 5 markers",
        lambda a: [perception_service.run()],
    ),
    "move_latency": (
        "moved object → converged trajectory, in camera frames (simulated camera, 15 and 30 Hz)",
        lambda a: move_latency.run(),
    ),
    "obstacles": (
        "obstacle force law and gain, an obstacle across the approach, n = 300",
        lambda a: defaults.obstacle_rows(),
    ),
    "cli_startup": (
        "pbd start-up: a fresh interpreter, the command's imports, a refused connection",
        lambda a: cli_startup.run(),
    ),
    "security": (
        "round trip through the hub: plain TCP, mutual TLS, access control, size/rate limits",
        lambda a: security.run(),
    ),
}


def table(rows: list[dict[str, Any]]) -> str:
    """A markdown table of ``rows`` (the keys of the first row are the columns)."""
    if not rows:
        return "(no rows)"
    cols = list(rows[0])

    def fmt(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(r.get(c)) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def _cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), with "AVX-512" when it has it: LAPACK's band
    solve, the solver's yardstick, is ~2.4x faster with it, the compiled kernels are not."""
    try:
        info = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return platform.processor()
    names = [line.split(":", 1)[1].strip() for line in info.splitlines() if "model name" in line]
    flags = next((line for line in info.splitlines() if line.startswith("flags")), "")
    wide = ", AVX-512" if " avx512f" in flags else ""
    return (names[0] if names else platform.processor()) + wide


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--budget-s", type=float, default=120.0, help="wall-clock cap per run [s]")
    parser.add_argument("--soak-s", type=float, default=60.0, help="30 Hz soak duration [s]")
    parser.add_argument("--rail", type=Path, default=None, help="a RAIL copy for versus_dmp")
    parser.add_argument("--out", type=Path, default=Path("recordings/bench"))
    parser.add_argument("--only", nargs="*", choices=sorted(SECTIONS), default=None)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu": _cpu_model(),
        "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
        # Figures from a shared machine are only comparable as ratios within one run.
        "load_average": list(os.getloadavg()),
        "cpus": os.cpu_count(),
    }
    verdicts: list[dict[str, Any]] = []
    for name in args.only or list(SECTIONS):
        title, run = SECTIONS[name]
        print(f"\n## {name}: {title}\n", flush=True)
        rows = run(args)
        print(table(rows), flush=True)
        checked = targets.evaluate(name, rows)
        if checked:
            print(f"\ntargets of {name}:\n\n{table(checked)}", flush=True)
            verdicts.extend(checked)
        path = args.out / f"{name}.json"
        path.write_text(json.dumps({"machine": machine, "rows": rows}, indent=2) + "\n")
        print(f"\n(written to {path})", file=sys.stderr)
    if verdicts:
        print(f"\n## targets\n\n{table(verdicts)}", flush=True)
        path = args.out / "targets.json"
        path.write_text(json.dumps({"machine": machine, "rows": verdicts}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
