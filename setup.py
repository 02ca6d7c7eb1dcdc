"""The build step: the compiled kernels, ahead of time (src/splinetraj/_compiled.py says how).

``pip install .`` / ``pip install -e .`` run it: numba's ahead-of-time compiler turns every
kernel into machine code in the extension ``splinetraj._aot`` (a minute or two on two
cores), so that no kernel compiles at run time. Without numba.pycc the package still
installs and numba compiles the kernels on first use (the same results, slower first calls).
"""

from __future__ import annotations

import os
import sys

from setuptools import setup


def _extensions() -> list:
    os.environ["SPLINETRAJ_AOT_BUILD"] = "1"
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "src"))
    try:
        from splinetraj._compiled import build_extension

        return [build_extension()]
    except ImportError as exc:  # a numba without its ahead-of-time compiler
        print(f"splinetraj: no ahead-of-time kernels ({exc}); numba compiles them on first use")
        return []
    finally:
        sys.path.pop(0)
        del os.environ["SPLINETRAJ_AOT_BUILD"]


setup(ext_modules=_extensions())
