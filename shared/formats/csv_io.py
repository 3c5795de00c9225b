"""CSV import: a trajectory table plus a JSON file of the references seen while recording.

The table has a header naming its columns, in any order: ``t,x,y,z,qx,qy,qz,qw`` (seconds,
metres, an xyzw quaternion, robot base frame) and optionally ``gripper``, whose empty cells mean
"no gripper value here". The references file is ``{"references": [{"id", "pose", "radius"}]}``
(docs/formats.md).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from shared.conventions import first_off_unit, quaternion_norms
from shared.engine.model import Demonstration, Reference

from .errors import FormatError, engine_errors
from .json_io import load_json, read_text
from .references import parse_references
from .values import Node

POSE_COLUMNS = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
OPTIONAL_COLUMNS = ("gripper",)
_ALL_COLUMNS = POSE_COLUMNS + OPTIONAL_COLUMNS


def read_references(path: str | Path) -> tuple[Reference, ...]:
    """The references of a references file ``{"references": [...]}``."""
    source = str(path)
    root = Node(load_json(path), source)
    if "format" in root.mapping():
        raise FormatError(
            source, "format", 'a references file has no format tag: {"references": [...]}'
        )
    root.only_keys(("references",))
    return tuple(parse_references(root.field("references")))


def _header(row: list[str], source: str) -> list[str]:
    columns = [cell.strip() for cell in row]
    expected = ",".join(POSE_COLUMNS) + "[,gripper]"
    for index, name in enumerate(columns):
        if name not in _ALL_COLUMNS:
            raise FormatError(source, "line 1", f"unknown column {name!r} (expected {expected})")
        if name in columns[:index]:
            raise FormatError(source, "line 1", f"column {name!r} appears twice")
    for name in POSE_COLUMNS:
        if name not in columns:
            raise FormatError(source, "line 1", f"missing column {name!r} (expected {expected})")
    return columns


def _number(cell: str, source: str, field: str) -> float:
    text = cell.strip()
    if not text:
        raise FormatError(source, field, "empty")
    try:
        value = float(text)
    except ValueError:
        raise FormatError(source, field, f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise FormatError(source, field, f"{text!r} is not a finite number")
    return value


def read_csv_demonstration(
    path: str | Path, references_path: str | Path, name: str | None = None
) -> Demonstration:
    """A demonstration from the trajectory CSV at ``path`` and the references file.

    ``name`` defaults to the CSV file's stem (``pick.csv`` → ``pick``).
    """
    source = str(path)
    references = read_references(references_path)
    reader = csv.reader(io.StringIO(read_text(path), newline=""))
    times: list[float] = []
    poses: list[list[float]] = []
    gripper: list[float] = []
    try:
        first = next(reader, None)
        if first is None:
            raise FormatError(source, "line 1", "empty file; expected a header line")
        columns = _header(first, source)
        for row in reader:
            line = reader.line_num
            if not any(cell.strip() for cell in row):
                continue  # blank lines, e.g. a trailing one, carry nothing
            if len(row) != len(columns):
                raise FormatError(
                    source, f"line {line}", f"{len(row)} values for {len(columns)} columns"
                )
            cells = dict(zip(columns, row, strict=True))
            values = [_number(cells[c], source, f"line {line}, {c}") for c in POSE_COLUMNS]
            if times and values[0] < times[-1]:
                raise FormatError(
                    source,
                    f"line {line}, t",
                    f"{values[0]!r} s is before the previous row's {times[-1]!r} s "
                    "(t must not decrease)",
                )
            length = quaternion_norms(np.array(values[1:], dtype=np.float64))
            if first_off_unit(length) is not None:
                raise FormatError(
                    source,
                    f"line {line}, qx..qw",
                    f"quaternion length {float(length):.6g} is not 1",
                )
            g = cells.get("gripper", "")
            gripper.append(_number(g, source, f"line {line}, gripper") if g.strip() else math.nan)
            times.append(values[0])
            poses.append(values[1:])
    except csv.Error as exc:
        raise FormatError(source, f"line {reader.line_num}", f"invalid CSV: {exc}") from exc
    if len(times) < 2:
        raise FormatError(source, "rows", f"needs at least 2 samples, has {len(times)}")
    has_gripper = not all(math.isnan(g) for g in gripper)
    with engine_errors(source):
        return Demonstration(
            name=Path(path).stem if name is None else name,
            times=np.array(times, dtype=np.float64),
            poses=np.array(poses, dtype=np.float64),
            references=references,
            gripper=np.array(gripper, dtype=np.float64) if has_gripper else None,
        )
