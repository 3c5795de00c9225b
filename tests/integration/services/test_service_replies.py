"""The service runtime's queryables answer every query (shared/service/replies.py), over a real
Zenoh router in this process: a refusal with its code, an undecodable request as
``bad_request``, a bug as ``internal`` naming the exception, and a long text cut to one line."""

from __future__ import annotations

import pytest
import zenoh
from service_procs import Router, wait_until

from shared.contract.codec import decode
from shared.contract.messages import ErrorReply
from shared.contract.session import RemoteError, ServiceUnavailable, query
from shared.service.replies import Refused, declare_queryable
from shared.service.text import MAX_ERROR_CHARS, one_line

KEY = "test/replies"


def handle(payload: bytes) -> bytes:
    """Echo, refuse, fail or decode, by the payload's first byte."""
    if payload.startswith(b"refuse"):
        raise Refused("not_found", "nothing here\nat all")
    if payload.startswith(b"bug"):
        raise KeyError("x" * 5_000)
    if payload.startswith(b"decode"):
        decode(b"\xc1", ErrorReply)
    return payload


@pytest.mark.parametrize(
    ("payload", "code", "text"),
    [
        (b"refuse", "not_found", "nothing here at all"),
        (b"bug", "internal", f"{KEY}: KeyError: "),
        (b"decode", "bad_request", f"{KEY}: payload"),
    ],
)
def test_every_query_gets_an_answer(
    router: Router, router_client: zenoh.Session, payload: bytes, code: str, text: str
) -> None:
    declare_queryable(router_client, KEY, handle)
    wait_until(lambda: _answers(router[0]), 5.0, "the queryable to be routed")
    with pytest.raises(RemoteError) as info:
        query(router[0], KEY, payload, 5.0)  # a handler's exception was silence: a timeout
    assert info.value.code == code
    assert info.value.message.startswith(text)
    assert len(info.value.message) <= MAX_ERROR_CHARS and "\n" not in info.value.message
    assert query(router[0], KEY, b"echo", 5.0) == b"echo"  # and it keeps serving


def _answers(session: zenoh.Session) -> bool:
    try:
        return query(session, KEY, b"echo", 1.0) == b"echo"
    except ServiceUnavailable:
        return False


def test_one_line_folds_and_cuts() -> None:
    assert one_line("a\n b\t c") == "a b c"
    cut = one_line("y" * 5_000)
    assert len(cut) == MAX_ERROR_CHARS and cut.endswith("…")
