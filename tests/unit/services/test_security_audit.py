"""The refusal audit reads Zenoh's access-control TRACE lines (in Zenoh 1.10's format)."""

from __future__ import annotations

from shared.security.audit import MAX_LOGGED, RefusalAudit

PREFIX = (
    "\x1b[2m2026-12-16T21:57:02.421979Z\x1b[0m \x1b[35mTRACE\x1b[0m rx-1 ThreadId({t}) "
    "\x1b[2mzenoh::net::routing::interceptor::access_control\x1b[0m\x1b[2m:\x1b[0m "
)
ZID = "4d74458529adf6e1edb9639d63882e0d"
SUBJECT = f"Interface(lo)+CertCommonName(perception)+Transport(Tls)+{ZID}"


def line(text: str, thread: int = 9) -> str:
    return PREFIX.format(t=thread) + text + "\n"


def decision(verdict: str, action: str, key: str, flow: str = "ingress") -> str:
    return f"{ZID} on {SUBJECT} is {verdict} to {action} ({flow}) on {key}"


def test_precomputed_decisions_are_not_refusals_but_real_ones_are_logged_once() -> None:
    audit = RefusalAudit()
    precomputed = [
        line("ACL (ingress): caching permissions for `pbd/engine/trajectory` ..."),
        line(decision("unauthorized", "Put", "pbd/engine/trajectory")),
        line(decision("authorized", "Declare/Undeclare Subscriber", "pbd/engine/trajectory")),
    ]
    assert [audit.feed(raw) for raw in precomputed] == [None, None, None]
    real = line(decision("unauthorized", "Put", "pbd/robot/command"), thread=8)
    first = audit.feed(real)
    assert first is not None and first.line().startswith(
        "refused: perception may not put on pbd/robot/command "
    )
    assert audit.feed(real) is None  # once


def test_a_cached_refusal_is_named_by_the_session_log_and_egress_is_not_a_refusal() -> None:
    audit = RefusalAudit()
    cached = line(
        f"Using cached result: {ZID} is unauthorized to Liveliness Token (ingress) on pbd/alive/x"
    )
    assert (r := audit.feed(cached)) is not None and r.identity == "an unknown identity"
    audit = RefusalAudit()
    audit.know(ZID, "perception")
    refusal = audit.feed(cached)
    assert refusal is not None and refusal.identity == "perception"
    assert refusal.action == "declare a liveliness token"
    assert audit.feed(line(decision("unauthorized", "Put", "pbd/a", flow="egress"))) is None
    assert audit.feed("2026 INFO services.hub: session opened\n") is None
    assert not audit.is_acl_detail("2026 INFO services.hub: session opened\n")


def test_the_log_of_refusals_is_bounded() -> None:
    audit = RefusalAudit()
    lines = [
        audit.feed(line(decision("unauthorized", "Put", f"pbd/k{i}"), thread=i))
        for i in range(MAX_LOGGED + 5)
    ]
    logged = [r for r in lines if r is not None]
    assert len(logged) == MAX_LOGGED + 1
    assert "not logged" in logged[-1].line()
