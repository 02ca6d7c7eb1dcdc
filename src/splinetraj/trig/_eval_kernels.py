"""Compiled evaluation of trigonometric blocks (numba): the coefficient stacks of
every derivative, and Horner's rule on the (E, O) form at located samples, at sorted
times (locate and evaluate in one pass) and at one time (the control loop).
"""

from __future__ import annotations

import numpy as np

from .._compiled import inline, kernel
from .._kernels import _find, max_abs_rows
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


@kernel("f8(f8[:, :, :, ::1], f8[::1], f8[:, ::1], b1[::1], f8[::1], f8[:, ::1], i8, i8[::1])")
def overshoot_ratio(stack, s, par, back, t, q, k, where):  # pragma: no cover - compiled
    """Largest distance by which a segment's position leaves the range of its two knots
    ``q[i, j]``, ``q[i + 1, j]`` (knot times `t`), relative to the span of joint j's knots
    (joints whose knots are all equal are skipped), at `k` equally spaced interior samples
    per segment: a lower bound of the true ratio. ``where`` gets (segment, joint)."""
    big_m = (stack.shape[2] - 1) // 2
    nj = stack.shape[3]
    derivs = np.zeros(1, dtype=np.intp)
    val = np.empty((1, 1, nj))
    worst = 0.0
    where[0] = 0
    where[1] = 0
    spans = _knot_spans(q)
    for i in range(t.shape[0] - 1):
        for a in range(1, k + 1):
            x = (t[i + 1] - t[i]) * (a / (k + 1))
            _nb_point(stack, s, par, back, i, x, derivs, val, 0, big_m)
            for j in range(nj):
                if spans[j] > 0.0:
                    y = val[0, 0, j]
                    e = max(y - max(q[i, j], q[i + 1, j]), min(q[i, j], q[i + 1, j]) - y)
                    if e / spans[j] > worst:
                        worst = e / spans[j]
                        where[0] = i
                        where[1] = j
    return worst


@kernel("f8(f8[:, :, ::1], f8[:, ::1], b1[::1], f8[::1], f8[::1], i8[::1], f8[::1], f8)")
def front_scale(c, par, back, s, theta, rows, lengths, k):  # pragma: no cover - compiled
    """``max |c[rows]| * max(1, k max rate)**3`` over the segments `rows` of local
    `lengths` (``rate = par[3]``), the product of floats (inf when it overflows); inf
    if one of them is a back segment or longer than ``(1 + 1e-9) theta / s``, NaN for
    NaN coefficients: what ``TrigonometricBlock.proves_finite`` bounds (one pass)."""
    g = 1.0
    for r in range(rows.shape[0]):
        i = rows[r]
        if back[i] or not s[i] * lengths[r] <= theta[i] * (1.0 + 1e-9):
            return np.inf
        g = max(g, k * par[3, i])
    return max_abs_rows(c, rows) * g * g * g


_SCREEN = "f8(f8[:, :, ::1], f8[:, ::1], b1[::1], f8[::1], f8[::1], f8[::1], f8[:, ::1], f8, " \
    "f8[::1], f8[::1])"


