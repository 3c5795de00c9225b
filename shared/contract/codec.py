"""The one codec: a message ⇄ msgpack bytes, validated on the way in.

Wire format (see docs/messages.md): a msgpack map ``{"schema": "pbd.<name>/<version>", "body":
{field: value}}``. Nested records are maps of their fields, tuples are arrays, None is nil, and a
NumPy array is msgpack extension type :data:`ARRAY_EXT` holding the msgpack array
``[dtype, shape, raw]``: dtype a NumPy type string (``"<f8"``), shape a list of ints, raw the
C-ordered little-endian bytes. Raw bytes pack and unpack ~40× faster than nested lists.

Readers ignore body fields they do not know, so adding an optional field keeps the version; any
other change bumps it. :func:`decode` refuses, with :class:`DecodeError` (a one-line message that
names the field), anything that is not a valid message of the expected class: wrong schema or
version, bad shapes, NaN, non-unit quaternions, and payloads or arrays past the size limits.

The limits (:mod:`shared.contract.limits`) are applied while unpacking, so that a hostile payload
costs little: a message class accepts :data:`MAX_SMALL_PAYLOAD` bytes, one of bulk data
(``BULK = True``: samples, the catalogue) :data:`MAX_PAYLOAD`; msgpack refuses an over-long
string, array or map at its header; and unpacking stops past ``limits.MAX_CONTAINERS`` arrays
and maps (``limits.MAX_SAMPLE_CONTAINERS`` for bulk data), before a payload of empty arrays can
build millions of Python lists.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import gc
import math
import types
import typing
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar, Protocol, TypeVar

import msgpack
import numpy as np

from .fields import ContractError, InvalidMessage
from .limits import (
    MAX_ARRAY_ENTRIES,
    MAX_CONTAINERS,
    MAX_MAP_ENTRIES,
    MAX_SAMPLE_CONTAINERS,
    MAX_SAMPLES,
    MAX_SMALL_PAYLOAD,
    MAX_STRING_BYTES,
)
from .limits import MAX_PAYLOAD as MAX_PAYLOAD  # re-exported: its home is limits

#: msgpack extension type code of a NumPy array.
ARRAY_EXT = 1

# Array dtypes a peer may send; anything else (objects, big-endian…) is refused.
_DTYPES = frozenset({"<f8", "<f4", "<i8", "<i4", "|u1", "|b1"})
_MAX_DIMS = 4


class DecodeError(ContractError):
    """A payload that is not a valid message of the expected type; the text names the field."""


class Message(Protocol):
    """Any message class of the contract: a frozen dataclass with a ``SCHEMA`` tag."""

    SCHEMA: ClassVar[str]


M = TypeVar("M", bound=Message)


def payload_limit(cls: type) -> int:
    """The largest payload of a message of ``cls`` [bytes]: :data:`MAX_PAYLOAD` for a class
    of bulk data (``BULK = True``), :data:`MAX_SMALL_PAYLOAD` for any other."""
    return MAX_PAYLOAD if _bulk(cls) else MAX_SMALL_PAYLOAD


def _bulk(cls: type) -> bool:
    return bool(getattr(cls, "BULK", False))


def encode(msg: Message) -> bytes:
    """Pack ``msg`` into bytes; raises :class:`InvalidMessage` past :func:`payload_limit`."""
    if not dataclasses.is_dataclass(msg) or not isinstance(getattr(msg, "SCHEMA", None), str):
        raise TypeError(f"{type(msg).__name__} is not a message of the contract")
    payload: bytes = msgpack.packb({"schema": msg.SCHEMA, "body": _to_wire(msg)}, use_bin_type=True)
    limit = payload_limit(type(msg))
    if len(payload) > limit:
        raise InvalidMessage(
            f"{msg.SCHEMA}: encoded size {len(payload)} bytes exceeds {limit} bytes"
        )
    return payload


def decode(payload: bytes, cls: type[M]) -> M:
    """Unpack and validate a message of class ``cls``; raises :class:`DecodeError`."""
    limit = payload_limit(cls)
    if len(payload) > limit:
        raise DecodeError(f"payload: {len(payload)} bytes, at most {limit} allowed")
    top = _unpack(payload, MAX_SAMPLE_CONTAINERS if _bulk(cls) else MAX_CONTAINERS)
    if not isinstance(top, dict) or not isinstance(top.get("body"), dict):
        raise DecodeError("payload: expected a map with 'schema' and 'body'")
    _check_schema(top.get("schema"), cls.SCHEMA)
    try:
        return typing.cast(M, _build(cls, top["body"], ""))
    except (InvalidMessage, DecodeError) as exc:
        raise DecodeError(f"{cls.SCHEMA}: {exc}") from None


class _TooManyContainers(Exception):
    """Raised from the unpacker's hooks to stop it at the container budget."""


