"""Loader for the RAIL learning-from-demonstration benchmark's ``.mat`` files.

RAIL (Rana et al., ICRA 2020) holds real kinesthetic demonstrations on a 7-DoF arm, one MATLAB v5
file per user and task (``REACHING/1.mat`` … ``10.mat``). The struct array ``datasetRaw`` has one
element per demonstration with the fields

- ``time`` (N,) [s], from 0, about 100 Hz;
- ``pos`` (N, 7) end-effector poses ``x y z qx qy qz qw`` [m] in the robot base frame;
- ``obj`` (M, 7) the object pose, same layout, constant over the demonstration. M is usually N but
  not always: the object stream was recorded separately (M = N ± 1 … N/10 in the public files).

(The files also carry ``dataset``, the benchmark's resampled positions without orientation, and
``preprocessParam``; they are not used.)

Each demonstration becomes a :class:`~shared.engine.model.Demonstration` named ``TASK/u<user>/d<k>``
(k counted from 1 in file order) with one reference, the object (id ``"object"``). The robot's
start pose — the other reference of the paper's Experiment 1 (IV-A) — is the first sample; the
engine takes it from there, so it is not added as a reference.

What the loader repairs, and what it refuses:

- quaternions are renormalised when within :data:`QUAT_NORM_TOLERANCE` of unit length, and their
  sign is made continuous (``q`` and ``−q`` are one rotation; the recorded stream flips between
  them, which would look like a 360° turn to anything that differences neighbours);
- anything else that does not fit the layout above (a missing variable or field, wrong shapes,
  NaN, time going back, an object that moves, a zero quaternion, fewer than 2 samples, a file that
  is not MATLAB v5) raises :class:`RailFormatError` naming the file and the field.

Demonstrations are grouped by object position (the benchmark uses two per task) by
:func:`group_by_object`.
"""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
from numpy.typing import ArrayLike, NDArray

from shared.engine.model import Demonstration, Reference
from shared.errors import PbdError

Array = NDArray[np.float64]

#: Bounding-sphere radius of the object [m]. RAIL gives no object sizes; 5 cm bounds the small
#: table-top objects of its reaching and pushing tasks, and sets d_max for the object (III-C).
DEFAULT_OBJECT_RADIUS = 0.05

#: Object positions closer than this [m] are one object position (the two RAIL positions of a task
#: are 0.3–0.5 m apart; within a position the public files repeat the same pose exactly).
DEFAULT_GROUP_THRESHOLD = 0.02

#: How far from unit length a stored quaternion may be before the file counts as malformed.
QUAT_NORM_TOLERANCE = 1e-2

#: How much the "constant" object pose may vary within a demonstration: position [m], angle [rad].
OBJECT_POSITION_TOLERANCE = 1e-3
OBJECT_ANGLE_TOLERANCE = np.deg2rad(1.0)

OBJECT_ID = "object"


class RailFormatError(PbdError, ValueError):
    """A RAIL ``.mat`` file not in the documented layout; the message names file and field."""


@dataclass(frozen=True)
class RailDemo:
    """One RAIL demonstration with where it came from.

    Attributes:
        demonstration: the trajectory and its object reference.
        task: task folder name, e.g. ``"REACHING"``.
        user: user number (the file's stem).
        index: position of the demonstration in the user's file, from 1.
        group: object-position group, from 0, numbered in order of first appearance among the
            demonstrations loaded together (see :func:`group_by_object`).
        object_pose: the object pose ``[x, y, z, qx, qy, qz, qw]`` (first sample of ``obj``).
        source: the file it was read from.
        sign_flips: sign jumps (``q`` to ``−q`` between neighbours) in the file's ``pos``
            quaternions; all are undone in ``demonstration``.
        repeats: samples whose pose repeats the previous sample exactly, counted in the file
            (the pose stream is slower than the 100 Hz clock); dropped if ``drop_repeats`` was set.
    """

    demonstration: Demonstration
    task: str
    user: int
    index: int
    group: int
    object_pose: Array
    source: Path
    sign_flips: int
    repeats: int

    @property
    def name(self) -> str:
        """The demonstration's name, ``TASK/u<user>/d<index>``."""
        return self.demonstration.name


def continuous_quaternions(q: ArrayLike) -> tuple[Array, int]:
    """Flip quaternion signs so that neighbours have a non-negative dot product.

    Returns the corrected (n, 4) quaternions (first one unchanged) and the number of sign jumps in
    the input (neighbours with a negative dot product).
    Each sample keeps its sign relative to the previous *corrected* one, hence the running product.
    """
    arr = np.array(q, dtype=np.float64)
    if arr.shape[0] < 2:
        return arr, 0
    flip = np.sum(arr[1:] * arr[:-1], axis=1) < 0.0
    sign = np.concatenate(([1.0], np.cumprod(np.where(flip, -1.0, 1.0))))
    return arr * sign[:, None], int(np.count_nonzero(flip))


