"""The viewer layout of a run: the 3-D scene, the camera image and the engine's energy plot."""

from __future__ import annotations

import rerun.blueprint as rrb

from . import paths


def default_blueprint() -> rrb.Blueprint:
    """3-D scene on the left (the camera shows as a frustum with its image); on the right the
    camera image with markers and projected trajectories, the energy/residual plot, the events.

    The time panel opens on the ``iteration`` timeline: the engine's data is the densest there.
    """
    scene = rrb.Spatial3DView(name="scene", origin="/")
    camera = rrb.Spatial2DView(name="camera", origin=paths.CAMERA_IMAGE)
    plot = rrb.TimeSeriesView(
        name="energy",
        origin="/",
        contents=[f"+ /{paths.ENGINE_ENERGY}", f"+ /{paths.ENGINE_RESIDUAL}"],
    )
    events = rrb.TextLogView(name="events", origin=paths.ENGINE_EVENTS)
    return rrb.Blueprint(
        rrb.Horizontal(
            scene,
            rrb.Vertical(camera, plot, events, row_shares=[3, 2, 1]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=paths.ITERATION),
        collapse_panels=False,
    )
