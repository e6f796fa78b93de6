"""`tf` prints the DC gain as a user reads it: a pole at s = 0 is named with its order.

A free mass under a force: x/F = 1/(m s^2) (a double pole at 0), v/F = 1/(m s).
A free chain of 40 masses (80 states: the factored numeric path) has the same
rigid-body double pole for a displacement.  Nothing prints sympy's ``zoo`` or a
float ``inf``; JSON stays valid JSON (no ``Infinity``).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from ve_circuits.analysis.dcgain import dc_gain_text, pole_order_at_origin
from ve_circuits.analysis.laplace import numeric_factors, transfer_function
from ve_circuits.cli.app import main
from ve_circuits.netlist.parser import parse_netlist

FREE_MASS = ".param m=2\nM1 a m\nF1 a 0 1\n"


def _chain(n: int) -> str:
    lines = ["F1 n1 0 1"] + [f"M{i} n{i} 1" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} 100\nD{i} n{i} n{i + 1} 0.1" for i in range(1, n)]
    return "\n".join(lines) + "\n"


@pytest.fixture
def free_mass(tmp_path):
    path = tmp_path / "free.net"
    path.write_text(FREE_MASS)
    return str(path)


def test_symbolic_and_exact_numeric_outputs_name_the_pole(free_mass, capsys):
    assert main(["tf", free_mass, "--from", "F1", "--to", "x(a)", "--to", "v(a)"]) == 0
    out = capsys.readouterr().out
    assert "DC gain: infinite (pole at s = 0, order 2)" in out
    assert "DC gain: infinite (pole at s = 0, order 1)" in out
    assert "zoo" not in out
    assert main(["tf", free_mass, "--from", "F1", "--to", "x(a)", "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "DC gain: infinite (pole at s = 0, order 2)" in out and "zoo" not in out
    assert main(["tf", free_mass, "--from", "F1", "--to", "x(a)", "--numeric", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["dc_gain"] == "infinite (pole at s = 0, order 2)"


def test_finite_gains_are_still_numbers(capsys):
    """Kelvin model: the springs carry the dead weight at rest, x(mid)/F1(0) = 1/k0."""
    assert main(["tf", "netlists/kelvin.net", "--from", "F1", "--to", "x(mid)"]) == 0
    assert "DC gain: 1/k0" in capsys.readouterr().out
    assert main(["tf", "netlists/kelvin.net", "--from", "F1", "--to", "x(mid)", "--numeric",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["dc_gain"] == "1/4"


@pytest.mark.slow
def test_factored_numeric_output_of_a_free_chain(tmp_path):
    """80 states (above the exact-coefficient limit): the factored form, as a user runs it.
    x of the free chain has the rigid body's double pole, v a single one."""
    path = tmp_path / "chain.net"
    path.write_text(_chain(40))
    cmd = [sys.executable, "-m", "ve_circuits", "tf", str(path), "--from", "F1", "--numeric"]
    done = subprocess.run([*cmd, "--to", "x(n40)"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "factored form" in done.stdout
    assert "DC gain: infinite (pole at s = 0, order 2)" in done.stdout
    assert "inf\n" not in done.stdout and "zoo" not in done.stdout
    done = subprocess.run([*cmd, "--to", "v(n40)", "--json"], capture_output=True, text=True,
                          timeout=60)
    obj = json.loads(done.stdout)  # strict JSON: a bare Infinity would not be a string
    assert obj["factored"] and obj["dc_gain"] == "infinite (pole at s = 0, order 1)"


def test_api_orders_from_both_forms():
    net = parse_netlist(FREE_MASS.replace("m=2", "m=3"))
    assert pole_order_at_origin(transfer_function(net, "F1", "x(a)")) == 2
    f = numeric_factors(net, "F1", "x(a)")
    assert pole_order_at_origin(f) == 2
    assert dc_gain_text(f) == "infinite (pole at s = 0, order 2)"
    stiff = parse_netlist("M1 a 1\nK1 a 0 4\nD1 a 0 2\nF1 a 0 1")
    assert dc_gain_text(numeric_factors(stiff, "F1", "x(a)")) == "0.25"  # 1/k
    assert dc_gain_text(numeric_factors(stiff, "F1", "v(a)")) == "0"  # s/(ms^2+cs+k) at 0
