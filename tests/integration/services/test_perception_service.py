"""The perception service over real Zenoh with the synthetic source: subprocess hub and
perception, this process plays the engine and the operator.

One hub and one perception process serve the accuracy, move and hide tests (starting an
interpreter with OpenCV costs a second or two); each test places the simulated objects itself.
Tolerances: the deploy camera sees the 5 cm markers from ~1 m, where the library measured
0.16 mm median translation error; the contract asks ≤ 3 mm and ≤ 1°.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pytest
import zenoh
from scipy.spatial.transform import Rotation
from service_procs import START_TIMEOUT_S, Service, client_session, free_port, start, wait_until

from services.perception.config import DEPLOY
from services.perception.simworld import SimWorld, SimWorldCamera, read_world
from shared.contract.codec import decode
from shared.contract.messages import ReferenceEntry, ReferencePoses, SceneUpdate
from shared.contract.session import RemoteError, request, wait_for_token
from shared.contract.topics import Topics
from shared.perception import parse_extrinsics, read_calibration, read_reference_map

TOPICS = Topics()
TOL_M, TOL_RAD = 0.003, math.radians(1.0)
OUT_OF_VIEW = [0.5, 2.0, 0.045]  # [m] far to the side of the camera's field of view


def pose(xyz: list[float], yaw_deg: float) -> np.ndarray:
    quat = Rotation.from_euler("z", yaw_deg, degrees=True).as_quat()
    return np.concatenate((np.asarray(xyz, dtype=np.float64), quat))


def off(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Distance [m] and angle [rad] between two poses."""
    dot = min(1.0, abs(float(np.dot(a[3:], b[3:]))))
    return float(np.linalg.norm(a[:3] - b[:3])), 2.0 * math.acos(dot)


@dataclass
class Watch:
    """Every ReferencePoses and SceneUpdate perception publishes, with arrival times [s]."""

    session: zenoh.Session
    poses: list[tuple[float, ReferencePoses]] = field(default_factory=list)
    scenes: list[tuple[float, SceneUpdate]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def __post_init__(self) -> None:
        self._subs = [
            self.session.declare_subscriber(TOPICS.reference_poses(), self._on_poses),
            self.session.declare_subscriber(TOPICS.scene_update(), self._on_scene),
        ]

    def _on_poses(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), ReferencePoses)
        with self.lock:
            self.poses.append((time.time(), msg))

    def _on_scene(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes(), SceneUpdate)
        with self.lock:
            self.scenes.append((time.time(), msg))

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()  # type: ignore[no-untyped-call]

    def scene_where(
        self, ok: Callable[[SceneUpdate], bool], after: float, what: str
    ) -> SceneUpdate:
        """The first scene update taken after ``after`` [s, Unix] for which ``ok`` holds."""
        found: list[SceneUpdate] = []

        def ready() -> bool:
            with self.lock:
                found.extend(m for _, m in self.scenes if m.source_time > after and ok(m))
            return bool(found)

        wait_until(ready, 10.0, what)
        return found[0]

    def scene_arriving_after(
        self, ok: Callable[[SceneUpdate], bool], after: float, what: str
    ) -> SceneUpdate:
        """The first scene update *received* after ``after`` [s, Unix] for which ``ok`` holds
        (a scene sent again carries the time of the frame it goes out with, which a loaded
        perception may have taken before ``after``: it failed that way on two test workers)."""
        found: list[SceneUpdate] = []

        def ready() -> bool:
            with self.lock:
                found.extend(m for at, m in self.scenes if at > after and ok(m))
            return bool(found)

        wait_until(ready, 10.0, what)
        return found[0]


@dataclass
class Perception:
    endpoint: str
    session: zenoh.Session
    service: Service


@pytest.fixture(scope="module")
def perception(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Perception]:
    tmp = tmp_path_factory.mktemp("perception")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = start("services.hub", ["--listen", endpoint], tmp / "hub.log")
    service = start("services.perception", ["--connect", endpoint], tmp / "perception.log")
    try:
        with client_session(endpoint) as session:
            for name in ("perception", "simworld"):
                wait_for_token(session, TOPICS.alive(name), START_TIMEOUT_S)
            yield Perception(endpoint, session, service)
        # SIGTERM (as the launcher stops it): a clean exit within 2 s, status 0.
        assert service.stop(signal.SIGTERM, timeout_s=2.0) < 2.0
        assert service.proc.returncode == 0, service.log_text()
        assert "perception stopped" in service.log_text()
        hub.stop(signal.SIGINT, timeout_s=5.0)
    finally:
        service.kill()
        hub.kill()


