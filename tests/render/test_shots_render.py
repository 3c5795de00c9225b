"""``make shots`` on a known run: the headless viewer renders every view of the run's files, the
3-D view is not blank and shows the scene it was given (two cup positions, two pictures), and no
view reports an error. Needs the software Vulkan driver (``make shots-deps``); skipped, saying
so, where the viewer cannot start.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from known_run import record_known_run

from services.launcher.replay import rerun_executable, rrd_files
from services.launcher.shots import ShotsError, main, take_shots, vulkan_driver
from shared.recording.blueprint import VIEW_NAMES


@pytest.fixture(scope="module")
def viewer() -> Path:
    try:
        vulkan_driver()
    except ShotsError as exc:
        pytest.skip(f"the headless viewer cannot start here: {exc}")
    return rerun_executable()


def picture(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert image is not None, f"{path} is not a PNG"
    return image.astype(np.float64)


def test_shots_of_two_scenes_are_not_blank_and_differ(
    viewer: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    near = record_known_run(tmp_path / "near", (0.55, -0.08, 0.045))
    far = record_known_run(tmp_path / "far", (0.40, -0.28, 0.045))
    assert main(["--recordings", str(tmp_path / "near"), "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    for name in VIEW_NAMES:
        assert f"{tmp_path / 'a' / name}.png" in out
    shots = take_shots(rrd_files(far), tmp_path / "b", viewer, ["scene", "camera"])
    assert [s.errors for s in shots] == [(), ()]
    for name in ("scene", "camera", "energy"):
        image = picture(tmp_path / "a" / f"{name}.png")
        assert image.shape[0] > 200 and image.shape[1] > 200
        # Not blank: many distinct colours, not one background.
        colours = np.unique(image.reshape(-1, 3), axis=0)
        assert len(colours) > 50, f"{name}.png has {len(colours)} colours"
    for name in ("scene", "camera"):
        a, b = picture(tmp_path / "a" / f"{name}.png"), picture(tmp_path / "b" / f"{name}.png")
        assert a.shape == b.shape
        changed = np.mean(np.any(np.abs(a - b) > 30, axis=2))
        assert changed > 0.002, f"{name}: the two scenes look the same ({changed:.4%} changed)"
    assert near.is_dir()


def test_a_run_without_files_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "20261213T222300.123Z").mkdir()
    assert main(["--recordings", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has no .rrd files" in err
