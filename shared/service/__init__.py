"""The service runtime: what every service does the same way, written once.

Import from the submodules: this package's ``__init__`` imports nothing, so that pure cores can
use :mod:`.text` and :mod:`.throttle` without loading Zenoh.

- :mod:`.runtime`: :func:`serve` (signals, exit statuses) and :func:`run_client` (open the
  client, start the edge, liveliness, wait, shut down);
- :mod:`.replies`: the error reply, replies that never raise, queryables that always answer;
- :mod:`.callbacks`: subscriber callbacks that survive a bad sample;
- :mod:`.throttle`: warnings from fast loops at most once per period;
- :mod:`.text`: error texts folded onto one bounded line;
- :mod:`.lifecycle`: the stop event, the log format, the client options.

Recording follows one rule too (recording never stops a service):
:class:`shared.recording.guard.GuardedRecording`.

A new service: a config dataclass (``connect``, ``connect_timeout_s``, ``prefix``), a core
without Zenoh, an edge class with ``start``/``shutdown``, and a ``__main__.py`` whose
``run(config, stop)`` calls :func:`run_client` and whose ``main`` calls :func:`serve`
(services/demostore is the smallest to copy).
"""
