"""Tables I and II of the paper (Section IV-B): mean MSD and mean R² per pair of groups.

Rows are the *output* group, columns the *input* group, as printed in the paper. A cell is the
arithmetic mean over every evaluated pair of that (output, input) group pair, self-pairs included
on the diagonal (the paper's 100 × 100 cross-validation includes its 100 self-mappings).

The summary also counts what the paper's text quotes. Its "84 % show a value of above 0.9" is 21
of the 25 cells of Table II, diagonal included (16 of the 20 off-diagonal cells, 80 %, are above
0.9); the summary gives both, plus the share over individual pairs.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .protocol import PairResult

Array = NDArray[np.float64]
Metric = Literal["msd", "r2"]

#: The R² level whose share the paper quotes.
R2_LEVEL = 0.9

_TITLES = {"msd": "MSD [m]", "r2": "R²"}


@dataclass(frozen=True)
class GroupTable:
    """Mean of one metric per (output group, input group) for one method.

    Attributes:
        method: the method's name.
        metric: ``"msd"`` [m] or ``"r2"``.
        groups: group labels; row k is output group k, column k input group k.
        values: (g, g) means over the successful pairs (NaN where there are none).
        counts: (g, g) number of successful pairs behind each mean.
    """

    method: str
    metric: Metric
    groups: tuple[str, ...]
    values: Array
    counts: NDArray[np.int64]

    @property
    def title(self) -> str:
        """E.g. ``"particles: R²"``."""
        return f"{self.method}: {_TITLES[self.metric]}"


def ordered_groups(results: Sequence[PairResult]) -> tuple[str, ...]:
    """Group labels in order of first appearance (outputs, then inputs)."""
    seen: dict[str, None] = {}
    for r in results:
        seen.setdefault(r.output_group)
    for r in results:
        seen.setdefault(r.input_group)
    return tuple(seen)


def group_table(
    results: Sequence[PairResult],
    method: str,
    metric: Metric,
    groups: Sequence[str] | None = None,
) -> GroupTable:
    """The table of ``metric`` for ``method`` (failed cases left out, see ``counts``)."""
    labels = tuple(groups) if groups is not None else ordered_groups(results)
    index = {g: k for k, g in enumerate(labels)}
    sums = np.zeros((len(labels), len(labels)))
    counts = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for r in results:
        value = getattr(r, metric)
        if r.method != method or not math.isfinite(value):
            continue
        cell = index[r.output_group], index[r.input_group]
        sums[cell] += value
        counts[cell] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return GroupTable(method, metric, labels, values, counts)


def _format(value: float, metric: Metric) -> str:
    if not math.isfinite(value):
        return "-"
    return f"{value:.3g}" if metric == "msd" else f"{value:.3f}"


def to_markdown(table: GroupTable) -> str:
    """The table as GitHub markdown: ``output \\ input`` in the corner, as the paper's layout."""
    head = "| output \\ input | " + " | ".join(table.groups) + " |"
    rule = "|---|" + "---:|" * len(table.groups)
    rows = [
        f"| {g} | " + " | ".join(_format(v, table.metric) for v in table.values[k]) + " |"
        for k, g in enumerate(table.groups)
    ]
    return "\n".join([head, rule, *rows]) + "\n"


def to_csv(table: GroupTable) -> str:
    """The table as CSV, full precision; first column the output group, header the input groups."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([f"{table.metric}: output \\ input", *table.groups])
    for k, g in enumerate(table.groups):
        writer.writerow([g, *(repr(float(v)) if math.isfinite(v) else "" for v in table.values[k])])
    return out.getvalue()


def _off_diagonal(values: Array) -> Array:
    mask = ~np.eye(values.shape[0], dtype=bool)
    cells: Array = values[mask]
    return cells[np.isfinite(cells)]


def _share(values: Array, level: float) -> float | None:
    finite = values[np.isfinite(values)]
    return float(np.mean(finite > level)) if finite.size else None


def _stat(values: Array, how: str) -> float | None:
    finite = values[np.isfinite(values)]
    if not finite.size:
        return None
    reducers: dict[str, Callable[[Array], np.floating[Any]]] = {
        "min": np.min,
        "max": np.max,
        "mean": np.mean,
        "median": np.median,
    }
    return float(reducers[how](finite))


def summarize(results: Sequence[PairResult], msd: GroupTable, r2: GroupTable) -> dict[str, object]:
    """The figures the paper quotes (IV-B), for ``msd``/``r2`` tables of one method.

    Cell statistics use the tables; pair statistics use the individual cases. ``None`` where a
    statistic has no data (e.g. off-diagonal figures with a single group).
    """
    mine = [r for r in results if r.method == r2.method]
    ok = [r for r in mine if not r.error]
    self_pairs = [r for r in ok if r.is_self]
    cross_group = np.array([r.r2 for r in ok if r.output_group != r.input_group])
    others = np.array([r.r2 for r in ok if not r.is_self])
    seconds = np.array([r.seconds for r in mine])
    return {
        "method": r2.method,
        "pairs": len(mine),
        "failed": len(mine) - len(ok),
        "not_converged": sum(1 for r in mine if r.converged is False),
        "self_pairs": len(self_pairs),
        "self_msd_max": _stat(np.array([r.msd for r in self_pairs]), "max"),
        "self_r2_min": _stat(np.array([r.r2 for r in self_pairs]), "min"),
        "diagonal_r2_mean": _stat(np.diag(r2.values), "mean"),
        "off_diagonal_r2_min": _stat(_off_diagonal(r2.values), "min"),
        "off_diagonal_r2_max": _stat(_off_diagonal(r2.values), "max"),
        "off_diagonal_r2_mean": _stat(_off_diagonal(r2.values), "mean"),
        "share_cells_r2_above_0.9": _share(r2.values.ravel(), R2_LEVEL),
        "share_off_diagonal_cells_r2_above_0.9": _share(_off_diagonal(r2.values), R2_LEVEL),
        "share_cross_group_pairs_r2_above_0.9": _share(cross_group, R2_LEVEL),
        "share_non_self_pairs_r2_above_0.9": _share(others, R2_LEVEL),
        "msd_mean": _stat(np.array([r.msd for r in ok]), "mean"),
        "msd_cell_min": _stat(msd.values.ravel(), "min"),
        "msd_cell_max": _stat(msd.values.ravel(), "max"),
        "seconds_mean": _stat(seconds, "mean"),
        "seconds_median": _stat(seconds, "median"),
        "seconds_total": float(seconds.sum()),
    }
