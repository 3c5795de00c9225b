"""deploy/services.yaml as typed records: which processes run and what each sends and receives.

The file is declarative (dora's manifests are the model): a service is a module run as
``python -m <module> <args>``, with the keys it publishes, subscribes to, answers and queries.
:func:`problems` checks a manifest against itself and against shared/contract; the launcher
refuses to start from a manifest with problems.
"""

from __future__ import annotations

import importlib
import string
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from shared.contract.catalog import query_schemas, stream_schemas
from shared.contract.topics import Topics
from shared.errors import PbdError

#: The manifest `make up` uses.
DEFAULT_MANIFEST = Path(__file__).resolve().parents[2] / "deploy" / "services.yaml"
#: What the launcher fills into ``args``: the hub's endpoint, the recordings folder, this run's
#: id, and the live viewer's ``host:port`` (empty when there is none).
PLACEHOLDERS = frozenset({"endpoint", "recordings", "run_id", "viewer"})


class ManifestError(PbdError, ValueError):
    """The manifest cannot be read; the text names the file and the entry."""


@dataclass(frozen=True)
class Queryable:
    """A key a process answers: the request schema (None: no payload) and the reply schema."""

    request: str | None
    reply: str


@dataclass(frozen=True)
class Process:
    """A service (started) or a tool (only declared): its name and its traffic.

    Keys are relative to the topic prefix; ``args`` may hold the :data:`PLACEHOLDERS`.
    """

    name: str
    module: str | None = None  # None for tools
    args: tuple[str, ...] = ()
    commands: tuple[str, ...] = ()  # a tool's pbd subcommands
    publishes: Mapping[str, str] = field(default_factory=dict)
    subscribes: Mapping[str, str] = field(default_factory=dict)
    queryables: Mapping[str, Queryable] = field(default_factory=dict)
    queries: tuple[str, ...] = ()
    # ``module:function`` calls a warm spare makes after its imports (the engine's kernels).
    preload: tuple[str, ...] = ()


@dataclass(frozen=True)
class Manifest:
    """The hub, the services in start order, the tools, and the setup commands."""

    hub: Process
    services: tuple[Process, ...]
    tools: tuple[Process, ...] = ()
    setup: tuple[tuple[str, ...], ...] = ()

    @property
    def started(self) -> tuple[Process, ...]:
        """Every process the launcher starts, hub first."""
        return (self.hub, *self.services)


def _strings(value: Any, where: str) -> tuple[str, ...]:
    if value is None:
        return ()
    if not isinstance(value, list) or not all(isinstance(v, str | int | float) for v in value):
        raise ManifestError(f"{where}: expected a list of words")
    return tuple(str(v) for v in value)


