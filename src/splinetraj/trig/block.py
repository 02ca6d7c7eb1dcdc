"""Trigonometric segments of order m (the paper's Definition 1, eqs 4-7) and their block.

A segment of order ``m`` on the normalised interval ``tau in [0, theta]`` is

``y(tau) = a_0 + sum_{k=1}^{m-1} (a_k cos k tau + b_k sin k tau) + a_m sin m (tau - gamma)``

with ``gamma = theta / 2`` (eq 6 for ``m`` constraints at each end); its ``2m``
coefficients are fixed by the derivatives ``0 .. m-1`` at both ends (its
end data). Normalised and real time are linked by one time scale ``s`` (rad/s):
``tau = s (t - t_i)``, so ``theta_i = s h_i`` and a real-time derivative of order
``r`` is ``s**r`` times the normalised one. The default ``s = n pi / (m T_tot)`` is
eq (7).

Representation
--------------
Raw coefficients in the basis of eq (5) are hopelessly ill-conditioned for short
normalised segments (the end-constraint matrix has condition ~1e11 at ``theta = 0.1``
for ``m = 4``). We centre the segment, ``u = tau - theta/2 in [-theta/2, theta/2]``,
and split the space into its even part ``{cos k u, k < m}`` and its odd part
``{sin k u, 1 <= k <= m}``. With

``z = sin^2(u/2) / sin^2(theta/4)  in [0, 1]``  and  ``S = sin(u) / sin(theta/2)``

the even part is a polynomial ``E(z)`` of degree ``m - 1`` and the odd part is
``S O(z)`` with ``O`` of degree ``m - 1``: ``y = E(z) + S O(z)``. With the scaled
derivative ``D = (theta/2) d/du`` this behaves like polynomial Hermite
interpolation on ``[-1, 1]`` (``z ~ v**2``, ``S ~ v`` with ``v = 2u/theta``), which
is well conditioned, and ``D`` maps the form into itself (even degree <= m,
odd degree <= m - 1)::

    D E(z)    = S * A * E'(z)                          A = (theta/2) cot(theta/4)
    D S O(z)  = B * [(1 - 2 c z) O(z) + 2 z (1 - c z) O'(z)]
                                                      B = (theta/2) / sin(theta/2)
                                                      c = sin^2(theta/4)

so the coefficients of every derivative are precomputed once per block and
evaluation costs one sine/cosine pair of ``u/2`` and Horner's rule, for any
derivative. At the knots ``z = 1, S = +-1``, so the ``2m x 2m`` end-constraint system
splits into two ``m x m`` systems (even and odd data).

Segments longer than ``pi`` use the same form centred on the complementary arc
(``u = pi``, length ``2 pi - theta``), where the two knots are close together on
the circle: ``z = cos^2(u/2) / cos^2(theta/4)``, ``S = -sin(u) / sin(theta/2)``.
This keeps the knot constraints accurate up to ``theta = 1.9 pi`` (order 4);
see :func:`theta_limits` and docs/trig.md for the measured accuracy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._quadrature import gauss_legendre
from .._sampled import MONOTONE_ORDERS as _MONOTONE_ORDERS
from .._sampled import SAMPLE_GRID as _SAMPLE_GRID
from .._validation import field_array, overflow_guard
from ..exceptions import IllConditionedError, InputError
from ..segments import SegmentBlock, readonly, register_block
from ._eval_kernels import (
    _EVALUATE_BY_ORDER,
    _nb_evaluate,
    _nb_evaluate_times,
    _nb_state,
    _nb_state_at,
    front_scale,
    overshoot_ratio,
    screen,
    screen_m4,
)
from ._extreme_kernels import trig_extremes, trig_extremes_m4
from ._gram_kernels import _nb_cost, _nb_grams
from ._kernels import _COEFFICIENTS_BY_ORDER, _nb_coefficients, _nb_derivative_sets, _nb_setup

__all__ = [
    "TrigonometricBlock",
    "theta_limits",
    "ACCURACY",
    "TWO_PI",
    "build_block",
    "check_theta",
    "default_scale",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

TWO_PI = 2.0 * math.pi


def _effective(theta: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Length of the arc the representation is centred on, and which segments are "back".

    For ``theta <= pi`` the (E, O) form is centred on the segment's midpoint; for
    ``theta > pi`` on the midpoint of the complementary arc ``u = pi`` (length
    ``phi = 2 pi - theta``), where the two knots are close together on the circle:
    there the end-value problem is the well-conditioned short one of length ``phi``
    and the segment's interior is an extrapolation (intrinsically large values
    when ``phi`` is small). With ``psi = u - pi``: ``z = cos^2(u/2) / cos^2(theta/4)``,
    ``S = -sin(u) / sin(theta/2)``.
    """
    back = theta > math.pi
    return np.where(back, TWO_PI - theta, theta), back


