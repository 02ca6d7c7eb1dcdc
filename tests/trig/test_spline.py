"""trig_spline's option spelling: `objective=` (shared with min_jerk_derivatives), the
deprecated string `derivatives=`, and re-planning from the options it records."""

from __future__ import annotations

import numpy as np
import pytest

from splinetraj import Limits, min_jerk_derivatives, scale_to_limits, trig_spline
from splinetraj.exceptions import InputError
from splinetraj.trajectory import Trajectory

T = np.array([0.0, 1.0, 2.5, 4.0, 6.0])
Q = np.random.default_rng(5).standard_normal((5, 2))
X = np.linspace(0.0, 6.0, 301)


@pytest.mark.parametrize("objective", ["min_jerk", "min_acceleration"])
@pytest.mark.parametrize("order", [3, 4])
def test_string_derivatives_is_a_deprecated_alias_of_objective(objective, order) -> None:
    new = trig_spline(T, Q, order, objective=objective, optimize_with="actual")
    with pytest.warns(DeprecationWarning, match="objective="):
        old = trig_spline(T, Q, order, objective, optimize_with="actual")
    for d in range(4):
        assert np.array_equal(new.evaluate(X, d), old.evaluate(X, d))
    assert np.array_equal(new.info["cost"], old.info["cost"])
    assert new.info["options"] == old.info["options"]
    assert new.info["options"]["objective"] == objective and "derivatives" not in new.info["options"]


def test_objective_and_string_derivatives_together_are_refused() -> None:
    with pytest.warns(DeprecationWarning), pytest.raises(InputError, match="not also a string"):
        trig_spline(T, Q, derivatives="min_jerk", objective="min_jerk")


def test_same_spelling_as_min_jerk_derivatives() -> None:
    """order=3, optimize_order=4, objective=...: the same knot derivatives and cost."""
    traj = trig_spline(T, Q, 3, objective="min_acceleration", optimize_order=4,
                       optimize_with="actual")
    kd, cost = min_jerk_derivatives(T, Q, 3, objective="min_acceleration", optimize_order=4,
                                    optimize_with="actual")
    assert np.array_equal(traj.info["knot_derivatives"], kd[:, :3])
    assert np.array_equal(traj.info["cost"], cost)


def test_given_derivatives_report_the_chosen_objective() -> None:
    kd, _ = min_jerk_derivatives(T, Q, 4)
    jerk = trig_spline(T, Q, 4, kd[:, 1:])
    acc = trig_spline(T, Q, 4, kd[:, 1:], objective="min_acceleration")
    assert jerk.info["objective"] == "min_jerk" and acc.info["objective"] == "min_acceleration"
    assert np.array_equal(jerk.evaluate(X), acc.evaluate(X))
    assert not np.array_equal(jerk.info["cost"], acc.info["cost"])


def test_files_saved_with_the_old_spelling_rescale_without_a_warning(recwarn) -> None:
    """A trajectory saved before objective= existed records derivatives='min_jerk' in its
    options; per-interval scaling re-plans it the same way as a new one."""
    new = trig_spline(T, Q, 4)
    data = new.to_dict()
    opts = dict(data["info"]["options"])
    opts["derivatives"] = opts.pop("objective")  # the options as the old code wrote them
    data["info"]["options"] = opts
    old = Trajectory.from_dict(data)
    lim = Limits(max_velocity=1.0, max_acceleration=2.0)
    a = scale_to_limits(new, lim, method="per_interval", polish=False)
    b = scale_to_limits(old, lim, method="per_interval", polish=False)
    assert np.array_equal(a.breakpoints, b.breakpoints)
    assert np.array_equal(a.evaluate(a.breakpoints), b.evaluate(b.breakpoints))
    assert not [w for w in recwarn if issubclass(w.category, DeprecationWarning)]