def group_by_object(positions: ArrayLike, threshold: float = DEFAULT_GROUP_THRESHOLD) -> list[int]:
    """Cluster object positions [m] into object-position groups.

    Each position joins the first group whose first member is within ``threshold`` [m], or starts
    a new group. Groups are numbered from 0 in order of first appearance, so the result depends
    only on the order of the input (files are read in user order, demonstrations in file order).
    """
    pts = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    leaders: list[Array] = []
    groups: list[int] = []
    for p in pts:
        for g, leader in enumerate(leaders):
            if np.linalg.norm(p - leader) <= threshold:
                groups.append(g)
                break
        else:
            groups.append(len(leaders))
            leaders.append(p)
    return groups


def object_groups(demos: Sequence[RailDemo]) -> dict[int, list[RailDemo]]:
    """The demonstrations by object-position group."""
    out: dict[int, list[RailDemo]] = defaultdict(list)
    for demo in demos:
        out[demo.group].append(demo)
    return dict(out)


def _fail(path: Path, where: str, problem: str) -> RailFormatError:
    return RailFormatError(f"{path}: {where}: {problem}")


def _field(path: Path, element: Any, k: int, name: str) -> Array:
    where = f"datasetRaw[{k}].{name}"
    if name not in getattr(element, "_fieldnames", ()):
        have = ", ".join(getattr(element, "_fieldnames", ())) or "none"
        raise _fail(path, where, f"field missing (fields present: {have})")
    try:
        arr = np.asarray(getattr(element, name), dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise _fail(path, where, f"not a numeric array ({exc})") from exc
    if not np.all(np.isfinite(arr)):
        raise _fail(path, where, "contains NaN or infinite numbers")
    return arr


def _poses(path: Path, where: str, arr: Array, n: int | None) -> Array:
    """An (n, 7) pose array with unit quaternions (any n ≥ 1 if ``n`` is None), else an error."""
    if arr.ndim != 2 or arr.shape[1] != 7 or (n is not None and arr.shape[0] != n) or not arr.size:
        rows = "M" if n is None else str(n)
        raise _fail(path, where, f"expected shape ({rows}, 7) [x y z qx qy qz qw], got {arr.shape}")
    out = arr.copy()
    norm = np.linalg.norm(out[:, 3:], axis=1)
    bad = np.abs(norm - 1.0) > QUAT_NORM_TOLERANCE
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise _fail(path, where, f"quaternion at sample {i} has length {norm[i]:.6g}, not 1")
    out[:, 3:] /= norm[:, None]
    return out


def _read_mat(path: Path) -> Any:
    try:
        contents = scipy.io.loadmat(path, squeeze_me=False, struct_as_record=False)
    except NotImplementedError as exc:  # scipy's answer to MATLAB v7.3 (HDF5) files
        raise _fail(path, "file", f"not a MATLAB v5 file ({exc})") from exc
    except (OSError, ValueError, TypeError) as exc:
        raise _fail(path, "file", f"cannot be read as a .mat file ({exc})") from exc
    if "datasetRaw" not in contents:
        have = ", ".join(k for k in contents if not k.startswith("__")) or "none"
        raise _fail(path, "datasetRaw", f"variable missing (variables present: {have})")
    raw = contents["datasetRaw"]
    if not isinstance(raw, np.ndarray) or raw.dtype != object or raw.size == 0:
        raise _fail(path, "datasetRaw", "expected a non-empty struct array")
    return raw.reshape(-1)


def _user_from_stem(path: Path) -> int:
    if not re.fullmatch(r"\d+", path.stem):
        raise _fail(path, "file name", "RAIL files are named <user number>.mat")
    return int(path.stem)


def load_user_file(
    path: Path,
    task: str | None = None,
    user: int | None = None,
    *,
    object_radius: float = DEFAULT_OBJECT_RADIUS,
    group_threshold: float = DEFAULT_GROUP_THRESHOLD,
    drop_repeats: bool = False,
) -> list[RailDemo]:
    """Load the demonstrations of one user's file.

    Args:
        path: the ``.mat`` file.
        task: task name used in the demonstration names; default the file's folder name.
        user: user number; default the file's stem (``3.mat`` → 3).
        object_radius: bounding-sphere radius of the object reference [m].
        group_threshold: object positions closer than this [m] share a group (within this file;
            :func:`load_task` regroups across all users).
        drop_repeats: remove samples whose pose repeats the previous one exactly (the paper's
            "remove neighboring samples with zero distance", IV-A). Off by default: the loader
            returns the file as recorded and leaves filtering to the engine's preprocessing.

    Raises:
        RailFormatError: the file does not have the documented layout.
    """
    path = Path(path)
    task = path.parent.name if task is None else task
    user = _user_from_stem(path) if user is None else user
    demos: list[RailDemo] = []
    for k, element in enumerate(_read_mat(path)):
        demos.append(_demo(path, element, k, task, user, object_radius, drop_repeats=drop_repeats))
    groups = group_by_object([d.object_pose[:3] for d in demos], group_threshold)
    return [replace(d, group=g) for d, g in zip(demos, groups, strict=True)]


def _demo(
    path: Path,
    element: Any,
    k: int,
    task: str,
    user: int,
    object_radius: float,
    *,
    drop_repeats: bool,
) -> RailDemo:
    time = _field(path, element, k, "time")
    if time.ndim == 2 and 1 in time.shape:
        time = time.reshape(-1)  # MATLAB stores vectors as (N, 1) or (1, N)
    if time.ndim != 1:
        raise _fail(path, f"datasetRaw[{k}].time", f"expected a vector, got shape {time.shape}")
    n = time.shape[0]
    if n < 2:
        raise _fail(path, f"datasetRaw[{k}].time", f"needs at least 2 samples, has {n}")
    back = np.flatnonzero(np.diff(time) < 0.0)
    if back.size:
        raise _fail(path, f"datasetRaw[{k}].time", f"goes back in time at sample {back[0] + 1}")
    raw_pos = _field(path, element, k, "pos")
    pos = _poses(path, f"datasetRaw[{k}].pos", raw_pos, n)
    # The object pose is its own stream: its row count differs from ``time``'s in half the files
    # (by one row, or 10× fewer rows). Only its constancy matters.
    obj = _poses(path, f"datasetRaw[{k}].obj", _field(path, element, k, "obj"), None)

    moved = float(np.max(np.linalg.norm(obj[:, :3] - obj[0, :3], axis=1)))
    turned = float(np.max(2.0 * np.arccos(np.clip(np.abs(obj[:, 3:] @ obj[0, 3:]), 0.0, 1.0))))
    if moved > OBJECT_POSITION_TOLERANCE or turned > OBJECT_ANGLE_TOLERANCE:
        raise _fail(
            path,
            f"datasetRaw[{k}].obj",
            f"object must be constant, moves {moved * 1e3:.1f} mm, turns {np.rad2deg(turned):.1f}°",
        )

    pos[:, 3:], flips = continuous_quaternions(pos[:, 3:])
    repeated = np.concatenate(([False], np.all(raw_pos[1:] == raw_pos[:-1], axis=1)))
    keep = ~repeated if drop_repeats else np.ones(n, dtype=bool)
    if np.count_nonzero(keep) < 2:
        raise _fail(path, f"datasetRaw[{k}].pos", "fewer than 2 distinct poses")

    name = f"{task}/u{user}/d{k + 1}"
    reference = Reference(OBJECT_ID, obj[0], object_radius)
    demonstration = Demonstration(
        name=name, times=time[keep], poses=pos[keep], references=(reference,)
    )
    return RailDemo(
        demonstration=demonstration,
        task=task,
        user=user,
        index=k + 1,
        group=-1,
        object_pose=reference.pose,
        source=path,
        sign_flips=flips,
        repeats=int(np.count_nonzero(repeated)),
    )


def load_task(
    folder: Path,
    task: str,
    *,
    object_radius: float = DEFAULT_OBJECT_RADIUS,
    group_threshold: float = DEFAULT_GROUP_THRESHOLD,
    drop_repeats: bool = False,
) -> list[RailDemo]:
    """Load every user's demonstrations of ``task`` from ``folder/task/<user>.mat``.

    Users are read in numerical order (``2.mat`` before ``10.mat``), demonstrations in file
    order; object-position groups are assigned across all of them. Options as
    :func:`load_user_file`.

    Raises:
        FileNotFoundError: no ``.mat`` files in ``folder/task``.
        RailFormatError: a file does not have the documented layout.
    """
    task_dir = Path(folder) / task
    files = sorted(task_dir.glob("*.mat"), key=lambda p: (_user_from_stem(p), p.name))
    if not files:
        raise FileNotFoundError(f"{task_dir}: no RAIL .mat files (expected <user>.mat)")
    demos: list[RailDemo] = []
    for path in files:
        demos.extend(
            load_user_file(
                path,
                task,
                object_radius=object_radius,
                group_threshold=group_threshold,
                drop_repeats=drop_repeats,
            )
        )
    groups = group_by_object([d.object_pose[:3] for d in demos], group_threshold)
    return [replace(d, group=g) for d, g in zip(demos, groups, strict=True)]
