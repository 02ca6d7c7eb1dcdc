"""The stretch search of :class:`~splinetraj.online.Replanner` within limits, as one
compiled call: the window is built and its extremes bounded at each factor tried
without a return to Python (the search's steps were Python round trips converting
about a dozen arrays each, a third of a stretched request's time).

The factors are those of the Python loop it replaces, bit for bit: ``GROWTH**j`` is
scanned (``hi = min(hi * growth, top)``) up to the first one that works, and the
bracket is bisected until it is at most ``tol`` wide.
"""

from __future__ import annotations

import numpy as np

from .._compiled import inline, kernel
from .._kernels import hermite_window_m3, hermite_window_m4, polynomial_limits
from ..trig._window_kernels import _nb_window_m3, _nb_window_m4, window_limits

__all__ = ["stretch_window", "TRIG", "POLYNOMIAL", "UNUSED_TRIG_VIEWS", "UNUSED_COEF"]

#: `stretch_window`'s `method`: the trigonometric window, the polynomial (Hermite) one.
TRIG = 0
POLYNOMIAL = 1

#: What `stretch_window` is given for the views the other method's check reads.
UNUSED_TRIG_VIEWS = (np.zeros((1, 1, 1, 1)), np.zeros(1), np.zeros((1, 1)))
UNUSED_COEF = np.zeros((1, 1, 1))


@inline
def _works(factor, method, m, ws, data, q, out, mode, t0, h1, t2, span, r_max, pc, stack, s,
           par, coef, breaks, lim, wide, active, rep, equal):  # pragma: no cover - compiled
    """Whether the window stretched by `factor` meets the limits (else `rep` says how)."""
    te = t2 + (factor - 1.0) * span
    tk = 0.5 * (t0 + te) if equal else t0 + factor * h1
    if method == TRIG:
        if m == 3:
            _nb_window_m3(ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
        else:
            _nb_window_m4(ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
        return window_limits(stack, s, par, breaks, lim, wide, active, rep) == 0
    if m == 3:
        hermite_window_m3(ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
    else:
        hermite_window_m4(ws, data, q, out, mode, t0, tk, te, r_max, pc, 0, -1.0)
    return polynomial_limits(coef, breaks, lim, wide, active, rep) == 0


@kernel(
    "f8(i8, i8, f8[::1], f8[:, ::1], f8[::1], f8[::1], i8, f8, f8, f8, i8, f8[:, :, ::1],"
    " f8[:, :, :, ::1], f8[::1], f8[:, ::1], f8[:, :, ::1], f8[::1], f8[:, :, ::1],"
    " f8[:, :, ::1], b1[::1], f8[::1], i8, f8[::1])"
)
def stretch_window(method, m, ws, data, q, out, mode, t0, t1, t2, r_max, pc, stack, s, par,
                   coef, breaks, lim, wide, active, rep, equal, search):  # pragma: no cover
    """The least factor ``k`` found that stretches the window ``[t0, t2]`` (knot at
    `t1`; `equal`: kept in the middle) to meet the limits, or ``-k`` for the factor
    ``k >= search[1]`` at which the scan gave up (`rep`: why the last one failed).

    The arguments are those of the window kernel of `method` (`TRIG` or `POLYNOMIAL`)
    and order `m` writing into `out`, and of its limit check reading the views of
    `out` (`stack`, `s`, `par`, `breaks` for the trigonometric window, `coef` and
    `breaks` for the polynomial one; the other method's are not read).
    ``search``: (growth, the largest factor, the bracket's final width).
    """
    growth = search[0]
    top = search[1]
    tol = search[2]
    span = t2 - t0
    h1 = t1 - t0
    lo = 1.0
    hi = growth
    while not _works(hi, method, m, ws, data, q, out, mode, t0, h1, t2, span, r_max, pc,
                     stack, s, par, coef, breaks, lim, wide, active, rep, equal):
        lo = hi
        if hi >= top:
            return -hi
        hi = min(hi * growth, top)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if _works(mid, method, m, ws, data, q, out, mode, t0, h1, t2, span, r_max, pc,
                  stack, s, par, coef, breaks, lim, wide, active, rep, equal):
            hi = mid
        else:
            lo = mid
    return hi
