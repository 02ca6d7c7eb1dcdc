"""The real-time path of the combined method: a :class:`Replanner` made once per
trajectory (ruckig's ``Ruckig(dofs)`` pattern), whose :meth:`~Replanner.replace` costs a
few microseconds whatever the trajectory's length, optionally within actuator limits.

:func:`~splinetraj.replace_via_point` is the convenient call on top of it.
"""

from __future__ import annotations

import math
import threading
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_choice, as_float_array, check_finite, fmt
from ..exceptions import InfeasibleLimitsError, InputError, LimitsError, ReplanError
from ..limits.spec import QUANTITIES, Limits
from ..trajectory import Trajectory
from ._calls import no_polynomial
from ._info import ReplaceInfo
from ._knots import Knot, Lineage, lineage_of
from ._stretch_kernels import stretch_window
from .hermite_window import HermiteWindow
from .trig_window import TrigWindow

__all__ = ["Replanner", "REPLACE_METHODS", "ORDERS", "MAX_WINDOW_STRETCH", "thread_replanner"]

FloatArray = NDArray[np.float64]

#: Values accepted by ``method=``.
REPLACE_METHODS = ("trig", "quintic")

#: Orders of the online window.
ORDERS = (3, 4)

#: Within limits, a window is stretched by at most this factor; beyond it the request
#: is rejected (InfeasibleLimitsError).
MAX_WINDOW_STRETCH = 100.0

#: The stretch search scans factors ``GROWTH**k`` and then bisects the first bracket
#: down to `_FACTOR_TOL` (absolute, on the factor), in one compiled call
#: (`_stretch_kernels.stretch_window`; `_SEARCH`: its constants).
_GROWTH = 2.0**0.125
_FACTOR_TOL = 1e-6
_SEARCH = np.array([_GROWTH, MAX_WINDOW_STRETCH, _FACTOR_TOL])
_SEARCH.setflags(write=False)

#: A value may exceed a limit by this fraction of it (rounding): half of
#: ``check_limits``' default ``rtol``, so that what is accepted here passes there.
LIMIT_RTOL = 0.5e-12

_INF = float("inf")
_F8 = np.dtype(np.float64)
_new_info = object.__new__


