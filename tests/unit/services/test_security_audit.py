"""The refusal audit reads Zenoh's access-control TRACE lines (in Zenoh 1.10's format)."""

from __future__ import annotations

from shared.security.audit import RefusalAudit
from shared.security.refusals import (
    MAX_KEYS_PER_KIND,
    MAX_KINDS,
    OTHERS,
    SUMMARY_PERIOD_S,
    Refusal,
    Summary,
)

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


class Clock:
    """Unix time that a test moves on [s]."""

    def __init__(self) -> None:
        self.now = 1_800_000_000.0

    def __call__(self) -> float:
        return self.now


def put(key: str, subject: str = SUBJECT) -> str:
    return line(f"{ZID} on {subject} is unauthorized to Put (ingress) on {key}", thread=3)


def test_one_identity_filling_its_share_silences_nobody_else() -> None:
    clock = Clock()
    audit = RefusalAudit(clock)
    # More distinct keys than one hub-wide cap of 1,000 would have let through.
    junk = [audit.feed(put(f"pbd/junk/{i}")) for i in range(2000)]
    one_by_one = [r for r in junk if isinstance(r, Refusal)]
    assert len(one_by_one) == MAX_KEYS_PER_KIND
    summaries = [r for r in junk if isinstance(r, Summary)]
    assert [s.count for s in summaries] == [1]  # the log says at once that it stops there
    robot = SUBJECT.replace("perception", "robot")
    other = audit.feed(put("pbd/engine/trajectory", robot))
    assert isinstance(other, Refusal) and other.identity == "robot"
    token = line(decision("unauthorized", "Liveliness Token", "pbd/alive/engine"))
    assert isinstance(audit.feed(token), Refusal)  # the same identity's other actions too


def test_refusals_beyond_the_bound_are_summed_up_periodically() -> None:
    clock = Clock()
    audit = RefusalAudit(clock)
    for i in range(MAX_KEYS_PER_KIND + 1):
        audit.feed(put(f"pbd/junk/{i}"))
    assert audit.due() == []  # the first summary was just written
    for i in range(10):
        assert audit.feed(put(f"pbd/more/{i}")) is None
    clock.now += SUMMARY_PERIOD_S
    due = audit.due()
    assert [(s.identity, s.action, s.count) for s in due] == [("perception", "put", 10)]
    assert due[0].line().startswith("refused: 10 more refusals of perception put since 2027-")
    assert audit.due() == []  # counted once
    clock.now += SUMMARY_PERIOD_S
    late = audit.feed(put("pbd/late/0"))  # a refusal arriving after the period sums itself up
    assert isinstance(late, Summary) and late.count == 1


def test_the_memory_of_the_refusal_log_stays_bounded() -> None:
    audit = RefusalAudit(Clock())
    log = audit._log  # the bookkeeping itself: how much it keeps
    for n in range(2 * MAX_KINDS):
        subject = SUBJECT.replace("perception", f"cn{n}")
        for i in range(2 * MAX_KEYS_PER_KIND):
            audit.feed(put(f"pbd/junk/{i}", subject))
    kinds = log._kinds
    assert len(kinds) <= MAX_KINDS + 1
    assert all(len(kind.keys) <= MAX_KEYS_PER_KIND for kind in kinds.values())
    assert kinds[OTHERS].count > 0 and not kinds[OTHERS].keys
