"""The perception service fed a 60 fps video: does it keep up?

A 1280×720 video of the perception bench's scene (5 markers of 5 cm, ~0.6 m away, noise and blur
as a camera's) is written once at 60 fps; the real perception process reads it with
``--source video:PATH --rate-hz 60``, as it would read a camera, and publishes ``ReferencePoses``
for every frame it processes. A subscriber counts them for a few seconds after the first: keeping
up means ~60 a second with every marker seen in each. The service's own summary line gives its
median processing time per frame (decode excluded).
"""

from __future__ import annotations

import re
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
import zenoh

from bench.stack import services
from shared.contract.codec import decode
from shared.contract.messages import ReferencePoses
from shared.contract.session import load_config, wait_for_token
from shared.contract.topics import Topics
from shared.perception.bench import bench_scene
from shared.perception.camera import CameraModel, write_calibration
from shared.perception.frames import look_at
from shared.perception.synthetic import SyntheticCamera

TOPICS = Topics()
RATE_HZ = 60.0
_SUMMARY = re.compile(r"median ([0-9.]+) ms per frame")


def _write_inputs(tmp: Path, frames: int) -> tuple[Path, Path, Path, str]:
    """The video, the calibration, the marker map and the extrinsics (as text) of the scene."""
    camera = CameraModel.pinhole(1280, 720, 900.0)
    planes, references = bench_scene()
    pose_base_camera = look_at([0.0, 0.0, 0.55], [0.4, 0.0, 0.0], up=(1.0, 0.0, 0.0))
    with SyntheticCamera(camera, pose_base_camera, planes, 8, noise=2.0, blur_px=0.7) as source:
        images = [frame.image for frame in source]  # 8 noisy frames, repeated
    video = tmp / "markers.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter.fourcc(*"MJPG"), RATE_HZ, camera.size)
    if not writer.isOpened():
        raise RuntimeError(f"OpenCV cannot write an MJPG video here ({video})")
    for k in range(frames):
        writer.write(images[k % len(images)])
    writer.release()
    calibration = tmp / "camera.yml"
    write_calibration(calibration, camera)
    markers = tmp / "markers.yml"
    entries = [
        {"marker": s.marker_id, "reference": s.reference_id, "size": s.size, "radius": s.radius}
        for s in references.markers.values()
    ]
    markers.write_text(yaml.safe_dump({"dictionary": "DICT_4X4_50", "markers": entries}))
    return video, calibration, markers, " ".join(f"{v:.9g}" for v in pose_base_camera)


class _Counter:
    """Arrival times [s] of ``ReferencePoses`` messages and how many references each saw."""

    def __init__(self) -> None:
        self.arrivals: list[tuple[float, int]] = []
        self.lock = threading.Lock()

    def __call__(self, sample: zenoh.Sample) -> None:
        now = time.perf_counter()
        msg = decode(sample.payload.to_bytes(), ReferencePoses)
        with self.lock:
            self.arrivals.append((now, sum(o.seen for o in msg.observations)))

    def since(self, start: float) -> list[tuple[float, int]]:
        with self.lock:
            return [a for a in self.arrivals if a[0] >= start]


def run(seconds: float = 5.0) -> dict[str, Any]:
    """Count the poses published over ``seconds`` [s] of a 60 fps video (after 2 s of warm-up)."""
    warm_s = 2.0
    with tempfile.TemporaryDirectory() as tmp_name, services(Path(tmp_name)) as cell:
        # Frames for the warm-up, the count and the service's start, with room to spare.
        video, calibration, markers, extrinsics = _write_inputs(
            cell.tmp, int(RATE_HZ * (warm_s + seconds + 20.0))
        )
        cell.start("hub", "--listen", cell.endpoint)
        cell.start(
            "perception", "--connect", cell.endpoint, "--source", f"video:{video}",
            "--rate-hz", f"{RATE_HZ:g}", "--camera", str(calibration), "--markers", str(markers),
            "--extrinsics", extrinsics, "--log-level", "info",
        )  # fmt: skip
        counter = _Counter()
        with zenoh.open(load_config("client", connect=(cell.endpoint,))) as session:
            sub = session.declare_subscriber(TOPICS.reference_poses(), counter)
            wait_for_token(session, TOPICS.alive("perception"), 30.0)
            deadline = time.monotonic() + 30.0
            while not counter.since(0.0) and time.monotonic() < deadline:
                time.sleep(0.01)
            start = time.perf_counter() + warm_s
            time.sleep(warm_s + seconds)
            counted = [a for a in counter.since(start) if a[0] < start + seconds]
            sub.undeclare()  # type: ignore[no-untyped-call]
        cell.stop()
        summary = _SUMMARY.findall(cell.log("perception"))
    rate = len(counted) / seconds
    gaps = np.diff([a[0] for a in counted]) * 1e3
    return {
        "name": "perception service, 60 fps video",
        "source_fps": RATE_HZ,
        "seconds": seconds,
        "poses_per_s": round(rate, 1),
        "all_5_seen": round(float(np.mean([a[1] == 5 for a in counted])) if counted else 0.0, 3),
        "gap_p99_ms": round(float(np.percentile(gaps, 99)), 1) if gaps.size else None,
        "median_ms_per_frame": float(summary[-1]) if summary else None,
    }


if __name__ == "__main__":
    print(run())
