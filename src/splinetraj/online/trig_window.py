"""The online window of trigonometric segments (``replace_via_point(method='trig')``).

One or two trigonometric segments of order m over the window, normalised by eq (7)
as a trajectory of their own; the knot's free derivatives minimise the squared jerk
with the segments' exact Gram matrices. The knot derivatives, the segments and their
evaluation constants come from one compiled call (``trig._kernels._nb_trig_window``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from numpy.typing import NDArray

from .._quadrature import gauss_legendre
from ..trig._kernels import _nb_trig_window
from ..trig.block import (
    _THETA_MAX,
    TrigonometricBlock,
    _quadrature_size,
    _unit_gram,
    check_theta,
    order_array,
)

__all__ = ["trig_window", "warm_caches"]

FloatArray = NDArray[np.float64]

#: Orders of the online window.
ORDERS = (3, 4)


def trig_window(
    times: tuple[float, ...],
    left: FloatArray,
    q: FloatArray,
    d: FloatArray | None,
    right: FloatArray | None,
    m: int,
) -> tuple[TrigonometricBlock, FloatArray]:
    """Trigonometric segments of order m over the window, normalised by eq (7) as a
    trajectory of their own: ``s = n pi / (m T_w)`` with n = 1 or 2 new segments
    and ``T_w`` the window length, so ``theta_1 + theta_2 = 2 pi / m``.

    Uses the trigonometric module's jerk Gram matrix ``Q(theta)`` (cached there per
    theta) in scaled data ``(h/2)**r y^(r)``, with which the squared jerk of a
    segment is ``(2/h)**5 x^T Q x``: the same structure as the polynomial (Hermite) window, so the
    min-jerk knot derivatives are the same small closed-form solve. The knot
    derivatives, the segments (the trigonometric family's coefficient kernel) and their
    evaluation constants are computed in one compiled call; the block is built
    without re-validation.
    """
    n = len(times) - 1
    s = n * math.pi / (m * (times[-1] - times[0]))
    hs = [times[i + 1] - times[i] for i in range(n)]
    theta_l = [s * h for h in hs]
    lim = _THETA_MAX[m]
    for th in theta_l:
        if not 0.0 < th <= lim:
            check_theta(np.array(theta_l), m, s)  # raises the producers' error
    nj = q.shape[0]
    # one compiled signature: C-contiguous, writable float64 arrays
    left = _plain(left)
    q = _plain(q)
    mode = 0  # 0: derivatives given; 1: min jerk, Gram matrices known; 2: computed here
    u1 = u2 = 1.0
    gram = gout = _DUMMY3
    if right is None:
        right = _DUMMY2
    elif d is None:
        right = _plain(right)
        u1, u2 = 0.5 * hs[0], 0.5 * hs[1]
        if abs(hs[0] - hs[1]) <= 1e-12 * (hs[0] + hs[1]):  # equalised: one cached matrix
            gram = _window_constants(m)[0]
            mode = 1
        else:
            key = (m, theta_l[0], theta_l[1])
            got = _GRAM_PAIRS.get(key)
            if got is not None:
                gram = got
                mode = 1
            else:
                gout = np.empty((2, 2 * m, 2 * m))
                mode = 2
    else:
        right = _plain(right)
    d = _DUMMY2 if d is None else _plain(d)
    _, glx, glw = _window_constants(m)
    theta = np.array(theta_l)
    scale = np.array([s] * n)
    kd = np.empty((n + 1, m, nj))
    coef = np.zeros((n, 2 * m, nj))
    par = np.empty((7, n))
    back = np.empty(n, dtype=np.bool_)
    _nb_trig_window(
        mode, gram, gout, glx, glw, u1, u2, left, q, d, right, theta, scale, kd, coef, par, back
    )
    if mode == 2:
        _remember(key, gout)
    block = TrigonometricBlock._from_kernel(theta, scale, order_array(n, m), coef, par, back)
    kd.setflags(write=False)
    return block, kd[1]  # a read-only view


#: Jerk Gram matrices of the two window segments, per (m, theta_1, theta_2) (exact
#: floats): a request on the same knots (``now`` before the window) reuses them.
#: Bounded (oldest dropped); dict operations are atomic, so threads may share it.
_GRAM_PAIRS: dict[tuple[int, float, float], FloatArray] = {}
_GRAM_PAIRS_MAX = 1024

def _remember(key: tuple[int, float, float], gram: FloatArray) -> None:
    """Store a new Gram pair (read-only), dropping the oldest entry when full."""
    gram.setflags(write=False)
    if len(_GRAM_PAIRS) >= _GRAM_PAIRS_MAX:
        try:
            _GRAM_PAIRS.pop(next(iter(_GRAM_PAIRS)), None)
        except (RuntimeError, StopIteration):  # another thread changed it meanwhile
            pass
    _GRAM_PAIRS[key] = gram


def _plain(a: FloatArray) -> FloatArray:
    """`a` as a C-contiguous writable float64 array (copied only if needed)."""
    f = a.flags
    if f.c_contiguous and f.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


#: Typed placeholders for the compiled window's unused array arguments.
_DUMMY2 = np.zeros((1, 1))
_DUMMY3 = np.zeros((1, 1, 1))


@cache
def _window_constants(m: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per order: the jerk Gram matrices of two segments of length ``pi/m`` (the
    halves of an equalised window), (2, 2m, 2m), and a Gauss-Legendre rule exact
    for any window segment (``theta < 2 pi / m``), read-only."""
    g = np.asarray(_unit_gram(m, 3, math.pi / m))
    pair = np.ascontiguousarray(np.stack((g, g)))
    pair.setflags(write=False)
    glx, glw = gauss_legendre(_quadrature_size(m, 2.0 * math.pi / m))
    return pair, glx, glw


def warm_caches() -> None:
    """Fill the process-wide caches the trig window uses (Gram matrix of the
    equalised halves, quadrature rule) and load its compiled kernel for every
    mode: call once at start-up, off the control loop."""
    for m in ORDERS:
        left = np.zeros((m, 1))
        right = np.zeros((m, 1))
        q = np.zeros(1)
        for times in ((0.0, 0.5, 1.0), (0.0, 0.3, 1.0)):
            trig_window(times, left, q, None, right, m)
        trig_window((0.0, 1.0), left, q, np.zeros((m - 1, 1)), None, m)
