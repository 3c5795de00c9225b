"""Whether a hub's endpoints reach beyond this machine, and so must not be plain TCP.

An endpoint is ``proto/address[?metadata][#config]``. It stays on this machine when its host is
a loopback address (127.0.0.0/8, ::1), ``localhost``, or it is a local socket (``unixsock-*``,
``unixpipe``); anything else, ``0.0.0.0`` and ``[::]`` included, is reachable from the network.
"""

from __future__ import annotations

import ipaddress
from collections.abc import Sequence

#: Protocols whose endpoints name a local socket or pipe, not a network address.
LOCAL_PROTOCOLS = ("unixsock-stream", "unixsock-dgram", "unixpipe", "vsock")

#: Protocols that encrypt and authenticate (with an identity: mutual TLS).
SECURE_PROTOCOLS = ("tls", "quic")


def host_of(endpoint: str) -> tuple[str, str]:
    """``("tcp", "10.0.0.2")`` from ``"tcp/10.0.0.2:7447#iface=eth0"`` (brackets stripped)."""
    proto, _, rest = endpoint.partition("/")
    address = rest.split("#", 1)[0].split("?", 1)[0]
    host, sep, _port = address.rpartition(":")
    if not sep:
        host = address
    return proto, host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    """Whether ``endpoint`` is reachable from this machine only."""
    proto, host = host_of(endpoint)
    if proto in LOCAL_PROTOCOLS:
        return True
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name other than localhost: it may resolve to anything


def exposed_plain(endpoints: Sequence[str]) -> list[str]:
    """The endpoints that reach beyond this machine without TLS."""
    return [e for e in endpoints if not is_loopback(e) and host_of(e)[0] not in SECURE_PROTOCOLS]
