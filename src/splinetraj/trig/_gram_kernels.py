"""Compiled Gram matrices and quadrature costs of trigonometric segments (numba):
Gauss-Legendre nodes in the (E, O) form's variables, the integral of a derivative's
square over each segment (`_nb_cost`) and the dimensionless Gram matrices of the
cardinal functions' derivatives (`_nb_grams`) that the knot optimisation minimises.
"""

from __future__ import annotations

import math

import numpy as np

from .._compiled import helper, kernel
from ._kernels import _nb_apply_d, _nb_dparams, _nb_form, _nb_phi, _nb_workspace, _nb_zs


@helper
def _nb_nodes(th, glx, glw, u_w, zs, ss):  # pragma: no cover - compiled
    """Gauss-Legendre nodes on ``u in [0, th/2]``: weights (x2, symmetric half), z, S."""
    back, eff, inv_c, inv_sh = _nb_form(th)
    quarter = 0.25 * th
    for k in range(glx.shape[0]):
        zs[k], ss[k] = _nb_zs(quarter * (glx[k] + 1.0), back, inv_c, inv_sh)
        u_w[k] = 2.0 * quarter * glw[k]
    return eff


@kernel("void(f8[:, :, :, ::1], i8, f8[::1], f8[::1], f8[::1], f8[::1], f8[:, ::1])")
def _nb_cost(stack, r, theta, s, glx, glw, out):  # pragma: no cover - compiled
    """``out[i, j]`` = ``int (y^(r)(t))^2 dt`` over segment i (quadrature exact to rounding)."""
    n = stack.shape[0]
    big_m = (stack.shape[2] - 1) // 2
    nj = stack.shape[3]
    nn = glx.shape[0]
    w = np.empty(nn)
    zs = np.empty(nn)
    ss = np.empty(nn)
    last = -1.0
    for i in range(n):
        if theta[i] != last:
            _nb_nodes(theta[i], glx, glw, w, zs, ss)
            last = theta[i]
        for j in range(nj):
            acc = 0.0
            for k in range(nn):
                z = zs[k]
                e = stack[i, r, big_m, j]
                for kk in range(big_m - 1, -1, -1):
                    e = e * z + stack[i, r, kk, j]
                o = stack[i, r, 2 * big_m, j]
                for kk in range(big_m - 2, -1, -1):
                    o = o * z + stack[i, r, big_m + 1 + kk, j]
                o *= ss[k]
                acc += w[k] * (e * e + o * o)
            out[i, j] = acc / s[i]


@kernel("void(i8, i8, f8[::1], f8[::1], f8[::1], f8[:, :, ::1])")
def _nb_grams(m, p, theta, glx, glw, out):  # pragma: no cover - compiled
    """Dimensionless Gram matrices ``out[i]`` (2m, 2m) of ``D^p`` of the cardinal functions.

    Data ``x = [left, right]`` real-time derivatives times ``(eff/(2s))**r``;
    segment cost = ``(2s/eff)**(2p-1) * x @ out[i] @ x``.
    """
    n = theta.shape[0]
    size = 2 * m
    nn = glx.shape[0]
    ws = _nb_workspace(m)
    ss2 = size * size
    sq1 = (size + 1) * size
    buf = np.zeros(ss2 + 2 * sq1 + 4 * m + 2 + 3 * nn + 2 * size)  # one allocation
    phi = buf[0:ss2].reshape((size, size))
    o = ss2
    dmap = buf[o : o + sq1].reshape((size + 1, size))
    o += sq1
    cmap = buf[o : o + sq1].reshape((size + 1, size))
    o += sq1
    pp = buf[o : o + m + 1]
    o += m + 1
    qq = buf[o : o + m]
    o += m
    np_ = buf[o : o + m + 1]
    o += m + 1
    nq = buf[o : o + m]
    o += m
    w = buf[o : o + nn]
    o += nn
    zs = buf[o : o + nn]
    o += nn
    ss = buf[o : o + nn]
    o += nn
    ev = buf[o : o + size]
    o += size
    od = buf[o : o + size]
    last = -1.0
    for i in range(n):
        th = theta[i]
        if th == last:
            for a_ in range(size):
                for b_ in range(size):
                    out[i, a_, b_] = out[i - 1, a_, b_]
            continue
        last = th
        eff = _nb_nodes(th, glx, glw, w, zs, ss)
        back = th > math.pi
        _nb_phi(m, eff, phi, ws)
        a, b, c = _nb_dparams(eff)
        for col in range(size):
            for k in range(m + 1):
                pp[k] = 0.0
            for k in range(m):
                qq[k] = 0.0
            if col < m:
                pp[col] = 1.0
            else:
                qq[col - m] = 1.0
            for _ in range(p):
                _nb_apply_d(pp, qq, a, b, c, np_, nq)
                for k in range(m + 1):
                    pp[k] = np_[k]
                for k in range(m):
                    qq[k] = nq[k]
            for k in range(m + 1):
                dmap[k, col] = pp[k]
            for k in range(m):
                dmap[m + 1 + k, col] = qq[k]
        for rr in range(size + 1):
            for col in range(size):
                acc = 0.0
                for k in range(size):
                    acc += dmap[rr, k] * phi[k, col]
                # back segments take their data as [right, left]
                dst = (col + m) % size if back else col
                cmap[rr, dst] = acc
        for a_ in range(size):
            for b_ in range(size):
                out[i, a_, b_] = 0.0
        for k in range(nn):
            z = zs[k]
            for col in range(size):
                e = cmap[m, col]
                for kk in range(m - 1, -1, -1):
                    e = e * z + cmap[kk, col]
                o = cmap[2 * m, col]
                for kk in range(m - 2, -1, -1):
                    o = o * z + cmap[m + 1 + kk, col]
                ev[col] = e
                od[col] = o * ss[k]
            wk = w[k] / (0.5 * eff)
            for a_ in range(size):  # upper triangle (the matrix is symmetric)
                for b_ in range(a_, size):
                    out[i, a_, b_] += wk * (ev[a_] * ev[b_] + od[a_] * od[b_])
        for a_ in range(size):
            for b_ in range(a_ + 1, size):
                out[i, b_, a_] = out[i, a_, b_]
