"""The engine service's configuration, parsed once in ``__main__`` and passed down."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from shared.engine.params import EngineParams
from shared.service.lifecycle import ClientConfig

from .core import Mode
from .workspace import Workspace


@dataclass(frozen=True)
class EngineConfig(ClientConfig):
    """How the engine service runs.

    Attributes (besides the hub options of :class:`ClientConfig`):
        mode: ``simulate`` (RK4 steps, online) or ``solve`` (jump to the equilibrium).
        max_rate_hz: most trajectory publications per second [Hz]; ≤ 0: no limit.
        heartbeat_s: status period while nothing changes [s].
        chunk_s: simulation time slice between looks at the scene slot [s of CPU].
        query_timeout_s: how long a demostore query may take [s].
        params: the particle simulation's parameters.
        run_id: the run to record into (``recordings/<run-id>/engine.rrd``); None: no recording.
        recordings: root folder of the recordings.
        viewer: a live Rerun viewer to stream to as well (``host:port``); None: the file only.
        workspace: the box every pose of a scene must lie in (workspace.py); a scene outside
            it is refused.
        state: the file a restarted engine resumes from (its demonstration and latest scene,
            memory.py); None: a restart starts idle.
    """

    mode: Mode = "simulate"
    max_rate_hz: float = 30.0
    heartbeat_s: float = 1.0
    chunk_s: float = 0.02
    query_timeout_s: float = 5.0
    params: EngineParams = field(default_factory=EngineParams)
    run_id: str | None = None
    recordings: Path = Path("recordings")
    viewer: str | None = None
    workspace: Workspace = field(default_factory=Workspace)
    state: Path | None = None
