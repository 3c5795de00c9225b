"""The recording options every recording service takes on its command line."""

from __future__ import annotations

import argparse
from pathlib import Path

from .recorder import is_run_id


def add_recording_arguments(
    parser: argparse.ArgumentParser, service: str, recordings: Path
) -> None:
    """``--run-id``, ``--recordings`` and ``--viewer`` (the launcher passes all three)."""
    parser.add_argument(
        "--run-id",
        help=f"record into this run (recordings/<run-id>/{service}.rrd; the launcher makes one "
        "per make up); default: no recording",
    )
    parser.add_argument(
        "--recordings",
        type=Path,
        default=recordings,
        metavar="DIR",
        help="root folder of the recordings (default: recordings)",
    )
    parser.add_argument(
        "--viewer",
        default="",
        metavar="HOST:PORT",
        help="also stream to a live Rerun viewer there, if one listens (empty: file only)",
    )


def check_run_id(parser: argparse.ArgumentParser, run_id: str | None) -> None:
    """Refuse a run id that ``latest_run`` (and so ``make replay``) could never find.

    The recorder takes any folder name; the launcher's ids sort by time, which ``latest_run``
    relies on, so anything else is refused here rather than silently unfindable.
    """
    if run_id is not None and not is_run_id(run_id):
        parser.error(f"--run-id {run_id!r}: expected an id like 20261213T222300.123Z")
