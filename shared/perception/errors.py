"""The error types of the perception package.

Every problem with an input the user named (a calibration file, a marker map, an image, a video,
a camera device) is a :class:`PerceptionError`: an :class:`shared.errors.InputError` (not a file
format's error: it is perception's own), so ``pbd`` reports it as one line ``pbd: error:
<source>: <field>: <what>`` with exit status 2, and a service can catch the one type.
"""

from __future__ import annotations

from shared.errors import InputError


class PerceptionError(InputError, ValueError):
    """An input of the perception pipeline that cannot be used: ``<source>: <field>: <what>``.

    ``source`` is the file or device as the user named it (``camera 0`` for a device), ``field``
    the offending entry (``markers[2].size``) or None for the source as a whole.
    """


class SourceUnavailable(PerceptionError):
    """A frame source that cannot be opened or read (no camera, no file, not a video)."""


class FrameError(PerceptionError):
    """A frame that cannot be decoded or does not match the camera (size, channels)."""
