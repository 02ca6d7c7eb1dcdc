"""The LPs of :func:`~splinetraj.min_time_spline`'s search (:mod:`splinetraj.trig._slp`):
rows of a fixed width, row generation, split data steps, over HiGHS (``highspy``)."""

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

#: Rows of the LP given to HiGHS first: those of smallest slack, `_FIRST_ROWS` times the
#: number of its variables; the others are added when the solution violates them (the
#: optimum is the full LP's). Measured on LPs captured from the search (split steps):
#: 0.35-0.5 times the variables solve 5-10 % faster than 1 times on 5-point plans, the
#: same within 6 % on 10-point ones.
_FIRST_ROWS = 0.4


class _Rows(NamedTuple):
    """Rows ``sum_w vals[:, w] x[cols[:, w]] <= rhs`` of a fixed width (col -1: none)."""

    cols: NDArray[np.intp]
    vals: FloatArray
    rhs: FloatArray

    def take(self, keep: NDArray[Any]) -> _Rows:
        return _Rows(self.cols[keep], self.vals[keep], self.rhs[keep])

    def lhs(self, x: FloatArray) -> FloatArray:
        return np.einsum("pw,pw->p", self.vals, np.append(x, 0.0)[self.cols])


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
    """``argmin c x + mu |x_s|_1`` subject to candidate rows ``a x <= b`` and
    ``lb <= x <= ub`` (HiGHS dual simplex through ``highspy``, no presolve), where
    ``x_s = x[split]`` (the search's data steps) is given to HiGHS as ``p - n``,
    ``p, n >= 0``, each with the cost `mu`: a step that no row needs stays 0 (a boxed
    column without cost would sit at a bound of its box, a random move of its datum).
    By row generation: the candidates of smallest slack first, then every candidate
    the solution violates, until none is, so the optimum is the full LP's. Candidates
    added later (the search's exchange rounds) re-solve from the last basis. With
    `solver` (from :func:`new_solver`), that HiGHS instance is cleared and reused."""

    def __init__(self, c: FloatArray, lb: FloatArray, ub: FloatArray, split: slice,
                 mu: float, solver: Any = None):
        import highspy

        self._inf = highspy.kHighsInf
        self._optimal = highspy.HighsModelStatus.kOptimal
        if solver is None:
            solver = new_solver()
        else:
            solver.clearModel()
        self.hs = hs = solver
        self.n = n = c.size
        self.c, self.lb, self.ub = c, lb, ub
        self.split = split
        s_lb, s_ub = lb[split], ub[split]
        self.n_split = n_s = s_lb.size
        # HiGHS columns: x with p in place of x_s, then n
        cost = c.copy()
        cost[split] = mu
        col_lb, col_ub = lb.copy(), ub.copy()
        col_lb[split], col_ub[split] = np.maximum(s_lb, 0.0), np.maximum(s_ub, 0.0)
        cost = np.concatenate([cost, np.full(n_s, mu)])
        col_lb = np.concatenate([col_lb, np.maximum(-s_ub, 0.0)])
        col_ub = np.concatenate([col_ub, np.maximum(-s_lb, 0.0)])
        hs.addCols(n + n_s, cost, col_lb, col_ub, 0, np.zeros(1, dtype=np.int32),
                   np.zeros(0, dtype=np.int32), np.zeros(0))
        # candidate blocks and which of their rows HiGHS has
        self.all_rows: list[_Rows] = []
        self._in_model: list[NDArray[np.bool_]] = []

    def _add(self, rows: _Rows) -> None:
        """Rows given to HiGHS: each column of ``x_s`` twice (``p``, and ``n`` negated)."""
        start, stop = self.split.start, self.split.stop
        in_split = (rows.cols >= start) & (rows.cols < stop)
        cols = np.concatenate([rows.cols, np.where(in_split, rows.cols - start + self.n, -1)],
                              axis=1)
        vals = np.concatenate([rows.vals, -rows.vals], axis=1)
        used = cols >= 0
        count = used.sum(axis=1)
        first = np.zeros(count.size, dtype=np.int32)
        np.cumsum(count[:-1], out=first[1:])
        self.hs.addRows(rows.rhs.size, np.full(rows.rhs.size, -self._inf), rows.rhs,
                        int(count.sum()), first, cols[used].astype(np.int32), vals[used])

    def add_candidates(self, rows: _Rows) -> None:
        b = rows.rhs
        if b.size == 0:
            return
        self.all_rows.append(rows)
        k = max(1, int(_FIRST_ROWS * (self.n + self.n_split)))
        first = np.ones(b.size, dtype=bool)
        if k < b.size:
            first[:] = False
            first[np.argpartition(b, k - 1)[:k]] = True
            self._add(rows.take(first))
        else:
            self._add(rows)
        self._in_model.append(first)

    def solve(self) -> FloatArray | None:
        """The optimum ``x`` over every candidate, or None if infeasible."""
        n = self.n
        while True:
            self.hs.run()
            if self.hs.getModelStatus() != self._optimal:
                return None
            col = np.asarray(self.hs.getSolution().col_value, dtype=np.float64)
            x = col[:n].copy()
            x[self.split] -= col[n:]
            added = False
            for rows, have in zip(self.all_rows, self._in_model, strict=True):
                if have.all():
                    continue
                bad = ~have & (rows.lhs(x) > rows.rhs + 1e-9 * np.maximum(1.0, np.abs(rows.rhs)))
                if bad.any():
                    added = True
                    self._add(rows.take(bad))
                    have |= bad
            if not added:
                return x
