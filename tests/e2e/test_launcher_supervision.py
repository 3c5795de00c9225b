"""The launcher supervises: SIGKILL of any one service of the launched stack leaves the others
answering and brings the killed one back (its liveliness token) within 3 s; a killed hub is
restarted and every client is back within 2 s of it; a killed engine does not end the robot's
motion. One stack for the whole module (starting one costs ~15 s on two cores)."""

from __future__ import annotations

import re
import subprocess
import time
from collections.abc import Iterator

import pytest
from launched_stack import (
    BACK_S,
    HUB_CLIENTS_BACK_S,
    PBD,
    PROBES,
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
from service_procs import REPO, wait_until

from shared.contract.messages import EngineStatus
from shared.contract.session import request
from shared.recording.segments import segments

# A fault run of make soak (in .ci/run): a supervised stack of its own with warm spares, ~45 s.
pytestmark = pytest.mark.soak


@pytest.fixture(scope="module")
def up(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Up]:
    with launched(tmp_path_factory.mktemp("supervised") / "recordings", spares=SPARES) as stack:
        yield stack


def test_a_killed_engine_does_not_end_the_robots_motion(up: Up) -> None:
    """The policy of docs/reliability.md: the robot finishes the motion it was given."""
    with watching(up) as (session, _tokens):
        load = [PBD, "engine", "load", "pick_place", "--connect", up.endpoint, "--timeout", "60"]
        assert subprocess.run(load, cwd=REPO, capture_output=True, timeout=90).returncode == 0
        wait_until(
            lambda: request(session, TOPICS.engine_status(), None, EngineStatus, 5.0).converged,
            30.0,
            "a converged trajectory",
        )
        robot = up.pid("robot")
        execute = subprocess.Popen(
            [PBD, "robot", "execute", "--connect", up.endpoint],
            cwd=REPO,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            wait_until(
                lambda: PROBES["robot"](session).motion == "executing",  # type: ignore[attr-defined]
                20.0,
                "the robot to execute",
            )
            up.kill("engine")
            out, _ = execute.communicate(timeout=60.0)
        finally:
            execute.kill()
        assert execute.returncode == 0, out
        assert "finished" in out and "before the end" not in out
        assert up.pid("robot") == robot  # not restarted, not stopped
        up.wait(lambda: answering(session, "engine"), 10.0, "the engine to be back")


@pytest.mark.parametrize("service", SERVICES)
def test_a_killed_service_is_back_within_3_s_and_the_rest_keep_working(
    up: Up, service: str
) -> None:
    with watching(up) as (session, tokens):
        others = {s: up.pid(s) for s in SERVICES if s != service}
        up.await_spare(service)
        mark = len(up.output())
        killed_at = time.monotonic()
        old = up.kill(service)
        wait_until(lambda: tokens.gone(service), 2.0, f"{service}'s token to go")
        for other in others:  # while the killed one is down or coming back
            assert answering(session, other), other
        up.wait(
            lambda: tokens.alive(*tokens_of(service)),
            BACK_S + 2.0,  # fail with the measured time below rather than a bare timeout
            f"{service} to be back",
        )
        back_s = max(tokens.since[t] for t in tokens_of(service)) - killed_at
        print(f"{service}: SIGKILL → token back in {back_s:.2f} s")
        assert back_s <= BACK_S, up.output()[mark:]
        assert up.pid(service) != old
        assert {s: up.pid(s) for s in others} == others  # nobody else was touched
        for name in SERVICES:
            wait_until(lambda n=name: answering(session, n), 5.0, f"{name} to answer")  # type: ignore[misc]
        up.wait(lambda: f"{service} is back" in up.output()[mark:], 5.0, "the launcher's line")
        log = up.output()[mark:]
        assert f"{service} died (killed by SIGKILL)" in log
        assert re.search(rf"restarted {service} \(pid \d+, attempt \d+\) from its warm spare", log)
    if service != "demostore":  # the recording services: the restarted one appends a segment
        run = next(p for p in up.recordings.iterdir() if p.is_dir())
        names = [p.name for _, p in segments(run, service)]
        assert names[:2] == [f"{service}.rrd", f"{service}.1.rrd"], names
        assert re.search(rf"{service} died .*; restart attempt \d+ in \d+\.\d s", log)


def test_a_killed_hub_is_restarted_and_every_client_is_back_within_2_s(up: Up) -> None:
    with watching(up) as (session, tokens):
        clients = {s: up.pid(s) for s in SERVICES}
        up.await_spare("hub")
        killed_at = time.monotonic()
        up.kill("hub")
        wait_until(lambda: tokens.gone("demostore"), 5.0, "the hub's loss to be seen")
        wait_until(lambda: port_open(up.endpoint), 10.0, "the hub's port to open again")
        port_at = time.monotonic()
        up.wait(lambda: tokens.alive(*TOKENS), HUB_CLIENTS_BACK_S + 3.0, "every client")
        back_s = max(tokens.since.values()) - port_at
        print(
            f"hub: SIGKILL → port open {port_at - killed_at:.2f} s, "
            f"every client back {back_s:.2f} s later"
        )
        assert back_s <= HUB_CLIENTS_BACK_S, up.output()[-3000:]
        assert {s: up.pid(s) for s in SERVICES} == clients  # they reconnected, not restarted
        for name in SERVICES:
            assert answering(session, name), name
    assert "hub died (killed by SIGKILL)" in up.output()
