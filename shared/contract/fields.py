"""Field checks of every message: each returns the clean value or raises :class:`InvalidMessage`.

Every check takes the field's path (``"references[2].pose"``) so that an error names exactly which
value was wrong, whether the message was built in this process or decoded from another one.
Arrays are copied, converted to the field's dtype and made read-only: a message is a value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
T = TypeVar("T")

#: How far from unit length a quaternion may be before it is refused [-] (the engine's tolerance).
QUAT_TOLERANCE = 1e-3

# Quaternion length error [-] above which a quaternion is rescaled to unit length.
_RENORMALISE_ABOVE = 1e-12

#: Most samples a trajectory may have (≈ 2.8 h at 100 Hz); bounds memory on decode.
MAX_SAMPLES = 1_000_000

#: Longest string field, in characters (names, ids, states, messages).
MAX_STRING = 4096


class InvalidMessage(ValueError):
    """A message field holds a value the contract does not allow; the text names the field."""


def text(value: Any, path: str, *, allow_empty: bool = False) -> str:
    """A string of at most :data:`MAX_STRING` characters (non-empty unless ``allow_empty``)."""
    if not isinstance(value, str):
        raise InvalidMessage(f"{path}: expected a string, got {type(value).__name__}")
    if not value and not allow_empty:
        raise InvalidMessage(f"{path}: must not be empty")
    if len(value) > MAX_STRING:
        raise InvalidMessage(f"{path}: {len(value)} characters, at most {MAX_STRING} allowed")
    return value


def real(value: Any, path: str, *, minimum: float | None = None) -> float:
    """A finite float (ints accepted), optionally ``≥ minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InvalidMessage(f"{path}: expected a number, got {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise InvalidMessage(f"{path}: must be finite, got {number}")
    if minimum is not None and number < minimum:
        raise InvalidMessage(f"{path}: must be ≥ {minimum}, got {number}")
    return number


def integer(value: Any, path: str, *, minimum: int = 0) -> int:
    """An int ``≥ minimum`` (bools refused: they are a different field type on the wire)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidMessage(f"{path}: expected an integer, got {type(value).__name__}")
    number = int(value)
    if number < minimum:
        raise InvalidMessage(f"{path}: must be ≥ {minimum}, got {number}")
    return number


def flag(value: Any, path: str) -> bool:
    """A bool (numpy bools accepted)."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidMessage(f"{path}: expected true or false, got {type(value).__name__}")
    return bool(value)


def array(
    value: Any, path: str, shape: tuple[int | None, ...], *, allow_nan: bool = False
) -> Array:
    """A read-only float64 array of ``shape`` (``None`` = any length ≤ :data:`MAX_SAMPLES`).

    Values must be finite; ``allow_nan`` admits NaN (used where NaN means "no value", e.g. a
    gripper sample) but never infinity.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidMessage(f"{path}: not an array of numbers ({exc})") from None
    if arr.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(arr.shape, shape, strict=True)
    ):
        dims = ["n" if s is None else str(s) for s in shape]
        wanted = f"({dims[0]},)" if len(dims) == 1 else "(" + ", ".join(dims) + ")"
        raise InvalidMessage(f"{path}: expected shape {wanted}, got {arr.shape}")
    if arr.ndim and arr.shape[0] > MAX_SAMPLES:
        raise InvalidMessage(f"{path}: {arr.shape[0]} rows, at most {MAX_SAMPLES} allowed")
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if np.any(bad):
        first = int(np.flatnonzero(bad.ravel())[0])
        what = "infinite" if allow_nan else "NaN or infinite"
        raise InvalidMessage(f"{path}: {what} value at flat index {first}")
    arr.flags.writeable = False
    return arr


def poses(value: Any, path: str, rows: bool) -> Array:
    """Poses ``[x, y, z, qx, qy, qz, qw]``: shape (7,), or (n, 7) when ``rows``.

    Quaternions within :data:`QUAT_TOLERANCE` of unit length are renormalised (senders round
    digits); farther ones are refused, because they are a mistake (wrong order, Euler angles…).
    """
    arr = array(value, path, (None, 7) if rows else (7,))
    norm = np.linalg.norm(arr[..., 3:], axis=-1)
    bad = np.abs(norm - 1.0) > QUAT_TOLERANCE
    if np.any(bad):
        first = int(np.flatnonzero(np.atleast_1d(bad))[0])
        where = f" (row {first})" if rows else ""
        raise InvalidMessage(
            f"{path}: quaternion length {np.atleast_1d(norm)[first]:.6g} is not 1{where}; "
            "poses are [x, y, z, qx, qy, qz, qw]"
        )
    # Only quaternions visibly off unit length are rescaled: rescaling a unit one changes its last
    # bit, and the values would then drift on every encode/decode hop.
    off = np.abs(norm - 1.0) > _RENORMALISE_ABOVE
    if np.any(off):
        arr = arr.copy()  # writable again
        arr[..., 3:] /= np.where(off, norm, 1.0)[..., None]
        arr.flags.writeable = False
    return arr


def same_length(path: str, got: int, n: int, what: str) -> None:
    """Refuse a per-sample field whose length is not the number of samples ``n``."""
    if got != n:
        raise InvalidMessage(f"{path}: {got} values for {n} {what}")


def plain(value: Any, path: str, depth: int = 0) -> Any:
    """``value`` as plain msgpack data (None, bool, int, float, str, list, str-keyed dict).

    NumPy scalars become Python numbers (msgpack cannot pack ``np.float32`` or ``np.int64``);
    tuples become lists, as msgpack would return them anyway.
    """
    if depth > 16:
        raise InvalidMessage(f"{path}: nested deeper than 16 levels")
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [plain(v, f"{path}[{i}]", depth + 1) for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidMessage(f"{path}: keys must be strings, got {key!r}")
            out[key] = plain(item, f"{path}.{key}", depth + 1)
        return out
    raise InvalidMessage(f"{path}: {type(value).__name__} is not plain data")


def records(items: Any, cls: type[T], path: str, key: str = "id") -> tuple[T, ...]:
    """A tuple of ``cls`` records whose ``key`` attributes (ids, names) are unique."""
    out = tuple(items)
    for i, item in enumerate(out):
        if not isinstance(item, cls):
            raise InvalidMessage(
                f"{path}[{i}]: expected a {cls.__name__}, got {type(item).__name__}"
            )
    keys = [getattr(item, key) for item in out]
    if len(set(keys)) != len(keys):
        raise InvalidMessage(f"{path}: {key}s repeat: {keys}")
    return out
