"""``python -m services.launcher.shots [--run ID] [--out DIR] [--views NAME…] [FILE.rrd…]``
(``make shots``): the views of a recorded run (or of the files given) as PNG files, without a
display.

Rerun's own viewer renders them: it is started headless (``ViewerClient.spawn(headless=True)``,
rendering off-screen through Vulkan; on a machine without a GPU, Mesa's software driver
llvmpipe from Debian's ``mesa-vulkan-drivers``: ``make shots-deps``), opens every file of the
run with the layout of :func:`shared.recording.default_blueprint` (panels folded away), moves
the time cursor to the run's end and saves each named view (:data:`VIEW_NAMES`) and the whole
window (``run.png``). No X server is needed: the headless viewer paints into its own buffer.

A picture is taken only once the data has loaded: the viewer loads a file's index first and
its chunks as a view asks for them, so each view is painted until two pictures in a row are the
same (:func:`settled_screenshot`). What a view reports as an error (an entity it cannot show) is
printed, one line per error; the exit status is then 1. Anything missing (no run, no files, no
Vulkan driver, no ``rerun``) is one line on stderr and status 1.
"""

from __future__ import annotations

import functools
import os
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from rerun.experimental import ViewerClient, ViewerState

from shared.errors import PbdError
from shared.recording.blueprint import VIEW_NAMES
from shared.recording.paths import SOURCE_TIME

from .replay import ReplayError, rerun_executable, rrd_files, run_folder, run_parser

NAME = "shots"
#: Where Debian's Mesa puts its Vulkan drivers' manifests (lavapipe: ``lvp_icd.*.json``).
VULKAN_ICD_DIRS = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))
#: Longest wait for the viewer to load the files and for one view's picture to settle [s].
LOAD_TIMEOUT_S = 120.0
#: Longest side of a saved picture [px] (the headless viewer paints 1920×1080).
MAX_SIZE_PX = 1600


class ShotsError(PbdError):
    """Why the pictures cannot be taken; the text is the one line shown."""


@dataclass(frozen=True)
class Shot:
    """One saved picture: the view's name, the file, and the errors the view reported."""

    name: str
    path: Path
    errors: tuple[str, ...]


def vulkan_driver(dirs: Sequence[Path] = VULKAN_ICD_DIRS) -> Path:
    """A Vulkan driver manifest, or :class:`ShotsError` saying what to install."""
    for folder in dirs:
        found = sorted(folder.glob("*.json")) if folder.is_dir() else []
        if found:
            return found[0]
    raise ShotsError(
        "no Vulkan driver for the headless viewer: make shots-deps "
        "(apt-get install mesa-vulkan-drivers, the software driver llvmpipe)"
    )


def free_port() -> int:
    """A free TCP port on loopback for the viewer's gRPC server."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def settled_screenshot(take: Callable[[], bytes], timeout_s: float = LOAD_TIMEOUT_S) -> bytes:
    """Paint until two pictures in a row are equal (the data the view needs has arrived).

    A paint that times out (the viewer gives itself 15 s; software rendering on a busy machine
    can take longer) is tried again until ``timeout_s`` [s] have passed.
    """
    deadline = time.monotonic() + timeout_s
    last = b""
    while time.monotonic() < deadline:
        try:
            picture = take()
        except TimeoutError:
            continue
        if picture and picture == last:
            return picture
        last = picture
    raise ShotsError(f"the viewer's picture did not settle within {timeout_s:.0f} s")


def take_shots(
    files: Sequence[Path],
    out: Path,
    executable: Path,
    names: Sequence[str] = VIEW_NAMES,
) -> list[Shot]:
    """Open ``files`` in a headless viewer and save the views ``names`` (and ``run.png``)."""
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pbd-shots-") as tmp:
        os.environ.setdefault("XDG_RUNTIME_DIR", tmp)  # the viewer warns without one
        viewer = ViewerClient.spawn(
            headless=True, port=free_port(), executable_path=str(executable)
        )
        try:
            viewer.open([str(f) for f in files])
            state = loaded(viewer)
            show_end(viewer, state)
            return save_views(viewer, out, names)
        finally:
            viewer.quit()


def loaded(viewer: ViewerClient, timeout_s: float = LOAD_TIMEOUT_S) -> ViewerState:
    """The viewer's state once nothing is loading and every recording has a timeline."""
    deadline = time.monotonic() + timeout_s
    while True:
        state = viewer.get_state()
        if not state.loading and state.recordings and all(r.timelines for r in state.recordings):
            return state
        if time.monotonic() > deadline:
            raise ShotsError(f"the viewer had not loaded the run after {timeout_s:.0f} s")
        time.sleep(0.2)


