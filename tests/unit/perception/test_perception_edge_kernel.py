"""The compiled edge fit against the NumPy reference and against the true corners."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest
from perception_fixtures import CAMERA, DICTIONARY, markers, overhead_camera, table_pose

from shared import jit
from shared.engine.pose import pose_compose, pose_inverse
from shared.perception import edge_kernel, edges
from shared.perception.camera import CameraModel
from shared.perception.frames import Array, rvec_tvec
from shared.perception.render import render
from shared.perception.solve import marker_object_points

SIZE = 0.05


def _scene(seed: int) -> tuple[np.ndarray, list[tuple[Array, Array]]]:
    """A rendered frame with three markers, and per marker (detected corners, true corners)."""
    rng = np.random.default_rng(seed)
    truths = {
        i: table_pose(0.45 + rng.uniform(-0.02, 0.02), 0.08 * (i - 1), rng.uniform(-np.pi, np.pi))
        for i in range(3)
    }
    camera_pose = overhead_camera(rng.uniform(0.45, 0.8), tilt_deg=rng.uniform(10.0, 35.0))
    image = render(CAMERA, camera_pose, markers(truths, SIZE), blur_px=0.7, noise=2.0, rng=rng)
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    corners, ids, _ = cv2.aruco.ArucoDetector(DICTIONARY, params).detectMarkers(gray)
    assert ids is not None and len(ids) == 3
    found = []
    for c, i in zip(corners, ids.reshape(-1), strict=True):
        pose_camera_marker = pose_compose(pose_inverse(camera_pose), truths[int(i)])
        rvec, tvec = rvec_tvec(pose_camera_marker)
        true, _ = cv2.projectPoints(
            marker_object_points(SIZE), rvec, tvec, CAMERA.matrix, CAMERA.distortion
        )
        found.append(
            (np.asarray(c, np.float64).reshape(4, 2), np.asarray(true, np.float64).reshape(4, 2))
        )
    return np.asarray(gray, np.uint8), found


def _rms(a: Array, b: Array) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def test_the_compiled_kernel_is_usable_here() -> None:
    assert edge_kernel.available()


@pytest.mark.parametrize("seed", range(4))
def test_compiled_fit_agrees_with_the_reference_and_removes_the_bias(seed: int) -> None:
    gray, found = _scene(seed)
    for detected, true in found:
        compiled = edges.refine_corners_compiled(gray, detected, CAMERA)
        reference = edges.refine_corners_numpy(gray, detected, CAMERA)
        # The two differ by remap's 1/32 px sample grid and fitLine's restarts only.
        assert np.max(np.abs(compiled - reference)) <= 0.03
        # Both move the corners out of cornerSubPix's inward bias (~0.2 px) onto the truth.
        assert _rms(compiled, true) <= 0.1 < _rms(detected, true)
        assert _rms(compiled, true) <= _rms(reference, true) + 0.02


def test_with_lens_distortion_the_compiled_fit_still_agrees() -> None:
    gray, found = _scene(9)
    distorted = CameraModel(CAMERA.matrix, np.array([-0.08, 0.02, 0.001, -0.001, 0.0]), 1280, 720)
    for detected, _ in found:
        compiled = edges.refine_corners_compiled(gray, detected, distorted)
        reference = edges.refine_corners_numpy(gray, detected, distorted)
        assert np.max(np.abs(compiled - reference)) <= 0.03
        assert not np.array_equal(compiled, detected)  # the corners were refined


def test_corners_the_fit_cannot_trust_are_kept() -> None:
    gray, found = _scene(2)
    detected, _ = found[0]
    # A marker under 8 px a side: nothing to fit.
    tiny = detected[0] + np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0]])
    np.testing.assert_array_equal(edges.refine_corners_compiled(gray, tiny, CAMERA), tiny)
    # Corners 3 px off the marker: the edges found are more than MAX_SHIFT_PX away from them.
    off = detected + 3.0
    for refine in (edges.refine_corners_compiled, edges.refine_corners_numpy):
        np.testing.assert_array_equal(refine(gray, off, CAMERA), off)
    # Blank image: no edge anywhere.
    blank = np.full_like(gray, 128)
    np.testing.assert_array_equal(edges.refine_corners_compiled(blank, detected, CAMERA), detected)


def test_refine_corners_takes_the_numpy_fit_when_the_kernel_is_unavailable(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    gray, found = _scene(1)
    detected, _ = found[0]
    monkeypatch.setattr(edge_kernel, "available", lambda: False)
    np.testing.assert_array_equal(
        edges.refine_corners(gray, detected, CAMERA),
        edges.refine_corners_numpy(gray, detected, CAMERA),
    )


def test_an_unusable_numba_is_a_warning_and_the_numpy_fit(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def broken() -> None:
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(edge_kernel, "_warm_up", broken)
    with caplog.at_level(logging.WARNING, logger="shared.perception.edge_kernel"):
        assert edge_kernel.available.__wrapped__() is False
    assert "no LLVM today" in caplog.text and "numpy" in caplog.text

    caplog.clear()
    monkeypatch.setattr(jit, "unusable_reason", lambda: "NUMBA_DISABLE_JIT is set")
    with caplog.at_level(logging.WARNING, logger="shared.perception.edge_kernel"):
        assert edge_kernel.available.__wrapped__() is False
    assert "NUMBA_DISABLE_JIT" in caplog.text


def test_read_only_or_strided_inputs_need_no_new_compilation() -> None:
    # A frame or corners handed over from elsewhere (a decoded buffer is read-only) must be
    # copied, not compile a second kernel for seconds in the frame loop; the corners are the same.
    gray, found = _scene(3)
    detected, _ = found[0]
    expected = edges.refine_corners_compiled(gray, detected, CAMERA)
    kernels = (edge_kernel.edge_points, edge_kernel.fit_corners)
    compiled = [len(getattr(k, "signatures", ())) for k in kernels]
    frozen_gray, frozen_corners = gray.copy(), detected.copy()
    frozen_gray.flags.writeable = frozen_corners.flags.writeable = False
    wide = np.zeros((gray.shape[0], 2 * gray.shape[1]), np.uint8)
    wide[:, ::2] = gray
    for image, corners in (
        (frozen_gray, detected),
        (wide[:, ::2], detected),
        (gray, frozen_corners),
    ):
        refined = edges.refine_corners_compiled(image, corners, CAMERA)
        np.testing.assert_array_equal(refined, expected)
    assert [len(getattr(k, "signatures", ())) for k in kernels] == compiled
