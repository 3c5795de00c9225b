"""Per-reference smoothing and outlier rejection of pose measurements.

Smoothing is exponential with a time constant τ: a measurement ``dt`` seconds after the last one
gets the weight ``α = 1 − exp(−dt/τ)`` — the position is blended linearly, the orientation by
slerp — so the behaviour does not depend on the frame rate (τ = 0 disables smoothing).

A measurement farther than ``jump_m`` or ``jump_rad`` from the current estimate is not believed at
once: the estimate stays where it was (and is reported as not confirmed) until ``confirm_frames``
consecutive measurements agree with each other within the same thresholds; then the estimate
jumps to the newest one, without blending across the jump. One wrong frame (a flipped pose, a
misread marker) therefore never moves a reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from shared.engine import pose_one

from .frames import Array

Update = Literal["accepted", "unconfirmed"]


@dataclass(frozen=True)
class FilterConfig:
    """Smoothing and outlier rejection.

    Attributes:
        time_constant_s: τ of the exponential smoothing [s]; 0 = use each measurement as it is.
        jump_m: a position change beyond this needs confirmation [m].
        jump_rad: an orientation change beyond this needs confirmation [rad].
        confirm_frames: consecutive agreeing measurements that confirm a jump (1 = no rejection).
    """

    time_constant_s: float = 0.05
    jump_m: float = 0.03
    jump_rad: float = float(np.radians(25.0))
    # 2: a moved object is followed one frame after the frame it moved in (3 cost a frame more,
    # ~67 ms at 15 fps); one wrong frame still never moves a reference.
    confirm_frames: int = 2

    def __post_init__(self) -> None:
        if self.time_constant_s < 0.0 or self.jump_m <= 0.0 or self.jump_rad <= 0.0:
            raise ValueError("filter: time constant must be ≥ 0, jump thresholds > 0")
        if self.confirm_frames < 1:
            raise ValueError("filter: confirm_frames must be ≥ 1")


def _close(a: Array, b: Array, config: FilterConfig) -> bool:
    ax, ay, az = a[:3].tolist()
    bx, by, bz = b[:3].tolist()
    return (
        math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) <= config.jump_m
        and pose_one.quat_angle(a[3:], b[3:]) <= config.jump_rad
    )


def blend(old: Array, new: Array, alpha: float) -> Array:
    """``(1 − α)·old + α·new`` for positions, slerp for orientations (α ∈ [0, 1]).

    Slerp as ``q_old ⊗ exp(α·log(q_old⁻¹ ⊗ q_new))`` on the shortest arc, with ``w ≥ 0``
    (:func:`shared.engine.pose_one.slerp`: scipy's ``Slerp`` cost ~1 ms per call here, the
    engine's array kernels ~25 µs).
    """
    quat = pose_one.slerp(old[3:], new[3:], alpha)
    return np.concatenate(((1.0 - alpha) * old[:3] + alpha * new[:3], quat))


def canonical(quat: Array) -> Array:
    """``quat`` or ``-quat`` (the same rotation), whichever has ``w ≥ 0``: stable output."""
    result: Array = -quat if quat[3] < 0.0 else quat
    return result


class PoseFilter:
    """The estimate of one reference's pose [m, xyzw] from a stream of measurements."""

    def __init__(self, config: FilterConfig = FilterConfig()) -> None:
        self.config = config
        self.pose: Array | None = None
        self.stamp: float | None = None  # of the last accepted measurement [s]
        self._pending: list[Array] = []

    def update(self, measured: Array, stamp: float) -> Update:
        """Take one measurement taken at ``stamp`` [s]; say whether the estimate followed it."""
        if self.pose is None or self.stamp is None:
            return self._reset(measured, stamp)
        if not _close(measured, self.pose, self.config):
            if self._pending and not _close(measured, self._pending[-1], self.config):
                self._pending = []  # the candidates disagree: start the confirmation over
            self._pending.append(measured)
            if len(self._pending) >= self.config.confirm_frames:
                return self._reset(measured, stamp)
            return "unconfirmed"
        self._pending = []
        tau = self.config.time_constant_s
        dt = max(stamp - self.stamp, 0.0)
        alpha = 1.0 if tau == 0.0 else float(1.0 - np.exp(-dt / tau))
        self.pose = blend(self.pose, measured, alpha)
        self.stamp = stamp
        return "accepted"

    def _reset(self, measured: Array, stamp: float) -> Update:
        pose = measured.copy()
        pose[3:] = canonical(pose[3:])
        self.pose, self.stamp, self._pending = pose, stamp, []
        return "accepted"
