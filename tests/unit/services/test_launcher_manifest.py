"""deploy/services.yaml agrees with itself, with shared/contract and with the code it names."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from services.launcher.manifest import (
    DEFAULT_MANIFEST,
    Manifest,
    ManifestError,
    Process,
    Queryable,
    load_manifest,
    problems,
)
from shared.cli.registry import command_names

PBD_COMMANDS = command_names()


def test_the_deployed_manifest_is_sound() -> None:
    manifest = load_manifest(DEFAULT_MANIFEST)
    assert problems(manifest, PBD_COMMANDS) == []
    assert [p.name for p in manifest.started][:3] == ["hub", "demostore", "engine"]
    assert "perception" in [p.name for p in manifest.started]
    assert "robot" in [p.name for p in manifest.started]
    engine = manifest.services[1]
    assert engine.subscribes == {
        "scene/update": "pbd.scene_update/1",
        "robot/state": "pbd.robot_state/1",
    }
    assert manifest.setup[0][:2] == ("demo", "import")


def test_every_kind_of_mistake_is_reported() -> None:
    sound = load_manifest(DEFAULT_MANIFEST)
    robot = Process(
        name="robot",
        module="services.robot_that_does_not_exist",
        subscribes={"robot/command": "pbd.robot_command/1"},  # nobody publishes it
        publishes={"robot/state": "pbd.robot_state/2"},  # wrong version
        queryables={"engine/scene": Queryable(None, "pbd.demo_ref/1")},  # wrong reply
        queries=("robot/calibrate",),  # nobody answers it
        commands=("fly",),
    )
    # The broken robot replaces the real one, and no tool commands or queries a robot.
    tools = tuple(
        dataclasses.replace(
            t,
            publishes={k: v for k, v in t.publishes.items() if not k.startswith("robot/")},
            queries=tuple(q for q in t.queries if not q.startswith("robot/")),
        )
        for t in sound.tools
    )
    broken = Manifest(
        hub=sound.hub,
        services=(*(s for s in sound.services if s.name != "robot"), robot),
        tools=tools,
        setup=(("teleport", "x"),),
    )
    found = problems(broken, PBD_COMMANDS)
    assert found == [
        "robot: robot/state: schema pbd.robot_state/2, the contract says pbd.robot_state/1",
        "robot: queryable engine/scene: Queryable(request=None, reply='pbd.demo_ref/1'), "
        "the contract says QuerySchemas(request=None, reply='pbd.scene_update/1')",
        "robot: subscribes to robot/command, nobody publishes it",
        "robot: queries robot/calibrate, nobody answers it",
        "robot: no pbd command 'fly'",
        "robot: module 'services.robot_that_does_not_exist' has no __main__ with a main()",
        "setup ['teleport', 'x']: not a pbd command",
    ]


def test_an_unknown_key_is_refused_with_its_place(tmp_path: Path) -> None:
    path = tmp_path / "services.yaml"
    path.write_text("hub: {name: hub, module: services.hub, ports: [1]}\nservices: []\n")
    with pytest.raises(ManifestError, match=r"hub\.ports: unknown key"):
        load_manifest(path)
