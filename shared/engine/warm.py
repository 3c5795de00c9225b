"""``python -m shared.engine.warm``: compile the engine's kernels, and perception's edge fit
(:mod:`shared.perception.edge_kernel`), into numba's disk cache now.

The first run on a machine compiles them (~12 s of CPU on the 2-core development machine); every
later process loads them from the cache. ``make`` runs this before ``up``, ``unit`` and ``test``
whenever a kernel module (fast.py, band.py, near.py, solve_fast.py, solve_work.py,
edge_kernel.py) changed, so that ``make up`` compiles nothing while its services start. Where
numba is unusable the engine keeps its numpy step (perception its numpy edge fit), and this says
so; it exits 0 either way.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from types import ModuleType

from shared.perception import edge_kernel

from .params import EngineParams
from .simulation import prepare_kernels

#: Each kernel module and the kernel modules whose functions it compiles into its own: numba keys
#: a cache entry by the stamp of its own file only, so a caller's entry would outlive an edit of
#: its callee's file (the old callee stays inlined in it). ``jit`` (shared/jit.py) is everyone's:
#: its compile options (the error model, the noalias pipeline) are not part of numba's key.
CALLEES = {
    "near": ("jit",),
    "band": ("jit",),
    "solve_work": ("band", "jit"),
    "fast": ("near", "jit"),
    "solve_fast": ("fast", "band", "solve_work", "near", "jit"),
}


def _cache_dir(module: ModuleType) -> Path | None:
    """Where numba caches ``module``'s kernels, or None when they are not cached on disk."""
    for value in vars(module).values():
        path = getattr(getattr(value, "_cache", None), "_cache_path", None)
        if path is not None:
            return Path(path)
    return None


def drop_stale_caches() -> list[Path]:
    """Delete the cache entries of a kernel module older than a file it calls into (see
    :data:`CALLEES`), so that the next load compiles them again; returns what was deleted."""
    import shared.jit

    from . import band, fast, near, solve_fast, solve_work

    modules: dict[str, ModuleType] = {
        "jit": shared.jit,
        "near": near,
        "fast": fast,
        "band": band,
        "solve_work": solve_work,
        "solve_fast": solve_fast,
    }
    removed: list[Path] = []
    for name, callees in CALLEES.items():
        folder = _cache_dir(modules[name])
        if folder is None or not folder.is_dir():
            continue
        newest = max(Path(str(modules[c].__file__)).stat().st_mtime for c in callees)
        for index in folder.glob(f"{name}.*.nbi"):
            if index.stat().st_mtime < newest:
                entries = [index, *folder.glob(f"{index.name[: -len('.nbi')]}.*.nbc")]
                for entry in entries:
                    entry.unlink(missing_ok=True)
                removed.extend(entries)
    return removed


def main() -> int:
    """Compile or load the default kernel and print how long it took."""
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    started = time.perf_counter()
    stale = drop_stale_caches()
    if stale:
        print(f"dropped {len(stale)} stale kernel cache files (a module they call changed)")
    ready = prepare_kernels(EngineParams())
    seconds = time.perf_counter() - started
    what = "ready" if ready else "unavailable (the engine uses its numpy step)"
    print(f"engine kernels {what} in {seconds:.1f} s")
    started = time.perf_counter()
    ready = edge_kernel.available()
    seconds = time.perf_counter() - started
    what = "ready" if ready else "unavailable (perception uses its numpy edge fit)"
    print(f"perception's edge fit {what} in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
