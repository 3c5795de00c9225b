"""ChArUco calibration (shared/perception/charuco.py, calibration.py) on rendered board images."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shared.perception.calibration import calibrate_charuco, find_corners
from shared.perception.camera import CameraModel
from shared.perception.charuco import MIN_CORNERS, CharucoSpec, find_charuco
from shared.perception.errors import PerceptionError
from shared.perception.frames import look_at
from shared.perception.render import charuco_plane, chessboard_plane, render

CAMERA = CameraModel.pinhole(640, 480, 520.0)
SPEC = CharucoSpec(7, 5, 0.03, 0.022)
FLAT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def _view(rng: np.random.Generator, partial: bool, k: int) -> np.ndarray:
    tilt = Rotation.from_euler("xyz", rng.uniform(-35, 35, 3), degrees=True).as_quat()
    board = charuco_plane(SPEC, np.concatenate(([0.0, 0.0, 0.0], tilt)))
    if partial:  # look past a corner of the board: part of it is outside the image
        aim = np.array([0.12 * (1 if k % 2 else -1), 0.08 * (1 if k % 4 < 2 else -1), 0.0])
        eye = aim + np.array([0.0, 0.0, rng.uniform(0.25, 0.3)])
    else:
        aim = np.zeros(3)
        eye = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.4, 0.5)])
    view = look_at(eye, aim, up=(0.0, 1.0, 0.0))
    return render(CAMERA, view, [board], blur_px=0.6, noise=2.0, rng=rng)


def test_a_whole_board_gives_every_inner_corner_at_its_board_position() -> None:
    image = render(CAMERA, look_at([0.02, 0.01, 0.45], [0, 0, 0], up=(0, 1, 0)), [
        charuco_plane(SPEC, FLAT)
    ])  # fmt: skip
    found = find_charuco(image, SPEC.board())
    assert found is not None
    board_points, pixels = found
    assert len(board_points) == SPEC.inner_corners == 24
    # Board points are the inner corners of the grid of squares, one square apart.
    grid = board_points[:, :2] / SPEC.square
    np.testing.assert_allclose(grid, np.rint(grid), atol=1e-5)  # float32 board points
    cells = {(int(c), int(r)) for c, r in np.rint(grid)}
    assert cells == {(c, r) for c in range(1, 7) for r in range(1, 5)}
    assert np.all(board_points[:, 2] == 0.0)
    assert np.all((pixels > 0) & (pixels < [640, 480]))


def test_calibration_from_partly_visible_boards_recovers_the_intrinsics() -> None:
    rng = np.random.default_rng(5)
    views = [(f"v{k}", _view(rng, partial=k >= 4, k=k)) for k in range(10)]
    # The partial views would not count with a chessboard: its finder needs the whole board.
    partial = views[4][1]
    found = find_charuco(partial, SPEC.board())
    assert found is not None and MIN_CORNERS <= len(found[0]) < SPEC.inner_corners
    result = calibrate_charuco(views, SPEC)
    assert result.used == tuple(name for name, _ in views) and result.rejected == ()
    assert result.rms_px < 0.3
    np.testing.assert_allclose(np.diag(result.camera.matrix)[:2], [520.0, 520.0], rtol=0.01)
    np.testing.assert_allclose(result.camera.matrix[:2, 2], [319.5, 239.5], atol=3.0)


def test_a_partly_visible_chessboard_is_not_found() -> None:
    # The same situation with a plain chessboard, for contrast with the test above.
    view = look_at([0.12, 0.08, 0.28], [0.12, 0.08, 0.0], up=(0.0, 1.0, 0.0))
    image = render(CAMERA, view, [chessboard_plane(8, 6, 0.03, FLAT)])
    assert find_corners(image, (7, 5)) is None


def test_a_legacy_board_needs_the_legacy_flag() -> None:
    # OpenCV 4.6 moved the markers of boards with an even number of rows.
    old = CharucoSpec(6, 6, 0.03, 0.022, legacy=True)
    image = render(CAMERA, look_at([0.02, 0.01, 0.45], [0, 0, 0], up=(0, 1, 0)), [
        charuco_plane(old, FLAT)
    ])  # fmt: skip
    found = find_charuco(image, old.board())
    assert found is not None and len(found[0]) == old.inner_corners
    assert find_charuco(image, CharucoSpec(6, 6, 0.03, 0.022).board()) is None


def test_too_few_board_views_say_what_to_check() -> None:
    blank = np.full((480, 640, 3), 128, np.uint8)
    with pytest.raises(PerceptionError, match=r"found in 0 of 2 images.*--legacy-pattern"):
        calibrate_charuco([("a.png", blank), ("b.png", blank)], SPEC)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((1, 5, 0.03, 0.02), "at least 2x2 squares"),
        ((7, 5, 0.03, 0.03), "smaller than the square edge"),
        ((7, 5, 0.03, 0.02, "DICT_9X9"), "unknown ArUco dictionary"),
        ((20, 20, 0.03, 0.02, "DICT_4X4_50"), "has 50 markers"),
    ],
)
def test_impossible_boards_are_refused(args: tuple[object, ...], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        CharucoSpec(*args)  # type: ignore[arg-type]
