"""Whether an execute command names the trajectory it approves (``--require-digest``).

An execute command names a trajectory by its demonstration and scene, and ``pbd robot execute``
adds its ``digest`` (shared/contract/lineage.py): the robot then runs only that content. An
older client sends no digest, and the robot runs whatever it last received for that (demo,
scene), which another identity allowed to publish trajectories may have sent. With
``--require-digest`` (on by default when the robot runs with an identity: the secure profile)
such a command is refused; without it (the plain loopback stack) old clients keep working.
"""

from __future__ import annotations

from shared.contract.messages import RobotCommand

#: The error kind a refused command is counted under in the robot's status.
NO_DIGEST = "no_digest"


def missing_digest(cmd: RobotCommand, required: bool) -> str | None:
    """The one-line reason to refuse ``cmd``, or None: only an execute without a digest is
    refused, and only when digests are ``required``."""
    if not required or cmd.action != "execute" or cmd.digest is not None:
        return None
    return (
        f"execute {cmd.demo_name!r} scene {cmd.scene_seq} (command {cmd.seq}) refused: it names "
        "no trajectory digest and this robot requires one (--require-digest; pbd robot execute "
        "sends it)"
    )