@pytest.fixture
def watch(perception: Perception) -> Iterator[Watch]:
    w = Watch(perception.session)
    yield w
    w.close()


def place(session: zenoh.Session, **poses: np.ndarray) -> float:
    """Move simulated objects; the Unix time [s] just before the move."""
    before = time.time()
    refs = tuple(ReferenceEntry(ref, p, 0.0) for ref, p in poses.items())
    request(session, TOPICS.sim_world_set(), SceneUpdate(refs, time.time(), 0), SceneUpdate, 5.0)
    return before


def near(scene: SceneUpdate, ref: str, want: np.ndarray) -> bool:
    got = next((r.pose for r in scene.references if r.id == ref), None)
    if got is None:
        return False
    dist, angle = off(got, want)
    return dist <= TOL_M and angle <= TOL_RAD


def test_published_poses_match_the_simulated_world(perception: Perception, watch: Watch) -> None:
    cup, tray = pose([0.45, -0.1, 0.045], 30.0), pose([0.4, 0.25, 0.015], -20.0)
    after = place(perception.session, cup=cup, tray=tray)
    scene = watch.scene_where(
        lambda m: near(m, "cup", cup) and near(m, "tray", tray), after, "the placed scene"
    )
    radii = {r.id: r.radius for r in scene.references}
    assert radii == {"cup": 0.045, "tray": 0.06, "box": 0.07}  # from the marker map
    assert scene.source_time <= time.time()

    # The poses of the frame that confirmed the move, or a later one. Not simply the newest
    # received: the two topics are not ordered, and the frame before it (the move seen once,
    # not yet confirmed) reports the moved objects as not seen.
    def confirmed() -> list[ReferencePoses]:
        with watch.lock:
            return [m for _, m in watch.poses if m.source_time >= scene.source_time]

    wait_until(lambda: bool(confirmed()), 5.0, "reference poses of the confirming frame")
    last = confirmed()[0]
    assert {o.id: o.seen for o in last.observations} == {"cup": True, "tray": True, "box": True}
    for obs in last.observations:
        if obs.id == "box":
            continue  # not placed here: it stays where the world file put it
        truth = cup if obs.id == "cup" else tray
        assert obs.pose is not None
        dist, angle = off(obs.pose, truth)
        print(f"{obs.id}: {dist * 1000:.2f} mm, {math.degrees(angle):.3f} deg")
        assert dist <= TOL_M and angle <= TOL_RAD


def test_moving_a_simulated_object_moves_its_published_pose(
    perception: Perception, watch: Watch
) -> None:
    first = pose([0.5, -0.15, 0.045], 15.0)
    after = place(perception.session, cup=first)
    watch.scene_where(lambda m: near(m, "cup", first), after, "the cup at its first pose")
    moved = pose([0.59, -0.03, 0.045], 120.0)
    assert off(first, moved)[0] > 0.1
    after = place(perception.session, cup=moved)
    scene = watch.scene_where(lambda m: near(m, "cup", moved), after, "the moved cup")
    print(f"move → scene update: {(scene.source_time - after) * 1000:.0f} ms after the move")
    world = request(perception.session, TOPICS.sim_world(), None, SceneUpdate, 5.0)
    assert near(world, "cup", moved)  # the world holds what was placed, exactly
    with pytest.raises(RemoteError, match=r"bad_request: .*unknown object 'mug'"):
        place(perception.session, mug=moved)


