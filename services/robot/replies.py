"""Answering queries: one-line error payloads, and replies that never raise into a callback."""

from __future__ import annotations

import logging

import zenoh

from shared.contract.codec import encode
from shared.contract.messages import ErrorReply
from shared.service.replies import reply as session_reply

log = logging.getLogger("services.robot")


def error_payload(code: str, message: str) -> bytes:
    """An ``ErrorReply`` payload, its message folded onto one line of at most 1000 characters."""
    return encode(ErrorReply(code, " ".join(message.split())[:1000]))


def reply(query_: object, key: str, ok: bool, payload: bytes) -> None:
    """:func:`shared.contract.session.reply` for a query the core kept as an opaque handle."""
    assert isinstance(query_, zenoh.Query)
    session_reply(query_, key, ok, payload)
