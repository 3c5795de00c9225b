"""The run skeleton of every service: open the client, start the edge, declare liveliness, wait.

A service is its pure core plus a thin *edge* (an object with ``start`` and ``shutdown``) that
declares its publishers, subscribers and queryables on a session. :func:`run_client` does the
rest the same way for all of them:

1. open the client session of the hub, giving up when SIGINT/SIGTERM comes first;
2. build the edge on the session and start it;
3. declare the liveliness tokens last, so that whoever sees one can query the service at once;
4. wait for the stop event (the main thread must not block in Zenoh: Ctrl-C would be ignored);
5. shut the edge down while the session is still open (queued requests still get answers),
   then close the session (a session left open hangs the interpreter at exit).

:func:`serve` wraps a service's ``run(config, stop)`` with the signal handlers and the exit
statuses: 0 after a stop, 2 for a refused configuration, 1 for a Zenoh failure (a taken port, no
hub within ``--connect-timeout``), each as one log line without a traceback.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar

import zenoh

from shared.contract.session import init_rust_logging, open_client
from shared.contract.topics import Topics
from shared.security.identity import SecurityError

from .lifecycle import ClientConfig, stop_on_signals

C = TypeVar("C")


class Edge(Protocol):
    """A service's adapter to the session: declares everything in ``start``, stops its threads
    in ``shutdown`` (the session is closed afterwards by the runtime)."""

    def start(self) -> None:
        """Declare publishers, subscribers and queryables; start the threads."""

    def shutdown(self) -> None:
        """Stop the threads (the session is still open)."""


def run_client(
    name: str,
    config: ClientConfig,
    build: Callable[[zenoh.Session], Edge],
    stop: threading.Event,
    log: logging.Logger,
    tokens: Sequence[str] = (),
    ready: Callable[[], str] | None = None,
) -> None:
    """Serve the edge ``build(session)`` until ``stop`` is set (module docstring).

    ``tokens`` are the liveliness names declared once the edge runs (default: ``name``);
    ``ready()`` adds to the ``<name> ready`` log line.
    """
    log.info("%s waiting for the hub", name)
    session = open_client(config.connect, config.connect_timeout_s, stop, config.identity)
    if session is None:
        return
    topics = Topics(config.prefix)
    with session:
        edge = build(session)
        try:
            edge.start()
            with contextlib.ExitStack() as alive:
                liveliness = session.liveliness()
                for token in tokens or (name,):
                    alive.enter_context(liveliness.declare_token(topics.alive(token)))
                log.info("%s ready%s", name, "" if ready is None else ready())
                stop.wait()
        finally:
            edge.shutdown()
    log.info("%s stopped", name)


def serve(
    name: str,
    config: C,
    run: Callable[[C, threading.Event], None],
    logger: logging.Logger,
    refused: tuple[type[Exception], ...] = (),
) -> int:
    """Run a service's ``run(config, stop)`` until SIGINT or SIGTERM; the exit status.

    Configuration errors (``refused``) exit 2 and Zenoh failures exit 1, each as one log line.
    """
    init_rust_logging()
    stop = stop_on_signals(logger)
    logger.info("starting %s: %s", name, config)
    # An identity the service cannot use is a configuration error too.
    refusals: tuple[type[Exception], ...] = (*refused, SecurityError)
    try:
        run(config, stop)
    except refusals as exc:
        logger.error("%s failed: %s", name, exc)
        return 2
    except zenoh.ZError as exc:
        logger.error("%s failed: %s", name, str(exc).split(" at /")[0])
        return 1
    return 0
