"""The LPs of :func:`~splinetraj.min_time_spline`'s search (:mod:`splinetraj.trig._slp`):
rows of a fixed width, row generation and warm starts over HiGHS (``highspy``)."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["RowGenerationLP", "new_solver"]

FloatArray = NDArray[np.float64]

#: HiGHS options besides presolve off, measured on the search's own LPs (5 and 10 via
#: points, captured from the benchmark): Devex pricing and no scaling (the rows are
#: normalised by their limit already) solve them 1.3-1.9x faster than the defaults.
_HIGHS_OPTIONS = {"simplex_dual_edge_weight_strategy": 1, "simplex_scale_strategy": 0}

#: Rows of the LP given to HiGHS first (the smallest slacks; at least one per
#: variable): the others are added when the solution violates them (the optimum is the
#: full LP's, at about half the time on the benchmark sets).
import os as _os
_LP_FIRST_ROWS = float(_os.environ.get('ST_FR', '0.1'))
_FIRST_N = float(_os.environ.get('ST_FN', '1.0'))


class _Rows(NamedTuple):
    """Rows ``sum_w vals[:, w] x[cols[:, w]] <= rhs`` of a fixed width (col -1: none)."""

    cols: NDArray[np.intp]
    vals: FloatArray
    rhs: FloatArray
    keys: NDArray[np.intp]  # identity across steps (-1: none), for the warm start

    def take(self, keep: NDArray[np.bool_]) -> _Rows:
        return _Rows(self.cols[keep], self.vals[keep], self.rhs[keep], self.keys[keep])

    def lhs(self, x: FloatArray) -> FloatArray:
        return np.einsum("pw,pw->p", self.vals, np.append(x, 0.0)[self.cols])


class _Warm(NamedTuple):
    """The last optimal basis of an LP of the search: column statuses and the keys of
    the rows that were not basic (active)."""

    col_status: list[Any]
    active: NDArray[np.intp]


def new_solver() -> Any:
    """A HiGHS instance with the options of the search's LPs (quiet, no presolve,
    `_HIGHS_OPTIONS`); :class:`RowGenerationLP` clears and reuses one it is given."""
    import highspy

    hs = highspy.Highs()
    hs.setOptionValue("output_flag", False)
    hs.setOptionValue("presolve", "off")
    for key, value in _HIGHS_OPTIONS.items():
        hs.setOptionValue(key, value)
    return hs


class RowGenerationLP:
    """``argmin c x`` subject to candidate rows ``a x <= b`` and ``lb <= x <= ub``
    (HiGHS dual simplex through ``highspy``, no presolve), by row generation: the
    candidates of smallest slack first, then every candidate the solution violates,
    until none is, so the optimum is the full LP's. Candidates added later (the
    search's exchange rounds) re-solve from the last basis. With `warm` (the previous
    step's basis), the rows active there are given first and the solve starts from
    that basis (HiGHS completes it where the rows differ: an "alien" basis). With
    `solver` (from :func:`new_solver`), that HiGHS instance is cleared and reused."""

    def __init__(self, c: FloatArray, lb: FloatArray, ub: FloatArray, warm: _Warm | None = None,
                 solver: Any = None):
        import highspy

        self._hp = highspy
        self._inf = highspy.kHighsInf
        self._optimal = highspy.HighsModelStatus.kOptimal
        if solver is None:
            solver = new_solver()
        else:
            solver.clearModel()
        self.hs = hs = solver
        hs.addCols(c.size, c, lb, ub, 0, np.zeros(1, dtype=np.int32),
                   np.zeros(0, dtype=np.int32), np.zeros(0))
        self.n = c.size
        self.c, self.lb, self.ub = c, lb, ub
        self.pending: list[_Rows] = []
        self.all_rows: list[_Rows] = []
        self.warm_used = False
        self.warm = warm if warm is not None and len(warm.col_status) == c.size else None
        self.keys: list[NDArray[np.intp]] = []

    def _add(self, rows: _Rows) -> None:
        used = rows.cols >= 0
        start = np.concatenate([[0], np.cumsum(used.sum(axis=1))[:-1]]).astype(np.int32)
        idx = rows.cols[used].astype(np.int32)
        self.hs.addRows(rows.rhs.size, np.full(rows.rhs.size, -self._inf), rows.rhs, idx.size,
                        start, idx, rows.vals[used])
        self.keys.append(rows.keys)

    def add_candidates(self, rows: _Rows) -> None:
        b = rows.rhs
        if b.size == 0:
            return
        self.all_rows.append(rows)
        first = np.zeros(b.size, dtype=bool)
        first[np.argsort(b, kind="stable")[:max(int(_FIRST_N * self.n), int(_LP_FIRST_ROWS * b.size))]] = True
        warm, self.warm = self.warm, None
        active = None
        if warm is not None:
            active = np.zeros(b.size, dtype=bool)
            if warm.active.size:
                seen = np.zeros(max(int(warm.active.max()), int(rows.keys.max())) + 1,
                                dtype=bool)
                seen[warm.active] = True
                keyed = rows.keys >= 0
                active[keyed] = seen[rows.keys[keyed]]
            first |= active
        self._add(rows.take(first))
        if active is not None and warm is not None:
            st = self._hp.HighsBasisStatus
            basis = self._hp.HighsBasis()
            basis.col_status = warm.col_status
            status = (st.kBasic, st.kUpper)
            basis.row_status = [status[a] for a in active[first].tolist()]
            basis.alien = True
            self.hs.setBasis(basis)
            self.warm_used = True
        if not first.all():
            self.pending.append(rows.take(~first))

    def warm_state(self) -> _Warm:
        """The current basis as a :class:`_Warm` (after an optimal :meth:`solve`)."""
        basis = self.hs.getBasis()
        keys = np.concatenate(self.keys) if self.keys else np.zeros(0, dtype=np.intp)
        basic = self._hp.HighsBasisStatus.kBasic
        status = basis.row_status
        nonbasic = np.fromiter(map(int, status), dtype=np.int64, count=len(status)) != int(basic)
        return _Warm(basis.col_status, keys[nonbasic & (keys >= 0)])

    def solve(self) -> FloatArray | None:
        """The optimum over every candidate, or None if infeasible."""
        while True:
            self.hs.run()
            if self.hs.getModelStatus() != self._optimal:
                return None
            x = np.asarray(self.hs.getSolution().col_value, dtype=np.float64)
            rest = []
            added = False
            for rows in self.pending:
                bad = rows.lhs(x) > rows.rhs + 1e-9 * np.maximum(1.0, np.abs(rows.rhs))
                if bad.any():
                    added = True
                    self._add(rows.take(bad))
                    if not bad.all():
                        rest.append(rows.take(~bad))
                else:
                    rest.append(rows)
            self.pending = rest
            if not added:
                return x
