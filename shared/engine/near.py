"""Which obstacles can act on a run of samples: a broad phase for the obstacle loops.

An obstacle of radius R acts on a sample closer than 2R to its centre (III-C), so the compiled
force, energy and Jacobian loops test every (sample, obstacle) pair: n·m distances per pass,
~1.2 ns each. In a crowded scene (20 references and 20 obstacles, so m = 40 with the references'
own repulsion) that was 48 µs a pass at n = 1,000, and the direct solve made seven passes, more
than its whole position phase without obstacles. The samples are a path: consecutive samples lie
close together, so a run of :data:`BLOCK` of them has a small bounding box, and an obstacle
whose cutoff sphere misses the box acts on none of them. The loops test the box first and the
pairs only for the obstacles that it leaves (docs/performance.md, "Scale").

The test is exact, not approximate: for a coordinate x in [lo, hi] each rounded operation of a
sample's squared distance is at least the same operation on the box's gap (rounding is
monotonic), so a box beyond 2R leaves only pairs that the pair test would reject, and the loops
add the same terms in the same order as a loop over all pairs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.jit import jit as _jit

Array = NDArray[np.float64]

#: The box counts as near a little beyond 2R: a margin against a rounding at the boundary, should
#: a loop test d = √d² < 2R rather than d² < (2R)² (today all test d²).
_MARGIN = 1.0 + 1e-9

#: Samples per bounding box: small enough that a box stays near its stretch of the path, large
#: enough that a box's m tests cost little beside its samples' own work.
BLOCK = 32


@_jit
def near_obstacles(
    p: Array, start: int, stop: int, obs_pos: Array, obs_radius: Array, near: NDArray[np.bool_]
) -> bool:
    """Set ``near[o]`` to whether obstacle o's cutoff sphere (radius 2R_o) reaches the bounding
    box of samples ``p[start:stop]`` (n, 3) [m]; returns whether any does. An obstacle marked
    False acts on none of these samples."""
    lo_x = hi_x = p[start, 0]
    lo_y = hi_y = p[start, 1]
    lo_z = hi_z = p[start, 2]
    for i in range(start + 1, stop):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        lo_x, hi_x = min(lo_x, x), max(hi_x, x)
        lo_y, hi_y = min(lo_y, y), max(hi_y, y)
        lo_z, hi_z = min(lo_z, z), max(hi_z, z)
    reached = False
    for o in range(obs_pos.shape[0]):
        ox, oy, oz = obs_pos[o, 0], obs_pos[o, 1], obs_pos[o, 2]
        gx = max(lo_x - ox, ox - hi_x, 0.0)
        gy = max(lo_y - oy, oy - hi_y, 0.0)
        gz = max(lo_z - oz, oz - hi_z, 0.0)
        cutoff = 2.0 * obs_radius[o]
        near[o] = (gx * gx + gy * gy) + gz * gz < _MARGIN * (cutoff * cutoff)
        reached = reached or near[o]
    return reached
