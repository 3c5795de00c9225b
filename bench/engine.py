"""Engine benchmark: RK4 step cost and convergence after a 15 cm / 90° target move.

For each n the example pick-and-place task (three references) is built with n samples; the target
is moved 15 cm and turned 90° about the vertical; the simulation then runs with the default
parameters until its stop criterion holds or the wall-clock budget runs out. The step cost is
measured for both kernels (``EngineParams.kernel``), interleaved so that both see the same load.
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import time
from typing import Any

import numpy as np
from scipy.linalg import solveh_banded

from shared.engine import EngineParams, ParticleSimulation
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.params import KERNELS

SIZES = (100, 1_000, 10_000)


def step_times(sims: dict[str, ParticleSimulation], repeats: int) -> dict[str, float]:
    """Median wall time [s] of one RK4 step of each simulation, over ``repeats`` steps taken in
    turn (after one untimed step each: the first step after a scene change does more work)."""
    times: dict[str, list[float]] = {name: [] for name in sims}
    for sim in sims.values():
        sim.step()
    for _ in range(repeats):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            sim.step()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(t)) for name, t in times.items()}


def converge(n: int, budget_s: float) -> dict[str, Any]:
    """Steps and seconds to converge for ``n`` samples, within ``budget_s`` seconds."""
    demo = pick_and_place(n)
    scene = moved_target_scene(demo)
    timing: dict[str, ParticleSimulation] = {
        k: ParticleSimulation(demo, EngineParams(kernel=k)) for k in KERNELS
    }
    for t in timing.values():
        t.set_scene(scene)
    per_step = step_times(timing, repeats=100 if n <= 1_000 else 10)
    sim = ParticleSimulation(demo, EngineParams())
    sim.set_scene(scene)
    t0 = time.perf_counter()
    while not sim.converged and time.perf_counter() - t0 < budget_s:
        sim.run(max_steps=100)
    seconds = time.perf_counter() - t0
    return {
        "n": sim.demonstration.n,
        "rk4_step_us_numpy": per_step["numpy"] * 1e6,
        "rk4_step_us_numba": per_step["numba"] * 1e6,
        "converged": sim.converged,
        "steps": sim.steps_since_change,
        "seconds": seconds,
        "distance_to_equilibrium": sim.distance_to_equilibrium,
        "damping": sim.damping,
        "dt": sim.dt,
    }


def run(budget_s: float = 120.0) -> list[dict[str, Any]]:
    """One row per size in :data:`SIZES`."""
    return [converge(n, budget_s) for n in SIZES]


#: Sizes of the solve section: to 100,000 samples, where the growth must still be linear.
SOLVE_SIZES = (100, 1_000, 10_000, 100_000)


def band_solve_s(n: int) -> float:
    """Seconds of one ``scipy.linalg.solveh_banded`` of the position system's size: 3n
    unknowns, 5 super-diagonals, 3 right-hand sides (the yardstick of the solver's target)."""
    ab = np.zeros((6, 3 * n))
    ab[-1] = 4.0
    ab[-2] = -1.0
    ab[0] = -0.5
    rhs = np.ones((3 * n, 3))
    t0 = time.perf_counter()
    solveh_banded(ab, rhs, check_finite=False)
    return time.perf_counter() - t0


def solve(n: int, repeats: int = 15) -> dict[str, Any]:
    """The direct solver on the same move, ``repeats`` solves from the demonstration, each
    beside one band solve of the same size (interleaved: both see the same load).

    On a shared machine a CPU-bound call of a millisecond is often preempted; the fastest of the
    repeats is its cost without that, so the ratio is taken between the two minima (the medians
    are given too)."""
    demo = pick_and_place(n)
    scene = moved_target_scene(demo)
    sim = ParticleSimulation(demo, EngineParams())
    p0, q0 = sim.state.p.copy(), sim.state.q.copy()
    times, bands, report = [], [], None
    for _ in range(repeats if n <= 10_000 else 3):
        sim.set_rest_state(p0.copy(), q0.copy())  # from the demonstration again
        sim.set_scene(scene)
        t0 = time.perf_counter()
        report = solve_equilibrium(sim)
        times.append(time.perf_counter() - t0)
        bands.append(band_solve_s(n))
    assert report is not None
    return {
        "n": sim.demonstration.n,
        "solve_ms": float(np.min(times)) * 1e3,
        "solve_ms_median": float(np.median(times)) * 1e3,
        "band_solve_ms": float(np.min(bands)) * 1e3,
        "ratio_to_band_solve": float(np.min(times) / np.min(bands)),
        "iterations": report.iterations,
        "converged": report.converged,
        "max_force": report.max_force,
        "max_torque": report.max_torque,
    }


def growth_exponent(ns: list[float], seconds: list[float]) -> float:
    """The exponent k of a least-squares fit seconds ∝ nᵏ (log-log)."""
    slope, _ = np.polyfit(np.log(ns), np.log(seconds), 1)
    return float(slope)


def run_solve() -> list[dict[str, Any]]:
    """One row per size in :data:`SOLVE_SIZES`, each with the growth exponent from the
    previous size."""
    rows = [solve(n) for n in SOLVE_SIZES]
    for before, row in itertools.pairwise(rows):
        row["exponent_from_previous"] = growth_exponent(
            [before["n"], row["n"]], [before["solve_ms"], row["solve_ms"]]
        )
    return rows


_FIRST_CALL = """
import json, time
t0 = time.perf_counter()
from shared.engine import ParticleSimulation
from shared.engine.equilibrium import solve_equilibrium
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.simulation import prepare_kernels
from shared.engine.params import EngineParams
t1 = time.perf_counter()
prepare_kernels(EngineParams())
t2 = time.perf_counter()
demo = pick_and_place(1000)
scene = moved_target_scene(demo)
later = []
for k in range(6):
    sim = ParticleSimulation(demo)
    sim.set_scene(scene)
    later.append(solve_equilibrium(sim).seconds * 1e3)
print(json.dumps({"import_s": t1 - t0, "load_kernels_s": t2 - t1, "first_solve_ms": later[0],
                  "best_later_solve_ms": min(later[1:])}))
"""


def run_first_call(processes: int = 3) -> list[dict[str, Any]]:
    """A fresh process per row (numba's disk cache filled, as ``make`` leaves it): imports,
    loading the compiled kernels, then the first solve at n = 1,000 and the fastest of five more
    (a single solve on a loaded machine may be preempted: the fastest is its own cost)."""
    rows = []
    for k in range(processes):
        done = subprocess.run(
            [sys.executable, "-c", _FIRST_CALL], capture_output=True, text=True, check=True
        )
        rows.append({"process": k + 1, **json.loads(done.stdout.strip().splitlines()[-1])})
    return rows
