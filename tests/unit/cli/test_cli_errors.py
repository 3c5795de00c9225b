"""Bad input of every kind: exit status 2, one line ``pbd: error: <file>: <field>: <what>``."""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from formats_docs import demo_doc, reference, scene_doc, write_json

from shared.cli.main import main
from shared.engine.errors import InvalidDemonstration, InvalidScene, UnknownReference
from shared.engine.model import Demonstration, Scene
from shared.engine.params import EngineParams

Doc = dict[str, Any]


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Relative file names, so that messages can be compared whole.
    monkeypatch.chdir(tmp_path)
    write_json(tmp_path / "demo.json", demo_doc())
    write_json(tmp_path / "scene.json", scene_doc())


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """Run ``pbd`` and return its one error line (checking status, stdout and the form)."""
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2, err
    assert out == ""
    assert "Traceback" not in err
    assert err.endswith("\n")
    assert err.count("\n") == 1, err
    assert err.startswith("pbd: error: ")
    return err.removeprefix("pbd: error: ").rstrip("\n")


def _demo_with(mutate: Callable[[Doc], None]) -> None:
    doc = demo_doc()
    mutate(doc)
    write_json(Path("demo.json"), doc)


def _scene_with(mutate: Callable[[Doc], None]) -> None:
    doc = scene_doc()
    mutate(doc)
    write_json(Path("scene.json"), doc)


ADAPT = ["adapt", "demo.json", "--scene", "scene.json"]


def test_malformed_json(capsys: pytest.CaptureFixture[str]) -> None:
    Path("demo.json").write_text('{"format": "pbd.demonstration/1", "name": }')
    line = _fails(ADAPT, capsys)
    assert line == "demo.json: line 1 column 43: invalid JSON: Expecting value"


def test_missing_format_tag(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d.pop("format"))
    assert _fails(ADAPT, capsys) == 'demo.json: format: missing (expected "pbd.demonstration/1")'


def test_wrong_format_tag(capsys: pytest.CaptureFixture[str]) -> None:
    # The scene given where the demonstration belongs.
    line = _fails(["adapt", "scene.json", "--scene", "scene.json"], capsys)
    assert line == 'scene.json: format: expected "pbd.demonstration/1", got string "pbd.scene/1"'


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e400"])
def test_non_finite_number(capsys: pytest.CaptureFixture[str], literal: str) -> None:
    text = json.dumps(demo_doc()).replace('"t": 0.04', f'"t": {literal}', 1)
    Path("demo.json").write_text(text)
    line = _fails(ADAPT, capsys)
    assert line == f"demo.json: samples[2].t: {literal} is not allowed; numbers must be finite"


def test_quaternion_far_from_unit(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d["samples"][3].update(pose=[0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 1.5]))
    assert _fails(ADAPT, capsys) == "demo.json: samples[3].pose: quaternion length 1.5 is not 1"


def test_fewer_than_two_samples(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d.update(samples=d["samples"][:1]))
    assert _fails(ADAPT, capsys) == "demo.json: samples: needs at least 2 samples, has 1"


def test_negative_radius(capsys: pytest.CaptureFixture[str]) -> None:
    _scene_with(lambda d: d["references"][1].update(radius=-0.06))
    assert _fails(ADAPT, capsys) == "scene.json: references[1].radius: must be >= 0 m, got -0.06"


def test_missing_demonstration_file(capsys: pytest.CaptureFixture[str]) -> None:
    line = _fails(["adapt", "nowhere.json", "--scene", "scene.json"], capsys)
    assert line == "nowhere.json: file: no such file"


def test_missing_scene_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert _fails(["adapt", "demo.json", "--scene", "gone.json"], capsys) == (
        "gone.json: file: no such file"
    )


def test_missing_field(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d["samples"][2].pop("pose"))
    assert _fails(ADAPT, capsys) == "demo.json: samples[2].pose: missing"


def test_wrong_type(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d["samples"][1].update(t="0.02"))
    line = _fails(ADAPT, capsys)
    assert line == 'demo.json: samples[1].t: must be a number, got string "0.02"'


def test_wrong_type_in_scene(capsys: pytest.CaptureFixture[str]) -> None:
    _scene_with(lambda d: d.update(robot_start="home"))
    line = _fails(ADAPT, capsys)
    assert line == 'scene.json: robot_start: must be an array, got string "home"'


def test_time_going_back(capsys: pytest.CaptureFixture[str]) -> None:
    _demo_with(lambda d: d["samples"][4].update(t=0.0))
    line = _fails(ADAPT, capsys)
    assert line.startswith("demo.json: samples[4].t: 0.0 s is before the previous sample's")


