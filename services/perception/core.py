"""The perception service's logic, without Zenoh: frames in, messages out.

Per frame, :meth:`PerceptionCore.handle_frame` runs the pipeline and returns

- a ``ReferencePoses``: every reference of the map, ``seen`` or not, with its pose (the last
  known one when not seen, None if never seen) and that pose's source time — every frame;
- a ``SceneUpdate`` for the engine, only when the scene changed: a reference appeared, or one
  moved farther than ``deadband_m`` or turned more than ``deadband_rad`` since the last update
  (the engine restarts its adaptation on every update and must not chase pixel noise), or an
  engine asked for one (:meth:`request_scene`, a freshly loaded engine adapts to the
  demonstrated scene until it hears from perception).

The scene holds every reference perception has ever seen: the ones in view with their new poses,
the ones out of view (or waiting for a jump to be confirmed) at their **last** pose. They are not
left out, because the engine resets a reference missing from an update to its *demonstrated* pose
(``missing_reference``), which would silently move an object that merely left the view.
References never seen are left out (the engine keeps their demonstrated poses).

Lost references (:mod:`shared.perception.lost`). A reference not seen for longer than
``lost_after_s`` is *lost*: its ``Observation`` says so every frame, and the scene update lists
it in ``lost`` with the time it was last seen (or None: never seen), at its last pose. The set of
lost references changing is a change of the scene, published at once, so the engine can tell
the robot that its plan rests on an object nobody sees. When frames stop coming altogether (the
camera failed), :meth:`PerceptionCore.tick` runs the same timer on the wall clock. A process
that has seen nothing since it started (the camera covered, black frames after a restart)
publishes a scene with no references and every one lost: else the engine would keep the poses
a previous process reported as current.

Refused frames are counted by kind in :attr:`PerceptionCore.errors` instead of being raised:
``bad_frame`` (corrupt image, wrong size), ``source`` (the source stopped delivering; counted by
the service), ``internal`` (a bug; counted by the service).
"""

from __future__ import annotations

import math
import statistics
import threading
import time
from collections import Counter, deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from shared.contract.messages import (
    LostReference,
    Observation,
    ReferenceEntry,
    ReferencePoses,
    SceneUpdate,
)
from shared.perception.errors import FrameError
from shared.perception.frames import Array
from shared.perception.lost import LostTimer
from shared.perception.pipeline import PerceptionPipeline, PerceptionResult
from shared.perception.sources import Frame


@dataclass(frozen=True)
class FrameOutcome:
    """What one frame produced: the messages to publish, or why there are none."""

    poses: ReferencePoses | None = None
    scene: SceneUpdate | None = None
    error: str | None = None
    result: PerceptionResult | None = None  # the pipeline's output (for the recording)
    notes: tuple[str, ...] = ()  # references lost or found again by this frame (for the log)


def angle_between(q1: Array, q2: Array) -> float:
    """The rotation angle [rad] between two unit quaternions (xyzw), in [0, π]."""
    dot = min(1.0, abs(float(np.dot(q1, q2))))
    return 2.0 * math.acos(dot)


#: A reference unseen for longer than this is lost [s]: 15 frames at the service's 15 Hz, so a
#: marker missed in a few frames (blur, a hand passing) is not, and the robot hears within ~1 s.
LOST_AFTER_S = 1.0


