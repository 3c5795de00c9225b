"""The engine worker hands each taken scene to the state file after the turn's solve and
publication (services/engine/worker.py), and never a scene of the demonstration loaded before:
a restart would resume that scene with the new demonstration. The worker's two methods run here
on the thread of the test; the Zenoh publishers are not touched by them."""

from __future__ import annotations

import logging
import threading
from pathlib import Path
from typing import Any, cast

from scenes import example, moved_scene

from services.engine.config import EngineConfig
from services.engine.core import EngineCore
from services.engine.memory import EngineMemory
from services.engine.recording import EngineRecording
from services.engine.worker import SceneWorker
from shared.contract.codec import encode
from shared.contract.convert import demonstration_to_msg
from shared.contract.demostore_api import DemoRef
from shared.service.throttle import Throttle

MOVED_CUP = (0.59, -0.03, 0.045)  # [m] 15 cm from the demonstrated cup


def _worker(tmp_path: Path) -> tuple[SceneWorker, EngineMemory]:
    demo = demonstration_to_msg(example(), version=1)
    core = EngineCore(mode="solve")
    core.load(demo)
    memory = EngineMemory(tmp_path / "engine-state.json", period_s=0.0)
    memory.loaded(DemoRef(demo.name, 1))
    unused = cast(Any, None)  # the publishers: the methods under test do not publish
    worker = SceneWorker(
        core,
        threading.Lock(),
        EngineRecording(None, per_step=False),
        memory,
        EngineConfig(),
        unused,
        unused,
        Throttle(logging.getLogger("test")),
    )
    return worker, memory


def test_a_taken_scene_reaches_the_state_file_after_the_turn(tmp_path: Path) -> None:
    worker, memory = _worker(tmp_path)
    worker.scenes.put(encode(moved_scene(example(), "cup", MOVED_CUP, 90.0, seq=1)))
    worker._take_scene()
    recalled = EngineMemory(memory.path).recall()
    assert recalled is not None and recalled.scene is None  # not yet: the solve comes first
    worker._remember_taken()
    recalled = EngineMemory(memory.path).recall()
    assert recalled is not None and recalled.scene is not None and recalled.scene.seq == 1


def test_a_scene_taken_before_another_load_is_not_written_with_it(tmp_path: Path) -> None:
    worker, memory = _worker(tmp_path)
    worker.scenes.put(encode(moved_scene(example(), "cup", MOVED_CUP, 90.0, seq=1)))
    worker._take_scene()
    # The control thread loads a demonstration while the worker solves and publishes.
    again = demonstration_to_msg(example(), version=2)  # another version: a new simulation
    with worker.lock:
        worker.core.load(again)
    memory.loaded(DemoRef(again.name, 2))
    worker._remember_taken()
    recalled = EngineMemory(memory.path).recall()
    assert recalled is not None and recalled.demo == DemoRef(again.name, 2)
    assert recalled.scene is None  # the old demonstration's scene was not resumed with it
