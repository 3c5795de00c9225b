"""The scene the engine adapts to: show it, move one object, set a whole scene, reset it.

Poses are in the world (= robot base) frame: positions ``xyz`` [m], orientations as a quaternion
``[qx, qy, qz, qw]`` or as fixed-axis roll, pitch, yaw [deg] (:mod:`shared.client.rotations`).
A move or set returns once the engine holds the new scene, so a following
``self._engine.wait_converged(timeout_s)`` waits for the answer to it. While ``make up``'s
simulated camera runs, moves place the objects in the simulated world and the camera's view of
them becomes the scene (:mod:`shared.client.simulation`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import zenoh
from numpy.typing import ArrayLike

from shared.contract.codec import encode
from shared.contract.messages import ReferenceEntry, SceneUpdate

from . import simulation
from .errors import ClientError, Timeout, UnknownName, did_you_mean
from .rotations import quat_from_rpy

if TYPE_CHECKING:
    from .demos import Demos
    from .engine import Engine
    from .link import Link

# How often to ask the engine whether it applied the scene [s].
_POLL_S = 0.02


class Moved(NamedTuple):
    """What a move, set or reset did.

    Attributes:
        scene: the engine's scene afterwards (``scene.seq`` is what the engine adapts to).
        simulated: True when the objects were placed in a simulated world (a camera's view).
        off_m: worst distance of a perceived pose from its request [m] (0 without a camera).
        off_rad: worst angle of a perceived orientation from its request [rad].
        lost: moved objects the camera lost sight of (placed out of its view).
        warnings: one line per thing ignored or kept (missing references, ``robot_start``).
        ids: the objects it moved.
    """

    scene: SceneUpdate
    simulated: bool = False
    off_m: float = 0.0
    off_rad: float = 0.0
    lost: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    ids: tuple[str, ...] = ()


class SceneControl:
    """The engine's scene (``cell.scene``)."""

    def __init__(self, link: Link, engine: Engine, demos: Demos) -> None:
        self._link = link
        self._engine = engine
        self._demos = demos

    def show(self, timeout_s: float | None = None) -> SceneUpdate:
        """The scene the engine adapts to now, every reference of the demonstration included
        (``seq`` 0: the demonstrated scene); ``lost`` lists the objects the camera lost."""
        return self._engine.scene(timeout_s)

    def move(
        self,
        ref: str,
        xyz: ArrayLike,
        *,
        rpy_deg: ArrayLike | None = None,
        quat: ArrayLike | None = None,
        timeout_s: float | None = None,
    ) -> Moved:
        """Move object ``ref`` to position ``xyz`` [m] (world frame), turned to ``quat``
        (xyzw) or ``rpy_deg`` (fixed-axis roll, pitch, yaw [deg]); neither keeps its
        orientation. The other objects stay where they are. :class:`UnknownName` for an
        object the scene does not have."""
        position = _finite(xyz, 3, "xyz")
        orientation = _orientation(rpy_deg, quat)
        wait = self._link.wait_s(timeout_s)
        current = self.show(wait)
        simulated = simulation.running(self._link)
        base = simulation.world(self._link, wait) if simulated else current
        moved = _moved(base, ref, position, orientation)
        if simulated:
            refs = tuple(r for r in moved.objects if r.id == ref)
            return self._place(refs, current, wait, ())
        return self._publish(moved, wait, (), (ref,))

    def set(self, scene: SceneUpdate | str | Path, timeout_s: float | None = None) -> Moved:
        """Send a whole scene: a message or a ``pbd.scene/1`` file (its references must be
        objects of the engine's scene; the ones it lacks keep their demonstrated poses)."""
        wait = self._link.wait_s(timeout_s)
        source = "scene" if isinstance(scene, SceneUpdate) else str(scene)
        update = scene if isinstance(scene, SceneUpdate) else _read(scene)
        current = self.show(wait)
        known = [r.id for r in current.objects]
        for index, entry in enumerate(update.references):
            if entry.id not in known:
                raise _bad_reference(source, index, entry.id, known)
        named = {r.id for r in update.references}
        warnings = tuple(
            f"{source}: references: no {r.id!r}; it keeps its demonstrated pose"
            for r in current.references
            if r.id not in named
        )
        if simulation.running(self._link):
            if update.robot_start is not None or update.obstacles:
                warnings += (
                    f"{source}: robot_start, obstacles: ignored; the simulated camera sees objects",
                )
            return self._place(update.references, current, wait, warnings)
        msg = SceneUpdate(
            references=update.references,
            source_time=time.time(),
            seq=current.seq + 1,
            robot_start=update.robot_start,
            obstacles=update.obstacles,
        )
        return self._publish(msg, wait, warnings)

    def reset(self, timeout_s: float | None = None) -> Moved:
        """Every reference of the loaded demonstration back at its demonstrated pose (the
        latest stored version's); obstacles stay where they are."""
        wait = self._link.wait_s(timeout_s)
        name = self._engine.status(wait).demo_name
        if name is None:
            raise ClientError(
                "scene reset: the engine has no demonstration loaded (pbd engine load)"
            )
        demo = self._demos.get(name, timeout_s=wait)
        current = self.show(wait)
        if simulation.running(self._link):
            return self._place(demo.references, current, wait, ())
        msg = SceneUpdate(
            demo.references, time.time(), current.seq + 1, current.robot_start, current.obstacles
        )
        return self._publish(msg, wait, ())

    def stream(self, timeout_s: float | None = None) -> SceneStream:
        """A publisher of scene updates at the caller's pace (30 Hz from a script): each
        :meth:`SceneStream.move` sends at once and does not wait for the engine, which adapts
        to the newest (latest wins). It publishes the scene itself, also while a simulated
        camera runs (the camera then publishes again only when it sees an object move: put
        what you moved back where the camera sees it, as the circle example does). Close it
        (``with``), or the cell does."""
        wait = self._link.wait_s(timeout_s)
        stream = SceneStream(self._link, self.show(wait), wait)
        self._link.track(stream)
        return stream

    def _place(
        self,
        refs: Sequence[ReferenceEntry],
        current: SceneUpdate,
        timeout_s: float,
        warnings: tuple[str, ...],
    ) -> Moved:
        placed = simulation.place(self._link, refs, current, timeout_s)
        ids = tuple(r.id for r in refs)
        return Moved(placed.scene, True, placed.off_m, placed.off_rad, placed.lost, warnings, ids)

    def _publish(
        self,
        msg: SceneUpdate,
        timeout_s: float,
        warnings: tuple[str, ...],
        ids: tuple[str, ...] | None = None,
    ) -> Moved:
        """Publish ``msg`` and wait until the engine's scene is it (seq and time)."""
        link = self._link
        publisher = link.publisher(link.topics.scene_update(), "engine", timeout_s)
        try:
            deadline = time.monotonic() + timeout_s
            publisher.put(encode(msg))
            while True:
                now = self.show(timeout_s)
                if now.seq == msg.seq and now.source_time == msg.source_time:
                    moved = tuple(r.id for r in msg.references) if ids is None else ids
                    return Moved(now, warnings=warnings, ids=moved)
                if time.monotonic() > deadline:
                    raise Timeout(
                        f"the engine did not take scene {msg.seq} within {timeout_s:g} s "
                        "(pbd status shows what it refused)"
                    )
                time.sleep(_POLL_S)
        finally:
            publisher.undeclare()  # type: ignore[no-untyped-call]


def _finite(values: ArrayLike, size: int, what: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).reshape(-1)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ClientError(f"{what}: {size} finite numbers expected, got {values!r}")
    return array


def _moved(scene: SceneUpdate, ref: str, xyz: np.ndarray, quat: np.ndarray | None) -> SceneUpdate:
    """``scene`` with ``ref`` at ``xyz`` (and ``quat``), numbered one past it."""
    refs = {r.id: r for r in scene.references}
    obstacles = {o.id: o for o in scene.obstacles}
    old = refs.get(ref) or obstacles.get(ref)
    if old is None:
        raise UnknownName("reference", ref, [*refs, *obstacles])
    pose = np.concatenate((xyz, old.pose[3:] if quat is None else quat))
    moved = ReferenceEntry(old.id, pose, old.radius)
    (refs if ref in refs else obstacles)[ref] = moved
    return SceneUpdate(
        references=tuple(refs.values()),
        source_time=time.time(),
        seq=scene.seq + 1,
        robot_start=scene.robot_start,
        obstacles=tuple(obstacles.values()),
    )


def _read(path: str | Path) -> SceneUpdate:
    """A ``pbd.scene/1`` file as an update (seq and time are set when sent)."""
    from shared.contract.convert import scene_to_msg
    from shared.formats import read_scene

    return scene_to_msg(read_scene(path), time.time(), 0)


def _bad_reference(source: str, index: int, ref_id: str, known: list[str]) -> Exception:
    if source == "scene":
        return UnknownName("reference", ref_id, known)
    from shared.formats import FormatError

    return FormatError(
        source, f"references[{index}].id", f"{ref_id!r} {did_you_mean(ref_id, known)}"
    )


class SceneStream:
    """Scene updates sent as fast as the caller moves objects (see :meth:`SceneControl.stream`).

    Each update holds every object of the scene it started from, with the moves so far; its
    ``seq`` counts on from that scene's, its ``source_time`` is the moment of the call.
    """

    def __init__(self, link: Link, scene: SceneUpdate, timeout_s: float) -> None:
        self._link = link
        self.scene = scene  # the last sent (at first: the engine's)
        publisher = link.publisher(link.topics.scene_update(), "engine", timeout_s)
        self._publisher: zenoh.Publisher | None = publisher

    def move(
        self,
        ref: str,
        xyz: ArrayLike,
        *,
        rpy_deg: ArrayLike | None = None,
        quat: ArrayLike | None = None,
    ) -> SceneUpdate:
        """Send the scene with ``ref`` at ``xyz`` [m] (world frame), turned to ``quat`` (xyzw)
        or ``rpy_deg`` [deg] (neither: as it was); returns the update sent."""
        if self._publisher is None:
            raise ClientError("scene stream: closed")
        self.scene = _moved(self.scene, ref, _finite(xyz, 3, "xyz"), _orientation(rpy_deg, quat))
        self._publisher.put(encode(self.scene))
        return self.scene

    def close(self) -> None:
        """Stop publishing (idempotent)."""
        if self._publisher is not None:
            self._publisher.undeclare()  # type: ignore[no-untyped-call]
            self._publisher = None
            self._link.untrack(self)

    def __enter__(self) -> SceneStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _orientation(rpy_deg: ArrayLike | None, quat: ArrayLike | None) -> np.ndarray | None:
    """The quaternion (xyzw) of ``quat`` or of ``rpy_deg`` [deg]; None for neither."""
    if quat is not None:
        return _finite(quat, 4, "quat")
    if rpy_deg is not None:
        return quat_from_rpy(*(math.radians(a) for a in _finite(rpy_deg, 3, "rpy")))
    return None
