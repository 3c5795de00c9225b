"""The engine: load a demonstration, its status, its adapted trajectory and the updates of it."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from shared.contract.codec import decode
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import AdaptedTrajectory, DemonstrationMsg, EngineStatus, SceneUpdate

from .errors import Refused, Timeout, UnknownName
from .subscription import Subscription
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .demos import Demos
    from .link import Link


def _arrived(payload: bytes, arrived: float) -> Trajectory:
    return Trajectory(decode(payload, AdaptedTrajectory), arrived)


class Engine:
    """The running engine (``services.engine``); reach it as ``cell.engine``."""

    def __init__(self, link: Link, demos: Demos) -> None:
        self._link = link
        self._demos = demos

    def load(
        self, name: str, version: int | None = None, timeout_s: float | None = None
    ) -> DemoRef:
        """Make the engine adapt the stored demonstration ``name`` (``version`` None: the
        latest); returns the version loaded. :class:`UnknownName` for a name not stored."""
        link = self._link
        try:
            return link.request(
                link.topics.engine_load(), DemoRef(name, version), DemoRef, timeout_s
            )
        except Refused as exc:
            if exc.code != "not_found":
                raise
            known = [d.name for d in self._demos.list(timeout_s)]
            if version is not None and name in known:
                raise
            raise UnknownName("demonstration", name, known) from None

    def status(self, timeout_s: float | None = None) -> EngineStatus:
        """The engine's current status (state, demonstration, scene, refusal counters)."""
        return self._link.request(self._link.topics.engine_status(), None, EngineStatus, timeout_s)

    def scene(self, timeout_s: float | None = None) -> SceneUpdate:
        """The scene the engine adapts to now (``cell.scene.show()`` is the same)."""
        return self._link.request(self._link.topics.engine_scene(), None, SceneUpdate, timeout_s)

    def trajectory(self, extras: bool = True, timeout_s: float | None = None) -> Trajectory:
        """The engine's current adapted trajectory (converged or not).

        With ``extras`` the demonstration's per-sample records come with it (its latest
        version, fetched from the demostore; none when its sample count differs).
        :class:`Refused` (``not_found``) before the engine has a scene.
        """
        link = self._link
        msg = link.request(link.topics.adapted_trajectory(), None, AdaptedTrajectory, timeout_s)
        traj = Trajectory(msg)
        if not extras:
            return traj
        demo = self._demonstration(msg.demo_name, timeout_s)
        if demo is None or len(demo.extras) != msg.times.size:
            return traj
        return Trajectory(msg, None, demo.extras)

    def _demonstration(self, name: str, timeout_s: float | None) -> DemonstrationMsg | None:
        try:
            return self._demos.get(name, timeout_s=timeout_s)
        except Refused:
            return None

    def updates(
        self, callback: Callable[[Trajectory], None] | None = None, latest: bool = False
    ) -> Subscription[Trajectory]:
        """The trajectories the engine publishes from now on (at most 30 Hz, the converged one
        always), as a :class:`Subscription`: ``for t in sub.iterate(timeout_s)``,
        ``sub.get(timeout_s)``, or ``callback(t)`` on Zenoh's thread. ``latest`` keeps only
        the newest. Close it (``with``), or the cell does when it closes."""
        link = self._link
        sub = Subscription(
            link.session,
            link.topics.adapted_trajectory(),
            _arrived,
            callback=callback,
            latest=latest,
            on_close=link.untrack,
        )
        link.track(sub)
        return sub

    def status_updates(
        self, callback: Callable[[EngineStatus], None] | None = None
    ) -> Subscription[EngineStatus]:
        """The engine's status messages from now on (1 Hz heartbeat and one per trajectory)."""
        link = self._link
        sub = Subscription(
            link.session,
            link.topics.engine_status(),
            lambda payload, _: decode(payload, EngineStatus),
            callback=callback,
            on_close=link.untrack,
        )
        link.track(sub)
        return sub

    def wait_converged(
        self,
        timeout_s: float,
        scene_seq: int | None = None,
        on_update: Callable[[Trajectory], None] | None = None,
    ) -> Trajectory:
        """The first converged trajectory for scene ``scene_seq`` or a later one.

        ``scene_seq`` None: the scene the engine holds when called (so after
        ``cell.scene.move(...)`` it waits for the moved scene). The engine's current trajectory
        counts too, so a scene that converged before the call returns at once. ``on_update``
        sees every trajectory on the way (on the caller's thread). :class:`Timeout` after
        ``timeout_s`` [s].
        """
        deadline = time.monotonic() + timeout_s
        with self.updates() as sub:
            if scene_seq is None:
                try:
                    scene_seq = self.scene(timeout_s).seq
                except Refused:
                    scene_seq = 0  # nothing loaded yet: any scene
            try:
                now = self.trajectory(extras=False, timeout_s=min(timeout_s, 2.0))
            except Refused:  # no scene yet: wait for one
                now = None
            if now is not None and on_update is not None:
                on_update(now)
            while now is None or not (now.converged and now.scene_seq >= scene_seq):
                left = deadline - time.monotonic()
                if left <= 0.0:
                    raise Timeout(f"no converged trajectory within {timeout_s:g} s")
                now = sub.get(left)
                if now is not None and on_update is not None:
                    on_update(now)
            return now
