"""Answering queries: one-line error payloads, and replies that never raise into a callback."""

from __future__ import annotations

import logging

import zenoh

from shared.contract.codec import encode
from shared.contract.messages import ErrorReply

log = logging.getLogger("services.robot")


def error_payload(code: str, message: str) -> bytes:
    """An ``ErrorReply`` payload, its message folded onto one line of at most 1000 characters."""
    return encode(ErrorReply(code, " ".join(message.split())[:1000]))


def reply(query_: object, key: str, ok: bool, payload: bytes) -> None:
    """Answer ``query_`` (a :class:`zenoh.Query`, kept opaque by the core) on ``key`` and
    finalise it; a querier that gave up is logged, not raised."""
    assert isinstance(query_, zenoh.Query)
    try:
        with query_:  # leaving the block finalises the query for the querier
            if ok:
                query_.reply(key, payload)
            else:
                query_.reply_err(payload)
    except Exception as exc:  # the querier gave up, or the session is closing
        log.warning("could not reply on %s: %s", key, exc)
