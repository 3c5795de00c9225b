"""The Franka Hand: its opening read in the background, commands given without blocking.

Reading ``Gripper.width`` is a round trip to the hand (~5 ms): a thread of its own reads it at
:data:`READ_PERIOD_S`, so that the arm's monitor is never held up. A command closes with
``grasp`` (an object between the fingers of any size counts as grasped: ``epsilon_outer`` is the
hand's full opening, so a cup stops the fingers without an error) and opens with ``move``; both
run on a worker thread of their own, never on the arm's monitor. Every command is logged with
its sample (the demonstration's gripper event it carries out).
"""

from __future__ import annotations

import logging
import threading

import franky

from .scheduling import scheduling_kept

log = logging.getLogger("shared.robot.franka")

#: How often the opening is read [s].
READ_PERIOD_S = 0.05
#: Finger speed [m/s] (the Franka Hand's limit is 0.05-0.1 m/s; franky-sim's 0.05).
SPEED_M_S = 0.05
#: Grasp force [N].
FORCE_N = 20.0


class Hand:
    """A connected hand; :meth:`connect` returns None for an arm without one."""

    def __init__(self, gripper: franky.Gripper) -> None:
        self._gripper = gripper
        self._width: float | None = float(gripper.width)
        self._max = float(gripper.max_width)
        self._stop = threading.Event()
        self._wake = threading.Condition()
        self._pending: tuple[int, float] | None = None
        self.commands: list[tuple[int, float]] = []  # (sample, opening) in the order given
        self._reader = threading.Thread(target=self._read, name="franka-hand", daemon=True)
        self._worker = threading.Thread(target=self._work, name="franka-hand-cmd", daemon=True)
        self._reader.start()
        self._worker.start()

    @classmethod
    def connect(cls, address: str) -> Hand | None:
        """The hand at ``address``, or None (logged) when there is none."""
        try:
            with scheduling_kept("connecting to the hand"):
                gripper = franky.Gripper(address)
            return cls(gripper)
        except franky.Exception as exc:
            log.warning("franka: no hand at %s (%s): gripper commands are skipped", address, exc)
            return None

    @property
    def width(self) -> float | None:
        """The last opening read [m]."""
        return self._width

    def command(self, width: float, sample: int) -> None:
        """Open or close to ``width`` [m] (clipped to the hand's range), without waiting.

        The hand runs one command at a time (a second one sent while the first moves would
        wait for it): the worker gives the newest pending command once the hand is free.
        """
        target = min(max(width, 0.0), self._max)
        self.commands.append((sample, target))
        log.info("franka: hand to %.3f m at sample %d", target, sample)
        with self._wake:
            self._pending = (sample, target)
            self._wake.notify()

    def close(self) -> None:
        """End the threads (a command still moving the hand finishes on the hand)."""
        self._stop.set()
        with self._wake:
            self._wake.notify()
        self._reader.join(1.0)
        self._worker.join(1.0)

    def _work(self) -> None:
        while not self._stop.is_set():
            with self._wake:
                while self._pending is None and not self._stop.is_set():
                    self._wake.wait()
                job, self._pending = self._pending, None
            if job is not None:
                self._run(*job)

    def _run(self, sample: int, target: float) -> None:
        current = self._width if self._width is not None else self._max
        try:
            if target < current:
                self._gripper.grasp(target, SPEED_M_S, FORCE_N, 0.005, self._max)
            else:
                self._gripper.move(target, SPEED_M_S)
        except Exception as exc:  # franky.Exception or its RuntimeError
            log.warning("franka: hand command %.3f m at sample %d failed: %s", target, sample, exc)

    def _read(self) -> None:
        while not self._stop.wait(READ_PERIOD_S):
            try:
                self._width = float(self._gripper.width)
            except Exception:  # franky.Exception, or RuntimeError("Net Exception"): link lost
                self._width = None
