"""The bench's verdicts on its rows: a target met, missed, or not measured in the run."""

from __future__ import annotations

from typing import Any

import pytest

from bench.targets import evaluate


def _service(rate: float, seen: float) -> list[dict[str, Any]]:
    return [{"source_fps": 60.0, "poses_per_s": rate, "all_5_seen": seen}]


@pytest.mark.parametrize(
    ("rate", "seen", "met"),
    [(59.8, 1.0, "yes"), (57.0, 0.99, "yes"), (56.9, 1.0, "no"), (60.0, 0.98, "no")],
)
def test_the_service_keeps_up_with_95_percent_of_the_frames_all_markers_seen(
    rate: float, seen: float, met: str
) -> None:
    (verdict,) = evaluate("perception_service", _service(rate, seen))
    assert verdict["met"] == met
    assert f"{rate:.3g} poses/s of 60 fps" in verdict["figure"]


def test_a_row_without_the_measurement_is_not_measured_rather_than_failed() -> None:
    (verdict,) = evaluate("perception_service", [{"source_fps": 60.0}])
    assert verdict["met"] == "—" and "not in this run" in verdict["figure"]


def test_the_pipeline_ratio_is_met_at_two_times_detect_markers() -> None:
    rows = [{"ratio_to_detect_markers": 1.5, "median_ms": 4.8, "detect_markers_ms": 3.2}]
    verdicts = {v["target"]: v["met"] for v in evaluate("perception", rows)}
    assert verdicts["whole per-frame pipeline ≤ 2 × detectMarkers alone"] == "yes"
    rows[0]["ratio_to_detect_markers"] = 2.01
    verdicts = {v["target"]: v["met"] for v in evaluate("perception", rows)}
    assert verdicts["whole per-frame pipeline ≤ 2 × detectMarkers alone"] == "no"


def _moves(max_frames: float, answered: int = 12) -> dict[str, Any]:
    return {"rate_hz": 15.0, "moves": 12, "answered": answered, "max_frames": max_frames,
            "max_ms": max_frames / 15.0 * 1e3, "p50_ms": 90.0}  # fmt: skip


@pytest.mark.parametrize(
    ("rows", "met"),
    [
        ([_moves(1.6), _moves(1.9)], "yes"),
        ([_moves(1.6), _moves(2.05)], "no"),  # the slowest move at any rate decides
        ([_moves(1.2, answered=11)], "no"),  # a move never answered is a miss, not a pass
    ],
)
def test_a_move_is_answered_within_two_frames_at_every_rate(
    rows: list[dict[str, Any]], met: str
) -> None:
    (verdict,) = evaluate("move_latency", rows)
    assert verdict["met"] == met
    assert "frames at 15 Hz" in verdict["figure"]
