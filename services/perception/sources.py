"""``--source``: which frames the service reads, and how their stamps become Unix time.

``synthetic`` is the simulated world (:mod:`.simworld`); ``camera:N`` a V4L2 device;
``video:PATH`` a video file; ``images:DIR`` a folder of images (or one image). Cameras and the
simulated world stamp frames with the wall clock; video and image stamps count from the start of
the stream, so the service adds the Unix time at which it opened the stream.
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.perception.errors import FrameError
from shared.perception.sources import Frame, FrameSource, ImageFolder, V4L2Camera, VideoFile

#: The kinds ``--source`` accepts, and whether they need a location after the colon.
KINDS = {"synthetic": False, "camera": True, "video": True, "images": True}


@dataclass(frozen=True)
class SourceSpec:
    """A parsed ``--source``: its kind and location (None for ``synthetic``)."""

    kind: str
    location: str | None = None

    @property
    def wall_clock(self) -> bool:
        """Whether the source stamps frames with Unix time (else: seconds since its start)."""
        return self.kind in ("synthetic", "camera")

    @property
    def live(self) -> bool:
        """Whether errors are transient (a camera, the simulation) rather than a bad file."""
        return self.wall_clock

    def __str__(self) -> str:
        return self.kind if self.location is None else f"{self.kind}:{self.location}"


def parse_source(text: str) -> SourceSpec:
    """``synthetic``, ``camera:0``, ``video:clip.mp4``, ``images:shots/``; ValueError otherwise."""
    kind, colon, location = text.partition(":")
    if kind not in KINDS:
        raise ValueError(f"--source {text!r}: one of synthetic, camera:N, video:PATH, images:DIR")
    if KINDS[kind] != bool(colon and location):
        want = f"{kind}:LOCATION" if KINDS[kind] else kind
        raise ValueError(f"--source {text!r}: write {want}")
    if kind == "camera" and not location.isdigit():
        raise ValueError(f"--source {text!r}: camera:N takes a device index (/dev/videoN)")
    return SourceSpec(kind, location or None)


class SkippingImageFolder(ImageFolder):
    """An :class:`ImageFolder` that moves past a corrupt image instead of failing on it forever.

    The library's folder raises :class:`FrameError` for an undecodable file without advancing,
    which is right for ``pbd perceive`` (it stops) but would make a service retry the same file
    at frame rate; here the error is raised once and the next read takes the next file.
    """

    def read(self) -> Frame | None:
        index = self._count
        try:
            return super().read()
        except FrameError:
            self._count = index + 1
            raise


def file_source(spec: SourceSpec, period_s: float) -> FrameSource:
    """The (unopened) source of a ``camera``, ``video`` or ``images`` spec; images are stamped
    ``period_s`` [s] apart."""
    if spec.location is None or spec.kind == "synthetic":
        raise ValueError(f"{spec}: not a device or file source")
    if spec.kind == "camera":
        return V4L2Camera(int(spec.location))
    if spec.kind == "video":
        return VideoFile(spec.location)
    return SkippingImageFolder(spec.location, period_s=period_s)
