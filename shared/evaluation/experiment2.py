"""The paper's Experiment 2 (Section IV-A/B, Figs. 4–6): qualitative tasks T2, T3 and T4.

The demonstrations are generated deterministically by :mod:`shared.evaluation.tasks_demos`
(whose docstring describes them): T2 a bow to a target and an arrowhead drawn at it, T3 ironing
(pick an iron, iron on a board, put the iron back), T4 an obstacle put into the way of T2's
adapted bow. Each is adapted with the engine's RK4 simulation (III-D; ``method="solve"``, the
direct solver, gives the same rest state faster and is what the tests use) and measured:

- T2, for d_max = 0.2 and 0.4 m (Fig. 4 a/b): iterations to converge; the arrowhead's largest
  position [m] and orientation [deg] error in the target's frame (0 when the arrow turned and
  moved with the target); how far the bow leaves the vertical plane through its ends [m] (the
  paper: with the larger d_max the bow "loses its straight motion").
- T3 (d_max = 0.35 m from the board's radius, Fig. 6): the same errors for the ironing strokes in
  the board's frame and for the grasp and release samples in the iron's frame; whether the
  gripper values are those of the same samples (they travel with their particles).
- T4 (Fig. 5): snapshots of the relaxation after the obstacle appears, with the smallest
  clearance to its surface [m] at each, and at rest.

:func:`run_experiment2` writes the PNG figures and ``experiment2.json`` into a folder and, if
asked, one Rerun ``.rrd`` per run of the simulation (``<folder>/rerun/<name>.rrd``).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from shared.engine.adapt import Method
from shared.engine.model import Scene
from shared.engine.params import EngineParams
from shared.engine.simulation import ParticleSimulation
from shared.recording.engine import EngineLogger
from shared.recording.recorder import open_recording

from .tasks_demos import Task, bow_and_arrow, ironing, obstacle_for
from .tasks_plots import Panel, save_in_frame, save_panels
from .tasks_run import Array, clearance, frame_errors, in_frame, off_plane, relax

#: d_max [m] of T2's two runs (Fig. 4 a and b).
T2_DMAX = (0.2, 0.4)
#: d_max [m] of T4 (T2's scene with an obstacle).
T4_DMAX = 0.2
#: Iterations at which T4's two relaxations are drawn (a last panel shows each at rest).
T4_SNAPSHOTS = (0, 60, 200)
#: Iterations at which T3's step-wise adaptation is drawn (Fig. 6 e–h; the last is at rest).
T3_SNAPSHOTS = (0, 5, 20)
#: Figure files, in the order they are written.
FIGURES = ("t2.png", "t2_arrowhead.png", "t3.png", "t3_steps.png", "t3_strokes.png", "t4.png")
RECORDINGS = ("t2_dmax_0_2", "t2_dmax_0_4", "t3", "t4")


@contextmanager
def _logger(root: Path | None, name: str, every: int) -> Iterator[EngineLogger | None]:
    """An EngineLogger writing ``<root>/rerun/<name>.rrd``, or None without ``root``."""
    if root is None:
        yield None
        return
    recorder = open_recording(name, "rerun", root=root)
    try:
        yield EngineLogger(recorder, heavy_every=every, batch=every)
    finally:
        recorder.close()


def _adapt(
    task: Task,
    params: EngineParams,
    method: Method,
    snapshots: tuple[int, ...] = (),
    record: Path | None = None,
    name: str = "",
    every: int = 10,
) -> tuple[ParticleSimulation, dict[str, Any], dict[int, Array]]:
    sim = ParticleSimulation(task.demo, params)
    if sim.demonstration.n != task.demo.n:  # the part index ranges would no longer fit
        raise RuntimeError(f"{task.demo.name}: the zero-distance filter dropped samples")
    with _logger(record, name, every) as logger:
        if logger is not None:
            logger.log_demonstration(task.demo)
        result = relax(
            sim,
            task.scene,
            method=method,
            snapshots=snapshots,
            logger=logger,
            every=every,
            label=name,
        )
    stats: dict[str, Any] = {
        "method": method,
        "d_max": sim.links.d_max,
        "iterations": result.iterations,
        "converged": result.converged,
        "seconds": result.seconds,
    }
    poses = sim.poses()
    for part, span in task.parts.items():
        ref = task.scene.references[task.anchors[part]]
        pos_err, rot_err = frame_errors(task.demo, poses, ref, span)
        stats[f"{part}_position_error_m"] = pos_err
        stats[f"{part}_orientation_error_deg"] = rot_err
    return sim, stats, result.snapshots


def run_t2(
    n: int = 300, method: Method = "simulate", record: Path | None = None, every: int = 10
) -> tuple[dict[str, Any], list[Array]]:
    """T2 for each d_max of :data:`T2_DMAX`: statistics by d_max, and the adapted poses."""
    task = bow_and_arrow(n)
    out: dict[str, Any] = {}
    poses = []
    bow_end = task.parts["arrowhead"][0]
    for d_max, name in zip(T2_DMAX, RECORDINGS[:2], strict=True):
        sim, stats, _ = _adapt(task, EngineParams(d_max=d_max), method, (), record, name, every)
        stats["bow_off_plane_m"] = off_plane(sim.state.p[:bow_end])
        stats["demo_bow_off_plane_m"] = off_plane(task.demo.poses[:bow_end, :3])
        out[f"{d_max:g}"] = stats
        poses.append(sim.poses())
    return out, poses


def run_t3(
    n: int = 400, method: Method = "simulate", record: Path | None = None, every: int = 10
) -> tuple[dict[str, Any], Array, dict[int, Array]]:
    """T3 with the default d_max (4 × the board's radius = 0.35 m)."""
    task = ironing(n)
    sim, stats, snaps = _adapt(
        task, EngineParams(), method, T3_SNAPSHOTS, record, RECORDINGS[2], every
    )
    adapted = sim.result().demonstration
    # The gripper belongs to the particle: the adapted sample i keeps the demonstrated value.
    assert adapted.gripper is not None and task.demo.gripper is not None
    stats["gripper_unchanged"] = bool(np.array_equal(adapted.gripper, task.demo.gripper))
    return stats, sim.poses(), snaps


def run_t4(
    n: int = 300, record: Path | None = None, every: int = 10
) -> tuple[dict[str, Any], dict[int, Array], dict[int, Array], Scene]:
    """T4 (Fig. 5): T2's scene (d_max 0.2) reached once without an obstacle (top row), and once
    with an obstacle put where that adaptation's bow runs (bottom row). Both relaxations start
    from the demonstration and are simulated: their intermediate states are the point.

    Returns the statistics, the snapshots of both rows (iteration → positions) and the scene.
    """
    task = bow_and_arrow(n)
    params = EngineParams(d_max=T4_DMAX)
    free = ParticleSimulation(task.demo, params)
    relax(free, task.scene, method="solve")
    obstacle = obstacle_for(free.state.p)
    scene = Scene(task.scene.references, task.scene.robot_start, (obstacle,))
    top = ParticleSimulation(task.demo, params)
    first = relax(top, task.scene, snapshots=T4_SNAPSHOTS)
    first.snapshots[first.iterations] = top.state.p.copy()
    sim = ParticleSimulation(task.demo, params)
    with _logger(record, RECORDINGS[3], every) as logger:
        if logger is not None:
            logger.log_demonstration(task.demo)
        second = relax(
            sim,
            scene,
            snapshots=T4_SNAPSHOTS,
            logger=logger,
            every=every,
            label="target moved, obstacle placed",
            watch=obstacle,
        )
    second.snapshots[second.iterations] = sim.state.p.copy()
    snaps = second.snapshots
    stats: dict[str, Any] = {
        "d_max": T4_DMAX,
        "obstacle_centre_m": obstacle.pose[:3].tolist(),
        "obstacle_radius_m": obstacle.radius,
        "free_path_clearance_m": clearance(free.state.p, obstacle),
        "iterations_without_obstacle": first.iterations,
        "iterations_with_obstacle": second.iterations,
        "converged": second.converged,
        "clearance_m": {str(k): clearance(p, obstacle) for k, p in sorted(snaps.items())},
        "min_clearance_during_m": second.min_clearance,
        "min_clearance_at_rest_m": clearance(sim.state.p, obstacle),
        "largest_shift_from_free_adaptation_m": float(
            np.linalg.norm(sim.state.p - free.state.p, axis=1).max()
        ),
    }
    return stats, first.snapshots, second.snapshots, scene


def _t2_figures(folder: Path, n: int, stats: dict[str, Any], poses: list[Array]) -> None:
    task = bow_and_arrow(n)
    demo_refs, refs = task.demo.references, list(task.scene.references.values())
    panels = [
        Panel(
            f"d_max = {d_max:g} m: {stats[f'{d_max:g}']['iterations']} iterations",
            task.demo.poses[:, :3],
            p[:, :3],
            demo_refs,
            refs,
        )
        for d_max, p in zip(T2_DMAX, poses, strict=True)
    ]
    save_panels(
        panels,
        folder / FIGURES[0],
        "T2: bow and arrowhead, target moved 20 cm, raised 8 cm, turned 60°",
    )
    a, b = task.parts["arrowhead"]
    target = task.scene.references["target"]
    save_in_frame(
        in_frame(task.demo.reference("target"), task.demo.poses[a:b, :3]),
        in_frame(target, poses[0][a:b, :3]),
        folder / FIGURES[1],
        "T2 arrowhead in the target's frame (d_max 0.2 m),\n"
        f"max error {stats['0.2']['arrowhead_position_error_m'] * 1e3:.2g} mm",
    )


def _t3_figures(
    folder: Path, n: int, stats: dict[str, Any], poses: Array, snaps: dict[int, Array]
) -> None:
    task = ironing(n)
    demo_refs, refs = task.demo.references, list(task.scene.references.values())
    grip = task.demo.gripper
    assert grip is not None
    close = int(np.flatnonzero(np.diff(grip) > 0)[0]) + 1
    open_ = int(np.flatnonzero(np.diff(grip) < 0)[0]) + 1
    markers = [
        (poses[close, :3], "#000000", "gripper closes"),
        (poses[open_, :3], "#9467bd", "gripper opens"),
    ]
    save_panels(
        [
            Panel("demonstration", task.demo.poses[:, :3], None, demo_refs),
            Panel(
                f"adapted: {stats['iterations']} iterations",
                task.demo.poses[:, :3],
                poses[:, :3],
                demo_refs,
                refs,
                markers=markers,
            ),
        ],
        folder / FIGURES[2],
        "T3: ironing, iron and board moved and turned (d_max 0.35 m)",
    )
    steps = [*sorted(snaps.items()), (stats["iterations"], poses[:, :3])]
    save_panels(
        [
            Panel(
                f"iteration {k}{' (at rest)' if k == steps[-1][0] else ''}",
                task.demo.poses[:, :3],
                p,
                demo_refs,
                refs,
            )
            for k, p in steps
        ],
        folder / FIGURES[3],
        "T3: step-wise adaptation (linked particles move first)",
        columns=4,
    )
    a, b = task.parts["strokes"]
    board = task.scene.references["board"]
    save_in_frame(
        in_frame(task.demo.reference("board"), task.demo.poses[a:b, :3]),
        in_frame(board, poses[a:b, :3]),
        folder / FIGURES[4],
        f"T3 strokes in the board's frame,\nmax error "
        f"{stats['strokes_position_error_m'] * 1e3:.2g} mm",
    )


def _t4_figure(
    folder: Path,
    n: int,
    stats: dict[str, Any],
    free: dict[int, Array],
    snaps: dict[int, Array],
    scene: Scene,
) -> None:
    task = bow_and_arrow(n)
    demo = task.demo.poses[:, :3]
    refs = list(scene.references.values())
    panels = [
        Panel(
            f"no obstacle, iteration {k}{' (at rest)' if k == max(free) else ''}",
            demo,
            p,
            task.demo.references if k == 0 else (),
            refs,
        )
        for k, p in sorted(free.items())
    ]
    panels += [
        Panel(
            f"obstacle, iteration {k}{' (at rest)' if k == max(snaps) else ''}: clearance "
            f"{stats['clearance_m'][str(k)] * 100:.1f} cm",
            demo,
            p,
            (),
            refs,
            scene.obstacles,
        )
        for k, p in sorted(snaps.items())
    ]
    save_panels(
        panels,
        folder / FIGURES[5],
        "T4: the bow's relaxation without (top) and with (bottom) an obstacle in its way",
        columns=len(free),
    )


def run_experiment2(
    folder: Path, n: int = 300, record: bool = False, every: int = 10, method: Method = "simulate"
) -> dict[str, Any]:
    """Run T2, T3 and T4 with ``n`` samples (T3: 4n/3) and write figures and numbers.

    Returns the summary also written to ``folder/experiment2.json``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    root = folder if record else None
    t2, t2_poses = run_t2(n, method, root, every)
    t3, t3_poses, t3_snaps = run_t3(4 * n // 3, method, root, every)
    t4, t4_free, t4_snaps, t4_scene = run_t4(n, root, every)
    _t2_figures(folder, n, t2, t2_poses)
    _t3_figures(folder, 4 * n // 3, t3, t3_poses, t3_snaps)
    _t4_figure(folder, n, t4, t4_free, t4_snaps, t4_scene)
    summary = {
        "samples": n,
        "method": method,
        "T2": t2,
        "T3": t3,
        "T4": t4,
        "figures": list(FIGURES),
        "recordings": [f"rerun/{r}.rrd" for r in RECORDINGS] if record else [],
    }
    (folder / "experiment2.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


__all__ = ["FIGURES", "RECORDINGS", "run_experiment2", "run_t2", "run_t3", "run_t4"]
