"""The benchmark runs and sees what it measures (no timing is asserted)."""

from __future__ import annotations

from shared.perception.bench import accuracy, run


def test_bench_sees_all_five_markers() -> None:
    result = run(frames=1, repeats=2)
    assert result["markers_found"] == 5
    assert result["frames_timed"] == 2
    assert result["fps"] > 0.0


def test_accuracy_sweep_reports_every_distance() -> None:
    result = accuracy(distances=(0.6,), trials=2)
    row = result["rows"]["0.6 m"]
    assert row["found"] == 2
    assert row["t_max_mm"] <= 3.0 and row["r_max_deg"] <= 1.0
