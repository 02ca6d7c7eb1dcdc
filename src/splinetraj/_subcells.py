"""Sub-cell Taylor bounds for the sampled extremes of segment families without a
closed form (:func:`splinetraj.segments._sampled_extremes`; issue 16: the whole-cell
bound ``2 M3 delta**3`` was up to 1.9 % of the peak at flat extrema)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["SUBCELLS", "subcell_bounds"]

FloatArray = NDArray[np.float64]

#: Sub-cells of each cell that could hide an extremum ("suspect" cells, see
#: `_sampled_extremes`): the accuracy bound there falls with their width cubed.
SUBCELLS = 32


def subcell_bounds(
    block: Any,
    rows: NDArray[np.intp],
    h: FloatArray,
    r: int,
    suspect: NDArray[np.bool_],
    m3: FloatArray,
    n_s: int,
    found: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    reach_hi: FloatArray,
    reach_lo: FloatArray,
    offsets: FloatArray | None = None,
) -> None:
    """Bound derivative r over the suspect cells (segment, cell, joint) of
    `_sampled_extremes`, in place.

    Each suspect cell is cut into ``SUBCELLS`` sub-cells of width ``d``; from the value
    ``f``, slope ``f'`` and curvature ``f''`` at a sub-cell's left end, Taylor's theorem
    gives ``f(x + u) <= max_{0<=u<=d} (f + f' u + f'' u**2 / 2) + M3 d**3 / 6`` (and the
    mirror lower bound), with ``M3`` the block's bound of ``|derivative r + 3|``: a bound
    ``SUBCELLS**3`` times tighter than the whole cell's ``2 M3 delta**3`` (12x more from
    the constant). The sub-cell samples are values of the function, so they also update
    the found extremes `found` = (max, max time, min, min time) in place. `offsets`: as
    in `_sampled_extremes`."""
    max_v, max_t, min_v, min_t = found
    n_cells = n_s - 1
    i_s, i_c, i_j = np.nonzero(suspect)
    key, inv = np.unique(i_s * n_cells + i_c, return_inverse=True)
    ps, pc = key // n_cells, key % n_cells
    k = SUBCELLS
    width = h[ps] / n_cells  # (P,)
    x = (pc[:, None] + np.linspace(0.0, 1.0, k + 1)[None, :]) * width[:, None]  # (P, k+1)
    if offsets is not None:  # parts of segments from local time `offsets`
        x = x + offsets[ps][:, None]
    f0, f1, f2 = (v.reshape(ps.size, k + 1, -1) for v in block.evaluate(
        np.repeat(rows[ps], k + 1), x.reshape(-1), (r, r + 1, r + 2)))
    d = (width / k)[:, None, None]
    a0, a1, a2 = f0[:, :-1], f1[:, :-1], f2[:, :-1]
    end = a0 + a1 * d + 0.5 * a2 * d * d
    with np.errstate(divide="ignore", invalid="ignore"):
        u = -a1 / a2
        vertex = a0 - 0.5 * a1 * a1 / a2
    inside = (u > 0.0) & (u < d)
    rem = m3[ps][:, None, :] * d**3 / 6.0
    up = np.maximum(np.maximum(a0, end), np.where(inside & (a2 < 0), vertex, -np.inf)) + rem
    down = np.minimum(np.minimum(a0, end), np.where(inside & (a2 > 0), vertex, np.inf)) - rem
    sel_up, sel_down = up.max(axis=1)[inv, i_j], down.min(axis=1)[inv, i_j]  # per suspect
    np.maximum.at(reach_hi, (i_s, i_j), sel_up)
    np.minimum.at(reach_lo, (i_s, i_j), sel_down)
    # The samples themselves are attained values: better extremes where they exceed.
    vals = f0[inv, :, i_j]  # (n_suspect, k+1)
    times = x[inv]
    j_hi, j_lo = vals.argmax(axis=1), vals.argmin(axis=1)
    for val, t, sign, best, when in ((vals.max(axis=1), times[np.arange(i_s.size), j_hi], 1.0,
                                      max_v, max_t),
                                     (vals.min(axis=1), times[np.arange(i_s.size), j_lo], -1.0,
                                      min_v, min_t)):
        for n in np.flatnonzero(sign * (val - best[i_s, i_j]) > 0):
            best[i_s[n], i_j[n]] = val[n]
            when[i_s[n], i_j[n]] = t[n]
