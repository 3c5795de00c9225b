"""Evaluation of adapted trajectories (the paper's Section IV): metrics, benchmark data, series.

- :mod:`.metrics`: MSD and R² exactly as printed in Section IV-A, with Hermite-spline resampling.
- :mod:`.rail`: loader for the RAIL benchmark's ``.mat`` files (real human demonstrations).
- :mod:`.synthetic`: a seeded generator of the paper's grasping series S1–S5 (Experiment 1).
"""

from .metrics import Metrics, compare, msd, r_squared, resample
from .rail import (
    RailDemo,
    RailFormatError,
    group_by_object,
    load_task,
    load_user_file,
    object_groups,
)
from .synthetic import (
    SERIES,
    GraspScene,
    Variation,
    demonstrate,
    draw_variation,
    generate_all,
    generate_series,
    nominal_scene,
    perturb,
)

__all__ = [
    "SERIES",
    "GraspScene",
    "Metrics",
    "RailDemo",
    "RailFormatError",
    "Variation",
    "compare",
    "demonstrate",
    "draw_variation",
    "generate_all",
    "generate_series",
    "group_by_object",
    "load_task",
    "load_user_file",
    "msd",
    "nominal_scene",
    "object_groups",
    "perturb",
    "r_squared",
    "resample",
]
