"""The demostore's SQLite store and request handlers, on a real file, without Zenoh."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from services.demostore.handlers import handle
from services.demostore.store import DemoNotFound, DemoStore
from shared.contract import (
    DemoCatalog,
    DemoDeleted,
    DemonstrationMsg,
    DemoRef,
    ErrorReply,
    decode,
    encode,
)

UNIT = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def demo(name: str, x: float, n: int = 5) -> DemonstrationMsg:
    """A demonstration whose poses all sit at height ``x`` [m], to tell versions apart."""
    poses = np.tile(UNIT, (n, 1))
    poses[:, 2] = x
    return DemonstrationMsg(name, np.linspace(0.0, 1.0, n), poses)


@pytest.fixture
def store(tmp_path: Path) -> Iterator[DemoStore]:
    with DemoStore(tmp_path / "sub" / "demos.sqlite") as s:
        yield s


def test_put_always_adds_a_version(store: DemoStore) -> None:
    assert [store.put(demo("pour", x)) for x in (0.1, 0.2, 0.3)] == [1, 2, 3]
    assert store.put(demo("wipe", 1.0)) == 1
    assert store.versions("pour") == [1, 2, 3]
    got = store.get("pour", 2).message()
    assert got.version == 2 and got.poses[0, 2] == 0.2
    latest = store.get("pour")
    assert latest.version == 3 and latest.message().poses[0, 2] == 0.3


def test_put_ignores_the_senders_version(store: DemoStore) -> None:
    store.put(demo("pour", 0.1))
    sent = DemonstrationMsg("pour", np.array([0.0, 1.0]), np.tile(UNIT, (2, 1)), version=42)
    assert store.put(sent) == 2
    assert store.get("pour").message().version == 2


def test_catalog_lists_latest_live_versions(store: DemoStore) -> None:
    assert store.catalog() == []
    for name, x in [("wipe", 0.0), ("pour", 0.1), ("pour", 0.2)]:
        store.put(demo(name, x))
    listed = store.catalog()
    assert [(d.name, d.latest_version, d.versions) for d in listed] == [
        ("pour", 2, 2),
        ("wipe", 1, 1),
    ]
    assert listed[0].created_at >= listed[1].created_at > 0


def test_delete_is_soft_and_versions_are_never_reused(store: DemoStore) -> None:
    for x in (0.1, 0.2, 0.3):
        store.put(demo("pour", x))
    assert store.delete("pour", 3) == [3]
    assert store.get("pour").version == 2  # latest live version
    with pytest.raises(DemoNotFound, match="no live version 3"):
        store.get("pour", 3)
    assert store.put(demo("pour", 0.4)) == 4  # not 3 again
    assert store.delete("pour") == [1, 2, 4]
    assert store.catalog() == []
    with pytest.raises(DemoNotFound, match="no live versions to delete"):
        store.delete("pour")
    # The rows stay: soft deletion keeps the data for recovery.
    raw = sqlite3.connect(store.path).execute("SELECT COUNT(*), SUM(deleted) FROM demo_versions")
    assert raw.fetchone() == (4, 4)


def test_unknown_name(store: DemoStore) -> None:
    with pytest.raises(DemoNotFound, match="'nope' has no live version"):
        store.get("nope")
    assert store.versions("nope") == []


def test_reopened_store_keeps_everything(tmp_path: Path) -> None:
    path = tmp_path / "demos.sqlite"
    with DemoStore(path) as store:
        store.put(demo("pour", 0.1))
        store.put(demo("pour", 0.2))
        store.delete("pour", 1)
    with DemoStore(path) as store:
        assert store.versions("pour") == [2]
        assert store.get("pour").message().poses[0, 2] == 0.2
        assert store.integrity_ok()
        mode = store._db.execute("PRAGMA journal_mode").fetchone()[0]
        assert mode == "wal"


def test_handlers_answer_every_operation(store: DemoStore) -> None:
    ok, reply = handle(store, "put", encode(demo("pour", 0.1)))
    assert ok and decode(reply, DemoRef) == DemoRef("pour", 1)
    ok, reply = handle(store, "get", encode(DemoRef("pour")))
    assert ok and decode(reply, DemonstrationMsg).version == 1
    ok, reply = handle(store, "list", b"")
    assert ok and [d.name for d in decode(reply, DemoCatalog).demos] == ["pour"]
    ok, reply = handle(store, "delete", encode(DemoRef("pour", 1)))
    assert ok and decode(reply, DemoDeleted) == DemoDeleted("pour", (1,))


@pytest.mark.parametrize(
    ("op", "payload", "code", "text"),
    [
        ("put", b"\x00not msgpack", "bad_request", "put: payload: not a msgpack message"),
        (
            "put",
            encode(DemoRef("pour")),
            "bad_request",
            "expected pbd.demonstration, got pbd.demo_ref",
        ),
        ("get", b"", "bad_request", "get: payload"),
        ("get", encode(DemoRef("nope")), "not_found", "'nope' has no live version"),
        ("delete", encode(DemoRef("nope", 2)), "not_found", "no live version 2 to delete"),
    ],
)
def test_handlers_turn_failures_into_error_replies(
    store: DemoStore, op: str, payload: bytes, code: str, text: str
) -> None:
    ok, reply = handle(store, op, payload)
    err = decode(reply, ErrorReply)
    assert not ok and err.code == code and text in err.message
