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

from abc import ABC, abstractmethod
from collections.abc import Sequence
from math import factorial
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from . import _kernels

__all__ = [
    "SegmentBlock",
    "PolynomialBlock",
    "BLOCK_TYPES",
    "register_block",
    "derivative_factors",
    "compact_blocks",
    "MAX_BLOCKS",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Families known to :meth:`SegmentBlock.from_dict`, by ``kind``.
BLOCK_TYPES: dict[str, type[SegmentBlock]] = {}


def register_block(cls: type[SegmentBlock]) -> type[SegmentBlock]:
    """Class decorator: make a block family loadable by its ``kind``."""
    BLOCK_TYPES[cls.kind] = cls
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

    def state_at(self, breaks: FloatArray, t: float, max_derivative: int) -> FloatArray | None:
        """Optional fast path of :meth:`state` when this block holds every segment
        of a trajectory in order: ``(max_derivative+1, n_joints)``, or an empty
        ``(0, n_joints)`` array when `t` is outside the domain. None: no fast path."""
        return None

    def derivative_bound(self, rows: IntArray, derivative: int) -> FloatArray | None:
        """Optional: an upper bound of ``|derivative|`` over each of the segments
        `rows` (whole closed segment), ``(len(rows), n_joints)``; None if the family
        has none (limit checks then estimate one from samples)."""
        return None

    @abstractmethod
    def state(self, seg: int, x: float, max_derivative: int) -> FloatArray:
        """Derivatives ``0..max_derivative`` of one segment at one local time.

        The control-loop path: returns ``(max_derivative + 1, n_joints)``.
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
    __slots__ = ("_c", "_derivatives")

    def __init__(self, coefficients: FloatArray) -> None:
        c = np.asarray(coefficients, dtype=np.float64)
        if c.ndim != 3 or c.shape[1] < 1:
            raise ValueError(
                f"coefficients must be (n_segments, degree+1, n_joints); got {c.shape}"
            )
        self._c = readonly(c)
        self._derivatives: dict[int, FloatArray] = {}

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
        crs = tuple(self._differentiated(r) for r in derivatives)
        out = np.empty((len(crs), x.shape[0], self.n_joints))
        _kernels.poly_eval_local(
            crs, np.ascontiguousarray(seg, dtype=np.intp), np.ascontiguousarray(x), out
        )
        return list(out)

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

    def evaluate_times(
        self, breaks: FloatArray, t: FloatArray, derivatives: Sequence[int]
    ) -> tuple[list[FloatArray], int]:
        n = len(derivatives)
        if n == 1:
            out1 = np.empty((t.shape[0], self.n_joints))
            bad = _kernels.poly_eval_one(breaks, self._differentiated(derivatives[0]), t, out1)
            return [out1], int(bad)
        crs = tuple(self._differentiated(r) for r in derivatives)
        out = np.empty((n, t.shape[0], self.n_joints))
        bad = _kernels.poly_eval_many(breaks, crs, t, out)
        return list(out), int(bad)

    def state(self, seg: int, x: float, max_derivative: int) -> FloatArray:
        return _kernels.poly_state_local(self._c, seg, x, max_derivative)

    def scale_time(self, factor: float) -> PolynomialBlock:
        powers = float(factor) ** -np.arange(self.degree + 1, dtype=float)
        return PolynomialBlock(self._c * powers[None, :, None])

    def state_at(self, breaks: FloatArray, t: float, max_derivative: int) -> FloatArray:
        return _kernels.poly_state(breaks, self._c, t, max_derivative)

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

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "coefficients": self._c.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PolynomialBlock:
        return cls(np.array(data["coefficients"], dtype=np.float64))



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
