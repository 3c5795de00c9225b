"""The reference map: which ArUco marker belongs to which reference, and how it sits on it.

A YAML (or JSON) file::

    dictionary: DICT_4X4_50        # optional, the ArUco dictionary (default DICT_4X4_50)
    markers:
      - marker: 7                  # ArUco id
        reference: cup             # reference id, as in demonstrations and scenes
        size: 0.05                 # edge of the black square [m]
        radius: 0.045              # bounding-sphere radius of the object [m]
        offset: [0, 0, -0.045, 0, 0, 0, 1]   # optional: object frame in the marker frame
        normal: [0, 0, 1]          # optional: the marker's z axis in the base frame, or "camera"

The marker frame is OpenCV's: origin at the square's centre, x right, y up (as printed), z out of
the printed face. ``offset`` (default identity) is ``pose_marker_object``. ``normal`` is the prior
used when a single marker's pose is ambiguous (see :mod:`shared.perception.solve`): by default the
marker lies on the table, z up; ``camera`` means "facing the camera" (a marker on a side face).
Several markers may name the same reference (faces of a box); they must agree on its radius.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .detect import DEFAULT_DICTIONARY, aruco_dictionary
from .errors import PerceptionError
from .extrinsics import IDENTITY, pose_value
from .frames import Array
from .yamlfile import read_yaml

MARKER_KEYS = ("marker", "reference", "size", "radius", "offset", "normal")
UP = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class MarkerSpec:
    """One marker of the map.

    Attributes:
        marker_id: the ArUco id.
        reference_id: the reference it locates.
        size: edge length of the black square [m].
        radius: bounding-sphere radius of the reference [m].
        offset: ``pose_marker_object``, the object frame in the marker frame [m, xyzw].
        normal: the expected marker z axis in the base frame (unit vector), or None for "toward
            the camera"; the prior for ambiguous poses.
    """

    marker_id: int
    reference_id: str
    size: float
    radius: float
    offset: Array = field(default_factory=lambda: IDENTITY.copy())
    normal: tuple[float, float, float] | None = UP


@dataclass(frozen=True)
class ReferenceMap:
    """All markers of a setup, by ArUco id, and the dictionary they come from."""

    markers: dict[int, MarkerSpec]
    dictionary: str = DEFAULT_DICTIONARY

    def spec(self, marker_id: int) -> MarkerSpec | None:
        """The marker's entry, or None for a marker that is not in the map (it is ignored)."""
        return self.markers.get(marker_id)

    @property
    def reference_ids(self) -> list[str]:
        """The references of the map, each once, in file order."""
        return list(dict.fromkeys(s.reference_id for s in self.markers.values()))


def _number(entry: dict[str, Any], key: str, source: str, where: str) -> float:
    value = entry.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise PerceptionError(source, f"{where}.{key}", f"must be a number, got {value!r}")
    return float(value)


def _normal(value: Any, source: str, where: str) -> tuple[float, float, float] | None:
    if value == "camera":
        return None
    vec = np.asarray(value if isinstance(value, list) else [], dtype=np.float64)
    if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.linalg.norm(vec) < 1e-9:
        raise PerceptionError(source, f"{where}.normal", 'must be 3 numbers or "camera"')
    unit = vec / np.linalg.norm(vec)
    return (float(unit[0]), float(unit[1]), float(unit[2]))


def parse_marker(entry: Any, source: str, where: str) -> MarkerSpec:
    """One entry of ``markers``; ``where`` is its path (``markers[3]``) for messages."""
    if not isinstance(entry, dict):
        raise PerceptionError(source, where, "must be a mapping with marker, reference, size, …")
    unknown = sorted(set(map(str, entry)) - set(MARKER_KEYS))
    if unknown:
        raise PerceptionError(
            source, f"{where}.{unknown[0]}", f"unknown key (known: {MARKER_KEYS})"
        )
    marker_id = entry.get("marker")
    if isinstance(marker_id, bool) or not isinstance(marker_id, int) or marker_id < 0:
        raise PerceptionError(source, f"{where}.marker", f"must be an id ≥ 0, got {marker_id!r}")
    reference = entry.get("reference")
    if not isinstance(reference, str) or not reference:
        raise PerceptionError(source, f"{where}.reference", "must be a non-empty string")
    size = _number(entry, "size", source, where)
    if size <= 0.0:
        raise PerceptionError(source, f"{where}.size", f"must be > 0 m, got {size!r}")
    radius = _number(entry, "radius", source, where)
    if radius < 0.0:
        raise PerceptionError(source, f"{where}.radius", f"must be ≥ 0 m, got {radius!r}")
    offset = IDENTITY.copy()
    if entry.get("offset") is not None:
        offset = pose_value(entry["offset"], source, f"{where}.offset")
    normal = _normal(entry["normal"], source, where) if "normal" in entry else UP
    return MarkerSpec(marker_id, reference, size, radius, offset, normal)


def parse_reference_map(doc: Any, source: str) -> ReferenceMap:
    """Build a :class:`ReferenceMap` from a parsed document."""
    if not isinstance(doc, dict) or not isinstance(doc.get("markers"), list):
        raise PerceptionError(source, "markers", "missing: the file needs a list 'markers'")
    dictionary = doc.get("dictionary", DEFAULT_DICTIONARY)
    if not isinstance(dictionary, str):
        raise PerceptionError(source, "dictionary", "must be a name like DICT_4X4_50")
    try:
        capacity = int(aruco_dictionary(dictionary).bytesList.shape[0])
    except ValueError as exc:
        raise PerceptionError(source, "dictionary", str(exc)) from exc
    markers: dict[int, MarkerSpec] = {}
    radii: dict[str, float] = {}
    for index, entry in enumerate(doc["markers"]):
        where = f"markers[{index}]"
        spec = parse_marker(entry, source, where)
        if spec.marker_id >= capacity:
            raise PerceptionError(
                source, f"{where}.marker", f"{dictionary} has ids 0 to {capacity - 1} only"
            )
        if spec.marker_id in markers:
            raise PerceptionError(source, f"{where}.marker", f"id {spec.marker_id} is listed twice")
        if radii.setdefault(spec.reference_id, spec.radius) != spec.radius:
            raise PerceptionError(
                source, f"{where}.radius", f"{spec.reference_id!r} has another radius elsewhere"
            )
        markers[spec.marker_id] = spec
    return ReferenceMap(markers, dictionary)


def read_reference_map(path: str | Path) -> ReferenceMap:
    """Read a reference map file (YAML or JSON)."""
    source = str(path)
    doc = read_yaml(path)
    return parse_reference_map(doc, source)