def _unpack(payload: bytes, budget: int) -> Any:
    """The msgpack value of ``payload``, built only within the limits; raises DecodeError.

    Every array and map takes at least one byte of the payload, so a payload no longer than
    ``budget`` bytes cannot exceed it: such payloads (every scene update, most demonstrations)
    skip the per-container Python hook, which adds ~40 % to the unpack of a payload made of
    containers.
    """
    if len(payload) <= budget:
        return _unpack_with(payload, {})
    built = 0

    def counted(obj: Any) -> Any:
        # Called by the unpacker for every array and map it built: stop at the budget.
        nonlocal built
        built += 1
        if built > budget:
            raise _TooManyContainers
        return obj

    try:
        return _unpack_with(payload, {"list_hook": counted, "object_hook": counted})
    except _TooManyContainers:
        raise DecodeError(f"payload: more than {budget} arrays and maps") from None


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off while msgpack builds containers, on again after
    (unless it was off already). Each allocation of a container can trigger a collection that
    walks everything built so far: a 1 MB payload of a million nested empty arrays unpacked in
    1.6–1.7 s with it and 0.3–0.5 s without (2-core machine). The pause lasts one bounded
    unpack (at most MAX_SAMPLE_CONTAINERS containers); a thread that decodes at the same time
    at worst sees the collector back on early."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def _unpack_with(payload: bytes, hooks: dict[str, Any]) -> Any:
    """msgpack's value of ``payload`` under the contract's size limits and the given container
    hooks; raises DecodeError for anything msgpack refuses."""
    try:
        with _collector_paused():
            return msgpack.unpackb(
                payload,
                ext_hook=_array_from_ext,
                raw=False,
                strict_map_key=True,
                max_str_len=MAX_STRING_BYTES,
                max_bin_len=MAX_PAYLOAD,
                max_array_len=MAX_ARRAY_ENTRIES,
                max_map_len=MAX_MAP_ENTRIES,
                max_ext_len=MAX_PAYLOAD,
                **hooks,
            )
    except _TooManyContainers:
        raise  # the budget's own refusal, worded by the caller
    except msgpack.StackError:
        raise DecodeError("payload: nested deeper than msgpack's 1,024 levels") from None
    except Exception as exc:  # msgpack raises half a dozen types for malformed input
        why = " ".join(str(exc).split())[:200]
        raise DecodeError(f"payload: not a msgpack message ({type(exc).__name__}: {why})") from None


def _check_schema(got: Any, want: str) -> None:
    if not isinstance(got, str) or got.count("/") != 1:
        shown = repr(got[:80]) if isinstance(got, str) else f"a {type(got).__name__}"
        raise DecodeError(f"schema: expected a tag like {want!r}, got {shown}")
    name, version = (part[:80] for part in got.split("/"))
    want_name, want_version = want.split("/")
    if name != want_name:
        raise DecodeError(f"schema: expected {want_name}, got {name}")
    if version != want_version:
        raise DecodeError(
            f"schema: version {version} of {name} is not supported (this reader knows "
            f"version {want_version})"
        )


