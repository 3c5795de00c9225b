"""One run id per ``make up``, the same for every service; ``--viewer`` and ``--engine-mode``
reach the engine; a launcher run leaves ``<recordings>/<run-id>/`` with the engine's, the
robot's and perception's ``.rrd`` behind."""

from __future__ import annotations

import io
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml
from live_viewer import headless_viewer, received_entities
from recording_readback import entity_paths, recording_ids, rows
from service_procs import REPO, free_port, wait_until

from services.engine.__main__ import parse_args as engine_args
from services.launcher.__main__ import parse_args as launcher_args
from services.launcher.launcher import LaunchConfig, Launcher
from services.launcher.manifest import (
    DEFAULT_MANIFEST,
    Manifest,
    Process,
    load_manifest,
    problems,
)
from services.launcher.procs import Output
from services.perception.__main__ import parse_args as perception_args
from services.robot.__main__ import parse_args as robot_args
from shared.cli.registry import command_names
from shared.recording import new_run_id, paths, recording_id
from shared.recording.recorder import is_run_id
from shared.recording.retention import DEFAULT_KEEP_RUNS

UP_TIMEOUT_S = 60.0  # [s] five interpreters and two setup commands on a loaded 2-core machine
RUN_ID = "20261213T230000.000Z"


def _launcher(config: LaunchConfig) -> Launcher:
    return Launcher(config, load_manifest(DEFAULT_MANIFEST), Output(io.StringIO(), None))


def test_every_service_gets_the_same_run_id_and_the_engine_records_it() -> None:
    config = LaunchConfig(run_id=RUN_ID, recordings=Path("/tmp/r"), viewer="127.0.0.1:9876")
    launcher = _launcher(config)
    for proc in launcher.manifest.started:
        argv = launcher.argv(proc)
        assert not any("{" in a for a in argv), argv  # every placeholder filled in
        if any("{run_id}" in a for a in proc.args):
            assert RUN_ID in argv, argv
        assert argv.count(RUN_ID) <= 1  # the id only ever comes from this one run
    assert launcher._env["PBD_RUN_ID"] == RUN_ID  # for services that read the environment
    engine = next(p for p in launcher.manifest.services if p.name == "engine")
    parsed = engine_args(launcher.argv(engine)[3:])  # after: python -m services.engine
    assert (parsed.run_id, parsed.recordings, parsed.viewer) == (
        RUN_ID,
        Path("/tmp/r"),
        "127.0.0.1:9876",
    )
    assert parsed.mode == "solve"  # the manifest's
    for name, parse in (("robot", robot_args), ("perception", perception_args)):
        proc = next(p for p in launcher.manifest.services if p.name == name)
        got = parse(launcher.argv(proc)[3:])
        assert (got.run_id, got.recordings, got.viewer) == (
            RUN_ID,
            Path("/tmp/r"),
            "127.0.0.1:9876",
        ), name


def test_the_engine_mode_can_be_overridden_and_no_viewer_is_none() -> None:
    launcher = _launcher(LaunchConfig(run_id=RUN_ID, engine_mode="simulate"))
    engine = next(p for p in launcher.manifest.services if p.name == "engine")
    parsed = engine_args(launcher.argv(engine)[3:])
    assert parsed.mode == "simulate"
    assert parsed.viewer is None
    others = [p for p in launcher.manifest.started if p.name != "engine"]
    assert all("simulate" not in launcher.argv(p) for p in others)


def test_each_make_up_gets_a_run_id_unless_one_is_given() -> None:
    config, _, keep = launcher_args([])
    assert is_run_id(config.run_id) and keep == DEFAULT_KEEP_RUNS
    config, _, keep = launcher_args(
        ["--run-id", RUN_ID, "--viewer", "localhost:9876", "--keep-runs", "3"]
    )
    assert keep == 3
    assert (config.run_id, config.viewer) == (RUN_ID, "localhost:9876")


def test_an_unknown_placeholder_is_a_manifest_problem() -> None:
    sound = load_manifest(DEFAULT_MANIFEST)
    typo = Process(name="typo", module="services.hub", args=("--listen", "{endpiont}"))
    found = problems(Manifest(sound.hub, (*sound.services, typo), sound.tools, sound.setup), _pbd())
    assert found == ["typo: args: unknown placeholder {endpiont}"]


def _pbd() -> frozenset[str]:
    return command_names()


