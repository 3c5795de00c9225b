"""Opening recordings: files per run and service, run ids, RERUN=off, viewer without a listener."""

from __future__ import annotations

import socket
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest
import rerun as rr
from live_viewer import headless_viewer, received_entities
from recording_readback import entity_paths, has_blueprint, recording_ids
from rerun.sinks import is_recording_enabled
from service_procs import wait_until

from shared.recording import (
    EngineLogger,
    latest_run,
    new_run_id,
    open_recording,
    recording_id,
    rerun_disabled,
)
from shared.recording.recorder import DISABLED_VALUES, is_run_id, viewer_url

T0 = datetime(2026, 12, 13, 22, 0, 0, tzinfo=UTC)


def test_run_ids_sort_in_time_order() -> None:
    times = [T0 + timedelta(milliseconds=ms) for ms in (0, 1, 999, 1000, 86_400_000)]
    ids = [new_run_id(t) for t in times]
    assert ids == sorted(ids)
    assert len(set(ids)) == len(ids)
    assert all(is_run_id(i) for i in ids)
    assert ids[0] == "20261213T220000.000Z"


def test_latest_run_picks_the_newest_run_folder(tmp_path: Path) -> None:
    assert latest_run(tmp_path / "missing") is None
    assert latest_run(tmp_path) is None
    newest = new_run_id(T0 + timedelta(days=1))
    # Made out of order, beside things that are not runs.
    for name in (newest, new_run_id(T0), new_run_id(T0 + timedelta(seconds=5))):
        (tmp_path / name).mkdir()
    (tmp_path / "bench").mkdir()
    (tmp_path / "zzz-notes.txt").write_text("not a run")
    assert latest_run(tmp_path) == tmp_path / newest


def test_services_of_a_run_share_one_recording(tmp_path: Path) -> None:
    run = new_run_id()
    for service in ("engine", "robot"):
        with open_recording(service, run, tmp_path) as rec:
            rec.log(f"{service}/marker", rr.Points3D([[0.0, 0.0, 0.0]]))
    files = sorted((tmp_path / run).glob("*.rrd"))
    assert [f.name for f in files] == ["engine.rrd", "robot.rrd"]
    for f in files:
        assert recording_ids(f) == {recording_id(run)}
        assert has_blueprint(f)
    assert "robot/marker" in entity_paths(tmp_path / run / "robot.rrd")
    assert "robot/marker" not in entity_paths(tmp_path / run / "engine.rrd")


def test_rerun_off_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RERUN", "off")
    assert rerun_disabled()
    rec = open_recording("engine", new_run_id(), tmp_path)
    assert not rec.enabled and rec.path is None
    logger = EngineLogger(rec)
    logger.log_event("ignored", 0, time.time())
    rec.log("x", rr.Points3D([[0.0, 0.0, 0.0]]))
    rec.close()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", [*sorted(DISABLED_VALUES), "OFF", "no", "on", "1"])
def test_disabled_values_agree_with_rerun(value: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RERUN", value)
    stream = rr.RecordingStream("pbd-test")
    assert rerun_disabled() == (not is_recording_enabled(stream))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def test_viewer_without_listener_does_not_block(tmp_path: Path) -> None:
    run = new_run_id()
    t0 = time.monotonic()
    rec = open_recording("engine", run, tmp_path, viewer=f"127.0.0.1:{_free_port()}")
    rec.log("engine/marker", rr.Points3D([[1.0, 2.0, 3.0]]))
    rec.close()
    assert time.monotonic() - t0 < 3.0
    assert "engine/marker" in entity_paths(tmp_path / run / "engine.rrd")


def test_viewer_addresses() -> None:
    assert viewer_url("10.0.0.2:9876") == "rerun+http://10.0.0.2:9876/proxy"
    assert viewer_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"
    with pytest.raises(ValueError, match="host:port"):
        viewer_url("localhost")


def test_bad_names_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="service name"):
        open_recording("engine/x", new_run_id(), tmp_path)
    with pytest.raises(ValueError, match="run id"):
        open_recording("engine", "../elsewhere", tmp_path)


def test_live_viewer_receives_the_recording(tmp_path: Path) -> None:
    # A headless rerun server plays the viewer and saves what it receives.
    port = _free_port()
    received = tmp_path / "received.rrd"
    with headless_viewer(port, received):
        t0 = time.monotonic()
        with open_recording("engine", new_run_id(), tmp_path, viewer=f"127.0.0.1:{port}") as rec:
            rec.log("engine/live", rr.Points3D([[1.0, 2.0, 3.0]]))
        assert time.monotonic() - t0 < 3.0
        wait_until(lambda: "engine/live" in received_entities(received), 5.0, "the entity", 0.05)
