"""Segment blocks: the storage and vectorised evaluation of one family of segments.

A :class:`~splinetraj.Trajectory` is a sequence of segments over breakpoints
``t_0 < ... < t_n``. Segments of one family (polynomials of any degree, or
trigonometric segments of any order) live together in one *block*, which
evaluates all samples that fall in its segments with a few array operations.
A trajectory holds a few blocks (one per producer call: :meth:`Trajectory.splice`
appends one and merges blocks of a family beyond `MAX_BLOCKS`), so evaluation loops
over blocks, never over segments or samples.

Every block works in *local time*: ``x = t - t_start`` of the segment, in
seconds. A block never looks at the segment's end time, so a segment cut short
(e.g. when a replanned trajectory takes over in its middle) evaluates exactly
as before, bit for bit.

The protocol below is what a new family implements (docs/architecture.md).
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from collections.abc import Sequence
from math import factorial
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from . import _kernels, _root_kernels
from ._quadrature import gauss_legendre
from ._sampled import sampled_extremes
from ._validation import field_array
from .exceptions import InputError

__all__ = ["SegmentBlock", "PolynomialBlock", "BLOCK_TYPES", "register_block",
           "derivative_factors", "compact_blocks", "MAX_BLOCKS"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Families known to :meth:`SegmentBlock.from_dict`, by ``kind``.
BLOCK_TYPES: dict[str, type[SegmentBlock]] = {}


#: The modules that define (and register) the package's own families besides
#: PolynomialBlock. ``import splinetraj`` imports none of them (start-up time), so a
#: saved file's ``kind`` must be able to load its family's module on demand.
_BUILTIN_FAMILY_MODULES = {"trigonometric": "splinetraj.trig.block"}


def register_block(cls: type[SegmentBlock]) -> type[SegmentBlock]:
    """Class decorator: make a block family loadable by its ``kind``."""
    BLOCK_TYPES[cls.kind] = cls
    return cls


def block_type(kind: object) -> type[SegmentBlock] | None:
    """The registered family of `kind` (importing a built-in family's module on first
    use), or None if there is none."""
    if not isinstance(kind, str):
        return None
    cls = BLOCK_TYPES.get(kind)
    if cls is None and kind in _BUILTIN_FAMILY_MODULES:
        importlib.import_module(_BUILTIN_FAMILY_MODULES[kind])
        cls = BLOCK_TYPES.get(kind)
    return cls


def readonly(arr: NDArray[Any]) -> NDArray[Any]:
    """Return `arr` (C-contiguous) flagged read-only."""
    arr = np.ascontiguousarray(arr)
    arr.setflags(write=False)
    return arr


class SegmentBlock(ABC):
    """Storage for ``n_segments`` segments of one family, all with ``n_joints`` joints.

    Subclasses are immutable; `take` and `concatenate` make new blocks.
    """

    kind: ClassVar[str]

    @property
    @abstractmethod
    def n_segments(self) -> int: ...

    @property
    @abstractmethod
    def n_joints(self) -> int: ...

    @abstractmethod
    def evaluate(
        self, seg: IntArray, x: FloatArray, derivatives: Sequence[int]
    ) -> list[FloatArray]:
        """Evaluate the listed derivatives of segments ``seg[k]`` at local times ``x[k]``.

        Parameters
        ----------
        seg : (n_samples,) int array
            Segment index within this block for each sample.
        x : (n_samples,) float array
            Local time (seconds since the segment's start) for each sample.
        derivatives : sequence of int
            Derivative orders wanted (0 = position); evaluated in one pass.

        Returns
        -------
        list of (n_samples, n_joints) float arrays, one per entry of `derivatives`.
        """

    def evaluate_times(
        self, breaks: FloatArray, t: FloatArray, derivatives: Sequence[int]
    ) -> tuple[list[FloatArray], int] | None:
        """Optional fast path when this block holds every segment of a trajectory,
        in order: locate and evaluate times `t` in one pass.

        Returns ``(values, bad)`` where `bad` is the index of the first time outside
        ``[breaks[0], breaks[-1]]`` or NaN (values then undefined), or -1; or None
        if the family has no such path (the trajectory then locates samples itself
        and calls :meth:`evaluate`).
        """
        return None

    def state_at(
        self, breaks: FloatArray, t: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray | None:
        """Optional fast path of :meth:`state` when this block holds every segment
        of a trajectory in order: ``(max_derivative+1, n_joints)`` (into `out` if
        given), or an empty ``(0, n_joints)`` array when `t` is outside the domain.
        None: no fast path."""
        return None

    def derivative_bound(self, rows: IntArray, derivative: int) -> FloatArray | None:
        """Optional: an upper bound of ``|derivative|`` over each of the segments
        `rows` (whole closed segment), ``(len(rows), n_joints)``; None if the family
        has none (limit checks then estimate one from samples)."""
        return None

    def longest(self, rows: IntArray) -> FloatArray | None:
        """Optional: the longest local length (seconds) on which each of the segments
        `rows` is defined, ``(len(rows),)``; None (the default): any length. A
        trajectory refuses a longer segment (:func:`~splinetraj._validation.as_segment_tables`)."""
        return None

    def proves_finite(self, rows: IntArray | None, lengths: FloatArray) -> bool:
        """Optional: True when a bound from the coefficients alone proves that
        position..jerk of the segments `rows` (all when None; local lengths `lengths`,
        seconds) evaluate to finite numbers everywhere on them; False when the bound is
        inconclusive (the caller then evaluates them: ``check_segments_finite``)."""
        return False

    def extremes(
        self, rows: IntArray, lengths: FloatArray, derivatives: Sequence[int], *,
        times: bool = True,
    ) -> dict[int, tuple[FloatArray, ...]]:
        """Extreme values of each derivative on the closed segments `rows` of lengths
        `lengths` (seconds), one-sided at their ends.

        Returns, per derivative ``r``, ``(max_value, max_x, min_value, min_x,
        max_accuracy, min_accuracy)``, each ``(len(rows), n_joints)``, with ``x`` in local
        time (seconds; left 0 when ``times=False``) and the accuracies how far the true
        maximum / minimum may lie beyond the reported one (0: rounding only). This
        default samples each segment, refines every bracketed stationary point by
        safeguarded Newton steps and bounds what an unbracketed one could add with
        :meth:`derivative_bound`
        (:func:`splinetraj._sampled.sampled_extremes`); families with closed forms
        override it. Non-finite coefficients give non-finite extremes, quietly (a
        check fails on them; numpy's warnings would only repeat it).
        """
        with np.errstate(invalid="ignore", over="ignore"):
            return sampled_extremes(self, np.asarray(rows, dtype=np.intp), lengths,
                                    derivatives)

    def cost(
        self, derivative: int, rows: IntArray | None = None, lengths: FloatArray | None = None
    ) -> FloatArray:
        """``int_0^h (y^(r)(x))^2 dx`` per segment and joint, ``(len(rows), n_joints)``
        (all segments when `rows` is None), for segments of lengths `lengths`: the
        objective of the knot optimisation (r = 3: squared jerk). Families implement it
        exactly; this default raises NotImplementedError."""
        raise NotImplementedError(f"the {self.kind!r} family has no exact cost")

    @abstractmethod
    def state(
        self, seg: int, x: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        """Derivatives ``0..max_derivative`` of one segment at one local time.

        The control-loop path: returns ``(max_derivative + 1, n_joints)``, written
        into `out` (C-contiguous float64 of that shape) if given.
        """

    @abstractmethod
    def scale_time(self, factor: float) -> SegmentBlock:
        """A new block traversing the same paths ``factor`` times slower.

        The new segment ``p'(x) = p(x / factor)`` on a segment ``factor`` times
        longer: derivative ``r`` is divided by ``factor**r``.
        """

    @abstractmethod
    def take(self, indices: Sequence[int] | IntArray) -> SegmentBlock:
        """A new block holding the segments ``indices`` of this one, in that order."""

    @classmethod
    @abstractmethod
    def concatenate(cls, blocks: Sequence[SegmentBlock]) -> SegmentBlock:
        """A new block holding the segments of `blocks` one after the other."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists of floats) from which `from_dict` rebuilds the block exactly."""

    @classmethod
    @abstractmethod
    def from_dict(cls, data: dict[str, Any]) -> SegmentBlock: ...


def derivative_factors(degree: int, order: int) -> FloatArray:
    """``k!/(k-order)!`` for k = order..degree (the multipliers of ``d^order x^k``)."""
    return np.array(
        [factorial(k) / factorial(k - order) for k in range(order, degree + 1)], dtype=float
    )


@register_block
class PolynomialBlock(SegmentBlock):
    """Polynomial segments ``p(x) = sum_k c[k] x**k`` in local time ``x`` (seconds).

    Parameters
    ----------
    coefficients : (n_segments, degree + 1, n_joints) array
        Ascending powers of local time. Units: position unit / s**k.
    """

    kind = "polynomial"
    __slots__ = ("_c", "_derivatives", "_stack_cache")

    def __init__(self, coefficients: FloatArray) -> None:
        c = np.asarray(coefficients, dtype=np.float64)
        if c.ndim != 3 or c.shape[1] < 1:
            raise ValueError(
                f"coefficients must be (n_segments, degree+1, n_joints); got {c.shape}"
            )
        self._c = readonly(c)
        self._derivatives: dict[int, FloatArray] = {}
        self._stack_cache: FloatArray | None = None

    @classmethod
    def _trusted(cls, coefficients: FloatArray) -> PolynomialBlock:
        """Build from a read-only (n_segments, degree + 1, n_joints) float64 array that
        the block may own (e.g. a view of a producer's read-only buffer); unchecked."""
        obj = cls.__new__(cls)
        obj._c = coefficients
        obj._derivatives = {}
        obj._stack_cache = None
        return obj

    @property
    def coefficients(self) -> FloatArray:
        """(n_segments, degree + 1, n_joints), ascending powers, read-only."""
        return self._c

    @property
    def degree(self) -> int:
        return self._c.shape[1] - 1

    @property
    def n_segments(self) -> int:
        return self._c.shape[0]

    @property
    def n_joints(self) -> int:
        return self._c.shape[2]

    def evaluate(
        self, seg: IntArray, x: FloatArray, derivatives: Sequence[int]
    ) -> list[FloatArray]:
        derivs = np.asarray(derivatives, dtype=np.intp)
        stack = self._stack(int(derivs.max()) if derivs.size else 0)
        out = np.empty((derivs.size, x.shape[0], self.n_joints))
        _kernels.poly_eval_local(
            stack, derivs, np.ascontiguousarray(seg, dtype=np.intp),
            np.ascontiguousarray(x, dtype=np.float64), out,
        )
        return list(out)

    def proves_finite(self, rows: IntArray | None, lengths: FloatArray) -> bool:
        """For ``r <= 3`` and ``0 <= x <= h``: ``|p^(r)(x)| <= sum_k k**r |c_k| x**(k-r)
        <= (deg + 1) deg**3 max|c| max(h, 1)**deg``; below 1e300 (eight decades under
        overflow, far more than the rounding of Horner's rule and of this test) every
        value is finite (`_kernels.rows_scale` gives ``max|c| max(h, 1)**deg``)."""
        if lengths.size == 0 or self._c.size == 0:
            return False
        rows = np.arange(lengths.size, dtype=np.intp) if rows is None else rows
        deg = max(self._c.shape[1] - 1, 1)
        # a Python float: NaN and inf fail the comparison
        return float(_kernels.rows_scale(self._c, rows, lengths)) * (deg + 1) * deg**3 < 1e300

    def _differentiated(self, r: int) -> FloatArray:
        """Coefficients of derivative `r`, (n_segments, degree+1-r, n_joints), cached."""
        cr = self._derivatives.get(r)
        if cr is None:
            deg = self.degree
            if r > deg:
                cr = np.zeros((self.n_segments, 1, self.n_joints))
            else:
                f = derivative_factors(deg, r)
                cr = np.ascontiguousarray(self._c[:, r:, :] * f[None, :, None])
            self._derivatives[r] = cr  # benign race: every thread computes the same
        return cr

    def _stack(self, max_derivative: int) -> FloatArray:
        """(R+1, n_segments, degree+1, n_joints): derivative r's coefficients
        (`_differentiated`) zero-padded to the full degree, r = 0..R (R >= 3), cached."""
        got = self._stack_cache
        if got is not None and got.shape[0] > max_derivative:
            return got
        r_max = max(max_derivative, 3)
        out = np.zeros((r_max + 1, *self._c.shape))
        for r in range(r_max + 1):
            cr = self._differentiated(r)
            out[r, :, : cr.shape[1]] = cr
        out = readonly(out)
        self._stack_cache = out  # benign race: same value
        return out

    def evaluate_times(
        self, breaks: FloatArray, t: FloatArray, derivatives: Sequence[int]
    ) -> tuple[list[FloatArray], int]:
        n = len(derivatives)
        if n == 1:
            out1 = np.empty((t.shape[0], self.n_joints))
            bad = _kernels.poly_eval_one(breaks, self._differentiated(derivatives[0]), t, out1)
            return [out1], int(bad)
        derivs = np.asarray(derivatives, dtype=np.intp)
        out = np.empty((n, t.shape[0], self.n_joints))
        bad = _kernels.poly_eval_many(breaks, self._stack(int(derivs.max())), derivs, t, out)
        return list(out), int(bad)

    def state(
        self, seg: int, x: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        if out is None:
            out = np.empty((max_derivative + 1, self._c.shape[2]))
        _kernels.poly_state_local(self._c, seg, x, out)
        return out

    def scale_time(self, factor: float) -> PolynomialBlock:
        powers = float(factor) ** -np.arange(self.degree + 1, dtype=float)
        return PolynomialBlock(self._c * powers[None, :, None])

    def state_at(
        self, breaks: FloatArray, t: float, max_derivative: int, out: FloatArray | None = None
    ) -> FloatArray:
        if out is None:
            out = np.empty((max_derivative + 1, self._c.shape[2]))
        if _kernels.poly_state(breaks, self._c, t, out):
            return out
        return out[:0]

    def take(self, indices: Sequence[int] | IntArray) -> PolynomialBlock:
        return PolynomialBlock(self._c[np.asarray(indices, dtype=np.intp)])

    @classmethod
    def concatenate(cls, blocks: Sequence[SegmentBlock]) -> PolynomialBlock:
        polys = [b for b in blocks if isinstance(b, PolynomialBlock)]
        if len(polys) != len(blocks):
            raise TypeError("PolynomialBlock.concatenate takes polynomial blocks only")
        deg = max(b.degree for b in polys)
        parts = []
        for b in polys:
            c = b._c
            if b.degree < deg:
                pad = np.zeros((c.shape[0], deg - b.degree, c.shape[2]))
                c = np.concatenate([c, pad], axis=1)
            parts.append(c)
        return PolynomialBlock(np.concatenate(parts, axis=0))

    def extremes(
        self, rows: IntArray, lengths: FloatArray, derivatives: Sequence[int], *,
        times: bool = True,
    ) -> dict[int, tuple[FloatArray, ...]]:
        """Exact: the ends and the real roots of the next derivative (closed form up to
        degree 2, companion-matrix eigenvalues above) in unit local time
        (:func:`_polynomial_extremes`); `accuracy` is 0."""
        coeffs = self._c[np.asarray(rows, dtype=np.intp)]
        part = (_cubic_extremes(coeffs, lengths, derivatives, times) if self.degree <= 3
                else None)
        if part is None:  # non-finite coefficients: non-finite extremes, quietly
            with np.errstate(invalid="ignore", over="ignore"):
                part = _polynomial_extremes(coeffs, lengths, derivatives, times)
        return {r: (*v, np.zeros_like(v[0]), np.zeros_like(v[0])) for r, v in part.items()}

    def cost(
        self, derivative: int, rows: IntArray | None = None, lengths: FloatArray | None = None
    ) -> FloatArray:
        """Exact to rounding: Gauss-Legendre with ``degree - r + 1`` nodes integrates the
        squared derivative (degree ``2 (degree - r)``) exactly. `lengths` is required
        (a polynomial block does not know its segments' ends)."""
        if lengths is None:
            raise InputError("`lengths` are needed for the cost of polynomial segments")
        idx = np.arange(self.n_segments) if rows is None else np.asarray(rows, dtype=np.intp)
        h = np.asarray(lengths, dtype=np.float64)
        n_nodes = max(self.degree - derivative + 1, 1)
        x, w = gauss_legendre(n_nodes)
        xs = (0.5 * h[:, None] * (x[None, :] + 1.0)).reshape(-1)
        (v,) = self.evaluate(np.repeat(idx, n_nodes), xs, (derivative,))
        v = v.reshape(idx.size, n_nodes, self.n_joints)
        return 0.5 * h[:, None] * np.einsum("k,skj->sj", w, v * v)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "coefficients": self._c.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PolynomialBlock:
        return cls(field_array(data.get("coefficients"), "coefficients", ndim=3, nonempty=True))


#: A trajectory made by :meth:`~splinetraj.Trajectory.splice` holds at most this many
#: blocks; beyond it the blocks of each family and layout are merged (at most 5
#: remain: cubic, quintic, septic, trig order 3 and 4), so successive replacements
#: stay O(1) amortised.
MAX_BLOCKS = 8


def compact_blocks(
    blocks: Sequence[SegmentBlock], seg_block: list[int], seg_index: list[int]
) -> tuple[list[SegmentBlock], list[int], list[int]]:
    """One block per family and coefficient layout (degree, order), holding only
    the rows in use: rows are copied unchanged, so every segment evaluates bit for
    bit as before. Returns the new ``(blocks, segment_block, segment_index)``."""
    kinds: dict[tuple[str, int], list[int]] = {}
    for i, b in enumerate(blocks):
        # Merge only blocks of one family *and* one coefficient layout: padding a
        # lower degree/order changes the rounding of some evaluation paths.
        width = int(getattr(b, "coefficients", np.empty((0, 0))).shape[1])
        kinds.setdefault((b.kind, width), []).append(i)
    new_blocks: list[SegmentBlock] = []
    where: dict[tuple[int, int], tuple[int, int]] = {}
    for (kind, _), members in kinds.items():
        parts = []
        n_rows = 0
        for i in members:
            rows = sorted({r for b, r in zip(seg_block, seg_index, strict=True) if b == i})
            parts.append(blocks[i].take(rows))
            for k, r in enumerate(rows):
                where[(i, r)] = (len(new_blocks), n_rows + k)
            n_rows += len(rows)
        new_blocks.append(parts[0] if len(parts) == 1 else BLOCK_TYPES[kind].concatenate(parts))
    pairs = [where[(b, r)] for b, r in zip(seg_block, seg_index, strict=True)]
    return new_blocks, [p[0] for p in pairs], [p[1] for p in pairs]


#: Largest number of block changes along the samples for which `evaluate_blocks`
#: evaluates runs of samples as slices (else one gather per block).
_MAX_RUNS = 64


def evaluate_blocks(
    blocks: Sequence[SegmentBlock],
    blk: IntArray,
    local: IntArray,
    x: FloatArray,
    derivatives: Sequence[int],
    n_joints: int,
) -> list[FloatArray]:
    """Evaluate located samples spread over several blocks: sample ``k`` is row
    ``local[k]`` of ``blocks[blk[k]]`` at local time ``x[k]``; returns one
    ``(n_samples, n_joints)`` array per derivative."""
    n = x.shape[0]
    out = [np.empty((n, n_joints)) for _ in derivatives]
    if n == 0:
        return out
    cuts = np.flatnonzero(blk[1:] != blk[:-1]) + 1
    if cuts.size < _MAX_RUNS:
        # Few runs of consecutive samples in one block (sorted times: a replanned
        # trajectory has a handful): evaluate each run as a slice, no gathering.
        starts = np.concatenate(([0], cuts))
        ends = np.concatenate((cuts, [n]))
        for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
            block = blocks[int(blk[a])]
            vals = block.evaluate(local[a:b], x[a:b], derivatives)
            for o, v in zip(out, vals, strict=True):
                o[a:b] = v
        return out
    for k, block in enumerate(blocks):
        mask = blk == k
        if not mask.any():
            continue
        vals = block.evaluate(local[mask], x[mask], derivatives)
        for o, v in zip(out, vals, strict=True):
            o[mask] = v
    return out


# ------------------------------------------------------------------ extremes
#: A coefficient below this fraction of the largest one (in unit local time)
#: does not count towards a polynomial's degree when its roots are sought.
_DEGREE_RTOL = 1e-14

#: Below this ``h**r`` the extremes of derivative r are evaluated in local time, not in
#: unit time divided by ``h**r`` (whose rounding would grow as it nears underflow).
_TINY_POWER = 1e-200


def _unit_interval_roots(a: FloatArray) -> FloatArray:
    """Real parts of the roots in [0, 1] of polynomials with ascending coefficients.

    `a` is ``(n, m + 1)``; returns ``(n, m)`` with NaN where there is no root.
    Real parts of complex roots are kept too (an extra candidate point can only
    make a maximum search safer). Rows whose leading coefficients are below
    ``_DEGREE_RTOL`` of the largest are solved at their effective degree.
    """
    n, m1 = a.shape
    m = m1 - 1
    out = np.full((n, max(m, 1)), np.nan)
    if m < 1 or n == 0:
        return out[:, :m] if m >= 1 else np.empty((n, 0))
    scale = np.abs(a).max(axis=1)
    significant = np.abs(a) > _DEGREE_RTOL * scale[:, None]
    # Effective degree: the highest significant coefficient (0 = constant or zero).
    eff = np.where(significant.any(axis=1), m - np.argmax(significant[:, ::-1], axis=1), 0)
    for d in range(1, m + 1):
        rows = np.flatnonzero(eff == d)
        if rows.size == 0:
            continue
        c = a[rows, : d + 1]
        # Ratios of (sub)normal coefficients may overflow: an infinite root is not in
        # [0, 1] and is dropped below, so the overflow is no error.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if d == 1:
                roots = (-c[:, 0] / c[:, 1])[:, None]
            elif d == 2:
                c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
                disc = c1 * c1 - 4.0 * c2 * c0
                sq = np.sqrt(np.maximum(disc, 0.0))
                qq = -0.5 * (c1 + np.where(c1 >= 0, sq, -sq))
                r1 = qq / c2
                r2 = np.where(qq != 0, c0 / qq, r1)
                vertex = -c1 / (2.0 * c2)
                real = disc >= 0
                roots = np.stack([np.where(real, r1, vertex), np.where(real, r2, np.nan)],
                                 axis=1)
            else:
                comp = np.zeros((rows.size, d, d))
                comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
                comp[:, :, d - 1] = -c[:, :d] / c[:, d : d + 1]
                roots = np.asarray(np.linalg.eigvals(comp).real, dtype=np.float64)
        roots = np.where((roots >= 0.0) & (roots <= 1.0), roots, np.nan)
        out[rows, : roots.shape[1]] = roots
    return out


def _horner(coef: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate ``coef (S, d+1, J)`` (ascending) at ``s (S, J, K)`` -> ``(S, J, K)``."""
    acc = np.broadcast_to(coef[:, -1, :, None], s.shape).copy()
    for k in range(coef.shape[1] - 2, -1, -1):
        acc *= s
        acc += coef[:, k, :, None]
    return acc


def _cubic_extremes(
    coeffs: FloatArray, lengths: FloatArray, orders: Sequence[int], times: bool
) -> dict[int, tuple[FloatArray, ...]] | None:
    """`_polynomial_extremes` of segments of degree <= 3 (closed-form roots), compiled
    (`_root_kernels.cubic_extremes`: its operations, the same bits, with the powers of
    the lengths from numpy as there; with ``times=False`` a zero extreme may differ in
    sign, where numpy's ``max``/``min`` reductions return -0.0 for a tie of zeros); None
    where it does not apply (a length whose power nears underflow: `_polynomial_extremes`
    evaluates those in local time)."""
    orders = list(orders)
    h = np.ascontiguousarray(lengths, dtype=np.float64)
    n_seg, d1, n_j = coeffs.shape
    deg = d1 - 1
    if not orders:
        return {}
    hr = np.ones((len(orders), n_seg))
    factors = np.zeros((len(orders), 4))
    for a, r in enumerate(orders):
        if r <= deg:
            hr[a] = h**r
            factors[a, : deg - r + 1] = derivative_factors(deg, r)
    if not np.all(hr >= _TINY_POWER):
        return None
    hp = np.ascontiguousarray(h[:, None] ** np.arange(d1))
    out = np.empty((len(orders), 4, n_seg, n_j))
    _root_kernels.cubic_extremes(np.ascontiguousarray(coeffs, dtype=np.float64), h, hp, hr,
                                 factors, np.asarray(orders, dtype=np.intp), _DEGREE_RTOL,
                                 bool(times), out)
    return {int(r): tuple(out[a]) for a, r in enumerate(orders)}


def _polynomial_extremes(
    coeffs: FloatArray, h: FloatArray, orders: Sequence[int], times: bool = True
) -> dict[int, tuple[FloatArray, ...]]:
    """Exact extremes of derivative `r` of each polynomial segment on [0, h].

    Candidates are both ends and the real roots in (0, 1) of derivative ``r + 1``,
    in unit local time ``s = x / h`` (so the root finding is scale-free). Returns,
    per order, ``(max_value, max_x, min_value, min_x)``, each ``(S, J)``, with x the
    local time in seconds.
    """
    n_seg, d1, n_j = coeffs.shape
    deg = d1 - 1
    g = coeffs * (h[:, None, None] ** np.arange(d1)[None, :, None])  # coefficients in s
    out: dict[int, tuple[FloatArray, ...]] = {}
    for r in orders:
        if r > deg:
            z = np.zeros((n_seg, n_j))
            out[r] = (z, z.copy(), z.copy(), z.copy())
            continue
        gr = g[:, r:, :] * derivative_factors(deg, r)[None, :, None]  # derivative r in s
        m = deg - r  # degree of derivative r
        if m >= 2:
            dcoef = gr[:, 1:, :] * np.arange(1, m + 1)[None, :, None]  # (S, m, J)
            flat = np.moveaxis(dcoef, 1, 2).reshape(n_seg * n_j, m)
            roots = _unit_interval_roots(flat).reshape(n_seg, n_j, m - 1)
        else:
            roots = np.empty((n_seg, n_j, 0))
        ends = np.broadcast_to(np.array([0.0, 1.0]), (n_seg, n_j, 2))
        s = np.concatenate([ends, roots], axis=2)
        valid = ~np.isnan(s)
        s_eval = np.where(valid, s, 0.0)
        # h**r near or below underflow (h below ~1e-67 s): dividing by a subnormal
        # power loses digits (1e-3 of a jerk at h = 1e-107 s): evaluate in x itself
        tiny = ~(h**r >= _TINY_POWER)
        vals = _horner(gr, s_eval) / np.where(tiny, 1.0, h**r)[:, None, None]
        if tiny.any():
            vals[tiny] = _horner(coeffs[tiny, r:, :] * derivative_factors(deg, r)[None, :, None],
                                 s_eval[tiny] * h[tiny, None, None])
        hi = np.where(valid, vals, -np.inf)
        lo = np.where(valid, vals, np.inf)
        if not times:  # the scaling loop needs the values only
            z = np.zeros((n_seg, n_j))
            out[r] = (hi.max(axis=2), z, lo.min(axis=2), z)
            continue
        i_hi = np.argmax(hi, axis=2)[..., None]
        i_lo = np.argmin(lo, axis=2)[..., None]
        hs = h[:, None]
        out[r] = (
            np.take_along_axis(hi, i_hi, 2)[..., 0],
            np.take_along_axis(s_eval, i_hi, 2)[..., 0] * hs,
            np.take_along_axis(lo, i_lo, 2)[..., 0],
            np.take_along_axis(s_eval, i_lo, 2)[..., 0] * hs,
        )
    return out
