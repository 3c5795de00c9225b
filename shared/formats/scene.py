"""The scene document, ``pbd.scene/1``: where the references are now (see docs/formats.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from shared.engine.model import Scene

from .errors import engine_errors
from .json_io import dumps_document, load_json, parse_json, write_text
from .references import parse_references, pose_to_json, reference_to_json
from .values import Node, check_format

SCENE_FORMAT = "pbd.scene/1"
SCENE_KEYS = ("format", "references", "robot_start", "obstacles")


def parse_scene(doc: Any, source: str) -> Scene:
    """Build a :class:`Scene` from a parsed ``pbd.scene/1`` document.

    ``references`` is required (it may be empty: every reference keeps its demonstrated pose);
    ``robot_start`` and ``obstacles`` are optional. Whether the references belong to the
    demonstration is checked where both are known (:func:`shared.cli.adapt`, the engine).
    """
    root = Node(doc, source)
    check_format(root, SCENE_FORMAT)
    root.only_keys(SCENE_KEYS)
    references = parse_references(root.field("references"))
    start_node = root.optional("robot_start")
    robot_start = None
    if start_node is not None:
        robot_start = np.array(start_node.pose(), dtype=np.float64)
    obstacles_node = root.optional("obstacles")
    obstacles = [] if obstacles_node is None else parse_references(obstacles_node)
    ref_ids = {r.id for r in references}
    for index, obstacle in enumerate(obstacles):
        # One id, one object: the engine could not tell which of the two a link means.
        if obstacle.id in ref_ids:
            raise Node(None, source, f"obstacles[{index}].id").fail(
                f"{json.dumps(obstacle.id)} is also the id of a reference"
            )
    with engine_errors(source):
        return Scene.of(references, robot_start, obstacles)


def loads_scene(text: str, source: str = "<string>") -> Scene:
    """Parse a scene from JSON ``text``."""
    return parse_scene(parse_json(text, source), source)


def read_scene(path: str | Path) -> Scene:
    """Read the ``pbd.scene/1`` file at ``path``."""
    return parse_scene(load_json(path), str(path))


def scene_to_json(scene: Scene) -> dict[str, Any]:
    """The document of ``scene``; absent optional parts are left out."""
    doc: dict[str, Any] = {
        "format": SCENE_FORMAT,
        "references": [reference_to_json(r) for r in scene.references.values()],
    }
    if scene.robot_start is not None:
        doc["robot_start"] = pose_to_json(scene.robot_start)
    if scene.obstacles:
        doc["obstacles"] = [reference_to_json(r) for r in scene.obstacles]
    return doc


def dumps_scene(scene: Scene) -> str:
    """``scene`` as JSON text."""
    return dumps_document(scene_to_json(scene))


def write_scene(scene: Scene, path: str | Path) -> None:
    """Write ``scene`` to ``path`` as a ``pbd.scene/1`` document."""
    write_text(path, dumps_scene(scene))
