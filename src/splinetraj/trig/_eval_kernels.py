"""Compiled evaluation of trigonometric blocks (numba): the coefficient stacks of
every derivative, and Horner's rule on the (E, O) form at located samples, at sorted
times (locate and evaluate in one pass) and at one time (the control loop).

The kernels inline `_nb_zs` of ``trig._kernels`` and `_find` of ``splinetraj._kernels``.
"""

from __future__ import annotations

import numpy as np

from .._compiled import inline, kernel
from .._kernels import _find
from ._kernels import _nb_zs


@inline
def _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, j0):  # pragma: no cover
    """`_nb_point`'s Horner chains for joints ``j0 .. j0+3``, in registers (the same
    operations as the one-joint loop, so every joint gets the same bits)."""
    e0 = stack[i, r, top, j0]
    e1 = stack[i, r, top, j0 + 1]
    e2 = stack[i, r, top, j0 + 2]
    e3 = stack[i, r, top, j0 + 3]
    o0 = stack[i, r, 2 * big_m, j0]
    o1 = stack[i, r, 2 * big_m, j0 + 1]
    o2 = stack[i, r, 2 * big_m, j0 + 2]
    o3 = stack[i, r, 2 * big_m, j0 + 3]
    for kk in range(top - 1, big_m - 2, -1):  # E's top terms (O has degree M-1)
        e0 = e0 * z + stack[i, r, kk, j0]
        e1 = e1 * z + stack[i, r, kk, j0 + 1]
        e2 = e2 * z + stack[i, r, kk, j0 + 2]
        e3 = e3 * z + stack[i, r, kk, j0 + 3]
    for kk in range(big_m - 2, -1, -1):  # both chains: a constant trip count
        e0 = e0 * z + stack[i, r, kk, j0]
        e1 = e1 * z + stack[i, r, kk, j0 + 1]
        e2 = e2 * z + stack[i, r, kk, j0 + 2]
        e3 = e3 * z + stack[i, r, kk, j0 + 3]
        ko = big_m + 1 + kk
        o0 = o0 * z + stack[i, r, ko, j0]
        o1 = o1 * z + stack[i, r, ko, j0 + 1]
        o2 = o2 * z + stack[i, r, ko, j0 + 2]
        o3 = o3 * z + stack[i, r, ko, j0 + 3]
    out[d, k, j0] = e0 + sv * o0
    out[d, k, j0 + 1] = e1 + sv * o1
    out[d, k, j0 + 2] = e2 + sv * o2
    out[d, k, j0 + 3] = e3 + sv * o3


@inline
def _nb_horner1(stack, i, r, top, big_m, z, sv, out, d, k, j):  # pragma: no cover
    """`_nb_horner4` for one joint (the same operations)."""
    e0 = stack[i, r, top, j]
    o0 = stack[i, r, 2 * big_m, j]
    for kk in range(top - 1, big_m - 2, -1):
        e0 = e0 * z + stack[i, r, kk, j]
    for kk in range(big_m - 2, -1, -1):
        e0 = e0 * z + stack[i, r, kk, j]
        o0 = o0 * z + stack[i, r, big_m + 1 + kk, j]
    out[d, k, j] = e0 + sv * o0


@inline
def _nb_point(stack, s, par, back, i, x, derivs, out, k, big_m):  # pragma: no cover
    """``out[d, k, :]`` = derivative ``derivs[d]`` of segment i at local time x.

    ``y^(r) = E_r(z) + S O_r(z)`` by Horner's rule, E from degree M-1 for the
    position (its E_M is zero) and from M otherwise. The joints' chains are
    independent and interleaved: four at a time in registers (`_nb_horner4`; the
    last group overlaps the previous one when ``nj % 4 != 0``, recomputing the same
    values), fewer than four joints one at a time (`_nb_horner1`, also in registers).
    ``big_m`` is ``(stack.shape[2] - 1) // 2``, passed so that callers can make it a
    constant.
    """
    nj = stack.shape[3]
    z, sv = _nb_zs(s[i] * x - par[0, i], back[i], par[1, i], par[2, i])
    for d in range(derivs.shape[0]):
        r = derivs[d]
        top = big_m - 1 if r == 0 else big_m
        if nj >= 4:
            for j0 in range(0, nj - 3, 4):
                _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, j0)
            if nj % 4:
                _nb_horner4(stack, i, r, top, big_m, z, sv, out, d, k, nj - 4)
            continue
        for j in range(nj):
            _nb_horner1(stack, i, r, top, big_m, z, sv, out, d, k, j)


