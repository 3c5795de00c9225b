"""The installed ``pbd`` console script on the bundled pick-and-place example."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from shared.examples.make_examples import MOVED_CUP, write_examples
from shared.formats import loads_result, read_demonstration, read_scene

# The console script sits beside the interpreter running the tests (.venv/bin).
PBD = Path(sys.executable).parent / "pbd"


def _pbd(
    *args: str, cwd: Path, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(PBD), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env=env,
    )


def test_pbd_adapt_on_the_bundled_example(tmp_path: Path) -> None:
    write_examples(tmp_path)
    done = _pbd("adapt", "pick_place.json", "--scene", "pick_place_moved.json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    result = loads_result(done.stdout)
    demo = read_demonstration(tmp_path / "pick_place.json")
    scene = read_scene(tmp_path / "pick_place_moved.json")
    adapted = result.demonstration
    assert result.stats.converged
    assert adapted.n == demo.n
    assert np.array_equal(adapted.times, demo.times)
    assert demo.gripper is not None
    assert adapted.gripper is not None
    assert np.array_equal(adapted.gripper, demo.gripper)
    assert [dict(e) for e in adapted.extras] == [dict(e) for e in demo.extras]
    assert scene.robot_start is not None
    assert np.allclose(adapted.poses[0], scene.robot_start, atol=1e-3)
    # The grasp (the first closed-gripper sample) follows the cup to its new place.
    grasp = int(np.flatnonzero(adapted.gripper > 0.0)[0])
    assert np.linalg.norm(adapted.poses[grasp, :2] - np.array(MOVED_CUP[:2])) < 0.01


def test_pbd_error_is_one_line_and_status_2(tmp_path: Path) -> None:
    write_examples(tmp_path)
    (tmp_path / "broken.json").write_text('{"format": "pbd.scene/1", "references": [}')
    done = _pbd("adapt", "pick_place.json", "--scene", "broken.json", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr == (
        "pbd: error: broken.json: line 1 column 42: invalid JSON: Expecting value\n"
    )


def test_recording_commands_print_no_rerun_warnings(tmp_path: Path) -> None:
    # The recorder leaves the file footer out on purpose; rerun's warning about it must not
    # reach the user (RUST_LOG_DEFAULT), and an explicit RUST_LOG still wins.
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG"}
    args = ("eval", "experiment2", "--record", "--samples", "60", "--engine-method", "solve")
    quiet = _pbd(*args, "-o", "quiet", cwd=tmp_path, env=env)
    assert quiet.returncode == 0, quiet.stderr
    assert (tmp_path / "quiet" / "rerun" / "t3.rrd").is_file()
    assert quiet.stderr == ""
    loud = _pbd(*args, "-o", "loud", cwd=tmp_path, env={**env, "RUST_LOG": "warn"})
    assert loud.returncode == 0, loud.stderr
    assert "write_footer" in loud.stderr


def test_pbd_adapt_timing_reports_the_solve(tmp_path: Path) -> None:
    write_examples(tmp_path)
    done = _pbd(
        "adapt", "pick_place.json", "--scene", "pick_place_moved.json", "--timing", cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    seconds = loads_result(done.stdout).stats.seconds
    line = done.stderr.strip()
    pattern = r"pbd: adapted \d+ samples by solve in [0-9.]+ ms \(\d+ Newton iterations\)"
    assert re.fullmatch(pattern, line), line
    assert f"{seconds * 1e3:.2f} ms" in line
