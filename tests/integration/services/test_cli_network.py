"""The ``pbd`` commands that talk to a running system, against real services (run in-process for
speed; one run goes through the installed console script)."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from engine_stack import TOPICS, Stack, running_stack
from scenes import EXAMPLE, example, target_error
from service_procs import REPO, free_port

from shared.cli.main import main
from shared.cli.registry import COMMANDS, load_command
from shared.contract.messages import AdaptedTrajectory, SceneUpdate
from shared.contract.session import request
from shared.formats import read_demonstration, read_scene

MOVED_SCENE = REPO / "shared" / "examples" / "pick_place_moved.json"
PBD = Path(sys.executable).parent / "pbd"

for _name in COMMANDS:  # imported once here, so that the timing below measures the connection
    load_command(_name)


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("cli")) as stack:
        yield stack


def pbd(stack: Stack | None, *argv: str) -> int:
    endpoint = stack.endpoint if stack is not None else f"tcp/127.0.0.1:{free_port()}"
    return main([*argv, "--connect", endpoint])


NETWORK_COMMANDS = [
    ["status"],
    ["watch", "--once"],
    ["engine", "load", "pick_place"],
    ["demo", "list"],
    ["demo", "export", "pick_place"],
    ["scene", "move", "cup", "--xyz", "0.5", "0", "0.05"],
]


@pytest.mark.parametrize("argv", NETWORK_COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_without_a_hub_each_command_says_so_in_one_line_quickly(
    argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    port = free_port()
    start = time.monotonic()
    status = main([*argv, "--connect", f"tcp/127.0.0.1:{port}", "--connect-timeout", "0.3"])
    assert time.monotonic() - start < 2.0
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err == f"pbd: error: no hub at tcp/127.0.0.1:{port} (start it with make up)\n"


def test_the_console_script_reports_a_missing_hub(tmp_path: Path) -> None:
    port = free_port()
    done = subprocess.run(
        [str(PBD), "demo", "list", "--connect", f"tcp/127.0.0.1:{port}"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"pbd: error: no hub at tcp/127.0.0.1:{port} (start it with make up)\n"


def load_example(stack: Stack, capsys: pytest.CaptureFixture[str]) -> None:
    """Store the example (unless there) and load it: the engine is ready, without a scene."""
    assert pbd(stack, "demo", "import", str(EXAMPLE), "--if-changed") == 0
    assert pbd(stack, "engine", "load", "pick_place") == 0
    assert capsys.readouterr().out.endswith("engine: loaded pick_place version 1\n")


def test_demo_import_list_show_export_round_trip(
    stack: Stack, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for extra in ([], ["--if-changed"], []):
        assert pbd(stack, "demo", "import", str(EXAMPLE), "--name", "trip", *extra) == 0
    assert capsys.readouterr().out.splitlines() == [
        "stored trip version 1 (291 samples)",
        "trip unchanged (version 1)",
        "stored trip version 2 (291 samples)",
    ]
    assert pbd(stack, "demo", "list") == 0
    listed = [line.split()[:4] for line in capsys.readouterr().out.splitlines()]
    assert ["trip", "version", "2", "(2"] in listed
    assert pbd(stack, "demo", "show", "trip") == 0
    shown = capsys.readouterr().out
    assert shown.startswith("trip version 2: 291 samples over 5.80 s, gripper yes\n")
    assert "reference cup" in shown and "reference tray" in shown
    exported = tmp_path / "out.json"
    assert pbd(stack, "demo", "export", "trip", "--version", "1", "-o", str(exported)) == 0
    back, original = read_demonstration(exported), read_demonstration(EXAMPLE)
    assert back.name == "trip"
    np.testing.assert_array_equal(back.poses, original.poses)
    np.testing.assert_array_equal(back.times, original.times)
    assert [dict(e) for e in back.extras] == [dict(e) for e in original.extras]
    assert pbd(stack, "demo", "show", "nothing") == 2
    err = capsys.readouterr().err
    assert err == "pbd: error: demonstration 'nothing': not known; (known: trip)\n"
    assert pbd(stack, "engine", "load", "tirp") == 2
    err = capsys.readouterr().err
    assert (
        err == "pbd: error: demonstration 'tirp': not known; did you mean 'trip'? (known: trip)\n"
    )


def test_engine_load_then_move_and_watch_until_converged(
    stack: Stack, capsys: pytest.CaptureFixture[str]
) -> None:
    assert pbd(stack, "demo", "import", str(EXAMPLE), "--if-changed") == 0
    assert pbd(stack, "engine", "load", "pick_place") == 0
    assert capsys.readouterr().out.endswith("engine: loaded pick_place version 1\n")
    assert (
        pbd(
            stack,
            "scene",
            "move",
            "cup",
            "--xyz",
            "0.59",
            "-0.03",
            "0.045",
            "--rpy",
            "0",
            "0",
            "120",
        )
        == 0
    )
    assert "the engine adapts to it" in capsys.readouterr().out
    assert pbd(stack, "watch", "--until-converged", "--timeout", "20") == 0
    lines = capsys.readouterr().out.splitlines()
    assert "scene 1: converged" in lines[-1] and lines[-1].startswith("trajectory pick_place")
    scene = request(stack.session, TOPICS.engine_scene(), None, SceneUpdate, 5.0)
    cup = next(r for r in scene.references if r.id == "cup")
    np.testing.assert_allclose(cup.pose[:3], [0.59, -0.03, 0.045])
    traj = request(stack.session, TOPICS.adapted_trajectory(), None, AdaptedTrajectory, 5.0)
    assert traj.converged and target_error(example(), "cup", cup.pose, traj.poses) <= 1e-3
    # The other reference kept its pose.
    tray = next(r for r in scene.references if r.id == "tray")
    np.testing.assert_array_equal(tray.pose, example().reference("tray").pose)


def test_scene_set_from_a_file_and_the_status(
    stack: Stack, capsys: pytest.CaptureFixture[str]
) -> None:
    load_example(stack, capsys)
    assert pbd(stack, "scene", "set", str(MOVED_SCENE)) == 0
    assert pbd(stack, "watch", "--until-converged", "--timeout", "20") == 0
    capsys.readouterr()
    want = read_scene(MOVED_SCENE).references["cup"].pose
    traj = request(stack.session, TOPICS.adapted_trajectory(), None, AdaptedTrajectory, 5.0)
    assert target_error(example(), "cup", want, traj.poses) <= 1e-3
    assert pbd(stack, "status") == 0
    out = capsys.readouterr().out.splitlines()
    assert out[:3] == ["demostore    alive", "engine       alive", "hub          alive"]
    assert out[3].startswith("status converged: demo pick_place")


def test_scene_move_of_an_unknown_reference_is_one_line(
    stack: Stack, capsys: pytest.CaptureFixture[str]
) -> None:
    load_example(stack, capsys)
    assert pbd(stack, "scene", "move", "mug", "--xyz", "0", "0", "0") == 2
    err = capsys.readouterr().err
    assert err == "pbd: error: reference 'mug': not known; (known: cup, tray)\n"


def test_watch_gives_up_after_its_timeout_with_status_1(
    stack: Stack, capsys: pytest.CaptureFixture[str]
) -> None:
    load_example(stack, capsys)  # ready: no scene yet, so no trajectory
    start = time.monotonic()
    assert pbd(stack, "watch", "--until-converged", "--timeout", "0.5") == 1
    assert time.monotonic() - start < 3.0
    out, err = capsys.readouterr()
    assert out == "engine: pbd/engine/trajectory: no scene yet\n"
    assert err == "pbd: error: no converged trajectory within 0.5 s\n"