class Replanner:
    """Replace via points of one trajectory while it runs, in real time.

    Made once per trajectory (like ruckig's ``Ruckig(dofs)``): it checks the options
    and the limits, compiles nothing at call time, and keeps per via point what a
    replacement needs from the trajectory (the window's breakpoints and end states,
    found on the first request for that point). :meth:`replace` then validates only
    what it must (the index, the new position, ``now``), makes one compiled call for
    the window (two new segments, or one for the final knot: the combined method of
    the paper's Sections 4-5, see :func:`~splinetraj.replace_via_point`) and splices
    it into the trajectory in O(1): the result shares every untouched segment.

    Parameters
    ----------
    trajectory : Trajectory
        Any trajectory of this library. It is not modified.
    order : {3, 4}
        Derivatives ``0..order-1`` are matched at the window ends and continuous at
        the new knot.
    equalize : bool
        Put the new knot in the middle of its window. The knot then moves in time
        (``info['knot_time']`` against ``info['original_knot_time']``), so joints
        whose position did not change move too.
    method : {'trig', 'quintic'}
        Trigonometric segments (the paper) or polynomial Hermite segments of degree
        ``2 order - 1``.
    limits : Limits, optional
        Actuator limits the new window must meet (velocity, acceleration, jerk and
        joint range, exactly as :func:`~splinetraj.check_limits` judges; see Notes).

    Notes
    -----
    Within limits: the window (from ``now`` if it falls inside it) is first built on
    its own times; if it crosses a limit, its intervals are stretched by one common
    factor ``k >= 1`` (the knot keeps its relative place; an equalised window stays
    equal), the least one that works: factors ``2**(j/8)`` are scanned and the first
    bracket bisected to ``1e-6`` (on the factor), the window and its bound at every
    factor tried in one compiled call for the whole search (`_stretch_kernels`;
    scanned factors the mean value theorem rules out are passed over unbuilt).
    Feasibility need not be monotone in ``k`` (the window ends' velocities are fixed,
    so a longer window can overshoot further), so a smaller working factor between
    two scanned ones is possible but not sought.
    What precedes the window is unchanged; everything after it is the old segments,
    the same coefficients, ``info['added_time']`` seconds later. A request is
    rejected (:class:`~splinetraj.exceptions.InfeasibleLimitsError`, nothing
    changed) when the state at the window's start or end, or the new position,
    already violates a limit, or when no factor up to `MAX_WINDOW_STRETCH` works.
    The window's extremes are bounded rigorously in compiled code (Bernstein
    subdivision for polynomial segments, a Taylor-remainder branch and bound for
    trigonometric ones), so an accepted window passes :func:`check_limits` (whose
    default ``rtol`` forgives 1e-12; the window is held to half of that).

    A Replanner is not thread-safe (it reuses its buffers): use one per thread, as
    :class:`~splinetraj.SetpointStream` does. It keeps its last result (so that
    :meth:`with_trajectory` recognises it and carries the look-ups over).

    Examples
    --------
    >>> import numpy as np
    >>> from splinetraj import Limits, cubic_spline
    >>> from splinetraj.online import Replanner
    >>> traj = cubic_spline([0, 2, 3, 5, 8], [120, 60, 80, 120, 0])  # Example V, deg
    >>> planner = Replanner(traj, order=4, method="trig")
    >>> new = planner.replace(2, 100.0, now=0.5)
    >>> float(new.evaluate(3.0)), new.info["added_time"]
    (100.0, 0.0)
    >>> lim = Limits(max_velocity=90.0, max_acceleration=150.0, max_jerk=400.0)
    >>> fitted = Replanner(traj, limits=lim).replace(2, 180.0, now=0.5)  # Example VII
    >>> round(fitted.info["added_time"], 3), round(fitted.t_end, 3)
    (2.991, 10.991)
    """

    def __init__(
        self,
        trajectory: Trajectory,
        *,
        order: int = 4,
        equalize: bool = False,
        method: str = "trig",
        limits: Limits | None = None,
    ) -> None:
        self._setup(trajectory, order, equalize, method, limits, False)

    def _setup(
        self, trajectory: Trajectory, order: int, equalize: bool, method: str,
        limits: Limits | None, shared: bool,
    ) -> None:
        if not isinstance(trajectory, Trajectory):
            raise InputError(
                f"`trajectory` must be a splinetraj Trajectory; got {type(trajectory).__name__}"
            )
        method = as_choice(method, "method", REPLACE_METHODS)
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or (
            order not in ORDERS
        ):
            raise InputError(f"`order` must be 3 or 4; got {order!r}")
        if not isinstance(equalize, (bool, np.bool_)):
            raise InputError(f"`equalize` must be True or False; got {equalize!r}")
        m = int(order)
        nj = trajectory.n_joints
        self._traj = trajectory
        self._m = m
        self._nj = nj
        self._equalize = bool(equalize)
        self._method = method
        self._n_knots = trajectory.n_knots
        if limits is not None:
            if not isinstance(limits, Limits):
                raise LimitsError(
                    f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}"
                )
            limits = limits.for_trajectory(trajectory)  # its unit, its joints by name
        self._limits = limits
        if limits is None:
            self._lim, self._wide, self._active = None, None, _NO_LIMITS
            self._window = _window(method, m, nj, 3)
        else:
            self._lim, self._wide, self._active = _limit_table(limits, nj)
            top = int(np.flatnonzero(self._active).max()) if self._active.any() else 0
            self._window = _window(method, m, nj, top + 3)
        self._set_buffers(shared)
        self._knots: list[Knot | None] = [None] * self._n_knots
        self._lineage: Lineage | None = None
        self._last: tuple[Any, ...] | None = None
        self._head = self._info_head(trajectory)

    def _set_buffers(self, shared: bool = False) -> None:
        """This replanner's buffers: its own (a replanner serves one thread at a time),
        or, `shared`, those of this thread (for one that lives during one call)."""
        window = self._window
        self._kernel = window.entry
        self._block1 = window.blocks[1]
        self._block2 = window.blocks[2]
        self._r_max = window.r_max
        self._shape = (self._nj,)
        self._strides = (8,)  # a contiguous row of float64
        self._no_poly = no_polynomial(self._nj)
        if shared:
            pool = _THREAD.__dict__.setdefault("buffers", {})
            got = pool.get(id(window))
            if got is None:
                got = pool[id(window)] = (window.workspace(), np.zeros(self._nj), np.zeros(8),
                                          window.pools())
            self._ws, self._q, self._rep, pools = got
        else:
            self._ws = window.workspace()
            self._q = np.zeros(self._nj)
            self._rep = np.zeros(8)
            pools = window.pools()
        self._take1 = pools[1].take
        self._take2 = pools[2].take
        self._scratch: dict[int, tuple[Any, ...]] = {}

    # ------------------------------------------------------------ properties
    @property
    def trajectory(self) -> Trajectory:
        """The trajectory whose via points this replanner replaces."""
        return self._traj

    @property
    def limits(self) -> Limits | None:
        return self._limits

    @property
    def order(self) -> int:
        return self._m

    @property
    def method(self) -> str:
        return self._method

    @property
    def equalize(self) -> bool:
        return self._equalize

    def with_trajectory(self, trajectory: Trajectory) -> Replanner:
        """A replanner with the same options for another trajectory (e.g. the result
        of a replacement: successive replacements), sharing this one's compiled
        constants and buffers: use one of the two at a time (from one thread).

        If `trajectory` is the result of this replanner's last replacement, the via
        points that replacement left alone (``j <= k - 3``; ``j >= k + 2`` unless
        limits added time) keep their window look-ups: successive replacements stay
        as cheap as the first on a warm replanner (the results are the same, bit for
        bit, as a new replanner's)."""
        if not isinstance(trajectory, Trajectory):
            raise InputError(
                f"`trajectory` must be a splinetraj Trajectory; got {type(trajectory).__name__}"
            )
        if trajectory.n_joints != self._nj:
            raise InputError(
                f"`trajectory` has {trajectory.n_joints} joints; this replanner's limits "
                f"and buffers are for {self._nj}"
            )
        if self._limits is not None and (trajectory.unit, trajectory.joint_names) != (
                self._traj.unit, self._traj.joint_names):
            raise InputError(
                f"`trajectory` declares unit {trajectory.unit!r} and joints "
                f"{trajectory.joint_names}; this replanner's limits are for unit "
                f"{self._traj.unit!r} and joints {self._traj.joint_names} (make a new Replanner)"
            )
        return self._child(trajectory, self._last)

    def _child(self, trajectory: Trajectory, last: tuple[Any, ...] | None) -> Replanner:
        """`with_trajectory` unchecked; `last`: this replanner's replacement whose
        result `trajectory` may be (then its look-ups are carried, `_knots.Lineage`)."""
        new = object.__new__(Replanner)
        new.__dict__.update(self.__dict__)  # options, constants, buffers; then its own:
        new._traj = trajectory
        new._n_knots = trajectory.n_knots
        new._knots = [None] * new._n_knots
        new._lineage = lineage_of(last, trajectory, self._knots, self._lineage)
        new._last = None
        new._head = new._info_head(trajectory)
        return new

    def _info_head(self, trajectory: Trajectory) -> tuple[Any, ...]:
        """The entries of a result's ``info`` that do not depend on the request:
        producer, base method, replace method, order (`ReplaceInfo`)."""
        return ("replace_via_point", trajectory.info.get("base_method", trajectory.method),
                self._method, self._m)

    def _knot(self, k: int) -> Knot:
        """The look-up of via point `k` (carried from an older revision if it holds)."""
        g = self._lineage.find(k) if self._lineage is not None else None
        if g is None:
            g = Knot(self._traj, k, self._m)
        self._knots[k] = g
        return g

    # ------------------------------------------------------------ the call
    def replace(
        self,
        index: int,
        position: ArrayLike,
        *,
        now: float,
        derivatives: ArrayLike | None = None,
    ) -> Trajectory:
        """The trajectory with via point `index` moved to `position`, from `now` on.

        Parameters
        ----------
        index : int
            Via-point index (``1 .. n_knots-1``, negative from the end).
        position : float or (n_joints,) array_like
            The new knot position, in the trajectory's position unit.
        now : float
            Current time of the motion, seconds.
        derivatives : (m-1,) or (m-1, n_joints) array_like, optional
            Derivatives ``1..m-1`` at the new knot (the final knot: its new end
            derivatives); default: the min-jerk choice (the final knot: the old ones).

        Returns
        -------
        Trajectory
            ``method='replanned'``; ``info`` as documented by
            :func:`~splinetraj.replace_via_point`, with ``'added_time'`` (s, 0 unless
            limits stretched the window), ``'window_stretch'`` (the factor) and
            ``'original_knot_time'``.

        Raises
        ------
        ReplanError
            The knot is already passed (``now >= t_i``).
        InfeasibleLimitsError
            No window meets the limits (see the class Notes).
        InputError
            A bad index, position, `now` or `derivatives`.
        """
        if index.__class__ is int and 0 < index < self._n_knots:
            k = index
        else:
            k = self._index(index)
        t_now = now if now.__class__ is float else _as_now(now)
        if not t_now - t_now == 0.0:
            raise InputError(f"`now` must be a finite time in seconds; got {t_now!r}")
        g = self._knots[k]
        if g is None:
            g = self._knot(k)
        if t_now >= g.t_knot:
            raise ReplanError(
                f"cannot replace via point `index`={index}: it is already passed "
                f"(t_{k}={g.t_knot!r} s <= `now`={t_now!r} s); the trajectory is unchanged"
            )
        pc = self._no_poly
        prow = 0
        px = -1.0
        if t_now <= g.t_prev:
            data = g.before
            if data is None:
                data = g.before_data(self._traj, self._m)
            t_start = g.t_prev
            start = g.a
            start_via = True
            cell = 0
            k_head = k - 1
        else:
            # The window starts at `now`, from the old trajectory's state there (the
            # left limit if `now` is a breakpoint that is not a via point): after the
            # segment it cuts, or at the breakpoint it equals.
            data = g.inside
            t_start = t_now
            count = 0
            for tb in g.inner:
                if tb < t_now:
                    count += 1
            block, row, t_seg, poly = g.segs[count]
            if poly is None:
                block.state(row, t_now - t_seg, self._m - 1, g.left_inside)
            else:  # evaluated by the window kernel itself
                pc = poly
                prow = row
                px = t_now - t_seg
            start = g.a + 1 + count
            start_via = False
            cell = 1 + count
            k_head = k
        if position.__class__ is np.ndarray and position.shape == self._shape:  # type: ignore[union-attr]
            if position.dtype is _F8 and position.strides == self._strides:  # type: ignore[union-attr]
                q = position  # the kernels only read it: no copy
            else:
                q = self._q
                q[:] = position
        else:
            q = self._q
            self._set_position(q, position)
        final = g.final
        mode = 2 if final else 0
        if derivatives is not None:  # on a copy: the cached rows keep the defaults
            m = self._m
            data = data.copy()
            data[2 * m + 1 :] = self._derivatives(derivatives)
            mode = 2 if final else 1
        t_end = g.t_end
        t_knot = 0.5 * (t_start + t_end) if self._equalize and not final else g.t_knot
        if final:
            n = 1
            slot = self._take1()
            make = self._block1
        else:
            n = 2
            slot = self._take2()
            make = self._block2
        out = slot[0]
        status = self._kernel(
            self._ws, data, q, out, mode, t_start, t_knot, t_end, self._r_max, pc, prow, px
        )
        if status:
            self._raise_bad_data(status, q)
        factor = 1.0
        shift = 0.0
        if self._lim is not None:
            factor = self._fit(g, data, q, mode, n, t_start, t_knot, t_end, slot)
            if factor != 1.0:
                shift = (factor - 1.0) * (t_end - t_start)
                t_end = t_end + shift
                t_knot = (
                    0.5 * (t_start + t_end) if self._equalize and not final
                    else t_start + factor * (g.t_knot - t_start)
                )
                self._kernel(self._ws, data, q, out, mode, t_start, t_knot, t_end,
                             self._r_max, self._no_poly, 0, -1.0)
        block = make(slot)
        breaks = slot[1]
        times = [t_start, t_end] if final else [t_start, t_knot, t_end]  # = breaks, exactly
        info = _new_info(ReplaceInfo)
        end = g.c
        new = self._traj._splice_window(
            block, breaks, times, start, start_via, end, shift, "replanned", info, g.splices,
            cell, k_head,
        )
        window = (t_start, t_end)
        if shift and not final:  # the shifted tail's start, as the new trajectory has it
            window = (t_start, new.breakpoint_time(start + n))
        head = self._head
        info._values = (head[0], head[1], k, head[2], head[3], self._equalize and not final,
                        window, t_end if final else t_knot, g.t_knot, slot[2], shift, factor)
        self._last = (new, k, end, start + n, shift)
        return new

    # ------------------------------------------------------------ validation
    def _index(self, index: Any) -> int:
        if index.__class__ is int:
            k = index + self._n_knots if index < 0 else index
            if 1 <= k < self._n_knots:
                return k
        return _knot_index(index, self._n_knots)

    def _set_position(self, row: FloatArray, position: ArrayLike) -> None:
        nj = self._nj
        if nj == 1 and position.__class__ in (float, int):
            row[0] = position
            return
        p = _as_position(position, nj)
        row[:] = p

    def _derivatives(self, derivatives: ArrayLike) -> FloatArray:
        m, nj = self._m, self._nj
        d = as_float_array(derivatives, "derivatives")
        if d.ndim == 1 and nj == 1 and d.shape == (m - 1,):
            d = d.reshape(m - 1, 1)
        if d.shape != (m - 1, nj):
            raise InputError(
                f"`derivatives` must have shape ({m - 1}, {nj}) (derivatives 1..{m - 1} at the "
                f"new knot, one column per joint); got shape {d.shape}"
            )
        check_finite(d, "derivatives")
        return d

    def _raise_bad_data(self, status: int, q: FloatArray) -> None:
        if status == 1:
            for j, v in enumerate(q.tolist()):
                if not -_INF < v < _INF:
                    raise InputError(f"`position` must be finite; position[{j}]={v!r}")
            raise ReplanError(  # pragma: no cover - states of a valid trajectory are finite
                "the trajectory's state at the window's ends is not finite"
            )
        raise ReplanError(  # pragma: no cover - the times come from the trajectory
            "the window's times are not increasing"
        )

    # ------------------------------------------------------------ limits
    def _fit(
        self, g: Knot, data: FloatArray, q: FloatArray, mode: int, n: int, t_start: float,
        t_knot: float, t_end: float, slot: tuple[Any, ...],
    ) -> float:
        """The least stretch factor of the window that meets the limits (1.0: none)."""
        window = self._window
        lim = cast(FloatArray, self._lim)
        wide = cast(FloatArray, self._wide)
        active, rep = self._active, self._rep
        if not window.within(slot, lim, wide, active, rep):
            return 1.0
        self._check_fixed(g, data, q, t_start, t_end)
        parts = self._scratch.get(n)
        if parts is None:
            fresh = window.slot(n)
            parts = self._scratch[n] = (fresh[0], window.search_views(fresh))
        stack, scale, par, coef, breaks = parts[1]
        factor = stretch_window(
            window.search, self._m, self._ws, data, q, parts[0], mode, t_start, g.t_knot,
            t_end, self._r_max, self._no_poly, stack, scale, par, coef, breaks, lim, wide,
            active, rep, 1 if self._equalize and not g.final else 0, _SEARCH,
        )
        if factor < 0.0:
            raise InfeasibleLimitsError(
                f"no stretch of the window [{fmt(t_start)}, {fmt(t_end)}] s up to "
                f"x{MAX_WINDOW_STRETCH:g} meets the limits: at x{-factor:.4g}, "
                f"{self._violation(rep)}; the trajectory is unchanged"
            )
        return factor

    def _check_fixed(
        self, g: Knot, data: FloatArray, q: FloatArray, t_start: float, t_end: float
    ) -> None:
        """Reject when data the window cannot change already violate a limit: the
        states at its ends (derivatives 0..m-1) and the new knot's position."""
        lim = cast(FloatArray, self._lim)
        wide = cast(FloatArray, self._wide)
        m = self._m
        checks = [("the state at the window's start", t_start, data[:m], range(min(m, 4)))]
        if not g.final:
            checks.append(("the state at the window's end", t_end, data[m + 1 : 2 * m + 1],
                           range(min(m, 4))))
        checks.append(("the new position", g.t_knot, q[None], range(1)))
        for what, t, rows, orders in checks:
            for r in orders:
                if not self._active[r]:
                    continue
                lo, hi = lim[r, 0], lim[r, 1]
                bad = (rows[r] > wide[r, 1]) | (rows[r] < wide[r, 0])
                if bad.any():
                    j = int(np.argmax(bad))
                    v = float(rows[r, j])
                    limit = float(hi[j] if v > hi[j] else lo[j])
                    raise InfeasibleLimitsError(
                        f"cannot meet the limits: {what} already violates them: "
                        f"{QUANTITIES[r]} of {self._traj.joint_label(j)} is {v:.6g} at "
                        f"t={t:.6g} s "
                        f"(limit {limit:.6g}); no stretch of the window changes it, the "
                        "trajectory is unchanged"
                    )

    @staticmethod
    def _violation(rep: FloatArray) -> str:
        kind, r, j, seg, t, v, limit = rep[:7].tolist()
        how = "reaches" if kind == 1.0 else "is bounded only by"
        return (
            f"{QUANTITIES[int(r)]} of joint {int(j)} {how} {v:.6g} at t={t:.6g} s "
            f"(new segment {int(seg)}; limit {limit:.6g})"
        )


