"""The size policy: a recording is cut into numbered segments, each opening with the static data
again; a service keeps at most its cap per run; a restarted service appends instead of
overwriting; the settings come from the environment and bad ones are refused in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from recording_readback import entity_paths, has_blueprint, recording_ids, rows

from shared.recording import new_run_id, open_recording, paths, recording_id
from shared.recording.retention import prune_runs
from shared.recording.segments import (
    CAP_ENV,
    DEFAULT_MAX_BYTES,
    DEFAULT_SEGMENT_BYTES,
    MIB,
    SEGMENT_ENV,
    PolicyError,
    SegmentPolicy,
    segments,
    total_bytes,
)

KIB = 1024
SEGMENT = 64 * KIB
CAP = 4 * SEGMENT
#: One row of Points3D: ~2.4 KiB, so a segment holds its static start (~50 KiB) and ~9 rows.
ROW_POINTS = 200


def _flood(rec_root: Path, run: str, rows_n: int, policy: SegmentPolicy) -> None:
    rng = np.random.default_rng(0)
    with open_recording("engine", run, rec_root, policy=policy) as rec:
        rec.log(paths.ENGINE_DEMONSTRATION, rr.LineStrips3D([[[0, 0, 0], [1, 1, 1]]]), static=True)
        rec.set_time(source_time=0.0)
        rec.log(
            paths.CAMERA_IMAGE, rr.Pinhole(focal_length=500.0, width=640, height=480), carry=True
        )
        for i in range(rows_n):
            rec.set_time(iteration=i)
            rec.log(paths.ENGINE_PARTICLES, rr.Points3D(rng.random((ROW_POINTS, 3))))
            rec.flush()  # on disk now, so that the size the recorder sees is the real one


def test_a_long_recording_rotates_and_keeps_at_most_its_cap(tmp_path: Path) -> None:
    run = new_run_id()
    policy = SegmentPolicy(segment_bytes=SEGMENT, max_bytes=CAP, check_period_s=0.0)
    _flood(tmp_path, run, 200, policy)  # ~1.5 MB in ~22 segments: ~6x the cap
    folder = tmp_path / run
    kept = segments(folder, "engine")
    assert len(kept) == policy.max_segments == 4
    assert kept[0][0] >= 8  # ~22 segments were written, the oldest deleted
    assert not (folder / "engine.rrd").exists()
    # The cap, plus what one check period lets a segment overshoot (a row, with period 0).
    assert total_bytes(folder, "engine") <= CAP + 4 * 8 * KIB
    # Every segment opens on its own: static data, the carried calibration, the layout, the id.
    for _, segment in kept:
        assert recording_ids(segment) == {recording_id(run)}
        assert has_blueprint(segment)
        assert {paths.ENGINE_DEMONSTRATION, paths.CAMERA_IMAGE} <= entity_paths(segment)
        assert rows(segment, paths.ENGINE_DEMONSTRATION, "LineStrips3D:strips", static=True).values
    # The newest data is what is kept (the newest segment may hold only its static start, when
    # the last row filled the one before).
    its = [rows(s, paths.ENGINE_PARTICLES, "Points3D:positions").iterations for _, s in kept]
    assert max(i for batch in its for i in batch if i is not None) == 199


def test_new_segments_take_the_layout_from_a_file_not_from_send_blueprint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # rerun-sdk 0.41 keeps every send_blueprint's in-memory blueprint stream: one call per new
    # segment grew a flooded engine by ~0.9 MiB/s. The layout goes in once; the segments after
    # the first log it from <service>.rbl, and each still carries it.
    sent: list[object] = []
    original = rr.RecordingStream.send_blueprint

    def counting(self: rr.RecordingStream, *args: object, **kwargs: object) -> None:
        sent.append(args[0] if args else kwargs.get("blueprint"))
        original(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(rr.RecordingStream, "send_blueprint", counting)
    run = new_run_id()
    _flood(tmp_path, run, 60, SegmentPolicy(segment_bytes=SEGMENT, max_bytes=CAP, check_period_s=0))
    kept = segments(tmp_path / run, "engine")
    assert len(kept) >= 3 and kept[0][0] >= 1  # rotated several times
    assert len(sent) == 1  # at the open only
    assert (tmp_path / run / "engine.rbl").is_file()
    assert all(has_blueprint(segment) for _, segment in kept)


def test_below_a_segment_nothing_changes(tmp_path: Path) -> None:
    run = new_run_id()
    _flood(tmp_path, run, 5, SegmentPolicy(segment_bytes=SEGMENT, max_bytes=CAP))
    assert [p.name for _, p in segments(tmp_path / run, "engine")] == ["engine.rrd"]


def test_a_restarted_service_appends_a_segment_instead_of_overwriting(tmp_path: Path) -> None:
    run = new_run_id()
    for k in range(3):
        with open_recording("robot", run, tmp_path, append=True) as rec:
            rec.set_time(iteration=k)
            rec.log("robot/marker", rr.Points3D([[float(k), 0.0, 0.0]]))
    names = [p.name for _, p in segments(tmp_path / run, "robot")]
    assert names == ["robot.rrd", "robot.1.rrd", "robot.2.rrd"]
    for k, name in enumerate(names):
        got = rows(tmp_path / run / name, "robot/marker", "Points3D:positions")
        assert got.iterations == [k]
    # Without append (a tool writing one file per run), the file is replaced as before.
    with open_recording("robot", run, tmp_path):
        pass
    assert len(segments(tmp_path / run, "robot")) == 3


def test_the_policy_comes_from_the_environment() -> None:
    assert SegmentPolicy.from_env({}) == SegmentPolicy(DEFAULT_SEGMENT_BYTES, DEFAULT_MAX_BYTES)
    got = SegmentPolicy.from_env({CAP_ENV: "100", SEGMENT_ENV: "2.5"})
    assert (got.max_bytes, got.segment_bytes) == (100 * MIB, int(2.5 * MIB))
    assert got.max_segments == 40


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ({CAP_ENV: "lots"}, "PBD_RECORDING_CAP_MB='lots': expected a size in MiB"),
        ({CAP_ENV: "0"}, "expected a positive size"),
        ({SEGMENT_ENV: "-3"}, "expected a positive size"),
        ({SEGMENT_ENV: "nan"}, "expected a positive size"),
        ({CAP_ENV: "10", SEGMENT_ENV: "64"}, "smaller than one segment"),
    ],
)
def test_bad_settings_are_refused_in_one_line(env: dict[str, str], message: str) -> None:
    with pytest.raises(PolicyError, match=message) as info:
        SegmentPolicy.from_env(env)
    assert "\n" not in str(info.value)


def test_only_the_newest_runs_are_kept_and_nothing_else_is_touched(tmp_path: Path) -> None:
    runs = [f"20261213T2223{k:02d}.000Z" for k in range(5)]
    for run in runs:
        (tmp_path / run).mkdir()
        (tmp_path / run / "engine.rrd").write_bytes(b"x")
    (tmp_path / "bench").mkdir()
    (tmp_path / "demos.sqlite").write_bytes(b"db")
    assert [p.name for p in prune_runs(tmp_path, 2)] == runs[:3]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["bench", "demos.sqlite", *runs[3:]]
    )
    assert prune_runs(tmp_path, 2) == []
    assert [p.name for p in prune_runs(tmp_path, 0)] == runs[3:]
