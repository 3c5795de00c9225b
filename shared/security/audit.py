"""Refusals of the hub's access control, each logged once with the identity refused.

Zenoh 1.10 drops what the access control denies without a word above TRACE level, and its
TRACE lines mix real decisions with decisions it precomputes for every kind of message when it
first sees a key expression. The secure hub therefore turns TRACE on for the access-control
module only, reads Zenoh's log from a pipe, and keeps of it the decisions that were taken for a
message that really arrived:

- ``<zid> on ...CertCommonName(<cn>)... is unauthorized to <Action> (ingress) on <key>`` not
  inside a precomputation (those follow ``caching permissions for `<key>```` on the same
  thread);
- ``Using cached result: <zid> is unauthorized to <Action> (ingress) on <key>`` (the zid is
  then named by the hub's own session log: :meth:`RefusalAudit.know`).

Each (identity, action, key) is logged once, within a bound per identity and action beyond
which a periodic summary counts the rest (:mod:`shared.security.refusals`); everything else
of Zenoh's log that is not an access-control TRACE line passes through unchanged. Egress
denials are not refusals of a sender (egress only decides what a client receives, and the
hub's rules let everything out).
"""

from __future__ import annotations

import logging
import re
import threading
import time
from collections.abc import Callable

from .capture import capture_stdout
from .refusals import Refusal, RefusalLog, Summary

#: Zenoh's module whose TRACE lines carry the decisions.
ACL_TARGET = "zenoh::net::routing::interceptor::access_control"

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_THREAD = re.compile(r"ThreadId\((\d+)\)")
_CACHING = re.compile(r"ACL \(ingress\): caching permissions for `([^`]*)`")
_DECISION = re.compile(
    r"(?P<cached>Using cached result: )?(?P<zid>[0-9a-f]+)(?: on (?P<subject>\S+))? "
    r"is (?P<verdict>un)?authorized to (?P<action>.+?) \((?P<flow>ingress|egress)\) "
    r"on (?P<key>\S+)$"
)
_CN = re.compile(r"CertCommonName\(([^)]*)\)")


#: What a client tried, in words, by the end of Zenoh's action name (longest first).
_ACTIONS = (
    ("Liveliness Subscriber", "declare a liveliness subscriber"),
    ("Liveliness Token", "declare a liveliness token"),
    ("Liveliness Query", "query liveliness"),
    ("Subscriber", "declare a subscriber"),
    ("Queryable", "declare a queryable"),
    ("Put", "put"),
    ("Delete", "delete"),
    ("Query", "query"),
    ("Reply", "reply"),
)


def action_words(action: str) -> str:
    """``"declare a liveliness token"`` for Zenoh's ``"Declare/Undeclare Liveliness Token"``."""
    for end, words in _ACTIONS:
        if action.endswith(end):
            return words
    return action.lower()


class RefusalAudit:
    """Turns Zenoh's access-control log lines into first-time :class:`Refusal` s, and
    :class:`Summary` s of those beyond the bound; ``clock`` gives Unix time [s]."""

    def __init__(self, clock: Callable[[], float] = time.time) -> None:
        self._names: dict[str, str] = {}  # zid → common name, from the hub's session log
        self._caching: dict[str, str] = {}  # thread → key of the precomputation under way
        self._log = RefusalLog(clock)
        self._lock = threading.Lock()

    def know(self, zid: str, identity: str) -> None:
        """Name the session ``zid`` (the hub's link events know every session's identity)."""
        with self._lock:
            self._names[zid] = identity

    def is_acl_detail(self, line: str) -> bool:
        """Whether ``line`` (colours and all) is one of the access control's TRACE or DEBUG
        lines: the audit's input, not for the hub's log."""
        plain = _ANSI.sub("", line)
        return ACL_TARGET in plain and (" TRACE " in plain or " DEBUG " in plain)

    def feed(self, raw: str) -> Refusal | Summary | None:
        """The refusal ``raw`` reports for the first time, or a summary now due, if any."""
        line = _ANSI.sub("", raw).rstrip()
        if ACL_TARGET not in line or " TRACE " not in line:
            return None
        thread = _THREAD.search(line)
        where = thread.group(1) if thread else ""
        text = line.split(f"{ACL_TARGET}: ", 1)[-1]
        with self._lock:
            caching = _CACHING.search(text)
            if caching:
                self._caching[where] = caching.group(1)
                return None
            decision = _DECISION.match(text)
            if decision is None:
                self._caching.pop(where, None)
                return None
            in_block = not decision["cached"] and self._caching.get(where) == decision["key"]
            if not in_block:
                self._caching.pop(where, None)
            if in_block or not decision["verdict"] or decision["flow"] != "ingress":
                return None
            return self._first(decision)

    def due(self) -> list[Summary]:
        """The summaries due now (call every :data:`~shared.security.refusals.SUMMARY_PERIOD_S`)."""
        with self._lock:
            return self._log.due()

    def _first(self, decision: re.Match[str]) -> Refusal | Summary | None:
        zid = decision["zid"]
        cn = _CN.search(decision["subject"] or "")
        identity = cn.group(1) if cn else self._names.get(zid, "an unknown identity")
        refusal = Refusal(identity, zid, action_words(decision["action"]), decision["key"])
        return self._log.admit(refusal)


def audit_log_filter(rust_log: str) -> str:
    """``rust_log`` with the access control's decisions at TRACE (the audit reads them)."""
    return f"{rust_log},{ACL_TARGET}=trace"


def audit_refusals(log: logging.Logger) -> RefusalAudit:
    """Log each refusal once as a WARNING of ``log``, reading Zenoh's log through a pipe
    (:func:`~shared.security.capture.capture_stdout`); call before the session opens.
    RUST_LOG must have enabled the access control's TRACE (:func:`audit_log_filter`) when
    Zenoh's logger started."""
    audit = RefusalAudit()

    def keep(line: str) -> bool:
        if not audit.is_acl_detail(line):
            return False
        refusal = audit.feed(line)
        if refusal is not None:
            log.warning("%s", refusal.line())
        return True

    capture_stdout(keep)
    return audit
