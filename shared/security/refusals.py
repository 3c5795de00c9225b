"""Which refusals of the access control the hub logs: bounded per identity and action.

Each (identity, action, key) is logged once, up to :data:`MAX_KEYS_PER_KIND` distinct keys per
(identity, action). Beyond that an identity sending to ever new keys (``pbd/junk/<i>``) is not
logged key by key: its refusals are counted, and a summary line says how many there were every
:data:`SUMMARY_PERIOD_S` while they go on. One identity filling its share therefore silences
nobody else, and memory stays bounded: at most :data:`MAX_KINDS` (identity, action) pairs of
at most :data:`MAX_KEYS_PER_KIND` keys each (an identity is a certificate's common name, so the
cell has a handful; pairs beyond the bound share one count).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

#: Distinct keys logged one by one per (identity, action); beyond, refusals are counted.
MAX_KEYS_PER_KIND = 50

#: Most (identity, action) pairs kept apart; later ones share the count of :data:`OTHERS`.
MAX_KINDS = 64

#: How often a summary of the refusals not logged one by one is written, while there are any [s].
SUMMARY_PERIOD_S = 60.0

#: The (identity, action) pair of the pairs beyond :data:`MAX_KINDS`.
OTHERS = ("further identities and actions", "")


@dataclass(frozen=True)
class Refusal:
    """One denied message: who (common name, or the zid when unknown), what, where."""

    identity: str
    zid: str
    action: str
    key: str

    def line(self) -> str:
        """The log line (without the logger's prefix)."""
        return (
            f"refused: {self.identity} may not {self.action} on {self.key} "
            f"(zid {self.zid}; logged once per identity, action and key)"
        )


@dataclass(frozen=True)
class Summary:
    """``count`` refusals of ``identity`` doing ``action`` not logged one by one since ``since``."""

    identity: str
    action: str
    count: int
    since: float  # [s] Unix time of the first one counted

    def line(self) -> str:
        """The log line (without the logger's prefix)."""
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(self.since))
        what = f"{self.identity} {self.action}".strip()
        plural = "" if self.count == 1 else "s"
        return (
            f"refused: {self.count} more refusal{plural} of {what} since "
            f"{stamp} (beyond {MAX_KEYS_PER_KIND} keys logged one by one; a summary every "
            f"{SUMMARY_PERIOD_S:g} s while they go on)"
        )


@dataclass
class _Kind:
    """The refusals of one (identity, action): keys logged, and the count not logged since."""

    keys: set[str] = field(default_factory=set)
    count: int = 0
    since: float = 0.0  # [s] first refusal counted since the last summary
    summarised: float = 0.0  # [s] when the last summary was written (0: none yet)


class RefusalLog:
    """Decides, refusal by refusal, what to log (not thread-safe: the caller holds a lock)."""

    def __init__(self, clock: Callable[[], float] = time.time) -> None:
        self._clock = clock
        self._kinds: dict[tuple[str, str], _Kind] = {}

    def admit(self, refusal: Refusal) -> Refusal | Summary | None:
        """``refusal`` the first time it is seen while its kind has room, a :class:`Summary`
        when one is due, else None."""
        kind = self._kind((refusal.identity, refusal.action))
        if refusal.key in kind.keys:
            return None
        if len(kind.keys) < MAX_KEYS_PER_KIND and kind is not self._kinds.get(OTHERS):
            kind.keys.add(refusal.key)
            return refusal
        now = self._clock()
        if kind.count == 0:
            kind.since = now
        kind.count += 1
        # The first refusal beyond the bound is summed up at once: the log says it stops there.
        if now - kind.summarised >= SUMMARY_PERIOD_S:
            return self._summary(refusal.identity, refusal.action, kind, now)
        return None

    def due(self) -> list[Summary]:
        """The summaries whose period has passed with refusals counted (the hub asks every
        :data:`SUMMARY_PERIOD_S`, so that the last of a burst is not left unsaid)."""
        now = self._clock()
        return [
            self._summary(*pair, kind, now)
            for pair, kind in self._kinds.items()
            if kind.count and now - kind.summarised >= SUMMARY_PERIOD_S
        ]

    def _kind(self, pair: tuple[str, str]) -> _Kind:
        kind = self._kinds.get(pair)
        if kind is None:
            if len(self._kinds) >= MAX_KINDS:
                pair = OTHERS
            kind = self._kinds.setdefault(pair, _Kind())
        return kind

    def _summary(self, identity: str, action: str, kind: _Kind, now: float) -> Summary:
        if kind is self._kinds.get(OTHERS):
            identity, action = OTHERS
        summary = Summary(identity, action, kind.count, kind.since)
        kind.count, kind.summarised = 0, now
        return summary
