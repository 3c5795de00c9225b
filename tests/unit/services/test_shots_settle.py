"""``make shots``' waits and checks that need no viewer: a picture is kept once it stops
changing (a paint that times out is tried again), and a missing Vulkan driver is one line that
says what to install."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.launcher import shots


def test_the_picture_is_taken_once_two_in_a_row_agree() -> None:
    paints: list[bytes | Exception] = [b"loading", TimeoutError(), b"half", b"all", b"all", b"x"]
    calls = iter(paints)

    def take() -> bytes:
        item = next(calls)
        if isinstance(item, Exception):
            raise item
        return item

    assert shots.settled_screenshot(take, timeout_s=5.0) == b"all"
    assert next(calls) == b"x"  # it stopped at the first agreeing pair


def test_a_picture_that_never_settles_is_an_error() -> None:
    counter = iter(range(10**9))
    with pytest.raises(shots.ShotsError, match="did not settle within 0 s"):
        shots.settled_screenshot(lambda: str(next(counter)).encode(), timeout_s=0.05)


def test_no_vulkan_driver_says_what_to_install(tmp_path: Path) -> None:
    with pytest.raises(shots.ShotsError, match="apt-get install mesa-vulkan-drivers"):
        shots.vulkan_driver([tmp_path / "none", tmp_path])
    (tmp_path / "lvp_icd.x86_64.json").write_text("{}")
    assert shots.vulkan_driver([tmp_path]).name == "lvp_icd.x86_64.json"
