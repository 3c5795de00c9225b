"""Poses that survive the engine's quaternion renormalisation bit for bit.

The model divides every quaternion by its length (:func:`shared.engine.model.check_pose`). In
floating point that is not idempotent: about a third of unit quaternions move by an ulp when
normalised again, a few percent keep moving. A document that is read, written and read again
would then not hold the numbers it held the first time. So poses are brought to a *fixed point*
of the engine's normalisation, moving each quaternion component by at most 2 ulp (10⁻¹⁶, far below
anything physical), both when read (so the model holds what the file will say) and when written.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from shared.engine.model import check_pose

Array = NDArray[np.float64]

# Ulp offsets tried per quaternion component, nearest first; ±1 fixes all but ~0.2 % of the
# quaternions that need fixing, ±2 the rest in practice.
_OFFSETS = [
    steps
    for reach in (1, 2)
    for steps in itertools.product(range(-reach, reach + 1), repeat=4)
    if max(map(abs, steps)) == reach
]


def _moved(poses: Array) -> NDArray[np.bool_]:
    """Rows (…, 7) that the engine's renormalisation would change."""
    moved: NDArray[np.bool_] = np.any(check_pose(poses, "pose") != poses, axis=-1)
    return moved


def _nudge(values: Array, steps: int) -> Array:
    """``values`` moved by ``steps`` ulp (towards +inf when positive)."""
    result = values
    for _ in range(abs(steps)):
        result = np.nextafter(result, np.inf if steps > 0 else -np.inf)
    return result


def fixed_poses(poses: Array) -> Array:
    """``poses`` (…, 7) normalised the engine's way and moved to a fixed point of it.

    The input must already pass the engine's pose check. A quaternion for which no fixed point
    lies within 2 ulp (not seen in practice) is returned normalised, as the engine would.
    """
    result = check_pose(poses, "pose")
    rows = result.reshape(-1, 7)
    todo = np.flatnonzero(_moved(rows))
    for steps in _OFFSETS:
        if todo.size == 0:
            break
        trial = rows[todo].copy()
        for component, step in enumerate(steps):
            if step:
                trial[:, 3 + component] = _nudge(trial[:, 3 + component], step)
        fixed = ~_moved(trial)
        rows[todo[fixed]] = trial[fixed]
        todo = todo[~fixed]
    return result
