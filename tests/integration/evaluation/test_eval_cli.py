"""``pbd eval``: a run on a tiny synthetic set, a tiny RAIL folder, and one-line errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from shared.cli.main import main

FAST = ["--methods", "identity", "rigid", "laplacian", "--quiet"]


def test_synthetic_run_writes_the_expected_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    args = ["eval", "synthetic", "--per-series", "1", "--seed", "2", "-o", str(out), *FAST]
    assert main(args) == 0
    stdout, stderr = capsys.readouterr()
    assert stderr == ""
    assert stdout.splitlines()[0].startswith("identity: 25 cases, off-diagonal R²")
    names = {p.name for p in out.iterdir()}
    for method in ("identity", "rigid", "laplacian"):
        for metric in ("msd", "r2"):
            assert {f"{method}_{metric}.{ext}" for ext in ("csv", "md", "png")} <= names
    assert {"pairs.csv", "params.json", "summary.json", "report.md"} <= names
    assert not any(n.startswith("dmp") or n.startswith("particles") for n in names)

    with (out / "pairs.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 25 * 3
    self_rows = [r for r in rows if r["output"] == r["input"] and r["method"] == "rigid"]
    assert len(self_rows) == 5
    assert all(float(r["msd"]) < 1e-12 for r in self_rows)

    params = json.loads((out / "params.json").read_text())
    assert params["options"]["seed"] == 2
    assert params["options"]["per_series"] == 1
    assert params["groups"] == {"S1": 1, "S2": 1, "S3": 1, "S4": 1, "S5": 1}
    assert set(params["methods"]) == {"identity", "rigid", "laplacian"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["identity"]["self_r2_min"] == 1.0
    table = (out / "rigid_r2.md").read_text().splitlines()
    assert table[0] == "| output \\ input | S1 | S2 | S3 | S4 | S5 |"
    assert len(table) == 2 + 5


def _write_rail_user(path: Path, objects: list[list[float]]) -> None:
    """A RAIL-layout file: one straight reach per object pose, 30 samples at 100 Hz."""
    struct = np.zeros((len(objects), 1), dtype=[("time", object), ("pos", object), ("obj", object)])
    for k, obj in enumerate(objects):
        n = 30 + k
        s = np.linspace(0.0, 1.0, n)[:, None]
        start, end = np.array([0.5, -0.27, 0.46]), np.array(obj[:3]) + np.array([0, 0, 0.02])
        pos = start + s * (end - start)
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        struct[k, 0]["time"] = (0.01 * np.arange(n))[:, None]
        struct[k, 0]["pos"] = np.concatenate((pos, quat), axis=1)
        struct[k, 0]["obj"] = np.tile(obj, (n, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    scipy.io.savemat(path, {"datasetRaw": struct})


def test_rail_within_user(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = [0.70, -0.03, 0.02, 0.0, 0.0, 0.0, 1.0]
    b = [0.62, 0.45, 0.02, 0.0, 0.0, 0.0, 1.0]
    _write_rail_user(tmp_path / "data" / "REACHING" / "1.mat", [a, b])
    _write_rail_user(tmp_path / "data" / "REACHING" / "2.mat", [a, b, a])
    out = tmp_path / "rail"
    args = ["eval", "rail", "--data", str(tmp_path / "data"), "--task", "REACHING"]
    assert main([*args, "--within-user", "-o", str(out), *FAST]) == 0
    capsys.readouterr()
    with (out / "pairs.csv").open() as stream:
        rows = [r for r in csv.DictReader(stream) if r["method"] == "identity"]
    assert len(rows) == 2 * 2 + 3 * 3
    assert all(r["output"].split("/")[1] == r["input"].split("/")[1] for r in rows)
    assert {r["output_group"] for r in rows} == {"obj0", "obj1"}


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("pbd: error: ")
    return lines[0]


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["eval"], "SOURCE"),
        (["eval", "synthetic", "--per-series", "0"], "--per-series"),
        (["eval", "synthetic", "--seed", "x"], "--seed"),
        (["eval", "synthetic", "--methods", "spline"], "invalid choice: 'spline'"),
        (["eval", "synthetic", "--engine-method", "fast"], "--engine-method"),
        (["eval", "rail", "--task", "REACHING"], "--data"),
        (["eval", "rail", "--data", "{tmp}/nowhere", "--task", "REACHING"], "no such directory"),
        (["eval", "rail", "--data", "{tmp}", "--task", "SWIMMING"], "no such task"),
        (["eval", "synthetic", "--per-series", "1", "-o", "{tmp}/file.txt"], "not a directory"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(
    args: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file.txt").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    assert main(argv) == 2
    assert says in _one_error_line(capsys)


def test_engine_options_reach_the_particle_method(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    args = ["eval", "synthetic", "--per-series", "1", "-o", str(out), "--quiet"]
    assert main([*args, "--methods", "particles", "--dmax", "0.3", "--dstart", "0.04"]) == 0
    capsys.readouterr()
    engine = json.loads((out / "params.json").read_text())["methods"]["particles"]
    assert engine["d_max"] == 0.3
    assert engine["d_start"] == 0.04
