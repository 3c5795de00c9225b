"""The one error type of the file formats: which file, which field, what is wrong, on one line."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from shared.engine.errors import EngineError


class FormatError(ValueError):
    """A file that cannot be read (or written): ``<file>: <field>: <what>``.

    Attributes:
        source: the file as the user named it (or ``<string>`` for text parsed directly).
        field: the path of the offending value, e.g. ``samples[3].pose``, ``line 7, qx`` for CSV,
            ``file`` for the file itself, ``document`` for the whole document; None when the
            message comes from the engine and names its subject itself.
        what: what is wrong, and where useful what would be valid.
    """

    def __init__(self, source: str, field: str | None, what: str) -> None:
        self.source = source
        self.field = field
        # Messages end up as a single stderr line; values quoted into them may hold newlines.
        self.what = " ".join(what.split())
        super().__init__(str(self))

    def __str__(self) -> str:
        if self.field is None:
            return f"{self.source}: {self.what}"
        return f"{self.source}: {self.field}: {self.what}"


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