# ---------------------------------------------------------------- helpers
def thread_replanner(
    trajectory: Trajectory, order: int, equalize: bool, method: str, limits: Limits | None
) -> Replanner:
    """A replanner on this thread's buffers (for `replace_via_point`: use it from
    this thread only)."""
    planner = Replanner.__new__(Replanner)
    planner._setup(trajectory, order, equalize, method, limits, True)
    return planner


def release(planner: Replanner) -> tuple[Any, ...] | None:
    """Detach `planner` from its trajectory and its last result, so that a kept
    replanner keeps neither alive; return that replacement's record without its result
    (what :func:`resume` needs to carry the look-ups on to it), or None."""
    last = planner._last
    planner._traj = planner._last = None  # type: ignore[assignment]
    return None if last is None else last[1:]


def resume(planner: Replanner, trajectory: Trajectory, record: tuple[Any, ...] | None
           ) -> Replanner:
    """A released `planner` for `trajectory`: re-attached (``record`` None: it was
    made for `trajectory`), or moved on to `trajectory`, the result of the replacement
    `record` describes (its look-ups carried, as by `with_trajectory`)."""
    if record is None:
        planner._traj = trajectory
        return planner
    return planner._child(trajectory, (trajectory, *record))


_WINDOWS: dict[tuple[str, int, int, int], TrigWindow | HermiteWindow] = {}

