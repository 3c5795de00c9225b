"""Compiled band-matrix factorisations for the direct solver (:mod:`.solve_fast`), with numba.

The equilibrium's Newton systems (docs/algorithm.md, "Direct solution") are band matrices: the
3n×3n torque and force Jacobians couple sample i with the samples its links reach, i ± ``reach``
(1 for the successor links of III-C), so their half-bandwidth is ``b = 3·reach + 2``. The bandwidth
is an argument here, never a constant: links that reach further (e.g. between samples two apart)
widen the band and change nothing else.

Storage: a matrix of size N with half-bandwidth b is an (N, 3b + 1) array ``M`` with element
(r, c) at ``M[r, c − r + b]``, |c − r| ≤ b. The b extra columns on the right are room for the
fill-in of partial pivoting (:func:`lu_factor`): a pivoted row reaches up to 2b beyond the
diagonal. One layout serves every routine, so a Jacobian is assembled once and then factored
as it is (LU), or through its symmetric part (Cholesky).

Cost: LU O(N·b·2b), Cholesky O(N·b²/2), each solve O(N·b) per right-hand side: at n = 1,000
(N = 3,000, b = 5) tens of microseconds, the same arithmetic as LAPACK's ``dgbtrf``/``dpbtrf``
with none of the Python around them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .fast import _jit

Array = NDArray[np.float64]


@_jit
def storage_width(b: int) -> int:
    """Columns of the band storage of half-bandwidth ``b`` (room for LU's fill-in)."""
    return 3 * b + 1


@_jit
def lu_factor(m: Array, b: int, pivots: NDArray[np.intp], lower: Array) -> bool:
    """LU with partial pivoting of the band matrix ``m`` in place (LAPACK ``dgbtf2``).

    On return ``m`` holds U (upper bandwidth 2b), ``lower[k, i]`` the multiplier of row
    k + 1 + i by row k, ``pivots[k]`` the row swapped with k. False when a column has no non-zero
    pivot (the matrix is singular); then ``m`` is left half-factored.
    """
    n = m.shape[0]
    for k in range(n):
        last = min(k + b, n - 1)
        p = k
        best = abs(m[k, b])
        for i in range(k + 1, last + 1):
            v = abs(m[i, k - i + b])
            if v > best:
                best = v
                p = i
        if not best > 0.0 or not np.isfinite(best):
            return False
        pivots[k] = p
        right = min(k + 2 * b, n - 1)
        if p != k:
            for c in range(k, right + 1):
                t = m[k, c - k + b]
                m[k, c - k + b] = m[p, c - p + b]
                m[p, c - p + b] = t
        pivot = m[k, b]
        for i in range(k + 1, last + 1):
            f = m[i, k - i + b] / pivot
            lower[k, i - k - 1] = f
            m[i, k - i + b] = 0.0
            if f != 0.0:
                for c in range(k + 1, right + 1):
                    m[i, c - i + b] -= f * m[k, c - k + b]
        for i in range(last - k, b):
            lower[k, i] = 0.0
    return True


@_jit
def lu_solve(m: Array, b: int, pivots: NDArray[np.intp], lower: Array, rhs: Array) -> None:
    """Solve ``A·x = rhs`` in place (rhs (N, k)) with the factors of :func:`lu_factor`."""
    n = m.shape[0]
    cols = rhs.shape[1]
    for k in range(n):
        p = pivots[k]
        if p != k:
            for j in range(cols):
                t = rhs[k, j]
                rhs[k, j] = rhs[p, j]
                rhs[p, j] = t
        for i in range(k + 1, min(k + b, n - 1) + 1):
            f = lower[k, i - k - 1]
            if f != 0.0:
                for j in range(cols):
                    rhs[i, j] -= f * rhs[k, j]
    for k in range(n - 1, -1, -1):
        right = min(k + 2 * b, n - 1)
        for j in range(cols):
            s = rhs[k, j]
            for c in range(k + 1, right + 1):
                s -= m[k, c - k + b] * rhs[c, j]
            rhs[k, j] = s / m[k, b]


@_jit
def cholesky_factor(m: Array, b: int, shift: float, chol: Array) -> bool:
    """Cholesky factor of ``(M + Mᵀ)/2 + shift·I`` for the band matrix ``m`` (read only).

    ``chol`` (N, b + 1) receives L with L[r, c] at ``chol[r, c − r + b]``, c ≤ r. False when the
    matrix is not positive definite (a pivot ≤ 0 or not finite): the test of a minimum.
    """
    n = m.shape[0]
    for j in range(n):
        for i in range(j, min(j + b, n - 1) + 1):
            # (M + Mᵀ)/2 at (i, j), j ≤ i.
            s = 0.5 * (m[i, j - i + b] + m[j, i - j + b])
            if i == j:
                s += shift
            for k in range(max(0, i - b), j):
                s -= chol[i, k - i + b] * chol[j, k - j + b]
            if i == j:
                if not s > 0.0 or not np.isfinite(s):
                    return False
                chol[j, b] = np.sqrt(s)
            else:
                chol[i, j - i + b] = s / chol[j, b]
    return True


@_jit
def cholesky_solve(chol: Array, b: int, rhs: Array) -> None:
    """Solve ``L·Lᵀ·x = rhs`` in place (rhs (N, k)) with the factor of :func:`cholesky_factor`."""
    n = chol.shape[0]
    cols = rhs.shape[1]
    for j in range(cols):
        for i in range(n):
            s = rhs[i, j]
            for k in range(max(0, i - b), i):
                s -= chol[i, k - i + b] * rhs[k, j]
            rhs[i, j] = s / chol[i, b]
        for i in range(n - 1, -1, -1):
            s = rhs[i, j]
            for r in range(i + 1, min(i + b, n - 1) + 1):
                s -= chol[r, i - r + b] * rhs[r, j]
            rhs[i, j] = s / chol[i, b]


@_jit
def largest_diagonal(m: Array, b: int) -> float:
    """max |M_ii| of the band matrix ``m``."""
    largest = 0.0
    for i in range(m.shape[0]):
        largest = max(largest, abs(m[i, b]))
    return largest


@_jit
def is_symmetric(m: Array, b: int, rtol: float) -> bool:
    """Whether every |M_rc − M_cr| ≤ rtol·max|M_ii| (then Cholesky may replace LU)."""
    limit = rtol * max(largest_diagonal(m, b), 1.0)
    n = m.shape[0]
    for r in range(n):
        for c in range(r + 1, min(r + b, n - 1) + 1):
            if abs(m[r, c - r + b] - m[c, r - c + b]) > limit:
                return False
    return True
