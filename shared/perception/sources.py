"""Frame sources: where images come from, behind one small interface.

A :class:`FrameSource` is opened, read frame by frame until it returns None (end of stream) and
closed; it is a context manager and an iterator. This module holds the interface and the sources
of devices and files:

- :class:`V4L2Camera`: a V4L2 device by index (``/dev/video<i>``), stamped with the wall clock on
  arrival;
- :class:`VideoFile`: a video file, stamped ``index / fps`` (the file's frame rate);
- :class:`ImageFolder`: a folder of images in name order, or one image file, stamped
  ``index · period_s``.

The synthetic camera is :mod:`.synthetic`; which kind a location string names, and the one
registry of kinds that ``pbd perceive`` and the perception service share, is :mod:`.source_kinds`.

Timestamps [s] are taken at the source so that smoothing sees the real spacing of frames. An
image folder can carry depth: a sibling file of the same stem in ``depth_dir`` (``.npy`` in metres
or 16-bit ``.png`` in millimetres, scaled by ``depth_scale``).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np
from numpy.typing import NDArray

from .errors import FrameError, SourceUnavailable
from .frames import Array

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


@dataclass(frozen=True)
class Frame:
    """One image from a source.

    Attributes:
        image: BGR, uint8, (height, width, 3).
        stamp: when the frame was taken [s], in the source's clock.
        index: its position in the stream (0, 1, …).
        source: a name for messages (the file, ``camera 0``).
        depth: an aligned depth image [m] (z along the optical axis, 0/NaN = none), or None.
    """

    image: NDArray[np.uint8]
    stamp: float
    index: int
    source: str
    depth: Array | None = None


class FrameSource(ABC):
    """The interface of every source: ``open``, ``read`` until None, ``close``."""

    name: str = "frames"

    @abstractmethod
    def open(self) -> None:
        """Acquire the device or file; raises :class:`SourceUnavailable` when it cannot."""

    @abstractmethod
    def read(self) -> Frame | None:
        """The next frame, or None at the end of the stream."""

    @abstractmethod
    def close(self) -> None:
        """Release the device or file (safe to call twice)."""

    def __enter__(self) -> FrameSource:
        self.open()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __iter__(self) -> Iterator[Frame]:
        while (frame := self.read()) is not None:
            yield frame


class V4L2Camera(FrameSource):
    """A camera by device index, through OpenCV's V4L2 backend (Linux)."""

    def __init__(self, index: int, width: int | None = None, height: int | None = None) -> None:
        self.index, self.width, self.height = index, width, height
        self.name = f"camera {index}"
        self._capture: cv2.VideoCapture | None = None
        self._count = 0

    def open(self) -> None:
        # OpenCV prints its own warnings for a missing device; ours is the one-line error below.
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
        try:
            capture = cv2.VideoCapture(self.index, cv2.CAP_V4L2)
        finally:
            cv2.utils.logging.setLogLevel(level)
        if not capture.isOpened():
            raise SourceUnavailable(
                self.name,
                None,
                f"cannot open /dev/video{self.index} (no such device, busy, or no "
                "permission: is the user in the 'video' group?)",
            )
        if self.width and self.height:
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        self._capture, self._count = capture, 0

    def read(self) -> Frame | None:
        if self._capture is None:
            raise SourceUnavailable(self.name, None, "read before open")
        ok, image = self._capture.read()
        stamp = time.time()  # on arrival: the V4L2 buffer clock is not the wall clock
        if not ok:
            raise SourceUnavailable(self.name, None, "stopped delivering frames (unplugged?)")
        frame = Frame(np.asarray(image, np.uint8), stamp, self._count, self.name)
        self._count += 1
        return frame

    def close(self) -> None:
        if self._capture is not None:
            self._capture.release()
            self._capture = None


class VideoFile(FrameSource):
    """The frames of a video file, stamped by their index and the file's frame rate."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.name = str(path)
        self._capture: cv2.VideoCapture | None = None
        self._count = 0
        self._fps = 30.0

    def open(self) -> None:
        if not self.path.is_file():
            raise SourceUnavailable(self.name, "file", "no such file")
        capture = cv2.VideoCapture(str(self.path))
        if not capture.isOpened():
            raise SourceUnavailable(self.name, "file", "not a video OpenCV can read")
        fps = float(capture.get(cv2.CAP_PROP_FPS))
        self._fps = fps if np.isfinite(fps) and fps > 0.0 else 30.0
        self._capture, self._count = capture, 0

    def read(self) -> Frame | None:
        if self._capture is None:
            raise SourceUnavailable(self.name, None, "read before open")
        ok, image = self._capture.read()
        if not ok:
            if self._count == 0:
                raise FrameError(self.name, "file", "no frame could be decoded")
            return None
        frame = Frame(np.asarray(image, np.uint8), self._count / self._fps, self._count, self.name)
        self._count += 1
        return frame

    def close(self) -> None:
        if self._capture is not None:
            self._capture.release()
            self._capture = None


def read_image(path: Path) -> NDArray[np.uint8]:
    """A BGR image from a file; a missing or undecodable file is a clear error."""
    if not path.is_file():
        raise SourceUnavailable(str(path), "file", "no such file")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise FrameError(
            str(path), "file", "not an image OpenCV can decode (corrupt or truncated?)"
        )
    return np.asarray(image, np.uint8)


def read_depth(path: Path, scale: float) -> Array:
    """A depth image [m]: ``.npy`` (metres) or a 16-bit image (``scale`` metres per unit)."""
    if path.suffix == ".npy":
        return np.asarray(np.load(path), dtype=np.float64)
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.ndim != 2:
        raise FrameError(str(path), "file", "not a single-channel depth image")
    depth: Array = raw.astype(np.float64) * scale
    return depth


class ImageFolder(FrameSource):
    """The images of a folder in name order (or a single image file)."""

    def __init__(
        self,
        path: str | Path,
        period_s: float = 1.0 / 30.0,
        depth_dir: str | Path | None = None,
        depth_scale: float = 0.001,
    ) -> None:
        self.path, self.period_s = Path(path), period_s
        self.depth_dir = None if depth_dir is None else Path(depth_dir)
        self.depth_scale = depth_scale
        self.name = str(path)
        self._files: list[Path] = []
        self._count = 0

    def open(self) -> None:
        if self.path.is_dir():
            files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not files:
                raise SourceUnavailable(
                    self.name, "file", f"no images ({', '.join(IMAGE_SUFFIXES)})"
                )
        elif self.path.is_file():
            files = [self.path]
        else:
            raise SourceUnavailable(self.name, "file", "no such file or folder")
        self._files, self._count = files, 0

    def _depth_for(self, image_path: Path) -> Array | None:
        if self.depth_dir is None:
            return None
        for suffix in (".npy", ".png", ".tif", ".tiff"):
            candidate = self.depth_dir / (image_path.stem + suffix)
            if candidate.is_file():
                return read_depth(candidate, self.depth_scale)
        return None

    def read(self) -> Frame | None:
        """The next image; a corrupt one raises :class:`FrameError` once and the next read
        takes the file after it (a service reading at frame rate does not retry it forever)."""
        if self._count >= len(self._files):
            return None
        index = self._count
        path = self._files[index]
        self._count += 1  # past this file even when it is corrupt
        image = read_image(path)
        return Frame(image, index * self.period_s, index, str(path), self._depth_for(path))

    def close(self) -> None:
        self._files = []
