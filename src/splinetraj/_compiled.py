"""How the compiled kernels are provided: ahead of time by the build, or by numba on first use.

The kernels are written once, in numba's subset of Python, in the modules of
`KERNEL_MODULES`, and marked with one of three decorators:

* ``@kernel("signature")``: a kernel called from Python. The package's build step
  (``setup.py``, run by ``pip install``) compiles every kernel with its signature into
  the extension module ``splinetraj._aot`` (numba's ahead-of-time compiler,
  ``numba.pycc``), so that at run time nothing compiles and numba is not even imported:
  a fresh environment's first call is as fast as any later one.
* ``@helper``: compiled code called only by kernels (built into them).
* ``@inline``: a helper that numba inlines into its callers (``inline="always"``).

Without the extension (a source tree on ``sys.path`` that was never built, a build
without a C compiler) or when it was built from other kernel sources than the ones
on disk (its :func:`source_hash` differs: a kernel was edited), or with
``SPLINETRAJ_JIT=1`` in the environment, every kernel is ``numba.njit(cache=True)``
and compiles on first use, cached on disk in a folder named by :func:`source_hash`
(:func:`jit_cache_dir`), so that kernels may inline kernels of other files without
a stale cache after an edit. Both give the same bits:
the same numba front end and LLVM optimisations, no fast-math, so no contraction or
reassociation.

The extension's functions convert their arguments without checking them (an array
of another dtype, dimension or memory layout than the signature's is read as if it
were right). Callers pass exactly the signature's types: C-contiguous float64 and
intp arrays. ``SPLINETRAJ_CHECK_KERNELS=1`` (set by the test suite) wraps every
extension function in a check of its arguments against the signature, so that the
tests catch a call site that does not.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import os
import shutil
import sys
import warnings
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any, Literal, TypeVar, cast

__all__ = [
    "KERNEL_MODULES",
    "kernel",
    "helper",
    "inline",
    "aot_module",
    "source_hash",
    "jit_cache_dir",
    "watch_compilation",
    "build_extension",
]

F = TypeVar("F", bound=Callable[..., Any])

#: Modules (relative to the package) that define kernels, in build order.
KERNEL_MODULES = (
    "_kernels", "_banded", "_root_kernels", "trig._kernels", "trig._gram_kernels",
    "trig._eval_kernels", "trig._knot_kernels", "trig._window_kernels", "trig._search_kernels",
    "trig._extreme_kernels", "online._stretch_kernels",
)

#: Name of the extension module built by ``setup.py``.
EXTENSION = "_aot"

_PACKAGE = Path(__file__).resolve().parent

#: Exports collected while building: (symbol, signature, python function).
_EXPORTS: list[tuple[str, str, Callable[..., Any]]] = []


def _flag(name: str) -> bool:
    return os.environ.get(name, "") not in ("", "0")


def _building() -> bool:
    return _flag("SPLINETRAJ_AOT_BUILD")


def source_hash() -> int:
    """A 60-bit hash of the kernel modules' source files (what the extension was built
    from; compared at run time, so that an edited kernel is never run stale)."""
    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        path = _PACKAGE.joinpath(*name.split("."))
        path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return int(h.hexdigest()[:15], 16)


@cache
def aot_module() -> Any:
    """The built extension ``splinetraj._aot``, or None (then kernels are JIT-compiled)."""
    if _building() or _flag("SPLINETRAJ_JIT"):
        return None
    try:
        ext = importlib.import_module(f"{__package__}.{EXTENSION}")
    except ImportError:
        return None
    if ext.source_hash() != source_hash():
        from .exceptions import CompiledKernelsWarning

        warnings.warn(
            f"{ext.__file__} was built from other kernel sources than the ones in "
            f"{_PACKAGE}; its kernels are not used, numba compiles them on first use instead "
            "(rebuild with `pip install -e .` or `python setup.py build_ext --inplace --force`)",
            CompiledKernelsWarning,
            stacklevel=2,
        )
        return None
    return ext


def _symbol(fn: Callable[..., Any]) -> str:
    module = fn.__module__.removeprefix(f"{__package__}.").replace(".", "_")
    return f"{module}__{fn.__name__}"


def kernel(signature: str) -> Callable[[F], F]:
    """Mark a kernel called from Python, with its numba signature (e.g.
    ``"i8(f8[::1], f8[:, ::1])"``): the extension's function when it is built, else
    ``numba.njit(cache=True, nogil=True)``."""

    def decorate(fn: F) -> F:
        if _building():
            _EXPORTS.append((_symbol(fn), signature, fn))
        ext = aot_module()
        if ext is not None:
            compiled = getattr(ext, _symbol(fn))
            if _flag("SPLINETRAJ_CHECK_KERNELS"):
                compiled = _checked(compiled, signature)
            return cast(F, compiled)
        return _jit(fn, "never")

    return decorate


def helper(fn: F) -> F:
    """Mark compiled code called only by kernels (with the extension: the plain function,
    which Python code must not call)."""
    return fn if aot_module() is not None else _jit(fn, "never")


def inline(fn: F) -> F:
    """Mark a helper that numba inlines into every kernel calling it."""
    return fn if aot_module() is not None else _jit(fn, "always")


def _jit(fn: F, inlining: Literal["never", "always"]) -> F:
    from numba import njit
    from numba.core import config as _config

    config = cast(Any, _config)  # its settings are module attributes set at import
    # numba keys its disk cache by the kernel's own file: a kernel that calls a kernel
    # of another file would keep its compiled copy of the callee when only the callee's
    # file changes. Caching in a folder named by the hash of all kernel sources (as the
    # extension is checked) makes every edit of any kernel file start a fresh cache.
    user_dir = config.CACHE_DIR
    config.CACHE_DIR = str(jit_cache_dir(user_dir))  # read when the dispatcher is made
    try:
        return cast(F, njit(cache=True, nogil=True, inline=inlining)(fn))
    finally:
        config.CACHE_DIR = user_dir


@cache
def jit_cache_dir(user_dir: str = "") -> Path:
    """Where numba caches the JIT-compiled kernels: ``kernels-<source_hash>`` in the
    package's ``__pycache__`` (or in ``$NUMBA_CACHE_DIR/splinetraj``, `user_dir`).

    Editing any kernel file changes :func:`source_hash`, so no compiled kernel can be
    stale against another file's kernel it inlines. Making a new in-tree folder removes
    the package's folders of other hashes.
    """
    root = Path(user_dir) / "splinetraj" if user_dir else _PACKAGE / "__pycache__"
    path = root / f"kernels-{source_hash():015x}"
    if not user_dir and not path.exists():
        for old in root.glob("kernels-*"):
            shutil.rmtree(old, ignore_errors=True)
    return path


# ------------------------------------------------------------------ checks
def _checked(fn: Callable[..., Any], signature: str) -> Callable[..., Any]:
    """`fn` with every argument checked against `signature` (test suite)."""
    import numpy as np
    from numba.core import sigutils, types

    args, _ = sigutils.normalize_signature(signature)

    def check(value: Any, ty: Any, where: str) -> None:
        if isinstance(ty, types.Array):
            ok = (isinstance(value, np.ndarray) and value.dtype == np.dtype(str(ty.dtype))
                  and value.ndim == ty.ndim and (ty.layout != "C" or value.flags.c_contiguous))
            if not ok:
                got = (f"{value.dtype}, {value.ndim}-D, C-contiguous {value.flags.c_contiguous}"
                       if isinstance(value, np.ndarray) else type(value).__name__)
                raise TypeError(f"{where}: expected {ty}; got {got}")
        elif isinstance(ty, types.Boolean):
            if not isinstance(value, (bool, np.bool_)):
                raise TypeError(f"{where}: expected a bool; got {type(value).__name__}")
        elif isinstance(ty, types.Integer):
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{where}: expected an integer; got {type(value).__name__}")
        elif isinstance(ty, types.Float) and not isinstance(value, (int, float, np.floating)):
            raise TypeError(f"{where}: expected a float; got {type(value).__name__}")

    def wrapper(*values: Any) -> Any:
        if len(values) != len(args):
            raise TypeError(f"{fn.__name__}: {len(values)} arguments for {signature}")
        for k, (value, ty) in enumerate(zip(values, args, strict=True)):
            check(value, ty, f"{fn.__name__} argument {k}")
        return fn(*values)

    wrapper.__name__ = fn.__name__
    return wrapper


# ------------------------------------------------------------------- build
def build_extension() -> Any:
    """The ``setuptools`` Extension of ``splinetraj._aot`` (for ``setup.py``).

    Imports every kernel module in build mode (``SPLINETRAJ_AOT_BUILD=1`` must be set
    before the package is imported), hands each kernel with its signature to
    ``numba.pycc.CC`` with the build machine's CPU as target (as numba's JIT does;
    ``SPLINETRAJ_AOT_CPU`` overrides it), and adds :func:`source_hash`. The machine
    code is generated when ``build_ext`` runs.
    """
    if not _building():
        raise RuntimeError("set SPLINETRAJ_AOT_BUILD=1 before importing splinetraj")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc announces its deprecation
        from numba.pycc import CC
    for name in KERNEL_MODULES:
        importlib.import_module(f"{__package__}.{name}")
    cc = CC(EXTENSION, source_module=__name__)
    cc.target_cpu = os.environ.get("SPLINETRAJ_AOT_CPU", "host")
    for symbol, signature, fn in _EXPORTS:
        cc.export(symbol, signature)(fn)
    namespace: dict[str, Any] = {}
    exec(f"def source_hash():\n    return {source_hash()}\n", namespace)
    cc.export("source_hash", "i8()")(namespace["source_hash"])
    return cc.distutils_extension()


# ------------------------------------------------------------- compilation
@contextlib.contextmanager
def watch_compilation(
    on_start: Callable[[str], None], on_end: Callable[[], None]
) -> Iterator[None]:
    """Within the block, call ``on_start(kernel_name)`` when numba starts compiling a
    kernel and ``on_end()`` when that compilation (with the ones it triggers) ends.

    Nothing is called when no kernel compiles (the extension is in use, or every
    kernel is already compiled or cached).
    """
    numba = sys.modules.get("numba")
    if numba is None:  # only kernels that compile on first use load numba
        yield
        return
    from numba.core import event

    class _Listener(event.Listener):  # type: ignore[misc]
        depth = 0

        def on_start(self, ev: event.Event) -> None:
            self.depth += 1
            if self.depth == 1:  # the kernel asked for, not numba's own overloads inside
                on_start(getattr(ev.data["dispatcher"], "__name__", "kernel"))

        def on_end(self, ev: event.Event) -> None:
            self.depth -= 1
            if self.depth == 0:
                on_end()

    with event.install_listener("numba:compile", _Listener()):
        yield
