"""What the services' refusal counters mean, and what to do about each.

``EngineStatus.errors`` and ``RobotStatus.errors`` count refused inputs by a short kind
(docs/messages.md, "What the engine refuses"). :func:`explain` turns one into a phrase an operator
reads without the docs: what was refused, and a hint. A kind this table does not know (a newer
service) is shown as it is.
"""

from __future__ import annotations

from collections.abc import Mapping

#: kind → (what each count is, a hint), for the engine's counters.
ENGINE: dict[str, tuple[str, str]] = {
    "no_demonstration": (
        "scene(s) before any demonstration was loaded",
        "harmless at start-up: the camera's first scene came before make up's load",
    ),
    "decode": ("scene payload(s) that were no valid scene", "a sender speaks another schema"),
    "invalid_scene": ("scene(s) the engine could not apply", "make logs says why"),
    "workspace": (
        "scene(s) with an object outside the workspace box",
        "pbd scene show; the engine's --workspace sets the box",
    ),
    "non_finite": (
        "scene(s) that drove the simulation to NaN and were taken back",
        "the previous scene and trajectory stay",
    ),
    "missing_reference": (
        "scene(s) lacking some of the demonstration's references",
        "those keep their demonstrated poses",
    ),
    "robot_state": (
        "robot state(s) refused (invalid, or a tool pose outside the workspace)",
        "the start in use stays",
    ),
    "bad_request": ("malformed load request(s)", "pbd engine load NAME"),
    "unknown_demo": ("load(s) of a name not stored", "pbd demo list"),
    "invalid_demo": ("load(s) of a demonstration that cannot be adapted", "make logs says why"),
    "demostore": ("load(s) that found no demostore", "pbd status: is demostore alive?"),
    "internal": ("failed worker step(s) (a bug)", "make logs has the traceback"),
}

#: kind → (what each count is, a hint), for the robot's counters.
ROBOT: dict[str, tuple[str, str]] = {
    "decode": ("command or trajectory payload(s) that were no valid message", ""),
    "unknown_trajectory": (
        "execute command(s) naming a trajectory the robot never received",
        "pbd watch; then pbd robot execute",
    ),
    "infeasible": (
        "trajectory(ies) the arm cannot follow (out of reach, against an obstacle)",
        "pbd robot state shows the last reason",
    ),
    "superseded": ("motion(s) replaced by a newer command or a stop", ""),
    "watchdog": (
        "motion(s) stopped because the execute command was not renewed",
        "the commanding process died or stalled",
    ),
    "bad_request": ("malformed request(s)", ""),
    "lineage": (
        "trajectory message(s) not of the running motion's lineage",
        "another publisher on the engine's key?",
    ),
    "no_digest": ("execute command(s) naming no digest (refused with an identity)", ""),
    "lost_reference": (
        "motion(s) refused or stopped on an object the camera lost",
        "pbd status lists it",
    ),
}


def explain(kind: str, count: int, table: Mapping[str, tuple[str, str]]) -> str:
    """``1 scene(s) before any demonstration was loaded (no_demonstration: harmless …)``."""
    meaning = table.get(kind)
    if meaning is None:
        return f"{count} {kind}"
    what, hint = meaning
    return f"{count} {what} ({kind}{': ' + hint if hint else ''})"
