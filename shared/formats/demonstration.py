"""The demonstration document, ``pbd.demonstration/1`` (see docs/formats.md)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from shared.engine.model import Demonstration

from .errors import engine_errors
from .json_io import dumps_document, load_json, parse_json, write_text
from .references import parse_references, pose_to_json, reference_to_json
from .values import Node, check_format

DEMONSTRATION_FORMAT = "pbd.demonstration/1"

#: ``stats`` is what an adapted result adds; reading a result as a demonstration ignores it.
DEMONSTRATION_KEYS = ("format", "name", "samples", "references", "stats")

#: Sample fields with a meaning; every other field of a sample is an extra, carried unchanged.
SAMPLE_KEYS = ("t", "pose", "gripper")


def parse_demonstration(doc: Any, source: str) -> Demonstration:
    """Build a :class:`Demonstration` from a parsed ``pbd.demonstration/1`` document.

    ``source`` names the document in error messages (a :class:`FormatError` on any bad input).
    """
    root = Node(doc, source)
    check_format(root, DEMONSTRATION_FORMAT)
    root.only_keys(DEMONSTRATION_KEYS)
    name = root.field("name").string()
    references = parse_references(root.field("references"))
    samples_node = root.field("samples")
    samples = samples_node.items()
    if len(samples) < 2:
        raise samples_node.fail(f"needs at least 2 samples, has {len(samples)}")

    times: list[float] = []
    poses: list[list[float]] = []
    gripper: list[float] = []
    extras: list[dict[str, Any]] = []
    for sample in samples:
        members = sample.mapping()
        t_node = sample.field("t")
        t = t_node.number()
        if times and t < times[-1]:
            raise t_node.fail(
                f"{t!r} s is before the previous sample's {times[-1]!r} s (t must not decrease)"
            )
        times.append(t)
        poses.append(sample.field("pose").pose())
        g_node = sample.optional("gripper")
        gripper.append(math.nan if g_node is None else g_node.number())
        extras.append({k: v for k, v in members.items() if k not in SAMPLE_KEYS})

    has_gripper = not all(math.isnan(g) for g in gripper)
    with engine_errors(source):
        return Demonstration(
            name=name,
            times=np.array(times, dtype=np.float64),
            poses=np.array(poses, dtype=np.float64),
            references=tuple(references),
            gripper=np.array(gripper, dtype=np.float64) if has_gripper else None,
            extras=tuple(extras),
        )


def loads_demonstration(text: str, source: str = "<string>") -> Demonstration:
    """Parse a demonstration from JSON ``text``."""
    return parse_demonstration(parse_json(text, source), source)


def read_demonstration(path: str | Path) -> Demonstration:
    """Read the ``pbd.demonstration/1`` file at ``path`` (an adapted result reads as well)."""
    return parse_demonstration(load_json(path), str(path))


def demonstration_to_json(demo: Demonstration) -> dict[str, Any]:
    """The document of ``demo``: samples without a gripper value (NaN) leave ``gripper`` out."""
    poses = demo.poses
    samples: list[dict[str, Any]] = []
    for i in range(demo.n):
        sample: dict[str, Any] = {"t": float(demo.times[i]), "pose": pose_to_json(poses[i])}
        if demo.gripper is not None and not math.isnan(demo.gripper[i]):
            sample["gripper"] = float(demo.gripper[i])
        extra = demo.extras[i]
        clash = [k for k in extra if k in SAMPLE_KEYS]
        if clash:
            # The engine carries extras unchanged; a clash is a bug upstream, not bad input.
            raise ValueError(f"sample {i}: extra field {clash[0]!r} clashes with a sample field")
        sample.update(extra)
        samples.append(sample)
    return {
        "format": DEMONSTRATION_FORMAT,
        "name": demo.name,
        "references": [reference_to_json(r) for r in demo.references],
        "samples": samples,
    }


def dumps_demonstration(demo: Demonstration) -> str:
    """``demo`` as JSON text."""
    return dumps_document(demonstration_to_json(demo))


def write_demonstration(demo: Demonstration, path: str | Path) -> None:
    """Write ``demo`` to ``path`` as a ``pbd.demonstration/1`` document."""
    write_text(path, dumps_demonstration(demo))
