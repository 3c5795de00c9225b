"""The one error type of the file formats: which file, which field, what is wrong, on one line."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from shared.engine.errors import EngineError
from shared.errors import InputError


class FormatError(InputError, ValueError):
    """A file that cannot be read (or written): ``<file>: <field>: <what>``.

    ``source`` is the file as the user named it (or ``<string>`` for text parsed directly),
    ``field`` the path of the offending value (:class:`~shared.errors.InputError`), None when
    the message comes from the engine and names its subject itself.
    """


@contextmanager
def engine_errors(source: str, field: str | None = None) -> Iterator[None]:
    """Re-raise an :class:`EngineError` from building the model as a :class:`FormatError`.

    The formats check what they can with field paths first; this catches whatever the model
    still refuses, so the user at least learns which file it came from.
    """
    try:
        yield
    except EngineError as exc:
        raise FormatError(source, field, str(exc)) from exc
