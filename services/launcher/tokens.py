"""Which services are alive, as their liveliness tokens say, followed for the whole run.

The launcher's readiness is the services' own: a service is up once its token
``<prefix>/alive/<name>`` is visible, and it is gone ~2 ms after its process dies (Zenoh drops
the token with the session). The launcher declares a token of its own,
``<prefix>/launcher/restarting/<name>``, while it is restarting a service, so that
``pbd status`` can tell a service that is being restarted (or crash-looping) from one that is
merely missing.
"""

from __future__ import annotations

import threading
import time

import zenoh

from shared.contract.topics import Topics


class AliveSet:
    """The names whose liveliness tokens are alive now; updated by a Zenoh subscriber."""

    def __init__(self, session: zenoh.Session, topics: Topics) -> None:
        self._topics = topics
        self._prefix = topics.alive("x")[: -len("x")]
        self._names: set[str] = set()
        self._changed = threading.Condition()
        self._session = session
        self._restarting: dict[str, zenoh.LivelinessToken] = {}
        # history=True: tokens declared before this subscriber count too.
        self._sub = session.liveliness().declare_subscriber(
            topics.alive_any(), self._on_sample, history=True
        )

    def _on_sample(self, sample: zenoh.Sample) -> None:
        name = str(sample.key_expr).removeprefix(self._prefix)
        with self._changed:
            if sample.kind == zenoh.SampleKind.PUT:
                self._names.add(name)
            else:
                self._names.discard(name)
            self._changed.notify_all()

    def __contains__(self, name: object) -> bool:
        with self._changed:
            return name in self._names

    def missing(self, names: list[str]) -> list[str]:
        """Those of ``names`` whose token is not alive now."""
        with self._changed:
            return [n for n in names if n not in self._names]

    def wait(self, name: str, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` [s] for ``name``'s token; whether it is alive."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while name not in self._names:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._changed.wait(left)
            return True

    def restarting(self, name: str, on: bool) -> None:
        """Declare (``on``) or undeclare the launcher's token saying ``name`` is restarting."""
        token = self._restarting.pop(name, None)
        if token is not None:
            token.undeclare()  # type: ignore[no-untyped-call]
        if on:
            key = self._topics.restarting(name)
            self._restarting[name] = self._session.liveliness().declare_token(key)

    def close(self) -> None:
        """Undeclare the subscriber and the tokens (before the session closes)."""
        for name in list(self._restarting):
            self.restarting(name, False)
        self._sub.undeclare()  # type: ignore[no-untyped-call]