def _to_wire(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(value, dtype=value.dtype.newbyteorder("<"))
        body = msgpack.packb([arr.dtype.str, list(arr.shape), arr.tobytes()], use_bin_type=True)
        return msgpack.ExtType(ARRAY_EXT, body)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_wire(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, list | tuple):
        return [_to_wire(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _to_wire(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()  # msgpack cannot pack np.float32 or np.int64
    return value


@dataclasses.dataclass(frozen=True)
class _BadExt:
    """An extension value that is not a valid array; the field holding it reports ``reason``."""

    reason: str


def _array_from_ext(code: int, data: bytes) -> np.ndarray[Any, Any] | _BadExt:
    # The unpacker does not know which field it is in: a bad array becomes a marker that the
    # field conversion turns into an error naming the field.
    if code != ARRAY_EXT:
        return _BadExt(f"unknown msgpack extension type {code}")
    try:
        # Three items, the shape at most _MAX_DIMS long: nothing bigger is built.
        dtype, shape, raw = msgpack.unpackb(
            data, raw=False, max_array_len=_MAX_DIMS, max_map_len=0, max_str_len=16, max_ext_len=0
        )
    except Exception:
        return _BadExt("array extension body is not [dtype, shape, bytes]")
    if dtype not in _DTYPES:
        return _BadExt(f"array dtype {dtype!r} not allowed (one of {sorted(_DTYPES)})")
    if (
        not isinstance(shape, list)
        or len(shape) > _MAX_DIMS
        or not all(isinstance(s, int) and s >= 0 for s in shape)
    ):
        return _BadExt(f"bad array shape {_shown(shape)}")
    if shape and shape[0] > MAX_SAMPLES:
        return _BadExt(f"array of {shape[0]} rows, at most {MAX_SAMPLES} allowed")
    if not isinstance(raw, bytes) or len(raw) != math.prod(shape) * np.dtype(dtype).itemsize:
        return _BadExt(f"array byte length does not match shape {shape} of {dtype}")
    return np.frombuffer(raw, dtype=dtype).reshape(shape)


def _shown(value: Any) -> str:
    """``value`` for an error message: short, and without recursing into nested data."""
    if isinstance(value, list) and all(isinstance(v, int | float) for v in value):
        return repr(value[:8])
    return repr(value[:80]) if isinstance(value, str) else f"a {type(value).__name__}"


#: A field's conversion: the decoded value and its path (for messages) → the field's value.
_Converter = typing.Callable[[Any, str], Any]


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _build(cls: type, data: Any, path: str) -> Any:
    """Construct dataclass ``cls`` from a decoded map, converting nested fields by type hint."""
    return _converter(cls)(data, path)


@functools.cache
def _converter(tp: Any) -> _Converter:
    """The conversion of a decoded value to type hint ``tp``, worked out once per hint.

    Reading the hints (``get_origin``, ``get_args``, the dataclass fields) on every value was a
    third of decoding a scene update; the closures below do it once per message class.
    """
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (types.UnionType, typing.Union):  # X | None
        (inner_tp,) = [a for a in args if a is not type(None)]
        inner = _converter(inner_tp)

        def optional(value: Any, path: str) -> Any:
            return None if value is None else inner(value, path)

        return optional
    if dataclasses.is_dataclass(tp):
        return _record_converter(typing.cast(type, tp))
    if origin is tuple:
        item = _converter(args[0])

        def sequence(value: Any, path: str) -> Any:
            _present(value, path)
            if not isinstance(value, list):
                raise DecodeError(f"field {path}: expected an array")
            return tuple(item(v, f"{path}[{i}]") for i, v in enumerate(value))

        return sequence
    if origin in (Mapping, dict):
        entry = _converter(args[1])

        def mapping(value: Any, path: str) -> Any:
            _present(value, path)
            if not isinstance(value, dict):
                raise DecodeError(f"field {path}: expected a map")
            return {k: entry(v, f"{path}.{k}") for k, v in value.items()}

        return mapping

    def scalar(value: Any, path: str) -> Any:
        # Scalars, arrays and Any: the message's own checks decide, and name the field.
        _present(value, path)
        return value

    return scalar


def _record_converter(cls: type) -> _Converter:
    """The conversion of a decoded map to dataclass ``cls``, field by field."""
    hints = _hints(cls)
    fields = tuple(
        (
            fld.name,
            _converter(hints[fld.name]),
            fld.default is dataclasses.MISSING and fld.default_factory is dataclasses.MISSING,
        )
        for fld in dataclasses.fields(cls)
    )

    def record(data: Any, path: str) -> Any:
        if path:  # a nested record: nil and bad extensions are refused as for any field
            _present(data, path)
        if not isinstance(data, dict):
            raise DecodeError(f"{path or 'body'}: expected a map of {cls.__name__} fields")
        kwargs: dict[str, Any] = {}
        for name, convert, required in fields:
            where = f"{path}.{name}" if path else name
            if name in data:
                kwargs[name] = convert(data[name], where)
            elif required:
                raise DecodeError(f"field {where} is missing")
        return cls(**kwargs)

    return record


def _present(value: Any, path: str) -> None:
    """Refuse nil where a value must be, and an array extension that failed to unpack."""
    if value is None:
        raise DecodeError(f"field {path}: must not be nil")
    if isinstance(value, _BadExt):
        raise DecodeError(f"field {path}: {value.reason}")
