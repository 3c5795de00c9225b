"""``python -m services.launcher.replay [--run ID] [--recordings DIR]`` (``make replay``).

Opens every ``.rrd`` of one run (the newest by default) in the Rerun viewer: the files share the
run's recording id, so the viewer shows them as one recording. Everything that can go wrong
before the viewer starts (no recordings, no such run, no display, no ``rerun`` executable) is
one line on stderr and exit status 1, not a traceback.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

from shared.errors import PbdError
from shared.recording import latest_run
from shared.recording.recorder import DEFAULT_ROOT, is_run_id

NAME = "replay"


class ReplayError(PbdError):
    """Why the viewer cannot be opened; the text is the one line shown."""


def run_folder(root: Path, run: str | None) -> Path:
    """The folder of run ``run`` under ``root`` (None: the newest run)."""
    if run is None:
        folder = latest_run(root)
        if folder is None:
            raise ReplayError(f"no recorded runs in {root}/ yet: run make up first")
        return folder
    folder = root / run
    if not folder.is_dir():
        runs = sorted(p.name for p in root.glob("*") if p.is_dir() and is_run_id(p.name))
        newest = f"; the newest is {runs[-1]}" if runs else ""
        raise ReplayError(f"no run {run!r} in {root}/{newest}")
    return folder


def rrd_files(folder: Path) -> list[Path]:
    """The run's recordings, one per service, in name order."""
    files = sorted(folder.glob("*.rrd"))
    if not files:
        raise ReplayError(f"{folder}/ has no .rrd files (was it recorded with RERUN=off?)")
    return files


def has_display(env: Mapping[str, str], platform: str = sys.platform) -> bool:
    """Whether a viewer window can open: on Linux only with an X11 or Wayland display."""
    if not platform.startswith("linux"):
        return True  # macOS and Windows always have a window system
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def rerun_executable(explicit: Path | None = None) -> Path:
    """The viewer: ``explicit``, else the venv's ``rerun`` (beside this Python), else PATH's."""
    if explicit is not None:
        candidates = [explicit]
    else:
        found = shutil.which("rerun")
        candidates = [Path(sys.executable).parent / "rerun", *([Path(found)] if found else [])]
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise ReplayError("no rerun executable (it comes with rerun-sdk): run make venv")


def run_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """The options of a command on one recorded run: ``--run``, ``--recordings``, ``--rerun``."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--run", help="the run id (default: the newest run)")
    parser.add_argument("--recordings", type=Path, default=DEFAULT_ROOT, metavar="DIR")
    parser.add_argument("--rerun", type=Path, help="the viewer executable (default: .venv's)")
    return parser


def main(argv: list[str] | None = None, env: Mapping[str, str] | None = None) -> int:
    """Open the run in the viewer; returns the viewer's exit status, or 1 if it cannot start."""
    parser = run_parser(
        "python -m services.launcher.replay",
        "Open a recorded run (all its services, as one recording) in the Rerun viewer.",
    )
    args = parser.parse_args(argv)
    env = os.environ if env is None else env
    try:
        folder = run_folder(args.recordings, args.run)
        files = rrd_files(folder)
        shown = " ".join(str(f) for f in files)
        if not has_display(env):
            raise ReplayError(
                f"no display (DISPLAY and WAYLAND_DISPLAY are unset), so no viewer window; "
                f"open the run where there is one: rerun {shown}"
            )
        viewer = rerun_executable(args.rerun)
    except ReplayError as exc:
        print(f"{NAME}: {exc}", file=sys.stderr)
        return 1
    print(f"{NAME}: run {folder.name}: {', '.join(f.name for f in files)}", flush=True)
    try:
        return subprocess.run(
            [str(viewer), *map(str, files)], env=dict(env), check=False
        ).returncode
    except KeyboardInterrupt:  # Ctrl-C closes the viewer; no traceback for that
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
