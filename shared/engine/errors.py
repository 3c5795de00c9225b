"""The engine's exceptions: every message names what is wrong and what would be valid."""

from __future__ import annotations

from collections.abc import Iterable

from shared.errors import PbdError


class EngineError(PbdError, ValueError):
    """Base class of every error the engine raises on bad input."""


class InvalidDemonstration(EngineError):
    """A demonstration that cannot be adapted (too few samples, bad numbers, bad references)."""


class InvalidScene(EngineError):
    """A scene that cannot be applied to a demonstration."""


class UnknownReference(InvalidScene):
    """A scene names a reference that the demonstration does not know."""

    def __init__(self, ref_id: str, known: Iterable[str]) -> None:
        self.ref_id = ref_id
        self.known = sorted(known)
        super().__init__(
            f"reference {ref_id!r} is not in the demonstration (known: {', '.join(self.known)})"
        )


class InvalidParameters(EngineError):
    """Engine parameters outside their valid range."""
