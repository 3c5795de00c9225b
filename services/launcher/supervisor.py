"""Restarting a service that died: the backoff policy and the state of one supervised process.

A child that exits while the launcher is not stopping is restarted after a delay that doubles
with every failure in a row (``first_delay_s``, 2×, 4×, … up to ``max_delay_s``), so a service
that crashes at once on every start (a crash loop) costs at most one start per ``max_delay_s``
and goes on being retried: a camera or a robot that comes back is picked up without a user.
A child that ran for ``stable_after_s`` before it died starts the count afresh: one crash an
hour is not a loop.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass

from .manifest import Process
from .procs import Child


@dataclass(frozen=True)
class RestartPolicy:
    """How long to wait before restarting a dead service.

    Attributes:
        first_delay_s: delay before the first restart [s]; short, so that a killed service is
            back (its liveliness token) within ~3 s on a loaded 2-core machine.
        factor: growth of the delay per failure in a row.
        max_delay_s: the cap of the delay [s]: a crash loop restarts at most this often.
        stable_after_s: a child that ran this long before it died resets the count [s].
        loop_after: failures in a row from which the log calls it a crash loop.
    """

    first_delay_s: float = 0.1
    factor: float = 2.0
    max_delay_s: float = 30.0
    stable_after_s: float = 30.0
    loop_after: int = 3

    def delay(self, attempt: int) -> float:
        """The delay before restart ``attempt`` (1 for the first failure in a row) [s]."""
        exponent = min(max(attempt - 1, 0), 64)  # 2**64 × 0.2 s is far past any cap
        return float(min(self.max_delay_s, self.first_delay_s * self.factor**exponent))


def describe_exit(returncode: int) -> str:
    """``exit status 1`` or ``killed by SIGKILL`` (Popen gives −signal for a signal)."""
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit status {returncode}"


@dataclass
class Slot:
    """One process of the manifest and its current child (None while it waits to restart).

    Attributes:
        proc: the manifest's entry.
        child: the running child, or None between its death and its restart.
        started_at: monotonic time the current child was started [s].
        failures: deaths in a row (reset once a child ran ``stable_after_s``).
        restart_at: monotonic time of the next start while ``child`` is None [s].
        awaiting_token: a restarted child whose liveliness token has not been seen yet.
        spare: a warm spare of the service (imported, waiting), or None.
        spare_failed: a spare exited by itself once: no more spares for this service.
    """

    proc: Process
    child: Child | None = None
    started_at: float = 0.0
    failures: int = 0
    restart_at: float | None = None
    awaiting_token: bool = False
    spare: Child | None = None
    spare_failed: bool = False

    @property
    def name(self) -> str:
        """The process's name (its liveliness token's last chunk)."""
        return self.proc.name

    def died(self, now: float, policy: RestartPolicy) -> tuple[int, float, float]:
        """Record the death of ``child``; returns (its exit code, how long it ran [s], the
        delay before the restart [s]). The caller has checked that it is no longer alive."""
        assert self.child is not None
        code = self.child.stop(0.0)  # reaps it and joins its output pump
        ran = now - self.started_at
        if ran >= policy.stable_after_s:
            self.failures = 0
        self.failures += 1
        delay = policy.delay(self.failures)
        self.child = None
        self.restart_at = now + delay
        return code, ran, delay
