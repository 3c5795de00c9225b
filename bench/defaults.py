"""The measurements behind the engine's default parameters (docs/algorithm.md, "Defaults").

Every row adapts the example task (n = 300) to the 15 cm / 90° target move, varying one parameter
from the defaults, and reports how many steps the stop criterion needed and how far the result is
from the reference equilibrium (a run with a 1e-9 tolerance): the largest position error [mm] and
orientation error [deg] over all samples, and at the target samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.engine import EngineParams, ParticleSimulation, Reference, Scene
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.pose import quat_angle

N = 300
BUDGET = 20_000


def _run(params: EngineParams, scene: Scene, demo: Any) -> ParticleSimulation:
    sim = ParticleSimulation(demo, params)
    sim.set_scene(scene)
    sim.run(max_steps=BUDGET)
    return sim


def _row(label: str, sim: ParticleSimulation, ref: np.ndarray, at: np.ndarray) -> dict[str, Any]:
    out = sim.poses()
    pos = np.linalg.norm(out[:, :3] - ref[:, :3], axis=1) * 1e3
    ang = np.degrees(quat_angle(out[:, 3:], ref[:, 3:]))
    return {
        "variant": label,
        "converged": sim.converged,
        "steps": sim.steps_since_change,
        "max_err_mm": float(pos.max()),
        "max_err_deg": float(ang.max()),
        "target_err_mm": float(pos[at].max()),
    }


def run() -> list[dict[str, Any]]:
    """Rows: one per parameter variant."""
    demo = pick_and_place(N)
    scene = moved_target_scene(demo)
    reference = _run(EngineParams(tol=1e-9, eps=1e-20), scene, demo).poses()
    target = demo.reference("target").pose[:3]
    at = np.flatnonzero(np.linalg.norm(demo.poses[:, :3] - target, axis=1) < 0.025)
    base = EngineParams()
    base_sim = _run(base, scene, demo)
    variants: list[tuple[str, EngineParams]] = [
        ("defaults (auto damping, auto dt)", base),
        ("damping ×0.25", base.with_(damping=0.25 * base_sim.damping)),
        ("damping ×4", base.with_(damping=4 * base_sim.damping)),
        ("damping ×16", base.with_(damping=16 * base_sim.damping)),
        ("dt ×0.5", base.with_(dt=0.5 * base_sim.dt)),
        ("dt ×1.6", base.with_(dt=1.6 * base_sim.dt)),
        ("k_ref 10", base.with_(k_ref=10.0, k_ref_rot=10.0)),
        ("stop on E < eps only", base.with_(tol=1e9)),
        ("tol 1e-4", base.with_(tol=1e-4)),
        (
            "paper law (gains 400)",
            base.with_(law="paper", k_shape=400.0, k_shape_rot=400.0, k_ref=400.0, k_ref_rot=400.0),
        ),
    ]
    rows = [_row("defaults (auto damping, auto dt)", base_sim, reference, at)]
    for label, params in variants[1:]:
        rows.append(_row(label, _run(params, scene, demo), reference, at))
    return rows


def obstacle_rows() -> list[dict[str, Any]]:
    """Clearance and steps for obstacle gains, an obstacle (R = 4 cm) across the approach."""
    demo = pick_and_place(N)
    centre = demo.poses[N // 5, :3] + np.array([0.01, 0.0, 0.0])
    obstacle = Reference("obstacle", np.concatenate((centre, [0.0, 0.0, 0.0, 1.0])), 0.04)
    scene = Scene.of(demo.references, demo.poses[0], [obstacle])
    rows = []
    for law in ("paper", "shifted"):
        for k in (0.002, 0.02, 0.2):
            params = EngineParams(k_collision=k, collision_law=law)
            sim = _run(params, scene, demo)
            st = sim.stats()
            rows.append(
                {
                    "collision_law": law,
                    "k_collision": k,
                    "converged": st.converged,
                    "steps": st.iterations,
                    "clearance_mm": None if st.min_clearance is None else st.min_clearance * 1e3,
                    "max_shift_mm": float(
                        np.max(np.linalg.norm(sim.poses()[:, :3] - demo.poses[:, :3], axis=1)) * 1e3
                    ),
                }
            )
    return rows
