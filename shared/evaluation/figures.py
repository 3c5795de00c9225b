"""Heatmaps of the group tables (Tables I and II of Section IV-B), one PNG per table.

matplotlib runs on its Agg backend (no display; safe in tests and on servers). R² is drawn on a
fixed scale [0.5, 1] so that figures of different methods and runs can be compared by eye; MSD on
a scale from 0 to the table's maximum [m].
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before pyplot: never look for a display

import matplotlib.pyplot as plt
import numpy as np

from .tables import GroupTable

#: Colour scale of R² heatmaps (values below are drawn as the lowest colour).
R2_RANGE = (0.5, 1.0)


def _limits(table: GroupTable) -> tuple[float, float]:
    if table.metric == "r2":
        return R2_RANGE
    finite = table.values[np.isfinite(table.values)]
    top = float(finite.max()) if finite.size else 1.0
    return 0.0, top if top > 0.0 else 1.0


def save_heatmap(table: GroupTable, path: Path) -> None:
    """Draw ``table`` as an annotated heatmap (rows: output group, columns: input group)."""
    g = len(table.groups)
    size = 1.2 + 0.9 * g
    fig, ax = plt.subplots(figsize=(size + 1.0, size), dpi=100)
    try:
        low, high = _limits(table)
        cmap = "viridis" if table.metric == "r2" else "viridis_r"
        image = ax.imshow(table.values, cmap=cmap, vmin=low, vmax=high)
        ax.set_xticks(range(g), labels=list(table.groups))
        ax.set_yticks(range(g), labels=list(table.groups))
        ax.set_xlabel("input")
        ax.set_ylabel("output")
        ax.set_title(table.title)
        for row in range(g):
            for col in range(g):
                value = float(table.values[row, col])
                text = "-" if not math.isfinite(value) else f"{value:.3g}"
                # Text colour against the cell: light on the dark end of the colour map.
                dark = math.isfinite(value) and (
                    (value - low) / (high - low) < 0.5
                    if table.metric == "r2"
                    else (value - low) / (high - low) > 0.5
                )
                ax.text(
                    col,
                    row,
                    text,
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="white" if dark else "black",
                )
        fig.colorbar(image, ax=ax, fraction=0.046, pad=0.04)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)
