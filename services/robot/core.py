"""The robot service's decisions, without Zenoh: what to execute, when to stop, what to report.

The adapter (service.py) calls it under one lock from Zenoh callbacks, the state loop and the
worker; the only slow call, the driver's IK in ``execute``, happens on the worker, outside.

Who starts a motion (``task``) and what feeds its watchdog:

- ``execute``: a ``RobotCommand(execute, demo_name, scene_seq)`` naming the trajectory the
  engine published. The commanding side is a dead man's switch: it renews the same command
  with the next ``seq`` (``pbd robot execute`` does every 0.1 s) and the arm stops
  ``watchdog_s`` after the last execute command. A renewal never restarts a stopped, finished
  or refused motion; a new request (another trajectory, or a ``seq`` that does not follow) starts
  the trajectory again from its beginning;
- ``follow`` (``--follow``): every converged trajectory of a new scene is executed; the engine's
  messages (its 1 Hz status heartbeat, its trajectories) feed the watchdog (``follow_watchdog_s``);
- ``guide``: the simulated hand; nobody remote commands it, so it has no remote watchdog.

During an ``execute`` or ``follow`` motion, a newer converged trajectory retargets the arm (the
driver joins it at the sample of the current progress) only if :mod:`.guard` finds it of the
running trajectory's lineage; anything else is refused as ``lineage`` and the motion goes on
(a fork stops it). An execute command naming a ``digest`` runs only that trajectory.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

from shared.contract.fields import Array
from shared.contract.lineage import short, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand
from shared.contract.robot_api import RobotStatus, TeachStart
from shared.robot import DriverState, Motion, ToolTrajectory
from shared.service.text import one_line

from .config import RobotConfig
from .guard import Guard
from .lost import start_refusal, stop_reason
from .recorder import Recorder

Key = tuple[str, int]  # (demo_name, scene_seq) of an AdaptedTrajectory

#: An execute command is a renewal when it names the held trajectory and its seq follows the
#: last one by at most this much (the same sender, still holding); otherwise it is a new request.
RENEWAL_WINDOW = 10


@dataclass(frozen=True, eq=False)
class Job:
    """A trajectory for the driver, run on the worker thread.

    ``trajectory`` None means "look the named trajectory up on the engine first" (the robot
    joined after the engine published it). ``retarget`` joins the running motion at its
    progress instead of starting over. ``reply`` is the adapter's handle to answer (a query).
    """

    task: str
    demo_name: str
    scene_seq: int | None
    trajectory: ToolTrajectory | None
    converged: bool = True
    retarget: bool = False
    generation: int = 0
    command_seq: int | None = None  # the execute command that asked for it
    reply: object | None = None
    msg: AdaptedTrajectory | None = None  # the engine's message it runs (None: guide, lookup)
    digest: str | None = None  # of ``msg``; for a lookup, the digest the command named
    approved: str | None = None  # the digest the execute command approved (its lineage root)


@dataclass
class Execution:
    """The motion the driver runs (or ran last)."""

    job: Job
    duration: float  # [s]
    started_at: float  # [s, monotonic = the driver's clock] when the driver took it
    # Per obstacle, the smallest arm-obstacle distance [m] of the motion (its feasibility report).
    clearances: Mapping[str, float] = field(default_factory=dict)


class Tick(Enum):
    """What the state loop must tell the driver after a measurement."""

    IDLE = "idle"  # not executing: nothing
    FEED = "feed"  # the commanding side is alive: feed the driver's watchdog
    TRIP = "trip"  # it went silent: stop the arm


class RobotCore:
    """Decisions of one robot service; not thread-safe (the adapter holds a lock)."""

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.latest: AdaptedTrajectory | None = None
        self.execution: Execution | None = None
        self.errors: Counter[str] = Counter()
        self.error: str | None = None
        self.error_time: float | None = None  # [s] Unix time of ``error``
        self.command_seq: int | None = None
        self.recorder: Recorder | None = None
        self.recorded: Recorder | None = None  # the last finished recording, until the next
        self.revision = 0  # bumped on every change a status subscriber should hear about
        self.generation = 0  # bumped by every stop: jobs queued before it are dropped
        self._commanded: Key | None = None  # the execute command the operator holds
        self._command_fed = -math.inf  # [s, monotonic] last execute command
        self._execute_seq = -RENEWAL_WINDOW - 1  # seq of the last execute command
        self._engine_fed = -math.inf  # [s, monotonic] last engine message
        self._tripped = False
        self._executing = False  # the driver's motion at the last tick
        self._held_digest: str | None = None  # the digest the held execute command names
        self._halt = False  # a fork was seen: the next tick stops the arm
        self.guard = Guard()
        self._sample: int | None = None  # the driver's sample_index at the last tick
        self._lost_refused: Key | None = None  # the last trajectory refused by lost.py
        # The job handed to the worker that the driver has not taken yet (its IK may be
        # solving): a lost reference refuses it then too, not only once it moves.
        self._in_flight: Job | None = None
        self._stop_in_flight = False  # it was refused: the next tick stops the driver's solve
        self._fault: str | None = None  # the driver's error state at the last tick

    # -- inputs --------------------------------------------------------------------------

    def refuse(self, kind: str, message: str) -> None:
        """Count and remember a refused input (the adapter logs it). The text is bounded here,
        where it is kept: a refusal quoting a hostile name must not make the status unbuildable."""
        self.errors[kind] += 1
        self.error = one_line(message)
        self.error_time = time.time()  # its age for the operator (pbd robot state)
        self.revision += 1

    def engine_alive(self, now: float) -> None:
        """An engine message arrived at monotonic time ``now`` [s] (feeds ``follow``)."""
        self._engine_fed = now

    def on_trajectory(self, msg: AdaptedTrajectory, now: float) -> Job | None:
        """Keep the newest trajectory; a job if it retargets the motion or must be followed."""
        self.latest = msg
        self.engine_alive(now)
        halt = self._check_resting(msg) or self._check_in_flight(msg)
        if not msg.converged:
            return None
        digest, fork = self.guard.received(msg)  # known to the guard, even when stopping
        if halt:
            return None  # stopping: no retarget, no follow
        run = self.execution.job if self.execution is not None else None
        if self._executing and run is not None:
            if run.task == "guide" or digest == run.digest:
                return None  # a guiding hand is never interrupted by the engine
            return self._retarget(run, msg, digest, fork)
        if self.config.follow and (run is None or (msg.demo_name, msg.scene_seq) != _key(run)):
            if self._refused_start("follow", msg):
                return None
            return self._job("follow", msg, digest=digest)
        return None

    def _retarget(
        self, run: Job, msg: AdaptedTrajectory, digest: str, fork: str | None
    ) -> Job | None:
        if run.msg is None or run.digest is None:
            return None
        verdict = self.guard.judge(run.msg, run.digest, msg, digest, fork)
        if not verdict.join:
            self._halt = self._halt or verdict.halt
            self.refuse("lineage", verdict.reason or "")
            return None
        if msg.scene_seq == run.scene_seq:
            return None  # the engine refining the same scene: only a new scene retargets
        return self._job(
            run.task,
            msg,
            retarget=True,
            command_seq=run.command_seq,
            digest=digest,
            approved=run.approved,
        )

    def on_command(self, cmd: RobotCommand, now: float) -> Job | None:
        """A stop (None, after :meth:`stop`) or an execute: a job, or None for a renewal."""
        self.command_seq = cmd.seq
        self.revision += 1
        if cmd.action == "stop":
            self.stop()
            return None
        if cmd.action == "recover":
            return None  # the adapter asks the driver (recovered() or refuse() say how it went)
        assert cmd.demo_name is not None and cmd.scene_seq is not None  # checked by the message
        self._command_fed = now
        key = (cmd.demo_name, cmd.scene_seq)
        previous, self._execute_seq = self._execute_seq, cmd.seq
        held = (key, cmd.digest) == (self._commanded, self._held_digest)
        if held and 0 < cmd.seq - previous <= RENEWAL_WINDOW:
            return None  # a renewal: it only feeds the watchdog
        self._commanded, self._held_digest = key, cmd.digest
        found = self.guard.named(cmd, self.latest)
        if found is not None:
            msg, digest = found
            if self._refused_start("execute", msg):
                return None
            return self._job("execute", msg, command_seq=cmd.seq, digest=digest, approved=digest)
        return self._hand(
            Job(
                "execute",
                *key,
                None,
                generation=self.generation,
                command_seq=cmd.seq,
                digest=cmd.digest,
                approved=cmd.digest,
            )
        )

    def stop(self) -> None:
        """Drop queued jobs (the adapter stops the driver). The held command stays known, so
        that renewals still in flight do not restart the arm; a new request does."""
        self.generation += 1
        self.revision += 1

    def resolve(self, job: Job, msg: AdaptedTrajectory | None) -> Job | None:
        """A looked-up job with the engine's current trajectory, or None (refused) if that is
        not the one the command named."""
        digest = None if msg is None else trajectory_digest(msg)
        # What the command named: the demonstration, the scene and, if given, the content.
        named = msg is not None and _key(job) == (msg.demo_name, msg.scene_seq)
        if msg is not None and named and job.digest in (None, digest):
            self.latest = msg
            if self._refused_start(job.task, msg):
                return None
            return self._job(
                job.task, msg, command_seq=job.command_seq, digest=digest, approved=digest
            )
        have = "none" if msg is None else f"{msg.demo_name!r} scene {msg.scene_seq}"
        wanted = "" if job.digest is None else f" ({short(job.digest)})"
        got = "" if digest is None or job.digest is None else f" ({short(digest)})"
        self.refuse(
            "unknown_trajectory",
            f"execute {job.demo_name!r} scene {job.scene_seq}{wanted}: "
            f"the engine's trajectory is {have}{got}",
        )
        self._commanded = self._held_digest = None
        return None

    def guide_job(self, name: str, path: ToolTrajectory, reply: object) -> Job:
        """A job moving the arm along ``path`` by the simulated hand."""
        self._commanded = None
        return self._hand(Job("guide", name, None, path, generation=self.generation, reply=reply))

    def _refused_start(self, task: str, msg: AdaptedTrajectory) -> bool:
        """Refuse a motion of ``msg`` resting on a lost or stale reference (:mod:`.lost`); a
        followed trajectory is refused once, not at every publication."""
        what = f"{task} {msg.demo_name!r} scene {msg.scene_seq}"
        reason = start_refusal(msg, what, time.time())
        if reason is None:
            return False
        key = (msg.demo_name, msg.scene_seq)
        if task != "follow" or key != self._lost_refused:
            self.refuse("lost_reference", reason)
        self._lost_refused = key
        return True

    def _check_resting(self, msg: AdaptedTrajectory) -> bool:
        """Whether to stop the running motion (at the next tick; queued jobs dropped) because
        ``msg`` says a reference it still rests on is lost or stale (:mod:`.lost`, the policy)."""
        run = self.execution.job if self.execution is not None else None
        if not self._executing or run is None or run.task == "guide":
            return False
        if msg.demo_name != run.demo_name or run.trajectory is None:
            return False
        times = run.trajectory.times
        reached = None if self._sample is None else float(times[min(self._sample, times.size - 1)])
        planned_at = None if run.msg is None else run.msg.source_time
        reason = stop_reason(msg, reached, time.time(), planned_at)
        if reason is None:
            return False
        if not self._halt:  # said once, however many trajectories arrive before the tick
            self.refuse("lost_reference", f"{run.task} {run.demo_name!r}: {reason}")
            self._halt = True
            self.stop()
        return True

    def _check_in_flight(self, msg: AdaptedTrajectory) -> bool:
        """Whether to drop the job the worker holds (its IK solving, or queued) because ``msg``,
        of the same demonstration, says a reference it rests on is lost or stale: the motion
        it would start is one :meth:`_refused_start` refuses. A retarget is left to
        :meth:`_check_resting` (it joins the running motion at its progress)."""
        job = self._in_flight
        if job is None or job.task == "guide" or job.retarget or not self.current(job):
            return False
        if msg.demo_name != job.demo_name:
            return False
        what = f"{job.task} {job.demo_name!r}" + (
            "" if job.scene_seq is None else f" scene {job.scene_seq}"
        )
        reason = start_refusal(msg, what, time.time())
        if reason is None:
            return False
        self.refuse("lost_reference", reason)
        self._lost_refused = (msg.demo_name, msg.scene_seq)  # follow: said once, not again
        self._in_flight = None
        self._stop_in_flight = True
        self.stop()
        return True

    # -- the worker's side ---------------------------------------------------------------

    def current(self, job: Job) -> bool:
        """Whether ``job`` still stands (no stop since it was queued)."""
        return job.generation == self.generation

    def started(
        self,
        job: Job,
        duration: float,
        now: float,
        clearances: Mapping[str, float] | None = None,
    ) -> bool:
        """The driver took ``job`` (a trajectory of ``duration`` [s]) at monotonic ``now``;
        False if a stop came since it was queued (a lost reference, a stop command): it is no
        motion of ours, and the worker must stop the driver."""
        self.ended(job)
        if not self.current(job):
            return False
        self.execution = Execution(job, duration, now, dict(clearances or {}))
        self._executing = True
        self._tripped = False
        self.revision += 1
        return True

    def ended(self, job: Job) -> None:
        """The worker is done with ``job`` (started, refused or failed): no longer in flight."""
        if job is self._in_flight:
            self._in_flight = None
            self._stop_in_flight = False

    # -- the state loop's side -----------------------------------------------------------

    def tick(self, state: DriverState, now: float) -> Tick:
        """After each measurement at monotonic ``now`` [s]: record it, check the watchdog."""
        self._sample = state.sample_index
        if self.recorder is not None:
            self._record(state)
        self._check_fault(state)
        executing = self._moving(state)
        if self._stop_in_flight:  # a refused job's IK may be solving: the stop supersedes it
            self._stop_in_flight = False
            self._executing = False
            return Tick.TRIP
        if executing != self._executing:
            self._executing = executing
            self.revision += 1
        if self._halt:
            self._halt = False
            if executing:
                self._executing = False
                return Tick.TRIP
        if not executing or self.execution is None:
            return Tick.IDLE
        task = self.execution.job.task
        if task == "guide":
            return Tick.FEED
        if task == "execute":
            fed, timeout, by = self._command_fed, self.config.watchdog_s, "execute command"
        else:
            fed, timeout, by = self._engine_fed, self.config.follow_watchdog_s, "engine message"
        if now - fed <= timeout:
            return Tick.FEED
        self._tripped = True
        self._executing = False
        self.refuse("watchdog", f"watchdog: no {by} for {timeout:g} s; the arm stopped")
        return Tick.TRIP

    def _check_fault(self, state: DriverState) -> None:
        """A real arm's error state becomes a refusal naming the reason, said once per fault
        (the motion is over: nothing is fed, queued jobs are dropped)."""
        if state.fault is None or state.fault == self._fault:
            self._fault = state.fault
            return
        self._fault = state.fault
        run = self.execution
        what = "the arm" if run is None else f"{run.job.task} {run.job.demo_name!r}"
        self.refuse("fault", f"{what} stopped: {state.fault}")
        self.stop()

    def recovered(self, text: str) -> None:
        """The driver cleared its error state (a ``recover`` command); ``text`` says what."""
        self._fault = None
        self.error = one_line(text)
        self.revision += 1

    def _record(self, state: DriverState) -> None:
        recorder = self.recorder
        assert recorder is not None
        recorder.add(state.time, state.tool_pose, state.gripper)
        if recorder.full:
            self.teach_stop()
            self.refuse(
                "teach", f"teach {recorder.name!r}: stopped at {self.config.teach_max_s:g} s"
            )

    # -- teaching ------------------------------------------------------------------------

    def teach_start(self, msg: TeachStart) -> None:
        """Record from the next measurement on (a running recording is discarded)."""
        max_samples = max(2, int(self.config.teach_max_s * self.config.rate_hz))
        self.recorder = Recorder(msg.name, msg.references, max_samples)
        self.revision += 1

    def teach_stop(self) -> Recorder | None:
        """End the recording; the finished one (kept until the next start), or None."""
        if self.recorder is not None:
            self.recorded, self.recorder = self.recorder, None
            self.revision += 1
        return self.recorded

    # -- outputs -------------------------------------------------------------------------

    def status(self, state: DriverState | None, now_unix: float) -> RobotStatus:
        """The status at Unix time ``now_unix`` [s] given the driver's last measurement."""
        motion = "idle" if state is None else state.motion.value
        if state is not None and self._moving(state):
            motion = "executing"
        if self._tripped and motion == Motion.STOPPED.value:
            motion = "watchdog"
        run = self.execution
        return RobotStatus(
            motion=motion,
            source_time=now_unix,
            backend=self.config.backend,
            task=None if run is None else run.job.task,
            demo_name=None if run is None else run.job.demo_name,
            scene_seq=None if run is None else run.job.scene_seq,
            progress=None if state is None or run is None else _elapsed(state, run),
            duration=None if run is None else run.duration,
            teaching=None if self.recorder is None else self.recorder.name,
            command_seq=self.command_seq,
            started_by=None if run is None else run.job.command_seq,
            error=self.error,
            error_time=self.error_time,
            errors=dict(self.errors),
            trajectory_seq=None if run is None or run.job.msg is None else run.job.msg.seq,
            digest=None if run is None else run.job.digest,
            approved=None if run is None else run.job.approved,
            end_pose=None if run is None or run.job.trajectory is None else _end(run.job),
            clearances={} if run is None else run.clearances,
        )

    def moving(self, state: DriverState) -> bool:
        """Whether the arm is executing or guided at ``state`` (``RobotState.moving``)."""
        return self._moving(state)

    def _moving(self, state: DriverState) -> bool:
        # A measurement taken before the driver took the newest job predates that motion.
        run = self.execution
        stale = run is not None and state.time < run.started_at
        return state.motion is Motion.EXECUTING or stale

    def _job(
        self,
        task: str,
        msg: AdaptedTrajectory,
        retarget: bool = False,
        command_seq: int | None = None,
        digest: str | None = None,
        approved: str | None = None,
    ) -> Job:
        return self._hand(
            Job(
                task,
                msg.demo_name,
                msg.scene_seq,
                ToolTrajectory.of(msg),
                converged=msg.converged,
                retarget=retarget,
                generation=self.generation,
                command_seq=command_seq,
                msg=msg,
                digest=trajectory_digest(msg) if digest is None else digest,
                approved=approved,
            )
        )

    def _hand(self, job: Job) -> Job:
        """``job``, remembered as the one in flight (the worker runs only the newest)."""
        self._in_flight = job
        self._stop_in_flight = False  # a newer job: a pending stop must not supersede it
        return job


def _key(job: Job) -> tuple[str, int | None]:
    return (job.demo_name, job.scene_seq)


def _end(job: Job) -> Array:
    assert job.trajectory is not None
    end: Array = job.trajectory.poses[-1]
    return end


def _elapsed(state: DriverState, run: Execution) -> float | None:
    # The driver's progress is trajectory time; report it from the trajectory's start.
    if state.progress is None or run.job.trajectory is None:
        return None
    return max(0.0, state.progress - float(run.job.trajectory.times[0]))
