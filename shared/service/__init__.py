"""The service runtime: what every service does the same way, written once.

- :mod:`.runtime`: :func:`serve` (signals, exit statuses) and :func:`run_client` (open the
  client, start the edge, liveliness, wait, shut down);
- :mod:`.replies`: the error reply, replies that never raise, queryables that always answer;
- :mod:`.callbacks`: subscriber callbacks that survive a bad sample;
- :mod:`.throttle`: warnings from fast loops at most once per period;
- :mod:`.lifecycle`: the stop event, the log format, the client options.

Recording follows one rule too (recording never stops a service):
:class:`shared.recording.guard.GuardedRecording`.

A new service: a config dataclass (``connect``, ``connect_timeout_s``, ``prefix``), a core
without Zenoh, an edge class with ``start``/``shutdown``, and a ``__main__.py`` whose
``run(config, stop)`` calls :func:`run_client` and whose ``main`` calls :func:`serve`
(services/demostore is the smallest to copy).
"""

from __future__ import annotations

from .callbacks import contained
from .lifecycle import add_client_arguments, configure_logging, stop_on_signals
from .replies import (
    MAX_ERROR_CHARS,
    Refused,
    answer,
    declare_queryable,
    error_payload,
    one_line,
    payload_of,
    reply,
)
from .runtime import Edge, run_client, serve
from .throttle import Throttle

__all__ = [
    "MAX_ERROR_CHARS",
    "Edge",
    "Refused",
    "Throttle",
    "add_client_arguments",
    "answer",
    "configure_logging",
    "contained",
    "declare_queryable",
    "error_payload",
    "one_line",
    "payload_of",
    "reply",
    "run_client",
    "serve",
    "stop_on_signals",
]
