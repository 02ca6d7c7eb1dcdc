"""Tests of the compiled SPD banded solver (splinetraj._banded.spd_band_solve).

Oracle: LAPACK's banded Cholesky through ``scipy.linalg.solveh_banded`` and a
dense ``numpy.linalg.solve``; the residual of the solution; detection of
matrices that are not positive definite (the row, like LAPACK's ``info``).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solveh_banded

from splinetraj._banded import spd_band_solve


def _random_spd_band(rng, size, bw, spread=1.0):
    """Lower band ``ab`` (size, bw+1) of a random SPD matrix: B B^T + diag, banded.

    ``spread`` scales rows and columns by 10**U(-spread, spread) (a badly scaled but
    well-defined SPD matrix)."""
    dense = np.zeros((size, size))
    half = (bw + 1) // 2
    for i in range(size):  # B lower-banded with half-bandwidth `half`, so B B^T has <= bw
        for j in range(max(0, i - half), i + 1):
            dense[i, j] = rng.standard_normal()
    a = dense @ dense.T + 0.1 * np.eye(size)
    for i in range(size):
        for j in range(size):
            if abs(i - j) > bw:
                a[i, j] = 0.0
    a = a + np.eye(size) * max(0.0, -np.linalg.eigvalsh(a).min() + 0.1)
    d = 10.0 ** rng.uniform(-spread, spread, size)
    a = d[:, None] * a * d[None, :]
    ab = np.zeros((size, bw + 1))
    for j in range(size):
        for k in range(bw + 1):
            if j + k < size:
                ab[j, k] = a[j + k, j]
    return ab, a


@pytest.mark.parametrize("bw", [1, 2, 3, 4, 5, 7, 9, 11])
@pytest.mark.parametrize("size", [1, 2, 3, 6, 10, 40])
@pytest.mark.parametrize("n_rhs", [1, 3])
def test_matches_lapack_and_dense(bw, size, n_rhs):
    rng = np.random.default_rng(1000 * bw + 10 * size + n_rhs)
    ab, dense = _random_spd_band(rng, size, bw)
    b = rng.standard_normal((size, n_rhs))
    x = b.copy()
    assert spd_band_solve(ab.copy(), x) == 0
    ref = np.linalg.solve(dense, b)
    scale = np.abs(ref).max()
    if size > bw:  # scipy's wrapper wants the band no wider than the matrix
        lapack = solveh_banded(ab.T.copy(), b, lower=True)
        np.testing.assert_allclose(x, lapack, rtol=0,
                                   atol=1e-13 * scale * np.linalg.cond(dense))
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-13 * scale * np.linalg.cond(dense))
    # backward error: the residual is at rounding level of |A| |x|
    resid = np.abs(dense @ x - b).max()
    assert resid <= 1e-13 * (np.abs(dense) @ np.abs(x) + np.abs(b)).max()


def test_factor_is_ldlt():
    """``ab`` holds D on column 0 and L below the diagonal: L D L^T rebuilds A."""
    rng = np.random.default_rng(7)
    size, bw = 12, 3
    ab, dense = _random_spd_band(rng, size, bw)
    fac = ab.copy()
    assert spd_band_solve(fac, np.zeros((size, 1))) == 0
    low = np.eye(size)
    for j in range(size):
        for k in range(1, bw + 1):
            if j + k < size:
                low[j + k, j] = fac[j, k]
    rebuilt = low @ np.diag(fac[:, 0]) @ low.T
    np.testing.assert_allclose(rebuilt, dense, rtol=0, atol=1e-13 * np.abs(dense).max())
    assert (fac[:, 0] > 0).all()


def test_badly_scaled_rows():
    """Rows scaled over 1e-4..1e4: the scaling-invariant LDL^T still solves to rounding."""
    rng = np.random.default_rng(3)
    ab, dense = _random_spd_band(rng, 30, 5, spread=4.0)
    b = dense @ rng.standard_normal((30, 2))
    x = b.copy()
    assert spd_band_solve(ab.copy(), x) == 0
    resid = np.abs(dense @ x - b)
    assert (resid <= 1e-12 * (np.abs(dense) @ np.abs(x) + np.abs(b))).all()


@pytest.mark.parametrize("bad_row", [0, 4, 9])
def test_not_positive_definite_reports_the_row(bad_row):
    """A matrix with a negative eigen-direction fails at the first non-positive pivot."""
    size, bw = 10, 2
    ab = np.zeros((size, bw + 1))
    ab[:, 0] = 4.0
    ab[:-1, 1] = 1.0
    ab[bad_row, 0] = -1.0  # a diagonal entry below zero: that pivot is negative
    x = np.ones((size, 1))
    assert spd_band_solve(ab, x) == bad_row + 1


def test_non_finite_pivot_reports_the_row():
    ab = np.zeros((5, 2))
    ab[:, 0] = 2.0
    ab[2, 0] = np.nan
    assert spd_band_solve(ab, np.ones((5, 1))) == 3
    ab[2, 0] = np.inf
    assert spd_band_solve(ab, np.ones((5, 1))) == 3


def test_singular_matrix_is_reported():
    """[[1, 1], [1, 1]] is positive semidefinite but singular: the second pivot is 0."""
    ab = np.array([[1.0, 1.0], [1.0, 0.0]])
    assert spd_band_solve(ab, np.ones((2, 1))) == 2


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    size=st.integers(1, 60),
    bw=st.integers(1, 9),
    n_rhs=st.integers(1, 4),
)
def test_property_solves_random_spd_bands(seed, size, bw, n_rhs):
    rng = np.random.default_rng(seed)
    ab, dense = _random_spd_band(rng, size, bw, spread=1.0)
    b = rng.standard_normal((size, n_rhs))
    x = b.copy()
    assert spd_band_solve(ab.copy(), x) == 0
    resid = np.abs(dense @ x - b).max()
    assert resid <= 1e-12 * (np.abs(dense) @ np.abs(x) + np.abs(b)).max()
