"""The long fault runs of ``make soak`` on the launched stack: every service SIGKILLed several
times, each back within 3 s (the hub's clients within 2 s of it) with the rest answering; and
1 kHz scene updates for 60 s with the engine's memory flat (≤ 10 % from 10 s in, ≤ 5 % over the
flood's second half) and its recording bounded by the size policy (docs/reliability.md has the
figures)."""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import psutil
import pytest
import zenoh
from launched_stack import (
    BACK_S,
    HUB_CLIENTS_BACK_S,
    SERVICES,
    SPARES,
    TOKENS,
    TOPICS,
    Up,
    answering,
    launched,
    port_open,
    tokens_of,
    watching,
)
from scenes import example, moved_scene
from service_procs import wait_until

from shared.contract.codec import encode
from shared.contract.messages import EngineStatus
from shared.contract.session import has_subscribers, request
from shared.recording.segments import MIB, segments, total_bytes

pytestmark = pytest.mark.soak

ROUNDS = 3  # kills of each service
FLOOD_HZ = 1000.0
FLOOD_S = 60.0
WARM_S = 10.0  # [s] into the flood: the engine's memory baseline (buffers filled once)
CAP_MIB, SEGMENT_MIB = 8, 2  # a small policy: 60 s of flood (~15 MB) runs into the cap


@pytest.fixture(scope="module")
def up(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Up]:
    folder = tmp_path_factory.mktemp("soak") / "recordings"
    with launched(
        folder,
        *("--recording-cap", str(CAP_MIB), "--recording-segment", str(SEGMENT_MIB)),
        spares=SPARES,
    ) as stack:
        yield stack


def test_every_service_killed_several_times_comes_back(up: Up) -> None:
    back: dict[str, list[float]] = {name: [] for name in (*SERVICES, "hub")}
    with watching(up) as (session, tokens):
        for _ in range(ROUNDS):
            for service in SERVICES:
                up.await_spare(service)  # a restart is quick once its new spare is ready
                killed_at = time.monotonic()
                up.kill(service)
                wait_until(lambda s=service: tokens.gone(s), 2.0, f"{service}'s token to go")  # type: ignore[misc]
                for other in SERVICES:
                    assert other == service or answering(session, other), other
                up.wait(lambda s=service: tokens.alive(*tokens_of(s)), 10.0, f"{service} back")  # type: ignore[misc]
                back[service].append(max(tokens.since[t] for t in tokens_of(service)) - killed_at)
                for name in SERVICES:
                    up.wait(lambda n=name: answering(session, n), 10.0, f"{name} to answer")  # type: ignore[misc]
            up.await_spare("hub")
            up.kill("hub")
            wait_until(lambda: tokens.gone("demostore"), 5.0, "the hub's loss to be seen")
            wait_until(lambda: port_open(up.endpoint), 10.0, "the hub's port")
            port_at = time.monotonic()
            up.wait(lambda: tokens.alive(*TOKENS), 10.0, "every client")
            back["hub"].append(max(tokens.since.values()) - port_at)
    for name, times in back.items():
        what = "clients back after the port" if name == "hub" else "SIGKILL → token"
        print(
            f"{name}: {len(times)} kills, {what}: median {statistics.median(times):.2f} s, "
            f"max {max(times):.2f} s"
        )
    assert all(t <= BACK_S for s in SERVICES for t in back[s]), back
    assert all(t <= HUB_CLIENTS_BACK_S for t in back["hub"]), back


def _reached(at: float) -> Callable[[], bool]:
    """Whether the monotonic clock has passed ``at`` [s] (a condition for wait_until)."""
    return lambda: time.monotonic() >= at


