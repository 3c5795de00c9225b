"""``python -m shared.engine.warm``: compile the engine's kernels into numba's disk cache now.

The first run on a machine compiles them (~12 s of CPU on the 2-core development machine); every
later process loads them from the cache. ``make`` runs this before ``up``, ``unit`` and ``test``
whenever a kernel module (fast.py, band.py, solve_fast.py) changed, so that ``make up`` compiles
nothing while its services start. Where numba is unusable the engine keeps its numpy step, and
this says so; it exits 0 either way.
"""

from __future__ import annotations

import logging
import time

from .params import EngineParams
from .simulation import prepare_kernels


def main() -> int:
    """Compile or load the default kernel and print how long it took."""
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    started = time.perf_counter()
    ready = prepare_kernels(EngineParams())
    seconds = time.perf_counter() - started
    what = "ready" if ready else "unavailable (the engine uses its numpy step)"
    print(f"engine kernels {what} in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