class PerceptionCore:
    """One pipeline, the last published scene and the counters; used by one worker thread
    (:meth:`request_scene` may be called from any thread)."""

    def __init__(
        self,
        pipeline: PerceptionPipeline,
        deadband_m: float = 0.001,
        deadband_rad: float = math.radians(0.5),
        lost_after_s: float = LOST_AFTER_S,
    ) -> None:
        self.pipeline = pipeline
        self.deadband_m, self.deadband_rad = deadband_m, deadband_rad
        self.lost = LostTimer(pipeline.config.references.reference_ids, lost_after_s)
        self._lost_published: Mapping[str, float | None] = {}  # lost in the last scene update
        self._lost_noted: frozenset[str] = frozenset()  # lost as last logged
        self.errors: Counter[str] = Counter()
        self.frames = 0  # frames processed (the ReferencePoses seq)
        self.scene_seq = 0  # SceneUpdate.seq of the last update
        self._published: dict[str, Array] = {}  # poses of the last scene update
        self._wanted = threading.Event()
        self._radius = {
            s.reference_id: s.radius for s in pipeline.config.references.markers.values()
        }
        self._timings: deque[float] = deque(maxlen=300)  # [s] processing time per frame

    def request_scene(self) -> None:
        """Publish the scene with the next frame even if nothing moved (an engine waits)."""
        self._wanted.set()

    def count(self, kind: str) -> int:
        """Count one refused input of ``kind``; the count so far."""
        self.errors[kind] += 1
        return self.errors[kind]

    def handle_frame(self, frame: Frame, source_time: float) -> FrameOutcome:
        """Run ``frame`` (taken at Unix time ``source_time`` [s]) through the pipeline."""
        start = time.perf_counter()
        try:
            result = self.pipeline.process(frame)
        except FrameError as exc:
            count = self.count("bad_frame")
            return FrameOutcome(error=f"bad frame ({count} so far): {exc}")
        self._timings.append(time.perf_counter() - start)
        self.frames += 1
        # The pipeline stamps in the source's clock (seconds since the start for a video).
        offset = source_time - frame.stamp
        self.lost.observe((r.reference_id for r in result.references if r.seen), source_time)
        lost = self.lost.lost(source_time)
        return FrameOutcome(
            self._poses(result, source_time, offset, lost),
            self._scene(result, source_time, lost),
            None,
            result,
            self._notes(lost, source_time),
        )

    def tick(self, now: float) -> FrameOutcome:
        """No frame came (the source failed or stalls): a scene update if references became
        lost by Unix time ``now`` [s], else nothing."""
        lost = self.lost.lost(now)
        scene = None
        if lost.keys() != self._lost_published.keys():  # with poses or without (none known)
            scene = self._publish(dict(self._published), lost, now)
        return FrameOutcome(scene=scene, notes=self._notes(lost, now))

    def _poses(
        self,
        result: PerceptionResult,
        source_time: float,
        offset: float,
        lost: Mapping[str, float | None],
    ) -> ReferencePoses:
        observations = tuple(
            Observation(
                r.reference_id,
                r.seen,
                r.pose,
                None if r.stamp is None else r.stamp + offset,
                lost=r.reference_id in lost,
            )
            for r in result.references
        )
        return ReferencePoses(observations, source_time, self.frames)

    def _notes(self, lost: Mapping[str, float | None], now: float) -> tuple[str, ...]:
        """One line per reference lost or found since the last call."""
        ids = frozenset(lost)
        if ids == self._lost_noted:
            return ()
        notes = []
        for ref in sorted(ids - self._lost_noted):
            seen_at = lost[ref]
            if seen_at is None:
                notes.append(f"{ref} lost: never seen in {self.lost.lost_after_s:g} s")
            else:
                notes.append(f"{ref} lost: not seen for {now - seen_at:.1f} s")
        notes.extend(f"{ref} seen again" for ref in sorted(self._lost_noted - ids))
        self._lost_noted = ids
        return tuple(notes)

    def _changed(self, known: dict[str, Array]) -> bool:
        if known.keys() != self._published.keys():
            return True
        for ref, pose in known.items():
            old = self._published[ref]
            if float(np.linalg.norm(pose[:3] - old[:3])) > self.deadband_m:
                return True
            if angle_between(pose[3:], old[3:]) > self.deadband_rad:
                return True
        return False

    def _scene(
        self, result: PerceptionResult, source_time: float, lost: Mapping[str, float | None]
    ) -> SceneUpdate | None:
        known = {r.reference_id: r.pose for r in result.references if r.pose is not None}
        wanted = self._wanted.is_set()
        if not known:
            # Nothing seen since this process started (the camera covered, black frames after
            # a restart): no poses to give, but the engine must still hear what is lost, or it
            # keeps a previous process's scene current. With nothing lost either, no scene: the
            # engine keeps adapting to the demonstrated one.
            if not lost or (not wanted and lost.keys() == self._lost_published.keys()):
                return None
            self._wanted.clear()
            return self._publish({}, lost, source_time)
        changed = self._changed(known) or lost.keys() != self._lost_published.keys()
        if not wanted and not changed:
            return None
        self._wanted.clear()
        return self._publish(known, lost, source_time)

    def _publish(
        self, known: dict[str, Array], lost: Mapping[str, float | None], source_time: float
    ) -> SceneUpdate:
        """The next scene update: ``known`` poses, ``lost`` references; remembered as published."""
        self._published = {ref: pose.copy() for ref, pose in known.items()}
        self._lost_published = dict(lost)
        self.scene_seq += 1
        refs = tuple(ReferenceEntry(ref, pose, self._radius[ref]) for ref, pose in known.items())
        gone = tuple(LostReference(ref, seen_at) for ref, seen_at in lost.items())
        return SceneUpdate(references=refs, source_time=source_time, seq=self.scene_seq, lost=gone)

    def summary(self) -> str:
        """One line for the log: frames, processing time, updates, refusals."""
        timing = (
            f"median {statistics.median(self._timings) * 1000:.1f} ms per frame"
            if self._timings
            else "no frame yet"
        )
        refused = ", ".join(f"{k} {n}" for k, n in sorted(self.errors.items())) or "none"
        return (
            f"{self.frames} frames ({timing}), {self.scene_seq} scene updates, refused: {refused}"
        )
