"""The link every part of the client shares: the Zenoh session, the topics, typed queries.

The parts (scene, demonstrations, engine, robot, perception) each hold the :class:`Link` of
their :class:`~shared.client.cell.Cell`; queries turn the contract's errors
(:mod:`shared.contract.session`) into the client's (:mod:`shared.client.errors`).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Protocol

import zenoh

from shared.contract.codec import DecodeError, M, Message
from shared.contract.session import (
    QueryTimeout,
    RemoteError,
    ServiceUnavailable,
    has_subscribers,
    request,
)
from shared.contract.topics import Topics

from .errors import Refused, Timeout, Unavailable

#: How often a wait looks again [s].
POLL_S = 0.02


class Closable(Protocol):
    """Anything the cell closes when it closes (subscriptions)."""

    def close(self) -> None: ...


class Link:
    """An open client session of the hub and what every part of the client does with it.

    Attributes:
        session: the Zenoh session (for what the client does not cover; docs/messages.md).
        topics: the key expressions under the cell's prefix.
        timeout_s: the default wait for a service's answer [s] (each call can give its own).
        identity: the identity directory in use, None on a plain (``make up``) hub.
    """

    def __init__(
        self, session: zenoh.Session, topics: Topics, timeout_s: float, identity: Path | None
    ) -> None:
        self.session = session
        self.topics = topics
        self.timeout_s = timeout_s
        self.identity = identity
        self._lock = threading.Lock()
        self._open: list[Closable] = []

    # -- the context manager -------------------------------------------------------------

    def close(self) -> None:
        """Close every subscription the cell opened, then the session (idempotent)."""
        with self._lock:
            opened, self._open = self._open, []
        for item in reversed(opened):
            item.close()
        self.session.close()  # type: ignore[no-untyped-call]

    def track(self, item: Closable) -> None:
        """Close ``item`` when the cell closes (subscriptions register themselves)."""
        with self._lock:
            self._open.append(item)

    def untrack(self, item: Closable) -> None:
        """``item`` was closed by its owner."""
        with self._lock:
            if item in self._open:
                self._open.remove(item)

    # -- queries -------------------------------------------------------------------------

    def wait_s(self, timeout_s: float | None) -> float:
        """``timeout_s``, or the cell's default when None [s]."""
        return self.timeout_s if timeout_s is None else timeout_s

    def request(
        self, key: str, msg: Message | None, reply_cls: type[M], timeout_s: float | None = None
    ) -> M:
        """A typed query to a service; the contract's errors become the client's."""
        wait = self.wait_s(timeout_s)
        try:
            return request(self.session, key, msg, reply_cls, wait)
        except RemoteError as exc:
            raise Refused(exc.code, exc.message) from None
        except QueryTimeout as exc:
            raise Timeout(str(exc)) from None
        except ServiceUnavailable as exc:
            raise self.unavailable(str(exc)) from None
        except DecodeError as exc:
            raise Refused(
                "internal", f"{key}: a reply that is no {reply_cls.__name__}: {exc}"
            ) from None

    def publisher(self, key: str, who: str, timeout_s: float) -> zenoh.Publisher:
        """A publisher on ``key`` once a subscriber (``who``: "engine", "robot") is routed to
        it: a new publisher is routed after ~0.2 s, and a put before that is lost.
        :class:`Unavailable` when none is within ``timeout_s`` [s]."""
        publisher = self.session.declare_publisher(key)
        deadline = time.monotonic() + timeout_s
        while not has_subscribers(publisher):
            if time.monotonic() > deadline:
                publisher.undeclare()  # type: ignore[no-untyped-call]
                raise self.unavailable(f"no {who} subscribes to {key} (is make up running?)")
            time.sleep(POLL_S)
        return publisher

    def unavailable(self, what: str) -> Unavailable:
        """:class:`Unavailable` for ``what``, naming the identity the hub may have refused."""
        if self.identity is None:
            return Unavailable(what)
        # The hub drops what an identity may not do without a word: say it may be that.
        return Unavailable(
            f"{what}; or the hub's access control refused it to identity {self.identity}"
        )

    def alive(self) -> list[str]:
        """The services whose liveliness token is alive now (``hub``, ``engine``, …), sorted."""
        prefix = self.topics.alive("x")[: -len("x")]
        replies = self.session.liveliness().get(self.topics.alive_any(), timeout=self.timeout_s)
        return sorted(str(r.ok.key_expr).removeprefix(prefix) for r in replies if r.ok is not None)

    def restarting(self) -> list[str]:
        """The services the launcher is restarting now (they died; ``make logs`` says why)."""
        prefix = self.topics.restarting("x")[: -len("x")]
        replies = self.session.liveliness().get(
            self.topics.restarting_any(), timeout=self.timeout_s
        )
        return sorted(str(r.ok.key_expr).removeprefix(prefix) for r in replies if r.ok is not None)