def _segment_coefficients(
    m: int, theta: FloatArray, scale: FloatArray, kd: FloatArray
) -> FloatArray:
    """(E, O) coefficients (n, 2m, nj) of segments with end data ``kd`` (n+1, m, nj)."""
    out = np.empty((theta.shape[0], 2 * m, kd.shape[2]))  # the kernel writes every entry
    kd = np.ascontiguousarray(kd)
    fast = _COEFFICIENTS_BY_ORDER.get(m)
    if fast is not None:
        fast(theta, scale, kd, out)
    else:
        _nb_coefficients(m, m, theta, scale, kd, out)
    return out


def _quadrature_size(m: int, theta: float) -> int:
    """Gauss-Legendre nodes on ``u in [0, theta/2]`` for integrands of degree 2m in u.

    The integrand is an entire function with frequency <= 2m on an interval of
    half-length theta/4; this many nodes make the rule exact to rounding
    (checked in the tests against a rule three times larger).
    """
    return m + 6 + int(math.ceil(2.5 * theta))


def _segment_grams(m: int, p: int, theta: FloatArray) -> FloatArray:
    """Dimensionless segment Gram matrices (n, 2m, 2m), see `_nb_grams`."""
    glx, glw = gauss_legendre(_quadrature_size(m, float(theta.max())))
    out = np.empty((theta.shape[0], 2 * m, 2 * m))
    _nb_grams(m, p, np.ascontiguousarray(theta), glx, glw, out)
    return out


@lru_cache(maxsize=256)
def _unit_gram(m: int, p: int, theta: float) -> FloatArray:
    """`_segment_grams` for one length, cached (equal intervals: one matrix)."""
    return readonly(_segment_grams(m, p, np.array([theta]))[0])


def theta_limits(order: int) -> tuple[float, float]:
    """The range of normalised segment lengths accepted for `order`.

    Above the upper limit the knot constraints are no longer reproduced to
    ``ACCURACY`` relative to the data (measured, see docs/trig.md) and the
    producers raise :class:`~splinetraj.exceptions.IllConditionedError`; at and
    above ``2 pi`` the segment does not exist (InputError).

    Examples
    --------
    >>> lo, hi = theta_limits(4)
    >>> lo, round(hi, 3)
    (0.0, 5.969)
    """
    return 0.0, _THETA_MAX[order]


#: Relative accuracy promised for the knot constraints (docs/trig.md has the table).
ACCURACY = 1e-9

#: Largest normalised segment length with measured accuracy <= ACCURACY, per order.
_THETA_MAX = {2: 6.2, 3: 6.1, 4: 1.9 * math.pi, 5: 5.2, 6: 4.0}


