"""Cost of the robot's and perception's Rerun recording (docs/recording.md).

``python -m bench.recording_services`` prints, for the robot, the time to log one joint state
(seven joint transforms and a growing tool path, as :class:`services.robot.recording.
RobotRecording` does at ≤ 30 Hz) and, for perception, the time :class:`services.perception.
recording.PerceptionRecording` adds to a frame (frames paced at 15 Hz, images at ≤ 5 Hz and,
for comparison, every frame) beside the pipeline's own time, and the file size per frame.
"""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from services.perception.__main__ import prepare
from services.perception.config import PerceptionConfig
from services.perception.recording import IMAGE_RATE_HZ, PerceptionRecording
from shared.recording import RobotLogger, new_run_id, open_recording

FRAME_PERIOD_S = 1.0 / 15.0  # [s] perception's default rate


def robot(root: Path, states: int = 300) -> dict[str, Any]:
    """Time per logged joint state [ms] (the tool moves 2 mm per state) and file per state."""
    run_id = new_run_id()
    rec = open_recording("robot", run_id, root)
    logger = RobotLogger(rec)
    logger.log_model()
    start = time.perf_counter()
    for i in range(states):
        tcp = np.array([0.45 + 0.002 * i, 0.0, 0.35])
        logger.log_joint_state(np.full(7, 0.001 * i), time.time(), tcp)
    per_state = (time.perf_counter() - start) / states
    rec.close()
    size = (root / run_id / "robot.rrd").stat().st_size
    return {"what": "robot", "ms_per_state": per_state * 1e3, "kib_per_state": size / states / 1024}


def perception(root: Path, frames: int = 60) -> list[dict[str, Any]]:
    """Recording time per frame [ms] beside the pipeline's, images at ≤ 5 Hz and every frame."""
    inputs = prepare(PerceptionConfig())
    inputs.source.open()
    try:
        shots = [inputs.source.read() for _ in range(frames)]
    finally:
        inputs.source.close()
    start = time.perf_counter()
    outcomes = [inputs.core.handle_frame(f, time.time()) for f in shots if f is not None]
    pipeline_ms = (time.perf_counter() - start) / len(outcomes) * 1e3
    rows = []
    for rate in (IMAGE_RATE_HZ, 1e9):
        run_id = new_run_id()
        time.sleep(0.002)  # the next run id differs (ids are to the millisecond)
        rec = open_recording("perception", run_id, root)
        recording = PerceptionRecording(rec, inputs.core.pipeline.config, image_rate_hz=rate)
        recording.start()
        spent = 0.0
        for shot, outcome in zip(shots, outcomes, strict=True):
            assert shot is not None and outcome.result is not None
            t0 = time.perf_counter()
            recording.frame(shot.image, outcome.result, time.time())
            spent += time.perf_counter() - t0
            time.sleep(FRAME_PERIOD_S)  # the images are rate-limited in wall-clock time
        recording.close()
        size = (root / run_id / "perception.rrd").stat().st_size
        rows.append(
            {
                "what": f"perception, images ≤ {rate:g} Hz" if rate < 1e6 else "perception, all",
                "ms_per_frame": spent / len(outcomes) * 1e3,
                "pipeline_ms_per_frame": pipeline_ms,
                "images": recording.images,
                "kib_per_frame": size / len(outcomes) / 1024,
            }
        )
    return rows


def main() -> None:
    """Print the rows."""
    logging.basicConfig(level=logging.WARNING)
    with tempfile.TemporaryDirectory() as tmp:
        for row in [robot(Path(tmp)), *perception(Path(tmp))]:
            print(
                ", ".join(
                    f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()
                )
            )


if __name__ == "__main__":
    main()
