"""Cold start: how long a fresh engine process takes to come up and to answer its first load.

``make up`` starts the engine, waits for its liveliness token, then runs ``pbd engine load
pick_place`` with a 10 s timeout; the first load builds the simulation, which needs the compiled
kernels (shared/engine/fast.py). The real processes run as ``make up`` runs them (hub, demostore,
engine in its default mode) on a free loopback port with a temporary store, twice: with an empty
numba cache (a clean clone's first run: the kernels are compiled) and again with the cache that
run filled (every later run). The cache is a temporary directory given to the engine process
through ``NUMBA_CACHE_DIR``, so the bench neither uses nor disturbs the project's own cache.

Per run: seconds from starting the engine process to its liveliness token (``ready_s``), the
first ``engine load`` request after that (``first_load_s``, against make up's 10 s), and the
two together.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import zenoh

from bench.stack import services
from shared.contract.convert import demonstration_to_msg
from shared.contract.demostore_api import DemoRef
from shared.contract.session import load_config, request, wait_for_token
from shared.contract.topics import Topics
from shared.engine.examples import pick_and_place

TOPICS = Topics()
#: How long make up's setup waits for ``pbd engine load`` [s].
SETUP_TIMEOUT_S = 10.0
#: How long this bench waits for anything [s]: far longer than a compilation takes.
PATIENCE_S = 300.0


def first_load(cache: Path, tmp: Path) -> dict[str, Any]:
    """One fresh engine with numba cache directory ``cache``: its start and its first load."""
    demo = pick_and_place(300)
    with services(tmp, env={"NUMBA_CACHE_DIR": str(cache)}, stop_timeout_s=10.0) as cell:
        cell.start_store()
        with zenoh.open(load_config("client", connect=(cell.endpoint,))) as session:
            wait_for_token(session, TOPICS.alive("demostore"), PATIENCE_S)
            ref = request(session, TOPICS.demostore("put"), demonstration_to_msg(demo), DemoRef)
            t0 = time.perf_counter()
            cell.start("engine", "--connect", cell.endpoint)
            wait_for_token(session, TOPICS.alive("engine"), PATIENCE_S)
            t_ready = time.perf_counter()
            request(session, TOPICS.engine_load(), DemoRef(ref.name), DemoRef, PATIENCE_S)
            t_loaded = time.perf_counter()
    load_s = t_loaded - t_ready
    return {
        "ready_s": t_ready - t0,
        "first_load_s": load_s,
        "start_to_loaded_s": t_loaded - t0,
        "within_setup_timeout": load_s < SETUP_TIMEOUT_S,
    }


def run() -> list[dict[str, Any]]:
    """A cold-cache run, then a warm-cache run with the cache it filled."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "numba-cache"
        cache.mkdir()
        for case in ("cold cache", "warm cache"):
            run_dir = Path(tmp) / case.replace(" ", "-")
            run_dir.mkdir()
            rows.append({"numba": case, **first_load(cache, run_dir)})
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
