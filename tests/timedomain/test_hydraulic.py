"""The hydraulic domain and the plunger, against closed forms derived by hand here.

Conventions (docs/netlist.md, "Hydraulic elements"): pressure is the across
variable and flow the through variable; ``Q1 a b q`` delivers q into node a;
the plunger ``HA1 MA MB HA HB A`` delivers the flow A*v(MA,MB) into node HA and
loads its mechanical pair with the force A*p(HA,HB).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.analog.spice import find_ngspice
from ve_circuits.analysis.laplace import transfer_function
from ve_circuits.analysis.statespace import numeric_state_space, state_space
from ve_circuits.cli.app import main
from ve_circuits.errors import AnalysisError, NetlistError, TopologyError
from ve_circuits.netlist.outputs import parse_output
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.energy import energy_balance
from ve_circuits.timedomain.timeresponse import simulate

s = sp.Symbol("s")
R, C, Ii, P0, q0 = sp.symbols("R C I P0 q0", positive=True)
m, A = sp.symbols("m A", positive=True)


def _plain(expr: sp.Expr) -> sp.Expr:
    """The expression with every symbol replaced by a plain one of the same name."""
    expr = sp.sympify(expr)
    return expr.subs({x: sp.Symbol(x.name) for x in expr.free_symbols}, simultaneous=True)


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.simplify(sp.together(_plain(a) - _plain(b))) == 0


def _both_routes(net, source: str, output: str) -> tuple[sp.Expr, sp.Expr]:
    """The transfer function by the state space and by the Laplace nodal solve."""
    ss = state_space(net, outputs=[output])
    return ss.transfer_function(source, output), transfer_function(net, source, output).expr


# -- the hydraulic domain on its own ----------------------------------------------------------

RC = ".domain hydraulic\n.param R=1 C=1 P0=1\nP1 in 0 P0\nR1 in out R\nC1 out C\n"
RLC = ".domain hydraulic\n.param R=1 C=1 I=1\nP1 in 0 1\nL1 in a I\nR1 a out R\nC1 out C\n"


def test_hydraulic_rc_transfer_functions() -> None:
    # p(out) = P / (1 + R C s): the flow R1 carries fills C1, q = C s p(out).
    net = parse_netlist(RC)
    for output, expected in (("p(out)", 1 / (R * C * s + 1)),
                             ("q(R1)", C * s / (R * C * s + 1)),
                             ("q(C1)", C * s / (R * C * s + 1)),
                             ("q(P1)", C * s / (R * C * s + 1))):  # the source delivers into in
        for route in _both_routes(net, "P1", output):
            assert _same(route, expected), (output, route)


def test_hydraulic_rlc_transfer_function() -> None:
    # Series inertance I, resistance R into compliance C: I q' + R q + p_C = P, q = C p_C'.
    net = parse_netlist(RLC)
    expected = 1 / (Ii * C * s**2 + R * C * s + 1)
    for route in _both_routes(net, "P1", "p(out)"):
        assert _same(route, expected)
    for route in _both_routes(net, "P1", "q(L1)"):
        assert _same(route, C * s * expected)
    ss = state_space(net)
    assert set(ss.states) == {"p(out)", "q(L1)"}


def test_flow_source_delivers_into_its_first_node() -> None:
    # Q1 out 0 q0 into C || R: p = q0 R / (R C s + 1); q(Q1) reports the flow delivered.
    net = parse_netlist(".domain hydraulic\n.param R=1 C=1\nQ1 out 0 1\nR1 out 0 R\nC1 out C\n")
    for route in _both_routes(net, "Q1", "p(out)"):
        assert _same(route, R / (R * C * s + 1))
    for route in _both_routes(net, "Q1", "q(Q1)"):
        assert _same(route, sp.Integer(1))


def test_hydraulic_rc_step_response_closed_form() -> None:
    # A pressure step P0 through R into C: p(t) = P0 (1 - exp(-t/RC)), q(t) = P0/R exp(-t/RC).
    r, c, p0 = 2.0e9, 5.0e-10, 3.0e5  # Pa*s/m^3, m^3/Pa, Pa: tau = 1 s
    net = parse_netlist(RC).with_values({"R": r, "C": c, "P0": p0})
    resp = simulate(net, outputs=["p(out)", "q(R1)"], t_end=5.0, dt=0.05)
    tau = r * c
    assert np.allclose(resp["p(out)"], p0 * (1 - np.exp(-resp.t / tau)), rtol=1e-10, atol=1e-6)
    assert np.allclose(resp["q(R1)"], p0 / r * np.exp(-resp.t / tau), rtol=1e-10, atol=1e-18)


def test_hydraulic_rlc_step_response_closed_form() -> None:
    # Underdamped: wn = 1/sqrt(I C), zeta = R/2 sqrt(C/I); unit pressure step.
    i_, r, c = 4.0e6, 1.0e6, 1.0e-7  # wn = 1/sqrt(0.4) rad/s, zeta = 0.5 * 1e6 * sqrt(2.5e-14)
    net = parse_netlist(RLC).with_values({"R": r, "C": c, "I": i_})
    resp = simulate(net, outputs=["p(out)"], t_end=10.0, dt=0.01)
    wn, zeta = 1 / np.sqrt(i_ * c), r / 2 * np.sqrt(c / i_)
    wd = wn * np.sqrt(1 - zeta**2)
    t = resp.t
    expected = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                             * np.sin(wd * t))
    assert 0 < zeta < 1
    assert np.allclose(resp["p(out)"], expected, rtol=1e-9, atol=1e-12)


def test_output_names_and_units() -> None:
    net = parse_netlist(RC)
    assert parse_output("p(out)", net).unit == "Pa"
    assert parse_output("q(R1)", net).unit == "m^3/s"
    assert parse_output("p(in,out)", net).name == "p(in,out)"
    with pytest.raises(AnalysisError, match="unknown output quantity 'v'"):
        parse_output("v(out)", net)
    ss = state_space(net)
    assert ss.states == ("p(out)",)
    assert "[Pa]" in ss.state_definitions[0]


# -- mixed netlists: the H prefix and one domain per node ------------------------------------

def test_prefixed_hydraulic_elements_in_a_mechanical_netlist() -> None:
    net = parse_netlist("M1 top 1\nK1 top 0 4\nF1 top 0 1\nHP1 in 0 1\nHR1 in out 1\nHC1 out 1\n")
    assert [e.kind.noun for e in net.elements[3:]] == ["pressure source", "hydraulic resistance",
                                                       "compliance"]
    for route in _both_routes(net, "HP1", "p(out)"):
        assert _same(route, 1 / (s + 1))
    assert parse_output("p(out)", net).unit == "Pa"
    assert parse_output("x(top)", net).unit == "m"
    with pytest.raises(AnalysisError, match="node 'out' is a hydraulic node"):
        parse_output("v(out)", net)
    with pytest.raises(AnalysisError, match="node 'top' is a mechanical node"):
        parse_output("p(top)", net)
    with pytest.raises(AnalysisError, match="K1 is a mechanical element"):
        parse_output("q(K1)", net)


def test_a_node_in_two_domains_is_refused_at_the_joining_element() -> None:
    text = "M1 top 1\nK1 top 0 4\nHR1 top 0 1e9\n"
    with pytest.raises(NetlistError) as err:
        parse_netlist(text, source="mix.net")
    message = str(err.value)
    assert message.startswith("mix.net:3: error: hydraulic resistance HR1 joins node 'top'")
    assert "mass M1 (mix.net:1)" in message


# -- the plunger ------------------------------------------------------------------------------

PLUNGER = (".param m=1 A=1 R=1 C=1\nM1 top m\nF1 top 0 1\nHA1 top 0 h 0 A\n"
           "HR1 h c R\nHC1 c C\n")


def _plunger_closed_forms() -> dict[str, sp.Expr]:
    """By hand: the plunger delivers Q = A v into h; Q flows through R into C, so
    p_c = Q/(C s) and p_h = Q (R + 1/(C s)); the mass feels F - A p_h:
    m s V = F - A^2 (R + 1/(C s)) V, i.e. V/F = C s / (m C s^2 + A^2 R C s + A^2):
    seen from the mass, R and C (in series, one flow) act as a dashpot A^2 R beside a
    spring A^2/C (one velocity)."""
    den = m * C * s**2 + A**2 * R * C * s + A**2
    v = C * s / den
    return {"v(top)": v, "q(HA1)": A * v, "q(HR1)": A * v, "p(h)": A * v * (R + 1 / (C * s)),
            "p(c)": A * v / (C * s), "f(HA1)": A**2 * v * (R + 1 / (C * s))}


@pytest.mark.parametrize("output", list(_plunger_closed_forms()))
def test_mass_on_a_plunger_closed_form(output: str) -> None:
    net = parse_netlist(PLUNGER)
    expected = _plunger_closed_forms()[output]
    for route in _both_routes(net, "F1", output):
        assert _same(route, expected), (output, route)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.1, 10), st.floats(1e-3, 1e-1), st.floats(1e6, 1e10), st.floats(1e-12, 1e-8),
       st.floats(-3, 3), st.floats(0.1, 30))
def test_plunger_routes_agree_at_random_s(mass: float, area: float, res: float, comp: float,
                                          sigma: float, omega: float) -> None:
    # A longer chain (compliance at the plunger, an inertance, a spring on the mass): the state
    # space and the Laplace nodal solve are independent routes; they agree at a random s.
    text = (f"M1 top {mass}\nK1 top 0 {mass * 4}\nF1 top 0 1\nHA1 top 0 h 0 {area}\n"
            f"HC1 h {comp}\nHL1 h c {res / 10}\nHR1 c 0 {res}\n")
    net = parse_netlist(text)
    point = complex(sigma, omega)
    for output in ("v(top)", "p(h)", "q(HL1)", "f(HA1)"):
        ss = numeric_state_space(net, outputs=[output])
        a, b, c_, d = ss.A, ss.B, ss.C, ss.D
        g_ss = (c_ @ np.linalg.solve(point * np.eye(a.shape[0]) - a, b) + d)[0, 0]
        tf = transfer_function(net, "F1", output)
        g_tf = complex(tf.expr.subs(s, point).evalf())
        assert abs(g_ss - g_tf) <= 1e-8 * max(abs(g_tf), 1e-30), (output, g_ss, g_tf)


def test_power_in_equals_power_out_across_the_plunger() -> None:
    # F v = m a v + f(HA1) v (mechanical side); f(HA1) v = q(HA1) p(h) (the plunger is
    # lossless); q(HA1) p(h) = R q(HR1)^2 + p(c) q(HR1) (hydraulic side: dissipated + stored).
    mass, area, res, comp, force = 2.0, 0.01, 1e9, 1e-10, 50.0
    net = parse_netlist(f"M1 top {mass}\nF1 top 0 {force}\nHA1 top 0 h 0 {area}\n"
                        f"HR1 h c {res}\nHC1 c {comp}\n")
    names = ["v(top)", "a(top)", "f(HA1)", "q(HA1)", "p(h)", "p(c)", "q(HR1)"]
    r = simulate(net, outputs=names, t_end=1.0, dt=1e-3)
    v, acc, f, q, ph, pc, qr = (r[n] for n in names)
    scale = np.max(np.abs(force * v))
    assert scale > 0
    assert np.allclose(force * v, mass * acc * v + f * v, atol=1e-9 * scale)
    assert np.allclose(f * v, q * ph, atol=1e-9 * scale)
    assert np.allclose(q * ph, res * qr**2 + pc * qr, atol=1e-9 * scale)
    assert np.max(np.abs(f * v)) > 1e-3 * scale  # the plunger really carries power


def test_plunger_as_the_only_path_is_a_cut_set_error() -> None:
    # The hydraulic node h touches nothing but the plunger: like a lone force source.
    with pytest.raises(TopologyError, match="reach node 0 only through HA1"):
        state_space(parse_netlist("M1 top 1\nF1 top 0 1\nHA1 top 0 h 0 0.01\n"))


BAD = {
    "zero area": ("M1 top 1\nHA1 top 0 h 0 0\nHR1 h 0 1\n", 2, "area A must be positive, got 0"),
    "negative area": ("M1 top 1\nHA1 top 0 h 0 -0.01\nHR1 h 0 1\n", 2,
                      "area A must be positive, got -1/100"),
    "two mechanical pairs": ("M1 top 1\nM2 low 1\nHA1 top 0 low 0 0.01\n", 3,
                             "plunger HA1 (its hydraulic pair) joins node 'low'"),
    "plunger to itself": ("M1 top 1\nHA1 top 0 top 0 0.01\n", 2,
                          "plunger HA1 joins node 'top' to itself"),
    "plunger fields": ("M1 top 1\nHA1 top 0 h 0.01\n", 2, "plunger HA1 needs four nodes"),
    "hydraulic on a mass": ("M1 top 1\nK1 top 0 1\nHC1 top 1e-9\n", 3,
                            "compliance HC1 joins node 'top'"),
    "compliance second node": (".domain hydraulic\nP1 a 0 1\nC1 a b 1\nR1 a b 1\n", 3,
                               "node 0, the reservoir"),
    "compliance on the reservoir": (".domain hydraulic\nP1 a 0 1\nC1 0 1\n", 3,
                                    "compliance C1 sits on the reservoir"),
    "negative resistance": (".domain hydraulic\nP1 a 0 1\nR1 a 0 -5\n", 3,
                            "laminar resistance must be positive"),
    "lone plunger side": ("M1 top 1\nF1 top 0 1\nHA1 top 0 h 0 0.01\n", 3, "cut set"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_hydraulic_input_exits_2_with_file_and_line(case: str, tmp_path, capsys) -> None:
    text, line, fragment = BAD[case]
    path = tmp_path / "bad.net"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:{line}: error: "), err[:300]
    assert fragment in err, err[:400]


def test_shipped_examples_run_from_the_cli(capsys) -> None:
    # As a user runs them: the numbers of netlists/hydraulic/*.net against the closed forms.
    root = Path(__file__).resolve().parents[2] / "netlists" / "hydraulic"
    assert main(["tf", str(root / "plunger.net"), "--from", "F1", "--to", "v(top)",
                 "--numeric"]) == 0
    out = capsys.readouterr().out
    mass, area, res, comp = 2.0, 0.01, 1e9, 1e-10
    poles = np.roots([mass * comp, area**2 * res * comp, area**2])
    for pole in poles:
        assert f"{pole.real:.5g}" in out, out
    assert main(["simulate", str(root / "rlc.net"), "--t-end", "1", "--dt", "0.5",
                 "--to", "p(out)"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    i_, r, c = 4e6, 1e6, 1e-7
    wn, zeta = 1 / np.sqrt(i_ * c), r / 2 * np.sqrt(c / i_)
    wd = wn * np.sqrt(1 - zeta**2)
    t, p = (float(x) for x in lines[-1].split(","))
    expected = 1e5 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                                    * np.sin(wd * t)))
    assert t == 1.0
    assert p == pytest.approx(expected, rel=1e-9)


# -- the plunger in ngspice: an independent program -----------------------------------------

NGSPICE = find_ngspice()
needs_ngspice = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")

# The force-current analogue written by hand: velocity and pressure are voltages, force and
# flow currents; the mass a capacitor to ground, the force source a current into top; the
# plunger two voltage-controlled current sources (G cards), one per side:
#   Gm: current A*V(h) from top to ground (the pressure's force drawn from the mass),
#   Gh: current -A*V(top) from h to ground (the flow A*v delivered into h).
PLUNGER_DECK = """* mass on a plunger, force-current analogue with two G cards
Cm top 0 {m}
I1 0 top DC {force}
Gm top 0 h 0 {area}
Gh h 0 top 0 {minus_area}
Rr h c {res}
Cc c 0 {comp}
.options reltol=1e-7 abstol=1e-15 vntol=1e-12
.tran {dt} {t_end} 0 {dt} uic
.ic v(top)=0 v(h)=0 v(c)=0
.control
run
set wr_singlescale
wrdata out.txt v(top) v(h) v(c)
quit 0
.endc
.end
"""


@needs_ngspice
def test_plunger_against_ngspice_controlled_sources(tmp_path) -> None:
    if NGSPICE is None:  # only reached with REQUIRE_NGSPICE=1
        pytest.fail("REQUIRE_NGSPICE=1 but ngspice is not on PATH")
    # Underdamped on purpose: A^2 R = 1 N*s/m, A^2/C = 10 N/m on a 1 kg mass.
    mass, area, res, comp, force = 1.0, 0.1, 100.0, 1e-3, 5.0
    t_end, dt = 5.0, 1e-3
    deck = PLUNGER_DECK.format(m=mass, force=force, area=area, minus_area=-area, res=res,
                               comp=comp, dt=dt, t_end=t_end)
    (tmp_path / "deck.cir").write_text(deck)
    done = subprocess.run([NGSPICE, "-b", "deck.cir"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    table = np.loadtxt(tmp_path / "out.txt")
    t, spice = table[:, 0], {"v(top)": table[:, 1], "p(h)": table[:, 2], "p(c)": table[:, 3]}
    net = parse_netlist(f"M1 top {mass}\nF1 top 0 {force}\nHA1 top 0 h 0 {area}\n"
                        f"HR1 h c {res}\nHC1 c {comp}\n")
    ours = simulate(net, outputs=list(spice), t_end=t_end, dt=dt)
    for name, values in spice.items():
        mine = np.interp(t, ours.t, ours[name])
        scale = np.max(np.abs(mine))
        assert scale > 0
        assert np.max(np.abs(mine - values)) < 1e-3 * scale, name


def test_energy_balance_across_domains() -> None:
    # Work of the force = kinetic energy of the mass + energy in the compliance + heat in the
    # restriction; the plunger only passes power on.  Each term against its own formula.
    mass, area, res, comp, force = 1.0, 0.1, 100.0, 1e-3, 5.0
    net = parse_netlist(f"M1 top {mass}\nF1 top 0 {force}\nHA1 top 0 h 0 {area}\n"
                        f"HR1 h c {res}\nHC1 c {comp}\n")
    r = simulate(net, outputs=["v(top)", "p(c)", "q(HR1)"], t_end=4.0, dt=1e-3)
    e = energy_balance(r)
    v, pc, qr = r["v(top)"], r["p(c)"], r["q(HR1)"]
    assert e.relative_residual < 1e-9
    assert e.stored["M1"][-1] == pytest.approx(0.5 * mass * v[-1] ** 2, rel=1e-9)
    assert e.stored["HC1"][-1] == pytest.approx(0.5 * comp * pc[-1] ** 2, rel=1e-9)
    heat = np.sum(0.5 * (res * qr[1:] ** 2 + res * qr[:-1] ** 2) * np.diff(r.t))  # trapezoid
    assert e.dissipated["HR1"][-1] == pytest.approx(heat, rel=1e-5)
    work = np.sum(0.5 * force * (v[1:] + v[:-1]) * np.diff(r.t))
    assert e.work["F1"][-1] == pytest.approx(work, rel=1e-5)
    assert "HA1" not in e.work and "HA1" not in e.stored and "HA1" not in e.dissipated


@pytest.mark.parametrize(("text", "source", "output", "expected"), [
    # A velocity source drives the plunger into a compliance: p = A V / (C s).
    ("V1 top 0 1\nHA1 top 0 h 0 A\nHC1 h C\n", "V1", "p(h)", A / (C * s)),
    # ... and the pressure force on the plunger, f(HA1) = A p.
    ("V1 top 0 1\nHA1 top 0 h 0 A\nHC1 h C\n", "V1", "f(HA1)", A**2 / (C * s)),
    # A pressure source behind the plunger holds a mass: m s v = -A P.
    ("M1 top m\nHA1 top 0 h 0 A\nHP1 h 0 1\n", "HP1", "v(top)", -A / (m * s)),
    # The source delivers q(HP1) = -A v into h (it takes the plunger's flow A v).
    ("M1 top m\nHA1 top 0 h 0 A\nHP1 h 0 1\n", "HP1", "q(HP1)", A**2 / (m * s)),
    # No states: a dashpot c beside the fluid's A^2 R: v = F / (c + A^2 R).
    ("D1 top 0 c\nF1 top 0 1\nHA1 top 0 h 0 A\nHR1 h 0 R\n", "F1", "v(top)",
     1 / (sp.Symbol("c") + A**2 * R)),
    # A plunger between two moving masses (a pump barrel that moves too): the relative
    # velocity drives the flow.  Mass 2 held by spring k; F on mass 1; fluid R to the reservoir.
    ("M1 a m\nM2 b m\nK1 b 0 k\nF1 a 0 1\nHA1 a b h 0 A\nHR1 h 0 R\n", "F1", "q(HR1)", None),
])
def test_plunger_with_sources_and_without_states(text, source, output, expected) -> None:
    net = parse_netlist(".param m=1 A=1 R=1 C=1 c=1 k=1\n" + text)
    ss_route, tf_route = _both_routes(net, source, output)
    assert _same(ss_route, tf_route)
    if expected is None:
        # By hand: g = A^2 R between a and b; m s Va = F - g (Va - Vb);
        # m s Vb + k Vb / s = g (Va - Vb); q = A (Va - Vb).
        k = sp.Symbol("k")
        va, vb = sp.symbols("va vb")
        g = A**2 * R
        sol = sp.solve([m * s * va - 1 + g * (va - vb), m * s * vb + k * vb / s - g * (va - vb)],
                       [va, vb])
        expected = A * (sol[va] - sol[vb])
    assert _same(ss_route, expected)


@pytest.mark.parametrize("area", ["0", "-1e-3"])
def test_bad_area_given_on_the_command_line(area: str, capsys) -> None:
    # --param reaches the plunger's line with the same check as a number written there.
    path = Path(__file__).resolve().parents[2] / "netlists" / "hydraulic" / "plunger.net"
    assert main(["check", str(path), "--param", f"A={area}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:9: error: area A must be positive, got A = "), err[:300]