# ----------------------------------------------------------------------------
# The segment block
# ----------------------------------------------------------------------------
@register_block
class TrigonometricBlock(SegmentBlock):
    """Trigonometric segments of order ``m_i`` (Definition 1), each with its own scale.

    Parameters
    ----------
    theta : (n_segments,) array
        Normalised length of each segment, radians, in ``(0, 2 pi)``.
    time_scale : (n_segments,) array
        ``s_i`` in rad/s: ``tau = s_i * x`` for local time ``x`` (seconds).
    order : (n_segments,) int array
        Order ``m_i`` of each segment (``2 m_i`` coefficients).
    coefficients : (n_segments, 2 M, n_joints) array
        The (E, O) form (module docstring) of each segment, ``M >= max(order)``:
        ``[E_0 .. E_{M-1}, O_0 .. O_{M-1}]`` in the position unit, zero-padded
        above each segment's own order. Segments with ``theta > pi`` use the
        form centred on the complementary arc.

    Notes
    -----
    The block never uses the segment's end time: a segment evaluates from its
    start, its ``theta`` and ``s`` only, so cutting it short changes nothing.
    Coefficients of every derivative are computed once (lazily) per block.
    """

    kind = "trigonometric"
    __slots__ = (
        "_theta", "_s", "_order", "_c", "_big_m",
        "_par", "_back",
        "_stack_cache",
    )

    def __init__(
        self, theta: ArrayLike, time_scale: ArrayLike, order: ArrayLike, coefficients: ArrayLike
    ) -> None:
        th = np.asarray(theta, dtype=np.float64)
        s = np.asarray(time_scale, dtype=np.float64)
        o = np.asarray(order, dtype=np.intp)
        c = np.asarray(coefficients, dtype=np.float64)
        if c.ndim != 3 or c.shape[1] % 2 or c.shape[1] < 2:
            raise ValueError(f"coefficients must be (n_segments, 2M, n_joints); got {c.shape}")
        n = c.shape[0]
        if th.shape != (n,) or s.shape != (n,) or o.shape != (n,):
            raise ValueError("theta, time_scale and order need one entry per segment")
        big_m = c.shape[1] // 2
        if n and (o.min() < 1 or o.max() > big_m):
            raise ValueError(f"orders must lie in 1..{big_m}")
        if n and not (np.all(th > 0) and np.all(th < TWO_PI) and np.all(s > 0)):
            raise ValueError("theta must lie in (0, 2 pi) and time_scale be > 0")
        with overflow_guard("the segment lengths (`theta`, `time_scale`)"):
            # theta below ~1e-153: 1 / sin(theta/4)**2 divides by zero in `_nb_setup`
            self._setup(th.copy(), s.copy(), o.copy(), c.copy())

    @classmethod
    def _trusted(
        cls, theta: FloatArray, time_scale: FloatArray, order: NDArray[np.intp], c: FloatArray
    ) -> TrigonometricBlock:
        """Build from arrays already validated (and owned, or read-only) by a producer."""
        obj = cls.__new__(cls)
        obj._setup(theta, time_scale, order, c)
        return obj

    def _setup(
        self, th: FloatArray, s: FloatArray, o: NDArray[np.intp], c: FloatArray
    ) -> None:
        self._theta = readonly(th)
        self._s = readonly(s)
        self._order = readonly(o)
        self._c = readonly(c)
        self._big_m = c.shape[1] // 2
        n = th.shape[0]
        par = np.empty((7, n))
        back = np.empty(n, dtype=np.bool_)
        _nb_setup(self._theta, self._s, par, back)
        self._set_params(par, back)

    def _set_params(self, par: FloatArray, back: NDArray[np.bool_]) -> None:
        self._par = par  # (7, n): half, inv_c, inv_sh, rate, A, B, c (see `_nb_setup`)
        self._back = back
        self._stack_cache: FloatArray | None = None

    # ------------------------------------------------------------ properties
    @property
    def n_segments(self) -> int:
        return self._c.shape[0]

    @property
    def n_joints(self) -> int:
        return self._c.shape[2]

    @property
    def theta(self) -> FloatArray:
        """Normalised segment lengths (rad), read-only."""
        return self._theta

    @property
    def time_scale(self) -> FloatArray:
        """Time scale ``s_i`` of each segment (rad/s), read-only."""
        return self._s

    @property
    def order(self) -> NDArray[np.intp]:
        """Order ``m_i`` of each segment, read-only."""
        return self._order

    @property
    def coefficients(self) -> FloatArray:
        """(n_segments, 2M, n_joints) (E, O) coefficients, read-only."""
        return self._c

    # ------------------------------------------------------------ derivatives
    def derivative_form(self, max_derivative: int) -> tuple[FloatArray, FloatArray]:
        """The block's own evaluation form, read-only: the (E, O) coefficients of
        real-time derivatives ``0..R`` (``R >= max_derivative``), (n, R+1, 2M+1, nj),
        and the per-segment constants ``half, inv_c, inv_sh``, (3, n), with which
        derivative ``r`` at local time ``x`` is ``E_r(z) + S O_r(z)``, ``w = (s x -
        half) / 2``, ``z = sin(w)**2 inv_c``, ``S = 2 inv_sh sin(w) cos(w)`` (front
        segments; module docstring)."""
        return self._stack(max_derivative), self._par[:3]

    def _stack(self, max_derivative: int) -> FloatArray:
        """(n, R+1, 2M+1, nj): ``[E_0..E_M, O_0..O_{M-1}]`` of real-time derivatives 0..R.

        Computed once per block (lazily, for the highest derivative asked so far).
        """
        got = self._stack_cache
        if got is not None and got.shape[1] > max_derivative:
            return got
        r_max = max(max_derivative, 3)
        out = np.empty((self.n_segments, r_max + 1, 2 * self._big_m + 1, self.n_joints))
        _nb_derivative_sets(self._c, self._par, r_max, out)
        out = readonly(out)
        self._stack_cache = out  # benign race: same value
        return out

    def evaluate(
        self, seg: IntArray, x: FloatArray, derivatives: Sequence[int]
    ) -> list[FloatArray]:
        derivs = np.asarray(derivatives, dtype=np.intp)
        stack = self._stack(int(derivs.max()) if derivs.size else 0)
        out = np.empty((derivs.size, x.shape[0], self.n_joints))
        kernel = _EVALUATE_BY_ORDER.get(self._big_m, (_nb_evaluate,))[0]
        kernel(
            stack, self._s, self._par, self._back,
            np.ascontiguousarray(seg, dtype=np.intp), np.ascontiguousarray(x, dtype=np.float64),
            derivs, out,
        )
        return list(out)

    def evaluate_times(
        self, breaks: FloatArray, t: FloatArray, derivatives: Sequence[int]
    ) -> tuple[list[FloatArray], int]:
        derivs = np.asarray(derivatives, dtype=np.intp)
        stack = self._stack(int(derivs.max()) if derivs.size else 0)
        out = np.empty((derivs.size, t.shape[0], self.n_joints))
        kernel = _EVALUATE_BY_ORDER.get(self._big_m, (None, _nb_evaluate_times))[1]
        bad = kernel(
            breaks, stack, self._s, self._par, self._back,
            np.ascontiguousarray(t, dtype=np.float64), derivs, out,
        )
        return list(out), int(bad)

    def state_at(
        self, breaks: FloatArray, t: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        stack = self._stack_cache
        if stack is None or stack.shape[1] <= max_derivative:
            stack = self._stack(max_derivative)
        if out is None:
            out = np.empty((max_derivative + 1, stack.shape[3]))
        if _nb_state_at(breaks, stack, self._s, self._par, self._back, t, out):
            return out
        return out[:0]

    def overshoot_ratio(self, breaks: FloatArray, knots: FloatArray,
                        samples: int) -> tuple[float, int, int]:
        """(ratio, segment, joint): the largest distance by which a segment's position
        leaves the range of its two knots (`knots` (n_knots, n_joints) at times `breaks`)
        relative to the span of that joint's knots, at `samples` equally spaced interior
        points per segment (a lower bound); joints whose knots are all equal are skipped."""
        where = np.zeros(2, dtype=np.intp)
        ratio = overshoot_ratio(self._stack(0), self._s, self._par, self._back,
                                np.ascontiguousarray(breaks, dtype=np.float64),
                                np.ascontiguousarray(knots, dtype=np.float64), int(samples), where)
        return float(ratio), int(where[0]), int(where[1])

    def screen(self, knots: FloatArray, lengths: FloatArray) -> tuple[float, FloatArray, bool]:
        """``(largest, per segment, finite)``: upper bounds of :meth:`overshoot_ratio`'s
        ratio on each segment whatever its samples (inf on back segments, NaN for NaN
        coefficients), and whether :meth:`proves_finite` holds for segments
        ``0..n-1`` of local `lengths`, from the coefficients alone, in one pass (no
        derivative stack).

        In ``w = 1 - z in [0, 1]`` (front segments) the parts are ``E = sum_k e_k w**k``
        and ``O = sum_k o_k w**k`` (``e_k = (-1)**k sum_{j>=k} C(j, k) E_j``, same for O);
        ``e_0 +- o_0`` are the segment's end values (``w = 0``, ``S = +-1``) and
        ``|S| <= 1``, so ``y <= e_0 + |o_0| + sum_{k>=1} max(e_k, 0) + sum_{k>=1} |o_k|``
        and ``y >= e_0 - |o_0| + sum_{k>=1} min(e_k, 0) - sum_{k>=1} |o_k|``. The shift
        and these sums round by less than ``M 2**M eps sum|c|``, the check's evaluation
        (computed ``0 <= z, |S| <= 1 + 4 eps``) by less than ``(2M + 4) eps sum|c|``:
        ``4**M 1e-12 (sum|c| + |knots|)`` is added for both, and the ratio to the span
        is raised by 1e-12 for its own rounding, so a bound ``<= r`` proves that the
        check's computed ratio is ``<= r`` too. `finite` uses the largest
        ``N = sum_k |c_k|`` of a segment and joint itself (see :meth:`proves_finite`).
        """
        out = np.empty(self.n_segments)
        fin = np.empty(1)
        kernel = screen_m4 if self._big_m == 4 else screen
        top = kernel(self._c, self._par, self._back, self._s, self._theta,
                     np.ascontiguousarray(lengths, dtype=np.float64),
                     np.ascontiguousarray(knots, dtype=np.float64), _growth(self._big_m),
                     out, fin)
        return float(top), out, bool(self.n_segments and fin[0] < 1e300)

    def extremes(
        self, rows: IntArray, lengths: FloatArray, derivatives: Sequence[int], *,
        times: bool = True,
    ) -> dict[int, tuple[FloatArray, ...]]:
        """:func:`splinetraj._sampled.sampled_extremes` (samples, safeguarded Newton,
        sub-cell bounds with :meth:`derivative_bound`), compiled: every segment, joint
        and derivative in one pass, the same bits (`_extreme_kernels`)."""
        orders = np.asarray(list(derivatives), dtype=np.intp)
        rows = np.ascontiguousarray(rows, dtype=np.intp)
        h = np.ascontiguousarray(lengths, dtype=np.float64)
        if orders.size == 0:
            return {}
        big_m = self._big_m
        zpow, smax = self._bound_scales(rows)
        out = np.empty((orders.size, 6, rows.size, self.n_joints))
        grid, lin, n_refine = _SAMPLE_GRID
        d3 = ((h / (grid.size - 1)) / (lin.size - 1)) ** 3  # sampled_extremes' d**3
        kernel = trig_extremes_m4 if big_m == 4 else trig_extremes
        stack = self._stack(int(orders.max()) + 1 + _MONOTONE_ORDERS)  # the bounds' orders
        kernel(stack, self._s, self._par, self._back, rows, h, orders, grid, lin, n_refine,
               np.ascontiguousarray(d3), np.ascontiguousarray(zpow), smax, out)
        return {int(r): tuple(out[a]) for a, r in enumerate(orders)}

    def _bound_scales(self, rows: NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
        """``z_max**k`` (k = 0..M) and ``S_max`` per segment `rows` (1 on front
        segments), the scales of :meth:`derivative_bound`'s sums."""
        back = self._back[rows]
        if not back.any():  # front segments only: 1.0**k, without the powers
            return np.ones((rows.size, self._big_m + 1)), np.ones(rows.size)
        z_max = np.where(back, self._par[1, rows], 1.0)
        s_max = np.where(back, np.abs(self._par[2, rows]), 1.0)
        return z_max[:, None] ** np.arange(self._big_m + 1), s_max

    def derivative_bound(self, rows: IntArray, derivative: int) -> FloatArray:
        """Upper bound of ``|derivative|`` over each segment `rows`, (len(rows), nj).

        On a segment ``y^(r) = E(z) + S O(z)`` with ``0 <= z <= 1``, ``|S| <= 1``
        (front segments) or ``1 <= z <= 1/cos^2(theta/4)``, ``|S| <= 1/|sin(theta/2)|``
        (back segments, `_nb_zs`), so ``sum |E_k| z_max^k + S_max sum |O_k| z_max^k``
        bounds it; the factor ``1 + 1e-12`` covers the rounding of these sums.
        """
        rows = np.asarray(rows, dtype=np.intp)
        big_m = self._big_m
        c = self._stack(derivative)[rows, derivative]  # (k, 2M+1, nj)
        powers, s_max = self._bound_scales(rows)
        even = (np.abs(c[:, : big_m + 1]) * powers[:, :, None]).sum(axis=1)
        odd = (np.abs(c[:, big_m + 1 :]) * powers[:, :big_m, None]).sum(axis=1)
        return (even + s_max[:, None] * odd) * (1.0 + 1e-12)

    def longest(self, rows: IntArray) -> FloatArray:
        """``theta / s``: a segment is its own arc. Beyond it a front segment's
        evaluation (sine and cosine of ``u/2`` for ``|u/2| <= pi/4``) is not the
        segment's function, and :meth:`derivative_bound` (``z <= 1``) is no bound."""
        rows = np.asarray(rows, dtype=np.intp)
        return self._theta[rows] / self._s[rows]

    def proves_finite(self, rows: IntArray | None, lengths: FloatArray) -> bool:
        """True when position..jerk of front segments no longer than their own
        ``theta / s`` are provably finite (False: unknown).

        There (``theta <= pi``) ``0 <= z <= 1`` and ``|S| <= 1``, so
        ``N = sum_k |E_k| + sum_k |O_k|`` bounds ``|E(z) + S O(z)|``. One ``D`` step
        (`_nb_derivative_sets`: odd part ``A (k+1) E_{k+1}``, even part
        ``B [(2k+1) O_k - 2c k O_{k-1}]``) multiplies ``N`` by at most
        ``max(A M, B (2M - 1 + 2 c M)) <= (pi/2) (3M - 1) = K`` (``A <= 2``,
        ``B <= pi/2``, ``c <= 1/2`` for ``theta <= pi``; 1 % added for their rounding),
        and a real-time derivative is ``rate = 2 s / theta`` times one: derivative
        ``r <= 3`` is at most ``N max(1, rate K)**3 <= (2M + 1) max|c| max(1, rate K)**3``
        (`front_scale`; :meth:`screen` uses N itself). Below 1e300 (eight decades under
        overflow, far more than the relative rounding, ~1e-13, of the stack and of
        Horner's rule with the computed ``z, |S| <= 1 + 4 eps``; lengths up to
        ``(1 + 1e-9) theta / s`` add as little) every value is finite. Any back segment
        or longer segment: False.
        """
        if lengths.size == 0 or self._c.size == 0:
            return False
        rows = np.arange(lengths.size, dtype=np.intp) if rows is None else rows
        size = front_scale(self._c, self._par, self._back, self._s, self._theta, rows,
                           lengths, _growth(self._big_m))
        return float(size) * (2 * self._big_m + 1) < 1e300  # NaN and inf: False

    def state(
        self, seg: int, x: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        stack = self._stack_cache
        if stack is None or stack.shape[1] <= max_derivative:
            stack = self._stack(max_derivative)
        if out is None:
            out = np.empty((max_derivative + 1, stack.shape[3]))
        _nb_state(stack, self._s, self._par, self._back, seg, x, out)
        return out

    # ------------------------------------------------------------ structure
    def scale_time(self, factor: float) -> TrigonometricBlock:
        return TrigonometricBlock._trusted(
            self._theta, self._s / float(factor), self._order, self._c
        )

    def take(self, indices: Sequence[int] | IntArray) -> TrigonometricBlock:
        idx = np.asarray(indices, dtype=np.intp)
        return TrigonometricBlock._trusted(
            self._theta[idx], self._s[idx], self._order[idx], self._c[idx]
        )

    @classmethod
    def concatenate(cls, blocks: Sequence[SegmentBlock]) -> TrigonometricBlock:
        trig = [b for b in blocks if isinstance(b, TrigonometricBlock)]
        if len(trig) != len(blocks) or not trig:
            raise TypeError("TrigonometricBlock.concatenate takes trigonometric blocks only")
        big_m = max(b._big_m for b in trig)
        parts = []
        for b in trig:
            c = b._c
            if b._big_m < big_m:
                pad = np.zeros((c.shape[0], 2 * big_m, c.shape[2]))
                pad[:, : b._big_m] = c[:, : b._big_m]
                pad[:, big_m : big_m + b._big_m] = c[:, b._big_m :]
                c = pad
            parts.append(c)
        return cls(
            np.concatenate([b._theta for b in trig]),
            np.concatenate([b._s for b in trig]),
            np.concatenate([b._order for b in trig]),
            np.concatenate(parts, axis=0),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "theta": self._theta.tolist(),
            "time_scale": self._s.tolist(),
            "order": self._order.tolist(),
            "coefficients": self._c.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrigonometricBlock:
        return cls(
            field_array(data.get("theta"), "theta", ndim=1),
            field_array(data.get("time_scale"), "time_scale", ndim=1),
            field_array(data.get("order"), "order", kind="int", ndim=1),
            field_array(data.get("coefficients"), "coefficients", ndim=3, nonempty=True),
        )

    def cost(
        self, derivative: int, rows: IntArray | None = None, lengths: FloatArray | None = None
    ) -> FloatArray:
        """Exact ``int (y^(r)(t))^2 dt`` over the segments `rows` (all when None),
        ``(len(rows), n_joints)``; `lengths` is not needed (a segment's length is
        ``theta / time_scale``).

        Gauss-Legendre quadrature exact to rounding for these integrands
        (trigonometric polynomials of degree <= 2m on each segment).
        """
        p = derivative
        stack = self._stack(p)
        out = np.empty((self.n_segments, self.n_joints))
        if self.n_segments:
            glx, glw = gauss_legendre(_quadrature_size(self._big_m, float(self._theta.max())))
            _nb_cost(stack, p, self._theta, self._s, glx, glw, out)
        return out if rows is None else out[np.asarray(rows, dtype=np.intp)]


class WindowBlock(TrigonometricBlock):
    """The online window's block (``online.trig_window``): every array a view of the
    window kernel's read-only buffer. What evaluation reads (time scales, evaluation
    constants, derivative tables) is viewed when the block is made; the segment
    lengths and the (E, O) coefficients, which only structural operations read
    (``take``, ``concatenate``, ``to_dict``, bounds, tables beyond those computed),
    are viewed from the buffer when first asked for (no computation: a slice)."""

    __slots__ = ("_buf", "_lay", "_theta_view", "_c_view")
    _buf: FloatArray
    _lay: tuple[int, ...]
    _theta_view: FloatArray | None
    _c_view: FloatArray | None

    @classmethod
    def _from_slot(cls, fixed: tuple[Any, ...], slot: tuple[Any, ...]) -> WindowBlock:
        """The block of a filled window slot ``(buffer, breaks, knot data, the whole
        buffer read-only, time scales, evaluation constants, derivative stack)``
        (``online.trig_window``) and the constants of its kind, ``(layout, order,
        back, M)``; `layout`: ``(theta end, coefficients start, end, n, 2M, nj)`` in
        the whole buffer."""
        obj = cls.__new__(cls)
        _, _, _, obj._buf, obj._s, obj._par, obj._stack_cache = slot
        obj._lay, obj._order, obj._back, obj._big_m = fixed
        obj._theta_view = None
        obj._c_view = None
        return obj

    @property  # type: ignore[override]
    def _theta(self) -> FloatArray:
        got = self._theta_view
        if got is None:
            got = self._theta_view = self._buf[: self._lay[0]]
        return got

    @_theta.setter
    def _theta(self, value: FloatArray) -> None:
        self._theta_view = value

    @property  # type: ignore[override]
    def _c(self) -> FloatArray:
        got = self._c_view
        if got is None:
            _, start, end, n, size, nj = self._lay
            got = self._c_view = self._buf[start:end].reshape(n, size, nj)
        return got

    @_c.setter
    def _c(self, value: FloatArray) -> None:
        self._c_view = value

    @property
    def n_segments(self) -> int:
        return self._lay[3]

    @property
    def n_joints(self) -> int:
        return self._lay[5]


def default_scale(t: FloatArray, m: int) -> float:
    """Eq (7) for validated knot times `t`: ``n pi / (m T_tot)`` rad/s."""
    n = t.size - 1
    return n * math.pi / (m * float(t[-1] - t[0]))


def range_safe_scale(t: FloatArray, m: int) -> float | None:
    """``pi / h_max`` if eq (7) gives some segment of order `m` at knot times `t` a
    ``theta > pi`` (then it is smaller), else None (eq (7) stands)."""
    h_max = float((t[1:] - t[:-1]).max())
    return math.pi / h_max if default_scale(t, m) * h_max > math.pi else None


def check_theta(theta: FloatArray, m: int, s: float) -> None:
    """Raise for segments that do not exist or cannot be computed accurately."""
    limit = _THETA_MAX[m]  # < 2 pi
    if theta.shape[0] and theta.min() > 0.0 and theta.max() <= limit:
        return  # every segment fine (a NaN makes both comparisons false)
    bad = ~(theta < TWO_PI) | ~(theta > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"segment {i} has normalised length theta={float(theta[i])!r} rad outside (0, 2 pi) "
            f"(time_scale={s!r} rad/s, interval {float(theta[i]) / s!r} s); choose a smaller "
            "`time_scale`"
        )
    bad = theta > limit
    if bad.any():
        i = int(np.argmax(bad))
        raise IllConditionedError(
            f"segment {i} has normalised length theta={float(theta[i]):.6g} rad > {limit:.6g}: "
            f"an order-{m} segment this close to 2 pi cannot reproduce its knot constraints to "
            f"{ACCURACY:g} relative (docs/trig.md); choose a smaller `time_scale` "
            f"(now {s!r} rad/s) or add a knot inside interval {i}"
        )


def build_block(h: FloatArray, kd: FloatArray, m: int, s: float) -> TrigonometricBlock:
    """Segments of order m from end data ``kd`` (n+1, m, nj) on intervals ``h``."""
    theta = s * h
    check_theta(theta, m, s)
    n = h.size
    scale = np.full(n, s)
    coeffs = _segment_coefficients(m, theta, scale, kd)
    return TrigonometricBlock._trusted(theta, scale, order_array(n, m), coeffs)


def _growth(big_m: int) -> float:
    """``K = (pi/2) (3M - 1)`` plus 1 %: how much one ``D`` step may multiply ``N``
    (:meth:`TrigonometricBlock.proves_finite`)."""
    return 1.01 * 0.5 * math.pi * (3 * big_m - 1)


@lru_cache(maxsize=64)
def order_array(n: int, m: int) -> NDArray[np.intp]:
    """Read-only ``full(n, m)`` (blocks never write their order array)."""
    return readonly(np.full(n, m, dtype=np.intp))
