"""``make replay``: which run it opens, and one clear line instead of a traceback otherwise."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from service_procs import REPO

from services.launcher.replay import has_display, main, rerun_executable
from shared.recording import new_run_id

OLDER, NEWER = "20261213T100000.000Z", "20261213T110000.000Z"


def _run(root: Path, run_id: str, *services: str) -> Path:
    folder = root / run_id
    folder.mkdir(parents=True)
    for name in services:
        (folder / f"{name}.rrd").write_bytes(b"RRF2")  # only the names matter here
    return folder


def _fake_viewer(tmp_path: Path, status: int = 0) -> tuple[Path, Path]:
    """An executable standing in for ``rerun`` that writes its arguments to a file."""
    args_file = tmp_path / "viewer-args.txt"
    viewer = tmp_path / "fake-rerun"
    viewer.write_text(
        f'#!/bin/sh\nprintf "%s\\n" "$@" > {args_file}\nexit {status}\n', encoding="utf-8"
    )
    viewer.chmod(0o755)
    return viewer, args_file


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err.strip()


def test_the_newest_run_opens_with_all_its_files(tmp_path: Path) -> None:
    root = tmp_path / "recordings"
    _run(root, OLDER, "engine")
    newer = _run(root, NEWER, "robot", "engine")
    (root / "bench").mkdir()  # not a run
    viewer, args_file = _fake_viewer(tmp_path)
    argv = ["--recordings", str(root), "--rerun", str(viewer)]
    assert main(argv, env={"DISPLAY": ":0"}) == 0
    opened = args_file.read_text().split()
    assert opened == [str(newer / "engine.rrd"), str(newer / "robot.rrd")]


def test_a_named_run_opens_and_the_viewer_status_is_passed_on(tmp_path: Path) -> None:
    root = tmp_path / "recordings"
    older = _run(root, OLDER, "engine")
    _run(root, NEWER, "engine")
    viewer, args_file = _fake_viewer(tmp_path, status=3)
    argv = ["--recordings", str(root), "--run", OLDER, "--rerun", str(viewer)]
    assert main(argv, env={"WAYLAND_DISPLAY": "wayland-0"}) == 3
    assert args_file.read_text().split() == [str(older / "engine.rrd")]


def test_without_a_display_it_says_where_the_files_are(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "recordings"
    folder = _run(root, NEWER, "engine")
    viewer, args_file = _fake_viewer(tmp_path)
    assert main(["--recordings", str(root), "--rerun", str(viewer)], env={}) == 1
    line = _one_line(capsys)
    assert "no display" in line and str(folder / "engine.rrd") in line, line
    assert not args_file.exists(), "the viewer must not be started"


@pytest.mark.parametrize(
    ("setup", "message"),
    [
        ("nothing", "no recorded runs in"),
        ("unknown", f"no run '{OLDER}'"),
        ("empty", "has no .rrd files"),
    ],
)
def test_nothing_to_open_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], setup: str, message: str
) -> None:
    root = tmp_path / "recordings"
    argv = ["--recordings", str(root)]
    if setup == "unknown":
        _run(root, NEWER, "engine")
        argv += ["--run", OLDER]
    elif setup == "empty":
        _run(root, NEWER)
    assert main(argv, env={"DISPLAY": ":0"}) == 1
    line = _one_line(capsys)
    assert line.startswith("replay: ") and message in line, line
    if setup == "unknown":
        assert NEWER in line  # it names the run that is there


def test_the_module_fails_without_a_traceback(tmp_path: Path) -> None:
    root = tmp_path / "recordings"
    _run(root, new_run_id(), "engine")
    env = {k: v for k, v in os.environ.items() if k not in {"DISPLAY", "WAYLAND_DISPLAY"}}
    done = subprocess.run(
        [sys.executable, "-m", "services.launcher.replay", "--recordings", str(root)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=30.0,
    )
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    assert done.stderr.startswith("replay: no display"), done.stderr


def test_display_detection_and_the_bundled_viewer() -> None:
    assert not has_display({}, "linux")
    assert has_display({"DISPLAY": ":1"}, "linux")
    assert has_display({}, "darwin")
    assert rerun_executable() == Path(sys.executable).parent / "rerun"  # the rerun-sdk wheel's