def test_scene_reference_unknown_to_the_demonstration(capsys: pytest.CaptureFixture[str]) -> None:
    _scene_with(lambda d: d["references"].append(reference("bowl", 0.3)))
    line = _fails(ADAPT, capsys)
    assert line == (
        "scene.json: references[2].id: reference 'bowl' is not in the demonstration "
        "(known: cup, tray)"
    )


def test_csv_without_references(capsys: pytest.CaptureFixture[str]) -> None:
    Path("traj.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,0.4,0,0.3,1,0,0,0\n")
    line = _fails(["adapt", "traj.csv", "--scene", "scene.json"], capsys)
    assert line == "traj.csv: --references: a .csv demonstration needs a references file"


def test_bad_csv_cell(capsys: pytest.CaptureFixture[str]) -> None:
    Path("traj.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,0.4,0,0.3,1,0,0,0\n0.1,x,0,0.3,1,0,0,0\n")
    write_json(Path("refs.json"), {"references": [reference("cup", 0.45)]})
    argv = ["adapt", "traj.csv", "--references", "refs.json", "--scene", "scene.json"]
    assert _fails(argv, capsys) == "traj.csv: line 3, x: 'x' is not a number"


def test_bad_references_file(capsys: pytest.CaptureFixture[str]) -> None:
    Path("traj.csv").write_text("t,x,y,z,qx,qy,qz,qw\n0,0.4,0,0.3,1,0,0,0\n0.1,0.5,0,0.3,1,0,0,0\n")
    write_json(Path("refs.json"), {"references": [{"id": "cup", "pose": [0, 0, 0, 0, 0, 0, 1]}]})
    argv = ["adapt", "traj.csv", "--references", "refs.json", "--scene", "scene.json"]
    assert _fails(argv, capsys) == "refs.json: references[0].radius: missing"


@pytest.mark.parametrize(
    ("option", "expected"),
    [
        (["--dmax", "-1"], "--dmax: must be > 0, got '-1'"),
        (["--dmax", "nan"], "--dmax: 'nan' is not a finite number"),
        (["--dstart", "0"], "--dstart: must be > 0, got '0'"),
        (["--law", "cubic"], "--law: invalid choice: 'cubic'"),
        (["--max-steps", "0"], "--max-steps: must be > 0, got '0'"),
        (["--max-steps", "1.5"], "--max-steps: '1.5' is not a whole number"),
        (["--eps=-1e-3"], "--eps: must be >= 0, got '-1e-3'"),
        (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    ],
)
def test_bad_option(capsys: pytest.CaptureFixture[str], option: list[str], expected: str) -> None:
    assert _fails([*ADAPT, *option], capsys).startswith(expected)


def test_missing_scene_option(capsys: pytest.CaptureFixture[str]) -> None:
    line = _fails(["adapt", "demo.json"], capsys)
    assert line.startswith("the following arguments are required: --scene")


def test_no_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert _fails([], capsys).startswith("a command is required")


def test_unwritable_output(capsys: pytest.CaptureFixture[str]) -> None:
    line = _fails([*ADAPT, "-o", "no/such/dir/out.json"], capsys)
    assert line == "no/such/dir/out.json: file: cannot write: no directory 'no/such/dir'"


def _raising(exc: Exception) -> Callable[..., Any]:
    def fake(
        demo: Demonstration, scene: Scene, params: EngineParams | None = None, method: str = ""
    ) -> Any:
        raise exc

    return fake


@pytest.mark.parametrize(
    ("exc", "expected"),
    [
        (InvalidScene("obstacle 'vase' overlaps the start"), "scene.json: obstacle 'vase'"),
        (InvalidDemonstration("all samples coincide"), "demo.json: all samples coincide"),
        (UnknownReference("tray", ["cup"]), "scene.json: references[1].id: reference 'tray'"),
    ],
)
def test_engine_errors_name_the_file(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    exc: Exception,
    expected: str,
) -> None:
    # The engine raises these only for inputs the readers already refuse, so the command's own
    # reference to the engine is replaced to check how it reports them.
    adapt_module = importlib.import_module("shared.cli.adapt")
    monkeypatch.setattr(adapt_module, "adapt", _raising(exc))
    assert _fails(ADAPT, capsys).startswith(expected)


def test_success_says_nothing_on_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    # The counterpart of the failures above: the same files, unbroken, adapt cleanly.
    assert main([*ADAPT, "-o", "out.json"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("argv", "hint"),
    [(["stauts"], "did you mean 'status'?"), (["scene", "shw"], "did you mean 'show'?")],
)
def test_an_unknown_command_or_action_suggests_the_close_one(
    argv: list[str], hint: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and hint in err and "invalid choice" in err, err
