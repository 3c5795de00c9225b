"""Scale benchmark: long demonstrations and crowded scenes through the direct solver.

A 10-minute demonstration at 100 Hz is 60,000 samples (:func:`pick_and_place` stretched to
600 s); a crowded scene has 20 references (the example task's 3 and 17 markers along the path)
and 20 obstacles (balls of 2 cm scattered over the workspace, some touching the path). Each row
is the fastest of a few solves from the demonstration after the target's 15 cm / 90° move, and
the growth exponent k of solve time ∝ nᵏ is fitted over the sizes of each scene kind.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from bench.engine import growth_exponent
from shared.engine import EngineParams, ParticleSimulation, Reference, Scene
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.model import Demonstration

SIZES = (1_000, 6_000, 60_000)
#: Samples per second of the long demonstration [Hz].
RATE_HZ = 100.0


def crowded(
    demo: Demonstration, markers: int = 17, obstacles: int = 20
) -> tuple[Demonstration, Scene]:
    """``demo`` with ``markers`` more references 3 cm beside its path, and the moved-target
    scene with ``obstacles`` balls (seeded) in the workspace."""
    picks = np.linspace(0, demo.n - 1, markers + 2)[1:-1].astype(int)
    extra = [
        Reference(f"marker{k}", demo.poses[i] + np.array([0.0, 0.03, -0.03, 0, 0, 0, 0]), 0.01)
        for k, i in enumerate(picks)
    ]
    busy = demo.with_poses(demo.poses, (*demo.references, *extra))
    rng = np.random.default_rng(7)
    low, high = demo.poses[:, :3].min(axis=0), demo.poses[:, :3].max(axis=0)
    balls = [
        Reference(f"ball{k}", np.concatenate((rng.uniform(low, high), [0, 0, 0, 1.0])), 0.02)
        for k in range(obstacles)
    ]
    moved = moved_target_scene(busy)
    return busy, Scene.of(list(moved.references.values()), None, balls)


def _solve_s(demo: Demonstration, scene: Scene, repeats: int) -> tuple[float, int, bool, int]:
    """Fastest solve [s] of ``repeats``, its Newton iterations, convergence and link count."""
    sim = ParticleSimulation(demo, EngineParams())
    p0, q0 = sim.state.p.copy(), sim.state.q.copy()
    best, report = np.inf, None
    for _ in range(repeats):
        sim.set_rest_state(p0.copy(), q0.copy())
        sim.set_scene(scene)
        t0 = time.perf_counter()
        report = solve_equilibrium(sim)
        best = min(best, time.perf_counter() - t0)
    assert report is not None
    return best, report.iterations, report.converged, int(sim.links.receiver.size)


def run() -> list[dict[str, Any]]:
    """One row per size and scene kind, with the ratio crowded / 3 references and the fitted
    growth exponent of each kind (the same on every row of that kind)."""
    rows: list[dict[str, Any]] = []
    for n in SIZES:
        demo = pick_and_place(n, duration=n / RATE_HZ)
        plain = moved_target_scene(demo)
        busy, scene = crowded(demo)
        repeats = 5 if n <= 6_000 else 2
        t_plain, it_plain, ok_plain, links_plain = _solve_s(demo, plain, repeats)
        t_busy, it_busy, ok_busy, links_busy = _solve_s(busy, scene, repeats)
        for kind, t, it, ok, links in (
            ("3 references", t_plain, it_plain, ok_plain, links_plain),
            ("20 references + 20 obstacles", t_busy, it_busy, ok_busy, links_busy),
        ):
            rows.append({"n": n, "demonstration_s": n / RATE_HZ, "scene": kind, "links": links,
                         "solve_ms": t * 1e3, "iterations": it, "converged": ok,
                         "ratio_to_3_references": t / t_plain})  # fmt: skip
    for kind in {r["scene"] for r in rows}:
        mine = [r for r in rows if r["scene"] == kind]
        k = growth_exponent([r["n"] for r in mine], [r["solve_ms"] for r in mine])
        for r in mine:
            r["growth_exponent"] = k
    return rows
