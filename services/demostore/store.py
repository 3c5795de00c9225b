"""Versioned demonstrations in SQLite: every put adds a version, nothing is overwritten.

One table, ``demo_versions(name, version, created_at, deleted, payload)``; the payload is the
msgpack :class:`~shared.contract.messages.DemonstrationMsg` carrying its own name and version, so
a get returns the stored bytes as they are. Deletion is soft (``deleted = 1``) and version numbers
are never reused, so "pour v3" always means the same data.

Durability: WAL journal with ``synchronous=FULL`` and one ``BEGIN IMMEDIATE`` transaction per
write, so a version is on disk when :meth:`DemoStore.put` returns, and a process killed mid-write
leaves the database at its last commit. A store object belongs to one thread (sqlite3's rule);
the Zenoh service gives it a single worker thread. No Zenoh here: this class is tested alone.
"""

from __future__ import annotations

import dataclasses
import logging
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

from shared.contract.codec import decode, encode
from shared.contract.demostore_api import DemoInfo
from shared.contract.fields import InvalidMessage
from shared.contract.limits import MAX_INT
from shared.contract.messages import DemonstrationMsg
from shared.errors import PbdError

log = logging.getLogger("services.demostore")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS demo_versions (
    name TEXT NOT NULL,
    version INTEGER NOT NULL CHECK (version >= 1),
    created_at REAL NOT NULL,
    deleted INTEGER NOT NULL DEFAULT 0 CHECK (deleted IN (0, 1)),
    payload BLOB NOT NULL,
    PRIMARY KEY (name, version)
)
"""


class StoreError(PbdError):
    """Base of the store's errors."""


class DemoNotFound(StoreError, KeyError):
    """No live demonstration (or version) of that name."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "not found"


@dataclass(frozen=True)
class StoredDemo:
    """One stored version: the encoded DemonstrationMsg and its bookkeeping."""

    name: str
    version: int
    created_at: float  # [s] Unix time of the put
    payload: bytes  # encoded DemonstrationMsg with this name and version

    def message(self) -> DemonstrationMsg:
        """The decoded demonstration."""
        return decode(self.payload, DemonstrationMsg)


class DemoStore:
    """The demonstrations in one SQLite file (created with its directory if missing)."""

    def __init__(self, path: Path | str, *, check_same_thread: bool = True) -> None:
        """Open (or create) the store; ``check_same_thread=False`` lets the thread that opens
        it hand it to another one (the caller then guarantees one thread at a time)."""
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Autocommit mode: transactions are opened explicitly, so their extent is visible here.
        self._db = sqlite3.connect(
            self.path, isolation_level=None, check_same_thread=check_same_thread
        )
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA busy_timeout=5000")  # [ms] another process holding the lock
        self._db.execute(_SCHEMA)

    def close(self) -> None:
        """Close the database file."""
        self._db.close()

    def __enter__(self) -> DemoStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def put(self, demo: DemonstrationMsg) -> int:
        """Store ``demo`` as a new version of its name and return that version (1, 2, …).

        The message's own ``version`` is ignored; the stored copy carries the assigned one.
        """
        self._db.execute("BEGIN IMMEDIATE")  # take the write lock before reading the maximum
        try:
            (last,) = self._db.execute(
                "SELECT COALESCE(MAX(version), 0) FROM demo_versions WHERE name = ?", (demo.name,)
            ).fetchone()
            version = int(last) + 1
            payload = encode(dataclasses.replace(demo, version=version))
            self._db.execute(
                "INSERT INTO demo_versions (name, version, created_at, deleted, payload) "
                "VALUES (?, ?, ?, 0, ?)",
                (demo.name, version, time.time(), payload),
            )
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        return version

    def get(self, name: str, version: int | None = None) -> StoredDemo:
        """The latest live version of ``name``, or the given one; raises DemoNotFound."""
        if version is not None and not 1 <= version <= MAX_INT:
            # SQLite's INTEGER is int64: a larger number would raise OverflowError, not miss.
            raise DemoNotFound(f"demonstration {name!r} has no version {version}")
        sql = "SELECT name, version, created_at, payload FROM demo_versions "
        if version is None:
            sql += "WHERE name = ? AND deleted = 0 ORDER BY version DESC LIMIT 1"
            row = self._db.execute(sql, (name,)).fetchone()
        else:
            sql += "WHERE name = ? AND version = ? AND deleted = 0"
            row = self._db.execute(sql, (name, version)).fetchone()
        if row is None:
            which = "live version" if version is None else f"live version {version}"
            raise DemoNotFound(f"demonstration {name!r} has no {which}")
        return StoredDemo(name=row[0], version=row[1], created_at=row[2], payload=row[3])

    def versions(self, name: str) -> list[int]:
        """The live versions of ``name``, oldest first (empty if none)."""
        rows = self._db.execute(
            "SELECT version FROM demo_versions WHERE name = ? AND deleted = 0 ORDER BY version",
            (name,),
        ).fetchall()
        return [int(v) for (v,) in rows]

    def catalog(self) -> list[DemoInfo]:
        """Every name with a live version: latest version, count and its time, sorted by name."""
        rows = self._db.execute(
            "SELECT d.name, d.version, c.n, d.created_at FROM demo_versions AS d JOIN "
            "(SELECT name, MAX(version) AS v, COUNT(*) AS n FROM demo_versions "
            " WHERE deleted = 0 GROUP BY name) AS c ON d.name = c.name AND d.version = c.v "
            "ORDER BY d.name"
        ).fetchall()
        infos = []
        for name, version, count, created in rows:
            try:
                infos.append(
                    DemoInfo(name, latest_version=version, versions=count, created_at=created)
                )
            except InvalidMessage as exc:
                # A name stored before names were checked (a control character, a path): left
                # out of the list, which must not fail for all the others because of it.
                log.warning("catalogue: skipping a stored name: %s", exc)
        return infos

    def delete(self, name: str, version: int | None = None) -> list[int]:
        """Mark ``name`` (every version, or just ``version``) deleted; return those versions.

        Raises DemoNotFound when there is nothing live to delete.
        """
        self._db.execute("BEGIN IMMEDIATE")
        try:
            where = "name = ? AND deleted = 0" + ("" if version is None else " AND version = ?")
            params: tuple[str | int, ...] = (name,) if version is None else (name, version)
            rows = self._db.execute(
                f"SELECT version FROM demo_versions WHERE {where} ORDER BY version", params
            ).fetchall()
            self._db.execute(f"UPDATE demo_versions SET deleted = 1 WHERE {where}", params)
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        if not rows:
            which = "live versions" if version is None else f"live version {version}"
            raise DemoNotFound(f"demonstration {name!r} has no {which} to delete")
        return [int(v) for (v,) in rows]

    def integrity_ok(self) -> bool:
        """Whether SQLite's integrity check finds the file sound."""
        (result,) = self._db.execute("PRAGMA integrity_check").fetchone()
        return bool(result == "ok")
