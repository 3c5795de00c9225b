"""Field checks of every message: each returns the clean value or raises :class:`InvalidMessage`.

Every check takes the field's path (``"references[2].pose"``) so that an error names exactly which
value was wrong, whether the message was built in this process or decoded from another one.
Arrays are copied, converted to the field's dtype and made read-only: a message is a value.
"""

from __future__ import annotations

import math
import unicodedata
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from shared.conventions import (
    POSE_LAYOUT,
    QUAT_EXACT_TOLERANCE,
    QUAT_NORM_TOLERANCE,
    first_off_unit,
    normalised,
    quaternion_norms,
    unit_pose,
)
from shared.errors import PbdError

from .limits import MAX_DEPTH, MAX_ID, MAX_INT, MAX_NAME
from .limits import MAX_SAMPLES as MAX_SAMPLES  # re-exported: their home is limits
from .limits import MAX_STRING as MAX_STRING

#: Characters of a refused value quoted in its error text.
SHOWN = 40

Array = NDArray[np.float64]
T = TypeVar("T")

#: How far from unit length a quaternion may be before it is refused [-] (the project's rule).
QUAT_TOLERANCE = QUAT_NORM_TOLERANCE

# Unicode categories of the characters a name or id may hold: letters, marks, digits,
# punctuation, symbols and the plain space. Refused are the control (Cc: NUL, newlines, escape),
# format (Cf: the bidirectional overrides such as U+202E, zero-width characters), surrogate,
# private-use and unassigned characters, and every other space (they print as nothing or
# reorder the text around them, so the operator would not read what is stored).
_NAME_CATEGORIES = frozenset("LMNPS")
# Path separators: a name becomes a file name on export and must not climb out of a folder.
_SEPARATORS = frozenset("/\\")


class ContractError(PbdError, ValueError):
    """Base class of the message contract's errors (a ``ValueError``, as they always were)."""


class InvalidMessage(ContractError):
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


def name(value: Any, path: str) -> str:
    """A demonstration name: 1 to :data:`MAX_NAME` letters, digits, punctuation, symbols and
    inner spaces; no control or bidirectional characters, path separators or ``..``."""
    label = _label(value, path, MAX_NAME)
    bad = next((c for c in label if c in _SEPARATORS), None)
    if bad is not None:
        raise InvalidMessage(f"{path}: {_char(bad)} not allowed in a name (a path separator)")
    if ".." in label:
        raise InvalidMessage(f"{path}: '..' not allowed in a name (it climbs out of a folder)")
    return label


def ident(value: Any, path: str) -> str:
    """A reference or obstacle id: 1 to :data:`MAX_ID` printable characters (as in :func:`name`,
    separators allowed: ids are not file names)."""
    return _label(value, path, MAX_ID)


def _label(value: Any, path: str, longest: int) -> str:
    """A non-empty string of at most ``longest`` characters that prints as it is stored."""
    if not isinstance(value, str):
        raise InvalidMessage(f"{path}: expected a string, got {type(value).__name__}")
    if not value:
        raise InvalidMessage(f"{path}: must not be empty")
    if len(value) > longest:
        raise InvalidMessage(f"{path}: {len(value)} characters, at most {longest} allowed")
    for i, c in enumerate(value):
        if c != " " and unicodedata.category(c)[0] not in _NAME_CATEGORIES:
            raise InvalidMessage(
                f"{path}: {_char(c)} at character {i} not allowed (letters, digits, "
                "punctuation, symbols and spaces only)"
            )
    if value != value.strip(" "):
        raise InvalidMessage(f"{path}: must not begin or end with a space")
    return value


def _char(c: str) -> str:
    """A character as the operator can read it even when it does not print: ``U+202E (…)``."""
    label = unicodedata.name(c, "")
    return f"U+{ord(c):04X}" + (f" ({label})" if label else "")


