"""The compiled band factorisations solve what a dense solve solves, for any bandwidth."""

from __future__ import annotations

import numpy as np
import pytest

from shared.engine.band import (
    block_cholesky_factor,
    block_cholesky_solve,
    block_is_symmetric,
    block_lu_factor,
    block_lu_solve,
    cholesky_factor,
    cholesky_solve,
    lu_factor,
    lu_solve,
    storage_width,
)


def _band(dense: np.ndarray, b: int) -> np.ndarray:
    """Band storage of ``dense`` (half-bandwidth ``b``; the fill-in columns zero)."""
    n = dense.shape[0]
    m = np.zeros((n, storage_width(b)))
    for r in range(n):
        for c in range(max(0, r - b), min(n, r + b + 1)):
            m[r, c - r + b] = dense[r, c]
    return m


def _random_band(n: int, b: int, rng: np.random.Generator) -> np.ndarray:
    dense = rng.normal(size=(n, n))
    rows, cols = np.indices((n, n))
    dense[np.abs(rows - cols) > b] = 0.0
    return dense


@pytest.mark.parametrize("b", [1, 5, 8])
def test_lu_with_pivoting_solves_a_general_band_system(b: int) -> None:
    rng = np.random.default_rng(b)
    dense = _random_band(40, b, rng)
    dense[np.arange(40), np.arange(40)] *= 1e-3  # small diagonal: pivoting is needed
    rhs = rng.normal(size=(40, 3))
    m = _band(dense, b)
    pivots, lower = np.empty(40, dtype=np.intp), np.empty((40, b))
    assert lu_factor(m, b, pivots, lower)
    x = rhs.copy()
    lu_solve(m, b, pivots, lower, x)
    np.testing.assert_allclose(x, np.linalg.solve(dense, rhs), rtol=1e-9, atol=1e-9)


def test_lu_reports_a_singular_matrix() -> None:
    dense = np.diag([1.0, 2.0, 0.0, 3.0])
    m = _band(dense, 1)
    assert not lu_factor(m, 1, np.empty(4, dtype=np.intp), np.empty((4, 1)))


@pytest.mark.parametrize("b", [1, 5, 8])
def test_cholesky_solves_the_symmetric_part_and_tells_a_minimum(b: int) -> None:
    rng = np.random.default_rng(10 + b)
    general = _random_band(30, b, rng)
    spd = general @ general.T  # bandwidth 2b
    spd += 30.0 * np.eye(30)
    spd += np.triu(_random_band(30, 2 * b, rng), 1) * 0.1  # antisymmetric noise is ignored...
    symmetric = 0.5 * (spd + spd.T)
    m = _band(spd, 2 * b)
    chol = np.empty((30, 2 * b + 1))
    assert cholesky_factor(m, 2 * b, 0.0, chol)
    rhs = rng.normal(size=(30, 2))
    x = rhs.copy()
    cholesky_solve(chol, 2 * b, x)
    np.testing.assert_allclose(x, np.linalg.solve(symmetric, rhs), rtol=1e-9, atol=1e-12)
    # ... and an indefinite matrix fails, unless shifted past its smallest eigenvalue.
    indefinite = _band(symmetric - 1.01 * np.linalg.eigvalsh(symmetric)[0] * np.eye(30), 2 * b)
    assert not cholesky_factor(indefinite, 2 * b, 0.0, chol)
    assert cholesky_factor(indefinite, 2 * b, 0.02 * np.linalg.eigvalsh(symmetric)[0] + 1.0, chol)


def _blocks(dense: np.ndarray, reach: int) -> np.ndarray:
    """Block band storage (3×3 blocks, block half-bandwidth ``reach``) of ``dense``."""
    n = dense.shape[0] // 3
    out = np.zeros((n, 2 * reach + 1, 3, 3))
    for i in range(n):
        for j in range(max(0, i - reach), min(n, i + reach + 1)):
            out[i, j - i + reach] = dense[3 * i : 3 * i + 3, 3 * j : 3 * j + 3]
    return out


