"""The compiled band factorisations solve what a dense solve solves, for any bandwidth."""

from __future__ import annotations

import numpy as np
import pytest

from shared.engine.band import (
    cholesky_factor,
    cholesky_solve,
    is_symmetric,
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
    assert not is_symmetric(m, 2 * b, 1e-14)
    chol = np.empty((30, 2 * b + 1))
    assert cholesky_factor(m, 2 * b, 0.0, chol)
    rhs = rng.normal(size=(30, 2))
    x = rhs.copy()
    cholesky_solve(chol, 2 * b, x)
    np.testing.assert_allclose(x, np.linalg.solve(symmetric, rhs), rtol=1e-9, atol=1e-12)
    # ... and an indefinite matrix fails, unless shifted past its smallest eigenvalue.
    indefinite = _band(symmetric - 1.01 * np.linalg.eigvalsh(symmetric)[0] * np.eye(30), 2 * b)
    assert is_symmetric(indefinite, 2 * b, 1e-14)
    assert not cholesky_factor(indefinite, 2 * b, 0.0, chol)
    assert cholesky_factor(indefinite, 2 * b, 0.02 * np.linalg.eigvalsh(symmetric)[0] + 1.0, chol)
