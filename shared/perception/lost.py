"""The lost timer: which references a camera has not seen for longer than ``lost_after_s``.

A marker missed in a frame or two (motion blur, a hand passing over it) is not lost: a plan
resting on it is still good. One unseen for longer than ``lost_after_s`` is, because the object
may have been moved, taken away or knocked over meanwhile, and a plan adapted to its last pose
would grasp at nothing. "Seen" here means the filter *accepted* a measurement: a marker that
reappears far from its last pose is ``unconfirmed`` until the filter confirms it (the next
frame, by default), and its pose meanwhile is still the old one; it stops being lost in the
frame its new pose is accepted, so a scene never calls the old pose current.

A reference never seen is lost ``lost_after_s`` after the first frame (``last_seen`` None): a
camera that starts, or restarts, with an object out of view must not let the demonstrated pose
stand in for it silently. Times are in the source's clock [s], the same for every call.
"""

from __future__ import annotations

import math
from collections.abc import Iterable


class LostTimer:
    """When each reference was last seen, and which are lost at a given time."""

    def __init__(self, reference_ids: Iterable[str], lost_after_s: float) -> None:
        if not math.isfinite(lost_after_s) or lost_after_s <= 0.0:
            raise ValueError(f"lost_after_s: must be a finite time > 0 s, got {lost_after_s}")
        self.lost_after_s = lost_after_s
        self._last_seen: dict[str, float | None] = dict.fromkeys(reference_ids)
        self._started: float | None = None  # [s] the first frame's time

    def observe(self, seen: Iterable[str], now: float) -> None:
        """A frame at ``now`` [s] in which the references ``seen`` were detected."""
        if self._started is None:
            self._started = now
        for ref in seen:
            if ref in self._last_seen:
                self._last_seen[ref] = now

    def last_seen(self, ref: str) -> float | None:
        """The time [s] ``ref`` was last seen, None if never."""
        return self._last_seen[ref]

    def lost(self, now: float) -> dict[str, float | None]:
        """The references lost at ``now`` [s], each with the time it was last seen (None:
        never), in the order the timer was given them; none before the first frame."""
        if self._started is None:
            return {}
        out: dict[str, float | None] = {}
        for ref, seen_at in self._last_seen.items():
            since = self._started if seen_at is None else seen_at
            if now - since > self.lost_after_s:
                out[ref] = seen_at
        return out
