"""Query methods validate their arguments through `_validation` (issue 16): strings,
bytes, booleans, complex numbers, ragged lists, NaN and wrong shapes raise an
``InputError`` naming the argument instead of being coerced or failing deep inside."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from splinetraj import Trajectory, cubic_spline, replace_via_point, trig_spline
from splinetraj.exceptions import InputError, TimeDomainError

T = [0.0, 1.0, 2.5, 3.0, 4.0]
Q2 = [[0.0, 10.0], [1.0, 12.0], [0.5, 8.0], [2.0, 9.0], [1.0, 10.0]]


@pytest.fixture(scope="module")
def trajs() -> dict[str, Trajectory]:
    return {
        "cubic": cubic_spline(T, Q2),
        "one": cubic_spline(T, [0.0, 1.0, 0.5, 2.0, 1.0]),
        "trig": trig_spline(T, Q2),
        "replanned": replace_via_point(cubic_spline(T, Q2), 2, [1.0, 11.0], now=0.5),
    }


BAD_TIMES = ["abc", b"1", 1 + 1j, np.array([1 + 1j]), True, None, [[0.5]], [0.5, "x"],
             [[1], [1, 2]], math.nan, [0.5, math.nan], {"t": 1}]


@pytest.mark.parametrize("t", BAD_TIMES, ids=[repr(t)[:20] for t in BAD_TIMES])
@pytest.mark.parametrize("name", ["cubic", "one", "trig", "replanned"])
def test_query_methods_validate_times(trajs: dict[str, Trajectory], name: str, t: Any) -> None:
    traj = trajs[name]
    for call in (lambda: traj.evaluate(t), lambda: traj.evaluate(t, outside="hold"),
                 lambda: traj.evaluate_all(t), lambda: traj.state(t)):
        with pytest.raises(InputError):
            call()


@pytest.mark.parametrize("call", [
    lambda tr: tr.state(1.0, 2.5), lambda tr: tr.state(1.0, -1), lambda tr: tr.state(1.0, True),
    lambda tr: tr.state([1, 2]), lambda tr: tr.knot_state(1.5, "left"),
    lambda tr: tr.knot_state(True, "left"), lambda tr: tr.knot_state(1, "up"),
    lambda tr: tr.knot_state(1, "left", -1), lambda tr: tr.knot_state(99, "right"),
    lambda tr: tr.evaluate_segment([0, 1], [0.1, 0.2, 0.3]),
    lambda tr: tr.evaluate_segment(0.5, 0.1), lambda tr: tr.evaluate_segment([True], [0.1]),
    lambda tr: tr.evaluate_segment(0, "a"), lambda tr: tr.evaluate_segment(0, 1 + 1j),
    lambda tr: tr.evaluate_segment(9, 0.1), lambda tr: tr.evaluate_segment(0, -0.1),
    lambda tr: tr.evaluate(1.0, 1.5), lambda tr: tr.evaluate(1.0, outside="bogus"),
], ids=["state-r2.5", "state-r-1", "state-rTrue", "state-list", "knot-1.5", "knot-True",
        "knot-side", "knot-r-1", "knot-99", "segment-shapes", "segment-float", "segment-bool",
        "segment-str", "segment-complex", "segment-range", "segment-negative-x",
        "evaluate-r1.5", "outside-bogus"])
@pytest.mark.parametrize("name", ["cubic", "trig", "replanned"])
def test_query_methods_validate_arguments(trajs: dict[str, Trajectory], name: str,
                                          call: Any) -> None:
    with pytest.raises(InputError):
        call(trajs[name])


@settings(max_examples=200, deadline=None)
@given(t=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.lists(st.floats(-1, 5), max_size=5), st.integers(-10, 10)),
       r=st.integers(0, 5))
def test_evaluate_finite_or_named_error(trajs: dict[str, Trajectory], t: Any, r: int) -> None:
    for traj in trajs.values():
        try:
            v = traj.evaluate(t, r)
        except (TimeDomainError, InputError):
            continue
        assert np.all(np.isfinite(v))
