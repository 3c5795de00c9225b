"""A demonstrated and an adapted tool path in two views, for ``pbd trajectory plot``.

Top view (x, y) and side view (x, z) of the robot base frame [m], equal axes; the demonstration
dashed, the adapted trajectory solid, its start and end marked, every object a circle of its
bounding-sphere radius with its id. Drawn by matplotlib's Agg backend: no display needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shared.contract.messages import ReferenceEntry
from shared.formats import FormatError

Array = NDArray[np.float64]

#: (title, horizontal axis, vertical axis) of each view; axes index x, y, z.
VIEWS = (("from above", 0, 1), ("from the side", 0, 2))


def plot_views(
    demonstrated: Array,
    adapted: Array,
    objects: Sequence[ReferenceEntry],
    path: str | Path,
    title: str,
) -> None:
    """Write the PNG ``path``: ``demonstrated`` and ``adapted`` (n, 7) poses, ``objects``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    figure, axes = plt.subplots(1, 2, figsize=(11, 5))
    names = "xyz"
    for ax, (name, i, j) in zip(axes, VIEWS, strict=True):
        ax.plot(demonstrated[:, i], demonstrated[:, j], "--", color="grey", label="demonstration")
        ax.plot(adapted[:, i], adapted[:, j], color="tab:blue", label="adapted")
        ax.plot(*adapted[0, [i, j]], "o", color="tab:green", label="start")
        ax.plot(*adapted[-1, [i, j]], "s", color="tab:red", label="end")
        for obj in objects:
            centre = (float(obj.pose[i]), float(obj.pose[j]))
            ax.add_patch(Circle(centre, obj.radius, fill=False, color="tab:orange"))
            ax.annotate(obj.id, centre, ha="center", va="center")
        ax.set(title=name, xlabel=f"{names[i]} [m]", ylabel=f"{names[j]} [m]", aspect="equal")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    figure.suptitle(title)
    try:
        figure.savefig(path, dpi=90)
    except OSError as exc:
        raise FormatError(str(path), "file", f"cannot write: {exc.strerror or exc}") from None
    finally:
        plt.close(figure)
