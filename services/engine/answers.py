"""The late joiners' answers: the current scene, trajectory and status, from the core at once.

A subscriber that joins after a publication queries the key it would have heard it on; the
answer is built under the lock, and one that cannot be built is an error reply naming why
(shared.service.replies.answer), never silence.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from shared.contract.codec import Message, encode
from shared.contract.topics import Topics
from shared.service.replies import Handler, Refused

from .core import EngineCore


def late_answers(
    core: EngineCore, lock: threading.Lock, topics: Topics
) -> list[tuple[str, Handler]]:
    """The ``engine/scene``, ``engine/trajectory`` and ``engine/status`` handlers, by key."""
    builds: list[tuple[str, Callable[[], Message | None]]] = [
        (topics.engine_scene(), core.current_scene),
        (topics.adapted_trajectory(), lambda: core.trajectory(time.time())),
        (topics.engine_status(), lambda: core.status(time.time())),
    ]
    return [(key, _answer(core, lock, key, build)) for key, build in builds]


def _answer(
    core: EngineCore, lock: threading.Lock, key: str, build: Callable[[], Message | None]
) -> Handler:
    """A late joiner's answer: ``build()`` under the lock; None is ``not_found``, naming why."""

    def handle(_payload: bytes) -> bytes:
        with lock:
            msg = build()
            loaded = core.demo_name is not None
        if msg is None:
            what = "no scene yet" if loaded else "no demonstration loaded"
            raise Refused("not_found", f"{key}: {what}")
        return encode(msg)

    return handle
