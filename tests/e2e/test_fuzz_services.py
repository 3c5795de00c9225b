"""Every subscribed topic and every queryable of the running services, fuzzed with hypothesis.

The services run as real processes on loopback (hub, demostore, engine, perception with the
simulated world, robot with its simulator), and every key of deploy/services.yaml they subscribe
to or answer gets the known attacks of issue 12 and random hostile payloads (hostile_payloads.py):
6 per key in ``make test``, PBD_FUZZ_EXAMPLES (default 1,000) in the ``soak``-marked run of
``make soak`` (``PBD_FUZZ_EXAMPLES=1000 pytest -m soak -s tests/e2e/test_fuzz_services.py``:
~18 min on two busy cores). Every query must be
answered (a reply or an error reply, never Zenoh's timeout); afterwards every service is alive,
answers a good query, and a good scene still adapts to convergence. The test prints the
figures for docs/reliability.md (payloads per key, answers, survivors).
"""

from __future__ import annotations

import os
import signal
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest
import zenoh
from engine_stack import Collector, Stack, running_stack, store_and_load
from hostile_payloads import known_attacks, payloads
from hypothesis import HealthCheck, Phase, given, settings
from scenes import example, moved_scene
from service_procs import START_TIMEOUT_S, Service, start, wait_until

from services.launcher.manifest import load_manifest
from shared.contract import (
    DecodeError,
    DemoCatalog,
    EngineStatus,
    ErrorReply,
    RobotStatus,
    SceneUpdate,
    decode,
    encode,
)
from shared.contract.session import has_subscribers, request, wait_for_token
from shared.contract.topics import Topics

#: Random payloads per key in the default run (the whole test ~50 s, mostly starting services).
EXAMPLES = 6
#: ... and in the soak run.
SOAK_EXAMPLES = int(os.environ.get("PBD_FUZZ_EXAMPLES", "1000"))
QUERY_TIMEOUT_S = 10.0  # [s] a service that takes longer has not answered
#: [s] for each service to come up: five interpreters start at once on two cores shared with
#: other test runs (the engine's imports alone took over 15 s on a loaded machine).
UP_TIMEOUT_S = 90.0
TOPICS = Topics()
SERVICES = ("demostore", "engine", "perception", "robot")


@dataclass(frozen=True)
class Target:
    """One key a service reads: a subscribed topic or a queryable, and its request schema."""

    key: str  # relative to the prefix, as in the manifest
    queryable: bool
    schema: str | None


def targets() -> list[Target]:
    """Every subscribed topic and queryable of the started services, from the manifest."""
    found: dict[tuple[str, bool], Target] = {}
    for process in load_manifest().services:
        for key, schema in process.subscribes.items():
            found[key, False] = Target(key, False, schema)
        for key, spec in process.queryables.items():
            found[key, True] = Target(key, True, spec.request)
    return sorted(found.values(), key=lambda t: (t.queryable, t.key))


@contextmanager
def fuzz_stack(tmp: Path) -> Iterator[tuple[Stack, dict[str, Service]]]:
    """The engine stack plus perception (the simulated world) and the simulated robot."""
    with running_stack(tmp, ["--mode", "solve"], UP_TIMEOUT_S) as stack:
        more: dict[str, Service] = {}
        try:
            more["perception"] = start(
                "services.perception",
                ["--connect", stack.endpoint, "--rate-hz", "2", "--lost-after", "5"],
                tmp / "perception.log",
            )
            more["robot"] = start(
                "services.robot", ["--connect", stack.endpoint], tmp / "robot.log"
            )
            for name in ("perception", "simworld", "robot"):
                wait_for_token(stack.session, TOPICS.alive(name), UP_TIMEOUT_S)
            yield stack, {**stack.services, **more}
            for service in more.values():
                if service.proc.poll() is None:
                    service.stop(signal.SIGINT, timeout_s=10.0)
        finally:
            for service in more.values():
                service.kill()


def answer(session: zenoh.Session, key: str, payload: bytes) -> str:
    """``ok`` or the error reply's code; ``unanswered`` when only Zenoh's timeout came."""
    codes = []
    for reply in session.get(key, payload=payload, timeout=QUERY_TIMEOUT_S):
        if reply.ok is not None:
            return "ok"
        raw = reply.err.payload.to_bytes() if reply.err is not None else b""
        if raw == b"Timeout":
            continue
        try:
            codes.append(decode(raw, ErrorReply).code)
        except DecodeError:
            codes.append("not an ErrorReply")
    return codes[0] if codes else "unanswered"


