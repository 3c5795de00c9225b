"""The robot: its state, executing the adapted trajectory under a dead man's switch, stopping,
teaching, and guiding the simulated arm.

``execute`` names the trajectory it approves by its digest (shared.contract.lineage): the robot
runs only that content, and joins the motion only to newer trajectories of its lineage. It is a
dead man's switch held for the caller: the command is renewed every :data:`RENEW_S` while the
arm moves, the robot stops within its watchdog (0.5 s) of the last renewal, so a caller that
dies or is interrupted (Ctrl-C sends a stop as well) stops the arm. It returns once the robot
reports the approved trajectory (or its descendant) finished, and raises
:class:`~shared.client.errors.RobotFailed` when it is refused, stopped or lost.

Poses are tool-centre-point poses ``[x, y, z, qx, qy, qz, qw]`` [m] in the world (= robot base)
frame; joints are radians; the gripper opening is metres.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from shared.contract.codec import decode, encode
from shared.contract.demostore_api import DemoRef
from shared.contract.lineage import short
from shared.contract.messages import (
    DemonstrationMsg,
    ReferenceEntry,
    RobotCommand,
    RobotState,
    SceneUpdate,
)
from shared.contract.robot_api import RobotStatus, TeachStart

from .errors import ClientError, NotConverged, Refused, RobotFailed, Timeout, Unavailable
from .trajectory import Array, Trajectory

if TYPE_CHECKING:
    from .demos import Demos
    from .engine import Engine
    from .link import Link

RENEW_S = 0.1  # [s] execute renewal period (the robot's watchdog is 0.5 s)
_POLL_S = 0.02  # [s]


@dataclass(frozen=True)
class Execution:
    """What :meth:`Robot.execute` ran.

    Attributes:
        trajectory: the trajectory approved.
        status: the robot's status at the end (``status.digest`` is what ran: the approved one
            or, joined while it moved, a newer one of its lineage).
        tool_pose: where the arm's tool stands at the end (world frame) [m, xyzw].
        slowed: the trajectory ran longer than its timing (slowed for the joints' speed).
        foreign: trajectory messages of another lineage the robot refused meanwhile.
        clearances: the smallest distance [m] of the arm to each obstacle on the way.
    """

    trajectory: Trajectory
    status: RobotStatus
    tool_pose: Array | None
    slowed: bool = False
    foreign: int = 0
    clearances: Mapping[str, float] = field(default_factory=dict)

    @property
    def joined(self) -> bool:
        """Whether the robot joined a newer trajectory of the approved one's lineage."""
        return self.status.digest != self.trajectory.digest


def named(seq: int | None, digest: str | None) -> str:
    """``trajectory 41 (sha256 1f0c2a9be34d)``: how ``pbd`` names a trajectory."""
    return f"trajectory {'?' if seq is None else seq} (sha256 {short(digest)})"


def _seq() -> int:
    # Commands of one sender increase by one; a time base keeps successive runs increasing.
    return time.time_ns() // 1_000_000


def _refusals(status: RobotStatus) -> int:
    # Trajectories of another lineage refused while the arm moves are not refusals of ours: the
    # motion goes on (they are reported at the end).
    return sum(n for kind, n in status.errors.items() if kind != "lineage")


class Robot:
    """The robot service (``services.robot``); reach it as ``cell.robot``."""

    def __init__(self, link: Link, engine: Engine, demos: Demos) -> None:
        self._link = link
        self._engine = engine
        self._demos = demos

    # -- what it is doing ----------------------------------------------------------------

    def status(self, timeout_s: float | None = None) -> RobotStatus:
        """What the robot service is doing: motion, task, trajectory, recording, refusals."""
        return self._link.request(self._link.topics.robot_status(), None, RobotStatus, timeout_s)

    def state(self, timeout_s: float | None = None) -> RobotState:
        """The next measurement the robot publishes: joints [rad], tool pose, gripper [m]."""
        link = self._link
        wait = link.wait_s(timeout_s)
        deadline = time.monotonic() + wait
        key = link.topics.robot_state()
        with link.session.declare_subscriber(key, zenoh.handlers.RingChannel(1)) as sub:
            # Polled, not recv(): a blocked main thread would ignore Ctrl-C.
            while (sample := sub.try_recv()) is None:
                if time.monotonic() > deadline:
                    raise link.unavailable(
                        f"no robot state on {key} within {wait:g} s (is services.robot running?)"
                    )
                time.sleep(_POLL_S)
            return decode(sample.payload.to_bytes(), RobotState)

    def wait_status(
        self,
        done: Callable[[RobotStatus], bool],
        timeout_s: float,
        what: str,
        tick: Callable[[], None] = lambda: None,
    ) -> RobotStatus:
        """Poll the robot's status until ``done``; ``tick`` runs between polls.
        :class:`Timeout` after ``timeout_s`` [s] ("the robot did not ``what`` within …")."""
        deadline = time.monotonic() + timeout_s
        while True:
            status = self.status(min(timeout_s, 5.0))
            if done(status):
                return status
            if time.monotonic() > deadline:
                raise Timeout(f"the robot did not {what} within {timeout_s:g} s")
            tick()
            time.sleep(_POLL_S)

    # -- commands ------------------------------------------------------------------------

    def _publisher(self, timeout_s: float) -> zenoh.Publisher:
        """A publisher of robot commands, once the robot's subscriber is routed to it."""
        return self._link.publisher(self._link.topics.robot_command(), "robot", timeout_s)

    def stop(self, timeout_s: float | None = None) -> RobotStatus:
        """Stop the arm where it is; returns once it no longer executes."""
        wait = self._link.wait_s(timeout_s)
        publisher = self._publisher(wait)
        try:
            publisher.put(encode(RobotCommand("stop", _seq(), time.time())))
        finally:
            publisher.undeclare()  # type: ignore[no-untyped-call]
        return self.wait_status(lambda s: s.motion != "executing", wait, "stop")

    def recover(self, timeout_s: float | None = None) -> RobotStatus:
        """Ask a real arm in an error state (``fault``) to recover; the status once the robot
        answered. :class:`RobotFailed` (with the robot's reason) when it could not."""
        wait = self._link.wait_s(timeout_s)
        before = self.status(wait)
        seq = _seq()
        publisher = self._publisher(wait)
        try:
            publisher.put(encode(RobotCommand("recover", seq, time.time())))
        finally:
            publisher.undeclare()  # type: ignore[no-untyped-call]
        status = self.wait_status(lambda s: s.command_seq == seq, wait, "answer the recover")
        if status.errors.get("recover", 0) > before.errors.get("recover", 0):
            raise RobotFailed(f"robot: {status.error}", status)
        return status

    def execute(
        self,
        trajectory: Trajectory | None = None,
        *,
        require_converged: bool = True,
        timeout_s: float = 60.0,
        on_start: Callable[[Trajectory], None] | None = None,
    ) -> Execution:
        """Execute ``trajectory`` (default: the engine's current one) and hold the dead man's
        switch until the arm is done (see the module docstring).

        Raises :class:`NotConverged` for a trajectory not converged (unless
        ``require_converged`` is False), :class:`RobotFailed` when the robot refuses it, stops
        before its end or is lost, :class:`Timeout` after ``timeout_s`` [s] (the arm then
        stops within its watchdog). ``on_start`` runs once the command is sent.
        """
        traj = (
            self._engine.trajectory(extras=False, timeout_s=5.0)
            if trajectory is None
            else trajectory
        )
        if require_converged and not traj.converged:
            raise NotConverged(
                f"the engine's trajectory for scene {traj.scene_seq} has not converged "
                "(pbd watch --until-converged; or --any)"
            )
        before = self.status(5.0)
        refusals, foreign = _refusals(before), before.errors.get("lineage", 0)
        publisher = self._publisher(5.0)
        try:
            return self._run(traj, publisher, refusals, foreign, timeout_s, on_start)
        finally:
            publisher.undeclare()  # type: ignore[no-untyped-call]

    def _run(
        self,
        traj: Trajectory,
        publisher: zenoh.Publisher,
        refusals: int,
        foreign: int,
        timeout_s: float,
        on_start: Callable[[Trajectory], None] | None,
    ) -> Execution:
        msg, digest = traj.message, traj.digest
        first = seq = _seq()

        def send(action: str = "execute") -> None:
            nonlocal seq
            if action == "execute":
                cmd = RobotCommand(
                    action, seq, time.time(), msg.demo_name, msg.scene_seq, digest, msg.seq
                )
            else:
                cmd = RobotCommand(action, seq, time.time())
            publisher.put(encode(cmd))
            seq += 1

        def started(status: RobotStatus) -> bool:
            return status.started_by is not None and status.started_by >= first

        def ours(status: RobotStatus) -> bool:
            # What the robot runs descends from the trajectory approved here (the robot's guard).
            return status.task == "execute" and status.approved == digest

        def ended(status: RobotStatus) -> bool:
            seen = status.command_seq is not None and status.command_seq >= first
            refused = seen and _refusals(status) > refusals
            return refused or (
                started(status) and (not ours(status) or status.motion != "executing")
            )

        send()
        if on_start is not None:
            on_start(traj)
        last = [time.monotonic()]

        def renew() -> None:
            if time.monotonic() - last[0] >= RENEW_S:
                send()
                last[0] = time.monotonic()

        deadline = time.monotonic() + timeout_s
        try:
            status = self.wait_status(ended, timeout_s, "finish", renew)
        except KeyboardInterrupt:
            send("stop")
            raise
        except Unavailable as exc:
            send("stop")  # in case only its answers are lost; without renewals it stops anyway
            if isinstance(exc, Timeout) and time.monotonic() >= deadline:
                raise  # the caller's own deadline
            # The link to the robot is gone, or the robot is: a poll went unanswered.
            raise RobotFailed(
                f"robot: lost ({exc}); the arm stops within its watchdog of the last command"
            ) from None
        lineage = status.errors.get("lineage", 0) - foreign
        duration = float(msg.times[-1] - msg.times[0])
        if status.motion == "finished" and ours(status) and started(status):
            state = self.state(5.0)
            slowed = status.duration is not None and status.duration > duration + 1e-3
            clearances = dict(status.clearances)
            return Execution(traj, status, state.tool_pose, slowed, lineage, clearances)
        # Not a bad call (that is status 2): the robot said no, or stopped on its way.
        if _refusals(status) > refusals:
            raise RobotFailed(f"robot refused: {status.error}", status)
        if started(status) and not ours(status):
            raise RobotFailed(
                f"robot: runs {named(status.trajectory_seq, status.digest)}, not the approved one",
                status,
            )
        if lineage > 0 and status.motion == "stopped":
            raise RobotFailed(f"robot: stopped before the end: {status.error}", status)
        raise RobotFailed(f"robot: {status.motion} before the end", status)

    # -- teaching and guiding ------------------------------------------------------------

    def teach_start(
        self,
        name: str,
        references: Sequence[ReferenceEntry] | None = None,
        timeout_s: float | None = None,
    ) -> tuple[ReferenceEntry, ...]:
        """Start recording the robot's motion as demonstration ``name``, with ``references``
        (default: every object of the engine's scene now, its obstacles too); returns them."""
        link = self._link
        if references is None:
            try:
                scene: SceneUpdate = self._engine.scene(timeout_s)
            except Refused as exc:
                raise ClientError(
                    f"teach start: no scene to take the references from ({exc.message}); "
                    "load a demonstration into the engine or pass --scene FILE"
                ) from None
            # The engine's obstacles include the objects the *loaded* demonstration does not
            # know; for the new one they are references like the others.
            references = scene.objects
        msg = TeachStart(name, tuple(references), time.time())
        link.request(link.topics.robot_teach("start"), msg, RobotStatus, timeout_s)
        return msg.references

    def teach_stop(
        self, store: bool = True, timeout_s: float | None = None
    ) -> tuple[DemonstrationMsg, DemoRef | None]:
        """Stop recording; the recorded demonstration, and where it was stored (``store``)."""
        link = self._link
        demo = link.request(link.topics.robot_teach("stop"), None, DemonstrationMsg, timeout_s)
        if not store:
            return demo, None
        return demo, self._demos.put(demo, timeout_s=timeout_s).ref

    def guide(
        self,
        path: DemonstrationMsg | str | Path,
        *,
        to_start: bool = False,
        wait: bool = True,
        timeout_s: float = 60.0,
    ) -> RobotStatus:
        """Move the simulated arm along ``path`` (a message, or a CSV file
        ``t,x,y,z,qx,qy,qz,qw[,gripper]``) as a guiding hand would: first to its start at a safe
        speed, then at its timing. ``to_start``: only to its first pose. ``wait``: return once
        the arm has finished (:class:`RobotFailed` if it stopped), else once it moves."""
        link = self._link
        msg = path if isinstance(path, DemonstrationMsg) else read_path(path)
        if to_start:
            gripper = None if msg.gripper is None else msg.gripper[:1]
            msg = DemonstrationMsg(msg.name, msg.times[:1], msg.poses[:1], gripper=gripper)
        status = link.request(link.topics.robot_guide(), msg, RobotStatus, timeout_s)
        if not wait:
            return status
        status = self.wait_until_guided(timeout_s)
        if status.motion != "finished":
            raise RobotFailed(f"robot: {status.motion}", status)
        return status

    def wait_until_guided(self, timeout_s: float) -> RobotStatus:
        """The robot's status once the guided motion ended (finished, stopped, watchdog, or
        another task took over); :class:`Timeout` after ``timeout_s`` [s]."""
        return self.wait_status(
            lambda s: s.task != "guide" or s.motion in ("finished", "stopped", "watchdog"),
            timeout_s,
            "finish the path",
        )


def read_path(path: str | Path) -> DemonstrationMsg:
    """A CSV path ``t,x,y,z,qx,qy,qz,qw[,gripper]`` as a demonstration without references."""
    from .paths import read_path as read

    return read(str(path))