#: Per thread: the buffers of replanners made for one call (`replace_via_point`).
_THREAD = threading.local()


def _window(method: str, m: int, nj: int, r_max: int) -> TrigWindow | HermiteWindow:
    """The window of `method` (immutable constants), shared by every replanner."""
    key = (method, m, nj, r_max)
    got = _WINDOWS.get(key)
    if got is None:
        got = (TrigWindow if method == "trig" else HermiteWindow)(m, nj, r_max)
        _WINDOWS[key] = got  # benign race: equal objects
    return got


_NO_LIMITS = np.zeros(4, dtype=bool)
_NO_LIMITS.setflags(write=False)


def _limit_table(limits: Limits, nj: int) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """(4, 2, nj) lower/upper limits of derivatives 0..3 (+-inf: none); the same widened
    by `LIMIT_RTOL` of each limit (of the half range for positions), what window values
    are compared with; and which derivatives are limited."""
    if not isinstance(limits, Limits):
        from ..exceptions import LimitsError

        raise LimitsError(f"`limits` must be a splinetraj.Limits; got {type(limits).__name__}")
    active = np.zeros(4, dtype=bool)
    table = np.empty((4, 2, nj))
    table[:, 0] = -_INF
    table[:, 1] = _INF
    for r, q in enumerate(QUANTITIES):
        lo, hi = limits.lower(q, nj), limits.upper(q, nj)
        if lo is not None and hi is not None:
            table[r, 0], table[r, 1] = lo, hi
            active[r] = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    with np.errstate(invalid="ignore"):
        slack = LIMIT_RTOL * np.maximum(np.abs(table[:, 0]), np.abs(table[:, 1]))
        slack[0] = LIMIT_RTOL * 0.5 * (table[0, 1] - table[0, 0])
    slack = np.where(np.isfinite(slack), slack, 0.0)
    wide = np.stack((table[:, 0] - slack, table[:, 1] + slack), axis=1)
    for arr in (table, wide, active):
        arr.setflags(write=False)
    return table, np.ascontiguousarray(wide), active


