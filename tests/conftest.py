"""Test configuration shared by every test module.

Hypothesis draws new examples on every run locally (that is how it finds bugs), but CI
(``CI=true``) runs a fixed, derandomised set so that a submission's result does not
depend on luck; a failure found locally is added as an explicit case.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if os.environ.get("CI", "").lower() == "true" else "dev")


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., tuple[int, str, str]]:
    """Run the CLI in-process: ``cli(*args) -> (exit code, stdout, stderr)``, asserting
    what every run must show (no traceback, no "internal error", exit 0/1/2, failures
    reported by one ``Error``/``Usage`` line)."""
    from splinetraj.cli import main

    def run(*args: object) -> tuple[int, str, str]:
        rc = main([str(a) for a in args])
        out, err = capsys.readouterr()
        assert "Traceback" not in out + err, err
        assert "internal error" not in err, err
        assert rc in (0, 1, 2)
        if rc:
            # `check` exits 1 when the limits are crossed: its report is the output
            found = args[0] == "check" and rc == 1 and "violation(s)" in out
            lines = [ln for ln in err.splitlines() if not ln.startswith("Warning: ")]
            assert found or (lines and lines[0].startswith(("Error", "Usage"))), err
        return rc, out, err

    return run


#: Every CLI command that reads a saved trajectory TRAJ, with valid options: ``{out}`` is
#: an output path stem, ``{limits}`` a limits file (tests parametrised over
#: ``saved_command``).
SAVED_COMMANDS = [
    ("info",), ("sample", "--rate", "20", "--out", "{out}.csv"),
    ("check", "--limits", "{limits}"), ("export-ros", "--rate", "50", "--out", "{out}.yaml"),
    ("replan", "--index", "2", "--position", "1,11", "--now", "0.5", "--out", "{out}.json"),
    ("plot", "--out", "{out}.png"), ("scale", "--limits", "{limits}", "--out", "{out}.json"),
]


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "saved_command" in metafunc.fixturenames:
        metafunc.parametrize("saved_command", SAVED_COMMANDS, ids=[c[0] for c in SAVED_COMMANDS])


def no_nonfinite_in(path: Path) -> None:
    """No NaN or infinity written (as Python, JSON or YAML spell them)."""
    bad = re.search(r"(?<![a-z])(nan|inf|infinity|\.nan|\.inf)(?![a-z])", path.read_text().lower())
    assert bad is None, f"{bad.group(0) if bad else ''} in {path.name}"


@pytest.fixture
def assert_finite_file() -> Callable[[Path], None]:
    """``assert_finite_file(path)``: no NaN or infinity written in the text file."""
    return no_nonfinite_in
