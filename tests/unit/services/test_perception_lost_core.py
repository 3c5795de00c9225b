"""Perception's core reports a reference lost after ``lost_after_s`` unseen, in its poses and in
a scene update, and found again only with its new pose; frames from the real simulated camera
(noise-free: what is lost and when does not depend on the image noise, which cost half of each
frame, ~20 ms at 1280 x 720)."""

from __future__ import annotations

import numpy as np

from services.perception.config import DEPLOY, lost_after_error
from services.perception.core import FrameOutcome, PerceptionCore
from services.perception.simworld import SimWorld, SimWorldCamera, read_world
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.perception import (
    Frame,
    PerceptionPipeline,
    PipelineConfig,
    parse_extrinsics,
    read_calibration,
    read_reference_map,
)

CONFIG = PipelineConfig(
    read_calibration(DEPLOY / "camera.yml"),
    read_reference_map(DEPLOY / "markers.yml"),
    parse_extrinsics(str(DEPLOY / "extrinsics.yml")),
)
START = read_world(DEPLOY / "world.yml").poses
PERIOD_S = 1.0 / 15.0  # [s] the service's default frame period
OUT_OF_VIEW = np.array([1.5, 0.0, 0.045, 0.0, 0.0, 0.0, 1.0])  # [m] the brief's 1.5 m


class Camera:
    """The simulated world and its noise-free camera feeding one core, stamps 1/15 s apart."""

    def __init__(self, lost_after_s: float = 1.0) -> None:
        self.world = SimWorld(CONFIG.references, START)
        self.camera = SimWorldCamera(self.world, CONFIG.camera, CONFIG.pose_base_camera, noise=0.0)
        self.camera.open()
        self.core = PerceptionCore(PerceptionPipeline(CONFIG), lost_after_s=lost_after_s)
        self.t = 1000.0

    def step(self, frames: int) -> list[FrameOutcome]:
        out = []
        for _ in range(frames):
            self.t += PERIOD_S
            image = self.camera.read().image
            out.append(self.core.handle_frame(Frame(image, self.t, 0, "sim"), self.t))
        return out

    def move(self, ref: str, pose: np.ndarray) -> None:
        self.world.place(SceneUpdate((ReferenceEntry(ref, pose, 0.0),), 1.0, 0))


def scenes(outcomes: list[FrameOutcome]) -> list[SceneUpdate]:
    return [o.scene for o in outcomes if o.scene is not None]


def test_a_cup_out_of_view_is_lost_after_the_lost_time_and_found_with_its_new_pose() -> None:
    cam = Camera(lost_after_s=1.0)
    assert [s.lost for s in scenes(cam.step(3))] == [()]
    last_seen = cam.t
    cam.move("cup", OUT_OF_VIEW)
    quiet = cam.step(14)  # 0.93 s: not lost yet, nothing to publish
    assert not scenes(quiet) and not any(o.notes for o in quiet)
    out = cam.step(3)
    (lost_at,) = [i for i, o in enumerate(out) if o.scene is not None]
    scene = out[lost_at].scene
    assert scene is not None and [(r.id, r.last_seen) for r in scene.lost] == [("cup", last_seen)]
    (note,) = out[lost_at].notes
    assert note in ("cup lost: not seen for 1.0 s", "cup lost: not seen for 1.1 s")
    cup = next(r for r in scene.references if r.id == "cup")  # kept at its last pose
    assert np.linalg.norm(cup.pose[:3] - START["cup"][:3]) < 1e-3
    poses = out[-1].poses
    assert poses is not None
    assert {o.id: o.lost for o in poses.observations} == {"cup": True, "tray": False, "box": False}
    assert not scenes(cam.step(10))  # lost stays lost: no update per frame

    back = START["cup"].copy()
    back[:2] += (0.08, 0.05)  # back in view, 9 cm from where it was last seen
    cam.move("cup", back)
    found = scenes(cam.step(6))
    assert len(found) == 1 and found[0].lost == ()  # one update: found and moved at once
    cup = next(r for r in found[0].references if r.id == "cup")
    assert np.linalg.norm(cup.pose[:3] - back[:3]) < 1e-3


def test_a_camera_that_stops_delivering_loses_every_reference_on_the_wall_clock() -> None:
    cam = Camera(lost_after_s=0.5)
    cam.step(3)
    assert cam.core.tick(cam.t + 0.4).scene is None  # a short stall is no loss
    outcome = cam.core.tick(cam.t + 0.6)
    assert outcome.scene is not None and {r.id for r in outcome.scene.lost} == {
        "cup",
        "tray",
        "box",
    }
    assert cam.core.tick(cam.t + 0.7).scene is None  # said once
    assert len(outcome.notes) == 3 and all("not seen for 0.6 s" in n for n in outcome.notes)


def test_a_lost_time_shorter_than_two_frames_is_refused_at_the_command_line() -> None:
    assert lost_after_error(1.0, 15.0) is None and lost_after_error(0.1, 0.0) is None
    assert lost_after_error(0.1, 15.0) == (
        "--lost-after: 0.1 s is less than two frames at --rate-hz 15 (at least 0.133333 s): "
        "every reference would be lost between two frames"
    )
    assert lost_after_error(float("nan"), 15.0) == "--lost-after: must be a time > 0 s, got nan"


def test_a_restarted_perception_that_sees_nothing_still_reports_every_reference_lost() -> None:
    cam = Camera(lost_after_s=1.0)
    for k, ref in enumerate(("cup", "tray", "box")):  # the camera covered from the first frame
        cam.move(ref, OUT_OF_VIEW + np.array([0.0, 0.2 * k, 0.0, 0.0, 0.0, 0.0, 0.0]))
    early = cam.step(14)  # 0.93 s: nothing lost yet, nothing known: no scene
    assert not scenes(early)
    (scene,) = scenes(cam.step(16))  # once, when they become lost
    assert scene.references == () and scene.obstacles == ()
    assert [(r.id, r.last_seen) for r in scene.lost] == [
        ("cup", None),
        ("tray", None),
        ("box", None),
    ]
    cam.core.request_scene()  # an engine (re)appeared: it hears it again
    (again,) = scenes(cam.step(3))
    assert again.seq == scene.seq + 1 and {r.id for r in again.lost} == {"cup", "tray", "box"}
    assert not scenes(cam.step(5))


def test_a_perception_whose_frames_stop_before_it_saw_anything_reports_them_lost() -> None:
    cam = Camera(lost_after_s=0.5)
    for ref in ("cup", "tray", "box"):
        cam.move(ref, OUT_OF_VIEW)
    assert not scenes(cam.step(2))  # black frames, then the camera fails
    outcome = cam.core.tick(cam.t + 0.6)
    assert outcome.scene is not None and outcome.scene.references == ()
    assert {r.id for r in outcome.scene.lost} == {"cup", "tray", "box"}
    assert cam.core.tick(cam.t + 0.7).scene is None  # said once
