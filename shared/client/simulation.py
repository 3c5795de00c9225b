"""Moving objects while a simulated camera runs: place them in the simulated world, not the scene.

With ``python -m services.perception --source synthetic`` (what ``make up`` starts) the scene
comes from the camera: a ``SceneUpdate`` published directly would be overwritten by the next
perceived one. So while the ``simworld`` liveliness token is alive, a move places the object in
the simulated world (the ``sim/world/set`` queryable); the synthetic camera renders its marker
there, perception measures it and publishes the scene, and the engine adapts. :func:`place`
returns once the engine's scene holds the object within :data:`TOLERANCE_M` and
:data:`TOLERANCE_RAD` of the requested pose (the camera adds ~0.1–1 mm of error), or once
perception reports it lost after the move (placed out of the camera's view: the engine then keeps
it at its last seen pose, lost).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from shared.contract.messages import ReferenceEntry, SceneUpdate

from .errors import Timeout, UnknownName

if TYPE_CHECKING:
    from .link import Link

#: How close the perceived pose must come to the requested one [m], [rad].
TOLERANCE_M = 0.005
TOLERANCE_RAD = math.radians(2.0)
# How often to ask the engine for its scene [s].
_POLL_S = 0.02


class Placed(NamedTuple):
    """The engine's scene after a move, the worst distance [m] and angle [rad] of a perceived
    pose from its request, and the moved objects perception lost sight of instead."""

    scene: SceneUpdate
    off_m: float
    off_rad: float
    lost: tuple[str, ...]


def running(link: Link, timeout_s: float = 1.0) -> bool:
    """Whether a simulated world (perception with the synthetic source) is alive."""
    replies = link.session.liveliness().get(link.topics.alive("simworld"), timeout=timeout_s)
    return any(reply.ok is not None for reply in replies)


def world(link: Link, timeout_s: float | None = None) -> SceneUpdate:
    """The simulated world now: every placed object's true pose."""
    return link.request(link.topics.sim_world(), None, SceneUpdate, timeout_s)


def _error(engine: SceneUpdate, want: ReferenceEntry) -> tuple[float, float]:
    """Distance [m] and angle [rad] of the engine's pose of ``want.id`` from ``want``."""
    got = next((r for r in engine.objects if r.id == want.id), None)
    if got is None:
        return math.inf, math.inf
    dot = min(1.0, abs(float(np.dot(got.pose[3:], want.pose[3:]))))
    return float(np.linalg.norm(got.pose[:3] - want.pose[:3])), 2.0 * math.acos(dot)


def place(
    link: Link, refs: Sequence[ReferenceEntry], engine: SceneUpdate, timeout_s: float
) -> Placed:
    """Place ``refs`` in the simulated world and wait until the engine's scene follows.

    ``engine`` is the engine's scene before the move: every placed object must be in it, as a
    reference or as an obstacle (an object the demonstration does not know). An object that
    perception reports lost in a scene observed after the move is not waited for.
    """
    known = [r.id for r in engine.objects]
    for ref in refs:
        if ref.id not in known:
            raise UnknownName("reference", ref.id, known)
    update = SceneUpdate(references=tuple(refs), source_time=time.time(), seq=0)
    link.request(link.topics.sim_world_set(), update, SceneUpdate, timeout_s)
    deadline = time.monotonic() + timeout_s
    while True:
        now = link.request(link.topics.engine_scene(), None, SceneUpdate, timeout_s)
        after = now.source_time >= update.source_time
        lost = tuple(r.id for r in refs if after and r.id in {o.id for o in now.lost})
        errors = [_error(now, ref) for ref in refs if ref.id not in lost]
        worst_m = max((e[0] for e in errors), default=0.0)
        worst_rad = max((e[1] for e in errors), default=0.0)
        if worst_m <= TOLERANCE_M and worst_rad <= TOLERANCE_RAD:
            return Placed(now, worst_m, worst_rad, lost)
        if time.monotonic() > deadline:
            raise Timeout(
                f"moved in the simulated world, but the engine's scene did not follow within "
                f"{timeout_s:g} s (off by {worst_m * 1000:.1f} mm, "
                f"{math.degrees(worst_rad):.1f} deg): out of the camera's view? (pbd status)"
            )
        time.sleep(_POLL_S)
