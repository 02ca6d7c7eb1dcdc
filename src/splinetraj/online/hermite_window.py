"""The online window of algebraic Hermite segments (``replace_via_point(method='quintic')``).

Two polynomial segments of degree ``2m - 1`` over the window, fixed by the
derivatives ``0..m-1`` at the window ends and at the new knot; the knot's free
derivatives minimise the squared jerk. Everything is a product of constant tensors
with powers of the two interval lengths (:class:`_WindowTensors`), evaluated in one
compiled call (``splinetraj._kernels.hermite_window``).
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache

import numpy as np
from numpy.typing import NDArray

from .._hermite import hermite_inverse_exact, hermite_unit
from .._kernels import hermite_window
from ..exceptions import ReplanError
from ..segments import PolynomialBlock

__all__ = ["polynomial_window"]

FloatArray = NDArray[np.float64]


def _hermite_gram(m: int) -> list[list[Fraction]]:
    """``G[a, b] = int_0^1 B_a'''(s) B_b'''(s) ds`` for the Hermite basis ``B`` of
    degree 2m-1 on ``[0, 1]`` (data: derivatives 0..m-1 at s=0, then at s=1), exact."""
    size = 2 * m
    inv = hermite_inverse_exact(m)  # ascending coefficients = inv @ data

    def p3(p: int) -> int:
        return p * (p - 1) * (p - 2)

    mono = [
        [
            Fraction(p3(p) * p3(q), p + q - 5) if p >= 3 and q >= 3 else Fraction(0)
            for q in range(size)
        ]
        for p in range(size)
    ]
    return [
        [
            sum(
                (inv[p][i] * mono[p][q] * inv[q][j] for p in range(size) for q in range(size)),
                Fraction(0),
            )
            for j in range(size)
        ]
        for i in range(size)
    ]


class _WindowTensors:
    """The two-segment Hermite window as constant tensors acting on the vector of
    powers ``[h1**e for e in E] + [h2**e for e in E]``.

    With ``z = [L_0..L_{m-1}, q, R_0..R_{m-1}]`` (known data, real-time derivatives)
    and the unknown knot derivatives ``d_1..d_{m-1}``:

    * the squared jerk of a Hermite segment of length h is
      ``sum_ab G[a, b] h**(r_a + r_b - 5) x_a x_b`` (``r_a``: derivative order of
      datum a, ``G`` exact), so the normal equations ``H d = -M z`` have entries
      that are monomials in h1 and h2 (sums of two where the segments share data);
    * coefficient p of a segment is ``sum_col C[p, col] h**(r_col - p) x_col``.

    So one matrix-vector product ``table @ powers`` gives H, M and both segments'
    coefficient maps: no per-call Python loops over entries.
    """

    def __init__(self, m: int) -> None:
        size = 2 * m
        g = [[float(x) for x in row] for row in _hermite_gram(m)]
        coef = hermite_unit(m)[0]
        expo = list(range(-(size - 1), m))
        e0 = expo[0]
        ne = len(expo)
        nu = m - 1
        th = np.zeros((nu, nu, 2 * ne))
        tm = np.zeros((nu, size + 1, 2 * ne))
        ta = np.zeros((2, size, 3 * m, 2 * ne))
        tf = np.zeros((size, size, ne))

        def seg_map(seg: int, col: int) -> tuple[str, int]:
            """Local Hermite datum -> ('z', row of z) or ('d', unknown index)."""
            if seg == 0:
                if col <= m:
                    return "z", col
                return "d", col - m - 1
            if col == 0:
                return "z", m
            if col < m:
                return "d", col - 1
            return "z", col + 1

        for seg in (0, 1):
            base = seg * ne - e0
            for a_col in range(size):
                kind_a, u = seg_map(seg, a_col)
                if kind_a != "d":
                    continue
                for b_col in range(size):
                    e = a_col % m + b_col % m - 5
                    kind, idx = seg_map(seg, b_col)
                    target = th if kind == "d" else tm
                    target[u, idx, base + e] += g[a_col][b_col]
            # Y = [z, d] = [L, q, R, d]: the coefficient maps act on all of Y.
            for p in range(size):
                for col in range(size):
                    kind, idx = seg_map(seg, col)
                    row = idx if kind == "z" else size + 1 + idx
                    ta[seg, p, row, base + col % m - p] += coef[p, col]
        for p in range(size):
            for col in range(size):
                tf[p, col, col % m - p - e0] = coef[p, col]
        self.expo = np.array(expo, dtype=float)
        self.table = np.concatenate(
            (th.reshape(-1, 2 * ne), tm.reshape(-1, 2 * ne), ta.reshape(-1, 2 * ne))
        )
        self.final = tf.reshape(-1, ne)
        self.size = size
        self.kd_rows = np.array([m] + list(range(size + 1, 3 * m)), dtype=np.intp)
        for arr in (self.expo, self.table, self.final):
            arr.setflags(write=False)


@cache
def _tensors(m: int) -> _WindowTensors:
    return _WindowTensors(m)


def polynomial_window(
    times: tuple[float, ...],
    left: FloatArray,
    q: FloatArray,
    d: FloatArray | None,
    right: FloatArray | None,
    m: int,
) -> tuple[PolynomialBlock, FloatArray]:
    """Hermite segments of degree 2m-1 over the window; returns (block, knot data).

    `d` (derivatives 1..m-1 at the new knot) is the min-jerk choice when None.
    For the final knot (`right` None), `d` holds the end derivatives.
    """
    tz = _tensors(m)
    if right is None:  # final knot: one segment, fully determined by 2m conditions
        pw = (times[1] - times[0]) ** tz.expo
        amat = (tz.final @ pw).reshape(tz.size, tz.size)
        if d is None:  # the caller always passes the end derivatives here
            raise ReplanError("internal error: final-knot window without end derivatives")
        kd = np.concatenate((q[None], d))
        coef = amat @ np.concatenate((left, kd))
        return PolynomialBlock(coef[None]), _ro(kd)
    size = tz.size
    y = np.empty((3 * m, q.shape[0]))  # [L, q, R, d]
    y[:m] = left
    y[m] = q
    y[m + 1 : size + 1] = right
    if d is not None:
        y[size + 1 :] = d
    coef = np.empty((2, size, q.shape[0]))
    h1, h2 = times[1] - times[0], times[2] - times[1]
    hermite_window(tz.table, tz.expo, m, h1, h2, y, d is None, coef)
    return PolynomialBlock(coef), _ro(y[tz.kd_rows])


def _ro(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a
