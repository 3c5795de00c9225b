"""``make up VIEWER=web`` seen in a browser: headless Chromium (software WebGL) opens the page the
launcher prints, Rerun's web viewer starts, connects to the live run and draws its scene (the
arm, the demonstration in green, the adapted trajectory in red). Skipped, saying so, where
there is no ``chromium``.

The browser draws with SwiftShader on the CPU beside the whole stack, so on two cores it takes
tens of seconds to start and falls behind the live stream (it shows the run's first seconds
first); the deadlines are for that, and nothing here measures its speed.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from headless_browser import Page, headless_page
from launched_stack import launched
from service_procs import wait_until

#: Until the viewer's WebAssembly has started (its DOM "Loading …" screen is gone) [s].
APP_TIMEOUT_S = 240.0
#: Until the scene view shows the run [s].
SCENE_TIMEOUT_S = 300.0
#: Where the blueprint puts the 3-D scene view in the window (fractions of width, height).
SCENE_BOX = (0.13, 0.53, 0.07, 0.78)
PAGE_LINE = re.compile(r"web viewer of the live run: (\S+)")


def _scene_colours(shot: Path) -> tuple[int, int, int]:
    """(distinct colours, green pixels, red pixels) of the scene view's part of a picture."""
    image = cv2.imread(str(shot), cv2.IMREAD_COLOR)
    assert image is not None, f"{shot} is not a PNG"
    h, w = image.shape[:2]
    x0, x1, y0, y1 = SCENE_BOX
    crop = image[int(y0 * h) : int(y1 * h), int(x0 * w) : int(x1 * w)].astype(np.int32)
    b, g, r = crop[..., 0], crop[..., 1], crop[..., 2]
    green = int(np.sum((g > 120) & (g > r + 50) & (g > b + 50)))
    red = int(np.sum((r > 150) & (r > g + 80) & (r > b + 80)))
    colours = len(np.unique(crop.reshape(-1, 3), axis=0))
    return colours, green, red


def _until_scene(page: Page, out: Path) -> tuple[Path, tuple[int, int, int]]:
    """Pictures every 5 s until the scene view shows the run; the last one and its colours."""
    taken: list[tuple[Path, tuple[int, int, int]]] = []

    def drawn() -> bool:
        shot = page.screenshot(out / f"web-{len(taken):03d}.png")
        taken.append((shot, _scene_colours(shot)))
        colours, green, red = taken[-1][1]
        return colours > 200 and green > 300 and red > 300

    wait_until(drawn, SCENE_TIMEOUT_S, "the web viewer's scene to show the run", poll_s=5.0)
    return taken[-1]


def test_the_web_viewer_of_make_up_draws_the_live_run(tmp_path: Path) -> None:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("no chromium here (apt-get install chromium)")
    with launched(tmp_path / "recordings", "--viewer", "web") as up:
        found = PAGE_LINE.search(up.output())
        assert found, up.output()[-2000:]
        url = found.group(1)
        assert url.startswith("http://127.0.0.1:9090/?url=rerun%2Bhttp")
        with headless_page(chromium, url) as page:
            canvas = "!!document.querySelector('canvas')"
            wait_until(
                lambda: "Loading" not in page.text() and bool(page.evaluate(canvas)),
                APP_TIMEOUT_S,
                "the web viewer's WebAssembly to start",
                poll_s=2.0,
            )
            shot, (colours, green, red) = _until_scene(page, tmp_path)
    print(f"web viewer: {shot} ({colours} colours, {green} green, {red} red pixels in the scene)")
