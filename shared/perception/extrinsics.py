"""The camera's pose in the robot base frame (its extrinsics), from the command line or a file.

Accepted forms:

- seven numbers ``x,y,z,qx,qy,qz,qw`` (commas or spaces) [m, xyzw];
- a YAML or JSON file holding either such a list or a mapping with the key ``pose`` (a
  hand–eye calibration tool's output can be pasted in that way).

The pose is ``pose_base_camera``: the OpenCV camera frame (x right, y down, z forward) in the base
frame. Without extrinsics the pipeline reports poses in the camera frame (identity).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from shared.conventions import PoseError, check_pose

from .errors import PerceptionError
from .frames import Array
from .yamlfile import read_yaml

#: The identity pose: base frame = camera frame.
IDENTITY = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def pose_value(value: Any, source: str, field: str | None) -> Array:
    """A parsed YAML/JSON value as a pose, or a :class:`PerceptionError` naming ``field``."""
    if not isinstance(value, list | tuple) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        raise PerceptionError(source, field, "a pose is 7 numbers [x, y, z, qx, qy, qz, qw]")
    if len(value) != 7:
        raise PerceptionError(
            source, field, f"a pose is 7 numbers [x, y, z, qx, qy, qz, qw], got {len(value)}"
        )
    try:
        return check_pose(value, "pose")
    except PoseError as exc:
        raise PerceptionError(source, field, str(exc).removeprefix("pose: ")) from exc


def parse_pose_text(text: str, source: str = "--extrinsics") -> Array:
    """Seven numbers separated by commas and/or spaces."""
    parts = text.replace(",", " ").split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise PerceptionError(source, None, f"{text!r} is not 7 numbers or a file") from None
    return pose_value(values, source, None)


def read_extrinsics_file(path: str | Path) -> Array:
    """The pose stored in a YAML/JSON file (a list, or a mapping with ``pose``)."""
    source = str(path)
    doc = read_yaml(path)
    if isinstance(doc, dict):
        if "pose" not in doc:
            raise PerceptionError(source, "pose", "missing (the camera pose in the base frame)")
        return pose_value(doc["pose"], source, "pose")
    return pose_value(doc, source, None)


def parse_extrinsics(argument: str | None) -> Array:
    """``--extrinsics``: a pose as text, or the name of a file holding it; None → identity."""
    if argument is None:
        return IDENTITY.copy()
    if Path(argument).exists():
        return read_extrinsics_file(argument)
    first = argument.replace(",", " ").split()[:1]
    looks_numeric = bool(first) and first[0].lstrip("+-").replace(".", "", 1)[:1].isdigit()
    if not looks_numeric:
        raise PerceptionError(argument, "file", "no such file (nor 7 numbers)")
    return parse_pose_text(argument)