#: The viewer's panels, folded away for the pictures (the views alone).
HIDDEN_PANELS = {
    "/blueprint_panel": {"PanelBlueprint": {"state": "Hidden"}},
    "/selection_panel": {"PanelBlueprint": {"state": "Hidden"}},
    "/top_panel": {"PanelBlueprint": {"state": "Hidden"}},
}


def show_end(viewer: ViewerClient, state: ViewerState) -> None:
    """Fold the panels of each recording's layout (the one its files carry:
    :func:`shared.recording.default_blueprint`) away and put its time cursor at its end."""
    for recording in state.recordings:  # the files of a run are one recording
        layout = viewer.get_blueprint(store_id=recording.store_id).blueprint
        layout.update(HIDDEN_PANELS)
        panel = layout.setdefault("/time_panel", {}).setdefault("TimePanelBlueprint", {})
        panel["state"] = "Hidden"
        viewer.set_blueprint(layout, store_id=recording.store_id)
        ends = [t.end for t in recording.timelines if t.name == SOURCE_TIME and t.end]
        if ends:
            seconds = ends[0] / 1e9  # the viewer reports timestamps in [ns]
            viewer.set_time(
                SOURCE_TIME, timestamp=seconds, play_state="paused", recording=recording.store_id
            )


def save_views(viewer: ViewerClient, out: Path, names: Sequence[str]) -> list[Shot]:
    """Save the whole window (``run.png``) and each view of ``names`` once settled, with the
    errors each view reports; a name the layout lacks (an older run's) is one error."""
    views = {v.name: v for v in viewer.get_state().views}
    if not views:
        raise ShotsError("the viewer shows no views of the run")
    whole = settled_screenshot(lambda: viewer.take_screenshot(max_size=MAX_SIZE_PX))
    (out / "run.png").write_bytes(whole)
    for name in (n for n in names if n in views):
        view_id = views[name].view_id
        picture = settled_screenshot(
            functools.partial(viewer.take_screenshot, view_id, max_size=MAX_SIZE_PX)
        )
        (out / f"{name}.png").write_bytes(picture)
    reports = {v.name: v.reports for v in viewer.get_state().views}
    shots = []
    for name in names:
        if name not in views:
            errors: tuple[str, ...] = (f"not in this run's layout (views: {sorted(views)})",)
        else:
            errors = tuple(r.summary for r in reports.get(name, []) if r.severity == "error")
        shots.append(Shot(name, out / f"{name}.png", errors))
    return shots


def main(argv: list[str] | None = None) -> int:
    """Save the run's views; 0 when every view rendered without an error."""
    parser = run_parser(
        "python -m services.launcher.shots",
        "Render the views of a recorded run to PNG files, without a display.",
    )
    parser.add_argument("--out", type=Path, help="the folder of the PNGs (default: RUN/shots)")
    parser.add_argument(
        "--views", nargs="+", default=VIEW_NAMES, metavar="NAME", help=f"default: {VIEW_NAMES}"
    )
    parser.add_argument("files", nargs="*", type=Path, help=".rrd files instead of a run")
    args = parser.parse_args(argv)
    try:
        if args.files:
            files, out = args.files, args.out or args.files[0].parent / "shots"
            for path in files:
                if not path.is_file():
                    raise ShotsError(f"{path}: no such file")
        else:
            folder = run_folder(args.recordings, args.run)
            files, out = rrd_files(folder), args.out or folder / "shots"
        executable = rerun_executable(args.rerun)
        vulkan_driver()
        shots = take_shots(files, out, executable, args.views)
    except (ReplayError, ShotsError) as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 1
    status = 0
    for shot in shots:
        print(f"{NAME}: {shot.name:<9} {shot.path}")
        for error in shot.errors:
            print(f"{NAME}: {shot.name}: the view reports: {error}", file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    raise SystemExit(main())
