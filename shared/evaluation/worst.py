"""The worst pairs of a run, drawn so that a reader sees why; the pairs worse than no adaptation.

For the ``count`` non-self pairs of a method with the lowest R², one PNG each
(``worst_<method>_<k>.png``): the output demonstration as recorded (grey), its reproduction in the
input's situation (red) and the input's own human trajectory (green), seen from above (x–y) and
from the side (x–z) [m], the input's references as black crosses. The method is run again for the
drawn pairs only (results are deterministic).

:func:`worse_than_identity` lists the pairs where a method is more than a margin worse than the
identity baseline (the output as recorded) on MSD or on R².
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before pyplot: never look for a display

import matplotlib.pyplot as plt
import numpy as np

from .methods import Method
from .protocol import Item, PairResult, pair_case

#: Panels of each picture: (title, horizontal axis, vertical axis) of the position coordinates.
_VIEWS = (("from above", 0, 1), ("from the side", 0, 2))
_AXES = "xyz"


def worst_pairs(results: Sequence[PairResult], method: str, count: int) -> list[PairResult]:
    """The ``count`` non-self pairs of ``method`` with the lowest R² (failed cases first)."""
    own = [r for r in results if r.method == method and not r.is_self]
    return sorted(own, key=lambda r: -np.inf if np.isnan(r.r2) else r.r2)[:count]


def draw_pair(
    method: Method, output: Item, input_item: Item, result: PairResult, path: Path
) -> None:
    """One PNG of ``method``'s reproduction of ``output`` in ``input_item``'s situation."""
    demo, scene = pair_case(output.demo, input_item.demo)
    adapted = np.asarray(method.reproduce(demo, scene), dtype=np.float64)
    recorded = output.demo.poses[:, :3]
    human = input_item.demo.poses[:, :3]
    refs = np.array([r.pose[:3] for r in input_item.demo.references]).reshape(-1, 3)
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 5.0), dpi=100)
    try:
        for ax, (title, h, v) in zip(axes, _VIEWS, strict=True):
            ax.plot(recorded[:, h], recorded[:, v], color="0.6", label="demonstration (output)")
            ax.plot(adapted[:, h], adapted[:, v], color="tab:red", label=f"{method.name}, adapted")
            ax.plot(human[:, h], human[:, v], color="tab:green", label="input's own trajectory")
            ax.plot(human[0, h], human[0, v], "o", color="tab:green")
            ax.plot(refs[:, h], refs[:, v], "kx", markersize=9, label="input's references")
            ax.set(title=title, xlabel=f"{_AXES[h]} [m]", ylabel=f"{_AXES[v]} [m]")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, alpha=0.3)
        axes[0].legend(loc="best", fontsize=8)
        fig.suptitle(
            f"{result.output} → {result.input}: R² {result.r2:.3f}, MSD {result.msd * 1e3:.1f} mm"
        )
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)


def draw_worst(
    folder: Path,
    items: Sequence[Item],
    methods: Sequence[Method],
    results: Sequence[PairResult],
    count: int,
) -> list[Path]:
    """Draw the ``count`` worst pairs of every method into ``folder``; the files written."""
    by_name = {item.demo.name: item for item in items}
    written = []
    for method in methods:
        for k, result in enumerate(worst_pairs(results, method.name, count), start=1):
            path = folder / f"worst_{method.name}_{k}.png"
            draw_pair(method, by_name[result.output], by_name[result.input], result, path)
            written.append(path)
    return written


def worse_than_identity(
    results: Sequence[PairResult], method: str, margin: float = 0.1
) -> list[tuple[PairResult, PairResult]]:
    """Pairs where ``method`` is worse than ``identity`` by more than ``margin`` (relative): an MSD
    above ``(1 + margin)·`` the identity's, or an R² below the identity's by more than
    ``margin·|R²_identity|``. Returns (method's result, identity's result) per such pair."""
    identity = {(r.output, r.input): r for r in results if r.method == "identity"}
    worse = []
    for r in results:
        base = identity.get((r.output, r.input))
        if r.method != method or base is None or r.is_self:
            continue
        if r.msd > (1.0 + margin) * base.msd or r.r2 < base.r2 - margin * abs(base.r2):
            worse.append((r, base))
    return worse
