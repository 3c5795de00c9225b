"""The obstacle loops' broad phase (shared/engine/near.py) never drops a pair that acts."""

from __future__ import annotations

import numpy as np
import pytest

from shared.engine.near import BLOCK, near_obstacles


def _path_and_obstacles(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random walk of 400 samples (5 mm steps) and 30 obstacles. Twenty of them sit just
    inside or just outside acting range (2R) of the sample that bounds its block along an axis,
    level with it on the other two: there the block's box is exactly as far as the sample, the
    case a broad phase gets wrong first."""
    rng = np.random.default_rng(seed)
    p = np.cumsum(rng.normal(scale=0.005, size=(400, 3)), axis=0)
    radius = rng.uniform(0.005, 0.03, size=30)
    centre = p[rng.integers(0, 400, size=30)] + rng.normal(scale=0.05, size=(30, 3))
    for o in range(20):
        block = int(rng.integers(0, 400 // BLOCK)) * BLOCK
        axis, sign = int(rng.integers(0, 3)), float(rng.choice([-1.0, 1.0]))
        run = p[block : block + BLOCK, axis]
        i = block + int(np.argmax(sign * run))  # the block's extreme sample along ±axis
        factor = (1.0 - 1e-6, 1.0 - 1e-12, 1.0, 1.0 + 1e-12)[o % 4]
        centre[o] = p[i]
        centre[o, axis] += sign * 2.0 * radius[o] * factor
    return p, centre, radius


@pytest.mark.parametrize("seed", range(5))
def test_an_obstacle_left_out_acts_on_no_sample_of_the_block(seed: int) -> None:
    p, centre, radius = _path_and_obstacles(seed)
    near = np.empty(len(radius), dtype=np.bool_)
    kept = 0
    for start in range(0, len(p), BLOCK):
        stop = min(start + BLOCK, len(p))
        reached = near_obstacles(p, start, stop, centre, radius, near)
        assert reached == bool(near.any())
        diff = p[start:stop, None, :] - centre[None, :, :]
        # The loops' own test, d² < (2R)², and the same in distance, d = √d² < 2R (a rounding
        # apart at the boundary).
        d2 = np.maximum((diff[..., 0] ** 2 + diff[..., 1] ** 2) + diff[..., 2] ** 2, 1e-12)
        cutoff = 2.0 * radius
        acts = (d2 < cutoff**2) | (np.sqrt(d2) < cutoff)
        assert not np.any(acts[:, ~near]), "an acting pair was left out"
        kept += int(near.sum())
    # The broad phase leaves out most pairs of a path beside small obstacles.
    assert kept < 0.5 * len(radius) * -(-len(p) // BLOCK)
