"""Experiment 2 (IV-A, Figs. 4–6): the generated tasks, their adaptation, the CLI's figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shared.cli.main import main
from shared.engine.adapt import adapt
from shared.engine.params import EngineParams
from shared.engine.simulation import ParticleSimulation
from shared.evaluation.experiment2 import FIGURES, RECORDINGS, T2_DMAX, run_t4
from shared.evaluation.tasks_demos import Task, bow_and_arrow, ironing
from shared.evaluation.tasks_run import frame_errors, in_frame

MM = 1e-3


def _part_error(task: Task, poses: np.ndarray, part: str) -> float:
    ref = task.scene.references[task.anchors[part]]
    return frame_errors(task.demo, poses, ref, task.parts[part])[0]


def test_t2_demonstration_is_a_bow_then_an_arrowhead_at_the_target() -> None:
    task = bow_and_arrow(300)
    # The engine's zero-distance filter must keep every sample: the part ranges index samples.
    assert ParticleSimulation(task.demo).demonstration.n == task.demo.n == 300
    a, b = task.parts["arrowhead"]
    assert 0 < a < b == task.demo.n
    local = in_frame(task.demo.reference("target"), task.demo.poses[a:b, :3])
    # A V near the target's surface: 6 cm long, 6 cm wide, 1 cm above its bounding sphere.
    assert np.ptp(local[:, 0]) == pytest.approx(0.06, abs=1e-3)
    assert np.ptp(local[:, 1]) == pytest.approx(0.06, abs=1e-3)
    assert np.allclose(local[:, 2], 0.04)
    assert local[np.argmax(local[:, 0]), 1] == pytest.approx(0.0, abs=2e-3)  # the tip
    # The bow rises well above the straight line from the start to the arrowhead.
    assert task.demo.poses[:a, 2].max() > task.demo.poses[0, 2] + 0.1


def test_t3_demonstration_picks_irons_and_puts_back() -> None:
    task = ironing(400)
    demo = task.demo
    assert ParticleSimulation(demo).demonstration.n == demo.n == 400
    assert demo.gripper is not None
    changes = np.flatnonzero(np.diff(demo.gripper))
    assert len(changes) == 2  # closes once, opens once
    assert demo.gripper[changes[0] + 1] == 1.0 and demo.gripper[changes[1] + 1] == 0.0
    iron, board = demo.reference("iron"), demo.reference("board")
    for part in ("grasp", "release"):
        a, b = task.parts[part]
        assert np.linalg.norm(demo.poses[a:b, :3] - iron.pose[:3], axis=1).max() < 0.07
    a, b = task.parts["strokes"]
    strokes = in_frame(board, demo.poses[a:b, :3])
    assert np.allclose(strokes[:, 2], 0.07, atol=2e-4)  # flat on the board (+0.1 mm drift)
    assert np.abs(strokes[:, :2]).max() <= board.radius
    # Back and forth: the stroke direction along the board's x axis reverses several times.
    turns = np.count_nonzero(np.diff(np.sign(np.diff(strokes[:, 0]))) != 0)
    assert turns >= 5
    # d_max = 4·r = 0.35 m as in the paper, and the strokes out of the iron's reach.
    assert 4 * max(r.radius for r in demo.references) == pytest.approx(0.35)
    assert np.linalg.norm(demo.poses[a:b, :3] - iron.pose[:3], axis=1).min() > 0.35


@pytest.mark.parametrize("d_max", T2_DMAX)
def test_t2_arrowhead_follows_the_moved_and_turned_target(d_max: float) -> None:
    task = bow_and_arrow(300)
    result = adapt(task.demo, task.scene, EngineParams(d_max=d_max), method="solve")
    assert result.stats.converged
    poses = result.demonstration.poses
    a, b = task.parts["arrowhead"]
    # The arrow really moved (a no-op would pass the frame test only if the target had not).
    assert np.linalg.norm(poses[a:b, :3] - task.demo.poses[a:b, :3], axis=1).min() > 0.15
    assert _part_error(task, poses, "arrowhead") < 1 * MM


def test_t3_strokes_and_gripper_move_with_the_board_and_the_iron() -> None:
    task = ironing(400)
    result = adapt(task.demo, task.scene, EngineParams(), method="solve")
    assert result.stats.converged
    adapted = result.demonstration
    for part in ("strokes", "grasp", "release"):
        assert _part_error(task, adapted.poses, part) < 1 * MM, part
    a, b = task.parts["strokes"]
    assert np.linalg.norm(adapted.poses[a:b, :3] - task.demo.poses[a:b, :3], axis=1).min() > 0.1
    # The gripper values stay on their samples, which now sit at the moved iron.
    assert adapted.gripper is not None and task.demo.gripper is not None
    assert np.array_equal(adapted.gripper, task.demo.gripper)


def test_t4_keeps_every_sample_outside_the_obstacle() -> None:
    stats, free, snaps, scene = run_t4(120)
    obstacle = scene.obstacles[0]
    assert stats["free_path_clearance_m"] < 0  # without it, the bow runs through the obstacle
    assert stats["converged"]
    assert stats["min_clearance_during_m"] > 0  # every sample, every iteration
    for positions in snaps.values():
        gaps = np.linalg.norm(positions - obstacle.pose[:3], axis=1) - obstacle.radius
        assert gaps.min() > 0
    assert max(snaps) == stats["iterations_with_obstacle"] > max(free) > 0


def test_cli_writes_the_figures_and_recordings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "e2"
    args = ["eval", "experiment2", "-o", str(out), "--samples", "90", "--engine-method", "solve"]
    assert main([*args, "--record", "--every", "50"]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("T2 d_max 0.2 m:")
    names = {p.name for p in out.iterdir()}
    assert set(FIGURES) | {"experiment2.json", "rerun"} == names
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in RECORDINGS:
        assert (out / "rerun" / f"{name}.rrd").stat().st_size > 1000
    summary = json.loads((out / "experiment2.json").read_text())
    assert summary["T3"]["gripper_unchanged"] is True
    assert summary["T2"]["0.2"]["arrowhead_position_error_m"] < 1 * MM


def test_cli_rejects_too_few_samples(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "experiment2", "--samples", "10"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pbd: error: --samples")
