"""The latency benchmark's freshness at 100 Hz (bench/latency.py): latest wins, so an update is
answered by the first trajectory of its own or of any newer sequence number."""

from __future__ import annotations

import pytest

from bench.latency import _freshness


def test_an_update_superseded_before_its_answer_is_answered_by_the_newer_one() -> None:
    sent = {1: 0.000, 2: 0.010, 3: 0.020, 4: 0.030}
    arrived = {1: 0.005, 3: 0.032}  # 2 superseded by 3; 4 never answered
    fresh = dict(zip(sorted(sent, reverse=True)[1:], _freshness(sent, arrived), strict=True))
    assert fresh == pytest.approx({3: 0.012, 2: 0.022, 1: 0.005})


def test_an_older_answer_arriving_late_does_not_count_for_newer_updates() -> None:
    # The answer to 1 arrives after the answer to 2: update 2 is fresh at 2's answer, and 1
    # takes the earlier of the two.
    sent = {1: 0.0, 2: 0.01}
    arrived = {1: 0.05, 2: 0.02}
    assert _freshness(sent, arrived) == pytest.approx([0.01, 0.02])
