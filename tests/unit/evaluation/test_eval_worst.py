"""The worst pairs of a run and the pairs worse than no adaptation (shared/evaluation/worst.py)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.image as mpimg

from shared.evaluation.methods import build_method
from shared.evaluation.protocol import Item, PairResult, run_protocol
from shared.evaluation.synthetic import generate_series
from shared.evaluation.worst import draw_worst, worse_than_identity, worst_pairs


def _result(method: str, output: str, input_: str, msd: float, r2: float) -> PairResult:
    return PairResult(method, output, input_, "g", "g", msd, r2, 0.0, None, None)


def test_the_worst_pairs_are_the_lowest_r2_failed_first_without_self_pairs() -> None:
    results = [
        _result("m", "a", "a", 0.0, -1.0),  # a self-pair never counts
        _result("m", "a", "b", 0.01, 0.95),
        _result("m", "b", "a", 0.02, 0.80),
        _result("m", "b", "c", math.nan, math.nan),
        _result("other", "c", "a", 0.5, 0.1),
    ]
    worst = worst_pairs(results, "m", 2)
    assert [(r.output, r.input) for r in worst] == [("b", "c"), ("b", "a")]


def test_worse_than_identity_by_more_than_the_margin_on_either_metric() -> None:
    results = [
        _result("identity", "a", "b", 0.10, 0.90),
        _result("identity", "b", "a", 0.10, 0.90),
        _result("identity", "c", "a", 0.10, 0.90),
        _result("m", "a", "b", 0.105, 0.89),  # within 10 % on both
        _result("m", "b", "a", 0.12, 0.95),  # MSD 20 % worse
        _result("m", "c", "a", 0.05, 0.80),  # R² 0.10 below 0.90 (> 0.09)
    ]
    worse = worse_than_identity(results, "m")
    assert sorted((r.output, r.input) for r, _ in worse) == [("b", "a"), ("c", "a")]


def test_a_worst_pair_is_drawn_into_a_picture(tmp_path: Path) -> None:
    items = [Item(d, "S1") for d in generate_series("S1", 2, seed=3)]
    methods = [build_method("rigid")]
    results = run_protocol(items, methods)
    written = draw_worst(tmp_path, items, methods, results, 1)
    assert written == [tmp_path / "worst_rigid_1.png"]
    image = mpimg.imread(written[0])
    assert image.shape[0] > 300 and image.shape[1] > 600
    # Three trajectories in three colours: not a blank figure.
    assert len({tuple(px) for px in image[::7, ::7, :3].reshape(-1, 3).round(1)}) > 5
