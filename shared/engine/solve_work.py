"""The compiled direct solve's working arrays, kept by the simulation's kernel between solves.

A solve of n samples works in a dozen arrays: the Newton systems' block band matrix and its
factors, the position system's band matrix, and (n, 3) vectors (torques, forces, steps). Made
afresh at every solve, the larger ones come from the operating system as untouched pages, and
their first touch is a page fault each: at n = 10,000 a solve faulted 2,243 times (~9 MB), at
n = 100,000 22,985 times, a third of its time, while n = 1,000 (under the allocator's threshold
for fresh pages) faulted none; that was what bent the solve's growth in n above linear
(docs/performance.md, "Direct solver"). Held by the kernel (:meth:`.fast.FastKernel.solve_work`,
one simulation's, as Pinocchio's Data), a later solve of the same demonstration writes into
memory already mapped. A workspace serves one solve at a time, like the kernel's RK4 scratch.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from shared.jit import jit as _jit

from .band import storage_width

Array = NDArray[np.float64]

#: (n, 3) vectors of a solve: the rotation phase uses the first three, the position phase all.
VECTORS = 8


def _touched(shape: tuple[int, ...]) -> Array:
    """A zero array whose pages are mapped: written, not ``calloc``'s zeros, which the
    operating system maps at the first touch, in the solve."""
    out = np.empty(shape)
    out.fill(0.0)
    return out


class SolveWork(NamedTuple):
    """The working arrays of a solve of ``n`` samples and ``L`` links, ``R`` the half-bandwidth
    of its Newton systems (:func:`solve_reach`); the solve writes each before reading it."""

    blocks: Array  # (n, 2R + 1, 3, 3): a Newton system's block band matrix (both phases)
    inverses: Array  # (n, 3, 3): block LU's inverses of U's diagonal blocks
    chol: Array  # (n, R + 1, 3, 3): a block Cholesky factor (a step, or the minimum test)
    band: Array  # (n, storage_width(R)): the position system's A (n × n, for x, y and z)
    chol_band: Array  # (n, R + 1): A's Cholesky factor
    vectors: Array  # (VECTORS, n, 3): torques, forces, steps
    q_new: Array  # (n, 4): a trial of the rotation phase's line search
    link_rot: Array  # (8, L): each link's source and inverse receiver orientations, row order
    link_terms: Array  # (12, L): each link's torque and Jacobian terms, row order

    @classmethod
    def for_links(
        cls, row_ptr: NDArray[np.intp], row_source: NDArray[np.intp], k_bend: float
    ) -> SolveWork:
        """The arrays a solve of these links needs (receiver i's links are rows ``row_ptr[i]``
        to ``row_ptr[i + 1]``, ``row_source`` their sources in row order)."""
        n = row_ptr.size - 1
        reach = int(solve_reach(int(link_reach_of(row_ptr, row_source)), k_bend, n))
        return cls.empty(n, reach, row_source.size)

    @classmethod
    def empty(cls, n: int, reach: int, links: int) -> SolveWork:
        """Arrays for ``n`` samples, ``links`` links and half-bandwidth ``reach`` ≥ 1, their
        pages touched (zeros): the page faults are taken here, not by the first solve."""
        return cls(
            blocks=_touched((n, 2 * reach + 1, 3, 3)),
            inverses=_touched((n, 3, 3)),
            chol=_touched((n, reach + 1, 3, 3)),
            band=_touched((n, storage_width(reach))),
            chol_band=_touched((n, reach + 1)),
            vectors=_touched((VECTORS, n, 3)),
            q_new=_touched((n, 4)),
            link_rot=_touched((8, links)),
            link_terms=_touched((12, links)),
        )


@_jit
def fits(work: SolveWork, n: int, reach: int, links: int) -> bool:
    """Whether ``work`` has the shapes :meth:`SolveWork.empty` gives ``n``, ``reach`` and
    ``links`` (the compiled solve checks before it writes: it has no bounds checks)."""
    b, v = work.blocks.shape, work.vectors.shape
    return (
        (b[0] == n and b[1] == 2 * reach + 1 and b[2] == 3 and b[3] == 3)
        and work.inverses.shape == (n, 3, 3)
        and work.chol.shape == (n, reach + 1, 3, 3)
        and work.band.shape == (n, storage_width(reach))
        and work.chol_band.shape == (n, reach + 1)
        and (v[0] == VECTORS and v[1] == n and v[2] == 3)
        and work.q_new.shape == (n, 4)
        and work.link_rot.shape == (8, links)
        and work.link_terms.shape == (12, links)
    )


@_jit
def link_reach_of(row_ptr: NDArray[np.intp], row_source: NDArray[np.intp]) -> int:
    """How many samples along the chain the furthest link between particles reaches (≥ 1).
    Receiver i's links are rows ``row_ptr[i]`` to ``row_ptr[i + 1]``, ``row_source`` their
    sources in row order; a source ≥ n is a reference's slot."""
    n = row_ptr.shape[0] - 1
    reach = 1
    for i in range(n):
        for jj in range(row_ptr[i], row_ptr[i + 1]):
            j = row_source[jj]
            if j < n:
                reach = max(reach, abs(j - i))
    return reach


@_jit
def solve_reach(link_reach: int, k_bend: float, n: int) -> int:
    """The block half-bandwidth of the solve's position system for ``n`` samples: the links'
    reach (:func:`link_reach_of`; the rotation system's), at least 2 with bending terms, which
    couple sample i with i ± 2."""
    return max(link_reach, 2) if k_bend != 0.0 and n >= 3 else link_reach