def _small_manifest(path: Path) -> Path:
    """The deployed hub, demostore, engine, perception and robot entries (so their real args
    are used) and setup, with a pbd tool reduced to the commands setup runs."""
    doc = yaml.safe_load(DEFAULT_MANIFEST.read_text())
    recorded = {"demostore", "engine", "perception", "robot"}
    doc["services"] = [s for s in doc["services"] if s["name"] in recorded]
    doc["tools"] = [
        {
            "name": "pbd",
            "commands": ["demo", "engine"],
            "publishes": {
                "scene/update": "pbd.scene_update/1",
                "robot/command": "pbd.robot_command/1",
            },
        }
    ]
    path.write_text(yaml.safe_dump(doc))
    assert problems(load_manifest(path), _pbd()) == []
    return path


def _run_launcher(run_id: str, recordings: Path, viewer_port: int, tmp_path: Path) -> str:
    """Run the launcher with a small manifest until it is up, Ctrl-C it; its whole output."""
    argv = [
        *(sys.executable, "-m", "services.launcher", "--endpoint", f"tcp/127.0.0.1:{free_port()}"),
        *("--recordings", str(recordings), "--manifest", str(_small_manifest(tmp_path / "m.yaml"))),
        *("--run-id", run_id, "--engine-mode", "simulate", "--viewer", f"127.0.0.1:{viewer_port}"),
    ]
    proc = subprocess.Popen(
        argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    lines: list[str] = []
    assert proc.stdout is not None
    stdout = proc.stdout
    threading.Thread(target=lambda: lines.extend(stdout), daemon=True).start()
    try:
        wait_until(lambda: "launcher  | up: " in "".join(lines), UP_TIMEOUT_S, "make up")
        proc.send_signal(signal.SIGINT)
        try:
            status = proc.wait(30.0)
        except subprocess.TimeoutExpired:  # say which service hangs, not only that one does
            pytest.fail("no exit within 30 s of Ctrl-C; output:\n" + "".join(lines))
        assert status == 0, "".join(lines)
    finally:
        if proc.poll() is None:  # a failed wait: leave nothing behind (the children follow)
            proc.send_signal(signal.SIGINT)
            proc.wait(30.0)
    return "".join(lines)


def test_a_launcher_run_records_every_service_under_its_run_id(tmp_path: Path) -> None:
    run_id = new_run_id()
    recordings = tmp_path / "recordings"
    port = free_port()
    live = tmp_path / "live.rrd"
    with headless_viewer(port, live):
        out = _run_launcher(run_id, recordings, port, tmp_path)
        # The live viewer got the run too (make up VIEWER=...).
        wait_until(
            lambda: paths.ENGINE_DEMONSTRATION in received_entities(live),
            10.0,
            "the live viewer's copy",
        )
    assert f"run {run_id}: recording to {recordings / run_id}/" in out
    assert "engine in simulate mode" in out  # --engine-mode reached the engine
    path = recordings / run_id / "engine.rrd"
    assert path.is_file(), out
    assert recording_ids(path) == {recording_id(run_id)}
    # The setup step `pbd engine load pick_place` ran: the demonstration is in the recording.
    demo = rows(path, paths.ENGINE_DEMONSTRATION, "LineStrips3D:strips", static=True)
    assert len(demo.values) == 1
    texts = [str(t) for t in rows(path, paths.ENGINE_EVENTS, "TextLog:text").values]
    assert any("demonstration 'pick_place'" in t for t in texts), texts
    # One folder for the run: the robot and perception recorded into it, as the same recording.
    folders = [p.name for p in recordings.iterdir() if p.is_dir()]
    assert folders == [run_id], folders
    files = {p.name for p in (recordings / run_id).iterdir()}
    assert {"engine.rrd", "robot.rrd", "perception.rrd"} <= files, files
    for service in ("robot", "perception"):
        assert recording_ids(recordings / run_id / f"{service}.rrd") == {recording_id(run_id)}
    assert paths.ROBOT_JOINTS in entity_paths(recordings / run_id / "robot.rrd")
    assert paths.CAMERA_IMAGE in entity_paths(recordings / run_id / "perception.rrd")


def test_make_up_arm_and_backend_reach_the_robot_only() -> None:
    from services.launcher.__main__ import parse_args as launcher_args

    config, _down, _keep = launcher_args(["--arm", "fr3", "--robot-backend", "mock"])
    launcher = _launcher(config)
    robot = next(p for p in launcher.manifest.services if p.name == "robot")
    parsed = robot_args(launcher.argv(robot)[3:])
    assert (parsed.arm, parsed.backend, parsed.robot_ip) == ("fr3", "mock", None)
    others = [p for p in launcher.manifest.started if p.name != "robot"]
    assert all("fr3" not in launcher.argv(p) for p in others)
