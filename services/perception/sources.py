"""``--source``: which frames the service reads, and how their stamps become Unix time.

``synthetic`` alone is the simulated world (:mod:`.simworld`, built from ``--world``, the only
source the service makes itself); ``KIND:LOCATION`` is any kind of the one registry of frame
sources (:mod:`shared.perception.source_kinds`): ``camera:N`` a V4L2 device, ``video:PATH`` a video
file, ``images:DIR`` a folder of images (or one image), ``synthetic:SCENE.yml`` a rendered scene
file. Cameras and the simulated world stamp frames with the wall clock; the other stamps count
from the start of the stream, so the service adds the Unix time at which it opened the stream.
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.perception.source_kinds import SOURCE_KINDS, SourceOptions, open_source
from shared.perception.sources import FrameSource

#: ``--source`` without a location: the simulated world.
WORLD = "synthetic"


@dataclass(frozen=True)
class SourceSpec:
    """A parsed ``--source``: its kind and location (None for the simulated world)."""

    kind: str
    location: str | None = None

    @property
    def world(self) -> bool:
        """Whether this is the simulated world (which the service builds from ``--world``)."""
        return self.location is None

    @property
    def wall_clock(self) -> bool:
        """Whether the source stamps frames with Unix time (else: seconds since its start)."""
        return self.world or SOURCE_KINDS[self.kind].live

    @property
    def live(self) -> bool:
        """Whether errors are transient (a camera, the simulation) rather than a bad file."""
        return self.wall_clock

    def __str__(self) -> str:
        return self.kind if self.location is None else f"{self.kind}:{self.location}"


def _usage() -> str:
    return ", ".join([WORLD, *(kind.usage for kind in SOURCE_KINDS.values())])


def parse_source(text: str) -> SourceSpec:
    """``synthetic``, ``camera:0``, ``video:clip.mp4``, ``images:shots/``,
    ``synthetic:scene.yml``; ValueError naming what to write otherwise."""
    if text == WORLD:
        return SourceSpec(WORLD)
    kind, colon, location = text.partition(":")
    entry = SOURCE_KINDS.get(kind)
    if entry is None:
        raise ValueError(f"--source {text!r}: one of {_usage()}")
    if not (colon and location):
        raise ValueError(f"--source {text!r}: write {entry.usage}")
    if not entry.valid(location):
        raise ValueError(f"--source {text!r}: write {entry.usage}")
    return SourceSpec(kind, location)


def file_source(spec: SourceSpec, period_s: float) -> FrameSource:
    """The (unopened) source of a ``KIND:LOCATION`` spec; stamps of sources without a clock of
    their own are ``period_s`` [s] apart. A corrupt image is raised once and skipped
    (:class:`~shared.perception.sources.ImageFolder`), so the service does not retry it forever."""
    if spec.world or spec.location is None:
        raise ValueError(f"{spec}: the simulated world is not a device or file source")
    return open_source(spec.location, spec.kind, SourceOptions(period_s=period_s))
