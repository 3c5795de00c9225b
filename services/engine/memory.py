"""What a restarted engine resumes: its loaded demonstration and its latest applied scene.

A small JSON file (``pbd.engine_state/1``), by default next to the run's recordings
(``<recordings>/<run-id>/engine-state.json``)::

    {"format": "pbd.engine_state/1",
     "demo": {"name": "pick_place", "version": 3},
     "scene": "<base64 of the SceneUpdate's msgpack>"}

It is rewritten on every load and every applied scene, atomically (a temporary file in the
same folder, then a rename), so a SIGKILL at any moment leaves the previous or the new file,
never half of one. No fsync: the file must survive the process, not the machine, and a scene
stream at camera rate would otherwise wait on the disk. The scene is kept in the wire format
(the codec validates it again on reading), so the file needs no format of its own.
"""

from __future__ import annotations

import base64
import binascii
import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path

from shared.contract.codec import DecodeError, decode, encode
from shared.contract.demostore_api import DemoRef
from shared.contract.messages import SceneUpdate
from shared.service.throttle import Throttle

log = logging.getLogger("services.engine.memory")

FORMAT = "pbd.engine_state/1"
#: The file's name in the run folder.
FILE_NAME = "engine-state.json"


@dataclass(frozen=True)
class Remembered:
    """The demonstration to load again and the scene to apply again (None: none applied)."""

    demo: DemoRef
    scene: SceneUpdate | None


class EngineMemory:
    """The engine's state file at ``path``; None: remember nothing (every method a no-op)."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._demo: DemoRef | None = None
        self._throttle = Throttle(log)  # a full disk fails every write: say so once a while

    def recall(self) -> Remembered | None:
        """What the file holds, or None (no file, or one that cannot be read: logged)."""
        if self.path is None or not self.path.is_file():
            return None
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            if not isinstance(data, dict) or data.get("format") != FORMAT:
                raise ValueError(f"not a {FORMAT} file")
            demo = data["demo"]
            ref = DemoRef(demo["name"], demo.get("version"))
            raw = data.get("scene")
            scene = None if raw is None else decode(base64.b64decode(raw), SceneUpdate)
        except (OSError, ValueError, KeyError, TypeError, DecodeError, binascii.Error) as exc:
            log.warning("%s: cannot resume from it (%s); starting idle", self.path, exc)
            return None
        self._demo = ref
        return Remembered(ref, scene)

    def loaded(self, demo: DemoRef) -> None:
        """``demo`` was loaded: remember it, with no scene yet."""
        self._demo = demo
        self._write(None)

    def applied(self, scene: SceneUpdate) -> None:
        """``scene`` was applied to the loaded demonstration: remember it."""
        if self._demo is not None:
            self._write(scene)

    def _write(self, scene: SceneUpdate | None) -> None:
        if self.path is None or self._demo is None:
            return
        data = {
            "format": FORMAT,
            "demo": {"name": self._demo.name, "version": self._demo.version},
            "scene": None if scene is None else base64.b64encode(encode(scene)).decode("ascii"),
        }
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps(data), encoding="utf-8")
            os.replace(tmp, self.path)  # atomic: readers see the old file or the new one
        except OSError as exc:  # a full disk must not stop the engine: it only forgets
            self._throttle.warn("write", f"{self.path}: cannot remember the engine's state: {exc}")
