"""The engine's state file (services/engine/memory.py): what a restart reads back, written
atomically, the newest scene at most one period late, an unreadable file refused in one line."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np
import pytest

from services.engine.memory import FORMAT, EngineMemory
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import ReferenceEntry, SceneUpdate


def scene(seq: int, x: float = 0.5) -> SceneUpdate:
    pose = np.array([x, 0.0, 0.045, 0.0, 0.0, 0.0, 1.0])
    return SceneUpdate((ReferenceEntry("cup", pose, 0.04),), time.time(), seq)


def test_a_load_and_the_newest_scene_are_read_back(tmp_path: Path) -> None:
    path = tmp_path / "run" / "engine-state.json"
    memory = EngineMemory(path, period_s=3600.0)  # no second write within the test by time
    assert memory.recall() is None  # no file yet
    memory.loaded(DemoRef("pick_place", 3))  # written at once
    memory.applied(scene(1))  # the first scene after a load: at once too
    memory.applied(scene(2, x=0.6))  # within the period: pending
    first = EngineMemory(path).recall()
    assert first is not None and first.demo.name == "pick_place"
    assert first.scene is not None and first.scene.seq == 1
    memory.flush(force=True)  # the newest wins
    again = EngineMemory(path).recall()
    assert again is not None and again.demo == DemoRef("pick_place", 3)
    assert again.scene is not None and again.scene.seq == 2
    assert again.scene.references[0].pose[0] == pytest.approx(0.6)
    assert [p.name for p in path.parent.iterdir()] == ["engine-state.json"]  # no temporary left


def test_a_pending_scene_is_written_by_the_next_flush_after_the_period(tmp_path: Path) -> None:
    path = tmp_path / "engine-state.json"
    memory = EngineMemory(path, period_s=0.05)
    memory.loaded(DemoRef("d", 1))
    memory.applied(scene(1))
    memory.applied(scene(2))
    deadline = time.monotonic() + 5.0
    while (got := EngineMemory(path).recall()) is None or got.scene is None or got.scene.seq != 2:
        assert time.monotonic() < deadline, "the pending scene was never written"
        memory.flush()  # what the worker does every turn


@pytest.mark.parametrize(
    "text",
    [
        "{not json",
        json.dumps({"format": "other/1"}),
        json.dumps({"format": FORMAT, "demo": {"name": "d"}, "scene": "!!not base64"}),
        json.dumps({"format": FORMAT, "demo": {"name": "d"}, "scene": "kZE="}),  # not a scene
    ],
)
def test_an_unreadable_file_is_one_warning_and_no_resumption(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, text: str
) -> None:
    path = tmp_path / "engine-state.json"
    path.write_text(text)
    with caplog.at_level(logging.WARNING, logger="services.engine.memory"):
        assert EngineMemory(path).recall() is None
    assert len(caplog.records) == 1 and "cannot resume from it" in caplog.text


def test_without_a_path_nothing_is_written(tmp_path: Path) -> None:
    memory = EngineMemory(None)
    memory.loaded(DemoRef("d", 1))
    memory.applied(scene(1))
    memory.flush(force=True)
    assert memory.recall() is None and not list(tmp_path.iterdir())


def test_the_newest_refused_scene_is_read_back_until_a_scene_is_applied(tmp_path: Path) -> None:
    path = tmp_path / "engine-state.json"
    memory = EngineMemory(path, period_s=3600.0)
    memory.loaded(DemoRef("d", 1))
    memory.refused(scene(2))  # before any applied scene: nothing it could make stale
    memory.applied(scene(1))
    memory.refused(scene(3, x=9.0))
    memory.flush(force=True)
    got = EngineMemory(path).recall()
    assert got is not None and got.scene is not None and got.scene.seq == 1
    assert got.refused is not None and got.refused.seq == 3
    memory.applied(scene(4))
    memory.flush(force=True)
    again = EngineMemory(path).recall()
    assert again is not None and again.refused is None and again.scene is not None
    # A file from before the field: no refusal.
    data = json.loads(path.read_text())
    del data["refused"]
    path.write_text(json.dumps(data))
    old = EngineMemory(path).recall()
    assert old is not None and old.refused is None and old.scene is not None