@pytest.mark.parametrize("reach", [1, 2])
def test_block_lu_solves_a_diagonally_heavy_block_system(reach: int) -> None:
    rng = np.random.default_rng(20 + reach)
    dense = _random_band(45, 3 * reach + 2, rng)
    rows, cols = np.indices(dense.shape)
    dense[np.abs(rows // 3 - cols // 3) > reach] = 0.0
    dense += 6.0 * np.eye(45)
    blocks = _blocks(dense, reach)
    assert not block_is_symmetric(blocks, 1e-14)
    inverses = np.empty((15, 3, 3))
    assert block_lu_factor(blocks, inverses)
    rhs = rng.normal(size=(15, 3))
    x = rhs.copy()
    block_lu_solve(blocks, inverses, x)
    np.testing.assert_allclose(x.reshape(-1), np.linalg.solve(dense, rhs.reshape(-1)), atol=1e-10)


def test_block_lu_reports_a_singular_diagonal_block() -> None:
    dense = np.eye(6)
    dense[1, 1] = 0.0
    assert not block_lu_factor(_blocks(dense, 1), np.empty((2, 3, 3)))


@pytest.mark.parametrize("reach", [1, 2])
def test_block_cholesky_solves_the_symmetric_part(reach: int) -> None:
    rng = np.random.default_rng(30 + reach)
    general = _random_band(45, 3 * reach + 2, rng)
    rows, cols = np.indices(general.shape)
    general[np.abs(rows // 3 - cols // 3) > reach] = 0.0
    spd = general + general.T + 30.0 * np.eye(45)
    skew = np.triu(general, 1) - np.triu(general, 1).T
    blocks = _blocks(spd + 0.1 * skew, reach)
    chol = np.empty((15, reach + 1, 3, 3))
    assert block_cholesky_factor(blocks, 0.0, chol)
    rhs = rng.normal(size=(15, 3))
    x = rhs.copy()
    block_cholesky_solve(chol, x)
    np.testing.assert_allclose(x.reshape(-1), np.linalg.solve(spd, rhs.reshape(-1)), atol=1e-10)
    lowest = np.linalg.eigvalsh(spd)[0]
    indefinite = _blocks(spd - 1.01 * lowest * np.eye(45), reach)
    assert block_is_symmetric(indefinite, 1e-14)
    assert not block_cholesky_factor(indefinite, 0.0, chol)
    assert block_cholesky_factor(indefinite, 0.02 * lowest, chol)


@pytest.mark.parametrize("seed", range(3))
def test_the_tridiagonal_block_lu_is_the_banded_one_to_the_bit(seed: int) -> None:
    # The reach-1 factorisation written out on scalars must do the general one's operations in
    # its order: the compiled and NumPy solves are compared to 1e-9 on top of it.
    from shared.engine.band import block_lu_factor_banded, block_lu_factor_tridiagonal

    rng = np.random.default_rng(40 + seed)
    dense = _random_band(60, 5, rng)
    rows, cols = np.indices(dense.shape)
    dense[np.abs(rows // 3 - cols // 3) > 1] = 0.0
    dense += 4.0 * np.eye(60)
    dense[3:6, 0:3] *= 1e-110  # a multiplier below the flushing threshold: flushed alike
    banded, tridiagonal = _blocks(dense, 1), _blocks(dense, 1)
    inv_banded, inv_tridiagonal = np.empty((20, 3, 3)), np.empty((20, 3, 3))
    assert block_lu_factor_banded(banded, inv_banded)
    assert block_lu_factor_tridiagonal(tridiagonal, inv_tridiagonal)
    assert banded.tobytes() == tridiagonal.tobytes()
    assert inv_banded.tobytes() == inv_tridiagonal.tobytes()
    singular = _blocks(np.eye(6) - np.diag([0, 1, 0, 0, 0, 0]), 1)
    assert not block_lu_factor_tridiagonal(singular, np.empty((2, 3, 3)))


@pytest.mark.parametrize("seed", range(3))
def test_the_tridiagonal_cholesky_is_the_banded_one_to_the_bit(seed: int) -> None:
    # b = 1 (the position system of successor links) written out: the same operations in the
    # same order as the general band loops.
    from shared.engine.band import (
        cholesky_factor_banded,
        cholesky_factor_tridiagonal,
        cholesky_solve_banded,
        cholesky_solve_tridiagonal,
    )

    rng = np.random.default_rng(70 + seed)
    dense = _random_band(50, 1, rng)
    dense = dense + dense.T + 10.0 * np.eye(50)
    dense[7, 6] *= 1e-110  # a factor entry below the flushing threshold: flushed alike (the
    dense[6, 7] *= 1e-110  # factor reads the symmetric part: both triangles)
    m = _band(dense, 1)
    banded, tridiagonal = np.zeros((50, 2)), np.zeros((50, 2))  # L[0, −1] is never written
    assert cholesky_factor_banded(m, 1, 0.25, banded)
    assert cholesky_factor_tridiagonal(m, 0.25, tridiagonal)
    assert banded.tobytes() == tridiagonal.tobytes()
    rhs = rng.normal(size=(50, 3))
    x_banded, x_tridiagonal = rhs.copy(), rhs.copy()
    cholesky_solve_banded(banded, 1, x_banded)
    cholesky_solve_tridiagonal(tridiagonal, x_tridiagonal)
    assert x_banded.tobytes() == x_tridiagonal.tobytes()
    symmetric = 0.5 * (dense + dense.T) + 0.25 * np.eye(50)  # what the factor factors
    np.testing.assert_allclose(x_banded, np.linalg.solve(symmetric, rhs), rtol=1e-9)
    indefinite = _band(dense - 30.0 * np.eye(50), 1)
    assert not cholesky_factor_tridiagonal(indefinite, 0.0, tridiagonal)
