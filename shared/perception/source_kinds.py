"""The one registry of frame source kinds, read by ``pbd perceive`` and the perception service.

A kind turns a location string (a device index, a path) into an unopened
:class:`~shared.perception.sources.FrameSource`:

- ``camera``: ``N``, the V4L2 device ``/dev/videoN``, stamped with the wall clock on arrival;
- ``video``: a video file, stamped ``index / fps``;
- ``images``: a folder of images (or one image), stamped ``index · period_s``;
- ``synthetic``: a YAML scene file of rendered markers (:func:`.synthetic.read_synthetic_scene`),
  stamped ``index / fps``.

This module sits above :mod:`.sources` and :mod:`.synthetic` (it imports both, neither imports
it), so that no two modules import each other. A new kind is one :func:`register_source` call;
the contract tests (tests/unit/perception/test_source_contract.py) fail for a registered kind they
have no case for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .errors import SourceUnavailable
from .sources import IMAGE_SUFFIXES, FrameSource, ImageFolder, V4L2Camera, VideoFile
from .synthetic import read_synthetic_scene


@dataclass(frozen=True)
class SourceOptions:
    """What a location string does not say.

    Attributes:
        period_s: spacing of the stamps of sources with no clock of their own (an image folder)
            [s].
    """

    period_s: float = 1.0 / 30.0


@dataclass(frozen=True)
class SourceKind:
    """One kind of frame source.

    Attributes:
        name: the kind, as ``pbd perceive`` guesses it and ``--source KIND:LOCATION`` names it.
        make: location, options → an unopened source.
        live: frames are stamped with the wall clock (a device); else stamps count from the
            start of the stream [s].
        usage: what the location is, for messages (``camera:N``).
        valid: whether a location can name a source of this kind at all (checked before
            anything is opened).
    """

    name: str
    make: Callable[[str, SourceOptions], FrameSource]
    live: bool
    usage: str
    valid: Callable[[str], bool] = bool


#: The registered kinds, by name.
SOURCE_KINDS: dict[str, SourceKind] = {}


def register_source(kind: SourceKind) -> None:
    """Make ``kind`` available to :func:`open_source` (and to ``--source``); names are unique."""
    if kind.name in SOURCE_KINDS:
        raise ValueError(f"frame source kind {kind.name!r} is already registered")
    SOURCE_KINDS[kind.name] = kind


register_source(
    SourceKind(
        "camera",
        lambda location, _: V4L2Camera(int(location)),
        live=True,
        usage="camera:N",
        valid=str.isdigit,
    )
)
register_source(SourceKind("video", lambda location, _: VideoFile(location), False, "video:PATH"))
register_source(
    SourceKind(
        "images",
        lambda location, options: ImageFolder(location, period_s=options.period_s),
        live=False,
        usage="images:DIR",
    )
)
register_source(
    SourceKind(
        "synthetic",
        lambda location, _: read_synthetic_scene(location),
        live=False,
        usage="synthetic:SCENE.yml",
    )
)


def guess_kind(location: str) -> str:
    """``camera`` for a number, ``images`` for a folder or an image file, ``synthetic`` for a
    YAML scene, else ``video``."""
    if location.isdigit():
        return "camera"
    path = Path(location)
    if path.suffix.lower() in (".yml", ".yaml"):
        return "synthetic"
    if path.is_dir() or path.suffix.lower() in IMAGE_SUFFIXES:
        return "images"
    return "video"


def open_source(
    location: str, kind: str | None = None, options: SourceOptions | None = None
) -> FrameSource:
    """An unopened source for ``location`` of ``kind`` (guessed when None); raises
    :class:`SourceUnavailable` for a kind that is not registered or a location it cannot take.

    A synthetic scene file is read here (its errors name the file and the field).
    """
    kind = guess_kind(location) if kind is None else kind
    entry = SOURCE_KINDS.get(kind)
    if entry is None:
        raise SourceUnavailable(
            location, None, f"unknown source kind {kind!r} (known: {sorted(SOURCE_KINDS)})"
        )
    if not entry.valid(location):
        raise SourceUnavailable(location, None, f"not a location of kind {kind}: {entry.usage}")
    return entry.make(location, options or SourceOptions())
