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
    # downhole: numpy and the card and rods readers only (scipy for --production's brentq);
    # not numpy.ma (np.median's first call), the process pool's futures, tempfile (a
    # report to stdout writes no file) or json (a .csv card): ~50 ms of a 0.3 s budget
    (["downhole", str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
      str(DATA / "rods" / "rodstring_20seg.toml"), "--damping", "viscous:c=0.4"],
     (*HEAVY, "scipy", "numpy.ma", "concurrent.futures", "tempfile", "json",
      "ve_circuits.numerics.kernels")),
    (["analyze", "--help"], (*HEAVY, "scipy")),
    # simulate of a netlist of plain numbers: parse_plain (no sympy), the topology by
    # union-find (no networkx), a 3-state run on numpy alone (no scipy at all), and only
    # its own command module
    (["simulate", str(DATA.parent / "kelvin.net"), "--t-end", "1"],
     (*HEAVY, "scipy", "ve_circuits.cli.analogy", "ve_circuits.cli.wells",
      "ve_circuits.cli.symbolic", "ve_circuits.netlist.expr")),
    # with --param the full parser (sympy) runs, still without scipy or networkx
    (["simulate", str(DATA.parent / "kelvin.net"), "--t-end", "1", "--param", "k=5"],
     ("networkx", "scipy", "matplotlib", "ve_circuits.cli.analogy")),
    # a damping fit: scipy.optimize's least squares, not scipy.stats (the t quantile is
    # scipy.special's), nor the symbolic side
    (["fit-rods", str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
      str(DATA / "rods" / "rodstring_20seg.toml"), "--model", "viscous"],
     ("sympy", "networkx", "matplotlib", "scipy.signal", "scipy.stats",
      "concurrent.futures.process")),
], ids=["downhole", "analyze-help", "simulate", "simulate-param", "fit-rods"])
def test_a_command_imports_only_what_it_uses(command, forbidden) -> None:
    done = subprocess.run([sys.executable, "-c", BUDGET_PROBE, ",".join(forbidden), *command],
                          capture_output=True, text=True, timeout=120, check=False)
    code, _, loaded = done.stdout.strip().splitlines()[-1].partition(" ")
    assert code in ("0", "None"), done.stderr
    assert loaded == "[]", f"{command[0]} imported {loaded}"


def test_every_command_is_in_the_routing_table():
    # a command missing from cli/app.py's COMMANDS still runs (every module is imported
    # then), but pays for all of them: the table names each module's commands
    import argparse
    import importlib

    from ve_circuits.cli.app import COMMANDS

    for module, names in COMMANDS.items():
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(f"ve_circuits.cli.{module}").register(sub)
        assert tuple(sub.choices) == names, module
    listed = {p.stem for p in (Path(__file__).resolve().parents[2] / "ve_circuits" / "cli")
              .glob("*.py") if "def register(" in p.read_text(encoding="utf-8")}
    assert listed == set(COMMANDS)


def test_a_ladder_of_2000_states_runs_without_sympy_or_networkx(tmp_path):
    # the banded engine needs scipy (eigh_tridiagonal, sparse), not the symbolic side
    n = 1000
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, n)] + [f"K{n} n{n} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, n + 1)]
    net = tmp_path / "ladder.net"
    net.write_text("\n".join(lines), encoding="utf-8")
    done = subprocess.run([sys.executable, "-c", BUDGET_PROBE, "sympy,networkx,matplotlib",
                           "simulate", str(net), "--t-end", "1", "--dt", "0.01", "--to",
                           f"x(n{n})"], capture_output=True, text=True, timeout=120, check=False)
    assert done.stdout.strip().splitlines()[-1] == "0 []", done.stderr


REFUSED = """
import contextlib, io, sys
from ve_circuits.cli.app import main
folder, net, root = sys.argv[1:4]
commands = [
    ["analog", net, "--analogy", "force-voltage", "-o", folder],
    ["spice", net, "--analogy", "force-voltage", "--t-end", "1", "--dt", "0.1", "-o", folder],
    ["draw", net, "-o", folder + ".png"],
    ["material", net, "--port", "a,0", "-o", folder],
    ["material", net, "--port", "a,0", "--plot", folder + ".png"],
    ["fit-material", root + "/netlists/materials/dma_sls.csv", "--model", "zener", "-o", folder],
    ["master-curve", root + "/tests/data/pyvisco/time_raw.csv", "--tref", "2.5", "--out", folder],
    ["bode", net, "--from", "F1", "--to", "x(a)", "--csv", folder],
    ["pzmap", net, "--from", "F1", "--to", "x(a)", "--plot", folder + ".png"],
    ["loop", net, "--to", "x(a)", "--input-csv",
     "F1=" + root + "/netlists/data/polished_rod_load.csv",
     "--csv", folder],
    ["phase", net, "--node", "a", "--t-end", "1", "--csv", folder],
]
for argv in commands:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(argv)
    heavy = sorted(m for m in ("sympy", "scipy", "matplotlib") if m in sys.modules)
    print(argv[0], code, heavy, "cannot write" in err.getvalue() and "folder" in err.getvalue())
"""


def test_an_output_refused_waits_on_no_heavy_import(tmp_path) -> None:
    # the output is checked before the netlist or data is read with sympy or fitted with
    # scipy: a refusal answers in a tenth of a second (it took 1-1.4 s, the whole curve
    # computed first for bode and pzmap)
    (tmp_path / "out").mkdir()
    (tmp_path / "out.png").mkdir()
    net = tmp_path / "rc.net"
    net.write_text("K1 a 0 1\nD1 a 0 1\nF1 a 0 1\n")
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", REFUSED, str(tmp_path / "out"), str(net),
                           str(root)], capture_output=True, text=True, timeout=60, check=True)
    rows = done.stdout.splitlines()
    assert len(rows) == 11, done.stderr
    assert all(row.endswith(" 2 [] True") for row in rows), rows
