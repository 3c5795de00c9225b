"""Engine parameters, with the defaults docs/algorithm.md justifies by measurement."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

from .errors import InvalidParameters

#: Force/torque laws (III-B). ``paper``: |e|²·e as printed (a quartic potential);
#: ``linear``: e (a quadratic potential, a spring).
ForceLaw = Literal["paper", "linear"]
FORCE_LAWS: tuple[ForceLaw, ...] = ("paper", "linear")
#: Obstacle force laws. ``paper``: k/d as printed, cut at 2R; ``shifted``: k·(1/d − 1/(2R)),
#: continuous at the cut.
CollisionLaw = Literal["paper", "shifted"]
COLLISION_LAWS: tuple[CollisionLaw, ...] = ("paper", "shifted")
#: Implementations of the RK4 step. ``numpy``: the simple reference (:mod:`.integrator`,
#: :mod:`.potentials`); ``numba``: the same maths compiled into one call (:mod:`.fast`), ~10× faster
#: at n = 1,000, equal to rounding, falling back to numpy (with a warning) where numba fails.
Kernel = Literal["numpy", "numba"]
KERNELS: tuple[Kernel, ...] = ("numpy", "numba")
#: Where a reference link's distance is measured from. ``reference``: the reference's origin, as
#: printed (III-B); ``closest``: the demonstration's closest approach to the reference.
PsiFrom = Literal["reference", "closest"]
PSI_FROMS: tuple[PsiFrom, ...] = ("reference", "closest")


#: The parameters that are not numbers (not range-checked).
_NOT_NUMBERS = ("law", "collision_law", "start_link", "kernel", "psi_from")


@dataclass(frozen=True)
class EngineParams:
    """Stiffness, damping, integration and stopping parameters of the particle simulation.

    All particles have unit mass and unit rotational inertia, so a gain is also the squared
    angular frequency [1/s²] of a particle on a single link. Time is simulation time [s]; it has
    nothing to do with the demonstration's timing.

    Attributes:
        law: the force/torque law of every link (III-B).
        k_shape: gain of the successor (shape) links, forces [N/m] (paper: ∇ϕ_s).
        k_shape_rot: gain of the successor links, torques [N·m/rad].
        k_ref: gain of the reference links before the weight ψ (paper: ∇ϕ_r).
        k_ref_rot: gain of the reference links for torques, before ψ.
        k_bend: gain of the bending terms [N/m]: every interior sample is pulled towards the
            midpoint of its two neighbours plus its demonstrated second difference, turned with
            the particle, and its neighbours the opposite way (a discrete curvature energy
            ``½·k_bend·|ℓ_i|²``, not in the paper; 0, the default, switches it off). Measured on
            real demonstrations in docs/algorithm.md, "Reach and curvature".
        psi_from: where a reference link's distance (for d_max and ψ) is measured from: the
            reference's origin as printed, or the demonstration's closest approach to it.
        psi_power: exponent of the reference links' weight, ``ψ^psi_power`` (1: as printed):
            with a large k_ref, a high power keeps the samples where the tool works nearest to
            an object rigidly with it and lets the approach slide.
        k_collision: gain of the obstacle force, F_c = k·(p_i − p_o)/|p_i − p_o|² [N·m].
        collision_law: the obstacle force as printed or shifted to vanish at the link's end.
        damping: viscous drag s_VD [N·s/m] on both velocities (III-B); None: critical damping of
            the chain's slowest mode (:mod:`shared.engine.stiffness`).
        dt: integration step [s] of the RK4 scheme (III-D); None: half of RK4's stability limit
            for the stiffest mode.
        d_max: link range [m] (III-C); None means 2·s_max, the largest bounding-sphere diameter.
        start_link: link the robot start pose, as a reference, to the first samples.
        d_start: range [m] of the start link: the leading samples within this distance of the
            demonstrated start are linked to the robot start pose, with ψ computed over this range
            (the paper gives the start no bounding sphere); None: d_max. The default 0.1 m is
            measured on real demonstrations (docs/algorithm.md, "The start link's range").
        eps: stop when the kinetic energy E [J] falls below this (III-D) …
        tol: … and the distance to equilibrium, estimated as ‖F‖/λ_min, is below this [m, rad].
        max_steps: step budget of one adaptation.
        min_sample_distance: neighbouring samples closer than this [m] (and not rotated, and with
            equal gripper and extra fields) are removed before linking (IV-A).
        kernel: implementation of :meth:`ParticleSimulation.step`; both give the same states to
            rounding (tests/unit/engine/test_fast.py), numba is the faster.
    """

    law: ForceLaw = "linear"
    k_shape: float = 1.0
    k_shape_rot: float = 1.0
    k_ref: float = 1.0
    k_ref_rot: float = 1.0
    k_bend: float = 0.0
    psi_from: PsiFrom = "reference"
    psi_power: float = 1.0
    k_collision: float = 0.02
    collision_law: CollisionLaw = "shifted"
    damping: float | None = None
    dt: float | None = None
    d_max: float | None = None
    start_link: bool = True
    d_start: float | None = 0.1
    eps: float = 1e-10
    tol: float = 1e-5
    max_steps: int = 100_000
    min_sample_distance: float = 1e-9
    kernel: Kernel = "numba"

    def __post_init__(self) -> None:
        if self.law not in FORCE_LAWS:
            raise InvalidParameters(f"law must be one of {', '.join(FORCE_LAWS)}, got {self.law!r}")
        if self.collision_law not in COLLISION_LAWS:
            raise InvalidParameters(
                f"collision_law must be one of {', '.join(COLLISION_LAWS)}, "
                f"got {self.collision_law!r}"
            )
        if self.psi_from not in PSI_FROMS:
            raise InvalidParameters(
                f"psi_from must be one of {', '.join(PSI_FROMS)}, got {self.psi_from!r}"
            )
        if self.kernel not in KERNELS:
            raise InvalidParameters(
                f"kernel must be one of {', '.join(KERNELS)}, got {self.kernel!r}"
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _NOT_NUMBERS or value is None:
                continue
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise InvalidParameters(f"{f.name} must be a finite number, got {value!r}")
            if value < 0 or (value == 0 and f.name in ("dt", "d_max", "d_start", "max_steps")):
                raise InvalidParameters(f"{f.name} must be positive, got {value!r}")

    @classmethod
    def given(cls, **options: object) -> EngineParams:
        """The defaults with the ``options`` that are not None (command-line options left out
        are None); raises :class:`InvalidParameters` like the constructor."""
        return cls(**{k: v for k, v in options.items() if v is not None})  # type: ignore[arg-type]

    def with_(self, **changes: object) -> EngineParams:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]
