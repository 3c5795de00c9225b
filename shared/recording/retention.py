"""How many runs a recordings folder keeps: the newest ``keep`` run folders, the older deleted.

The size policy (:mod:`.segments`) bounds one run (512 MiB per service by default, ~1.5 GiB for
the three recording services); this bounds how many runs there are. ``make up`` prunes when it
starts, before it makes its own run's folder, so with the default of 20 a recordings folder
holds at most 20 runs: ~30 GiB in the worst case, and at the measured idle growth (~230 MB/h,
docs/recording.md) a day of idle running is ~5.5 GB. Only folders named like run ids count;
the demonstration store, ``up.log``, benchmark results and everything else are never touched.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from .recorder import is_run_id

#: Runs ``make up`` keeps by default (``--keep-runs``; 0 keeps every run).
DEFAULT_KEEP_RUNS = 20


def prune_runs(root: Path, keep: int) -> list[Path]:
    """Delete all but the newest ``keep`` (≥ 0) run folders under ``root``; returns the deleted
    folders, oldest first. Run ids sort by time."""
    if not root.is_dir():
        return []
    runs = sorted(p for p in root.iterdir() if p.is_dir() and is_run_id(p.name))
    doomed = runs[: max(0, len(runs) - keep)]
    for folder in doomed:
        shutil.rmtree(folder, ignore_errors=True)
    return doomed
