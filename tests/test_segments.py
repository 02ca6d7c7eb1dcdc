"""The segment-block protocol: every family answers evaluate, derivative_bound,
extremes and cost; the block tables of a spliced trajectory (compact_blocks)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from splinetraj import Trajectory, cubic_spline, trig_spline
from splinetraj.exceptions import InputError
from splinetraj.segments import (
    MAX_BLOCKS,
    PolynomialBlock,
    SegmentBlock,
    compact_blocks,
)

DENSE = 20001


def _dense_extremes(block: SegmentBlock, rows: np.ndarray, h: np.ndarray, r: int):
    s = np.linspace(0.0, 1.0, DENSE)
    out = []
    for row, hh in zip(rows, h, strict=True):
        (v,) = block.evaluate(np.full(DENSE, row), s * hh, (r,))
        out.append((v.max(axis=0), v.min(axis=0)))
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 7), st.sampled_from([0, 1, 2, 3]))
def test_polynomial_extremes_are_exact(seed: int, degree: int, r: int) -> None:
    rng = np.random.default_rng(seed)
    c = rng.standard_normal((4, degree + 1, 2))
    block = PolynomialBlock(c)
    rows = np.array([0, 2, 3])
    h = rng.uniform(0.2, 3.0, rows.size)
    (mx, mxt, mn, mnt, acc_hi, acc_lo) = block.extremes(rows, h, (r,))[r]
    dmx, dmn = _dense_extremes(block, rows, h, r)
    scale = np.abs(np.concatenate([dmx, dmn])).max() + 1e-300
    assert np.all(mx >= dmx - 1e-12 * scale) and np.all(mn <= dmn + 1e-12 * scale)
    assert np.allclose(mx, dmx, atol=1e-6 * scale) and np.allclose(mn, dmn, atol=1e-6 * scale)
    assert np.all(acc_hi == 0.0) and np.all(acc_lo == 0.0)
    # the reported times give the reported values
    for j in range(2):
        (at,) = block.evaluate(rows, mxt[:, j], (r,))
        assert np.allclose(at[:, j], mx[:, j], atol=1e-12 * scale)
        assert np.all((mnt[:, j] >= 0.0) & (mnt[:, j] <= h))


@pytest.mark.parametrize("order", [3, 4, 5])
def test_trigonometric_extremes_default_method(order: int) -> None:
    """TrigonometricBlock inherits the protocol's sampled search: within its accuracy
    of a dense sampling, never below it."""
    rng = np.random.default_rng(order)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 2.0, 6))])
    traj = trig_spline(t, rng.standard_normal((7, 3)), order=order)
    (block,) = traj.blocks
    rows = np.arange(traj.n_segments)
    h = np.diff(t)
    for r in (1, 2, 3):
        mx, _, mn, _, acc_hi, acc_lo = block.extremes(rows, h, (r,))[r]
        dmx, dmn = _dense_extremes(block, rows, h, r)
        scale = np.abs(np.concatenate([dmx, dmn])).max()
        assert np.all(mx >= dmx - 1e-12 * scale) and np.all(mn <= dmn + 1e-12 * scale)
        assert np.all(mx - dmx <= 1e-6 * scale + acc_hi)
        assert np.all(dmn - mn <= 1e-6 * scale + acc_lo)


def test_costs_agree_with_quadrature() -> None:
    rng = np.random.default_rng(3)
    c = rng.standard_normal((3, 6, 2))
    poly = PolynomialBlock(c)
    h = np.array([0.5, 1.3, 2.0])
    for r in (0, 2, 3):
        got = poly.cost(r, lengths=h)
        for i in range(3):
            for j in range(2):
                ref = quad(lambda x, i=i, j=j, r=r: poly.evaluate(np.array([i]), np.array([x]), (r,))[0][0, j] ** 2,
                           0.0, h[i], epsabs=0, epsrel=1e-13)[0]
                assert got[i, j] == pytest.approx(ref, rel=1e-11, abs=1e-14)
    assert np.array_equal(poly.cost(3, rows=[2, 0], lengths=h[[2, 0]]), poly.cost(3, lengths=h)[[2, 0]])
    with pytest.raises(InputError, match="`lengths`"):
        poly.cost(3)
    traj = trig_spline([0.0, 1.0, 3.0, 4.0], rng.standard_normal((4, 2)), order=4)
    (trig,) = traj.blocks
    assert np.array_equal(trig.cost(3, rows=[2, 0]), trig.cost(3)[[2, 0]])
    assert np.allclose(trig.cost(3).sum(axis=0), traj.info["cost"], rtol=1e-10)


def test_a_family_without_exact_cost_says_so() -> None:
    class Bare(PolynomialBlock):
        kind = "bare-test"
        cost = SegmentBlock.cost

    with pytest.raises(NotImplementedError, match="'bare-test' family has no exact cost"):
        Bare(np.zeros((1, 2, 1))).cost(3)


def test_splice_and_compaction_keep_every_row() -> None:
    """A spliced trajectory's flat table: blocks no segment uses are dropped; beyond
    MAX_BLOCKS one block per family and layout is kept, with the rows in use copied
    unchanged (same bits)."""
    rng = np.random.default_rng(0)
    blocks = [PolynomialBlock(rng.standard_normal((3, 4, 1))) for _ in range(MAX_BLOCKS)]
    sb = [k // 2 for k in range(2 * MAX_BLOCKS)]
    si = [k % 2 for k in range(2 * MAX_BLOCKS)]
    breaks = np.arange(2.0 * MAX_BLOCKS + 1)
    old = Trajectory(breaks, blocks, sb, si)
    new_block = PolynomialBlock(rng.standard_normal((2, 6, 1)))
    new = old.splice(new_block, [3.0, 3.5, 4.0])  # segment 3 replaced by 2 new
    assert len(new.blocks) == 2 and new.n_segments == 2 * MAX_BLOCKS + 1
    x = np.array([0.3])
    expected = [(blocks[b], i) for b, i in zip(sb[:3], si[:3], strict=True)]
    expected += [(new_block, 0), (new_block, 1)]
    expected += [(blocks[b], i) for b, i in zip(sb[4:], si[4:], strict=True)]
    for seg, (blk, row) in enumerate(expected):
        assert np.array_equal(new.evaluate_segment(seg, x, 3)[0],
                              blk.evaluate(np.array([row]), x, (3,))[0][0])
    # the cubic blocks (degree 3) and the quintic block are not padded into one
    assert sorted(b.degree for b in new.blocks) == [3, 5]
    kept, sb3, si3 = compact_blocks(blocks[:2], [0, 1], [2, 0])
    assert [b.n_segments for b in kept] == [2] and sb3 == [0, 0] and si3 == [0, 1]


def test_the_trigonometric_block_answers_the_bound() -> None:
    traj = cubic_spline([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    assert traj.blocks[0].derivative_bound(np.array([0]), 3) is None  # exact extremes instead
