"""Requests and replies of the demostore's queryables (put, get, list, delete).

- put: request :class:`~shared.contract.messages.DemonstrationMsg`, reply :class:`DemoRef` with
  the version the store assigned (always a new one; nothing is overwritten);
- get: request :class:`DemoRef` (``version`` None = latest), reply ``DemonstrationMsg``;
- list: empty request, reply :class:`DemoCatalog`;
- delete: request :class:`DemoRef` (``version`` None = every version of the name), reply
  :class:`DemoDeleted`. Deletion is soft: the rows stay, version numbers are never reused.

Errors come back as :class:`~shared.contract.messages.ErrorReply` (``not_found``, ``bad_request``…).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from . import fields as f


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class DemoRef:
    """A stored demonstration: its name and version (None = the latest)."""

    SCHEMA: ClassVar[str] = "pbd.demo_ref/1"

    name: str
    version: int | None = None  # ≥ 1

    def __post_init__(self) -> None:
        _set(self, "name", f.name(self.name, "name"))
        if self.version is not None:
            _set(self, "version", f.integer(self.version, "version", minimum=1))


@dataclass(frozen=True)
class DemoInfo:
    """One name in the catalogue: its latest live version and when that was stored."""

    name: str
    latest_version: int  # ≥ 1
    versions: int  # number of live (not deleted) versions, ≥ 1
    created_at: float  # [s] Unix time the latest version was stored

    def __post_init__(self) -> None:
        _set(self, "name", f.name(self.name, "name"))
        _set(self, "latest_version", f.integer(self.latest_version, "latest_version", minimum=1))
        _set(self, "versions", f.integer(self.versions, "versions", minimum=1))
        _set(self, "created_at", f.real(self.created_at, "created_at", minimum=0.0))


@dataclass(frozen=True)
class DemoCatalog:
    """Every stored demonstration name with a live version, sorted by name."""

    SCHEMA: ClassVar[str] = "pbd.demo_catalog/1"
    BULK: ClassVar[bool] = True  # every name: a payload up to limits.MAX_PAYLOAD

    demos: tuple[DemoInfo, ...]

    def __post_init__(self) -> None:
        _set(self, "demos", f.records(self.demos, DemoInfo, "demos", key="name"))


@dataclass(frozen=True)
class DemoDeleted:
    """The versions a delete marked as deleted."""

    SCHEMA: ClassVar[str] = "pbd.demo_deleted/1"

    name: str
    versions: tuple[int, ...]

    def __post_init__(self) -> None:
        _set(self, "name", f.name(self.name, "name"))
        vs = tuple(f.integer(v, f"versions[{i}]", minimum=1) for i, v in enumerate(self.versions))
        _set(self, "versions", vs)