def _flood(session: zenoh.Session, stop: threading.Event, sent: list[int]) -> None:
    """Publish a moving cup at FLOOD_HZ until ``stop``, paced on the clock."""
    demo = example()
    payloads = [
        encode(moved_scene(demo, "cup", (0.55 + 0.05 * np.sin(k / 50.0), -0.05, 0.045), 0.0, 0))
        for k in range(100)
    ]
    publisher = session.declare_publisher(TOPICS.scene_update())
    try:
        wait_until(lambda: has_subscribers(publisher), 10.0, "the engine's subscriber")
        period = 1.0 / FLOOD_HZ
        next_at = time.monotonic()
        k = 0
        while not stop.is_set():
            if k % 100 == 0:  # a fresh scene each 100th; the others are the prepared payloads
                xyz = (0.55 + 0.05 * np.sin(k / 50.0), -0.05, 0.045)
                publisher.put(encode(moved_scene(demo, "cup", xyz, 0.0, 1_000_000 + k)))
            else:
                publisher.put(payloads[k % 100])
            k += 1
            sent[0] = k
            next_at += period
            # Pacing of the publisher (not a wait for a condition): 1 kHz on the clock.
            time.sleep(max(0.0, next_at - time.monotonic()))
    finally:
        publisher.undeclare()  # type: ignore[no-untyped-call]


def test_a_1khz_scene_flood_for_60_s_leaves_memory_and_recording_bounded(up: Up) -> None:
    engine = psutil.Process(up.pid("engine"))
    folder = next(p for p in up.recordings.iterdir() if p.is_dir())
    with watching(up) as (session, _tokens):
        stop = threading.Event()
        sent = [0]
        flood = threading.Thread(target=_flood, args=(session, stop, sent), daemon=True)
        start = time.monotonic()
        flood.start()
        rss: list[tuple[float, int]] = []  # (seconds into the flood, engine RSS [B])
        try:
            for mark in np.arange(WARM_S, FLOOD_S + 0.5, 5.0):
                at = start + float(mark)
                wait_until(_reached(at), at - time.monotonic() + 1.0, "the next sample")
                rss.append((float(mark), engine.memory_info().rss))
        finally:
            stop.set()
            flood.join(10.0)
        elapsed = time.monotonic() - start
        status = request(session, TOPICS.engine_status(), None, EngineStatus, 10.0)
        assert status.scenes_received >= 0.5 * sent[0], status
    # A leak grows the whole time; filling buffers levels off: the second half of the flood
    # must stay nearly flat as well. (This test found one: ~0.9 MiB/s, the recording's blueprint
    # sent again into every new segment, shared/recording/recorder.py; +8.5 % and +12.7 % in
    # two CI runs, +42.8 % over 180 s. Without it: -0.6 %.)
    (_, warm_rss), (_, end_rss) = rss[0], rss[-1]
    half_rss = next(r for t, r in rss if t >= (WARM_S + FLOOD_S) / 2.0)
    growth, late_growth = end_rss / warm_rss - 1.0, end_rss / half_rss - 1.0
    kept = segments(folder, "engine")
    total = total_bytes(folder, "engine")
    print(
        f"flood: {sent[0]} scenes in {elapsed:.0f} s ({sent[0] / elapsed:.0f}/s), engine "
        f"received {status.scenes_received}, applied {status.scenes_applied}; RSS "
        f"{warm_rss / MIB:.0f} → {half_rss / MIB:.0f} → {end_rss / MIB:.0f} MiB ({growth:+.1%}, "
        f"second half {late_growth:+.1%}; every 5 s: "
        f"{', '.join(f'{r / MIB:.0f}' for _, r in rss)}); engine recording "
        f"{total / MIB:.1f} MiB in {len(kept)} segments (newest #{kept[-1][0]}), cap {CAP_MIB} MiB"
    )
    assert engine.pid == up.pid("engine")  # not restarted meanwhile
    # On a loaded 2-core machine a Python publisher falls short of 1 kHz (779/s measured at a
    # load average of 18); below half of it the run would not be a flood any more.
    assert sent[0] >= 0.5 * FLOOD_HZ * FLOOD_S
    assert kept[0][0] >= 1  # the cap was reached: the first segments are gone
    assert late_growth <= 0.05
    assert growth <= 0.10
    # The cap, plus per segment what one check period (1 s) can overshoot at the flood's rate.
    assert total <= (CAP_MIB + (CAP_MIB // SEGMENT_MIB) * 3) * MIB
    assert len(kept) <= CAP_MIB // SEGMENT_MIB
    assert Path(kept[-1][1]).stat().st_size > 0
