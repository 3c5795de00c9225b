"""The warm-up before an engine declares itself ready compiles every kernel version a simulation
uses: checked in a fresh interpreter, since this one may have compiled them already."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

_AFTER_WARM_UP = """
import numpy as np
from shared.engine import EngineParams, ParticleSimulation, Reference, Scene, fast
from shared.engine.examples import moved_target_scene, pick_and_place
from shared.engine.simulation import prepare_kernels

assert prepare_kernels(EngineParams())
kernels = (fast._rk4_step, fast._forces_at)
before = [len(k.signatures) for k in kernels]
demo = pick_and_place(40)
scene = moved_target_scene(demo)
box = Reference("box", np.concatenate((demo.poses[8, :3], [0.0, 0.0, 0.0, 1.0])), 0.04)
scene = Scene.of(list(scene.references.values()), scene.robot_start, [box])
for law in ("linear", "paper"):
    for collision_law in ("shifted", "paper"):
        sim = ParticleSimulation(demo, EngineParams(law=law, collision_law=collision_law))
        sim.set_scene(scene)
        sim.run(max_steps=3)
        sim.set_rest_state(sim.state.p, sim.state.q)
        sim.step()
print(before == [len(k.signatures) for k in kernels], before)
"""


def test_the_warm_up_compiles_every_kernel_version_a_simulation_uses() -> None:
    # A version compiled after the warm-up would be a compilation of seconds inside the engine's
    # first load, which make up's setup gives 10 s.
    root = Path(__file__).resolve().parents[3]
    done = subprocess.run(
        [sys.executable, "-c", _AFTER_WARM_UP],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[0] == "True", done.stdout
