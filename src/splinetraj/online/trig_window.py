"""The online window of trigonometric segments (``method='trig'``).

One or two trigonometric segments of order m over the window, normalised by eq (7)
as a trajectory of their own (``s = n pi / (m T_w)``, so ``theta_1 + theta_2 = 2 pi /
m``); the knot's free derivatives minimise the squared jerk. Everything, the Gram
matrices, the min-jerk solve, the segments' (E, O) coefficients, their evaluation
constants and derivative tables, comes from one compiled call
(``trig._window_kernels.WINDOW_BY_ORDER``) writing into one buffer, of which the block's
arrays are read-only views (made once per buffer: `_reuse`).

The jerk Gram matrix ``G(theta)`` of a segment (in scaled data ``(h/2)**r y^(r)``) and
the inverses of its even and odd Hermite matrices are analytic functions of
``theta**2``; on the window's range ``0 < theta < 2 pi / m`` Chebyshev series of
`N_CHEBYSHEV` terms reproduce the quadrature (``trig.block._segment_grams``) and the
factorisations (``trig._kernels._nb_factor``) to about 1e-14 relative (tested), so
neither runs per request: a window costs two series evaluations, a 2x2 or 3x3 solve
and two small matrix products per joint.
"""

from __future__ import annotations

import math
from functools import cache, partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..trig._window_kernels import (
    N_CHEBYSHEV,
    WINDOW_BY_ORDER,
    hermite_inverses,
    window_layout,
    window_limits,
    window_workspace_size,
)
from ..trig.block import WindowBlock, _segment_grams, order_array
from ._calls import compiled_entry, no_polynomial
from ._reuse import Pool
from ._stretch_kernels import TRIG, UNUSED_COEF

__all__ = ["TrigWindow", "N_CHEBYSHEV", "gram_chebyshev", "inverse_chebyshev"]

FloatArray = NDArray[np.float64]

def _chebyshev(values: FloatArray) -> FloatArray:
    """Chebyshev coefficients (terms first) of samples at the first-kind nodes."""
    n = values.shape[0]
    k = np.arange(n)
    t = np.cos(np.outer(np.arange(n), np.pi * (k + 0.5) / n))  # T_j(node_k)
    coef = (2.0 / n) * np.tensordot(t, values, axes=(1, 0))
    coef[0] *= 0.5
    return coef


def _nodes(m: int) -> FloatArray:
    """Segment lengths at the Chebyshev nodes of ``x = 2 (theta / theta_w)**2 - 1``."""
    k = np.arange(N_CHEBYSHEV)
    x = np.cos(np.pi * (k + 0.5) / N_CHEBYSHEV)
    return (2.0 * math.pi / m) * np.sqrt(0.5 * (x + 1.0))


@cache
def gram_chebyshev(m: int) -> FloatArray:
    """Chebyshev coefficients (N_CHEBYSHEV, 2m, 2m) of ``G(theta)`` (the jerk Gram
    matrix in scaled data) in ``x = 2 (theta / theta_w)**2 - 1``, ``theta_w = 2 pi /
    m``, from the quadrature at the nodes (read-only)."""
    coef = _chebyshev(_segment_grams(m, 3, _nodes(m)))
    coef.setflags(write=False)
    return coef


@cache
def inverse_chebyshev(m: int) -> FloatArray:
    """The same for the inverses of the even and odd Hermite matrices, (N, 2, m, m)."""
    theta = _nodes(m)
    inv = np.empty((theta.size, 2, m, m))
    for i, th in enumerate(theta.tolist()):
        hermite_inverses(m, th, inv[i])
    coef = _chebyshev(inv)
    coef.setflags(write=False)
    return coef


@cache
def _series(m: int) -> FloatArray:
    """The window kernel's series: Gram rows 1..m-1, then both inverses, (N, ne)."""
    rows = gram_chebyshev(m)[:, 1:m, :].reshape(N_CHEBYSHEV, -1)
    inv = inverse_chebyshev(m).reshape(N_CHEBYSHEV, -1)
    table = np.ascontiguousarray(np.concatenate((rows, inv), axis=1))
    table.setflags(write=False)
    return table


