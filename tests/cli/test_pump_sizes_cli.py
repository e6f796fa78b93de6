"""``predict`` and ``design`` as a user runs them, with a plunger or a stroke in the wrong
unit: exit 2 naming the value and the range, never an internal error (before: an
OverflowError for a 1e300 in plunger, scipy's "f(a) and f(b) must have different signs" for
a 1e-300 in stroke, "no periodic steady state" after 200 strokes for a 30 in plunger)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
UNIT_WELL = ROOT / "netlists" / "data" / "wells" / "example_unit.toml"
ENV = {**os.environ, "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1"}
ENV.pop("VE_CIRCUITS_DEBUG", None)
PREDICT = ["predict", "--segments", "4", "--steps", "200"]
DESIGN = ["design", str(UNIT_WELL), "--spm", "6", "--segments", "2", "--steps", "100"]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, env=ENV, timeout=180, cwd=ROOT)


@pytest.mark.parametrize("args, said", [
    ([*PREDICT, "--plunger", "1e300in"], "plunger diameter 1e+300 in"),
    ([*PREDICT, "--plunger", "1e-300in"], "plunger diameter 1e-300 in"),
    ([*PREDICT, "--plunger", "30in"], "plunger diameter 30 in (762 mm) is not a pump's"),
    ([*PREDICT, "--stroke", "1e300in"], "stroke 1e+300 in"),
    ([*PREDICT, "--stroke", "1e-300in"], "stroke 1e-300 in"),
    ([*PREDICT, "--unit", str(UNIT_WELL), "--plunger", "1e300in"], "plunger diameter 1e+300"),
    ([*PREDICT, "--unit", str(UNIT_WELL), "--stroke", "1e300in"], "--stroke: stroke 1e+300"),
    ([*DESIGN, "--stroke", "64", "--plunger", "1e300"], "plunger diameter 1e+300 in"),
    ([*DESIGN, "--stroke", "1e-300", "--plunger", "1.5"], "stroke 1e-300 in"),
    ([*DESIGN, "--stroke", "64", "--plunger", "30"], "plunger diameter 30 in"),
    ([*DESIGN, "--stroke", "64", "--plunger", "1.5", "--time-budget", "nan"],
     "--time-budget: expected a positive number, got 'nan'"),
    ([*DESIGN, "--stroke", "64", "--plunger", "1.5", "--max-settings", "-1"],
     "--max-settings: expected at least 1"),
], ids=["plunger-huge", "plunger-tiny", "plunger-30in", "stroke-huge", "stroke-tiny",
        "unit-plunger", "unit-stroke", "design-plunger-huge", "design-stroke-tiny",
        "design-plunger-30", "design-budget-nan", "design-settings-negative"])
def test_a_pump_size_in_the_wrong_unit_exits_2_saying_so(args, said):
    r = _run(*args)
    assert r.returncode == 2, r.stderr
    assert said in r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr


def test_a_stroke_below_the_units_shortest_is_a_refused_setting_not_a_crash():
    r = _run(*DESIGN, "--stroke", "5,64", "--plunger", "1.5")
    assert r.returncode == 0, r.stderr
    row = re.search(r"no: stroke below the unit's shortest \((\d+) in at 0\.2 x its crank "
                    r"radius\)", r.stdout)
    assert row, r.stdout
    # by hand: the polished-rod stroke is nearly proportional to the crank radius (2 R A/C
    # for R small beside the linkage): 0.2 x the unit's 86 in stroke
    assert abs(int(row.group(1)) - 0.2 * 86) <= 0.05 * 0.2 * 86
    assert re.search(r"^\s+6\s+64\s+1\.5\s+\d+", r.stdout, re.M)  # the other one ran


@pytest.mark.parametrize("option, said", [
    ("--segments=0", "argument --segments: expected at least 1"),
    ("--rod=1e300in", "argument --rod: diameter 1e+300 in is not a sucker rod's: expected "
                      "0.25 to 3 in"),
    ("--rod=0in", "argument --rod: diameter 0 in is not a sucker rod's"),
])
def test_rod_options_out_of_range_are_refused_naming_the_option(option, said):
    # before: --segments 0 and --rod 0in fell back to the example's 20 segments and 7/8 in
    # without a word (a falsy value read as "not given")
    r = _run(*PREDICT, option)
    assert r.returncode == 2 and said in r.stderr and r.stdout == ""


def test_an_intake_of_1e300_psi_is_refused_in_readable_numbers():
    r = _run(*PREDICT, "--intake=1e300psi")
    assert r.returncode == 2
    assert "the intake pressure 1e+300 psi is not below the discharge pressure" in r.stderr
    assert not re.search(r"\d{12}", r.stderr)  # no 300-digit number
