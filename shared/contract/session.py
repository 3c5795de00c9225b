"""Zenoh sessions for the services: configuration from ``deploy/zenoh/*.json5``, and queries.

Two profiles: ``"hub"`` (a router listening on tcp/127.0.0.1:7447) and ``"client"`` (every other
service: connects to the hub, waits for it when started first and reconnects after a restart).
Both have multicast scouting off, so processes on the same LAN do not join by accident; pass
``listen``/``connect`` endpoints to leave loopback.

:func:`query` turns Zenoh's reply conventions into exceptions: no matching queryable returns no
reply at all (:class:`ServiceUnavailable`), a queryable that does not answer in time produces an
error reply ``b"Timeout"`` (:class:`QueryTimeout`), and a service's own error reply carries an
:class:`~shared.contract.messages.ErrorReply` (:class:`RemoteError`).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import zenoh

from shared.errors import PbdError
from shared.security.identity import Identity
from shared.security.profiles import apply_identity, secure_profile

from .codec import DecodeError, M, Message, decode, encode
from .messages import ErrorReply

#: Where the profiles live (the repository's deploy/zenoh).
DEPLOY_ZENOH = Path(__file__).resolve().parents[2] / "deploy" / "zenoh"

PROFILES = ("hub", "client")

#: Log level of the Rust libraries (zenoh, rerun) unless RUST_LOG says otherwise: errors only.
#: Rerun would otherwise warn once per recording file about the footer the recorder leaves out
#: on purpose (shared/recording/recorder.py); rerun reads RUST_LOG when it is first imported.
RUST_LOG_DEFAULT = "error"


def init_rust_logging() -> None:
    """Zenoh's log level from RUST_LOG, else :data:`RUST_LOG_DEFAULT`."""
    zenoh.init_log_from_env_or(RUST_LOG_DEFAULT)


class ServiceError(PbdError):
    """A query to a service did not produce a reply."""


class ServiceUnavailable(ServiceError):
    """No service answered: it is not running, or the hub is unreachable."""


class QueryTimeout(ServiceUnavailable):
    """A service received the query but did not answer within the timeout."""


class RemoteError(ServiceError):
    """The service refused the request; ``code`` is an :class:`ErrorReply` code."""

    def __init__(self, code: str, message: str) -> None:
        self.code = code
        self.message = message
        super().__init__(f"{code}: {message}")


def load_config(
    profile: str | Path = "client",
    *,
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    connect_timeout_s: float | None = None,
    identity: Path | None = None,
) -> zenoh.Config:
    """A Zenoh config from a profile name (``"hub"``, ``"client"``) or a json5 file path.

    ``listen``/``connect`` replace the file's endpoints (e.g. ``tcp/127.0.0.1:7448``).
    ``connect_timeout_s`` bounds how long a client waits for the hub before :func:`zenoh.open`
    fails [s]; None keeps the profile's (the client profile waits forever). ``identity`` (a
    directory of ``pbd secure init``) selects the profile's TLS counterpart
    (``hub-secure``, ``client-secure``) and its certificate (docs/security.md); a plain
    ``tcp/`` endpoint is then refused with :class:`~shared.security.identity.SecurityError`.
    """
    if isinstance(profile, str) and profile in PROFILES:
        name = profile if identity is None else secure_profile(profile)
        path = DEPLOY_ZENOH / f"{name}.json5"
    else:
        path = Path(profile)
    if not path.is_file():
        raise FileNotFoundError(f"zenoh config {path}: no such file (profiles: {PROFILES})")
    config = zenoh.Config.from_file(str(path))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if connect_timeout_s is not None:
        config.insert_json5("connect/timeout_ms", json.dumps(int(connect_timeout_s * 1000)))
    if identity is not None:
        apply_identity(config, Identity(identity))
    return config


