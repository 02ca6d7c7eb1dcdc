"""Cubic splines (paper eqs 1-3, Section 2.2): oracle, continuity, boundary conditions, errors.

Tolerances: agreement with scipy's CubicSpline to 1e-12 relative to the data's
scale (max |q|, max |q|/h^r for derivative r); continuity of position, velocity
and acceleration at interior knots to 1e-9 relative to the derivative's scale
over the trajectory (one-sided values differ only by rounding amplified by
1/h^r of the shortest adjacent interval).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from splinetraj import cubic_spline
from splinetraj.exceptions import InputError

EXAMPLE_Q = np.array([120.0, 60.0, 80.0, 120.0, 0.0])


def _intervals(min_exp: float, max_exp: float, n: int, rng: np.random.Generator) -> np.ndarray:
    return 10.0 ** rng.uniform(min_exp, max_exp, n)


def _scale(traj, r):
    """Scale of derivative r over the whole trajectory (for relative tolerances)."""
    t = np.linspace(traj.t_start, traj.t_end, 2001)
    t = np.union1d(t, traj.breakpoints)
    return max(np.abs(traj.evaluate(t, r)).max(), 1e-300)


def _assert_continuous(traj, orders, rtol):
    inner = traj.breakpoints[1:-1]
    if inner.size == 0:
        return
    for r in orders:
        left = traj.one_sided(inner, r, side="left")
        right = traj.one_sided(inner, r, side="right")
        np.testing.assert_allclose(left, right, rtol=0, atol=rtol * _scale(traj, r), err_msg=f"d{r}")


# ----------------------------------------------------------------- oracle
@pytest.mark.parametrize("n_joints", [1, 3])
@pytest.mark.parametrize("spread", [(0, 0), (-3, 3), (-1, 1)], ids=["equal", "1e-3..1e3", "0.1..10"])
def test_matches_scipy_clamped(n_joints, spread):
    rng = np.random.default_rng(42)
    n = 12
    h = np.ones(n) if spread == (0, 0) else _intervals(*spread, n, rng)
    t = np.concatenate([[0.0], np.cumsum(h)])
    q = rng.standard_normal((n + 1, n_joints)) * 10
    v0 = rng.standard_normal(n_joints)
    vn = rng.standard_normal(n_joints)
    traj = cubic_spline(t, q if n_joints > 1 else q[:, 0], v0 if n_joints > 1 else v0[0],
                        vn if n_joints > 1 else vn[0])
    ref = CubicSpline(t, q, bc_type=((1, v0), (1, vn)))
    x = np.concatenate([np.linspace(t[0], t[-1], 3001), t])
    for r in range(4):
        ours = traj.evaluate(x, r).reshape(x.size, -1)
        theirs = ref(x, r)
        scale = np.abs(theirs).max()
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * scale, err_msg=f"d{r}")


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 30),
    n_joints=st.integers(1, 4),
    seed=st.integers(0, 2**32 - 1),
    lo=st.floats(-3, 0),
    width=st.floats(0, 6),
)
def test_property_interpolates_continuous_and_agrees(n, n_joints, seed, lo, width):
    rng = np.random.default_rng(seed)
    h = 10.0 ** rng.uniform(lo, min(lo + width, 3.0), n)  # intervals within 1e-3..1e3 s
    t = np.concatenate([[rng.uniform(-5, 5)], np.zeros(n)])
    t[1:] = t[0] + np.cumsum(h)
    q = rng.standard_normal((n + 1, n_joints)) * rng.uniform(0.1, 100)
    v0, vn = rng.standard_normal(n_joints), rng.standard_normal(n_joints)
    traj = cubic_spline(t, q, v0, vn)
    qs = np.abs(q).max()
    # Horner in the power basis loses ~eps * sum_k |c_k| h^k at the segment's far end; with
    # intervals spread over six orders of magnitude that reaches a few 1e-12 of |q|, and
    # more next to a much longer interval (seed 190: 2.1e-11 of |q|, the model 1.4e-10)
    c = traj.blocks[0].coefficients
    horner = np.finfo(float).eps * (np.abs(c) * np.diff(t)[:, None, None] ** np.arange(4)[:, None])
    np.testing.assert_allclose(traj.evaluate(t), q, rtol=0,
                               atol=max(1e-11 * qs, 2 * float(horner.sum(axis=1).max())))
    vs = _scale(traj, 1)
    np.testing.assert_allclose(traj.evaluate(t[0], 1), v0, rtol=0, atol=1e-12 * vs)
    np.testing.assert_allclose(traj.evaluate(t[-1], 1), vn, rtol=0, atol=1e-12 * vs)
    _assert_continuous(traj, (0, 1, 2), 1e-9)
    ref = CubicSpline(t, q, bc_type=((1, v0), (1, vn)))
    x = np.linspace(t[0], t[-1], 257)
    for r in range(3):
        theirs = ref(x, r)
        np.testing.assert_allclose(traj.evaluate(x, r), theirs, rtol=0,
                                   atol=1e-11 * max(np.abs(theirs).max(), _scale(traj, r)))


def test_example_one_velocities_independent_computation():
    # Example I (h = 2 s everywhere): with equal intervals the interior velocities satisfy
    # v_{i-1} + 4 v_i + v_{i+1} = 3 (q_{i+1} - q_{i-1}) / h; solve that small system densely.
    h = 2.0
    a = np.diag([4.0] * 3) + np.diag([1.0] * 2, 1) + np.diag([1.0] * 2, -1)
    b = 3.0 * (EXAMPLE_Q[2:] - EXAMPLE_Q[:-2]) / h
    v_inner = np.linalg.solve(a, b)
    traj = cubic_spline([0, 2, 4, 6, 8], EXAMPLE_Q)
    np.testing.assert_allclose(traj.evaluate([2.0, 4.0, 6.0], 1), v_inner, rtol=1e-13)
    np.testing.assert_allclose(traj.info["knot_velocities"][1:4, 0], v_inner, rtol=1e-13)


def test_derivatives_match_finite_differences():
    traj = cubic_spline([0, 1, 3, 3.5, 6], [[0, 1], [2, -1], [1, 0], [4, 2], [0, 0]], [1, 0], [0, -1])
    x = np.linspace(0.1, 5.9, 97)
    x = x[np.min(np.abs(x[:, None] - traj.breakpoints[None]), axis=1) > 1e-3]
    eps = 1e-5
    for r in range(3):
        fd = (traj.evaluate(x + eps, r) - traj.evaluate(x - eps, r)) / (2 * eps)
        np.testing.assert_allclose(traj.evaluate(x, r + 1), fd, rtol=1e-6, atol=1e-6)


def test_two_knots_is_the_cubic_hermite():
    traj = cubic_spline([1.0, 3.0], [0.0, 4.0], 1.0, -1.0)
    # On [0, 2] local time: p = 0 + x + c2 x^2 + c3 x^3, p(2) = 4, p'(2) = -1.
    c2 = (3 * 2.0 - 2 * 1.0 - (-1.0)) / 2.0
    c3 = (1.0 - 1.0 - 2 * 2.0) / 4.0
    x = 0.7
    assert traj.evaluate(1.0 + x) == pytest.approx(x + c2 * x**2 + c3 * x**3, rel=1e-15)


# --------------------------------------------------------- end accelerations
@pytest.mark.parametrize("method", ["quintic_ends", "extra_knots"])
@pytest.mark.parametrize("n", [1, 2, 3, 4, 9])
@pytest.mark.parametrize("n_joints", [1, 2])
def test_end_accelerations(method, n, n_joints):
    rng = np.random.default_rng(n + 10 * n_joints)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 3.0, n))])
    q = rng.standard_normal((n + 1, n_joints)) * 30
    v0, vn = rng.standard_normal(n_joints), rng.standard_normal(n_joints)
    a0, an = rng.standard_normal(n_joints) * 5, rng.standard_normal(n_joints) * 5
    squeeze = (lambda a: a[..., 0]) if n_joints == 1 else (lambda a: a)
    traj = cubic_spline(t, squeeze(q), squeeze(v0), squeeze(vn), start_acceleration=squeeze(a0),
                        end_acceleration=squeeze(an), acceleration_method=method)
    np.testing.assert_allclose(traj.evaluate(t).reshape(q.shape), q, atol=1e-12 * np.abs(q).max())
    knot_times = traj.knot_times
    np.testing.assert_array_equal(knot_times, t)
    for val, (time, r) in zip((v0, vn, a0, an), ((t[0], 1), (t[-1], 1), (t[0], 2), (t[-1], 2)),
                              strict=True):
        np.testing.assert_allclose(np.atleast_1d(traj.evaluate(time, r)), val, atol=1e-9)
    _assert_continuous(traj, (0, 1, 2), 1e-9)
    kinds = traj.segment_kinds
    assert set(kinds) == {"polynomial"}
    if method == "quintic_ends":
        assert traj.n_segments == n
        assert traj.method == "cubic_quintic_ends"
        # The quintics' extra freedom buys jerk continuity at t_1 and t_{n-1}.
        if n >= 2:
            ends = np.array([t[1], t[-2]])
            left = traj.one_sided(ends, 3, side="left")
            right = traj.one_sided(ends, 3, side="right")
            np.testing.assert_allclose(left, right, atol=1e-9 * _scale(traj, 3))
    else:
        assert traj.n_segments == n + 2
        assert traj.method == "cubic_extra_knots"
        extra_t = traj.info["extra_knot_times"]
        if n == 1:
            np.testing.assert_allclose(extra_t, [t[0] + (t[1] - t[0]) / 3, t[0] + 2 * (t[1] - t[0]) / 3])
        else:
            np.testing.assert_allclose(extra_t, [(t[0] + t[1]) / 2, (t[-2] + t[-1]) / 2])
        np.testing.assert_allclose(traj.evaluate(extra_t).reshape(2, -1),
                                   traj.info["extra_knot_positions"], atol=1e-12 * np.abs(q).max())
        # Extra knots are breakpoints but not via points.
        assert traj.breakpoints.size == n + 3 and traj.via_mask.sum() == n + 1


def test_extra_knots_is_a_cubic_spline_through_its_breakpoints():
    """Independent check: scipy's clamped cubic through all n+3 breakpoints (with the
    solved extra-knot positions) is the same curve, and its end accelerations are ours."""
    t = np.array([0.0, 1.0, 2.5, 4.0, 5.0])
    traj = cubic_spline(t, EXAMPLE_Q, 5.0, -3.0, start_acceleration=10.0, end_acceleration=-20.0,
                        acceleration_method="extra_knots")
    b = traj.breakpoints
    ref = CubicSpline(b, traj.evaluate(b), bc_type=((1, 5.0), (1, -3.0)))
    x = np.linspace(0, 5, 501)
    np.testing.assert_allclose(traj.evaluate(x), ref(x), atol=1e-10)
    assert ref(0.0, 2) == pytest.approx(10.0, abs=1e-9)
    assert ref(5.0, 2) == pytest.approx(-20.0, abs=1e-9)


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(times=[0, 1, 1, 2], positions=[0, 1, 2, 3]), r"`times` must be strictly increasing; times\[2\]=1.0 <= times\[1\]=1.0"),
        (dict(times=[0, 2, 1], positions=[0, 1, 2]), r"strictly increasing; times\[2\]=1.0 <= times\[1\]=2.0"),
        (dict(times=[0, np.nan, 2], positions=[0, 1, 2]), r"`times` must be finite; times\[1\]=nan"),
        (dict(times=[0, np.inf], positions=[0, 1]), r"`times` must be finite; times\[1\]=inf"),
        (dict(times=[0, 1, 2], positions=[0, np.nan, 2]), r"`positions` must be finite; positions\[1\]=nan"),
        (dict(times=[0, 1, 2], positions=[[0, 1], [1, 2], [2, np.inf]]), r"positions\[2, 1\]=inf"),
        (dict(times=[0, 1, 2], positions=[0, 1]), r"expected 3 rows, got shape \(2,\)"),
        (dict(times=[0], positions=[0]), r"at least 2 knots; got 1"),
        (dict(times=[[0, 1]], positions=[0, 1]), r"`times` must be 1-D"),
        (dict(times=[0, 1], positions=np.zeros((2, 2, 2))), r"`positions` must have shape"),
        (dict(times=[0, 1], positions=["a", "b"]), r"`positions` must be numeric"),
        (dict(times=[0, 1], positions=[[0, 1], [1, 2]], start_velocity=[1, 2, 3]), r"`start_velocity` must be a scalar or have shape \(2,\)"),
        (dict(times=[0, 1], positions=[0, 1], end_velocity=np.nan), r"`end_velocity` must be finite"),
        (dict(times=[0, 1], positions=[0, 1], start_acceleration=1.0), r"`end_acceleration` is missing"),
        (dict(times=[0, 1], positions=[0, 1], end_acceleration=1.0), r"`start_acceleration` is missing"),
        (dict(times=[0, 1], positions=[0, 1], start_acceleration=0, end_acceleration=0,
              acceleration_method="quartic"), r"`acceleration_method` must be one of 'quintic_ends', 'extra_knots'; got 'quartic'"),
        (dict(times=[0, 1], positions=[0, 1], start_acceleration=[np.nan], end_acceleration=0), r"`start_acceleration` must be finite"),
    ],
)
def test_bad_input_raises_named_error(kwargs, match):
    with pytest.raises(InputError, match=match):
        cubic_spline(**kwargs)


def test_errors_are_value_errors_and_inputs_untouched():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([0.0, np.nan, 1.0])
    with pytest.raises(ValueError):
        cubic_spline(t, q)
    assert np.isnan(q[1]) and t.flags.writeable


def test_input_arrays_are_not_aliased():
    t = np.array([0.0, 1.0, 2.0])
    q = np.array([0.0, 1.0, 0.0])
    traj = cubic_spline(t, q)
    before = traj.evaluate(0.5)
    t[1] = 1.5
    q[1] = 10.0
    assert traj.evaluate(0.5) == before


def test_equal_intervals_interpolate_knots_to_1e13():
    rng = np.random.default_rng(7)
    t = np.arange(51, dtype=float) * 0.5
    q = rng.standard_normal((51, 3)) * 100
    traj = cubic_spline(t, q)
    np.testing.assert_allclose(traj.evaluate(t), q, rtol=0, atol=1e-13 * np.abs(q).max())


# ------------------------------------------- quintic ends on spread intervals
ISSUE16_TIMES = np.array([0.0, 0.001, 58.063, 179.224, 285.754])


def _segment_peaks(traj, r):
    """Exact largest |derivative r| on each segment, (n_segments, n_joints) (check_limits' extremes)."""
    from splinetraj import Limits, check_limits

    if r == 0:
        lim, name = Limits(min_position=-1e300, max_position=1e300), "position"
    else:
        name = ("velocity", "acceleration", "jerk")[r - 1]
        lim = Limits(**{f"max_{name}": np.inf})
    if r == 4:
        raise ValueError("snap has no limit")
    e = check_limits(traj, lim).extremes[name]
    return np.maximum(np.abs(e.max_value), np.abs(e.min_value))


def _knot_scale(traj, knots, r):
    """Scale of derivative r at breakpoints `knots` (len(knots), n_joints): over the two
    segments meeting there, the largest exact peak of derivative r and of
    ``peak_k / h**(r - k)`` for the derivatives ``1 <= k < r`` (a derivative computed
    from knot velocities carries their rounding divided by h**(r - 1); docs/conventions.md)."""
    h = np.diff(traj.breakpoints)[:, None]
    seg = _segment_peaks(traj, r)
    for k in range(1, r):
        seg = np.maximum(seg, _segment_peaks(traj, k) / h ** (r - k))
    idx = np.asarray(knots)
    return np.maximum(np.maximum(seg[idx - 1], seg[idx]), 1e-300)


def _assert_knot_continuity(traj, knots, r, rtol):
    """One-sided values of derivative r at breakpoints `knots` agree to `rtol` relative
    to the derivative's scale there (`_knot_scale`)."""
    if not knots:
        return
    t = traj.breakpoints[knots]
    left = traj.one_sided(t, r, side="left").reshape(len(knots), -1)
    right = traj.one_sided(t, r, side="right").reshape(len(knots), -1)
    rel = np.abs(left - right) / _knot_scale(traj, knots, r)
    assert np.all(rel <= rtol), (r, rel)


def _quintic_continuity(t, q, v0, vn, a0, an):
    traj = cubic_spline(t, q, v0, vn, start_acceleration=a0, end_acceleration=an)
    n = t.size - 1
    inner = list(range(1, n))
    for r in (0, 1, 2):
        _assert_knot_continuity(traj, inner, r, 1e-9)
    if n >= 3:
        _assert_knot_continuity(traj, [1, n - 1], 3, 1e-9)  # the quintics' promise
    elif n == 2:
        _assert_knot_continuity(traj, [1], 3, 1e-9)
    for time, r, val in ((t[0], 1, v0), (t[-1], 1, vn), (t[0], 2, a0), (t[-1], 2, an)):
        np.testing.assert_allclose(np.atleast_1d(traj.evaluate(time, r)), np.atleast_1d(val),
                                   rtol=1e-9, atol=1e-9 * _segment_peaks(traj, r).max())
    return traj


@pytest.mark.parametrize("case", ["example_I", "smooth", "random"])
def test_quintic_ends_issue16_times(case):
    """The issue's spread intervals: before the scaled junction rows (and the
    continued end quintic), jerk at t_1 was continuous to 1e-11 of the peak but to
    only 12-129 % of its own value; now to 1e-15 of the peak."""
    t = ISSUE16_TIMES
    if case == "example_I":
        data = (EXAMPLE_Q, 0.0, 0.0, 0.0, 0.0)
    elif case == "smooth":  # the end quintics are almost cubic: nothing to hide a jump behind
        data = (np.sin(t / 40), 1 / 40, np.cos(t[-1] / 40) / 40, 0.0, -np.sin(t[-1] / 40) / 1600)
    else:
        rng = np.random.default_rng(16)
        data = (rng.standard_normal((5, 3)) * 30, *(rng.standard_normal((4, 3)) * [[1], [1], [5], [5]]))
    traj = _quintic_continuity(t, *data)
    if case == "smooth":
        # relative to its own value too (there is no larger peak nearby)
        for k in (1, 3):
            left, right = (float(traj.one_sided(t[k], 3, side=s)) for s in ("left", "right"))
            assert abs(left - right) <= 1e-9 * abs(right)


@settings(max_examples=60, deadline=None)
@given(
    exps=st.lists(st.floats(-3, 3), min_size=1, max_size=7),
    seed=st.integers(0, 2**32 - 1),
    n_joints=st.integers(1, 3),
)
def test_quintic_ends_continuity_spread_intervals(exps, seed, n_joints):
    """Intervals spread over 1e-3..1e3 s: continuity of position..acceleration at every
    interior knot, of the jerk at t_1 and t_{n-1}, and the end conditions, to 1e-9
    relative to the derivative's exact peak over the two segments meeting there."""
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(10.0 ** np.array(exps))])
    q = rng.standard_normal((t.size, n_joints)) * 10
    v0, vn, a0, an = (rng.standard_normal(n_joints) for _ in range(4))
    _quintic_continuity(t, q, v0, vn, a0, an)


def test_unknown_acceleration_method_is_refused_without_accelerations():
    """Issue 16: `acceleration_method='bogus'` was ignored when no end accelerations
    were given."""
    with pytest.raises(InputError, match="acceleration_method"):
        cubic_spline([0, 1, 2], [0, 1, 0], acceleration_method="bogus")
