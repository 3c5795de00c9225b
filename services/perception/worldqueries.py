"""The ``sim/world`` and ``sim/world/set`` queryables of ``--source synthetic``.

``sim/world`` answers the simulated objects' poses; ``sim/world/set`` moves them (``pbd scene
move``). A bad request is refused, anything else answered as ``internal``
(shared.service.replies.answer): every query gets an answer. :class:`~.simworld.SimWorld` has
its own lock, so the handlers need none.
"""

from __future__ import annotations

import logging

from shared.contract.codec import decode, encode
from shared.contract.messages import SceneUpdate
from shared.contract.topics import Topics
from shared.service.replies import Handler, Refused
from shared.service.text import one_line

from .simworld import SimWorld, UnknownObject

log = logging.getLogger("services.perception")


def world_handlers(world: SimWorld, topics: Topics) -> list[tuple[str, Handler]]:
    """The two queryables' handlers, by key."""
    key = topics.sim_world_set()

    def snapshot(_payload: bytes) -> bytes:
        return encode(world.snapshot())

    def place(payload: bytes) -> bytes:
        """Move the simulated objects; an unknown one is ``bad_request``."""
        try:
            moved = world.place(decode(payload, SceneUpdate))
        except UnknownObject as exc:
            raise Refused("bad_request", f"{key}: {exc}") from None
        log.info("simulated world %d: %s", moved.seq, one_line(describe(moved)))
        return encode(moved)

    return [(topics.sim_world(), snapshot), (key, place)]


def describe(scene: SceneUpdate) -> str:
    """Each object's id and position [m], for a log line."""
    return ", ".join(
        f"{r.id} at ({r.pose[0]:.3f}, {r.pose[1]:.3f}, {r.pose[2]:.3f})" for r in scene.references
    )