@kernel(_SCREEN)
def screen(c, par, back, s, theta, lengths, q, k, out, fin):  # pragma: no cover - compiled
    """Both cheap bounds of a block's segments ``0..n-1`` of local `lengths` with knots
    `q` (``TrigonometricBlock.screen`` has the proofs), in one pass: returns the largest
    ``out[i]``, an upper bound of `overshoot_ratio`'s ratio on segment i at any samples
    (inf on back segments and for spans under 1e-290, NaN for NaN data), and sets
    ``fin[0] = max_ij sum_k |c_ijk| * max(1, k max rate)**3`` (inf if a segment is a
    back one or longer than ``(1 + 1e-9) theta / s``, NaN for NaN data)."""
    return _screen_impl(c, par, back, s, theta, lengths, q, k, out, fin, c.shape[1] // 2)


@kernel(_SCREEN)
def screen_m4(c, par, back, s, theta, lengths, q, k, out, fin):  # pragma: no cover - compiled
    """`screen` for ``M = 4`` (`_ends_form_m4`: the shifts written out, in registers)."""
    return _screen_impl(c, par, back, s, theta, lengths, q, k, out, fin, 4)


@inline
def _screen_impl(c, par, back, s, theta, lengths, q, k, out, fin, big_m):  # pragma: no cover
    inv_span = _inverse_spans(q)
    slack = 4.0**big_m * 1e-12
    w = np.empty(2 * big_m)
    top = 0.0
    size_max = 0.0
    g = 1.0
    for i in range(c.shape[0]):
        worst = np.inf if back[i] else 0.0
        if back[i] or not s[i] * lengths[i] <= theta[i] * (1.0 + 1e-9):
            size_max = np.inf
        g = max(g, k * par[3, i])
        for j in range(c.shape[2]):
            if big_m == 4:
                size, up, down = _ends_form_m4(c, i, j)
            else:
                size, up, down = _ends_form(c, i, j, w, big_m)
            size_max = _worse(size_max, size)
            if inv_span[j] == 0.0 or not worst < np.inf:  # spans 0: skipped by the check
                continue
            a = q[i, j]
            b = q[i + 1, j]
            excess = max(up - max(a, b), min(a, b) - down) + slack * (size + abs(a) + abs(b))
            worst = _worse(worst, excess * inv_span[j])
        out[i] = worst
        top = _worse(top, worst)
    fin[0] = size_max * g * g * g
    return top


@inline
def _ends_form(c, i, j, w, big_m):  # pragma: no cover - compiled
    """``(sum |c|, upper, lower)`` of segment i, joint j: bounds of its position from its
    parts in powers of ``w = 1 - z`` (E(1 + x), O(1 + x) by Taylor shifts, x = -w)."""
    size = 0.0
    for kk in range(2 * big_m):
        w[kk] = c[i, kk, j]
        size += abs(w[kk])
    for step in range(big_m - 1):
        for kk in range(big_m - 2, step - 1, -1):
            w[kk] += w[kk + 1]
            w[big_m + kk] += w[big_m + kk + 1]
    odd = 0.0
    for kk in range(big_m):
        odd += abs(w[big_m + kk])
    up = w[0] + odd
    down = w[0] - odd
    for kk in range(1, big_m):
        e = -w[kk] if kk % 2 else w[kk]
        up += max(e, 0.0)
        down += min(e, 0.0)
    return size, up, down


@inline
def _ends_form_m4(c, i, j):  # pragma: no cover - compiled
    """`_ends_form` for ``M = 4``: ``E(1 - w)`` has the coefficients
    ``sum E, -(E1 + 2 E2 + 3 E3), E2 + 3 E3, -E3`` (same for O)."""
    e0, e1, e2, e3 = c[i, 0, j], c[i, 1, j], c[i, 2, j], c[i, 3, j]
    o0, o1, o2, o3 = c[i, 4, j], c[i, 5, j], c[i, 6, j], c[i, 7, j]
    size = (abs(e0) + abs(e1)) + (abs(e2) + abs(e3)) + ((abs(o0) + abs(o1)) + (abs(o2) + abs(o3)))
    w0 = (e0 + e1) + (e2 + e3)
    w1 = -(e1 + 2.0 * e2 + 3.0 * e3)
    w2 = e2 + 3.0 * e3
    odd = (abs((o0 + o1) + (o2 + o3)) + abs(o1 + 2.0 * o2 + 3.0 * o3)
           + (abs(o2 + 3.0 * o3) + abs(o3)))
    up = w0 + odd + (max(w1, 0.0) + max(w2, 0.0) + max(-e3, 0.0))
    down = w0 - odd + (min(w1, 0.0) + min(w2, 0.0) + min(-e3, 0.0))
    return size, up, down


@inline
def _inverse_spans(q):  # pragma: no cover - compiled
    """``(1 + 1e-12) / span`` of each joint's knots (`overshoot_ratio`'s span, computed
    the same way); 0 for a joint whose knots are all equal (skipped by both), inf for
    spans under 1e-290."""
    inv_span = _knot_spans(q)
    for j in range(inv_span.shape[0]):
        span = inv_span[j]
        inv_span[j] = 0.0 if span == 0.0 else (1.0 + 1e-12) / span if span > 1e-290 else np.inf
    return inv_span


@inline
def _knot_spans(q):  # pragma: no cover - compiled
    """``max - min`` of each joint's knots `q` (n_knots, n_joints)."""
    nj = q.shape[1]
    spans = np.empty(nj)
    for j in range(nj):
        lo = q[0, j]
        hi = q[0, j]
        for i in range(1, q.shape[0]):
            lo = min(lo, q[i, j])
            hi = max(hi, q[i, j])
        spans[j] = hi - lo
    return spans


@inline
def _worse(worst, ratio):  # pragma: no cover - compiled
    """The larger of two values, NaN once either is NaN."""
    if ratio != ratio or worst != worst:
        return np.nan
    return ratio if ratio > worst else worst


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
