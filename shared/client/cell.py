"""The connection to a running cell: :func:`connect` opens one Zenoh client session of the hub.

A :class:`Cell` is a context manager; leaving it closes every subscription it opened and then the
session (a session left open with a callback subscriber would hang the interpreter at exit).
Every call that waits takes a timeout [s]; none waits without one. The parts of the cell are
attributes: :attr:`Cell.scene`, :attr:`Cell.demos`, :attr:`Cell.engine`, :attr:`Cell.robot`,
:attr:`Cell.perception`.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

import zenoh

from shared.contract.session import init_rust_logging, load_config
from shared.contract.topics import DEFAULT_PREFIX, Topics
from shared.security.identity import SecurityError

from .demos import Demos
from .engine import Engine
from .errors import ClientError, HubUnreachable
from .link import Link
from .perception import Perception
from .robot import Robot
from .scene import SceneControl

#: Where ``make up`` starts the hub; ``endpoint=`` or ``$PBD_CONNECT`` choose another.
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
#: Where ``make up SECURE=1`` starts it (the default with an identity).
DEFAULT_SECURE_ENDPOINT = "tls/127.0.0.1:7447"


class Cell:
    """An open client session of the cell's hub, and its parts; use :func:`connect`.

    Attributes:
        link: the session, the topics and the default timeout every part uses
            (``link.session`` is the Zenoh session, for what the client does not cover).
        scene, demos, engine, robot, perception: the parts of the cell.
    """

    def __init__(
        self,
        session: zenoh.Session,
        topics: Topics,
        timeout_s: float = 10.0,
        identity: Path | None = None,
    ) -> None:
        self.link = Link(session, topics, timeout_s, identity)
        self.demos = Demos(self.link)
        self.engine = Engine(self.link, self.demos)
        self.scene = SceneControl(self.link, self.engine, self.demos)
        self.robot = Robot(self.link, self.engine, self.demos)
        self.perception = Perception(self.link)

    @property
    def session(self) -> zenoh.Session:
        """The Zenoh session."""
        return self.link.session

    @property
    def topics(self) -> Topics:
        """The key expressions under the cell's prefix."""
        return self.link.topics

    def alive(self) -> list[str]:
        """The services whose liveliness token is alive now (``hub``, ``engine``, …), sorted."""
        return self.link.alive()

    def restarting(self) -> list[str]:
        """The services the launcher is restarting now (they died; ``make logs`` says why)."""
        return self.link.restarting()

    def __enter__(self) -> Cell:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Close every subscription the cell opened, then the session (idempotent)."""
        self.link.close()


def connect(
    endpoint: str | None = None,
    *,
    identity: str | Path | None = None,
    prefix: str = DEFAULT_PREFIX,
    timeout_s: float = 10.0,
    connect_timeout_s: float = 1.0,
) -> Cell:
    """Open a client session of the cell's hub; use it as ``with connect() as cell: ...``.

    Args:
        endpoint: the hub, e.g. ``tcp/127.0.0.1:7447`` (default: ``$PBD_CONNECT``, else
            :data:`DEFAULT_ENDPOINT`, or :data:`DEFAULT_SECURE_ENDPOINT` with an identity).
        identity: an identity directory of ``pbd secure init`` for a secure hub (default:
            ``$PBD_IDENTITY``); the session is then mutual TLS (docs/security.md).
        prefix: the cell's topic prefix (``pbd``; ``pbd/cell1`` for a second cell).
        timeout_s: the default wait for a service's answer [s].
        connect_timeout_s: give up when the hub does not answer within this [s].

    Raises:
        HubUnreachable: no hub at the endpoint (or none that accepts the identity).
    """
    init_rust_logging()
    if identity is None and os.environ.get("PBD_IDENTITY"):
        identity = os.environ["PBD_IDENTITY"]
    ident = None if identity is None else Path(identity)
    if endpoint is None:
        endpoint = os.environ.get("PBD_CONNECT") or (
            DEFAULT_ENDPOINT if ident is None else DEFAULT_SECURE_ENDPOINT
        )
    try:
        topics = Topics(prefix)
    except ValueError as exc:
        raise ClientError(str(exc)) from None
    try:
        config = load_config(
            "client", connect=[endpoint], connect_timeout_s=connect_timeout_s, identity=ident
        )
    except SecurityError as exc:
        raise HubUnreachable(str(exc)) from None
    except zenoh.ZError as exc:
        raise HubUnreachable(f"endpoint {endpoint!r}: {exc}") from None
    try:
        session = zenoh.open(config)
    except zenoh.ZError:
        raise HubUnreachable(_no_hub(endpoint, ident)) from None
    return Cell(session, topics, timeout_s, ident)


def _no_hub(endpoint: str, identity: Path | None) -> str:
    if identity is None and endpoint.startswith("tls/"):
        return f"no hub at {endpoint}: TLS needs an identity (--identity or PBD_IDENTITY)"
    if identity is None:
        return f"no hub at {endpoint} (start it with make up)"
    return (
        f"no hub at {endpoint} accepts identity {identity} (is the hub up, with the same CA, "
        "and does its certificate name that host?)"
    )
