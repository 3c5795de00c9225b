"""Small valid documents for the format and CLI tests, to be broken one field at a time."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def reference(ref_id: str, x: float, radius: float = 0.05) -> dict[str, Any]:
    """A reference record at (x, 0, 0.05) m, upright."""
    return {"id": ref_id, "pose": [x, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0], "radius": radius}


def demo_doc(n: int = 5) -> dict[str, Any]:
    """A demonstration document of ``n`` samples moving along x, tool pointing down."""
    samples = [
        {"t": 0.02 * i, "pose": [0.4 + 0.01 * i, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], "gripper": 0.0}
        for i in range(n)
    ]
    return {
        "format": "pbd.demonstration/1",
        "name": "test",
        "references": [reference("cup", 0.45), reference("tray", 0.6, 0.06)],
        "samples": samples,
    }


def scene_doc() -> dict[str, Any]:
    """A scene document moving the cup by 5 cm."""
    return {
        "format": "pbd.scene/1",
        "references": [reference("cup", 0.5), reference("tray", 0.6, 0.06)],
        "robot_start": [0.41, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0],
        "obstacles": [reference("vase", 0.3, 0.04)],
    }


def write_json(path: Path, doc: Any) -> Path:
    """Write ``doc`` to ``path`` as JSON (Python's literals for NaN allowed, to be refused)."""
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path