@cache
def _front(n: int) -> NDArray[np.bool_]:
    """The window's segments are shorter than pi: none is a "back" segment."""
    back = np.zeros(n, dtype=bool)
    back.setflags(write=False)
    return back


class TrigWindow:
    """The trigonometric window for one order and number of joints.

    `r_max` (>= 3): the derivative tables computed with the segments (the limit check
    needs three more than the highest limited derivative).
    """

    kind = "trigonometric"
    search = TRIG  # `stretch_window`'s method

    def __init__(self, m: int, nj: int, r_max: int = 3) -> None:
        self.m = m
        self.nj = nj
        self.r_max = r = max(3, r_max)
        self.compute = WINDOW_BY_ORDER[m]
        """``compute(ws, data, q, out, mode, t0, t1, t2, r_max, pc, prow, px)``: fill
        `out` (``size[n]``); returns 0, or 1 (data not finite), 2 (times not
        increasing)."""
        self._layout = {n: window_layout(m, nj, n, r) for n in (1, 2)}
        self.size = {n: lay[-1] for n, lay in self._layout.items()}
        self.blocks = {  # the new block from a filled slot: its constants bound
            n: partial(WindowBlock._from_slot,
                       ((lay[0], lay[2], lay[3], n, 2 * m, nj), order_array(n, m), _front(n), m))
            for n, lay in self._layout.items()
        }
        """``blocks[n](slot)``: the new block of `n` segments from a filled slot (its
        arrays the slot's views)."""
        self._ws_size = int(window_workspace_size(m, nj))
        self.entry = compiled_entry(
            self.compute, self.workspace(), np.zeros((3 * m, nj)), np.zeros(nj),
            np.empty(self.size[2]), 1, 0.0, 0.5, 1.0, r, no_polynomial(nj), 0, -1.0,
        )
        """`compute` through its compiled entry point (exactly these argument types)."""

    def workspace(self) -> FloatArray:
        """A new workspace for `compute` (one per thread): the Gram series, scratch."""
        ws = np.zeros(self._ws_size)
        table = _series(self.m)
        ws[: table.size] = table.ravel()
        return ws

    def slot(self, n: int) -> tuple[Any, ...]:
        """A new output buffer for `n` segments and its read-only views (`_reuse`):
        ``(buffer, breaks, knot data, the whole, scale, par, stack)``; the block views
        the lengths and coefficients from the whole when first asked for them."""
        m, nj, r = self.m, self.nj, self.r_max
        o_s, o_b, o_c, o_p, o_st, o_kd, end = self._layout[n]
        out = np.empty(end)
        ro = out.view()
        ro.setflags(write=False)
        return (out, ro[o_b:o_c], ro[o_kd:end].reshape(m, nj), ro, ro[o_s:o_b],
                ro[o_p:o_st].reshape(7, n), ro[o_st:o_kd].reshape(n, r + 1, 2 * m + 1, nj))

    def pools(self) -> dict[int, Pool]:
        """Reused output slots for one and two segments (one set per replanner)."""
        return {n: Pool(partial(self.slot, n)) for n in (1, 2)}

    @staticmethod
    def search_views(slot: tuple[Any, ...]) -> tuple[Any, ...]:
        """The views of `slot` `stretch_window` checks: (stack, scale, par, coef, breaks)."""
        _, breaks, _, _, scale, par, stack = slot
        return stack, scale, par, UNUSED_COEF, breaks

    def within(
        self, slot: tuple[Any, ...], lim: FloatArray, wide: FloatArray,
        active: NDArray[np.bool_], rep: FloatArray,
    ) -> int:
        """0 if the window in `slot` meets the limits, else 1 (`rep`)."""
        _, breaks, _, _, scale, par, stack = slot
        return int(window_limits(stack, scale, par, breaks, lim, wide, active, rep))
