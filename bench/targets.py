"""The project's speed targets, each checked against the rows of the bench section that measures it.

``make bench`` prints, after each section, its targets beside the measured figure and whether each
is met, and at the end all of them in one table (also ``recordings/bench/targets.json``). A target
whose section did not run, or whose measurement the bench does not make, says so ("—").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from bench.engine import growth_exponent
from services.engine.config import EngineConfig

Rows = list[dict[str, Any]]


@dataclass(frozen=True)
class Target:
    """One target: the section whose rows measure it, its wording, and the check of the rows,
    which gives the figure as text and whether it is met (None: not measured here)."""

    section: str
    text: str
    check: Callable[[Rows], tuple[str, bool | None]]


def _row(rows: Rows, **match: Any) -> dict[str, Any]:
    """The first row whose fields equal ``match``."""
    for row in rows:
        if all(row.get(k) == v for k, v in match.items()):
            return row
    raise LookupError(f"no row with {match}")


def _at_most(value: float, limit: float, unit: str, digits: str = ".3g") -> tuple[str, bool]:
    return f"{value:{digits}} {unit}".strip(), value <= limit


def _step(rows: Rows) -> tuple[str, bool]:
    return _at_most(_row(rows, n=1_000)["rk4_step_us_numba"], 100.0, "µs")


def _ratio(n: int, limit: float) -> Callable[[Rows], tuple[str, bool]]:
    def check(rows: Rows) -> tuple[str, bool]:
        row = _row(rows, n=n)
        figure, met = _at_most(row["ratio_to_band_solve"], limit, "×")
        return f"{figure} ({row['solve_ms']:.3g} ms against {row['band_solve_ms']:.3g} ms)", met

    return check


def _linear(rows: Rows) -> tuple[str, bool]:
    big = [r for r in rows if r["n"] >= 1_000]
    k = growth_exponent([r["n"] for r in big], [r["solve_ms"] for r in big])
    k_band = growth_exponent([r["n"] for r in big], [r["band_solve_ms"] for r in big])
    ns = f"n = {big[0]['n']:,} → {big[-1]['n']:,}"
    return f"k = {k:.2f} over {ns} (the band solve's own k = {k_band:.2f})", k <= 1.1


def _solve_ms(n: int, limit: float) -> Callable[[Rows], tuple[str, bool]]:
    return lambda rows: _at_most(_row(rows, n=n)["solve_ms"], limit, "ms")


def _first_call(rows: Rows) -> tuple[str, bool]:
    ratios = sorted(r["first_solve_ms"] / r["best_later_solve_ms"] for r in rows)
    ratio = ratios[len(ratios) // 2]
    first = sorted(r["first_solve_ms"] for r in rows)[len(rows) // 2]
    later = min(r["best_later_solve_ms"] for r in rows)
    load = max(r["load_kernels_s"] for r in rows)
    return (
        f"first {first:.3g} ms, later {later:.3g} ms (median ratio {ratio:.2f}× over "
        f"{len(rows)} processes); kernels loaded in ≤ {load:.2g} s",
        ratio <= 1.5,
    )


def _latency(key: str, limit: float) -> Callable[[Rows], tuple[str, bool]]:
    return lambda rows: _at_most(rows[0][key], limit, "ms")


def _sustained(rows: Rows) -> tuple[str, bool]:
    row = rows[0]
    limit = 1e3 / EngineConfig().max_rate_hz + 5.0  # one publication period + 5 ms
    figure, met = _at_most(row["fresh_p99_ms_100hz"], limit, "ms")
    return (
        f"freshness p99 {figure} (p50 {row['fresh_p50_ms_100hz']:.3g} ms; "
        f"{row['answers_per_s_100hz']:.3g} answers/s to {row['updates_100hz']} updates)",
        met and bool(row["last_answered_100hz"]),
    )


def _pipeline(rows: Rows) -> tuple[str, bool]:
    row = rows[0]
    figure, met = _at_most(row["ratio_to_detect_markers"], 2.0, "×")
    return f"{figure} ({row['median_ms']:.3g} ms against {row['detect_markers_ms']:.3g} ms)", met


def _keeps_up(rows: Rows) -> tuple[str, bool]:
    """The service's published poses per second from a 60 fps video: ≥ 95 % of the frames, with
    every marker seen in ≥ 99 % of them."""
    row = rows[0]
    rate, seen = row["poses_per_s"], row["all_5_seen"]
    figure = f"{rate:.3g} poses/s of {row['source_fps']:g} fps, all 5 markers in {100 * seen:.3g} %"
    return figure, rate >= 0.95 * row["source_fps"] and seen >= 0.99


def _frames(rows: Rows) -> tuple[str, bool]:
    """From the first frame that shows a move, at every camera rate measured: the slowest of
    the moves within 2 frame periods."""
    parts = [
        f"{r['max_frames']:.2f} frames at {r['rate_hz']:g} Hz (max {r['max_ms']:.0f} ms, "
        f"p50 {r['p50_ms']:.0f} ms; {r['answered']} of {r['moves']} moves)"
        for r in rows
    ]
    met = bool(rows) and all(r["answered"] == r["moves"] and r["max_frames"] <= 2.0 for r in rows)
    return "; ".join(parts), met


def _long(rows: Rows) -> tuple[str, bool]:
    return _at_most(_row(rows, n=60_000, scene="3 references")["solve_ms"] / 1e3, 0.5, "s")


def _crowded(rows: Rows) -> tuple[str, bool]:
    busy = [r for r in rows if r["scene"] != "3 references"]
    worst = max(busy, key=lambda r: r["ratio_to_3_references"])
    figure, met = _at_most(worst["ratio_to_3_references"], 2.0, "×")
    k = {r["scene"]: r["growth_exponent"] for r in rows}
    ks = ", ".join(f"{kind}: k = {v:.2f}" for kind, v in k.items())
    return f"{figure} at worst (n = {worst['n']:,}); {ks}", met


def _dmp(rows: Rows) -> tuple[str, bool]:
    worst = max(r["ratio"] for r in rows)
    return _at_most(worst, 0.1, "", ".2g")


TARGETS: tuple[Target, ...] = (
    Target("engine", "one RK4 step at n = 1,000 ≤ 100 µs", _step),
    Target(
        "solve",
        "whole solve at n = 1,000 ≤ 1.5 × one solveh_banded (3n, 3 rhs)",
        _ratio(1_000, 1.5),
    ),
    Target("solve", "whole solve at n = 100 ≤ 3 × one solveh_banded", _ratio(100, 3.0)),
    Target("solve", "solve time linear in n up to 100,000 (fitted exponent ≤ 1.1)", _linear),
    Target("solve", "equilibrium at n = 1,000 in ≤ 10 ms", _solve_ms(1_000, 10.0)),
    Target("solve", "n = 10,000 in ≤ 100 ms", _solve_ms(10_000, 100.0)),
    Target(
        "solve_first_call",
        "first solve of a fresh process ≤ 1.5 × a later one (disk cache)",
        _first_call,
    ),
    Target(
        "latency",
        "scene update → converged trajectory, n = 1,000, 30 Hz: p50 ≤ 3 ms",
        _latency("p50_ms", 3.0),
    ),
    Target("latency", "… p99 ≤ 5 ms", _latency("p99_ms", 5.0)),
    Target(
        "latency",
        "… sustained at 100 Hz with latest-wins: the newest scene answered within one "
        "publication period (1/30 s) + 5 ms, p99",
        _sustained,
    ),
    Target("perception", "whole per-frame pipeline ≤ 2 × detectMarkers alone", _pipeline),
    Target("perception_service", "the service keeps up with a 60 fps source", _keeps_up),
    Target("move_latency", "moved object → converged trajectory ≤ 2 frames", _frames),
    Target("scale", "60,000 samples (10 min at 100 Hz) well under a second (≤ 0.5 s)", _long),
    Target("scale", "20 references + 20 obstacles ≤ 2 × the 3-reference cost", _crowded),
    Target("versus_dmp", "our adaptation time / Cartesian DMP's ≤ 0.1", _dmp),
)


def evaluate(section: str, rows: Rows) -> Rows:
    """The rows of ``section``'s targets: target, figure, met ("yes", "no" or "—")."""
    out = []
    for target in TARGETS:
        if target.section != section:
            continue
        try:
            figure, met = target.check(rows)
        except (LookupError, KeyError, ZeroDivisionError, ValueError) as exc:
            figure, met = f"— (not in this run: {exc})", None
        verdict = "—" if met is None else ("yes" if met else "no")
        out.append({"target": target.text, "figure": figure, "met": verdict})
    return out
