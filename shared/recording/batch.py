"""Per-iteration data collected in memory and sent as columns, several iterations at a time.

Why: one ``log`` call costs ~0.1–0.2 ms of Python and Arrow conversion whatever its size, and
colours alone ~0.1 ms more; three of them per iteration were ~0.5 ms, 10–15 % of an RK4 step at
n = 1,000. ``send_columns`` with ten rows costs about as much as one ``log``, so every iteration
still gets its own row on the ``iteration`` timeline at a sixth of the cost. The price is latency:
a live viewer sees the rows when the batch is sent (``size`` iterations late).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from .paths import ITERATION, SOURCE_TIME
from .recorder import Recorder

#: One row: float32 for geometry (what rerun stores), float64 for scalars (what rerun stores).
Value = NDArray[np.float32 | np.float64]


class ColumnBatch:
    """Rows of one entity (one value per iteration), sent with ``send_columns`` when full.

    Args:
        recorder: where to send.
        entity_path: the entity the rows belong to.
        to_columns: turns the collected values into component columns (one row per value).
        size: rows per batch (1 sends every row at once).
    """

    def __init__(
        self,
        recorder: Recorder,
        entity_path: str,
        to_columns: Callable[[list[Value]], rr.ComponentColumnList],
        size: int,
    ) -> None:
        if size < 1:
            raise ValueError(f"batch size must be ≥ 1, got {size}")
        self.recorder = recorder
        self.entity_path = entity_path
        self.to_columns = to_columns
        self.size = size
        self._iterations: list[int] = []
        self._times: list[float] = []
        self._values: list[Value] = []

    def __len__(self) -> int:
        return len(self._values)

    def add(self, iteration: int, source_time: float, value: Value) -> None:
        """Collect one row (``value`` is kept, not copied: pass an array nobody changes)."""
        self._iterations.append(iteration)
        self._times.append(source_time)
        self._values.append(value)
        if len(self._values) >= self.size:
            self.flush()

    def flush(self) -> None:
        """Send the collected rows now (nothing if there are none)."""
        if not self._values:
            return
        self.recorder.send_columns(
            self.entity_path,
            [
                rr.TimeColumn(ITERATION, sequence=np.array(self._iterations, dtype=np.int64)),
                rr.TimeColumn(SOURCE_TIME, timestamp=np.array(self._times, dtype=np.float64)),
            ],
            self.to_columns(self._values),
        )
        self._iterations, self._times, self._values = [], [], []


def strip_columns(strips: list[Value]) -> rr.ComponentColumnList:
    """One line strip per row: (n, 3) positions [m] each."""
    return rr.LineStrips3D.columns(strips=strips).partition(np.ones(len(strips), dtype=np.int64))


def scalar_columns(values: list[Value]) -> rr.ComponentColumnList:
    """One scalar per row."""
    return rr.Scalars.columns(scalars=np.concatenate(values).astype(np.float64))
