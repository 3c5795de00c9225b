"""End to end: the real processes started as ``make up`` starts them, a scene move, Ctrl-C.

The launcher runs on a free port with a temporary recordings directory; its setup imports the
bundled example and loads it into the engine, as ``make up`` does.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np
import psutil
import pytest
from engine_stack import TOPICS, Collector
from launched_stack import Up, spawn_launcher
from scenes import example, target_error
from scipy.spatial.transform import Rotation
from service_procs import START_TIMEOUT_S, client_session, wait_until

from services.launcher.manifest import DEFAULT_MANIFEST, load_manifest
from shared.cli.main import main as pbd
from shared.contract.demostore_api import DemoCatalog
from shared.contract.messages import SceneUpdate
from shared.contract.session import request

StartLauncher = Callable[..., Up]
UP_TIMEOUT_S = 60.0  # [s] three interpreters and two setup commands on a loaded 2-core machine


def children(launcher: Up) -> list[psutil.Process]:
    """The started services, without the launcher's warm spares (none is used here)."""
    found: list[psutil.Process] = []
    for child in psutil.Process(launcher.proc.pid).children(recursive=True):
        try:
            if "services.launcher.spare" not in child.cmdline():
                found.append(child)
        except psutil.NoSuchProcess:
            pass
    return found


@pytest.fixture
def launch(tmp_path: Path) -> Iterator[StartLauncher]:
    started: list[Up] = []

    def start(*extra: str) -> Up:
        launcher = spawn_launcher(tmp_path / "recordings", *extra)
        started.append(launcher)
        return launcher

    yield start
    for launcher in started:  # whatever a failed test left behind
        if launcher.proc.poll() is None:
            for child in children(launcher):
                child.kill()
            launcher.proc.kill()
            launcher.proc.wait(10.0)


def gone(pids: Sequence[int]) -> bool:
    def dead(pid: int) -> bool:
        try:
            return bool(psutil.Process(pid).status() == psutil.STATUS_ZOMBIE)
        except psutil.NoSuchProcess:
            return True

    return all(dead(pid) for pid in pids)


def test_make_up_adapts_a_moved_cup_online_and_ctrl_c_leaves_nothing_behind(
    launch: StartLauncher,
) -> None:
    up = launch()
    wait_until(lambda: "launcher  | up: " in up.output(), UP_TIMEOUT_S, "make up")
    pids = [c.pid for c in children(up)]
    assert len(pids) == len(load_manifest(DEFAULT_MANIFEST).started), up.output()
    assert (up.recordings / "launcher.pid").read_text().strip() == str(up.proc.pid)
    with client_session(up.endpoint) as session:
        catalog = request(session, TOPICS.demostore("list"), None, DemoCatalog, 10.0)
        assert [d.name for d in catalog.demos] == ["pick_place"]
        collector = Collector(session)
        argv = ["scene", "move", "cup", "--xyz", "0.59", "-0.03", "0.045", "--rpy", "0", "0", "120"]
        assert pbd([*argv, "--connect", up.endpoint]) == 0
        scene = request(session, TOPICS.engine_scene(), None, SceneUpdate, 10.0)
        # The scene comes from the synthetic camera (perception): the move placed the cup in
        # the simulated world, and the engine adapts to the scene perceived since.
        arrived, final = collector.converged_since(scene.seq, START_TIMEOUT_S)
        collector.close()
    moved = np.array([0.59, -0.03, 0.045, *Rotation.from_euler("z", 120, degrees=True).as_quat()])
    cup = next(r for r in scene.references if r.id == "cup")
    assert np.linalg.norm(cup.pose[:3] - moved[:3]) <= 5e-3  # the camera's error: ~0.1-1 mm
    assert target_error(example(), "cup", moved, final.poses) <= 3e-3
    print(f"scene move → converged trajectory: {(arrived - final.source_time) * 1000:.0f} ms")

    start = time.monotonic()
    up.proc.send_signal(signal.SIGINT)
    assert up.proc.wait(30.0) == 0, up.output()
    print(f"Ctrl-C → everything stopped: {time.monotonic() - start:.1f} s")
    wait_until(lambda: gone(pids), 5.0, "every child to be gone")
    assert not (up.recordings / "launcher.pid").exists()
    wait_until(lambda: "launcher  | all stopped" in up.output(), 5.0, "the last line")
    out = up.output()
    for prefix in ("hub       | ", "demostore | ", "engine    | ", "setup     | stored pick_place"):
        assert prefix in out
    # Reverse order: the engine stopped first, the hub last.
    assert out.index("engine stopped (status 0)") < out.index("hub stopped (status 0)")
    assert "launcher  | all stopped" in (up.recordings / "up.log").read_text()


@pytest.mark.parametrize("second_signal", [False, True], ids=["timeout", "second-ctrl-c"])
def test_a_child_that_ignores_sigterm_is_killed(
    launch: StartLauncher, tmp_path: Path, second_signal: bool
) -> None:
    manifest = tmp_path / "hub-only.yaml"
    manifest.write_text('hub: {name: hub, module: services.hub, args: [--listen, "{endpoint}"]}\n')
    stop_timeout = "30" if second_signal else "1"
    up = launch("--manifest", str(manifest), "--stop-timeout", stop_timeout)
    wait_until(lambda: "launcher  | up: " in up.output(), UP_TIMEOUT_S, "make up")
    (hub,) = children(up)
    hub.suspend()  # SIGSTOP: SIGTERM stays pending, as with a service stuck in a C call
    start = time.monotonic()
    up.proc.send_signal(signal.SIGINT)
    if second_signal:
        wait_until(lambda: "received SIGINT, stopping" in up.output(), 5.0, "the first signal")
        up.proc.send_signal(signal.SIGINT)
    assert up.proc.wait(10.0) == 0, up.output()
    assert time.monotonic() - start < 5.0  # well before the 30 s stop timeout
    wait_until(lambda: gone([hub.pid]), 5.0, "the hub to be gone")
    if second_signal:
        assert "second signal: killing every child" in up.output()
    assert "hub stopped (status -9)" in up.output()
