"""The robot's own guard: which trajectory a command names, and which ones may join a motion.

Defence in depth behind the network's access control (docs/security.md): even a trajectory
published in the engine's name by someone else must not move the arm where the operator did
not approve. The rules, with the lineage defined in :mod:`shared.contract.lineage`:

- an execute command with a ``digest`` runs only the trajectory with that content (one this
  robot received, or the engine's answer to a query, checked the same way);
- a running motion is joined only by a converged trajectory of its lineage: same engine session
  and demonstration, and its ``parent`` links reach the running trajectory through converged
  trajectories this robot received. Anything else is refused and the motion goes on;
- two converged trajectories of the running motion's session that name the same parent are a
  fork: someone else publishes in the engine's name, and the arm stops.

What it cannot do: a stranger who reads the traffic can copy the session and name the running
trajectory as parent before the engine publishes its next one; the fork is then seen only when
the engine publishes again. Only access control (who may publish ``engine/trajectory``) closes
that, which is why this is the second line, not the first.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

from shared.contract.lineage import fork_of, lineage_gap, short, trajectory_digest
from shared.contract.messages import AdaptedTrajectory, RobotCommand

#: Converged trajectories remembered by digest: the parent chains a join must follow, and the
#: trajectories an execute command may name (the engine converges a few times per scene).
KNOWN_TRAJECTORIES = 64


@dataclass(frozen=True)
class Verdict:
    """Whether a converged trajectory joins the running motion; if not, why (and whether the
    arm must stop: a fork)."""

    join: bool
    reason: str | None = None
    halt: bool = False


class Guard:
    """The converged trajectories received, and the checks against them (not thread-safe)."""

    def __init__(self) -> None:
        self.known: OrderedDict[str, AdaptedTrajectory] = OrderedDict()

    def received(self, msg: AdaptedTrajectory) -> tuple[str, str | None]:
        """Remember the converged ``msg``; its digest and the digest it forks from (or None)."""
        digest = trajectory_digest(msg)
        fork = fork_of(msg, digest, self.known)
        self.known[digest] = msg
        self.known.move_to_end(digest)
        while len(self.known) > KNOWN_TRAJECTORIES:
            self.known.popitem(last=False)
        return digest, fork

    def named(
        self, cmd: RobotCommand, latest: AdaptedTrajectory | None
    ) -> tuple[AdaptedTrajectory, str] | None:
        """The received trajectory ``cmd`` names and its digest, or None (ask the engine)."""
        key = (cmd.demo_name, cmd.scene_seq)
        if cmd.digest is not None and cmd.digest in self.known:
            msg = self.known[cmd.digest]
            if (msg.demo_name, msg.scene_seq) == key:
                return msg, cmd.digest
        if latest is None or (latest.demo_name, latest.scene_seq) != key:
            return None
        digest = trajectory_digest(latest)
        return (latest, digest) if cmd.digest in (None, digest) else None

    def judge(
        self,
        running: AdaptedTrajectory,
        running_digest: str,
        msg: AdaptedTrajectory,
        digest: str,
        fork: str | None,
    ) -> Verdict:
        """Whether the converged ``msg`` (``digest``, forking from ``fork``) joins the motion
        running ``running`` (``running_digest``)."""
        what = f"trajectory {msg.seq} of {msg.demo_name!r} ({short(digest)})"
        if fork is not None and running.session == msg.session:
            return Verdict(
                False,
                f"{what}: names the parent {short(msg.parent)} of {short(fork)} too: two "
                "trajectories claim the engine's session; the arm stopped",
                halt=True,
            )
        gap = lineage_gap(msg, running, running_digest, self.known)
        if gap is not None:
            return Verdict(False, f"{what}: not joined, {gap}; the motion goes on")
        return Verdict(True)
