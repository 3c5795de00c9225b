"""Every query to the simulated world is answered (issue 12: ``sim/world/set`` left some queries
unanswered), and perception keeps serving after hostile ones.

A real perception process (synthetic source, two frames a second: the world, not the camera, is
under test) on a real hub.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import zenoh
from service_procs import START_TIMEOUT_S, Service, StartService

from shared.contract.codec import encode
from shared.contract.messages import ReferenceEntry, SceneUpdate
from shared.contract.session import RemoteError, query, request, wait_for_token
from shared.contract.topics import Topics

TOPICS = Topics()


def _placement(ref_id: str) -> SceneUpdate:
    pose = np.array([0.55, 0.0, 0.045, 0.0, 0.0, 0.0, 1.0])
    return SceneUpdate((ReferenceEntry(ref_id, pose, 0.04),), time.time(), 0)


def test_every_world_query_gets_an_answer(
    hub: Service, endpoint: str, client: zenoh.Session, start_service: StartService
) -> None:
    service = start_service("services.perception", "--connect", endpoint, "--rate-hz", "2")
    wait_for_token(client, TOPICS.alive("simworld"), START_TIMEOUT_S)
    key = TOPICS.sim_world_set()
    hostile = [
        b"",  # no payload at all
        b"\xc1",  # not msgpack
        b"\x91" * 100_000 + b"\xc0",  # 100,000 nested arrays
        encode(_placement("not-a-marker")),  # an object the marker map does not know
    ]
    for payload in hostile:
        with pytest.raises(RemoteError) as refused:
            query(client, key, payload, 5.0)  # a QueryTimeout (no answer) would fail here
        assert refused.value.code == "bad_request", refused.value
        assert len(refused.value.message) <= 1000
    placed = request(client, key, _placement("cup"), SceneUpdate, 5.0)
    assert [r.id for r in placed.references if r.id == "cup"] == ["cup"]
    world = request(client, TOPICS.sim_world(), None, SceneUpdate, 5.0)
    cup = next(r for r in world.references if r.id == "cup")
    assert cup.pose[:3].tolist() == pytest.approx([0.55, 0.0, 0.045])
    assert service.proc.poll() is None, service.log_text()
