"""Perception results as JSON records (``pbd perceive``, and later the service's messages).

A frame's record::

    {"format": "pbd.perception/1", "source": "frame.png", "frame": 0, "stamp": 0.0,
     "references": [{"id": "cup", "status": "seen", "pose": [x, y, z, qx, qy, qz, qw],
                     "radius": 0.045, "stamp": 0.0, "marker": 7, "error_px": 0.03,
                     "ambiguous": false}, …],
     "ignored_markers": [12]}

``pose`` and ``stamp`` are null for a reference never seen; ``marker``/``error_px``/``ambiguous``
describe this frame's measurement and are null without one.
"""

from __future__ import annotations

from typing import Any

from shared.engine.model import Scene
from shared.formats.references import pose_to_json

from .pipeline import PerceptionResult, ReferenceEstimate

PERCEPTION_FORMAT = "pbd.perception/1"


def estimate_to_json(estimate: ReferenceEstimate) -> dict[str, Any]:
    """One reference's record."""
    obs = estimate.observation
    return {
        "id": estimate.reference_id,
        "status": estimate.status,
        "pose": None if estimate.pose is None else pose_to_json(estimate.pose),
        "radius": estimate.radius,
        "stamp": estimate.stamp,
        "marker": None if obs is None else obs.marker_id,
        "error_px": None if obs is None else round(obs.error_px, 4),
        "ambiguous": None if obs is None else obs.ambiguous,
    }


def result_to_json(result: PerceptionResult) -> dict[str, Any]:
    """One frame's record (see the module docstring)."""
    return {
        "format": PERCEPTION_FORMAT,
        "source": result.source,
        "frame": result.index,
        "stamp": result.stamp,
        "references": [estimate_to_json(e) for e in result.references],
        "ignored_markers": sorted(set(result.ignored_markers)),
    }


def result_to_scene(result: PerceptionResult) -> Scene:
    """The references seen in ``result`` as a scene (``pbd adapt --scene``)."""
    return Scene.of(result.seen())
