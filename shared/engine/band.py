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

from shared.jit import jit as _jit

Array = NDArray[np.float64]

#: Magnitude below which a factor's or a solve's value is set to 0. A chain's solves decay
#: geometrically along it (and the Jacobian of a resting chain has entries of 1e-80), so long
#: chains reach subnormal numbers, whose arithmetic costs ~100× more (measured at n = 6,000: the
#: block LU 25× slower than at n = 1,000, per sample). A value below 1e-150 has no meaning next to
#: the O(1) gains and metres here, and the product of two values above it stays normal. Flushing
#: by value keeps the processor's own (process-wide) FTZ/DAZ modes untouched.
_TINY = 1e-100


@_jit
def storage_width(b: int) -> int:
    """Columns of the band storage of half-bandwidth ``b`` (room for LU's fill-in)."""
    return 3 * b + 1


@_jit
def _flushed(x: float) -> float:
    """``x``, or 0 when |x| < :data:`_TINY`."""
    return x if abs(x) >= _TINY else 0.0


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
            lower[k, i - k - 1] = _flushed(f)
            m[i, k - i + b] = 0.0
            if f != 0.0:
                for c in range(k + 1, right + 1):
                    m[i, c - i + b] = _flushed(m[i, c - i + b] - (f * m[k, c - k + b]))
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
                    rhs[i, j] = _flushed(rhs[i, j] - (f * rhs[k, j]))
    for k in range(n - 1, -1, -1):
        right = min(k + 2 * b, n - 1)
        for j in range(cols):
            s = rhs[k, j]
            for c in range(k + 1, right + 1):
                s -= m[k, c - k + b] * rhs[c, j]
            rhs[k, j] = _flushed(s / m[k, b])


@_jit
def cholesky_factor(m: Array, b: int, shift: float, chol: Array) -> bool:
    """Cholesky factor of ``(M + Mᵀ)/2 + shift·I`` for the band matrix ``m`` (read only).

    ``chol`` (N, b + 1) receives L with L[r, c] at ``chol[r, c − r + b]``, c ≤ r. False when the
    matrix is not positive definite (a pivot ≤ 0 or not finite): the test of a minimum.
    """
    if b == 1:
        return cholesky_factor_tridiagonal(m, shift, chol)
    return cholesky_factor_banded(m, b, shift, chol)


@_jit
def cholesky_solve(chol: Array, b: int, rhs: Array) -> None:
    """Solve ``L·Lᵀ·x = rhs`` in place (rhs (N, k)) with the factor of :func:`cholesky_factor`."""
    if b == 1:
        cholesky_solve_tridiagonal(chol, rhs)
    else:
        cholesky_solve_banded(chol, b, rhs)


@_jit
def cholesky_factor_banded(m: Array, b: int, shift: float, chol: Array) -> bool:
    """:func:`cholesky_factor` for any half-bandwidth ``b``."""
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
                chol[i, j - i + b] = _flushed(s / chol[j, b])
    return True


@_jit
def cholesky_solve_banded(chol: Array, b: int, rhs: Array) -> None:
    """:func:`cholesky_solve` for any half-bandwidth ``b``.

    The right-hand sides advance together, and each row multiplies by the reciprocal of its
    pivot: a division (~15 cycles) would sit in the substitution's chain from row to row, the
    reciprocal is computed off it (measured: 3× faster at N = 6,000 with 3 right-hand sides)."""
    n = chol.shape[0]
    cols = rhs.shape[1]
    for i in range(n):
        scale = 1.0 / chol[i, b]
        for j in range(cols):
            s = rhs[i, j]
            for k in range(max(0, i - b), i):
                s -= chol[i, k - i + b] * rhs[k, j]
            rhs[i, j] = _flushed(s * scale)
    for i in range(n - 1, -1, -1):
        scale = 1.0 / chol[i, b]
        for j in range(cols):
            s = rhs[i, j]
            for r in range(i + 1, min(i + b, n - 1) + 1):
                s -= chol[r, i - r + b] * rhs[r, j]
            rhs[i, j] = _flushed(s * scale)


@_jit
def cholesky_factor_tridiagonal(m: Array, shift: float, chol: Array) -> bool:
    """:func:`cholesky_factor` for b = 1 (the position system of successor links), the same
    operations in the same order as :func:`cholesky_factor_banded`, to the bit, without its
    index arithmetic and inner loops of one or no iteration."""
    n = m.shape[0]
    below = 0.0  # L[j, j − 1]
    for j in range(n):
        s = 0.5 * (m[j, 1] + m[j, 1]) + shift
        if j > 0:
            s -= below * below
        if not s > 0.0 or not np.isfinite(s):
            return False
        pivot = np.sqrt(s)
        chol[j, 1] = pivot
        if j + 1 < n:
            below = _flushed(0.5 * (m[j + 1, 0] + m[j, 2]) / pivot)
            chol[j + 1, 0] = below
    return True


