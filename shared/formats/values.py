"""Typed access to parsed JSON with the field path at hand for every complaint.

A :class:`Node` is a parsed value together with the file it came from and its path in the
document, so that a check deep inside a sample can still say ``demo.json: samples[3].t: …``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection
from dataclasses import dataclass
from typing import Any

import numpy as np

from shared.conventions import POSE_LAYOUT, first_off_unit, quaternion_norms

from .errors import FormatError
from .json_io import child_path


def describe(value: Any) -> str:
    """A short description of a JSON value for messages: ``string "abc"``, ``array of 6``."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {json.dumps(value)}"
    if isinstance(value, int | float):
        text = repr(value)
        return f"number {text if len(text) <= 24 else text[:16] + '...'}"
    if isinstance(value, str):
        text = json.dumps(value)
        if len(text) > 40:
            text = text[:36] + '..."'
        return f"string {text}"
    if isinstance(value, list):
        return f"array of {len(value)}"
    return "object"


@dataclass(frozen=True)
class Node:
    """A parsed JSON ``value`` found at ``path`` in the file ``source``."""

    value: Any
    source: str
    path: str = ""

    def fail(self, what: str) -> FormatError:
        """An error about this value (``document`` stands for the path of the whole document)."""
        return FormatError(self.source, self.path or "document", what)

    def mapping(self) -> dict[str, Any]:
        """The value as a JSON object."""
        if not isinstance(self.value, dict):
            raise self.fail(f"must be a JSON object, got {describe(self.value)}")
        return self.value

    def field(self, name: str) -> Node:
        """The required member ``name`` of this object."""
        members = self.mapping()
        if name not in members:
            raise FormatError(self.source, child_path(self.path, name), "missing")
        return Node(members[name], self.source, child_path(self.path, name))

    def optional(self, name: str) -> Node | None:
        """The member ``name`` of this object, or None when it is absent.

        An optional field is left out when it has no value; ``null`` is refused rather than
        guessed at, so that a file says one thing one way.
        """
        members = self.mapping()
        if name not in members:
            return None
        node = Node(members[name], self.source, child_path(self.path, name))
        if node.value is None:
            raise node.fail("must not be null (leave the field out instead)")
        return node

    def only_keys(self, allowed: Collection[str]) -> None:
        """Refuse members other than ``allowed``: a misspelt optional field must not go unseen."""
        for key in self.mapping():
            if key not in allowed:
                raise FormatError(
                    self.source,
                    child_path(self.path, key),
                    f"unknown field (expected {', '.join(allowed)})",
                )

    def items(self) -> list[Node]:
        """The elements of this JSON array."""
        if not isinstance(self.value, list):
            raise self.fail(f"must be an array, got {describe(self.value)}")
        return [Node(v, self.source, child_path(self.path, i)) for i, v in enumerate(self.value)]

    def string(self) -> str:
        """The value as a non-empty string."""
        if not isinstance(self.value, str):
            raise self.fail(f"must be a string, got {describe(self.value)}")
        if not self.value:
            raise self.fail("must not be empty")
        return self.value

    def number(self) -> float:
        """The value as a finite float (JSON integers are accepted; booleans are not numbers)."""
        if isinstance(self.value, bool) or not isinstance(self.value, int | float):
            raise self.fail(f"must be a number, got {describe(self.value)}")
        try:
            value = float(self.value)
        except OverflowError:
            raise self.fail("integer too large for a float") from None
        if not math.isfinite(value):
            raise self.fail(f"{self.value!r} is not a finite number")
        return value

    def integer(self) -> int:
        """The value as a non-negative integer."""
        if isinstance(self.value, bool) or not isinstance(self.value, int):
            raise self.fail(f"must be an integer, got {describe(self.value)}")
        if self.value < 0:
            raise self.fail(f"must be >= 0, got {self.value}")
        return self.value

    def boolean(self) -> bool:
        """The value as a boolean."""
        if not isinstance(self.value, bool):
            raise self.fail(f"must be true or false, got {describe(self.value)}")
        return self.value

    def pose(self) -> list[float]:
        """The value as a pose ``[x, y, z, qx, qy, qz, qw]`` [m] with a (nearly) unit quaternion.

        The rule is the project's (:mod:`shared.conventions`); the engine renormalises what passes.
        """
        elements = self.items()
        if len(elements) != 7:
            raise self.fail(f"must be 7 numbers {POSE_LAYOUT}, got {describe(self.value)}")
        numbers = [e.number() for e in elements]
        # The conventions' own computation, so that files, messages and the engine agree.
        norm = quaternion_norms(np.array(numbers, dtype=np.float64))
        if first_off_unit(norm) is not None:
            raise self.fail(f"quaternion length {float(norm):.6g} is not 1")
        return numbers


def check_format(root: Node, expected: str) -> None:
    """Check the document's ``format`` tag before anything else, so a file of the wrong kind
    says so instead of failing on the first field the two kinds do not share."""
    members = root.mapping()
    if "format" not in members:
        raise FormatError(root.source, "format", f"missing (expected {json.dumps(expected)})")
    tag = members["format"]
    if tag != expected:
        raise FormatError(
            root.source, "format", f"expected {json.dumps(expected)}, got {describe(tag)}"
        )
