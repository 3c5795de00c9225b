"""Measure what recording costs the engine loop: ``python -m shared.recording.overhead``.

Runs the example task (pick and place, target moved) twice from the same state, in alternating
blocks: RK4 steps alone, and RK4 steps each followed by :meth:`EngineLogger.log_iteration`.
Wall-clock time is what counts, since rerun encodes and writes in background threads that
compete with the engine for the CPU. Also reports the file size per iteration and the growth of
the process's resident memory over the run and over its second half (≈ 0 when bounded).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

from shared.engine import EngineParams, ParticleSimulation
from shared.engine.examples import moved_target_scene, pick_and_place

from .engine import EngineLogger
from .recorder import new_run_id, open_recording


@dataclass(frozen=True)
class Overhead:
    """Result of :func:`measure`: times per iteration [ms], file size [KiB/iteration], RSS [MiB]."""

    n: int
    iterations: int
    step_ms: float
    logged_ms: float
    kib_per_iteration: float
    rss_growth_mib: float
    rss_growth_second_half_mib: float

    @property
    def overhead(self) -> float:
        """Relative slow-down of the loop by logging (0.1 = 10 %)."""
        return self.logged_ms / self.step_ms - 1.0


def measure(
    n: int = 1000, iterations: int = 2000, block: int = 100, heavy_every: int = 10
) -> Overhead:
    """Time ``iterations`` steps with and without logging at ``n`` samples, alternating in
    blocks of ``block`` steps so that a change in the machine's load hits both alike."""
    demo = pick_and_place(n)
    plain = ParticleSimulation(demo, EngineParams())
    logged = ParticleSimulation(demo, EngineParams())
    for sim in (plain, logged):
        sim.set_scene(moved_target_scene(sim.demonstration))
    proc = psutil.Process()
    with tempfile.TemporaryDirectory() as tmp:
        rec = open_recording("engine", new_run_id(), Path(tmp))
        logger = EngineLogger(rec, heavy_every=heavy_every)
        logger.log_demonstration(logged.demonstration)
        t_plain = t_logged = 0.0
        rss0 = proc.memory_info().rss
        rss_half = rss0
        for start in range(0, iterations, block):
            t0 = time.perf_counter()
            for _ in range(block):
                plain.step()
            t1 = time.perf_counter()
            for i in range(start, start + block):
                logged.step()
                logger.log_iteration(i, time.time(), logged)
            t2 = time.perf_counter()
            t_plain += t1 - t0
            t_logged += t2 - t1
            if start < iterations // 2 <= start + block:
                rss_half = proc.memory_info().rss
        rec.flush()
        rss_end = proc.memory_info().rss
        size = rec.path.stat().st_size if rec.path else 0
        rec.close()
    return Overhead(
        n=n,
        iterations=iterations,
        step_ms=1e3 * t_plain / iterations,
        logged_ms=1e3 * t_logged / iterations,
        kib_per_iteration=size / 1024 / iterations,
        rss_growth_mib=(rss_end - rss0) / 2**20,
        rss_growth_second_half_mib=(rss_end - rss_half) / 2**20,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="samples of the demonstration")
    parser.add_argument("--iterations", type=int, default=2000, help="RK4 steps per variant")
    parser.add_argument("--heavy-every", type=int, default=10, help="heavy parts every k steps")
    args = parser.parse_args()
    r = measure(args.n, args.iterations, heavy_every=args.heavy_every)
    print(
        f"n={r.n} iterations={r.iterations} heavy_every={args.heavy_every}: "
        f"step {r.step_ms:.2f} ms, step+log {r.logged_ms:.2f} ms, "
        f"overhead {100 * r.overhead:.1f} %, "
        f"file {r.kib_per_iteration:.1f} KiB/iteration, RSS growth {r.rss_growth_mib:.1f} MiB "
        f"(second half {r.rss_growth_second_half_mib:.1f} MiB)"
    )


if __name__ == "__main__":
    main()
