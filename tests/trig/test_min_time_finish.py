"""min_time_spline's exact finish: the search's point stretched and checked, the checked
segments returned as they are, and what the finish reports."""

from __future__ import annotations

import math

import numpy as np

from splinetraj import check_limits, min_time_spline
from splinetraj.robots import FRANKA_PANDA
from splinetraj.trig._slp import MARGIN
from splinetraj.trig.limited import per_segment_block


def _panda_set(seed: int, n: int, draw: int) -> np.ndarray:
    """The `draw`-th set of benchmarks/bench_limits.py's generator (seed + n points)."""
    lo, hi = np.asarray(FRANKA_PANDA.min_position), np.asarray(FRANKA_PANDA.max_position)
    rng = np.random.default_rng(seed + n)
    for _ in range(draw + 1):
        q = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), (n, 7))
    return q


def test_the_result_is_the_checked_block_and_reproduces_from_its_knot_data() -> None:
    traj = min_time_spline(_panda_set(2026, 5, 0), FRANKA_PANDA)
    assert check_limits(traj, FRANKA_PANDA).ok
    (block,) = traj.blocks
    kd = traj.info["knot_derivatives"]
    h = np.diff(traj.breakpoints)
    theta = np.full(h.size, math.pi / 4)
    again = per_segment_block(theta, theta / h, kd, 4)
    assert block.coefficients.tobytes() == again.coefficients.tobytes()
    assert block.time_scale.tobytes() == again.time_scale.tobytes()


def test_the_finish_counts_its_check_rounds() -> None:
    """The 1st 5-point benchmark set needs a second exact check: its search point,
    stretched by 1 + MARGIN, still exceeds a velocity..jerk limit by a little, which one
    exact uniform stretch removes (the info said 1 round before). (Before the cubic
    start of the search it was the 4th set, before the split data steps the 17th
    10-point set.) The 2nd needs one."""
    traj = min_time_spline(_panda_set(2026, 5, 0), FRANKA_PANDA)
    info = traj.info
    assert info["min_time"]["finish"] == "search point"
    assert info["min_time"]["finish_stretch"] > 1.0 + MARGIN
    assert info["limits_plan"]["check_rounds"] == 2
    assert check_limits(traj, FRANKA_PANDA).ok
    first = min_time_spline(_panda_set(2026, 5, 1), FRANKA_PANDA).info
    assert first["min_time"]["finish_stretch"] == 1.0 + MARGIN
    assert first["limits_plan"]["check_rounds"] == 1
