"""`ve-circuits --help` and `import ve_circuits` load neither sympy nor scipy (start-up time)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

PROBE = """
import sys
from ve_circuits.cli.app import main
try:
    main(["--help"])
except SystemExit:
    pass
print(sorted(m for m in ("sympy", "scipy", "matplotlib", "networkx") if m in sys.modules))
"""


def test_help_imports_no_heavy_module() -> None:
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert "usage: ve-circuits" in done.stdout


def test_import_package_is_lazy_but_complete() -> None:
    probe = ("import sys, ve_circuits as vc; heavy = 'sympy' in sys.modules; "
             "tf = vc.transfer_function(vc.parse_netlist('M1 a 1\\nK1 a 0 4\\nF1 a 0 1'), 'F1', "
             "'x(a)'); print(heavy, tf.expr)")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.split() == ["False", "1/(s**2", "+", "4)"]


def test_the_exact_stepper_imports_no_scipy_signal() -> None:
    # scipy.signal pulls in scipy.stats (about 1 s): only a uniform-grid run needs lfilter.
    probe = ("import sys, ve_circuits.timedomain.lti; "
             "print(sorted(m for m in ('scipy.signal', 'scipy.stats') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == "[]"


def test_small_and_large_uniform_runs_agree_with_the_closed_form(monkeypatch) -> None:
    # A small uniform run takes the bidiagonal solve (no scipy.signal import), a large one
    # lfilter: both are the same exact recurrence.  Closed form of x' = -a x + (b + k t)
    # from rest: x = (b - k/a)(1 - e^-at)/a + k t / a (a first-order lag of a ramp).
    import numpy as np

    from ve_circuits.timedomain import lti

    a, b, k = 3.0, 2.0, 0.5
    t = np.linspace(0.0, 4.0, 4001)
    u = b + k * t
    exact = (b - k / a) * (1 - np.exp(-a * t)) / a + k * t / a
    runs = []
    for limit in (10**12, 0):  # every run small, every run large
        monkeypatch.setattr(lti, "_LFILTER_MIN", limit)
        y = lti.simulate_lti([[-a]], [[1.0]], [[1.0]], [[0.0]], t, u, method="modal").y[:, 0]
        assert np.max(np.abs(y - exact)) < 1e-13 * np.max(exact)
        runs.append(y)
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-14 * np.max(exact)


BUDGET_PROBE = """
import sys
from ve_circuits.cli.app import main
forbidden, argv = sys.argv[1].split(","), sys.argv[2:]
try:
    code = main(argv)
except SystemExit as stop:
    code = stop.code
print(code, sorted(m for m in forbidden if m in sys.modules))
"""
DATA = Path(__file__).resolve().parents[2] / "netlists" / "data"
HEAVY = ("sympy", "matplotlib", "networkx", "scipy.signal", "scipy.stats",
         "concurrent.futures.process")


@pytest.mark.parametrize(("command", "forbidden"), [
    # downhole: numpy and the card and rods readers only (scipy for --production's brentq)
    (["downhole", str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
      str(DATA / "rods" / "rodstring_20seg.toml"), "--damping", "viscous:c=0.4"],
     (*HEAVY, "scipy")),
    (["analyze", "--help"], (*HEAVY, "scipy")),
    # simulate parses into sympy (and checks the topology with networkx): those are used;
    # a small uniform run needs no scipy.signal, and without --plot no matplotlib
    # (scipy.optimize still comes with the friction route's module, timedomain/friction.py)
    (["simulate", str(DATA.parent / "kelvin.net"), "--t-end", "1"],
     ("matplotlib", "scipy.signal", "scipy.stats", "concurrent.futures.process")),
    # a damping fit: scipy.optimize's least squares, not scipy.stats (the t quantile is
    # scipy.special's), nor the symbolic side
    (["fit-rods", str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
      str(DATA / "rods" / "rodstring_20seg.toml"), "--model", "viscous"],
     ("sympy", "networkx", "matplotlib", "scipy.signal", "scipy.stats",
      "concurrent.futures.process")),
], ids=["downhole", "analyze-help", "simulate", "fit-rods"])
def test_a_command_imports_only_what_it_uses(command, forbidden) -> None:
    done = subprocess.run([sys.executable, "-c", BUDGET_PROBE, ",".join(forbidden), *command],
                          capture_output=True, text=True, timeout=120, check=False)
    code, _, loaded = done.stdout.strip().splitlines()[-1].partition(" ")
    assert code in ("0", "None"), done.stderr
    assert loaded == "[]", f"{command[0]} imported {loaded}"
