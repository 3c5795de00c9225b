"""Reference records ``{"id", "pose", "radius"}``, shared by demonstrations, scenes and CSV."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from shared.engine.model import Array, Reference

from .errors import engine_errors
from .values import Node

REFERENCE_KEYS = ("id", "pose", "radius")


def parse_reference(node: Node) -> Reference:
    """One reference: ``id`` a non-empty string, ``pose`` [m, xyzw], ``radius`` ≥ 0 [m]."""
    node.only_keys(REFERENCE_KEYS)
    ref_id = node.field("id").string()
    pose = node.field("pose").pose()
    radius_node = node.field("radius")
    radius = radius_node.number()
    if radius < 0.0:
        raise radius_node.fail(f"must be >= 0 m, got {radius!r}")
    with engine_errors(node.source, node.path):
        return Reference(ref_id, np.array(pose, dtype=np.float64), radius)


def parse_references(node: Node) -> list[Reference]:
    """An array of references with unique ids."""
    refs: list[Reference] = []
    seen: dict[str, int] = {}
    for index, item in enumerate(node.items()):
        ref = parse_reference(item)
        if ref.id in seen:
            raise item.field("id").fail(
                f"{json.dumps(ref.id)} is already used by {node.path}[{seen[ref.id]}]"
            )
        seen[ref.id] = index
        refs.append(ref)
    return refs


def pose_to_json(pose: Array) -> list[float]:
    """A pose as a list of Python floats (numpy scalars are not JSON)."""
    values: list[float] = np.asarray(pose, dtype=np.float64).tolist()
    return values


def reference_to_json(ref: Reference) -> dict[str, Any]:
    """One reference as its JSON record."""
    return {"id": ref.id, "pose": pose_to_json(ref.pose), "radius": float(ref.radius)}
