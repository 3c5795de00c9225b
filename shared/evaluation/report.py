"""The output folder of an Experiment 1 run (Section IV): every case, the tables, the summary.

Files written to the folder (``M`` is a method name):

- ``params.json``: what was run (data, options, methods and their parameters, versions, time);
- ``pairs.csv``: one row per (output, input, method) case, metrics at full precision;
- ``M_msd.csv|.md|.png`` and ``M_r2.csv|.md|.png``: Tables I and II for method ``M`` (mean per
  output group × input group) as CSV, markdown and heatmap;
- ``summary.json``: per method, the figures the paper quotes (:func:`.tables.summarize`);
- ``report.md``: the summaries and all tables in one markdown page.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from .figures import save_heatmap
from .protocol import PairResult
from .tables import GroupTable, group_table, summarize, to_csv, to_markdown

PAIR_COLUMNS = tuple(f.name for f in fields(PairResult))


def _json_value(value: Any) -> Any:
    """NaN and infinity are not JSON: they become null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    return value


def write_json(path: Path, document: Any) -> None:
    """``document`` as indented UTF-8 JSON (NaN as null)."""
    text = json.dumps(_json_value(document), indent=2, ensure_ascii=False, default=str)
    path.write_text(text + "\n", encoding="utf-8")


def write_pairs(path: Path, results: Sequence[PairResult]) -> None:
    """Every case as a CSV row; floats with ``repr`` so that nothing is lost."""
    with path.open("w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(PAIR_COLUMNS)
        for r in results:
            row = [getattr(r, c) for c in PAIR_COLUMNS]
            writer.writerow(
                ["" if v is None else repr(v) if isinstance(v, float) else v for v in row]
            )


def _summary_lines(summary: dict[str, object]) -> list[str]:
    def show(key: str, unit: str = "", percent: bool = False) -> str:
        value = summary[key]
        if not isinstance(value, float | int):
            return f"- {key}: n/a"
        if percent:
            return f"- {key}: {100.0 * value:.0f} %"
        return f"- {key}: {value:.4g}{unit}"

    keys = [k for k in summary if k != "method"]
    return [show(k, percent=k.startswith("share")) for k in keys]


def write_report(
    folder: Path,
    results: Sequence[PairResult],
    method_names: Sequence[str],
    groups: Sequence[str],
    parameters: dict[str, Any],
) -> dict[str, dict[str, object]]:
    """Write the folder's files (module docstring) and return the summaries by method."""
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "params.json", parameters)
    write_pairs(folder / "pairs.csv", results)
    summaries: dict[str, dict[str, object]] = {}
    page = ["# Experiment 1 (IV-A): cross-validation", ""]
    for name in method_names:
        tables: list[GroupTable] = [
            group_table(results, name, "msd", groups),
            group_table(results, name, "r2", groups),
        ]
        for table in tables:
            stem = f"{name}_{table.metric}"
            (folder / f"{stem}.csv").write_text(to_csv(table), encoding="utf-8")
            (folder / f"{stem}.md").write_text(to_markdown(table), encoding="utf-8")
            save_heatmap(table, folder / f"{stem}.png")
        summaries[name] = summarize(results, *tables)
        page += [f"## {name}", "", *_summary_lines(summaries[name]), ""]
        for table in tables:
            page += [f"### {table.title} (rows: output, columns: input)", "", to_markdown(table)]
    write_json(folder / "summary.json", summaries)
    (folder / "report.md").write_text("\n".join(page), encoding="utf-8")
    return summaries
