"""How ``pbd status`` and ``pbd scene show`` word lost, stale and demonstrated references.

Ages are the reader's clock minus the time the source stamped (Unix time [s]): on one machine,
or clock-synchronised hosts, that is how long ago the camera last saw the object.
"""

from __future__ import annotations

from collections.abc import Sequence

from shared.contract.messages import LostReference, ReferenceState, SceneUpdate


def ago(since: float, now: float) -> str:
    """``2.3 s ago`` (never negative: clocks of two hosts may differ a little)."""
    return f"{max(now - since, 0.0):.1f} s ago"


def lost_label(lost: LostReference, now: float) -> str:
    """``lost 2.3 s ago`` or ``lost (never seen)``."""
    return "lost (never seen)" if lost.last_seen is None else f"lost {ago(lost.last_seen, now)}"


def state_label(ref: ReferenceState, now: float) -> str:
    """What one reference state means for the operator, in a few words."""
    if ref.state == "lost":
        when = "(never seen)" if ref.since is None else ago(ref.since, now)
        return f"lost {when}: at its last seen pose; pbd robot execute refuses"
    if ref.state == "stale":
        when = "" if ref.since is None else f" {ago(ref.since, now)}"
        return f"stale: a newer scene was refused{when}; pbd robot execute refuses"
    if ref.state == "demonstrated":
        return "demonstrated pose (no scene gave it)"
    return "current"


def state_lines(refs: Sequence[ReferenceState], now: float) -> list[str]:
    """The lines of ``pbd status`` about the references the trajectory rests on."""
    if not refs:
        return []
    width = max(len(r.id) for r in refs)
    return ["the trajectory rests on:"] + [
        f"  {r.id:<{width}}  {state_label(r, now)} (samples {r.start:.2f}-{r.end:.2f} s)"
        for r in refs
    ]


def other_lost_lines(
    scene: SceneUpdate | None, refs: Sequence[ReferenceState], now: float
) -> list[str]:
    """The lines of ``pbd status`` about lost objects the trajectory does not rest on (an
    obstacle, a reference far from every sample): nothing is refused for them."""
    if scene is None:
        return []
    rested = {r.id for r in refs}
    obstacles = {o.id for o in scene.obstacles}
    lines = [
        f"  {lost.id}  {lost_label(lost, now)}"
        + (": an obstacle, kept clear of at its last seen pose" if lost.id in obstacles else "")
        for lost in scene.lost
        if lost.id not in rested
    ]
    return ["lost, but nothing rests on it:", *lines] if lines else []
