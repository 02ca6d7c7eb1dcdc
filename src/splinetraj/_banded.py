"""Symmetric positive definite banded solve, compiled (numba): ``A x = b`` by LDLᵀ.

Why not LAPACK. ``dpbsv`` (what ``scipy.linalg.solveh_banded`` calls) is the
reference and the tests check this kernel against it. For the narrow bands of
this library (half-bandwidth 1..9: ``2 (m-1) - 1`` for the knot-derivative
system of an order-m trigonometric spline) its unblocked factorisation makes two
BLAS calls per row, and the call overhead dominates: ``python
benchmarks/bench_trig.py --timing-only`` times both on one band (40-75 ns per row for
``dpbsv`` at half-bandwidths 1-5 against 12-20 ns for this kernel, whose loops are
unrolled for the bands of orders 3 and 4; 138 against 69 ns at 9). There is no
block-tridiagonal or small-band SPD solver in numpy or scipy that avoids it.

Numerics. LDLᵀ without pivoting is Cholesky without the square roots: for a
symmetric positive definite matrix it is backward stable with the same bound
(no pivoting is needed, the pivots are the squares of Cholesky's diagonal). A
pivot that is not positive and finite means the matrix is not (numerically)
positive definite; the kernel stops there and reports the row, like LAPACK's
``info``.

Storage. ``ab[j, d] = A[j + d, j]`` for ``d = 0..bw`` (LAPACK's lower band
storage, transposed so that each column's band is one contiguous row of ``ab``);
entries past the end of the matrix are ignored.
"""

from __future__ import annotations

import numpy as np

from ._compiled import inline, kernel

__all__ = ["spd_band_solve"]


@inline
def _eliminate(ab, rhs, j, lim):  # pragma: no cover - compiled
    """Pivot row j: store ``L[j+a, j]`` in ``ab[j, a]``, update the trailing band and the
    right-hand side (forward substitution fused in). ``lim`` = rows below j in the band."""
    inv = 1.0 / ab[j, 0]
    nj = rhs.shape[1]
    for a in range(1, lim + 1):
        f = ab[j, a] * inv
        for c in range(a, lim + 1):
            ab[j + a, c - a] -= f * ab[j, c]
        ab[j, a] = f
        for k in range(nj):
            rhs[j + a, k] -= f * rhs[j, k]


@inline
def _solve_band(ab, rhs, bw):  # pragma: no cover - compiled
    """The whole solve for half-bandwidth `bw` (a constant after inlining, so that the
    loops of `_eliminate` unroll). Returns 0, or the 1-based row of a bad pivot."""
    size = ab.shape[0]
    nj = rhs.shape[1]
    body = max(size - bw, 0)
    for j in range(body):
        d = ab[j, 0]
        if not (d > 0.0 and d < np.inf):
            return j + 1
        _eliminate(ab, rhs, j, bw)
    for j in range(body, size):
        d = ab[j, 0]
        if not (d > 0.0 and d < np.inf):
            return j + 1
        _eliminate(ab, rhs, j, size - 1 - j)
    for j in range(size - 1, -1, -1):  # x = L^-T (D^-1 z)
        inv = 1.0 / ab[j, 0]
        lim = min(bw, size - 1 - j)
        for k in range(nj):
            acc = rhs[j, k] * inv
            for a in range(1, lim + 1):
                acc -= ab[j, a] * rhs[j + a, k]
            rhs[j, k] = acc
    return 0


@kernel("i8(f8[:, ::1], f8[:, ::1])")
def _solve_bw5(ab, rhs):  # pragma: no cover - compiled
    return _solve_band(ab, rhs, 5)


@kernel("i8(f8[:, ::1], f8[:, ::1])")
def _solve_bw3(ab, rhs):  # pragma: no cover - compiled
    return _solve_band(ab, rhs, 3)


@kernel("i8(f8[:, ::1], f8[:, ::1])")
def _solve_any(ab, rhs):  # pragma: no cover - compiled
    return _solve_band(ab, rhs, ab.shape[1] - 1)


#: Copies with the half-bandwidth a compile-time constant (their loops unroll: 2-3x
#: faster) for the bands of orders 4 and 3 (bw = 2m - 3); separate functions, so that
#: only the copy a program uses is compiled.
_BY_BANDWIDTH = {5: _solve_bw5, 3: _solve_bw3}


def spd_band_solve(ab: np.ndarray, rhs: np.ndarray) -> int:
    """Solve ``A X = B`` in place for SPD banded ``A``.

    Parameters
    ----------
    ab : (size, bw + 1) float64, C-contiguous
        ``ab[j, d] = A[j + d, j]``; overwritten by the factor (``ab[j, 0]`` the pivot
        ``D[j]``, ``ab[j, d]`` = ``L[j + d, j]``).
    rhs : (size, n_rhs) float64, C-contiguous
        ``B``, overwritten by ``X``.

    Returns
    -------
    int
        0 on success; otherwise the 1-based row whose pivot was not positive and
        finite (``A`` is not numerically positive definite; `rhs` is then partial).
    """
    return int(_BY_BANDWIDTH.get(ab.shape[1] - 1, _solve_any)(ab, rhs))