def test_a_hidden_marker_is_reported_not_seen_and_not_moved(
    perception: Perception, watch: Watch
) -> None:
    cup, tray = pose([0.55, -0.1, 0.045], 0.0), pose([0.42, 0.22, 0.015], 0.0)
    after = place(perception.session, cup=cup, tray=tray)
    watch.scene_where(lambda m: near(m, "cup", cup), after, "the cup in view")
    hidden_at = place(perception.session, cup=pose(OUT_OF_VIEW, 0.0))

    def hidden() -> list[np.ndarray]:
        with watch.lock:
            frames = [m for _, m in watch.poses if m.source_time > hidden_at]
        cups = [o for m in frames for o in m.observations if o.id == "cup" and not o.seen]
        return [o.pose for o in cups if o.pose is not None]

    wait_until(lambda: len(hidden()) >= 3, 5.0, "the cup reported not seen")
    frozen = hidden()[0]
    # The last known pose, held: on the cup where it was seen, not moved towards anything.
    assert all(np.allclose(p, frozen) for p in hidden())
    assert off(frozen, cup)[0] <= TOL_M and off(frozen, cup)[1] <= TOL_RAD
    # The scene keeps the hidden cup at that pose (an engine would otherwise reset it to its
    # demonstrated pose) when the tray moves.
    tray_moved = pose([0.35, 0.3, 0.015], 45.0)
    after = place(perception.session, tray=tray_moved)
    scene = watch.scene_where(lambda m: near(m, "tray", tray_moved), after, "the moved tray")
    assert np.allclose(next(r.pose for r in scene.references if r.id == "cup"), frozen)
    with watch.lock:
        frames = [m for _, m in watch.poses if m.source_time > after]
    assert frames and all(not o.seen for m in frames for o in m.observations if o.id == "cup")


def test_an_engine_token_appearing_gets_the_current_scene_again(
    perception: Perception, watch: Watch
) -> None:
    # A restarted engine resumes its scene without reporting ``ready``: perception re-sends its
    # scene when the engine's liveliness token (re)appears, though nothing moved.
    cup = pose([0.5, -0.12, 0.045], 10.0)
    after = place(perception.session, cup=cup)
    watch.scene_where(lambda m: near(m, "cup", cup), after, "the placed cup")

    def quiet() -> bool:  # 10 frames in a row with no scene update: nothing moves
        with watch.lock:
            last_scene = watch.scenes[-1][0]
            return sum(1 for at, _ in watch.poses if at > last_scene) >= 10

    wait_until(quiet, 10.0, "the scene at rest")
    appeared = time.time()
    with client_session(perception.endpoint) as engine:
        token = engine.liveliness().declare_token(TOPICS.alive("engine"))
        try:
            scene = watch.scene_arriving_after(
                lambda m: near(m, "cup", cup), appeared, "the scene again"
            )
        finally:
            token.undeclare()  # type: ignore[no-untyped-call]
    assert scene.lost == ()


def _write_images(folder: Path) -> None:
    """A good frame, a corrupt file, a frame of the wrong size, a good frame."""
    camera = read_calibration(DEPLOY / "camera.yml")
    world = SimWorld(
        read_reference_map(DEPLOY / "markers.yml"), read_world(DEPLOY / "world.yml").poses
    )
    sim = SimWorldCamera(world, camera, parse_extrinsics(str(DEPLOY / "extrinsics.yml")), 0.0)
    sim.open()
    image = sim.read().image
    folder.mkdir()
    cv2.imwrite(str(folder / "00_good.png"), image)
    (folder / "01_corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 100)
    cv2.imwrite(str(folder / "02_small.png"), image[:480, :640])
    cv2.imwrite(str(folder / "03_good.png"), image)


def test_bad_frames_are_logged_and_counted_never_a_crash(
    hub: Service, endpoint: str, start_service: Callable[..., Service], tmp_path: Path
) -> None:
    folder = tmp_path / "frames"
    _write_images(folder)
    with client_session(endpoint) as session:
        watch = Watch(session)
        service = start_service(
            "services.perception", "--connect", endpoint, "--source", f"images:{folder}",
            "--rate-hz", "5",
        )  # fmt: skip
        wait_until(lambda: "end of stream" in service.log_text(), 20.0, "the end of the folder")
        watch.close()
        assert service.proc.poll() is None  # still serving after the end of the stream
        service.stop(signal.SIGINT)
    log = service.log_text()
    assert "01_corrupt.png: file: not an image OpenCV can decode" in log
    assert "2 frames" in log and "refused: bad_frame 2" in log
    # The first good frame may be published before this subscriber is routed; the last one not.
    assert watch.poses and all(m.seq in (1, 2) for _, m in watch.poses)
    arrived, last = watch.poses[-1]
    assert all(o.seen for o in last.observations)
    assert abs(last.source_time - arrived) < 5.0  # stamped in Unix time, not "0.6 s"


def test_a_missing_camera_is_one_line_and_status_2(start_service: Callable[..., Service]) -> None:
    service = start_service("services.perception", "--source", "camera:99")
    assert service.proc.wait(20.0) == 2
    assert "perception failed: camera 99: cannot open /dev/video99" in service.log_text()
