"""First calls in a fresh process: what a new user waits for (issue 17).

Run: ``python benchmarks/first_calls.py [--jit]``

Each case runs in its own new Python process with an empty numba cache directory
(``NUMBA_CACHE_DIR``): the time of ``import`` plus the first call, and of a second
call in the same process. With the compiled extension (``pip install``) nothing
compiles; ``--jit`` also times the fallback (``SPLINETRAJ_JIT=1``: numba compiles each
kernel on first use), and the import of numpy alone for scale.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CASES = {
    "cubic_spline + evaluate": (
        "from splinetraj import cubic_spline as f",
        "f(t, q).evaluate(ts, derivative=1)",
    ),
    "trig_spline + evaluate": (
        "from splinetraj import trig_spline as f",
        "f(t, q, order=4).evaluate(ts, derivative=1)",
    ),
    "replace_via_point": (
        "from splinetraj import cubic_spline, replace_via_point as f",
        "f(cubic_spline(t, q), 2, q[2] + 0.3, now=1.0, order=4, equalize=True)",
    ),
}

TEMPLATE = """
import json, time
t0 = time.perf_counter()
import numpy as np
{imp}
t = np.array([0.0, 2.0, 3.0, 5.0, 8.0])
q = np.deg2rad([[120, 0], [60, 30], [80, 45], [120, 10], [0, 0]])
ts = np.linspace(0.0, 8.0, 801)
t1 = time.perf_counter()
{call}
t2 = time.perf_counter()
{call}
t3 = time.perf_counter()
print(json.dumps([t1 - t0, t2 - t1, t3 - t2]))
"""


def run(imp: str, call: str, jit: bool) -> list[float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="first-calls-"),
               SPLINETRAJ_JIT="1" if jit else "0", SPLINETRAJ_CHECK_KERNELS="0")
    code = TEMPLATE.format(imp=imp, call=call)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True, timeout=1800)
    return json.loads(out.stdout.splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jit", action="store_true", help="also time numba's JIT fallback")
    args = ap.parse_args()
    from splinetraj import _compiled

    modes = ["extension" if _compiled.aot_module() is not None else "jit (no extension)"]
    if args.jit and modes[0] == "extension":
        modes.append("jit")
    print("| case | mode | import [s] | first call [s] | second call |")
    print("|---|---|---:|---:|---:|")
    for name, (imp, call) in CASES.items():
        for mode in modes:
            imp_t, first, second = run(imp, call, jit=mode != "extension")
            print(f"| {name} | {mode} | {imp_t:.2f} | {first:.2f} | {second * 1e3:.2f} ms |")


if __name__ == "__main__":
    main()
