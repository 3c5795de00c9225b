"""Answering queries: one error payload, replies that never raise, queryables that always answer.

Every queryable answers every query: a reply, or an error reply whose
:class:`~shared.contract.messages.ErrorReply` says why in one bounded line. A handler refuses by
raising :class:`Refused`; a payload that does not decode is ``bad_request``; anything else (a
bug, a message that cannot be built) is ``internal`` with the exception named, and is logged.
Silence would leave the querier waiting for its timeout and guessing.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import zenoh

from shared.contract.codec import DecodeError, encode
from shared.contract.messages import ErrorReply
from shared.errors import PbdError

from .text import one_line
from .throttle import Throttle

log = logging.getLogger("shared.service")
_throttle = Throttle(log)

#: A query handler: the request payload (empty without one) to the reply payload.
Handler = Callable[[bytes], bytes]


class Refused(PbdError):
    """A handler's refusal: answered as an error reply with ``code`` (an ErrorReply code)."""

    def __init__(self, code: str, message: str) -> None:
        self.code = code
        self.message = message
        super().__init__(f"{code}: {message}")


def error_payload(code: str, message: str) -> bytes:
    """An encoded ``ErrorReply``, its message on one line of at most MAX_ERROR_CHARS."""
    return encode(ErrorReply(code, one_line(message)))


def reply(query: object, key: str, ok: bool, payload: bytes) -> None:
    """Answer ``query`` on the concrete ``key`` (an error reply when not ``ok``) and finalise it.

    ``query`` is a :class:`zenoh.Query`, typed as an object for cores that keep it as an opaque
    handle. A querier that gave up, or a session that is closing, is logged, not raised: a
    queryable's callback must never die on it.
    """
    assert isinstance(query, zenoh.Query)
    try:
        with query:  # leaving the block finalises the query for the querier
            if ok:
                query.reply(key, payload)
            else:
                query.reply_err(payload)
    except Exception as exc:
        log.warning("could not reply on %s: %s", key, exc)


def payload_of(query: zenoh.Query) -> bytes:
    """The query's payload, empty when it has none."""
    return query.payload.to_bytes() if query.payload is not None else b""


def answer(query: zenoh.Query, key: str, handle: Handler) -> None:
    """Run ``handle`` on the query's payload and answer on ``key``, whatever happens."""
    try:
        ok, payload = True, handle(payload_of(query))
    except Refused as exc:
        ok, payload = False, error_payload(exc.code, exc.message)
    except DecodeError as exc:
        ok, payload = False, error_payload("bad_request", f"{key}: {exc}")
    except Exception as exc:  # a bug, or a reply that cannot be built: say which
        text = one_line(f"{key}: {type(exc).__name__}: {exc}")
        _throttle.warn(f"internal:{key}", f"query failed: {text}")  # a flood of queries: 1 line
        log.debug("%s: the query failed", key, exc_info=True)
        ok, payload = False, error_payload("internal", text)
    reply(query, key, ok, payload)


def declare_queryable(session: zenoh.Session, key: str, handle: Handler) -> None:
    """A queryable on ``key`` that answers every query through :func:`answer`.

    ``handle`` runs on the queryable's callback thread: it must be quick (hand slow work, like
    another query, to a worker that replies with :func:`reply`).
    """
    session.declare_queryable(key, lambda query: answer(query, key, handle))
