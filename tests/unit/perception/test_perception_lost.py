"""The lost timer: a reference unseen for longer than ``lost_after_s`` is lost, never before."""

from __future__ import annotations

import pytest

from shared.perception.lost import LostTimer


def test_a_reference_is_lost_only_after_the_lost_time_and_found_by_one_frame() -> None:
    timer = LostTimer(["cup", "tray"], lost_after_s=1.0)
    assert timer.lost(100.0) == {}  # before the first frame nothing is known, nothing lost
    timer.observe(["cup", "tray"], 100.0)
    timer.observe(["tray"], 100.5)
    assert timer.lost(101.0) == {}  # exactly the lost time: not yet
    assert timer.lost(101.01) == {"cup": 100.0}
    timer.observe(["tray"], 101.6)
    assert timer.lost(101.6) == {"cup": 100.0}  # the tray stays found
    timer.observe(["cup"], 101.7)
    assert timer.lost(101.7) == {} and timer.last_seen("cup") == 101.7


def test_a_reference_never_seen_is_lost_the_lost_time_after_the_first_frame() -> None:
    timer = LostTimer(["cup", "tray"], lost_after_s=0.5)
    timer.observe(["cup"], 10.0)
    assert timer.lost(10.4) == {}
    timer.observe(["cup"], 10.6)
    assert timer.lost(10.6) == {"tray": None}  # never seen: no time to give
    timer.observe(["mug"], 10.7)  # not in the map: ignored, nothing raised
    assert "mug" not in timer.lost(20.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_a_lost_time_that_is_not_a_positive_time_is_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="lost_after_s: must be a finite time > 0 s"):
        LostTimer(["cup"], bad)
