"""The benchmark entry point `make bench` calls."""

from __future__ import annotations

from shared.robot import bench


def test_run_reports_a_failure_free_1000_sample_trajectory() -> None:
    result = bench.run()
    assert result["samples"] == 1000.0
    assert result["failures"] == 0.0
    assert result["max_position_error_mm"] <= 0.1
    assert 0.0 < result["seconds"] < 30.0
    assert result["iterations_per_sample"] < 4.0
    assert result["cold_success_with_restarts"] == 1.0
    # The obstacle on the elbow: colliding samples without avoidance, none left with it.
    assert result["avoid_colliding_without"] > 0.0
    assert result["avoid_collisions_left"] == 0.0
    assert result["avoid_min_clearance_mm"] >= 10.0
    assert result["avoid_max_position_error_mm"] <= 0.1
