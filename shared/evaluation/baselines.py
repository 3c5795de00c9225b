"""Baselines for Experiment 1 (Section IV-A): what the particle engine is compared with.

Each baseline is a function ``(output_demo, input_scene) -> (n, 3) positions [m]``: it reproduces
the output demonstration in the input's situation (its references and its start pose, the first
sample of the input). Only positions are returned because the paper's metrics (MSD, R²) only use
positions. All four are written here from their papers; none is tuned on the evaluation data.

- :func:`identity`: no adaptation at all, the output trajectory as demonstrated (a floor).
- :func:`rigid`: the output moved rigidly with its object (:mod:`.transfer`); ignores the start.
- :func:`dmp`: a Cartesian dynamic movement primitive (Ijspeert et al. 2013; Ude et al. 2014 for
  the orientation part) fitted on the output, run from the input's start to the rigidly moved goal.
- :func:`laplacian`: Laplacian trajectory editing (Nierhoff, Hirche, Nakamura 2016).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from shared.engine.model import Demonstration, Scene

from .transfer import apply_transform, object_transform, transform_demo_to_scene

Array = NDArray[np.float64]

#: Basis functions per dimension of the DMP's forcing term. RAIL demonstrations last 3–8 s and
#: the synthetic ones 1.5–4.5 s; 50 Gaussians reproduce either to well under a centimetre.
DMP_WEIGHTS_PER_DIM = 50

#: Sample rate [Hz] assumed when a demonstration's times do not advance (a degenerate recording).
FALLBACK_RATE = 100.0

#: Weight of the soft positional constraints of Laplacian editing, relative to the unit weight
#: of the Laplacian rows. Nierhoff et al. use "large" weights; 1e3 keeps constrained samples
#: within ~1e-6 of their targets while the system stays well conditioned.
LAPLACIAN_WEIGHT = 1.0e3


def _start(demo: Demonstration, scene: Scene) -> Array:
    """The start pose of the reproduction: the scene's robot start, else the demonstrated one."""
    return demo.poses[0] if scene.robot_start is None else np.asarray(scene.robot_start)


def identity(demo: Demonstration, scene: Scene) -> Array:
    """No adaptation: the output demonstration's positions [m] as recorded."""
    del scene  # the point of this baseline is to ignore it
    result: Array = demo.poses[:, :3].copy()
    return result


def rigid(demo: Demonstration, scene: Scene) -> Array:
    """The output moved by the transform that takes its object's pose onto the scene's [m].

    Exact when the input is a rigid copy of the output (series S2 is one, up to noise); the new
    start pose is not used, so the reproduction starts wherever the transform puts it.
    """
    moved = apply_transform(object_transform(demo, scene.references), demo.poses)
    result: Array = moved[:, :3]
    return result


def _wxyz(pose: Array) -> Array:
    """``[x, y, z, qx, qy, qz, qw]`` → movement_primitives' ``[x, y, z, qw, qx, qy, qz]``."""
    return np.concatenate((pose[..., :3], pose[..., 6:7], pose[..., 3:6]), axis=-1)


def _same_hemisphere(q: Array, like: Array) -> Array:
    """``q`` or ``−q`` (one rotation), whichever is on the side of ``like`` (no 360° detour)."""
    result: Array = q if float(np.dot(q, like)) >= 0.0 else -q
    return result


def _demo_times(demo: Demonstration) -> Array:
    """Sample times from 0 [s]; by index at :data:`FALLBACK_RATE` if the clock does not advance."""
    t: Array = demo.times - demo.times[0]
    if not t[-1] > 0.0:
        t = np.arange(demo.n, dtype=np.float64) / FALLBACK_RATE
    return t


def dmp(demo: Demonstration, scene: Scene, n_weights_per_dim: int = DMP_WEIGHTS_PER_DIM) -> Array:
    """A CartesianDMP fitted on the output, from the scene's start to the moved goal [m].

    Fit: ``movement_primitives.dmp.CartesianDMP.imitate`` on the output's poses and times
    (``execution_time`` its duration, ``dt`` its mean sample interval), quaternions converted to
    the library's wxyz. Rollout: ``configure(start_y=input start, goal_y=T · output end)``, with
    ``T`` the object transform of :func:`rigid`, then ``open_loop()``. The result has about as
    many samples as the output; the metrics resample anyway.
    """
    from movement_primitives.dmp import CartesianDMP  # imported here: a slow import, one method

    t = _demo_times(demo)
    Y = _wxyz(demo.poses)
    goal = apply_transform(object_transform(demo, scene.references), demo.poses[-1:])[0]
    start_y = _wxyz(_start(demo, scene))
    goal_y = _wxyz(goal)
    start_y[3:] = _same_hemisphere(start_y[3:], Y[0, 3:])
    goal_y[3:] = _same_hemisphere(goal_y[3:], Y[-1, 3:])
    model = CartesianDMP(
        execution_time=float(t[-1]),
        dt=float(t[-1] / (demo.n - 1)),
        n_weights_per_dim=n_weights_per_dim,
    )
    model.imitate(t, Y)
    model.configure(start_y=start_y, goal_y=goal_y)
    _, rollout = model.open_loop()
    result: Array = np.asarray(rollout, dtype=np.float64)[:, :3]
    return result