@_jit
def cholesky_solve_tridiagonal(chol: Array, rhs: Array) -> None:
    """:func:`cholesky_solve` for b = 1, to the bit."""
    n = chol.shape[0]
    cols = rhs.shape[1]
    for i in range(n):
        scale = 1.0 / chol[i, 1]
        for j in range(cols):
            s = rhs[i, j]
            if i > 0:
                s -= chol[i, 0] * rhs[i - 1, j]
            rhs[i, j] = _flushed(s * scale)
    for i in range(n - 1, -1, -1):
        scale = 1.0 / chol[i, 1]
        for j in range(cols):
            s = rhs[i, j]
            if i + 1 < n:
                s -= chol[i + 1, 0] * rhs[i + 1, j]
            rhs[i, j] = _flushed(s * scale)


@_jit
def largest_diagonal(m: Array, b: int) -> float:
    """max |M_ii| of the band matrix ``m``."""
    largest = 0.0
    for i in range(m.shape[0]):
        largest = max(largest, abs(m[i, b]))
    return largest


# -- block band matrices: 3×3 blocks ------------------------------------------------------------
# The Newton systems of the direct solve are block band matrices of 3×3 blocks (one block per pair
# of samples a link joins). Storage: an (n, 2R + 1, 3, 3) array ``B`` with block (i, j) at
# ``B[i, j − i + R]``, |j − i| ≤ R (the block half-bandwidth, the links' reach). Elimination
# block by block does the arithmetic of the scalar routines above in fixed-size 3×3 operations
# that LLVM unrolls, instead of scalar loops a few iterations long: ~5× fewer operations for LU
# (no fill-in without pivoting) and none of the index arithmetic per element.


