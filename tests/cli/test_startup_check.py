"""`ve-circuits check FILE` in a fresh process: which heavy modules it loads.

It needs neither scipy nor matplotlib (checked).  It still imports sympy: the
parsed netlist's records hold sympy expressions (``Element.value``, the
``.param`` defaults as ``sp.Rational``), so a sympy-free ``check`` needs a
second value representation in the parser; the strict xfail below records that
gap and fails (XPASS) the day it is closed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

KELVIN = Path(__file__).resolve().parents[2] / "netlists" / "kelvin.net"
PROBE = """
import sys
from ve_circuits.cli.app import main
status = main(["check", sys.argv[1]])
print(status, sorted(m for m in ("sympy", "scipy", "matplotlib") if m in sys.modules))
"""


def _loaded() -> str:
    done = subprocess.run([sys.executable, "-c", PROBE, str(KELVIN)], capture_output=True,
                          text=True, timeout=120, check=True)
    assert "3 states (v(top), f(K1), f(K0))" in done.stdout
    return done.stdout.strip().splitlines()[-1]


def test_check_imports_neither_scipy_nor_matplotlib() -> None:
    line = _loaded()
    assert line.startswith("0 ")
    assert "scipy" not in line and "matplotlib" not in line


@pytest.mark.xfail(strict=True, reason="the parser's records are sympy expressions")
def test_check_does_not_import_sympy() -> None:
    assert "sympy" not in _loaded()
