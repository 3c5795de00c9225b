"""Read .rrd files back for the recording tests, with rerun's own reader (no viewer needed)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from rerun.chunk import RrdReader

Columns = dict[str, list[object]]


@dataclass(frozen=True)
class Rows:
    """The temporal rows of one component of one entity, sorted by ``iteration`` if present."""

    iterations: list[int | None]
    values: list[object]

    def array(self, k: int) -> NDArray[np.float64]:
        """Row ``k`` (negative from the end) as a float array."""
        return np.array(self.values[k], dtype=np.float64)


def _chunks(path: Path, wanted: tuple[str, ...] = ()) -> list[tuple[str, bool, Columns]]:
    """(entity path, static, the ``wanted`` columns it has) of every chunk of the recording."""
    with warnings.catch_warnings():
        # Files written without a footer are read by a whole-file scan; rerun warns about it.
        warnings.simplefilter("ignore")
        found = []
        for chunk in RrdReader(path).stream():
            batch = chunk.to_record_batch()
            names = set(batch.schema.names)
            # Only the wanted columns: source_time (ns timestamps) does not convert to Python.
            columns = {w: list(batch.column(w).to_pylist()) for w in wanted if w in names}
            found.append((chunk.entity_path, chunk.is_static, columns))
        return found


def entity_paths(path: Path) -> set[str]:
    """Every entity path in the recording, without the leading '/'."""
    return {entity.lstrip("/") for entity, _, _ in _chunks(path)}


def has_blueprint(path: Path) -> bool:
    """Whether the file carries a blueprint store."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bool(RrdReader(path).blueprints())


def recording_ids(path: Path) -> set[str]:
    """The recording ids of the file's recording stores."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {s.recording_id for s in RrdReader(path).recordings()}


def rows(path: Path, entity: str, component: str, static: bool = False) -> Rows:
    """Rows of ``component`` (e.g. ``"LineStrips3D:strips"``) logged at ``entity``."""
    found: list[tuple[int | None, object]] = []
    for ent, is_static, columns in _chunks(path, (component, "iteration")):
        if ent.lstrip("/") != entity or is_static != static or component not in columns:
            continue
        values = columns[component]
        its = [
            i if isinstance(i, int) else None
            for i in columns.get("iteration", [None] * len(values))
        ]
        found.extend(zip(its, values, strict=True))
    found.sort(key=lambda r: -1 if r[0] is None else r[0])
    return Rows([i for i, _ in found], [v for _, v in found])


def strip_points(value: object) -> NDArray[np.float64]:
    """The points (n, 3) of the first strip of a ``LineStrips3D:strips`` row."""
    assert isinstance(value, list) and value, f"not a list of strips: {value!r}"
    return np.array(value[0], dtype=np.float64)
