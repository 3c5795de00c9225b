"""Tables I and II (IV-B) from hand-made cases: shape, labels, means, the quoted figures."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import pytest

from shared.evaluation.figures import save_heatmap
from shared.evaluation.protocol import PairResult
from shared.evaluation.tables import group_table, summarize, to_csv, to_markdown


def case(
    out: str, inp: str, og: str, ig: str, msd: float, r2: float, method: str = "m"
) -> PairResult:
    return PairResult(method, out, inp, og, ig, msd, r2, 0.5, None, None)


def cases() -> list[PairResult]:
    """Groups A (a1, a2) and B (b1); every ordered pair once, R² chosen per cell."""
    names = {"a1": "A", "a2": "A", "b1": "B"}
    r2 = {("A", "A"): 1.0, ("A", "B"): 0.8, ("B", "A"): 0.95, ("B", "B"): 1.0}
    out = []
    for o, og in names.items():
        for i, ig in names.items():
            value = 1.0 if o == i else r2[og, ig] - (0.02 if (o, i) == ("a1", "a2") else 0.0)
            out.append(case(o, i, og, ig, 0.0 if o == i else 0.01, value))
    out.append(case("a1", "b1", "A", "B", 0.5, 0.1, method="other"))  # another method's case
    return out


def test_table_shape_labels_and_means() -> None:
    r2 = group_table(cases(), "m", "r2")
    assert r2.groups == ("A", "B")
    assert r2.values.shape == (2, 2)
    # Cell (A, A): a1→a1 1.0, a1→a2 0.98, a2→a1 1.0, a2→a2 1.0.
    assert r2.values[0, 0] == pytest.approx(3.98 / 4)
    assert r2.values[0, 1] == pytest.approx(0.8)  # the other method's 0.1 is not mixed in
    assert r2.values[1, 0] == pytest.approx(0.95)
    np.testing.assert_array_equal(r2.counts, [[4, 2], [2, 1]])
    msd = group_table(cases(), "m", "msd", groups=("B", "A", "C"))
    assert msd.groups == ("B", "A", "C")
    assert msd.values[0, 0] == 0.0
    assert msd.values[1, 0] == pytest.approx(0.01)
    assert math.isnan(msd.values[2, 2])  # no pairs in C


def test_failed_cases_are_left_out_of_the_means() -> None:
    data = [*cases(), case("b1", "a1", "B", "A", math.nan, math.nan)]
    assert group_table(data, "m", "r2").values[1, 0] == pytest.approx(0.95)


def test_markdown_and_csv_have_the_paper_layout() -> None:
    table = group_table(cases(), "m", "r2")
    lines = to_markdown(table).splitlines()
    assert lines[0] == "| output \\ input | A | B |"
    assert lines[2] == "| A | 0.995 | 0.800 |"
    assert lines[3] == "| B | 0.950 | 1.000 |"
    rows = list(csv.reader(io.StringIO(to_csv(table))))
    assert rows[0] == ["r2: output \\ input", "A", "B"]
    assert [r[0] for r in rows[1:]] == ["A", "B"]
    assert float(rows[1][1]) == pytest.approx(3.98 / 4)


def test_summary_figures() -> None:
    data = cases()
    s = summarize(data, group_table(data, "m", "msd"), group_table(data, "m", "r2"))
    assert s["pairs"] == 9 and s["failed"] == 0 and s["self_pairs"] == 3
    assert s["self_msd_max"] == 0.0 and s["self_r2_min"] == 1.0
    assert s["diagonal_r2_mean"] == pytest.approx((0.995 + 1.0) / 2)
    assert s["off_diagonal_r2_min"] == pytest.approx(0.8)
    assert s["off_diagonal_r2_max"] == pytest.approx(0.95)
    assert s["share_cells_r2_above_0.9"] == pytest.approx(3 / 4)
    assert s["share_off_diagonal_cells_r2_above_0.9"] == pytest.approx(1 / 2)
    # Pairs across groups: a1→b1 0.8, a2→b1 0.8, b1→a1 0.95, b1→a2 0.95.
    assert s["share_cross_group_pairs_r2_above_0.9"] == pytest.approx(1 / 2)
    # Non-self pairs: those four plus a1→a2 0.98 and a2→a1 1.0.
    assert s["share_non_self_pairs_r2_above_0.9"] == pytest.approx(4 / 6)
    assert s["msd_mean"] == pytest.approx(6 * 0.01 / 9)
    assert s["seconds_total"] == pytest.approx(9 * 0.5)


def test_a_single_group_has_no_off_diagonal_figures() -> None:
    data = [case("a1", "a1", "A", "A", 0.0, 1.0)]
    s = summarize(data, group_table(data, "m", "msd"), group_table(data, "m", "r2"))
    assert s["off_diagonal_r2_min"] is None
    assert s["share_off_diagonal_cells_r2_above_0.9"] is None


def test_heatmap_is_a_png(tmp_path: Path) -> None:
    path = tmp_path / "r2.png"
    save_heatmap(group_table(cases(), "m", "r2"), path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
