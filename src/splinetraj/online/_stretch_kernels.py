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


@inline
def _mean_beyond(change, size, length, lo, hi):  # pragma: no cover - compiled
    """Whether the mean ``change / length`` of a derivative is beyond ``[lo, hi]`` by
    more than the rounding of the data (``size``: the magnitude of the values whose
    difference `change` is) and of the limits could make it."""
    mean = change / length
    slack = 1e-12 * size / length
    return mean > hi + 1e-9 * abs(hi) + slack or mean < lo - 1e-9 * abs(lo) - slack


@inline
def _cannot_work(factor, m, data, q, t0, h1, t2, span, wide, active, equal, final
                 ):  # pragma: no cover - compiled
    """Whether the window stretched by `factor` is sure to cross a limit by the mean
    value theorem: a segment from ``x`` to ``y`` of length ``L`` has the velocity
    ``(y - x) / L`` somewhere, and over the whole window the velocity and the
    acceleration are continuous (orders 3 and 4), so the acceleration and the jerk
    reach the mean that the window's end states impose."""
    te = t2 + (factor - 1.0) * span
    tk = 0.5 * (t0 + te) if equal else t0 + factor * h1
    for j in range(q.shape[0]):
        if active[1]:
            lo = wide[1, 0, j]
            hi = wide[1, 1, j]
            if final:
                if _mean_beyond(q[j] - data[0, j], abs(q[j]) + abs(data[0, j]), te - t0, lo, hi):
                    return True
            else:
                if _mean_beyond(q[j] - data[0, j], abs(q[j]) + abs(data[0, j]), tk - t0, lo, hi):
                    return True
                if _mean_beyond(data[m + 1, j] - q[j], abs(q[j]) + abs(data[m + 1, j]), te - tk,
                                lo, hi):
                    return True
        if final:
            continue
        for r in (2, 3):
            if active[r]:
                a = data[r - 1, j]
                b = data[m + r, j]
                if _mean_beyond(b - a, abs(a) + abs(b), te - t0, wide[r, 0, j], wide[r, 1, j]):
                    return True
    return False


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

    Scanned factors that cannot work by `_cannot_work` (the mean value theorem) are
    passed over without building their window: they would fail, so the result is
    the same.
    """
    growth = search[0]
    top = search[1]
    tol = search[2]
    span = t2 - t0
    h1 = t1 - t0
    lo = 1.0
    hi = growth
    while hi < top and _cannot_work(hi, m, data, q, t0, h1, t2, span, wide, active, equal,
                                    mode == 2):
        lo = hi  # as if tried: it fails
        hi = min(hi * growth, top)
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
