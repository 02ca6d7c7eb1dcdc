"""The windows' compiled kernels called without numba's per-call type dispatch."""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["compiled_entry", "no_polynomial"]


@cache
def no_polynomial(nj: int) -> NDArray[np.float64]:
    """The windows' placeholder for "no old polynomial segment" (read-only, as
    blocks' coefficients are: one compiled signature)."""
    arr = np.zeros((1, 1, nj))
    arr.setflags(write=False)
    return arr


def compiled_entry(kernel: Any, *example: Any) -> Any:
    """`kernel` for arguments of exactly the types of `example` (run once with them).

    Ahead-of-time kernels (``splinetraj._compiled``) are returned as they are. A kernel
    numba compiles at run time is returned as its compiled entry point, which skips the
    dispatcher's resolution of the argument types on every call (a third of a small
    kernel's call cost) and, like the ahead-of-time functions, does not check the
    arrays' dimensions or layout: only for callers that always pass those types."""
    kernel(*example)
    overloads = getattr(kernel, "overloads", None)
    if overloads is None:  # ahead of time (or the test suite's checked wrapper)
        return kernel
    from numba import typeof

    try:
        return overloads[tuple(typeof(a) for a in example)].entry_point
    except (AttributeError, KeyError, TypeError):  # pragma: no cover - numba internals
        return kernel
