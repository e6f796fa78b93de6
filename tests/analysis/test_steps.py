"""The step-by-step derivation: substituted back, against the assembly and by hand."""

from __future__ import annotations

import contextlib
import io
import textwrap
from pathlib import Path

import pytest
import sympy as sp

from ve_circuits.analysis.statespace import state_space
from ve_circuits.analysis.steps import derive, io_equation
from ve_circuits.cli import main
from ve_circuits.netlist.parser import parse_netlist, read_netlist

NETS = Path(__file__).resolve().parents[2] / "netlists"
m, k, c0, k0 = sp.symbols("m k c0 k0")


@pytest.mark.parametrize(("name", "out"), [("kelvin", "x(mid)"), ("maxwell", "x(top)"),
                                           ("generalized", "x(top)")])
def test_solution_satisfies_every_equation_and_gives_the_assembly(name, out):
    net = read_netlist(NETS / f"{name}.net")
    d = derive(net, outputs=[out])
    assert d.independent
    for eq in (*d.laws, *d.kcl, *d.kvl):
        residual = (eq.lhs - eq.rhs).subs(d.solution)
        assert sp.cancel(residual) == 0, eq
    ss = state_space(net, outputs=[out])
    assert sp.simplify(d.A - sp.Matrix(ss.A)) == sp.zeros(*d.A.shape)
    assert sp.simplify(d.B - sp.Matrix(ss.B)) == sp.zeros(*d.B.shape)


EDGE = {
    "no states": "D1 a 0 1\nF1 a 0 1",
    "velocity source": "V1 a 0 1\nK1 a b 2\nD1 b 0 3",
    "two masses": "M1 a 1\nM2 b 2\nK1 a 0 1\nK2 a b 1\nD1 b 0 1\nF1 b 0 1",
    "electrical": ".domain electrical\nR1 a b 1\nC1 b 0 1\nL1 b 0 1\nV1 a 0 1",
    "output is a state": "M1 a 1\nK1 a 0 1\nF1 a 0 1",
}


@pytest.mark.parametrize("text", EDGE.values(), ids=EDGE.keys())
def test_other_networks_substitute_back_and_match(text):
    net = parse_netlist(text)
    d = derive(net, outputs=["v(a)"])
    assert d.independent
    for eq in (*d.laws, *d.kcl, *d.kvl):
        assert sp.cancel((eq.lhs - eq.rhs).subs(d.solution)) == 0, eq
    ss = state_space(net, outputs=["v(a)"])
    assert d.A.shape == ss.A.shape and d.B.shape == ss.B.shape
    assert sp.simplify(d.A - sp.Matrix(ss.A)) == sp.zeros(*ss.A.shape)
    assert sp.simplify(d.B - sp.Matrix(ss.B)) == sp.zeros(*ss.B.shape)
    assert d.text() and d.latex()  # both renderings work, edge cases included


def test_kelvin_by_hand():
    d = derive(read_netlist(NETS / "kelvin.net"), outputs=["x(mid)"])
    # node balances written out by hand: top: f_M1 + f_K1 + f_F1 = 0; mid: f_K0 + f_D0 = f_K1
    f = {n: sp.Symbol(f"f_{n}") for n in ("M1", "K1", "K0", "D0", "F1")}
    assert {sp.expand(e.lhs - e.rhs) for e in d.kcl} == {
        f["M1"] + f["K1"] + f["F1"], f["K0"] + f["D0"] - f["K1"]}
    # the paper's corrected third-order form: (m c0/k) u2''' + (m/k)(k+k0) u2'' + c0 u2' + k0 u2 = F
    eq = d.io[0]
    assert [sp.simplify(a - b) for a, b in zip(eq.a, (k0, c0, m * (k + k0) / k, m * c0 / k),
                                                 strict=True)] == [0, 0, 0, 0]
    assert eq.b == (1,)


