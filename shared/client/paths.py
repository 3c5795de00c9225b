"""Paths for guiding the simulated arm: a CSV table ``t,x,y,z,qx,qy,qz,qw[,gripper]``.

Seconds, metres, an xyzw quaternion in the robot base frame, the gripper opening in metres; an
empty gripper cell keeps the opening. Bad input raises :class:`~shared.formats.FormatError`
naming the file, the line and the column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from shared.contract.fields import InvalidMessage
from shared.contract.messages import DemonstrationMsg
from shared.formats import POSE_COLUMNS, FormatError
from shared.formats.json_io import read_text


def _cell(row: dict[str, str], column: str, source: str, line: int) -> float:
    text = (row.get(column) or "").strip()
    if column == "gripper" and not text:
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise FormatError(source, f"line {line}, {column}", f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise FormatError(source, f"line {line}, {column}", f"{text!r} is not finite")
    return value


def read_path(path: str) -> DemonstrationMsg:
    """The path as a demonstration without references (name: the file's stem)."""
    reader = csv.DictReader(read_text(path).splitlines())
    columns = [c.strip() for c in reader.fieldnames or []]
    missing = [c for c in POSE_COLUMNS if c not in columns]
    if missing:
        raise FormatError(path, "line 1", f"missing column(s) {missing} (t,x,y,z,qx,qy,qz,qw)")
    reader.fieldnames = columns
    has_gripper = "gripper" in columns
    rows = [
        [_cell(row, c, path, i + 2) for c in (*POSE_COLUMNS, *(("gripper",) * has_gripper))]
        for i, row in enumerate(reader)
        if any((v or "").strip() for v in row.values() if isinstance(v, str))
    ]
    if not rows:
        raise FormatError(path, "rows", "no samples")
    table = np.array(rows, dtype=np.float64)
    try:
        return DemonstrationMsg(
            name=Path(path).stem,
            times=table[:, 0],
            poses=table[:, 1:8],
            gripper=table[:, 8] if has_gripper else None,
        )
    except InvalidMessage as exc:
        raise FormatError(path, "rows", str(exc)) from None
