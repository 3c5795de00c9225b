"""What a restarted engine resumes: its loaded demonstration and its latest applied scene.

A small JSON file (``pbd.engine_state/1``), by default next to the run's recordings
(``<recordings>/<run-id>/engine-state.json``)::

    {"format": "pbd.engine_state/1",
     "demo": {"name": "pick_place", "version": 3},
     "scene": "<base64 of the SceneUpdate's msgpack>",
     "refused": "<base64 of the newest SceneUpdate refused since>"}

``refused`` (optional: absent or null when none, and in files from before it) keeps the
references that scene named stale across a restart. A resumed scene's references are stale
anyway until a fresh scene comes (:meth:`~.core.EngineCore.resume_scene`); those the scene lists
as lost stay lost (they are part of the scene).

It is rewritten on every load and for the newest applied scene at most every
:data:`WRITE_PERIOD_S` (a write costs ~1–2 ms, and a flood of scenes must not spend the worker on
the disk; the worker calls :meth:`EngineMemory.flush` every turn, so the newest scene is written
at most that late). Each write is atomic (a temporary file in the same folder, then a rename),
so a SIGKILL at any moment leaves the previous or the new file, never half of one. No fsync: the
file must survive the process, not the machine. The scene is kept in the wire format
(the codec validates it again on reading), so the file needs no format of its own.
"""

from __future__ import annotations

import base64
import binascii
import json
import logging
import os
import threading
import time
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
#: Shortest time between two writes of an applied scene [s] (a load is written at once).
WRITE_PERIOD_S = 0.1


@dataclass(frozen=True)
class Remembered:
    """The demonstration to load again and the scene to apply again (None: none applied)."""

    demo: DemoRef
    scene: SceneUpdate | None
    refused: SceneUpdate | None = None  # the newest scene refused since ``scene``


class EngineMemory:
    """The engine's state file at ``path``; None: remember nothing (every method a no-op)."""

    def __init__(self, path: Path | None, period_s: float = WRITE_PERIOD_S) -> None:
        self.path = path
        self.period_s = period_s
        self._demo: DemoRef | None = None
        self._scene: SceneUpdate | None = None  # the newest applied scene
        self._refused: SceneUpdate | None = None  # the newest scene refused since ``_scene``
        self._pending = False  # applied but not written yet
        self._written_at = -float("inf")  # [s, monotonic]
        self._lock = threading.Lock()  # the worker and the control worker both write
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
            raw = data.get("refused")
            refused = None if raw is None else decode(base64.b64decode(raw), SceneUpdate)
        except (OSError, ValueError, KeyError, TypeError, DecodeError, binascii.Error) as exc:
            log.warning("%s: cannot resume from it (%s); starting idle", self.path, exc)
            return None
        return Remembered(ref, scene, refused)

    def loaded(self, demo: DemoRef) -> None:
        """``demo`` was loaded: remember it at once, with no scene yet."""
        with self._lock:
            self._demo, self._scene, self._refused = demo, None, None
            self._write()
            # The first scene after a load is written at once (a resumption's, say): the
            # worker may then spend seconds in its first steps before it flushes again.
            self._written_at = -float("inf")

    def applied(self, scene: SceneUpdate, write: bool = True) -> None:
        """``scene`` was applied to the loaded demonstration: remember it (now, or by a
        :meth:`flush` within :data:`WRITE_PERIOD_S`; ``write=False``: only by a flush)."""
        with self._lock:
            if self._demo is not None:
                self._scene, self._refused, self._pending = scene, None, True
        if write:
            self.flush()

    def refused(self, scene: SceneUpdate | None, write: bool = True) -> None:
        """``scene`` (the newest refused since the applied one; None: none) makes the references
        it names stale: remember it like an applied scene (now, or by a :meth:`flush`)."""
        with self._lock:
            if self._demo is not None and self._scene is not None and scene is not self._refused:
                self._refused, self._pending = scene, True
        if write:
            self.flush()

    def flush(self, force: bool = False) -> None:
        """Write the newest applied scene if one waits and the period passed (or ``force``)."""
        with self._lock:
            if self._pending and (force or time.monotonic() - self._written_at >= self.period_s):
                self._write()

    def _write(self) -> None:
        """Write the file (call with the lock held)."""
        self._pending = False
        self._written_at = time.monotonic()
        if self.path is None or self._demo is None:
            return
        scene, refused = self._scene, self._refused
        data = {
            "format": FORMAT,
            "demo": {"name": self._demo.name, "version": self._demo.version},
            "scene": None if scene is None else base64.b64encode(encode(scene)).decode("ascii"),
            "refused": None if refused is None else base64.b64encode(encode(refused)).decode(),
        }
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            if not self.path.parent.is_dir():
                self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps(data), encoding="utf-8")
            os.replace(tmp, self.path)  # atomic: readers see the old file or the new one
        except OSError as exc:  # a full disk must not stop the engine: it only forgets
            self._throttle.warn("write", f"{self.path}: cannot remember the engine's state: {exc}")
