"""The project's one base error: every error it raises on bad input or a failed operation is one.

Each package roots its own hierarchy here (``EngineError``, ``FormatError``, ``PerceptionError``,
``ContractError``, ``RobotError``, ``StoreError``, ``PoseError``), so that a command line or a
service can catch the project's errors, and only those, with one ``except PbdError``. A
package's errors never derive from another package's: a perception error is not a file-format
error, and a pose read from a camera calibration is not the engine's.

The text of every such error is one line for the operator: what is wrong and where, and if it
helps, what would be valid. This module imports nothing, so that every other one can use it.
"""

from __future__ import annotations


class PbdError(Exception):
    """Base class of every error the project raises on purpose; its text is one line."""


class InputError(PbdError):
    """An input the user named that cannot be used: ``<source>: <field>: <what>``.

    The shape shared by the file formats' and perception's errors (each package derives its own).

    Attributes:
        source: the file or device as the user named it (``<string>`` for text parsed directly,
            ``camera 0`` for a device).
        field: the path of the offending value, e.g. ``samples[3].pose``, ``line 7, qx`` for CSV,
            ``file`` for the file itself, ``document`` for the whole document; None when the
            message names its subject itself.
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