def _mapping(value: Any, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ManifestError(f"{where}: expected a map")
    return {str(k): v for k, v in value.items()}


def _preload(value: Any, where: str) -> tuple[str, ...]:
    calls = _strings(value, where)
    for call in calls:
        module, sep, function = call.partition(":")
        if not sep or not module or not function.isidentifier():
            raise ManifestError(f"{where}: {call!r}: expected module:function")
    return calls


def _process(entry: Any, where: str) -> Process:
    data = _mapping(entry, where)
    known = {"name", "module", "args", "commands", "publishes", "subscribes", "queryables"}
    known.update({"queries", "preload"})
    unknown = sorted(set(data) - known)
    if unknown:
        raise ManifestError(f"{where}.{unknown[0]}: unknown key (known: {sorted(known)})")
    if not isinstance(data.get("name"), str):
        raise ManifestError(f"{where}.name: required, a word")
    queryables = {}
    for key, spec in _mapping(data.get("queryables"), f"{where}.queryables").items():
        spec = _mapping(spec, f"{where}.queryables.{key}")
        if not isinstance(spec.get("reply"), str):
            raise ManifestError(f"{where}.queryables.{key}.reply: required, a schema")
        queryables[key] = Queryable(spec.get("request"), spec["reply"])
    return Process(
        name=data["name"],
        module=data.get("module"),
        args=_strings(data.get("args"), f"{where}.args"),
        commands=_strings(data.get("commands"), f"{where}.commands"),
        publishes=_mapping(data.get("publishes"), f"{where}.publishes"),
        subscribes=_mapping(data.get("subscribes"), f"{where}.subscribes"),
        queryables=queryables,
        queries=_strings(data.get("queries"), f"{where}.queries"),
        preload=_preload(data.get("preload"), f"{where}.preload"),
    )


def load_manifest(path: Path = DEFAULT_MANIFEST) -> Manifest:
    """Read a manifest; raises :class:`ManifestError` naming the bad entry."""
    try:
        doc = _mapping(yaml.safe_load(path.read_text()), str(path))
    except (OSError, yaml.YAMLError) as exc:
        raise ManifestError(f"{path}: {exc}") from None
    services = doc.get("services") or []
    tools = doc.get("tools") or []
    if not isinstance(services, list) or not isinstance(tools, list):
        raise ManifestError(f"{path}: services and tools are lists")
    return Manifest(
        hub=_process(doc.get("hub"), f"{path}: hub"),
        services=tuple(_process(e, f"{path}: services[{i}]") for i, e in enumerate(services)),
        tools=tuple(_process(e, f"{path}: tools[{i}]") for i, e in enumerate(tools)),
        setup=tuple(_strings(s, f"{path}: setup[{i}]") for i, s in enumerate(doc.get("setup", []))),
    )


def _runnable(module: str | None) -> bool:
    """Whether ``python -m module`` would run a ``main()`` (its __main__ imports cleanly)."""
    if module is None:
        return False
    try:
        entry = importlib.import_module(f"{module}.__main__")
    except ImportError:
        return False
    return callable(getattr(entry, "main", None))


def _placeholders(args: tuple[str, ...]) -> set[str]:
    """The ``{name}`` fields used in ``args``."""
    try:
        return {f for a in args for _, f, _, _ in string.Formatter().parse(a) if f is not None}
    except ValueError:  # an unmatched brace: str.format would fail on it too
        return {"<unmatched brace>"}


def problems(manifest: Manifest, pbd_commands: frozenset[str], prefix: str = "pbd") -> list[str]:
    """Everything wrong with ``manifest``, one line each (empty: it is sound).

    ``pbd_commands`` are the names of the registered ``pbd`` subcommands.
    """
    topics = Topics(prefix)
    streams = stream_schemas(topics)
    answers = query_schemas(topics)
    everyone = (*manifest.started, *manifest.tools)
    out: list[str] = []
    names = [p.name for p in everyone]
    if len(set(names)) != len(names):
        out.append(f"process names repeat: {names}")
    published = {k for p in everyone for k in p.publishes}
    answered = {k for p in everyone for k in p.queryables}
    for proc in everyone:
        for key, schema in (*proc.publishes.items(), *proc.subscribes.items()):
            want = streams.get(f"{prefix}/{key}")
            if want != schema:
                out.append(f"{proc.name}: {key}: schema {schema}, the contract says {want}")
        for key, spec in proc.queryables.items():
            want_q = answers.get(f"{prefix}/{key}")
            if want_q is None or (want_q.request, want_q.reply) != (spec.request, spec.reply):
                out.append(f"{proc.name}: queryable {key}: {spec}, the contract says {want_q}")
        out += [
            f"{proc.name}: subscribes to {k}, nobody publishes it"
            for k in proc.subscribes
            if k not in published
        ]
        out += [
            f"{proc.name}: queries {k}, nobody answers it"
            for k in proc.queries
            if k not in answered
        ]
        out += [
            f"{proc.name}: no pbd command {c!r}" for c in proc.commands if c not in pbd_commands
        ]
    for proc in manifest.started:
        unknown = sorted(_placeholders(proc.args) - PLACEHOLDERS)
        if unknown:
            out.append(f"{proc.name}: args: unknown placeholder {{{unknown[0]}}}")
        if not _runnable(proc.module):
            out.append(f"{proc.name}: module {proc.module!r} has no __main__ with a main()")
    for step in manifest.setup:
        if not step or step[0] not in pbd_commands:
            out.append(f"setup {list(step)}: not a pbd command")
    return out