def choice(value: Any, options: tuple[str, ...], path: str) -> str:
    """One of ``options``. A refusal quotes at most :data:`SHOWN` characters of what came: the
    value is the sender's, and a 16 KiB string must not become a 16 KiB error line."""
    if not isinstance(value, str) or value not in options:
        shown = repr(value)
        if len(shown) > SHOWN:
            shown = shown[:SHOWN] + "…"
        raise InvalidMessage(f"{path}: {shown} is not one of {', '.join(options)}")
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
    """An int from ``minimum`` to :data:`MAX_INT` (bools refused: they are a different field
    type on the wire; larger ints overflow SQLite, NumPy and the recording)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidMessage(f"{path}: expected an integer, got {type(value).__name__}")
    number = int(value)
    if number < minimum:
        raise InvalidMessage(f"{path}: must be ≥ {minimum}, got {number}")
    if number > MAX_INT:
        raise InvalidMessage(f"{path}: must be ≤ {MAX_INT} (2**63 - 1), got {number}")
    return number


def flag(value: Any, path: str) -> bool:
    """A bool (numpy bools accepted)."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidMessage(f"{path}: expected true or false, got {type(value).__name__}")
    return bool(value)


def _brief(exc: Exception, longest: int = 120) -> str:
    """``exc``'s message on one line, cut at ``longest`` characters: numpy's quotes the value it
    failed on, which a sender can make as long as a payload allows (a fuzzed 4 KB string once
    made a 4,195-character error line)."""
    message = " ".join(str(exc).split())
    return message if len(message) <= longest else message[: longest - 1] + "…"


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
        raise InvalidMessage(f"{path}: not an array of numbers ({_brief(exc)})") from None
    if arr.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(arr.shape, shape, strict=True)
    ):
        dims = ["n" if s is None else str(s) for s in shape]
        wanted = f"({dims[0]},)" if len(dims) == 1 else "(" + ", ".join(dims) + ")"
        raise InvalidMessage(f"{path}: expected shape {wanted}, got {arr.shape}")
    if arr.ndim and arr.shape[0] > MAX_SAMPLES:
        raise InvalidMessage(f"{path}: {arr.shape[0]} rows, at most {MAX_SAMPLES} allowed")
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if bad.any():
        first = int(np.flatnonzero(bad.ravel())[0])
        what = "infinite" if allow_nan else "NaN or infinite"
        raise InvalidMessage(f"{path}: {what} value at flat index {first}")
    arr.flags.writeable = False
    return arr


def poses(value: Any, path: str, rows: bool) -> Array:
    """Poses ``[x, y, z, qx, qy, qz, qw]``: shape (7,), or (n, 7) when ``rows``.

    The project's pose rule (:mod:`shared.conventions`): quaternions within
    :data:`~shared.conventions.QUAT_NORM_TOLERANCE` of unit length are renormalised (senders
    round digits); farther ones are refused, because they are a mistake (wrong order, Euler
    angles…).
    """
    arr = array(value, path, (None, 7) if rows else (7,))
    if not rows and (checked := unit_pose(arr)) is not None:
        checked.flags.writeable = False  # arr itself, or its normalised copy
        return checked
    norms = quaternion_norms(arr)
    first = first_off_unit(norms)
    if first is not None:
        where = f" (row {first})" if rows else ""
        raise InvalidMessage(
            f"{path}: quaternion length {np.atleast_1d(norms)[first]:.6g} is not 1{where}; "
            f"poses are {POSE_LAYOUT}"
        )
    # Only quaternions visibly off unit length are rescaled: rescaling a unit one changes its last
    # bit, and the values would then drift on every encode/decode hop.
    if arr.size and np.abs(norms - 1.0).max() > QUAT_EXACT_TOLERANCE:
        arr = normalised(arr, norms)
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
    if depth > MAX_DEPTH:
        raise InvalidMessage(f"{path}: nested deeper than {MAX_DEPTH} levels")
    if isinstance(value, str):
        return text(value, path, allow_empty=True)
    if value is None or isinstance(value, bool | int | float):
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


def records(
    items: Any, cls: type[T], path: str, key: str = "id", most: int | None = None
) -> tuple[T, ...]:
    """A tuple of at most ``most`` ``cls`` records whose ``key`` attributes (ids, names) are
    unique."""
    out = tuple(items)
    if most is not None and len(out) > most:
        raise InvalidMessage(f"{path}: {len(out)} entries, at most {most} allowed")
    for i, item in enumerate(out):
        if not isinstance(item, cls):
            raise InvalidMessage(
                f"{path}[{i}]: expected a {cls.__name__}, got {type(item).__name__}"
            )
    keys = [getattr(item, key) for item in out]
    if len(set(keys)) != len(keys):
        raise InvalidMessage(f"{path}: {key}s repeat: {keys}")
    return out