@inline
def _evaluate_impl(stack, s, par, back, seg, x, derivs, out, big_m):  # pragma: no cover
    for k in range(x.shape[0]):
        _nb_point(stack, s, par, back, seg[k], x[k], derivs, out, k, big_m)


@kernel(
    "void(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], i8[::1], f8[::1], i8[::1], "
    "f8[:, :, ::1])"
)
def _nb_evaluate(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover - compiled
    """``out[d, k, j]`` = derivative ``derivs[d]`` of segment ``seg[k]`` at local time x[k]."""
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, (stack.shape[2] - 1) // 2)


@kernel(
    "void(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], i8[::1], f8[::1], i8[::1], "
    "f8[:, :, ::1])"
)
def _nb_evaluate_m4(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, 4)


@kernel(
    "void(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], i8[::1], f8[::1], i8[::1], "
    "f8[:, :, ::1])"
)
def _nb_evaluate_m3(stack, s, par, back, seg, x, derivs, out):  # pragma: no cover
    _evaluate_impl(stack, s, par, back, seg, x, derivs, out, 3)


@inline
def _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, big_m):  # pragma: no cover
    n_seg = breaks.shape[0] - 1
    t0 = breaks[0]
    tn = breaks[n_seg]
    nj = stack.shape[3]
    i = 0
    if derivs.shape[0] == 1 and nj < 4:
        # One derivative of a few joints (e.g. a single joint's position): the same
        # operations as `_nb_point`, with the derivative's degree hoisted out of the loop.
        r = derivs[0]
        top = big_m - 1 if r == 0 else big_m
        for k in range(t.shape[0]):
            tk = t[k]
            if not (tk >= t0 and tk <= tn):
                return k
            i = _find(breaks, n_seg, tk, i)
            z, sv = _nb_zs(s[i] * (tk - breaks[i]) - par[0, i], back[i], par[1, i], par[2, i])
            for j in range(nj):
                _nb_horner1(stack, i, r, top, big_m, z, sv, out, 0, k, j)
        return -1
    for k in range(t.shape[0]):
        tk = t[k]
        if not (tk >= t0 and tk <= tn):
            return k
        i = _find(breaks, n_seg, tk, i)
        _nb_point(stack, s, par, back, i, tk - breaks[i], derivs, out, k, big_m)
    return -1


@kernel(
    "i8(f8[::1], f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], f8[::1], i8[::1], f8[:, "
    ":, ::1])"
)
def _nb_evaluate_times(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    """Locate and evaluate in one pass (block holds the whole trajectory, in order).

    Returns the index of the first time outside the domain (or NaN), else -1.
    """
    big_m = (stack.shape[2] - 1) // 2
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, big_m)


@kernel(
    "i8(f8[::1], f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], f8[::1], i8[::1], f8[:, "
    ":, ::1])"
)
def _nb_evaluate_times_m4(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, 4)


@kernel(
    "i8(f8[::1], f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], f8[::1], i8[::1], f8[:, "
    ":, ::1])"
)
def _nb_evaluate_times_m3(breaks, stack, s, par, back, t, derivs, out):  # pragma: no cover
    return _evaluate_times_impl(breaks, stack, s, par, back, t, derivs, out, 3)


#: Evaluation kernels with ``M`` (blocks' highest order) a compile-time constant for
#: M = 4 and 3 (the Horner loops unroll; the same operations, so the same bits),
#: compiled only when used: (evaluate, evaluate_times) per M.
_EVALUATE_BY_ORDER = {
    4: (_nb_evaluate_m4, _nb_evaluate_times_m4),
    3: (_nb_evaluate_m3, _nb_evaluate_times_m3),
}


