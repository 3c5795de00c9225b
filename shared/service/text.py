"""Bounded error texts, without Zenoh (pure cores use it too)."""

from __future__ import annotations

#: Longest error text a reply or a status carries [characters]: a querier prints it on one
#: line, and a status field holds at most shared.contract.fields.MAX_STRING.
MAX_ERROR_CHARS = 1000


def one_line(text: str, limit: int = MAX_ERROR_CHARS) -> str:
    """``text`` folded onto one line and cut to at most ``limit`` characters (an ellipsis says
    so): error texts are bounded where they are made, whatever a hostile input put in them."""
    folded = " ".join(text.split())
    return folded if len(folded) <= limit else folded[: limit - 1] + "…"
