"""The online window of algebraic Hermite segments (``method='quintic'``).

Two polynomial segments of degree ``2m - 1`` over the window, fixed by the
derivatives ``0..m-1`` at the window ends and at the new knot; the knot's free
derivatives minimise the squared jerk, a 2x2 or 3x3 system whose entries are the
exact Gram matrix of the unit Hermite basis times powers of the two intervals. One
compiled call (``splinetraj._kernels.hermite_window``) fills one buffer; the block's
coefficients are a read-only view of it (made once per buffer: `_reuse`).
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache, partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._hermite import hermite_inverse_exact, hermite_unit
from .._kernels import HERMITE_WINDOW_BY_ORDER, hermite_workspace_size, polynomial_limits
from ..segments import PolynomialBlock
from ._calls import compiled_entry, no_polynomial
from ._reuse import Pool
from ._stretch_kernels import POLYNOMIAL, UNUSED_TRIG_VIEWS

__all__ = ["HermiteWindow"]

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


@cache
def _constants(m: int) -> tuple[FloatArray, FloatArray]:
    """The unit Hermite coefficient map and the exact jerk Gram matrix, (2m, 2m) each."""
    cmat = np.ascontiguousarray(hermite_unit(m)[0])
    gram = np.array([[float(x) for x in row] for row in _hermite_gram(m)])
    cmat.setflags(write=False)
    gram.setflags(write=False)
    return cmat, gram


class HermiteWindow:
    """The polynomial window (degree 2m-1) for one order and number of joints."""

    kind = "polynomial"
    search = POLYNOMIAL  # `stretch_window`'s method

    def __init__(self, m: int, nj: int, r_max: int = 3) -> None:
        self.m = m
        self.nj = nj
        self.r_max = 3  # unused: polynomial blocks differentiate on demand
        self.compute = HERMITE_WINDOW_BY_ORDER[m]
        """``compute(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px)``: fill
        `out` (``size[n]``); returns 0, or 1 (data not finite), 2 (times not
        increasing)."""
        self.size = {n: n + 1 + n * 2 * m * nj + m * nj for n in (1, 2)}
        self._ws_size = int(hermite_workspace_size(m, nj))
        self.blocks = {n: _block_of_slot for n in (1, 2)}
        """``blocks[n](slot)``: the new block from a filled slot (its coefficients the
        slot's view)."""
        self.entry = compiled_entry(
            self.compute, self.workspace(), np.zeros((3 * m, nj)), np.zeros(nj),
            np.empty(self.size[2]), 1, 0.0, 0.5, 1.0, self.r_max, no_polynomial(nj), 0, -1.0,
        )
        """`compute` through its compiled entry point (exactly these argument types)."""

    def workspace(self) -> FloatArray:
        """A new workspace for `compute` (one per thread): constants, then scratch."""
        ws = np.zeros(self._ws_size)
        cmat, gram = _constants(self.m)
        size = 4 * self.m * self.m
        ws[:size] = cmat.ravel()
        ws[size : 2 * size] = gram.ravel()
        return ws

    def slot(self, n: int) -> tuple[Any, ...]:
        """A new output buffer for `n` segments and its read-only views (`_reuse`):
        ``(buffer, breaks, knot data, coefficients)``."""
        m, nj = self.m, self.nj
        o_kd = n + 1 + n * 2 * m * nj
        out = np.empty(self.size[n])
        ro = out.view()
        ro.setflags(write=False)
        return (out, ro[: n + 1], ro[o_kd : o_kd + m * nj].reshape(m, nj),
                ro[n + 1 : o_kd].reshape(n, 2 * m, nj))

    def pools(self) -> dict[int, Pool]:
        """Reused output slots for one and two segments (one set per replanner)."""
        return {n: Pool(partial(self.slot, n)) for n in (1, 2)}

    @staticmethod
    def search_views(slot: tuple[Any, ...]) -> tuple[Any, ...]:
        """The views of `slot` `stretch_window` checks: (stack, scale, par, coef, breaks)."""
        return (*UNUSED_TRIG_VIEWS, slot[3], slot[1])

    def within(
        self, slot: tuple[Any, ...], lim: FloatArray, wide: FloatArray,
        active: NDArray[np.bool_], rep: FloatArray,
    ) -> int:
        """0 if the window in `slot` meets the limits, else 1 (`rep`)."""
        return int(polynomial_limits(slot[3], slot[1], lim, wide, active, rep))


def _block_of_slot(slot: tuple[Any, ...]) -> PolynomialBlock:
    return PolynomialBlock._trusted(slot[3])
