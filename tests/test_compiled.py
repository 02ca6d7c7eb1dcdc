"""Tests of splinetraj._compiled: the ahead-of-time kernels and their numba fallback.

The extension exists when the package was built (`pip install -e .` or `python setup.py
build_ext --inplace`); the tests that need it skip otherwise (a source tree on PYTHONPATH).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from splinetraj import _compiled
from splinetraj.exceptions import CompiledKernelsWarning

needs_extension = pytest.mark.skipif(
    _compiled.aot_module() is None, reason="the compiled extension is not built (JIT mode)"
)

SCRIPT = """
import json, sys
import numpy as np
from splinetraj import cubic_spline, replace_via_point, trig_spline
rng = np.random.default_rng(17)
t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 2.0, 7))])
q = rng.normal(size=(8, 3))
ts = np.linspace(t[0], t[-1], 997)
out = {}
for name, traj in (("cubic", cubic_spline(t, q)), ("trig4", trig_spline(t, q)),
                   ("trig3", trig_spline(t, q, order=3, optimize_with="equal")),
                   ("replaced", replace_via_point(cubic_spline(t, q), 3, q[3] + 0.5, now=0.1))):
    out[name] = [a.tobytes().hex() for a in traj.evaluate_all(ts, 3)]
print(json.dumps({"numba": "numba" in sys.modules, "bits": out}))
"""


def _run(**env: str) -> dict:
    full = {**os.environ, "SPLINETRAJ_CHECK_KERNELS": "0", **env}
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          env=full, check=True, timeout=1200)
    return json.loads(done.stdout.splitlines()[-1])


def test_source_hash_is_stable_and_fits_int64() -> None:
    h = _compiled.source_hash()
    assert h == _compiled.source_hash() and 0 < h < 2**60


@needs_extension
def test_extension_has_every_kernel_and_its_sources_hash() -> None:
    ext = _compiled.aot_module()
    assert ext.source_hash() == _compiled.source_hash()
    import splinetraj.trig._eval_kernels as ev

    assert "numba" not in type(ev._nb_evaluate_times_m4).__module__


@needs_extension
def test_compiled_and_jit_give_the_same_bits_and_no_numba_at_run_time(tmp_path) -> None:
    """The extension runs without importing numba, and numba's JIT (fallback) computes the
    same bits for cubic, trig (m = 3, 4) and a replanned trajectory, every derivative."""
    aot = _run()
    jit = _run(SPLINETRAJ_JIT="1", NUMBA_CACHE_DIR=str(tmp_path))
    assert aot["numba"] is False and jit["numba"] is True
    assert aot["bits"] == jit["bits"]


@needs_extension
def test_checked_kernels_reject_a_wrong_layout() -> None:
    """Under SPLINETRAJ_CHECK_KERNELS (the suite) a non-contiguous array is an error, not
    garbage: the extension itself would read it as contiguous."""
    from splinetraj import _kernels

    breaks = np.arange(4.0)
    t = np.linspace(0.0, 3.0, 10)
    idx = np.empty(5, dtype=np.intp)
    if os.environ.get("SPLINETRAJ_CHECK_KERNELS") != "1":
        pytest.skip("argument checks are off")
    with pytest.raises(TypeError, match=r"_kernels__locate argument 1: expected array\(float64"):
        _kernels.locate(breaks, t[::2], idx)
    assert _kernels.locate(breaks, t[::2].copy(), idx) == -1
    assert idx.tolist() == [0, 0, 1, 2, 2]


@needs_extension
def test_stale_extension_is_not_used(monkeypatch) -> None:
    monkeypatch.setattr(_compiled, "source_hash", lambda: 12345)
    with pytest.warns(CompiledKernelsWarning, match="built from other kernel sources"):
        assert _compiled.aot_module.__wrapped__() is None


def test_jit_cache_is_keyed_by_every_kernel_source(tmp_path) -> None:
    """In JIT mode the kernels are cached in a folder named by the hash of all kernel
    files, so a kernel inlining another file's kernel is never run from a stale cache."""
    code = (
        "import numpy as np\n"
        "from splinetraj import _compiled, _kernels\n"
        "assert _kernels.locate_one(np.arange(4.0), 1.5) == 1\n"
        "print(f'{_compiled.source_hash():015x}')\n"
    )
    env = {**os.environ, "SPLINETRAJ_JIT": "1", "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True, timeout=600)
    key = done.stdout.split()[-1]
    assert key == f"{_compiled.source_hash():015x}"
    cached = list((tmp_path / "splinetraj").rglob("*.nbi"))
    assert cached and all(p.relative_to(tmp_path / "splinetraj").parts[0] == f"kernels-{key}"
                          for p in cached)
    assert any("locate_one" in p.name for p in cached)


_TIME_VALUES = st.one_of(
    st.floats(-10.0, 10.0), st.sampled_from([np.nan, np.inf, -np.inf, 1.7e308, -1.7e308, 0.0]),
)


@settings(max_examples=400, deadline=None)
@given(t=st.lists(_TIME_VALUES, min_size=0, max_size=8))
@example(t=[-1.7e308, 1.7e308])  # finite, increasing, and the step overflows to inf
@example(t=[0.0, np.inf])
@example(t=[0.0, 0.0, np.nan])  # not increasing first, non-finite later: 1
def test_first_bad_time_matches_numpy(t: list[float]) -> None:
    """The compiled gate of `as_times`: 1 if any time is non-finite, else 2 if some step
    is not positive, else 0, exactly as numpy says (its one-pass shortcut included)."""
    from splinetraj import _kernels

    arr = np.array(t, dtype=np.float64)
    want = 1 if not np.all(np.isfinite(arr)) else 2 if np.any(np.diff(arr) <= 0) else 0
    assert _kernels.first_bad_time(arr) == want
