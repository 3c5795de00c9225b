"""Our adaptation time against the Cartesian DMP of ``movement_primitives`` on the same pair.

A pair is two demonstrations of one task with different object positions: the output is adapted
to the input's object and start pose, by the engine's direct solver and by the DMP baseline
(:func:`shared.evaluation.baselines.dmp`, fit and rollout). With ``--rail DIR`` the pair is the
first two REACHING demonstrations of user 1 with different object positions; without it, two
synthetic S1 demonstrations (the benchmark must run on a fresh clone, which has no RAIL copy).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from shared.engine import Demonstration, Scene, adapt
from shared.evaluation.baselines import dmp
from shared.evaluation.rail import load_user_file
from shared.evaluation.synthetic import generate_series


def _pair(rail: Path | None) -> tuple[str, Demonstration, Demonstration]:
    if rail is None:
        a, b = generate_series("S1", count=2, seed=0)
        return "synthetic S1/00 → S1/01", b, a
    demos = load_user_file(rail / "REACHING" / "1.mat", drop_repeats=True)
    first = demos[0]
    other = next(d for d in demos if d.group != first.group)
    return f"RAIL {other.name} → {first.name}", other.demonstration, first.demonstration


def _median_s(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def run(rail: Path | None = None, repeats: int = 5) -> list[dict[str, Any]]:
    """One row: both methods' median time [ms] and their ratio."""
    label, output, inp = _pair(rail)
    scene = Scene.of(inp.references, inp.poses[0])
    ours = _median_s(lambda: adapt(output, scene, method="solve"), repeats)
    theirs = _median_s(lambda: dmp(output, scene), repeats)
    return [
        {
            "pair": label,
            "n": output.n,
            "particles_solve_ms": ours * 1e3,
            "dmp_ms": theirs * 1e3,
            "ratio": ours / theirs,
        }
    ]
