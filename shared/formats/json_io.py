"""Strict JSON in, exactly round-tripping JSON out.

Python's :mod:`json` is lenient in ways that would let bad numbers reach the engine: it accepts the
non-standard literals ``NaN``, ``Infinity`` and ``-Infinity``, turns ``1e999`` into infinity and
lets a repeated key silently win. Here those are parsed into markers and then reported with the
path of the value, so the message can say *where* the bad number is.

Floats are written with :func:`repr` (what :func:`json.dumps` does), the shortest text that reads
back as the same float, so a document written and read again holds bit-identical numbers.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import FormatError

#: Top-level lists that are written one item per line (long lists of small records).
_ONE_PER_LINE = ("references", "obstacles", "samples")


class _NonFinite:
    """A number that is not finite (``NaN``, ``Infinity``, ``1e999``), kept until reported."""

    def __init__(self, text: str) -> None:
        self.text = text


class _RepeatedKeys(dict[str, Any]):
    """An object in which a key appeared more than once (JSON allows it; we do not)."""

    repeated: str = ""


def _parse_float(text: str) -> float | _NonFinite:
    value = float(text)
    return value if math.isfinite(value) else _NonFinite(text)


def _parse_int(text: str) -> int | float | _NonFinite:
    # Python refuses to convert integers of over 4300 digits (a ValueError, not a JSON error);
    # any integer of more than 300 digits is read as the float it would become anyway.
    return int(text) if len(text) <= 300 else _parse_float(text)


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result: dict[str, Any] = {}
    repeated = None
    for key, value in pairs:
        if key in result and repeated is None:
            repeated = key
        result[key] = value
    if repeated is None:
        return result
    marked = _RepeatedKeys(result)
    marked.repeated = repeated
    return marked


def child_path(path: str, key: str | int) -> str:
    """The path of ``key`` inside the value at ``path``: ``samples[3].pose``, ``stats``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    if not key.isidentifier():
        return f"{path}[{json.dumps(key)}]"
    return f"{path}.{key}" if path else key


def _first_invalid(value: Any, path: str) -> tuple[str, str] | None:
    """The path and complaint of the first marker in ``value``, depth first, or None."""
    if isinstance(value, _NonFinite):
        text = value.text if len(value.text) <= 24 else value.text[:16] + "..."
        return path, f"{text} is not allowed; numbers must be finite"
    if isinstance(value, dict):
        if isinstance(value, _RepeatedKeys):
            return path, f"key {json.dumps(value.repeated)} appears more than once"
        for key, item in value.items():
            found = _first_invalid(item, child_path(path, key))
            if found:
                return found
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found = _first_invalid(item, child_path(path, index))
            if found:
                return found
    return None


def parse_json(text: str, source: str) -> Any:
    """Parse ``text`` as strict JSON; ``source`` names it in error messages."""
    try:
        doc = json.loads(
            text,
            parse_constant=_NonFinite,
            parse_float=_parse_float,
            parse_int=_parse_int,
            object_pairs_hook=_object,
        )
        invalid = _first_invalid(doc, "")
    except json.JSONDecodeError as exc:
        raise FormatError(
            source, f"line {exc.lineno} column {exc.colno}", f"invalid JSON: {exc.msg}"
        ) from exc
    except RecursionError as exc:
        raise FormatError(source, "document", "nested too deeply to read") from exc
    if invalid:
        raise FormatError(source, invalid[0] or "document", invalid[1])
    return doc


def read_text(path: str | Path) -> str:
    """The text of the file at ``path`` (UTF-8, a byte-order mark allowed), or a FormatError."""
    source = str(path)
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError as exc:
        raise FormatError(source, "file", "no such file") from exc
    except IsADirectoryError as exc:
        raise FormatError(source, "file", "is a directory, not a file") from exc
    except UnicodeDecodeError as exc:
        raise FormatError(source, "file", f"not UTF-8 text (byte {exc.start})") from exc
    except OSError as exc:
        raise FormatError(source, "file", f"cannot read: {exc.strerror or exc}") from exc


def load_json(path: str | Path) -> Any:
    """Read and parse the JSON file at ``path`` strictly (see :func:`parse_json`)."""
    return parse_json(read_text(path), str(path))


def _dumps(value: Any) -> str:
    # allow_nan=False: the writer must never produce what the reader refuses.
    return json.dumps(value, allow_nan=False, ensure_ascii=True)


def dumps_document(doc: Mapping[str, Any]) -> str:
    """``doc`` as JSON text: one top-level key per line, long record lists one item per line.

    The layout keeps a few hundred samples readable and diffable without spending a line on
    every number; the text ends with a newline.
    """
    lines = []
    for key, value in doc.items():
        if key in _ONE_PER_LINE and isinstance(value, list) and value:
            items = ",\n".join(f"    {_dumps(item)}" for item in value)
            lines.append(f"  {_dumps(key)}: [\n{items}\n  ]")
        else:
            lines.append(f"  {_dumps(key)}: {_dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` as UTF-8, or raise a FormatError naming the file."""
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise FormatError(str(path), "file", f"cannot write: {exc.strerror or exc}") from exc