def laplacian_matrix(n: int) -> sp.csr_matrix:
    """The (n, n) uniform discrete Laplacian of a polyline, as a sparse matrix.

    Interior rows: ``δ_i = p_i − ½(p_{i−1} + p_{i+1})``; the two end rows are first differences
    (``p_0 − p_1`` and ``p_{n−1} − p_{n−2}``), so the shape at the ends is kept too.
    """
    if n < 2:
        raise ValueError(f"laplacian_matrix: needs n ≥ 2 samples, got {n}")
    rows: list[int] = [0, 0]
    cols: list[int] = [0, 1]
    vals: list[float] = [1.0, -1.0]
    i = np.arange(1, n - 1)
    rows += np.repeat(i, 3).tolist()
    cols += np.stack((i - 1, i, i + 1), axis=1).ravel().tolist()
    vals += [-0.5, 1.0, -0.5] * (n - 2)
    rows += [n - 1, n - 1]
    cols += [n - 1, n - 2]
    vals += [1.0, -1.0]
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def _laplacian_constraints(
    demo: Demonstration, scene: Scene, d_max: float | None
) -> tuple[list[int], list[Array]]:
    """Constrained samples and their target positions [m] (start, then object-linked samples)."""
    indices = [0]
    targets = [_start(demo, scene)[:3]]
    common = [r for r in demo.references if r.id in scene.references]
    # The engine's default link range, d_max = 2·s_max (s_max the largest diameter, III-C).
    reach = 4.0 * max((r.radius for r in demo.references), default=0.0) if d_max is None else d_max
    positions = demo.poses[:, :3]
    for ref in common:
        near = np.flatnonzero(np.linalg.norm(positions - ref.pose[:3], axis=1) < reach)
        near = near[near > 0]  # the start sample follows the robot, not the object
        if near.size == 0:
            continue
        # Each reference moves the samples linked to it rigidly with itself.
        transform = transform_demo_to_scene(ref.pose, scene.references[ref.id].pose)
        moved = apply_transform(transform, demo.poses[near])
        indices += near.tolist()
        targets += list(moved[:, :3])
    return indices, targets


def laplacian(
    demo: Demonstration,
    scene: Scene,
    d_max: float | None = None,
    weight: float = LAPLACIAN_WEIGHT,
) -> Array:
    """Laplacian trajectory editing of the output's positions [m] (Nierhoff et al. 2016).

    After T. Nierhoff, S. Hirche, Y. Nakamura, "Spatial adaption of robot trajectories based on
    Laplacian trajectory editing", Autonomous Robots 40, 2016: the trajectory's Laplacian
    coordinates ``Δ = L P`` (its local shape) are kept in a least-squares sense while a few
    samples are constrained softly, with weight ``w``::

        min_P' ‖L P' − Δ‖² + w² Σ_c ‖p'_c − g_c‖²

    solved for the displacement ``D = P' − P`` by its sparse normal equations
    ``(LᵀL + w² CᵀC) D = w² Cᵀ(g − C̃P)`` (C̃ picks the constrained samples; one factorisation,
    three right-hand sides). Solving for D rather than P' keeps the demonstration exact when
    nothing moves (playback: the right-hand side is exactly zero) and keeps rounding errors at the
    scale of the displacement, not of the positions.

    Constraints: the first sample goes to the scene's start; every sample within ``d_max`` [m]
    of a reference in the demonstration (the particle engine's reference links, III-C; default
    2·s_max as the engine) goes to its position moved rigidly with that reference. Δ stays in the
    world frame (the basic form, not rotation-invariant): a turned scene (series S2) bends the
    path rather than turning it, which is part of what the comparison shows.
    """
    n = demo.n
    P = demo.poses[:, :3]
    indices, targets = _laplacian_constraints(demo, scene, d_max)
    L = laplacian_matrix(n)
    m = len(indices)
    C = sp.csr_matrix((np.full(m, weight), (np.arange(m), indices)), shape=(m, n))
    # L(P + D) − Δ = L D, so keeping Δ is keeping L D small; the constraints ask D_c = g_c − p_c.
    wanted = weight * (np.asarray(targets, dtype=np.float64) - P[indices])
    A = (L.T @ L + C.T @ C).tocsc()
    D = spla.splu(A).solve(np.asarray(C.T @ wanted))
    result: Array = P + np.asarray(D, dtype=np.float64)
    return result
