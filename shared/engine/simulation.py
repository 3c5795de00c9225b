"""The online oriented-particle simulation (Section III): one demonstration, a changing scene.

Usage::

    sim = ParticleSimulation(demo, EngineParams())
    sim.set_scene(scene)          # at any moment; the simulation continues from where it is
    while not sim.converged:
        sim.step()
    adapted = sim.result()

Reference particles are not simulated: their poses come from the scene (perception), and the
trajectory's pull on them is ignored, as in the paper, where objects move only when the world does.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidParameters, UnknownReference
from .integrator import State, rk4_step
from .links import Links, build_links
from .model import AdaptationResult, AdaptationStats, Demonstration, Reference, Scene
from .params import EngineParams
from .potentials import LinkForces, Obstacles, clearance, obstacle_forces
from .preprocess import remove_duplicates
from .stiffness import Spectrum, auto_damping, auto_dt, spectrum

if TYPE_CHECKING:
    from .fast import FastKernel

Array = NDArray[np.float64]


def prepare_kernels(params: EngineParams) -> bool:
    """Compile the kernel ``params`` asks for, or load it from numba's disk cache, now rather
    than in the first :class:`ParticleSimulation`: a service calls this before it declares
    itself ready, so that its first demonstration loads in a fraction of a second. The first run
    on a machine compiles (~12 s of CPU on the 2-core development machine); later runs load the
    cache (~1–2 s, numba's import included). True when the compiled kernel will be used."""
    if params.kernel != "numba":
        return False
    from . import fast, solve_fast  # the import itself takes numba's (see ParticleSimulation)

    return fast.available() and solve_fast.available()


class ParticleSimulation:
    """Particles of one demonstration, relaxing towards the minimum-energy state of the scene."""

    def __init__(self, demo: Demonstration, params: EngineParams | None = None) -> None:
        self.params = params or EngineParams()
        self.demonstration = remove_duplicates(demo, self.params.min_sample_distance)
        self.links: Links = build_links(
            self.demonstration,
            self.params.d_max,
            self.params.start_link,
            self.params.d_start,
            self.params.psi_from,
            self.params.psi_power,
        )
        poses = self.demonstration.poses
        zeros = np.zeros((self.demonstration.n, 3))
        self.state = State(p=poses[:, :3].copy(), q=poses[:, 3:].copy(), v=zeros, w=zeros.copy())
        self._link_forces = LinkForces(self.links, self.params)
        # The compiled step (params.kernel == "numba"), None for the numpy reference or when numba
        # is unusable here (fast.available() has then logged why).
        self._fast: FastKernel | None = None
        if self.params.kernel == "numba":
            # Imported here, not at the top: numba takes ~0.15 s to import, which every program
            # that only reads or writes demonstrations (pbd scene, pbd demo) would pay.
            from . import fast

            if fast.available():
                self._fast = fast.FastKernel(self.links, self.params)
        self.spectrum: Spectrum = spectrum(self.demonstration.n, self.links, self.params)
        if self.spectrum.pos_min == 0.0:
            raise InvalidParameters(
                "nothing holds the trajectory: no sample lies within d_max of a reference and the "
                "robot start is not linked (start_link); raise d_max or link the start"
            )
        self.damping = (
            auto_damping(self.spectrum) if self.params.damping is None else self.params.damping
        )
        self.dt = 0.0  # set with the scene: obstacles stiffen the system
        self._slot_poses = self.links.slot_poses_demo.copy()
        self._references = {r.id: r for r in self.demonstration.references}
        self._set_obstacles(())
        self._accel: tuple[Array, Array] | None = None
        self._residual = np.inf
        self._distance = np.inf
        self._at_rest = False
        self.steps_since_change = 0
        self.total_steps = 0
        self.missing_references: tuple[str, ...] = ()
        self._seconds = 0.0

    # -- scene -------------------------------------------------------------------------------

    def set_scene(self, scene: Scene) -> None:
        """Move the reference particles to ``scene``; velocities and positions are kept (online).

        References of the demonstration that the scene lacks keep their demonstrated poses (listed
        in :attr:`missing_references`); a scene reference the demonstration does not know raises
        :class:`UnknownReference`. Without ``robot_start`` the demonstrated start is kept.
        """
        for ref_id in scene.references:
            if ref_id not in self._references:
                raise UnknownReference(ref_id, self._references)
        slot_poses = self.links.slot_poses_demo.copy()
        refs: list[Reference] = []
        for k, ref in enumerate(self.demonstration.references):
            now = scene.references.get(ref.id, ref)
            slot_poses[k] = now.pose
            refs.append(now)
        start = self.links.start_slot
        if start is not None and scene.robot_start is not None:
            slot_poses[start] = scene.robot_start
        self.missing_references = tuple(
            r.id for r in self.demonstration.references if r.id not in scene.references
        )
        self._slot_poses = slot_poses
        self._references = {r.id: r for r in refs}
        self._set_obstacles(scene.obstacles)
        self._accel = None
        self._residual = np.inf
        self._distance = np.inf
        self._at_rest = False
        self.steps_since_change = 0
        self._seconds = 0.0

    def _set_obstacles(self, extra: tuple[Reference, ...]) -> None:
        """Obstacles of the current scene, and the step size they allow."""
        refs = [self._references[r.id] for r in self.demonstration.references] + list(extra)
        n = self.demonstration.n
        candidate = np.concatenate(
            (self.links.obstacle_candidate, np.ones((n, len(extra)), dtype=bool)), axis=1
        )
        self._obstacles = Obstacles(
            positions=np.array([r.pose[:3] for r in refs], dtype=np.float64).reshape(-1, 3),
            radii=np.array([r.radius for r in refs], dtype=np.float64),
            candidate=candidate,
        )
        # Only obstacles with a size stiffen the system (k_c/R²); a radius-0 reference never acts.
        radii = self._obstacles.radii
        acting = radii[candidate.any(axis=0) & (radii > 0.0)]
        min_radius = float(acting.min()) if acting.size else None
        self.dt = (
            auto_dt(self.spectrum, self.params.k_collision, min_radius)
            if self.params.dt is None
            else self.params.dt
        )

    @property
    def references(self) -> tuple[Reference, ...]:
        """The demonstration's references as they are in the current scene."""
        return tuple(self._references[r.id] for r in self.demonstration.references)

    # -- dynamics ----------------------------------------------------------------------------

    @property
    def slot_poses(self) -> Array:
        """(m, 7) current poses of the reference slots (references, then the robot start)."""
        return self._slot_poses

    @property
    def obstacles(self) -> Obstacles:
        """The obstacles of the current scene."""
        return self._obstacles

    def forces(self, s: State) -> tuple[Array, Array]:
        """Conservative forces and torques (no damping) at state ``s``."""
        F, tau = self._link_forces(s.p, s.q, self._slot_poses)
        return F + obstacle_forces(
            s.p, self._obstacles, self.params.k_collision, self.params.collision_law == "shifted"
        ), tau

    def _dynamics(self, s: State) -> tuple[Array, Array]:
        """Accelerations with viscous damping opposing the velocities (III-B, sign as intended)."""
        F, tau = self.forces(s)
        c = self.damping
        return F - c * s.v, tau - c * s.w

    def step(self) -> None:
        """Advance the simulation by one RK4 step of ``params.dt``."""
        t0 = time.perf_counter()
        if self._fast is not None:
            self._step_fast()
        else:
            if self._accel is None:
                self._accel = self._dynamics(self.state)
            self.state = rk4_step(self.state, self.dt, self._dynamics, self._accel)
            F, tau = self.forces(self.state)
            c = self.damping
            self._accel = (F - c * self.state.v, tau - c * self.state.w)
            self._update_residuals(F, tau)
        self.steps_since_change += 1
        self.total_steps += 1
        self._seconds += time.perf_counter() - t0

    def _step_fast(self) -> None:
        """:meth:`step` in one compiled call (:mod:`.fast`): same maths, same order."""
        kernel = self._fast
        assert kernel is not None
        s = self.state
        if self._accel is None:
            F0, tau0 = kernel.forces(s.p, s.q, self._slot_poses, self._obstacles)
            self._accel = (F0 - self.damping * s.v, tau0 - self.damping * s.w)
        out, largest, norm_f, norm_tau = kernel.step(
            (s.p, s.q, s.v, s.w),
            self._accel,
            self.dt,
            self.damping,
            self._slot_poses,
            self._obstacles,
        )
        self.state = State(p=out.p, q=out.q, v=out.v, w=out.w)
        self._accel = (out.a, out.alpha)
        self._set_residuals(largest, norm_f, norm_tau)

    @property
    def kernel(self) -> FastKernel | None:
        """The compiled step in use, or None for the numpy reference."""
        return self._fast

    def set_rest_state(
        self,
        p: Array,
        q: Array,
        wrench: tuple[Array, Array] | None = None,
        norms: tuple[float, float, float] | None = None,
    ) -> tuple[Array, Array]:
        """Put the particles at rest at positions ``p`` (n, 3) and orientations ``q`` (n, 4),
        and return the conservative force and torque (n, 3) there.

        This is how a direct solver (:mod:`shared.engine.equilibrium`) hands its equilibrium
        back: the stop test then judges that state, and stepping continues online from it.
        ``wrench``: the forces at (p, q) when the solver has them already (as :meth:`forces`
        computes them, or the compiled kernel's, equal to rounding), and ``norms`` the largest
        |F| or |τ| of a sample and the norms ‖F‖, ‖τ‖ with it.
        """
        zeros = np.zeros_like(p)
        self.state = State(p=p, q=q, v=zeros, w=zeros.copy())
        F, tau = self.forces(self.state) if wrench is None else wrench
        self._accel = (F, tau)
        if norms is None:
            self._update_residuals(F, tau)
        else:
            self._set_residuals(*norms)
        self._at_rest = True
        return F, tau

    def _update_residuals(self, F: Array, tau: Array) -> None:
        """The stop test's residual and distance, from the forces at the current state."""
        largest = max(np.max(np.linalg.norm(F, axis=1)), np.max(np.linalg.norm(tau, axis=1)))
        self._set_residuals(float(largest), float(np.linalg.norm(F)), float(np.linalg.norm(tau)))

    def _set_residuals(self, largest: float, norm_f: float, norm_tau: float) -> None:
        """Residual (largest |F| or |τ| of a sample) and distance from the force norms ‖F‖, ‖τ‖."""
        self._residual = largest
        # ‖x − x*‖ ≤ ‖A⁻¹‖·‖F‖ = ‖F‖/λ_min for the linearised chain: a distance [m, rad].
        floor = 1e-12
        self._distance = max(
            norm_f / max(self.spectrum.pos_min, floor),
            norm_tau / max(self.spectrum.rot_min, floor),
        )

    @property
    def energy(self) -> float:
        """Kinetic energy E of the trajectory particles (III-D) [J]."""
        return self.state.kinetic_energy()

    @property
    def residual(self) -> float:
        """Largest net force or torque on a particle after the last step (inf before any step)."""
        return self._residual

    @property
    def distance_to_equilibrium(self) -> float:
        """Estimated distance of the particles from the equilibrium, ‖F‖/λ_min [m or rad]."""
        return self._distance

    @property
    def converged(self) -> bool:
        """The stop criterion: E < ε (III-D) *and* distance to equilibrium < tol, after a step.

        Right after a scene change every velocity is zero, so E = 0 < ε although nothing has
        moved yet; the residual test, and requiring one step (or a rest state handed over by
        :meth:`set_rest_state`), keeps that from counting. The energy
        alone is also a poor test later on: a long chain's slowest mode creeps with little kinetic
        energy while still far from rest (docs/algorithm.md, "Stopping").
        """
        return (
            (self.steps_since_change > 0 or self._at_rest)
            and self.energy < self.params.eps
            and self._distance < self.params.tol
        )

    def run(self, max_steps: int | None = None) -> bool:
        """Step until converged or ``max_steps`` (default ``params.max_steps``) more steps; True if
        converged."""
        budget = self.params.max_steps if max_steps is None else max_steps
        for _ in range(budget):
            if self.converged:
                return True
            self.step()
        return self.converged

    # -- results -----------------------------------------------------------------------------

    def poses(self) -> Array:
        """Current (n, 7) poses of the trajectory particles."""
        return np.concatenate((self.state.p, self.state.q), axis=1)

    def stats(self) -> AdaptationStats:
        """How the adaptation since the last scene change went."""
        return AdaptationStats(
            iterations=self.steps_since_change,
            converged=self.converged,
            energy=self.energy,
            residual=self._residual if np.isfinite(self._residual) else 0.0,
            seconds=self._seconds,
            min_clearance=clearance(self.state.p, self._obstacles),
            distance=self._distance,
        )

    def result(self) -> AdaptationResult:
        """The adapted trajectory as a demonstration in the current scene, with its stats."""
        demo = self.demonstration.with_poses(self.poses(), self.references)
        return AdaptationResult(demonstration=demo, stats=self.stats())
