"""``spice``'s numeric options as a user types them: out of their range, exit 2 naming the
option and the range (before: --tolerance 1e300 passed any deck, --v-eps 1e300 smoothed the
friction away, and both were written with exit 0)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BASE = ["spice", str(ROOT / "netlists" / "kelvin.net"), "--analogy", "force-voltage",
        "--t-end", "1", "--dt", "0.1"]
ENV = {**os.environ, "MPLBACKEND": "Agg"}
ENV.pop("VE_CIRCUITS_DEBUG", None)


@pytest.mark.parametrize("option, value, said", [
    ("--tolerance", "1e300", "expected 1e-09 to 0.5"),
    ("--tolerance", "1e-300", "expected 1e-09 to 0.5"),
    ("--tolerance", "nan", "expected 1e-09 to 0.5"),
    ("--v-eps", "1e300", "expected 1e-09 to 1 m/s"),
    ("--v-eps", "0", "expected 1e-09 to 1 m/s"),
    ("--dp-eps", "1e300", "expected 1e-12 to 100000 Pa"),
    ("--dp-eps", "-1", "expected 1e-12 to 100000 Pa"),
])
def test_an_option_out_of_its_range_exits_2_naming_it(option, value, said):
    r = subprocess.run([sys.executable, "-m", "ve_circuits", *BASE, f"{option}={value}"],
                       capture_output=True, text=True, env=ENV, timeout=120, cwd=ROOT)
    assert r.returncode == 2 and f"argument {option}: {said}" in r.stderr
    assert r.stdout == "" and "Traceback" not in r.stderr


def test_the_range_ends_and_the_defaults_are_accepted():
    from ve_circuits.analog.bsource import DP_EPS, DP_EPS_RANGE, V_EPS, V_EPS_RANGE
    from ve_circuits.analog.spice import DEFAULT_TOLERANCE, TOLERANCE_RANGE
    from ve_circuits.cli.common import bounded_number

    for default, (low, high) in ((V_EPS, V_EPS_RANGE), (DP_EPS, DP_EPS_RANGE),
                                 (DEFAULT_TOLERANCE, TOLERANCE_RANGE)):
        check = bounded_number(low, high)
        assert low < default < high
        assert check(repr(low)) == low and check(repr(high)) == high