def test_maxwell_form_and_the_papers_state_variables():
    net = read_netlist(NETS / "maxwell.net")
    d = derive(net, outputs=["x(top)"], scale={"x(top)": c0})
    eq = d.io[0]  # (m/k0) u''' + (m/c0) u'' + ((k+k0)/k0) u' + (k/c0) u = F'/k0 + F/c0
    want_a = (k / c0, (k + k0) / k0, m / c0, m / k0)
    assert all(sp.simplify(a - b) == 0 for a, b in zip(eq.a, want_a, strict=True))
    assert all(sp.simplify(a - b) == 0 for a, b in zip(eq.b, (1 / c0, 1 / k0), strict=True))
    # (u, u', u'') = T x + G F: simulate nothing, check T against the model's own algebra
    text = d.text()
    assert "G = [[0, 0, 0], [0, 0, 0], [1/m, 0, 0]]" in text  # u'' jumps with F (u'' = ... + F/m)


def test_io_equation_of_a_mass_spring_dashpot():
    net = parse_netlist(".param m=1 c=2 k=4\nM1 a m\nD1 a 0 c\nK1 a 0 k\nF1 a 0 1")
    eq = io_equation(net, "F1", "x(a)")
    c = sp.Symbol("c")
    assert eq.a == (k, c, m) and eq.b == (1,)
    assert eq.text() == "m*x(a)'' + c*x(a)' + k*x(a) = F1"


def test_dependent_stores_are_said_and_the_assembly_shown():
    net = parse_netlist("M1 a 1\nM2 a 2\nK1 a 0 4\nF1 a 0 1")
    d = derive(net, outputs=["x(a)"])
    assert not d.independent and d.A is None
    assert "DEPENDENT" in d.text() and "shifted states" in d.text()


def _run(*args):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(list(args))
    return code, out.getvalue()


def test_cli_steps_end_in_the_matrices_ss_prints():
    code, plain = _run("ss", str(NETS / "kelvin.net"), "--to", "x(mid)")
    assert code == 0
    code, steps = _run("ss", str(NETS / "kelvin.net"), "--to", "x(mid)", "--steps")
    assert code == 0
    tail = "\n".join(steps.rstrip().splitlines()[-len(plain.rstrip().splitlines()):])
    assert textwrap.dedent(tail) == plain.rstrip()
    assert "KCL" in steps and "KVL" in steps and "STATE" in steps
    code, tex = _run("ss", str(NETS / "kelvin.net"), "--to", "x(mid)", "--steps", "--latex")
    assert code == 0 and r"\begin{align*}" in tex and "\\dot{v}_{" in tex
    assert _run("ss", str(NETS / "kelvin.net"), "--steps", "--json")[0] == 2


BRIDGE = "M1 a 1\nK1 a b 1\nK2 a c 2\nK3 b 0 3\nK4 c 0 4\nK5 b c 5\nF1 a 0 1"


@pytest.mark.parametrize("text", [BRIDGE, *EDGE.values(),
                                  *(p.read_text() for p in (NETS / "kelvin.net",
                                                            NETS / "maxwell.net"))])
def test_every_store_called_a_state_is_a_state_of_the_assembly(text):
    """The bridge's K5 closes a loop of tree springs (K1, K2): algebraic, not a state
    (the assembly keeps v(a) and f(K3)); the narration says so, and calls a STATE only
    what the state space has."""
    net = parse_netlist(text)
    d = derive(net, outputs=[f"v({net.nodes[1]})"])
    called = [line.split(" ", 1)[0] for line in d.steps[1].lines if line.endswith("a STATE")]
    states = d.state_space.states
    for name in called:
        assert any(s.endswith(f"({name})") or s == f"v({net.element(name).a})"
                   for s in states), (name, states)
    if text == BRIDGE:
        k5 = next(line for line in d.steps[1].lines if line.startswith("K5"))
        assert "ALGEBRAIC" in k5 and "(K1, K2)" in k5 and states == ("v(a)", "f(K3)")
