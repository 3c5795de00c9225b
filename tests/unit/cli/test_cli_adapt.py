"""``pbd adapt`` through ``main``: outputs, warnings, CSV input, re-adapting a result."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from formats_docs import demo_doc, reference, scene_doc, write_json

from shared.cli.main import main
from shared.cli.registry import COMMANDS, Entry, load_command
from shared.formats import loads_result, read_demonstration, read_result


@pytest.fixture
def files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A demonstration and a scene in ``tmp_path``, which is also the working directory."""
    monkeypatch.chdir(tmp_path)
    write_json(tmp_path / "demo.json", demo_doc())
    write_json(tmp_path / "scene.json", scene_doc())
    return tmp_path


def test_adapt_to_stdout(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["adapt", "demo.json", "--scene", "scene.json"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    result = loads_result(out)
    assert result.demonstration.n == 5
    assert result.stats.converged
    assert [r.id for r in result.demonstration.references] == ["cup", "tray"]
    cup = result.demonstration.reference("cup")
    assert cup.pose[0] == 0.5  # the scene's pose, not the demonstrated 0.45
    doc = json.loads(out)
    assert set(doc["stats"]) == {
        "iterations",
        "converged",
        "energy",
        "residual",
        "seconds",
        "min_clearance",
    }


def test_adapt_to_a_file_and_adapt_the_result_again(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["adapt", "demo.json", "--scene", "scene.json", "-o", "out.json"]) == 0
    assert capsys.readouterr() == ("", "")
    first = read_result(files / "out.json")
    assert first.demonstration.n == 5
    assert main(["adapt", "out.json", "--scene", "scene.json", "-o", "again.json"]) == 0
    again = read_demonstration(files / "again.json")
    assert again.n == 5
    # The gripper values ride along unchanged.
    assert again.gripper is not None
    assert np.array_equal(again.gripper, np.zeros(5))


def test_missing_scene_reference_warns_once_per_reference(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = scene_doc()
    doc["references"] = []
    write_json(files / "partial.json", doc)
    assert main(["adapt", "demo.json", "--scene", "partial.json", "-o", "out.json"]) == 0
    err = capsys.readouterr().err
    assert err.splitlines() == [
        "pbd: warning: partial.json: references: no 'cup'; it keeps its demonstrated pose",
        "pbd: warning: partial.json: references: no 'tray'; it keeps its demonstrated pose",
    ]
    refs = read_demonstration(files / "out.json").references
    assert [r.id for r in refs] == ["cup", "tray"]
    assert refs[0].pose[0] == 0.45


def test_not_converged_warns_and_still_writes(
    files: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["adapt", "demo.json", "--scene", "scene.json", "--method", "simulate"]
    assert main([*argv, "--max-steps", "1"]) == 0
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("pbd: warning: not converged after 1 steps")
    assert not loads_result(out).stats.converged


def test_options_reach_the_engine(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["adapt", "demo.json", "--scene", "scene.json", "--law", "paper", "--dmax", "0.2"]
    # Unbounded, this case converges after ~13,000 steps: the bound must have reached the engine.
    assert main([*argv, "--eps", "1e-9", "--max-steps", "500"]) == 0
    assert loads_result(capsys.readouterr().out).stats.iterations <= 500


def test_csv_demonstration_with_references(files: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = [f"{0.02 * i},{0.4 + 0.01 * i},0,0.3,1,0,0,0,{float(i >= 2)}" for i in range(5)]
    (files / "traj.csv").write_text("t,x,y,z,qx,qy,qz,qw,gripper\n" + "\n".join(rows) + "\n")
    refs = {"references": [reference("cup", 0.45), reference("tray", 0.6, 0.06)]}
    write_json(files / "refs.json", refs)
    argv = ["adapt", "traj.csv", "--references", "refs.json", "--scene", "scene.json"]
    assert main(argv) == 0
    result = loads_result(capsys.readouterr().out)
    assert result.demonstration.name == "traj"
    assert result.demonstration.gripper is not None
    assert result.demonstration.gripper.tolist() == [0.0, 0.0, 1.0, 1.0, 1.0]


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    assert "adapt" in capsys.readouterr().out
    assert main(["adapt", "--help"]) == 0
    assert "--scene" in capsys.readouterr().out


def test_every_registered_command_loads_under_its_name(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in COMMANDS:
        assert load_command(name).name == name
    monkeypatch.setitem(COMMANDS, "console", Entry("shared.cli.console", "not a command"))
    with pytest.raises(TypeError, match="does not define COMMAND"):
        load_command("console")
