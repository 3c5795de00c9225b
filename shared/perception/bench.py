"""Benchmark: detection + pose (the whole pipeline step) on 1280x720 frames with 5 markers.

``run()`` renders a few frames once (not timed), then times :meth:`PerceptionPipeline.process` on
them repeatedly and returns frames per second with the median time per frame. ``make bench``
calls it; ``python -m shared.perception.bench`` prints it and the accuracy sweep ``accuracy()``
(the figures of docs/perception.md).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import cv2
import numpy as np

from shared.engine.pose import quat_angle

from .camera import CameraModel
from .detect import DetectorConfig, aruco_dictionary
from .frames import Array, look_at
from .markermap import MarkerSpec, ReferenceMap
from .pipeline import PerceptionPipeline, PipelineConfig
from .render import Plane, marker_plane, render
from .sources import Frame
from .synthetic import SyntheticCamera

T = TypeVar("T")


def bench_scene(markers: int = 5, size: float = 0.05) -> tuple[list[Plane], ReferenceMap]:
    """``markers`` markers of edge ``size`` [m] in a row on the table, and their map."""
    dictionary = aruco_dictionary("DICT_4X4_50")
    planes, specs = [], {}
    for i in range(markers):
        pose = np.array([0.4, -0.2 + 0.4 * i / max(markers - 1, 1), 0.0, 0.0, 0.0, 0.0, 1.0])
        planes.append(marker_plane(dictionary, i, size, pose))
        specs[i] = MarkerSpec(i, f"object{i}", size, 0.04)
    return planes, ReferenceMap(specs)


def _interleaved_medians_s(
    calls: Sequence[Callable[[T], object]], items: Sequence[T], repeats: int
) -> list[float]:
    """Median wall time [s] of each of ``calls`` over ``repeats`` passes over ``items``, the
    calls taking turns on each item, so that a busy moment of the machine costs them alike."""
    times: list[list[float]] = [[] for _ in calls]
    for k in range(repeats * len(items)):
        item = items[k % len(items)]
        for call, spent in zip(calls, times, strict=True):
            start = time.perf_counter()
            call(item)
            spent.append(time.perf_counter() - start)
    return [float(np.median(t)) for t in times]


def _detect_markers(frames: list[Frame]) -> Callable[[Frame], object]:
    """OpenCV's ``detectMarkers`` alone (default parameters, the pipeline's dictionary) on a
    frame's greyscale: the yardstick of the pipeline's cost."""
    detector = cv2.aruco.ArucoDetector(
        aruco_dictionary(DetectorConfig().dictionary), cv2.aruco.DetectorParameters()
    )
    grays = {
        id(f): f.image if f.image.ndim == 2 else cv2.cvtColor(f.image, cv2.COLOR_BGR2GRAY)
        for f in frames
    }
    return lambda frame: detector.detectMarkers(grays[id(frame)])


def run(frames: int = 4, repeats: int = 25) -> dict[str, Any]:
    """Time the pipeline against ``detectMarkers`` alone and the pipeline without the edge fit,
    interleaved frame by frame; returns ``{"name", "fps", "median_ms", "markers_found", …}``."""
    camera = CameraModel.pinhole(1280, 720, 900.0)
    planes, references = bench_scene()
    pose_base_camera = look_at([0.0, 0.0, 0.55], [0.4, 0.0, 0.0], up=(1.0, 0.0, 0.0))
    source = SyntheticCamera(camera, pose_base_camera, planes, frames, noise=2.0, blur_px=0.7)
    with source:
        rendered: list[Frame] = list(source)
    pipeline = PerceptionPipeline(PipelineConfig(camera, references, pose_base_camera))
    seen = sum(r.seen for r in pipeline.process(rendered[0]).references)
    no_fit = DetectorConfig(edge_fit=False)
    plain = PerceptionPipeline(PipelineConfig(camera, references, pose_base_camera, no_fit))
    median, detect_alone, median_plain = _interleaved_medians_s(
        (pipeline.process, _detect_markers(rendered), plain.process), rendered, repeats
    )
    return {
        "name": "perception",
        "frame": "1280x720, 5 markers of 5 cm at ~0.6 m",
        "frames_timed": repeats * len(rendered),
        "markers_found": int(seen),
        "median_ms": round(1000.0 * median, 2),
        "fps": round(1.0 / median, 1),
        "median_ms_without_edge_fit": round(1000.0 * median_plain, 2),
        "detect_markers_ms": round(1000.0 * detect_alone, 2),
        "ratio_to_detect_markers": round(median / detect_alone, 2),
    }


def _view(rng: np.random.Generator, distance: float) -> tuple[Array, Array]:
    """A random marker pose on the table and a camera ``distance`` [m] away, 15–35° off vertical."""
    yaw = rng.uniform(-np.pi, np.pi)
    truth = np.array([0.45, 0.0, 0.0, 0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    tilt = np.radians(rng.uniform(15.0, 35.0))
    eye = truth[:3] + distance * np.array([-np.sin(tilt), 0.0, np.cos(tilt)])
    return truth, look_at(eye, truth[:3], up=(1.0, 0.0, 0.0))


def accuracy(
    distances: tuple[float, ...] = (0.3, 0.6, 1.0, 1.5), trials: int = 20, edge_fit: bool = True
) -> dict[str, Any]:
    """Errors of a 5 cm marker's pose at several distances (noise σ 3, blur σ 0.8 px).

    Returns per distance the median and maximum translation error [mm] and rotation error [°].
    """
    camera = CameraModel.pinhole(1280, 720, 900.0)
    dictionary = aruco_dictionary("DICT_4X4_50")
    references = ReferenceMap({0: MarkerSpec(0, "m", 0.05, 0.04)})
    rows = {}
    for distance in distances:
        rng = np.random.default_rng(int(distance * 1000))
        t_err, r_err = [], []
        for _ in range(trials):
            truth, pose_base_camera = _view(rng, distance)
            image = render(camera, pose_base_camera, [marker_plane(dictionary, 0, 0.05, truth)],
                           blur_px=0.8, noise=3.0, rng=rng)  # fmt: skip
            config = PipelineConfig(camera, references, pose_base_camera,
                                    detector=DetectorConfig(edge_fit=edge_fit))  # fmt: skip
            (estimate,) = PerceptionPipeline(config).process(Frame(image, 0.0, 0, "a")).references
            if estimate.pose is None:
                continue
            t_err.append(1000.0 * float(np.linalg.norm(estimate.pose[:3] - truth[:3])))
            r_err.append(float(np.degrees(quat_angle(estimate.pose[3:], truth[3:]))))
        rows[f"{distance:g} m"] = {
            "found": len(t_err),
            "t_median_mm": round(float(np.median(t_err)), 2),
            "t_max_mm": round(float(np.max(t_err)), 2),
            "r_median_deg": round(float(np.median(r_err)), 2),
            "r_max_deg": round(float(np.max(r_err)), 2),
        }
    return {"name": "perception-accuracy", "edge_fit": edge_fit, "trials": trials, "rows": rows}


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
    print(json.dumps(accuracy(), indent=2))
    print(json.dumps(accuracy(edge_fit=False), indent=2))
