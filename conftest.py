"""Loaded before anything is imported from splinetraj (the doctests of src/ included).

With the ahead-of-time kernels built (`splinetraj._compiled`), every kernel call checks
its arguments against the kernel's signature during the tests: the extension's
functions do not check them at run time.
"""

import os

os.environ.setdefault("SPLINETRAJ_CHECK_KERNELS", "1")