class Fuzzer:
    """Sends payloads to one target and counts what came back."""

    def __init__(self, session: zenoh.Session, target: Target) -> None:
        self.session = session
        self.target = target
        self.key = f"{TOPICS.prefix}/{target.key}"
        self.counts: Counter[str] = Counter()
        self.unanswered: list[bytes] = []
        self._pub = None if target.queryable else session.declare_publisher(self.key)
        if self._pub is not None:
            pub = self._pub
            wait_until(lambda: has_subscribers(pub), START_TIMEOUT_S, f"a subscriber of {self.key}")

    def send(self, payload: bytes) -> None:
        if self._pub is not None:
            self._pub.put(payload)
            self.counts["sent"] += 1
            return
        outcome = answer(self.session, self.key, payload)
        self.counts[outcome] += 1
        if outcome in ("unanswered", "not an ErrorReply"):
            self.unanswered.append(payload[:120])

    def close(self) -> None:
        if self._pub is not None:
            self._pub.undeclare()  # type: ignore[no-untyped-call]


def fuzz(fuzzer: Fuzzer, services: dict[str, Service], examples: int) -> None:
    """The known attacks, then ``examples`` random payloads; every process must stay up."""
    for payload in known_attacks(fuzzer.target.schema):
        fuzzer.send(payload)

    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        phases=[Phase.generate],  # no shrinking: a failure is judged after the run, by survival
        suppress_health_check=list(HealthCheck),
    )
    @given(payloads(fuzzer.target.schema))
    def send(payload: bytes) -> None:
        fuzzer.send(payload)

    send()
    dead = [n for n, s in services.items() if s.proc.poll() is not None]
    assert not dead, f"{dead} died under {fuzzer.target.key}"


def alive_and_answering(stack: Stack, services: dict[str, Service]) -> None:
    """Every process up, every token alive, each service answering a good query."""
    assert all(s.proc.poll() is None for s in services.values())
    for name in (*SERVICES, "simworld"):
        wait_for_token(stack.session, TOPICS.alive(name), 5.0)
    s = stack.session
    request(s, TOPICS.engine_status(), None, EngineStatus, QUERY_TIMEOUT_S)
    request(s, TOPICS.demostore("list"), None, DemoCatalog, QUERY_TIMEOUT_S)
    request(s, TOPICS.robot_status(), None, RobotStatus, QUERY_TIMEOUT_S)
    request(s, TOPICS.sim_world(), None, SceneUpdate, QUERY_TIMEOUT_S)


def a_good_scene_adapts(stack: Stack) -> float:
    """Load the example and adapt it to a moved cup; the seconds to a converged trajectory."""
    demo = example()
    store_and_load(stack.session, demo)
    collector = Collector(stack.session)
    publisher = stack.session.declare_publisher(TOPICS.scene_update())
    seq = 10**9  # above any sequence number the fuzzing or the camera sent
    scene = moved_scene(demo, "cup", (0.59, -0.03, 0.045), 120.0, seq)
    try:
        start_s = time.monotonic()
        deadline = start_s + 60.0
        while time.monotonic() < deadline:
            # Again until it is the newest: the camera may publish the world after the load.
            publisher.put(encode(scene))
            try:
                collector.converged(seq, timeout_s=5.0)
                return time.monotonic() - start_s
            except pytest.fail.Exception:
                continue
        pytest.fail("no converged trajectory for a good scene after the fuzzing")
    finally:
        publisher.undeclare()  # type: ignore[no-untyped-call]
        collector.close()


def test_every_topic_and_queryable_survives_hostile_payloads(tmp_path: Path) -> None:
    run_fuzzing(tmp_path, EXAMPLES)


@pytest.mark.soak
def test_every_topic_and_queryable_survives_a_thousand_hostile_payloads(tmp_path: Path) -> None:
    run_fuzzing(tmp_path, SOAK_EXAMPLES)


def run_fuzzing(tmp_path: Path, examples: int) -> None:
    """Fuzz every target with ``examples`` random payloads, then check the stack (module doc)."""
    with fuzz_stack(tmp_path) as (stack, services):
        alive_and_answering(stack, services)
        started = time.monotonic()
        report = []
        for target in targets():
            fuzzer = Fuzzer(stack.session, target)
            try:
                fuzz(fuzzer, services, examples)
            finally:
                fuzzer.close()
            assert not fuzzer.unanswered, f"{target.key}: unanswered {fuzzer.unanswered[:3]}"
            report.append(f"{target.key}: {sum(fuzzer.counts.values())} {dict(fuzzer.counts)}")
        fuzz_s = time.monotonic() - started
        alive_and_answering(stack, services)
        adapt_s = a_good_scene_adapts(stack)
        print(
            f"\nfuzzed {len(report)} keys in {fuzz_s:.1f} s; every service alive; a good scene "
            f"converged {adapt_s:.1f} s after it was sent\n" + "\n".join(report)
        )
