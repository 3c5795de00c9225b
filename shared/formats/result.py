"""The adapted result: a ``pbd.demonstration/1`` document plus its ``stats`` (docs/formats.md).

Because it is a demonstration document, a result can be adapted again as it is.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from shared.engine.model import AdaptationResult, AdaptationStats

from .demonstration import demonstration_to_json, parse_demonstration
from .json_io import dumps_document, load_json, parse_json, write_text
from .values import Node

STATS_KEYS = ("iterations", "converged", "energy", "residual", "seconds", "min_clearance")


def _finite_or_none(value: float) -> float | None:
    # A diverged simulation can end with an infinite energy; JSON has no number for it.
    return float(value) if math.isfinite(value) else None


def stats_to_json(stats: AdaptationStats) -> dict[str, Any]:
    """``stats`` as a JSON object; ``energy``/``residual`` are null when not finite and
    ``min_clearance`` is null when no obstacle was near."""
    return {
        "iterations": int(stats.iterations),
        "converged": bool(stats.converged),
        "energy": _finite_or_none(stats.energy),
        "residual": _finite_or_none(stats.residual),
        "seconds": float(stats.seconds),
        "min_clearance": None if stats.min_clearance is None else float(stats.min_clearance),
    }


def _number_or_nan(node: Node) -> float:
    return math.nan if node.value is None else node.number()


def _number_or_none(node: Node) -> float | None:
    return None if node.value is None else node.number()


def parse_stats(node: Node) -> AdaptationStats:
    """Stats from their JSON object (null energy or residual reads as NaN)."""
    node.only_keys(STATS_KEYS)
    seconds_node = node.field("seconds")
    seconds = seconds_node.number()
    if seconds < 0.0:
        raise seconds_node.fail(f"must be >= 0 s, got {seconds!r}")
    return AdaptationStats(
        iterations=node.field("iterations").integer(),
        converged=node.field("converged").boolean(),
        energy=_number_or_nan(node.field("energy")),
        residual=_number_or_nan(node.field("residual")),
        seconds=seconds,
        min_clearance=_number_or_none(node.field("min_clearance")),
    )


def parse_result(doc: Any, source: str) -> AdaptationResult:
    """Build an :class:`AdaptationResult` from a parsed result document."""
    demo = parse_demonstration(doc, source)
    return AdaptationResult(demo, parse_stats(Node(doc, source).field("stats")))


def result_to_json(result: AdaptationResult) -> dict[str, Any]:
    """The document of ``result``: its demonstration, with ``stats`` after ``name``."""
    demo = demonstration_to_json(result.demonstration)
    doc = {"format": demo.pop("format"), "name": demo.pop("name")}
    doc["stats"] = stats_to_json(result.stats)
    doc.update(demo)
    return doc


def dumps_result(result: AdaptationResult) -> str:
    """``result`` as JSON text."""
    return dumps_document(result_to_json(result))


def loads_result(text: str, source: str = "<string>") -> AdaptationResult:
    """Parse a result from JSON ``text``."""
    return parse_result(parse_json(text, source), source)


def read_result(path: str | Path) -> AdaptationResult:
    """Read a result document at ``path``."""
    return parse_result(load_json(path), str(path))


def write_result(result: AdaptationResult, path: str | Path) -> None:
    """Write ``result`` to ``path``."""
    write_text(path, dumps_result(result))
