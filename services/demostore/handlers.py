"""The demostore's request handlers: bytes in, bytes out, no Zenoh (the adapter is service.py).

Each handler decodes its request, runs one store operation and encodes the reply. :func:`handle`
turns every failure into an encoded :class:`~shared.contract.messages.ErrorReply`, so a malformed
or unlucky request gets an answer and never takes the service down.
"""

from __future__ import annotations

import logging
import sqlite3
from collections.abc import Callable

from shared.contract.codec import DecodeError, decode, encode
from shared.contract.demostore_api import DemoCatalog, DemoDeleted, DemoRef
from shared.contract.fields import InvalidMessage
from shared.contract.messages import DemonstrationMsg
from shared.service.replies import error_payload as _error

from .store import DemoNotFound, DemoStore

log = logging.getLogger("services.demostore")

Handler = Callable[[DemoStore, bytes], bytes]


def put(store: DemoStore, payload: bytes) -> bytes:
    """DemonstrationMsg → DemoRef with the new version."""
    demo = decode(payload, DemonstrationMsg)
    version = store.put(demo)
    log.info("stored %r version %d (%d samples)", demo.name, version, demo.times.shape[0])
    return encode(DemoRef(demo.name, version))


def get(store: DemoStore, payload: bytes) -> bytes:
    """DemoRef → the stored DemonstrationMsg bytes, unchanged."""
    ref = decode(payload, DemoRef)
    return store.get(ref.name, ref.version).payload


def catalog(store: DemoStore, payload: bytes) -> bytes:
    """(anything) → DemoCatalog; the request payload is ignored."""
    return encode(DemoCatalog(tuple(store.catalog())))


def delete(store: DemoStore, payload: bytes) -> bytes:
    """DemoRef → DemoDeleted with the versions now marked deleted."""
    ref = decode(payload, DemoRef)
    versions = store.delete(ref.name, ref.version)
    log.info("deleted %r versions %s", ref.name, versions)
    return encode(DemoDeleted(ref.name, tuple(versions)))


#: Handler of each operation of shared.contract.topics.DEMOSTORE_OPS.
HANDLERS: dict[str, Handler] = {"put": put, "get": get, "list": catalog, "delete": delete}


def handle(store: DemoStore, op: str, payload: bytes) -> tuple[bool, bytes]:
    """Run operation ``op``; return ``(True, reply)`` or ``(False, encoded ErrorReply)``."""
    try:
        return True, HANDLERS[op](store, payload)
    except DecodeError as exc:
        return False, _error("bad_request", f"{op}: {exc}")
    except DemoNotFound as exc:
        return False, _error("not_found", str(exc))
    except (sqlite3.Error, InvalidMessage, OSError) as exc:
        log.error("%s failed: %s", op, exc)
        return False, _error("internal", f"{op}: {type(exc).__name__}: {exc}")
    except Exception as exc:  # a bug: answer, log the trace, keep serving
        log.exception("%s failed unexpectedly", op)
        return False, _error("internal", f"{op}: {type(exc).__name__}: {exc}")