@kernel("void(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], i8, f8, f8[:, ::1])")
def _nb_state(stack, s, par, back, i, x, out):  # pragma: no cover - compiled
    """Derivatives 0..R of segment i at local time x into `out` (R + 1, nj)."""
    big_m = (stack.shape[2] - 1) // 2
    n_r = out.shape[0]
    _nb_point(stack, s, par, back, i, x, np.arange(n_r), out.reshape((n_r, 1, out.shape[1])),
              0, big_m)


@kernel("b1(f8[::1], f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], f8, f8[:, ::1])")
def _nb_state_at(breaks, stack, s, par, back, tk, out):  # pragma: no cover - compiled
    """`_nb_state` at trajectory time tk; False (out untouched) outside the domain."""
    n_seg = breaks.shape[0] - 1
    if not (tk >= breaks[0] and tk <= breaks[n_seg]):
        return False
    i = _find(breaks, n_seg, tk, 0)
    big_m = (stack.shape[2] - 1) // 2
    n_r = out.shape[0]
    _nb_point(stack, s, par, back, i, tk - breaks[i], np.arange(n_r),
              out.reshape((n_r, 1, out.shape[1])), 0, big_m)
    return True


# ----------------------------------------------------------------------------
# Limits of the online window (Replanner(limits=...)): a rigorous bound search.
# ----------------------------------------------------------------------------
#: Points per segment the bound search may place before it gives up (conservatively).
_BOUND_POINTS = 160


@inline
def _quad_max(f, g, c, w):  # pragma: no cover - compiled
    """Maximum of ``f + g t + c t**2`` over ``0 <= t <= w``."""
    end = f + (g + c * w) * w
    best = f if f > end else end
    if c < 0.0:
        t = -0.5 * g / c
        if 0.0 < t < w:
            v = f - 0.25 * g * g / c
            if v > best:
                best = v
    return best


