"""The hub's size limits (deploy/zenoh/hub-secure.json5) are the codec's, key by key and kind
by kind, and no query the access control lets through escapes them by a wildcard.

Zenoh's semantics, mirrored here with its own key expressions (no session): a message gets the
smallest limit of the low-pass filters of its kind whose key expression includes its key; the
access control allows a message when one of its rules includes the key. The integration test
(tests/integration/services/test_security_limits.py) checks the same on a real hub.
"""

from __future__ import annotations

import json
from typing import Any

import pytest
import zenoh

from shared.contract.limits import MAX_PAYLOAD, MAX_SMALL_PAYLOAD
from shared.contract.session import DEPLOY_ZENOH
from shared.contract.topics import Topics

T = Topics()
S, B = MAX_SMALL_PAYLOAD, MAX_PAYLOAD

#: Every (kind, key) of the system with the codec's limit for the message it carries.
TRAFFIC: list[tuple[str, str, int]] = [
    ("put", T.scene_update(), S),
    ("put", T.reference_poses(), S),
    ("put", T.adapted_trajectory(), B),
    ("put", T.engine_status(), S),
    ("put", T.robot_state(), S),
    ("put", T.robot_command(), S),
    ("put", T.robot_status(), S),
    ("query", T.adapted_trajectory(), S),
    ("query", T.engine_status(), S),
    ("query", T.engine_load(), S),
    ("query", T.engine_scene(), S),
    ("query", T.demostore("put"), B),
    ("query", T.demostore("get"), S),
    ("query", T.demostore("list"), S),
    ("query", T.demostore("delete"), S),
    ("query", T.robot_status(), S),
    ("query", T.robot_teach("start"), S),
    ("query", T.robot_teach("stop"), S),
    ("query", T.robot_guide(), B),
    ("query", T.sim_world(), S),
    ("query", T.sim_world_set(), S),
    ("reply", T.adapted_trajectory(), B),
    ("reply", T.engine_status(), S),
    ("reply", T.engine_load(), S),
    ("reply", T.engine_scene(), S),
    ("reply", T.demostore("put"), S),
    ("reply", T.demostore("get"), B),
    ("reply", T.demostore("list"), B),
    ("reply", T.demostore("delete"), S),
    ("reply", T.robot_status(), S),
    ("reply", T.robot_teach("start"), S),
    ("reply", T.robot_teach("stop"), B),
    ("reply", T.robot_guide(), S),
    ("reply", T.sim_world(), S),
    ("reply", T.sim_world_set(), S),
]


def _section(name: str) -> list[dict[str, Any]]:
    config = zenoh.Config.from_file(str(DEPLOY_ZENOH / "hub-secure.json5"))
    entries: list[dict[str, Any]] = json.loads(config.get_json(name))
    return entries


def _includes(pattern: str, key: str) -> bool:
    return bool(zenoh.KeyExpr(pattern).includes(zenoh.KeyExpr(key)))


def limit(kind: str, key: str) -> int | None:
    """The hub's limit [bytes] for a message of ``kind`` on ``key`` (None: unlimited)."""
    sizes = [
        int(f["size_limit"])
        for f in _section("low_pass_filter")
        if kind in f["messages"] and any(_includes(p, key) for p in f["key_exprs"])
    ]
    return min(sizes, default=None)


def operator_queries() -> list[str]:
    """The key expressions the operator may query (its policy's query rules)."""
    policy = next(p for p in _section("access_control/policies") if p["id"] == "operator")
    rules = [r for r in _section("access_control/rules") if r["id"] in policy["rules"]]
    return [k for r in rules if "query" in r["messages"] for k in r["key_exprs"]]


@pytest.mark.parametrize(("kind", "key", "codec"), TRAFFIC)
def test_the_hubs_limit_is_the_codecs(kind: str, key: str, codec: int) -> None:
    assert limit(kind, key) == codec


def test_every_query_the_operator_may_send_is_held_to_the_smallest_limit_it_reaches() -> None:
    for pattern in operator_queries():
        reached = [c for kind, key, c in TRAFFIC if kind == "query" and _includes(pattern, key)]
        assert reached, f"{pattern}: the operator may query a key nobody serves"
        assert limit("query", pattern) == min(reached), pattern


@pytest.mark.parametrize(
    "probe", ["pbd/demostore/*", "pbd/**", "pbd/robot/*", "pbd/*/put", "pbd/demostore/**"]
)
def test_a_wildcard_spanning_a_bulk_request_and_a_small_one_is_refused(probe: str) -> None:
    assert not any(_includes(rule, probe) for rule in operator_queries())


@pytest.mark.parametrize(
    ("probe", "kind"),
    [
        ("pbd/sim/*", "query"),
        ("pbd/engine/*", "query"),
        ("pbd/robot/teach/*", "query"),
        ("pbd/scene/*", "put"),
        ("pbd/alive/*", "put"),
        ("pbd/robot/*", "put"),
    ],
)
def test_a_wildcard_inside_the_small_keys_gets_their_limit(probe: str, kind: str) -> None:
    assert limit(kind, probe) == S
