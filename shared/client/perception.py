"""Perception's reference poses: what the camera sees of each marked object, frame by frame.

Each :class:`~shared.contract.messages.ReferencePoses` (one per camera frame, 15 Hz in
``make up``) holds one observation per tracked object: ``seen``, its ``pose`` in the world
(= robot base) frame ``[x, y, z, qx, qy, qz, qw]`` [m] (the last seen pose when not seen),
``stamp`` (Unix time [s] of that pose's frame) and ``lost`` (not seen for the lost time, 1 s).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from shared.contract.messages import ReferencePoses

from .subscription import Subscription, decoder

if TYPE_CHECKING:
    from .link import Link


class Perception:
    """The perception service (``services.perception``); reach it as ``cell.perception``."""

    def __init__(self, link: Link) -> None:
        self._link = link

    def references(
        self, callback: Callable[[ReferencePoses], None] | None = None, latest: bool = True
    ) -> Subscription[ReferencePoses]:
        """The reference poses as they arrive (latest wins unless ``latest`` is False), or
        ``callback(poses)`` on Zenoh's thread. Close it (``with``), or the cell does."""
        link = self._link
        sub = Subscription(
            link.session,
            link.topics.reference_poses(),
            decoder(ReferencePoses),
            callback=callback,
            latest=latest,
            on_close=link.untrack,
        )
        link.track(sub)
        return sub

    def latest(self, timeout_s: float | None = None) -> ReferencePoses:
        """The next frame's reference poses within ``timeout_s`` [s], else :class:`Timeout`."""
        wait = self._link.wait_s(timeout_s)
        with self.references() as sub:
            return sub.next(wait)
