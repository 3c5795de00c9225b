"""The demostore: list, get, put, export and delete the stored demonstrations.

A demonstration is a :class:`~shared.contract.messages.DemonstrationMsg`: ``times`` (n,) [s],
``poses`` (n, 7) tool poses in the world (= robot base) frame ``[x, y, z, qx, qy, qz, qw]``,
``references`` (their poses at demonstration time, radius [m]), ``gripper`` (n,) [m] or None,
``extras`` (one record per sample, or none). Files are ``pbd.demonstration/1`` JSON
(docs/formats.md), read and written by :mod:`shared.formats` (imported only when a file is).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from shared.contract.codec import M, encode
from shared.contract.demostore_api import DemoCatalog, DemoDeleted, DemoInfo, DemoRef
from shared.contract.messages import DemonstrationMsg

from .errors import Refused, UnknownName

if TYPE_CHECKING:
    from .link import Link


class Stored(NamedTuple):
    """What a put stored: the name and version (the latest one when ``unchanged``)."""

    ref: DemoRef
    samples: int
    unchanged: bool = False


def read_file(path: str | Path, name: str | None = None) -> DemonstrationMsg:
    """A ``pbd.demonstration/1`` file as a message (``name`` replaces the file's);
    :class:`~shared.formats.FormatError` names the file and field of bad input."""
    from shared.contract.convert import demonstration_to_msg
    from shared.formats import read_demonstration

    demo = read_demonstration(path)
    if name is not None:
        demo = dataclasses.replace(demo, name=name)
    return demonstration_to_msg(demo)


def to_json(demo: DemonstrationMsg) -> str:
    """``demo`` as a ``pbd.demonstration/1`` JSON document (the text of a file)."""
    from shared.contract.convert import demonstration_from_msg
    from shared.formats import dumps_demonstration

    return dumps_demonstration(demonstration_from_msg(demo))


def same_data(a: DemonstrationMsg, b: DemonstrationMsg) -> bool:
    """Whether two demonstrations hold the same data, their versions aside."""
    # The encoding is canonical for equal data (raw float64 bytes, fields in order).
    return encode(dataclasses.replace(a, version=0)) == encode(dataclasses.replace(b, version=0))


class Demos:
    """The demostore (``services.demostore``); reach it as ``cell.demos``."""

    def __init__(self, link: Link) -> None:
        self._link = link

    def list(self, timeout_s: float | None = None) -> tuple[DemoInfo, ...]:
        """Every stored name with its latest version, sorted by name."""
        link = self._link
        catalog = link.request(link.topics.demostore("list"), None, DemoCatalog, timeout_s)
        return catalog.demos

    def get(
        self, name: str, version: int | None = None, timeout_s: float | None = None
    ) -> DemonstrationMsg:
        """Demonstration ``name`` (``version`` None: the latest); :class:`UnknownName` when
        the store has no such name."""
        return self._named("get", name, version, DemonstrationMsg, timeout_s)

    def put(
        self,
        demo: DemonstrationMsg | str | Path,
        name: str | None = None,
        if_changed: bool = False,
        timeout_s: float | None = None,
    ) -> Stored:
        """Store ``demo`` (a message or a ``pbd.demonstration/1`` file) as a new version of its
        name (or of ``name``). ``if_changed``: store nothing when the latest version holds the
        same data (then ``Stored.unchanged``)."""
        link = self._link
        if isinstance(demo, (str, Path)):
            msg = read_file(demo, name)
        else:
            msg = demo if name is None else dataclasses.replace(demo, name=name)
        if if_changed:
            try:
                latest = self.get(msg.name, timeout_s=timeout_s)
            except UnknownName:
                pass
            else:
                if same_data(latest, msg):
                    return Stored(DemoRef(msg.name, latest.version), msg.times.size, True)
        ref = link.request(link.topics.demostore("put"), msg, DemoRef, timeout_s)
        return Stored(ref, msg.times.size)

    def export(
        self,
        name: str,
        path: str | Path | None = None,
        version: int | None = None,
        timeout_s: float | None = None,
    ) -> str:
        """Demonstration ``name`` as ``pbd.demonstration/1`` JSON text, also written to
        ``path`` when given."""
        text = to_json(self.get(name, version, timeout_s))
        if path is not None:
            from shared.formats.json_io import write_text

            write_text(path, text)
        return text

    def delete(
        self, name: str, version: int | None = None, timeout_s: float | None = None
    ) -> DemoDeleted:
        """Mark ``name``'s ``version`` (None: every version) deleted; the versions it marked.
        Deletion is soft: version numbers are never reused."""
        return self._named("delete", name, version, DemoDeleted, timeout_s)

    def _named(
        self, op: str, name: str, version: int | None, reply: type[M], timeout_s: float | None
    ) -> M:
        """The store's ``op`` on ``name``/``version``; :class:`UnknownName` for a name it lacks."""
        link = self._link
        try:
            return link.request(link.topics.demostore(op), DemoRef(name, version), reply, timeout_s)
        except Refused as exc:
            raise self._unknown(exc, name, version, timeout_s) from None

    def _unknown(
        self, exc: Refused, name: str, version: int | None, timeout_s: float | None
    ) -> Refused:
        """:class:`UnknownName` with the stored names when ``name`` is not stored, else ``exc``."""
        if exc.code != "not_found":
            return exc
        known = [d.name for d in self.list(timeout_s)]
        if version is not None and name in known:
            return exc  # the name is there, not that version: the store's message says so
        return UnknownName("demonstration", name, known)
