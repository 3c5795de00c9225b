"""3-D figures of Experiment 2 (like the paper's Figs. 4–6), with matplotlib on Agg.

Colours: the demonstration green, the adaptation red, as in the engine's recordings. References
are drawn as wire spheres of their bounding radius with their frame's x, y, z axes (red, green,
blue): green-grey where they were demonstrated, dark red where the scene has them now. Obstacles
are orange spheres. Axes are in metres and to scale (equal box aspect).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # before pyplot: never look for a display

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from shared.engine.model import Reference

Array = NDArray[np.float64]

DEMO = "#28b43c"
ADAPTED = "#dc2828"
REF_DEMO = "#6f8f6f"
REF_NOW = "#8b1a1a"
OBSTACLE = "#fa961e"
_AXES = ("#d62728", "#2ca02c", "#1f77b4")


@dataclass(frozen=True)
class Panel:
    """One 3-D view: a title, trajectories (n, 3) [m], references and obstacles.

    ``markers`` are extra points (position, colour, label), e.g. where the gripper closes.
    """

    title: str
    demo: Array | None
    adapted: Array | None
    demo_refs: Sequence[Reference] = ()
    refs: Sequence[Reference] = ()
    obstacles: Sequence[Reference] = ()
    markers: Sequence[tuple[Array, str, str]] = ()


def _sphere(ax: Any, ref: Reference, colour: str, alpha: float) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 16), np.linspace(0, np.pi, 9))
    c, r = ref.pose[:3], ref.radius
    ax.plot_wireframe(
        c[0] + r * np.cos(u) * np.sin(v),
        c[1] + r * np.sin(u) * np.sin(v),
        c[2] + r * np.cos(v),
        color=colour,
        alpha=alpha,
        linewidth=0.5,
    )


def _frame(ax: Any, ref: Reference, length: float) -> None:
    axes = Rotation.from_quat(ref.pose[3:]).as_matrix().T * length  # rows: x, y, z axes
    c = ref.pose[:3]
    for axis, colour in zip(axes, _AXES, strict=True):
        ax.plot(*np.stack((c, c + axis)).T, color=colour, linewidth=1.5)


def _limits(ax: Any, points: Array) -> None:
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = (low + high) / 2, max(float((high - low).max()) / 2, 0.05)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(centre[2] - half, low[2] - 0.02), centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def draw(ax: Any, panel: Panel) -> None:
    """Draw ``panel`` into a 3-D axes."""
    points = []
    if panel.demo is not None:
        ax.plot(*panel.demo.T, color=DEMO, linewidth=1.2, label="demonstration")
        points.append(panel.demo)
    if panel.adapted is not None:
        ax.plot(*panel.adapted.T, color=ADAPTED, linewidth=1.4, label="adaptation")
        points.append(panel.adapted)
    for refs, colour in ((panel.demo_refs, REF_DEMO), (panel.refs, REF_NOW)):
        for ref in refs:
            _sphere(ax, ref, colour, 0.6)
            _frame(ax, ref, max(1.5 * ref.radius, 0.04))
            points.append(ref.pose[None, :3] + [[-ref.radius] * 3, [ref.radius] * 3])
    for obs in panel.obstacles:
        _sphere(ax, obs, OBSTACLE, 0.9)
        points.append(obs.pose[None, :3] + [[-obs.radius] * 3, [obs.radius] * 3])
    for position, colour, label in panel.markers:
        ax.scatter(*position, color=colour, s=30, depthshade=False, label=label)
    _limits(ax, np.concatenate(points))
    ax.set_title(panel.title, fontsize=9)
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.set_zlabel("z [m]", fontsize=7)
    ax.tick_params(labelsize=6)


def save_panels(panels: Sequence[Panel], path: Path, title: str, columns: int = 2) -> None:
    """Draw ``panels`` side by side (``columns`` per row) and save a PNG at ``path``."""
    rows = -(-len(panels) // columns)
    cols = min(columns, len(panels))
    fig: Figure = plt.figure(figsize=(4.6 * cols, 4.4 * rows), dpi=110)
    try:
        for k, panel in enumerate(panels):
            ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
            ax.view_init(elev=28.0, azim=-60.0)
            draw(ax, panel)
        # One legend for all panels: each label once, from whichever panel has it.
        legend: dict[str, Any] = {}
        for ax in fig.axes:
            for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
                legend.setdefault(label, handle)
        fig.legend(
            list(legend.values()), list(legend), loc="lower center", ncol=len(legend), fontsize=8
        )
        fig.suptitle(title, fontsize=10)
        fig.tight_layout(rect=(0.0, 0.05, 1.0, 0.95))
        fig.savefig(path)
    finally:
        plt.close(fig)


def save_in_frame(demo: Array, adapted: Array, path: Path, title: str) -> None:
    """A part (the arrowhead, the strokes) in its reference's frame, top view (x, y [m]):
    demonstration and adaptation over each other; they coincide when the part moved rigidly."""
    fig, ax = plt.subplots(figsize=(4.2, 4.0), dpi=110)
    try:
        ax.plot(demo[:, 0], demo[:, 1], color=DEMO, linewidth=3.0, label="demonstration")
        ax.plot(
            adapted[:, 0],
            adapted[:, 1],
            color=ADAPTED,
            linewidth=1.0,
            linestyle="--",
            label="adaptation",
        )
        ax.set_aspect("equal")
        ax.set_xlabel("x in the reference's frame [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)