@kernel(
    "i8(f8[:, :, :, ::1], f8[::1], f8[:, ::1], f8[::1], f8[:, :, ::1], f8[:, :, ::1],"
    " b1[::1], f8[::1])"
)
def window_limits(stack, s, par, breaks, lim, wide, active, rep):  # pragma: no cover
    """0 if every limited derivative of the window's segments stays within its
    limits, else 1 with ``rep`` = (kind, derivative, joint, segment, time, value,
    limit): kind 1 a value beyond a limit, 2 a bound that could not be brought
    within it down to the resolution (the value is then the bound).

    ``lim`` (4, 2, nj): lower and upper limit of derivatives 0..3 (+-inf: none), `wide`
    the same widened by the rounding allowed (what values are compared with);
    ``active`` (4,): which are limited. The segments are "front" ones (theta < pi).

    Branch and bound on each segment, all joints and derivatives at once: on a
    cell ``[a, b]`` of width ``w`` Taylor's formula with remainder gives
    ``f(a + t) <= f(a) + f'(a) t + (f''(a)/2 + M w/6) t**2`` for ``0 <= t <= w``,
    with ``M`` a bound of ``|f'''|`` on the segment (the (E, O) coefficients'
    absolute sum, `TrigonometricBlock.derivative_bound`); its maximum over the cell
    (`_quad_max`), and the mirror image from ``b``, bound f above (and likewise
    below). Cells whose bounds cross a limit are halved; values at the points are
    true values, so one beyond a limit ends the search. Near an interior maximum
    the bound's excess is ``O(M w**3)``, so a few halvings settle a cell.
    """
    n = stack.shape[0]
    big_m = (stack.shape[2] - 1) // 2
    nj = stack.shape[3]
    back = np.zeros(n, dtype=np.bool_)
    r_lo = 4
    r_hi = -1
    for r in range(4):
        if active[r]:
            r_lo = min(r_lo, r)
            r_hi = max(r_hi, r)
    if r_hi < 0:
        return 0
    derivs = np.arange(r_lo, r_hi + 3)
    pts = np.empty((derivs.shape[0], _BOUND_POINTS, nj))
    xs = np.empty(_BOUND_POINTS)
    big = np.empty((4, nj))
    lo_tol = wide[:, 0, :]
    hi_tol = wide[:, 1, :]
    cells = np.empty((_BOUND_POINTS, 2), dtype=np.intp)
    for i in range(n):
        h = breaks[i + 1] - breaks[i]
        for r in range(r_lo, r_hi + 1):
            for j in range(nj):
                acc = 0.0
                for k in range(2 * big_m + 1):
                    acc += abs(stack[i, r + 3, k, j])
                big[r, j] = acc * (1.0 + 1e-12)
        npts = 0
        nc = 0
        for k in range(3):
            xs[k] = 0.5 * h * k
            _nb_point(stack, s, par, back, i, xs[k], derivs, pts, k, big_m)
            npts += 1
            if k:
                cells[nc, 0] = k - 1
                cells[nc, 1] = k
                nc += 1
        for k in range(3):
            if _beyond(pts, k, r_lo, r_hi, active, lim, hi_tol, lo_tol, i,
                       breaks[i] + xs[k], rep):
                return 1
        while nc > 0:
            nc -= 1
            pa = cells[nc, 0]
            pb = cells[nc, 1]
            w = xs[pb] - xs[pa]
            fail = False
            for r in range(r_lo, r_hi + 1):
                if not active[r]:
                    continue
                d = r - r_lo
                for j in range(nj):
                    rem = big[r, j] * w / 6.0
                    fa = pts[d, pa, j]
                    ga = pts[d + 1, pa, j]
                    qa = 0.5 * pts[d + 2, pa, j]
                    fb = pts[d, pb, j]
                    gb = -pts[d + 1, pb, j]
                    qb = 0.5 * pts[d + 2, pb, j]
                    up = min(_quad_max(fa, ga, qa + rem, w), _quad_max(fb, gb, qb + rem, w))
                    low = -min(_quad_max(-fa, -ga, rem - qa, w), _quad_max(-fb, -gb, rem - qb, w))
                    if up > hi_tol[r, j] or low < lo_tol[r, j]:
                        if npts == _BOUND_POINTS or nc + 2 > _BOUND_POINTS or w <= 1e-12 * h:
                            high = up > hi_tol[r, j]
                            rep[0] = 2.0
                            rep[1] = r
                            rep[2] = j
                            rep[3] = i
                            rep[4] = breaks[i] + 0.5 * (xs[pa] + xs[pb])
                            rep[5] = up if high else low
                            rep[6] = lim[r, 1, j] if high else lim[r, 0, j]
                            return 1
                        fail = True
                        break
                if fail:
                    break
            if not fail:
                continue
            xs[npts] = 0.5 * (xs[pa] + xs[pb])
            _nb_point(stack, s, par, back, i, xs[npts], derivs, pts, npts, big_m)
            if _beyond(pts, npts, r_lo, r_hi, active, lim, hi_tol, lo_tol, i,
                       breaks[i] + xs[npts], rep):
                return 1
            cells[nc, 0] = pa
            cells[nc, 1] = npts
            cells[nc + 1, 0] = npts
            cells[nc + 1, 1] = pb
            nc += 2
            npts += 1
    return 0


@inline
def _beyond(pts, k, r_lo, r_hi, active, lim, hi_tol, lo_tol, i, t, rep):  # pragma: no cover
    """Whether a value at point k is beyond a limit (then reported in `rep`)."""
    for r in range(r_lo, r_hi + 1):
        if not active[r]:
            continue
        for j in range(pts.shape[2]):
            v = pts[r - r_lo, k, j]
            if v > hi_tol[r, j] or v < lo_tol[r, j]:
                rep[0] = 1.0
                rep[1] = r
                rep[2] = j
                rep[3] = i
                rep[4] = t
                rep[5] = v
                rep[6] = lim[r, 1, j] if v > hi_tol[r, j] else lim[r, 0, j]
                return True
    return False
