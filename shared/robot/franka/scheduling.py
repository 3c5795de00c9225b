"""Real-time priority for libfranka's control loop, and for none of the driver's own threads.

libfranka runs the arm's 1 kHz control loop on a thread of its own; franky starts that thread
inside ``Robot.move`` when no motion runs, and the new thread inherits the scheduling of the
thread that called ``move``. Constructing ``franky.Robot`` raises the *constructing* thread to
``SCHED_FIFO`` priority 99 whenever the process may (as root, or with an ``rtprio`` limit), even
with ``RealtimeConfig.Ignore``. Left like that, two things go wrong:

- the constructing thread is the robot service's own (its IK solves, its Zenoh handlers), and
  every process it starts afterwards inherits FIFO 99: on a 2-core machine a busy FIFO-99
  thread starves everything else (measured: a test process that had connected once started
  franky-sim at FIFO 99, and the arm of the next test crawled);
- restored to normal scheduling, the control loop started from it is normal too, and under
  load it misses cycles: with two busy processes beside franky-sim, a 14 s plan lagged 2.6 rad
  on joint 7 and had not ended after 45 s; with the control loop at FIFO 99 it ran in 13.5 s
  within 0.16 rad.

So the driver keeps its threads at their own scheduling (:func:`scheduling_kept` around the
connection) and gives each ``move`` call the priority libfranka chose (:func:`scheduled`), so
the control loop franky starts inherits it and nothing else does. Where the process may not
raise a priority, libfranka raises nothing and both are no-ops.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

log = logging.getLogger("shared.robot.franka")


@dataclass(frozen=True)
class Scheduling:
    """A thread's scheduling: ``os.SCHED_*`` policy and its priority."""

    policy: int
    priority: int

    @classmethod
    def current(cls) -> Scheduling:
        """The calling thread's."""
        return cls(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)

    def apply(self) -> None:
        """Make it the calling thread's."""
        os.sched_setscheduler(0, self.policy, os.sched_param(self.priority))


@contextmanager
def scheduling_kept(what: str) -> Iterator[list[Scheduling]]:
    """Run the body, then give the calling thread back the scheduling it had; the list yielded
    holds, afterwards, the scheduling the body had raised it to (empty when none)."""
    before = Scheduling.current()
    raised: list[Scheduling] = []
    try:
        yield raised
    finally:
        now = Scheduling.current()
        if now != before:
            raised.append(now)
            before.apply()
            log.info(
                "franka: %s raised this thread to scheduling policy %d priority %d; kept for "
                "the control loop only",
                what,
                now.policy,
                now.priority,
            )


@contextmanager
def scheduled(scheduling: Scheduling | None) -> Iterator[None]:
    """Run the body (a ``move`` call) at ``scheduling``, then restore the caller's; nothing when
    ``scheduling`` is None or the process may no longer raise it."""
    if scheduling is None:
        yield
        return
    before = Scheduling.current()
    try:
        scheduling.apply()
        raised = True
    except PermissionError:
        raised = False
    try:
        yield
    finally:
        if raised:
            before.apply()
