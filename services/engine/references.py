"""Which references a trajectory rests on, and how current each one's pose is.

A trajectory *rests on* a reference when some of its samples are linked to it (III-C: within
``d_max`` of it in the demonstration): those samples are re-projected from the reference's pose,
so a wrong pose moves them. Its span, the times of its first and last linked sample, says when
the motion depends on it; past the span (the cup grasped and lifted away from where it stood)
the rest of the motion does not.

Each such reference is in one state (``ReferenceState.STATES``), the first that applies:

- ``stale``: the newest scene naming it was refused (decoding aside): the trajectory rests on an
  older pose than its source reported last;
- ``lost``: the scene adapted to lists it as lost (its camera has not seen it for a while): the
  pose is the last seen one;
- ``stale`` too: the scene adapted to gives it, but is a previous engine process's, applied
  again when a restarted engine resumed, and no fresh scene came since (``since``: that scene's
  source time);
- ``demonstrated``: the scene does not give it (or there is no scene yet): the demonstrated pose,
  as the engine has always done for a missing reference;
- ``current`` otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping

from shared.contract.messages import ReferenceState, SceneUpdate
from shared.engine.simulation import ParticleSimulation

Span = tuple[float, float]  # [s] times of the first and last linked sample


def linked_spans(sim: ParticleSimulation) -> dict[str, Span]:
    """The span of every reference some sample is linked to, in the demonstration's order."""
    times = sim.demonstration.times
    spans: dict[str, Span] = {}
    for slot, ref in enumerate(sim.demonstration.references):
        samples, _ = sim.links.reference_links(slot)
        if samples.size:
            spans[ref.id] = (float(times[samples.min()]), float(times[samples.max()]))
    return spans


def reference_states(
    spans: Mapping[str, Span],
    scene: SceneUpdate | None,
    refused: SceneUpdate | None,
    unconfirmed: float | None = None,
) -> tuple[ReferenceState, ...]:
    """The state of each reference of ``spans`` given the ``scene`` adapted to (None: the
    demonstrated one), the newest scene ``refused`` since (None: none) and, for a resumed
    scene no fresh one confirmed yet, its source time ``unconfirmed`` [s] (None: confirmed)."""
    named = set() if refused is None else {o.id for o in refused.objects}
    lost = {} if scene is None else {r.id: r.last_seen for r in scene.lost}
    given = set() if scene is None else {r.id for r in scene.references}
    out = []
    for ref, (start, end) in spans.items():
        if refused is not None and ref in named:
            out.append(ReferenceState(ref, "stale", refused.source_time, start, end))
        elif ref in lost:
            out.append(ReferenceState(ref, "lost", lost[ref], start, end))
        elif unconfirmed is not None and ref in given:
            out.append(ReferenceState(ref, "stale", unconfirmed, start, end))
        elif ref not in given:
            out.append(ReferenceState(ref, "demonstrated", None, start, end))
        else:
            out.append(ReferenceState(ref, "current", None, start, end))
    return tuple(out)