def _knot_index(index: Any, n_knots: int) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise InputError(f"`index` must be an integer via-point index; got {index!r}")
    k = int(index)
    if k < 0:
        k += n_knots
    if not 1 <= k <= n_knots - 1:
        if k == 0:
            raise InputError(
                f"`index`={index} is the start knot t_0: the start of the motion cannot be "
                f"replaced (valid: 1..{n_knots - 1}, or -1 for the final knot)"
            )
        raise InputError(
            f"`index` must be in 1..{n_knots - 1} (via points of the trajectory, "
            f"counting knot_times) or -{n_knots - 1}..-1; got {index}"
        )
    return k


def _as_position(position: ArrayLike, nj: int) -> FloatArray:
    try:
        p = np.asarray(position, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"`position` must be numeric; got {position!r} ({exc})") from None
    if p.ndim == 0 and nj == 1:
        p = p.reshape(1)
    if p.shape != (nj,):
        raise InputError(
            f"`position` must have shape ({nj},) (one new position per joint"
            f"{'; a float is accepted for one joint' if nj == 1 else ''}); got shape {p.shape}"
        )
    return p


def _as_now(now: Any) -> float:
    try:
        t = float(now)
    except (TypeError, ValueError):
        raise InputError(f"`now` must be a finite time in seconds; got {now!r}") from None
    if math.isnan(t) or math.isinf(t):
        raise InputError(f"`now` must be a finite time in seconds; got {t!r}")
    return t