@_jit
def _inverse3(a: Array, out: Array) -> bool:
    """``out = a⁻¹`` for a 3×3 ``a`` by cofactors; False when ``a`` is numerically singular
    (|det| ≤ 10⁻¹³·‖a‖³, or not finite)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    scale = 0.0
    for r in range(3):
        for c in range(3):
            scale = max(scale, abs(a[r, c]))
    if not abs(det) > 1e-13 * scale * scale * scale or not np.isfinite(det):
        return False
    inv = 1.0 / det
    out[0, 0] = c00 * inv
    out[1, 0] = c01 * inv
    out[2, 0] = c02 * inv
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * inv
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * inv
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * inv
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * inv
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * inv
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * inv
    return True


@_jit
def _matmul3(a: Array, b: Array, out: Array) -> None:
    """``out = a·b`` for 3×3 blocks (``out`` distinct from both)."""
    for r in range(3):
        for c in range(3):
            out[r, c] = (a[r, 0] * b[0, c] + a[r, 1] * b[1, c]) + a[r, 2] * b[2, c]


@_jit
def _subtract_product3(acc: Array, a: Array, b: Array) -> None:
    """``acc −= a·b`` for 3×3 blocks."""
    for r in range(3):
        for c in range(3):
            product = (a[r, 0] * b[0, c] + a[r, 1] * b[1, c]) + a[r, 2] * b[2, c]
            acc[r, c] = _flushed(acc[r, c] - product)


@_jit
def block_lu_factor(blocks: Array, inverses: Array) -> bool:
    """Block LU without pivoting of the block band matrix ``blocks`` in place.

    On return the blocks below the diagonal hold L's multipliers, those above U, and
    ``inverses[i]`` the inverse of U's diagonal block i. False when a diagonal block turns
    numerically singular (:func:`_inverse3`): a matrix that needs pivoting between samples (then
    :func:`lu_factor` of its scalar storage), or a singular one.
    """
    if blocks.shape[1] == 3:
        return block_lu_factor_tridiagonal(blocks, inverses)
    return block_lu_factor_banded(blocks, inverses)


@_jit
def block_lu_factor_banded(blocks: Array, inverses: Array) -> bool:
    """:func:`block_lu_factor` for any block half-bandwidth."""
    n, width = blocks.shape[0], blocks.shape[1]
    reach = width // 2
    scratch = np.empty((3, 3))
    for k in range(n):
        if not _inverse3(blocks[k, reach], inverses[k]):
            return False
        for i in range(k + 1, min(k + reach, n - 1) + 1):
            multiplier = blocks[i, k - i + reach]
            _matmul3(multiplier, inverses[k], scratch)
            for r in range(3):
                for c in range(3):
                    scratch[r, c] = multiplier[r, c] = _flushed(scratch[r, c])
            for j in range(k + 1, min(k + reach, n - 1) + 1):
                _subtract_product3(blocks[i, j - i + reach], scratch, blocks[k, j - k + reach])
    return True


@_jit
def block_lu_factor_tridiagonal(blocks: Array, inverses: Array) -> bool:
    """:func:`block_lu_factor` of a block tridiagonal matrix (reach 1: the successor links), the
    same operations in the same order as :func:`block_lu_factor_banded`, to the bit, written out
    on scalars: the general loops over views of 3×3 blocks cost ~130 ns per block row, this
    ~65 ns (n = 1,000: 131 → 66 µs, the largest piece of the rotation phase's Newton step)."""
    n = blocks.shape[0]
    for k in range(n):
        if not _inverse3(blocks[k, 1], inverses[k]):
            return False
        if k + 1 == n:
            break
        inv, m, u, acc = inverses[k], blocks[k + 1, 0], blocks[k, 2], blocks[k + 1, 1]
        # m ← m·inv (flushed): L's multiplier; then acc −= m·u: the next diagonal block.
        s00 = _flushed((m[0, 0] * inv[0, 0] + m[0, 1] * inv[1, 0]) + m[0, 2] * inv[2, 0])
        s01 = _flushed((m[0, 0] * inv[0, 1] + m[0, 1] * inv[1, 1]) + m[0, 2] * inv[2, 1])
        s02 = _flushed((m[0, 0] * inv[0, 2] + m[0, 1] * inv[1, 2]) + m[0, 2] * inv[2, 2])
        s10 = _flushed((m[1, 0] * inv[0, 0] + m[1, 1] * inv[1, 0]) + m[1, 2] * inv[2, 0])
        s11 = _flushed((m[1, 0] * inv[0, 1] + m[1, 1] * inv[1, 1]) + m[1, 2] * inv[2, 1])
        s12 = _flushed((m[1, 0] * inv[0, 2] + m[1, 1] * inv[1, 2]) + m[1, 2] * inv[2, 2])
        s20 = _flushed((m[2, 0] * inv[0, 0] + m[2, 1] * inv[1, 0]) + m[2, 2] * inv[2, 0])
        s21 = _flushed((m[2, 0] * inv[0, 1] + m[2, 1] * inv[1, 1]) + m[2, 2] * inv[2, 1])
        s22 = _flushed((m[2, 0] * inv[0, 2] + m[2, 1] * inv[1, 2]) + m[2, 2] * inv[2, 2])
        m[0, 0], m[0, 1], m[0, 2] = s00, s01, s02
        m[1, 0], m[1, 1], m[1, 2] = s10, s11, s12
        m[2, 0], m[2, 1], m[2, 2] = s20, s21, s22
        for c in range(3):
            u0, u1, u2 = u[0, c], u[1, c], u[2, c]
            acc[0, c] = _flushed(acc[0, c] - ((s00 * u0 + s01 * u1) + s02 * u2))
            acc[1, c] = _flushed(acc[1, c] - ((s10 * u0 + s11 * u1) + s12 * u2))
            acc[2, c] = _flushed(acc[2, c] - ((s20 * u0 + s21 * u1) + s22 * u2))
    return True


@_jit
def block_lu_solve(blocks: Array, inverses: Array, rhs: Array) -> None:
    """Solve ``A·x = rhs`` in place (rhs (n, 3)) with the factors of :func:`block_lu_factor`."""
    n, width = blocks.shape[0], blocks.shape[1]
    reach = width // 2
    y = np.empty(3)
    for i in range(n):
        for k in range(max(0, i - reach), i):
            mult = blocks[i, k - i + reach]
            for r in range(3):
                product = (mult[r, 0] * rhs[k, 0] + mult[r, 1] * rhs[k, 1]) + mult[r, 2] * rhs[k, 2]
                rhs[i, r] = _flushed(rhs[i, r] - product)
    for i in range(n - 1, -1, -1):
        for r in range(3):
            y[r] = rhs[i, r]
        for j in range(i + 1, min(i + reach, n - 1) + 1):
            u = blocks[i, j - i + reach]
            for r in range(3):
                y[r] -= (u[r, 0] * rhs[j, 0] + u[r, 1] * rhs[j, 1]) + u[r, 2] * rhs[j, 2]
        inv = inverses[i]
        for r in range(3):
            rhs[i, r] = _flushed((inv[r, 0] * y[0] + inv[r, 1] * y[1]) + inv[r, 2] * y[2])


@_jit
def block_cholesky_factor(blocks: Array, shift: float, chol: Array) -> bool:
    """Block Cholesky factor of ``(B + Bᵀ)/2 + shift·I`` for the block band matrix ``blocks``
    (read only); ``chol`` (n, R + 1, 3, 3) receives L with block (i, j ≤ i) at
    ``chol[i, j − i + R]``, its diagonal blocks lower triangular. False when the matrix is not
    positive definite (a pivot ≤ 0 or not finite): the test of a minimum."""
    n, width = blocks.shape[0], blocks.shape[1]
    reach = width // 2
    x = np.empty((3, 3))
    for j in range(n):
        for i in range(j, min(j + reach, n - 1) + 1):
            # The symmetric part at block (i, j): (B_ij + B_jiᵀ)/2.
            bij, bji = blocks[i, j - i + reach], blocks[j, i - j + reach]
            for r in range(3):
                for c in range(3):
                    x[r, c] = 0.5 * (bij[r, c] + bji[c, r])
            for k in range(max(0, i - reach), j):
                lik, ljk = chol[i, k - i + reach], chol[j, k - j + reach]
                for r in range(3):
                    for c in range(3):
                        x[r, c] -= (lik[r, 0] * ljk[c, 0] + lik[r, 1] * ljk[c, 1]) + lik[
                            r, 2
                        ] * ljk[c, 2]
            out = chol[i, j - i + reach]
            if i == j:
                # 3×3 Cholesky of x + shift·I.
                for c in range(3):
                    s = x[c, c] + shift
                    for k in range(c):
                        s -= out[c, k] * out[c, k]
                    if not s > 0.0 or not np.isfinite(s):
                        return False
                    out[c, c] = np.sqrt(s)
                    for r in range(c + 1, 3):
                        t = x[r, c]
                        for k in range(c):
                            t -= out[r, k] * out[c, k]
                        out[r, c] = _flushed(t / out[c, c])
                    for r in range(c):
                        out[r, c] = 0.0
            else:
                # L_ij = x·L_jj⁻ᵀ: solve L_ij·L_jjᵀ = x row by row.
                ljj = chol[j, reach]
                for r in range(3):
                    for c in range(3):
                        t = x[r, c]
                        for k in range(c):
                            t -= out[r, k] * ljj[c, k]
                        out[r, c] = _flushed(t / ljj[c, c])
    return True


@_jit
def block_cholesky_solve(chol: Array, rhs: Array) -> None:
    """Solve ``L·Lᵀ·x = rhs`` in place (rhs (n, 3)) with :func:`block_cholesky_factor`'s L."""
    n = chol.shape[0]
    reach = chol.shape[1] - 1
    for i in range(n):
        for k in range(max(0, i - reach), i):
            lik = chol[i, k - i + reach]
            for r in range(3):
                product = (lik[r, 0] * rhs[k, 0] + lik[r, 1] * rhs[k, 1]) + lik[r, 2] * rhs[k, 2]
                rhs[i, r] = _flushed(rhs[i, r] - product)
        lii = chol[i, reach]
        for r in range(3):
            t = rhs[i, r]
            for k in range(r):
                t -= lii[r, k] * rhs[i, k]
            rhs[i, r] = _flushed(t * (1.0 / lii[r, r]))  # off the chain: see cholesky_solve
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, min(i + reach, n - 1) + 1):
            lji = chol[j, i - j + reach]
            for r in range(3):
                product = (lji[0, r] * rhs[j, 0] + lji[1, r] * rhs[j, 1]) + lji[2, r] * rhs[j, 2]
                rhs[i, r] = _flushed(rhs[i, r] - product)
        lii = chol[i, reach]
        for r in range(2, -1, -1):
            t = rhs[i, r]
            for k in range(r + 1, 3):
                t -= lii[k, r] * rhs[i, k]
            rhs[i, r] = _flushed(t * (1.0 / lii[r, r]))  # off the chain: see cholesky_solve


@_jit
def block_largest_diagonal(blocks: Array) -> float:
    """max |M_ii| over the scalar diagonal of the block band matrix ``blocks``."""
    reach = blocks.shape[1] // 2
    largest = 0.0
    for i in range(blocks.shape[0]):
        for c in range(3):
            largest = max(largest, abs(blocks[i, reach, c, c]))
    return largest


@_jit
def block_is_symmetric(blocks: Array, rtol: float) -> bool:
    """Whether every |M_rc − M_cr| ≤ rtol·max(max|M_ii|, 1) (then Cholesky may replace LU)."""
    limit = rtol * max(block_largest_diagonal(blocks), 1.0)
    n, width = blocks.shape[0], blocks.shape[1]
    reach = width // 2
    for i in range(n):
        for j in range(i, min(i + reach, n - 1) + 1):
            bij, bji = blocks[i, j - i + reach], blocks[j, i - j + reach]
            for r in range(3):
                for c in range(3):
                    if abs(bij[r, c] - bji[c, r]) > limit:
                        return False
    return True
