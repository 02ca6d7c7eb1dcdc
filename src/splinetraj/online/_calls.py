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
    """`kernel` for arguments of exactly the types of `example` (run once with them):
    its compiled entry point when numba exposes it (the dispatcher resolves the
    argument types on every call, a third of a small kernel's call cost), else the
    dispatcher itself. Only for callers that always pass those types."""
    kernel(*example)
    try:
        from numba import typeof

        return kernel.overloads[tuple(typeof(a) for a in example)].entry_point
    except (AttributeError, KeyError, TypeError, ImportError):  # not compiled (no JIT)
        return kernel
