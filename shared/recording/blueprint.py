"""The viewer layout of a run: every service's file opened together (``make replay``) as one.

What it shows, and why (docs/recording.md, "Viewer layout"; pictures in docs/images/):

- **scene** (3-D): the arm, the objects (their bounding spheres and axes), the demonstrated
  (green) and adapted (red) tool paths, the adapted path's tool frames, the executed tool path
  (yellow), seen from the front right and above the table, looking at the
  middle of the task (:data:`EYE_POSITION`, :data:`EYE_TARGET`) rather than at the bounds of
  everything (the camera 0.9 m up and the arm's link meshes would otherwise set the framing).
  The reference links (a line from every sample to its object: a filled sheet at n ≈ 300), the
  obstacle links (a fan from every pushed sample to the obstacle's centre), the particles (on
  top of the adapted path) and the arm's collision geometry are in the view but hidden: one
  click in the blueprint panel shows them. The camera's 2-D data is left out of it:
  it has its own view.
- **camera** (2-D): the image with the detected markers and both trajectories projected into it
  (the paper's Figure 1).
- **energy** and **residual**: the engine's plots (their scales differ by 15 orders of magnitude,
  so they are two plots).
- **events**: the engine's event log.

The time panel opens on ``source_time``, the one timeline every file has (the engine's
``iteration`` is not on the robot's and the camera's data), following the newest data.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from . import paths

#: Where the 3-D view's eye is [m, base frame]: in front of the robot, to its right, above the
#: table, so that the arm, the objects and the paths between them are seen at once.
EYE_POSITION = (1.30, -0.80, 0.75)
#: What the eye looks at [m, base frame]: the middle of the objects of the task.
EYE_TARGET = (0.36, 0.0, 0.18)

#: The names of the views, in the order :func:`default_blueprint` lays them out.
VIEW_NAMES = ("scene", "camera", "energy", "residual", "events")

#: The robot names of the bundled arms' URDFs (shared/robot/models): the robot service's model
#: of each is logged under ``robot/<name>/``, its collision shapes under ``collision_geometries``.
#: An arm of one's own (``--arm PATH.urdf``) shows its collision shapes until hidden by hand.
ARM_NAMES = ("lwr7", "fr3", "panda", "ur5e")

#: Entities in the 3-D view but hidden at first: too dense, or on top of what matters (an arm's
#: collision shapes cover its visual meshes).
HIDDEN_IN_SCENE = (
    paths.ENGINE_REFERENCE_LINKS,
    paths.ENGINE_OBSTACLE_LINKS,
    paths.ENGINE_PARTICLES,
    *(f"{paths.ROBOT}/{name}/collision_geometries" for name in ARM_NAMES),
)


def scene_view() -> rrb.Spatial3DView:
    """The 3-D view: the workspace from :data:`EYE_POSITION`, the dense parts hidden."""
    return rrb.Spatial3DView(
        name="scene",
        origin="/",
        contents=["+ /**", f"- /{paths.CAMERA}/**"],
        eye_controls=rrb.EyeControls3D(
            position=EYE_POSITION, look_target=EYE_TARGET, eye_up=(0.0, 0.0, 1.0)
        ),
        overrides={f"/{path}": rrb.EntityBehavior(visible=False) for path in HIDDEN_IN_SCENE},
    )


def default_blueprint(*, panels: bool = True) -> rrb.Blueprint:
    """3-D scene on the left; on the right the camera image with markers and projected
    trajectories, the energy and residual plots and the events.

    ``panels``: show the viewer's side and time panels (False for screenshots: the views
    alone).
    """
    camera = rrb.Spatial2DView(name="camera", origin=paths.CAMERA_IMAGE)
    energy = rrb.TimeSeriesView(name="energy", origin=paths.ENGINE_ENERGY)
    residual = rrb.TimeSeriesView(name="residual", origin=paths.ENGINE_RESIDUAL)
    events = rrb.TextLogView(name="events", origin=paths.ENGINE_EVENTS)
    return rrb.Blueprint(
        rrb.Horizontal(
            scene_view(),
            rrb.Vertical(camera, rrb.Horizontal(energy, residual), events, row_shares=[3, 2, 1.2]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=paths.SOURCE_TIME, play_state="following"),
        collapse_panels=not panels,
    )
