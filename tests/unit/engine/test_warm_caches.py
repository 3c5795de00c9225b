"""``python -m shared.engine.warm`` drops the cache entries that outlive an edit of a callee."""

from __future__ import annotations

import os
from pathlib import Path
from types import ModuleType

import pytest

from shared.engine import warm


def test_entries_older_than_a_callee_are_dropped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(warm, "_cache_dir", lambda module: tmp_path)
    stale = [tmp_path / f"solve_fast._solve-600.py311.{end}" for end in ("nbi", "0.nbc")]
    fresh = [tmp_path / "fast._rk4-10.py311.nbi", tmp_path / "band.lu-5.py311.nbi"]
    for path in (*stale, *fresh):
        path.write_bytes(b"")
    # solve_fast's entry predates every kernel source; the others are newer than theirs.
    os.utime(stale[0], (0.0, 0.0))
    os.utime(stale[1], (0.0, 0.0))
    removed = warm.drop_stale_caches()
    assert sorted(removed) == sorted(stale)
    assert all(not p.exists() for p in stale) and all(p.exists() for p in fresh)


def test_no_cache_directory_drops_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    def none(module: ModuleType) -> None:
        return None

    monkeypatch.setattr(warm, "_cache_dir", none)
    assert warm.drop_stale_caches() == []
