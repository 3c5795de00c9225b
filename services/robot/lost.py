"""The robot's rule for lost objects: no motion rests on a reference nobody sees.

The engine's trajectory lists the references it rests on (``AdaptedTrajectory.references``),
each with its state and its span: the trajectory times of the first and last sample linked to
it. A reference that is not trusted (``lost``: the camera has not seen it for a while;
``stale``: a newer scene naming it was refused) is a pose nobody vouches for any more.

- **Start**: a motion resting on an untrusted reference is refused, with the reason
  (:func:`start_refusal`).
- **During a motion** (:func:`stop_reason`): the arm stops when a reference it still rests on
  becomes untrusted, i.e. the motion has not yet passed the end of its span; once past it (the
  cup grasped and lifted from where it stood) the motion finishes. Why: before the end of the
  span the arm is on its way to a pose computed from the lost object, and going on would grasp
  at, or place onto, where the object *was*; after it, no remaining sample depends on that pose,
  and an object in the gripper is one a camera commonly loses sight of (the gripper covers its
  marker), so stopping then would leave it hanging in the air for no reason. A ``stale``
  reference stops the motion only when it is stale since a scene newer than the one the motion
  was adapted to (a newer report was refused): a restarted engine's resumed scene is stale
  since its own source time, no news about the world, so a neighbour's restart does not stop
  the arm (a new motion on it is still refused until a fresh scene comes).

Trajectories from engines that predate the field list no references: nothing is refused.
"""

from __future__ import annotations

from collections.abc import Sequence

from shared.contract.messages import AdaptedTrajectory, ReferenceState


def describe(ref: ReferenceState, now_unix: float) -> str:
    """``cup lost 2.3 s ago`` and the like, at Unix time ``now_unix`` [s]."""
    if ref.state == "lost":
        if ref.since is None:
            return f"{ref.id} lost (never seen)"
        return f"{ref.id} lost {max(now_unix - ref.since, 0.0):.1f} s ago"
    age = "" if ref.since is None else f" {max(now_unix - ref.since, 0.0):.1f} s ago"
    return f"{ref.id} {ref.state} (a newer scene naming it was refused{age})"


def _listed(refs: Sequence[ReferenceState], now_unix: float) -> str:
    return ", ".join(describe(r, now_unix) for r in refs)


def _no_news(ref: ReferenceState, planned_at: float | None) -> bool:
    """Whether ``ref`` is stale only since the scene the motion was adapted to, or an older one."""
    return (
        ref.state == "stale"
        and planned_at is not None
        and ref.since is not None
        and ref.since <= planned_at
    )


def start_refusal(msg: AdaptedTrajectory, what: str, now_unix: float) -> str | None:
    """Why ``msg`` must not start (``what``: ``execute 'pick_place' scene 3``), or None."""
    bad = [r for r in msg.references if not r.trusted]
    if not bad:
        return None
    spans = ", ".join(f"{r.id} {r.start:.2f}-{r.end:.2f} s" for r in bad)
    return (
        f"{_listed(bad, now_unix)}: {what} rests on {'it' if len(bad) == 1 else 'them'} "
        f"({spans}); not executed (pbd status shows when it is seen again)"
    )


def stop_reason(
    msg: AdaptedTrajectory,
    reached: float | None,
    now_unix: float,
    planned_at: float | None = None,
) -> str | None:
    """Why a motion of ``msg``'s demonstration that reached trajectory time ``reached`` [s]
    (None: unknown, taken as the start) and was adapted to the scene of Unix time
    ``planned_at`` [s] (None: unknown) must stop now, or None (module docstring)."""
    bad = [
        r
        for r in msg.references
        if not r.trusted and (reached is None or reached <= r.end) and not _no_news(r, planned_at)
    ]
    if not bad:
        return None
    at = "" if reached is None else f" at {reached:.2f} s"
    return (
        f"{_listed(bad, now_unix)}: the motion still rests on "
        f"{'it' if len(bad) == 1 else 'them'}; stopped{at}"
    )