def query(
    session: zenoh.Session, key: str, payload: bytes | None = None, timeout_s: float = 5.0
) -> bytes:
    """Send a query to ``key`` and return the first successful reply's payload.

    Raises :class:`RemoteError` if the service replied with an error, :class:`QueryTimeout` if
    it did not answer within ``timeout_s`` [s], :class:`ServiceUnavailable` if nothing matched.
    Blocks the calling thread (which then ignores Ctrl-C): call it from workers in services.
    """
    timed_out = False
    remote: RemoteError | None = None
    for reply in session.get(key, payload=payload, timeout=timeout_s):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
        raw = reply.err.payload.to_bytes() if reply.err is not None else b""
        if raw == b"Timeout":  # Zenoh's own timeout reply; may arrive more than once
            timed_out = True
            continue
        try:
            err = decode(raw, ErrorReply)
            remote = RemoteError(err.code, err.message)
        except DecodeError:
            remote = RemoteError("internal", raw[:200].decode("utf-8", "replace"))
    if remote is not None:
        raise remote
    if timed_out:
        raise QueryTimeout(f"{key}: no answer within {timeout_s} s")
    raise ServiceUnavailable(f"{key}: no service answers (is it running and the hub reachable?)")


def request(
    session: zenoh.Session,
    key: str,
    msg: Message | None,
    reply_cls: type[M],
    timeout_s: float = 5.0,
) -> M:
    """:func:`query` with a typed request (or none) and a typed, validated reply."""
    payload = None if msg is None else encode(msg)
    return decode(query(session, key, payload, timeout_s), reply_cls)


def wait_for_token(session: zenoh.Session, key: str, timeout_s: float) -> None:
    """Block until a liveliness token matching ``key`` is alive, or raise ServiceUnavailable."""
    alive = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            alive.set()

    # history=True also reports tokens declared before this subscriber.
    with session.liveliness().declare_subscriber(key, on_sample, history=True):
        if not alive.wait(timeout_s):
            raise ServiceUnavailable(f"{key}: no liveliness token within {timeout_s} s")


def wait_for_router(session: zenoh.Session, timeout_s: float, poll_s: float = 0.02) -> None:
    """Block until ``session`` is connected to a router (the hub), or raise ServiceUnavailable."""
    deadline = time.monotonic() + timeout_s
    while not session.info.routers_zid():
        if time.monotonic() > deadline:
            raise ServiceUnavailable(f"no hub connected within {timeout_s} s")
        time.sleep(poll_s)


def open_client(
    connect: Sequence[str],
    connect_timeout_s: float | None,
    stop: threading.Event,
    identity: Path | None = None,
) -> zenoh.Session | None:
    """A service's client session of the hub at ``connect`` (empty: the client profile's
    default), opened as :func:`open_unless_stopped` does; None when ``stop`` came first.
    With ``identity`` the session is TLS with that certificate (:func:`load_config`)."""
    config = load_config(
        "client", connect=connect, connect_timeout_s=connect_timeout_s, identity=identity
    )
    return open_unless_stopped(config, stop)


def open_unless_stopped(config: zenoh.Config, stop: threading.Event) -> zenoh.Session | None:
    """Open a session, giving up when ``stop`` is set first (then return None).

    A client's :func:`zenoh.open` blocks until the hub answers, and a blocked main thread would
    not run the SIGTERM handler; so the open runs in a daemon thread (which an exiting
    interpreter abandons) while the main thread watches ``stop``.
    """
    opened: list[zenoh.Session] = []
    failed: list[BaseException] = []
    done = threading.Event()

    def open_session() -> None:
        try:
            session = zenoh.open(config)
            if stop.is_set():  # the caller gave up meanwhile: nobody else would close it
                session.close()  # type: ignore[no-untyped-call]
            opened.append(session)
        except BaseException as exc:  # re-raised in the caller's thread
            failed.append(exc)
        done.set()

    threading.Thread(target=open_session, name="zenoh-open", daemon=True).start()
    while not done.wait(0.05):
        if stop.is_set():
            return None
    if failed:
        raise failed[0]
    return opened[0]


def has_subscribers(publisher: zenoh.Publisher) -> bool:
    """Whether a subscriber matching ``publisher``'s key is routed to it now.

    ``bool(publisher.matching_status)`` is always True: the flag is its ``matching`` attribute
    (the 1.10 type stubs call the status a bool).
    """
    return bool(cast(Any, publisher.matching_status).matching)
