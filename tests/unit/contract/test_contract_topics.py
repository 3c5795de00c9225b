"""Key expressions: well-formed for Zenoh, under the prefix, distinct, and matched as intended."""

from __future__ import annotations

import pytest
import zenoh

from shared.contract.topics import DEMOSTORE_OPS, Topics


def concrete_keys(topics: Topics) -> list[str]:
    return [
        topics.scene_update(),
        topics.reference_poses(),
        topics.adapted_trajectory(),
        topics.engine_status(),
        topics.engine_load(),
        *(topics.demostore(op) for op in DEMOSTORE_OPS),
        topics.robot_state(),
        topics.robot_command(),
        *(topics.alive(s) for s in ("hub", "demostore", "engine", "robot", "perception")),
    ]


@pytest.mark.parametrize("prefix", ["pbd", "pbd/cell1", "lab-2/arm_a"])
def test_keys_are_canonical_concrete_and_distinct(prefix: str) -> None:
    topics = Topics(prefix)
    keys = concrete_keys(topics)
    assert len(set(keys)) == len(keys)
    for key in keys:
        # Canonical (autocanonize changes nothing) and without wildcards.
        assert str(zenoh.KeyExpr.autocanonize(key)) == key
        assert key.startswith(prefix + "/")
        assert not {"*", "$", "?", "#"} & set(key)
        assert zenoh.KeyExpr(f"{prefix}/**").includes(key)


def test_alive_any_matches_every_token_and_nothing_else() -> None:
    topics = Topics()
    pattern = zenoh.KeyExpr(topics.alive_any())
    assert pattern.includes(topics.alive("demostore"))
    assert not pattern.intersects(topics.demostore("get"))
    assert not pattern.intersects(Topics("other").alive("demostore"))


def test_prefixes_do_not_overlap() -> None:
    a, b = Topics("pbd/cell1"), Topics("pbd/cell2")
    assert not zenoh.KeyExpr(a.scene_update()).intersects(b.scene_update())


@pytest.mark.parametrize("prefix", ["", "/pbd", "pbd/", "pbd//x", "pbd/*", "pb d", "pbd/**", "a$b"])
def test_bad_prefix_is_refused(prefix: str) -> None:
    with pytest.raises(ValueError, match="topic prefix"):
        Topics(prefix)


def test_bad_service_and_operation_names_are_refused() -> None:
    with pytest.raises(ValueError, match="service name"):
        Topics().alive("demo/store")
    with pytest.raises(ValueError, match="service name"):
        Topics().alive("*")
    with pytest.raises(ValueError, match="demostore operation 'patch'"):
        Topics().demostore("patch")
