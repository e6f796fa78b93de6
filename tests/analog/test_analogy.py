"""Electrical analogues (issue #4, part 1).

Expected transfer functions are written out by hand below (the seed paper's
Kelvin and Maxwell models, a mass-spring-dashpot); the property tests check
that the analogue, computed through the circuit, has the same transfer
functions as the mechanical network, which ve_circuits' Laplace solver
computes independently of the analogy code.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import networkx as nx
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ve_circuits as vc
from ve_circuits.analog.analogy import (
    Analogy,
    electrical_analogue,
    format_value,
    mechanical_analogue,
    to_electrical,
    to_mechanical,
)
from ve_circuits.cli import app as cli
from ve_circuits.errors import AnalysisError, NetlistError

ROOT = Path(__file__).resolve().parents[2]
NETLISTS = sorted((ROOT / "netlists").glob("*.net"))
s = vc.s
m, k, k0, c0 = sp.symbols("m k k0 c0")
# Seed paper, by hand: Kelvin u2 = x(mid), Maxwell u = x(top), per unit load F1.
KELVIN_U2 = k / (m * c0 * s**3 + m * (k + k0) * s**2 + k * c0 * s + k * k0)
MAXWELL_U = (c0 * s + k0) / (m * c0 * s**3 + m * k0 * s**2 + c0 * (k + k0) * s + k * k0)
BOTH = [a.value for a in Analogy]


def same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.cancel(sp.together(a - b)) == 0


def kelvin() -> vc.Netlist:
    return vc.read_netlist(ROOT / "netlists" / "kelvin.net")


def maxwell() -> vc.Netlist:
    return vc.read_netlist(ROOT / "netlists" / "maxwell.net")


def elec_tf(circuit: vc.Netlist, source: str, output: str) -> sp.Expr:
    return vc.transfer_function(circuit, source, output).expr


def graph(circuit: vc.Netlist) -> nx.MultiGraph:
    g = nx.MultiGraph()
    for e in circuit.elements:
        g.add_edge(e.a, e.b, key=e.name)
    return g


def ends(circuit: vc.Netlist, name: str) -> frozenset[str]:
    e = circuit.element(name)
    return frozenset((e.a, e.b))


# -- the paper's circuits ----------------------------------------------------------------


def test_kelvin_force_voltage_is_the_multisim_circuit():
    circuit = to_electrical(kelvin(), analogy="force-voltage")
    values = {e.name: e.value for e in circuit.elements}
    assert values == {"LM1": m, "CK1": 1 / k, "CK0": 1 / k0, "RD0": c0, "VF1": sp.Symbol("W0")}
    g = graph(circuit)
    # Source and inductor m in series: they share a node touched by nothing else.
    shared = ends(circuit, "VF1") & ends(circuit, "LM1")
    assert len(shared) == 1 and g.degree(next(iter(shared))) == 2
    # CK0 and RD0 in series (a node of their own) ...
    middle = ends(circuit, "CK0") & ends(circuit, "RD0")
    assert len(middle) == 1 and g.degree(next(iter(middle))) == 2
    # ... and that branch in parallel with CK1.
    assert (ends(circuit, "CK0") ^ ends(circuit, "RD0")) == ends(circuit, "CK1")
    # The loop closes: source, inductor, then the C || (C + R) block.
    block = ends(circuit, "CK1")
    assert (ends(circuit, "VF1") ^ ends(circuit, "LM1")) == block


def test_maxwell_force_voltage_is_one_loop():
    circuit = to_electrical(maxwell(), analogy="force-voltage")
    assert ends(circuit, "CK0") == ends(circuit, "RD0")  # 1/k0 parallel to c0
    g = nx.Graph(graph(circuit))
    assert all(d == 2 for _, d in g.degree())  # one loop: V, L, C and the C||R pair
    assert len(g) == 4 and nx.cycle_basis(g) and len(nx.cycle_basis(g)) == 1


@pytest.mark.parametrize("analogy", BOTH)
def test_kelvin_u2_through_the_circuit(analogy):
    an = electrical_analogue(kelvin(), analogy=analogy)
    reading = an.electrical_reading("x(mid)")
    if analogy == "force-voltage":
        # x(mid) is the charge of the capacitor 1/k0.
        assert str(reading) == "x(mid) = q(CK0)"
        assert same(elec_tf(an.electrical, "VF1", "q(CK0)"), KELVIN_U2)
    else:
        # x(mid) is the flux linkage of the inductor 1/k0: L * i(L).
        assert str(reading) == "x(mid) = (1/k0)*i(LK0)"
        assert same(elec_tf(an.electrical, "IF1", "i(LK0)") / k0, KELVIN_U2)
    assert same(an.transfer_function("F1", "x(mid)"), KELVIN_U2)


@pytest.mark.parametrize("analogy", BOTH)
def test_maxwell_u_through_the_circuit(analogy):
    an = electrical_analogue(maxwell(), analogy=analogy)
    if analogy == "force-voltage":
        assert str(an.electrical_reading("x(top)")) == "x(top) = q(CK1)"
        assert same(elec_tf(an.electrical, "VF1", "q(CK1)"), MAXWELL_U)
    else:
        assert str(an.electrical_reading("x(top)")) == "x(top) = (1/k)*i(LK1)"
        assert same(elec_tf(an.electrical, "IF1", "i(LK1)") / k, MAXWELL_U)
    assert same(an.transfer_function("F1", "x(top)"), MAXWELL_U)


def test_force_current_keeps_topology_and_values():
    circuit = to_electrical(kelvin(), analogy="force-current")
    rows = {e.name: (e.nodes, e.value) for e in circuit.elements}
    assert rows == {"CM1": (("top", "0"), m), "LK1": (("top", "mid"), 1 / k),
                    "LK0": (("mid", "0"), 1 / k0), "RD0": (("mid", "0"), 1 / c0),
                    # I b a W injects W into a (SPICE: flows from b through the source to a)
                    "IF1": (("0", "top"), sp.Symbol("W0"))}


def test_readings_of_the_paper_models():
    fv = electrical_analogue(kelvin(), analogy="force-voltage")
    assert str(fv.electrical_reading("v(top)")) == "v(top) = i(LM1)"
    assert str(fv.electrical_reading("x(top)")) == "x(top) = q(CK1) + q(CK0)"
    fc = electrical_analogue(kelvin(), analogy="force-current")
    assert str(fc.electrical_reading("f(K1)")) == "f(K1) = i(LK1)"
    assert str(fc.electrical_reading("v(mid)")) == "v(mid) = v(mid,0)"
    assert str(fc.mechanical_reading("i(LK1)")) == "i(LK1) = f(K1)"
    assert str(fv.mechanical_reading("i(LM1)")) == "i(LM1) = v(top,0)"


# -- properties on every shipped netlist ---------------------------------------------------


def mechanical_outputs(net: vc.Netlist) -> list[str]:
    nodes = [n for n in net.nodes if n != vc.FRAME]
    outs = [f"{q}({n})" for n in nodes for q in ("x", "v")]
    outs += [f"f({e.name})" for e in net.elements]
    outs += [f"a({e.a})" for e in net.elements if e.kind.letter == "M"]
    return outs


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
@pytest.mark.parametrize("analogy", BOTH)
@pytest.mark.slow
def test_shipped_netlists_same_transfer_functions(path, analogy):
    net = vc.read_netlist(path)
    an = electrical_analogue(net, analogy=analogy)
    for source in net.sources:
        for out in mechanical_outputs(net):
            expected = vc.transfer_function(net, source.name, out).expr
            assert same(an.transfer_function(source.name, out), expected), (out, analogy)


def round_trip_equivalent(net: vc.Netlist, analogy: str) -> None:
    there = electrical_analogue(net, analogy=analogy)
    back = mechanical_analogue(there.electrical, analogy=analogy).mechanical
    # the title comes back too, not "... (force-current analogue) (force-current analogue)"
    assert back.title == net.title
    # Names come back (CK1 -> K1) and every element keeps its value.
    assert sorted(e.name for e in back.elements) == sorted(
        e.name for e in net.elements if e.name not in there.omitted)
    for e in back.elements:
        assert same(e.value, net.element(e.name).value)
    for source in net.sources:
        for e in back.elements:
            original = net.element(e.name)
            # Same force in every element and same relative motion across it; a passive
            # element may come back with its ends swapped (both change sign), a source not.
            f_new = vc.transfer_function(back, source.name, f"f({e.name})").expr
            f_old = vc.transfer_function(net, source.name, f"f({e.name})").expr
            x_new = vc.transfer_function(back, source.name, f"x({e.a},{e.b})").expr
            x_old = vc.transfer_function(net, source.name, f"x({original.a},{original.b})").expr
            signs = (1,) if e.kind.is_source else (1, -1)
            assert any(same(f_new, g * f_old) and same(x_new, g * x_old) for g in signs), \
                (e.name, f_new, f_old, x_new, x_old)


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
@pytest.mark.parametrize("analogy", BOTH)
def test_shipped_round_trip(path, analogy):
    round_trip_equivalent(vc.read_netlist(path), analogy)


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
def test_both_analogies_same_mechanical_answers(path):
    net = vc.read_netlist(path)
    fv = electrical_analogue(net, analogy="force-voltage")
    fc = electrical_analogue(net, analogy="force-current")
    for out in mechanical_outputs(net):
        assert same(fv.transfer_function("F1", out), fc.transfer_function("F1", out)), out


# -- random networks (hypothesis) ------------------------------------------------------


@st.composite
def networks(draw) -> str:
    """A few nodes, each with a mass and a spring or dashpot to the frame (so the
    network passes check_network and has no dangling part), random springs and
    dashpots between nodes, and a force on node n1."""
    count = draw(st.integers(1, 3))
    nodes = [f"n{i}" for i in range(1, count + 1)]
    value = st.integers(1, 5)
    lines = []
    for i, node in enumerate(nodes):
        lines.append(f"M{i} {node} {draw(value)}")
        letter = draw(st.sampled_from("KD"))
        lines.append(f"{letter}G{i} {node} 0 {draw(value)}")
    pairs = list(itertools.combinations(nodes, 2))
    extra = draw(st.lists(st.tuples(st.sampled_from(pairs), st.sampled_from("KD"), value),
                          max_size=4)) if pairs else []
    for j, ((a, b), letter, v) in enumerate(extra):
        lines.append(f"{letter}{j} {a} {b} {v}")
    lines.append(f"F1 n1 0 {draw(st.integers(-3, 3).filter(bool))}")
    return "\n".join(lines)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks(), st.sampled_from(BOTH))
@pytest.mark.slow
def test_random_networks_same_transfer_functions(text, analogy):
    net = vc.parse_netlist(text)
    an = electrical_analogue(net, analogy=analogy)
    for out in ("x(n1)", "v(n1)", f"f({net.elements[1].name})", f"f({net.elements[-2].name})"):
        expected = vc.transfer_function(net, "F1", out).expr
        assert same(an.transfer_function("F1", out), expected), (out, an.text)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks(), st.sampled_from(BOTH))
def test_random_networks_round_trip(text, analogy):
    round_trip_equivalent(vc.parse_netlist(text), analogy)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks())
def test_random_networks_analogies_agree(text):
    net = vc.parse_netlist(text)
    fv = electrical_analogue(net, analogy="force-voltage")
    fc = electrical_analogue(net, analogy="force-current")
    for node in (n for n in net.nodes if n != vc.FRAME):
        assert same(fv.transfer_function("F1", f"x({node})"),
                    fc.transfer_function("F1", f"x({node})"))


# -- back from a circuit -----------------------------------------------------------------


def test_series_rlc_becomes_mass_spring_dashpot():
    # Series V-R-L-C loop: by hand, the force-voltage mechanism is a mass, a spring
    # (k = 1/C) and a dashpot (c = R) in parallel, driven by the force V.
    circuit = vc.parse_netlist("V1 1 0 1\nR1 1 2 3\nL1 2 3 2\nC1 3 0 0.25", domain="electrical")
    mech = to_mechanical(circuit, analogy="force-voltage")
    assert {e.name: e.kind.noun for e in mech.elements} == {
        "FV1": "force source", "DR1": "dashpot", "ML1": "mass", "KC1": "spring"}
    node = mech.element("ML1").a
    assert {frozenset(e.nodes) | {vc.FRAME} for e in mech.elements} == {frozenset((node, "0"))}
    # By hand: the loop charge is q = V / (L s^2 + R s + 1/C).
    loop = 1 / (2 * s**2 + 3 * s + 4)
    an = mechanical_analogue(circuit, analogy="force-voltage")
    assert same(an.transfer_function("V1", "q(L1)"), loop)  # computed on the mechanism
    # The loop current is the mass's velocity (the sign says which way the mesh runs).
    reading = an.mechanical_reading("i(L1)")
    assert str(reading) in (f"i(L1) = v({node},0)", f"i(L1) = -v({node},0)")
    sign = -1 if str(reading).startswith("i(L1) = -") else 1
    assert same(vc.transfer_function(mech, "FV1", f"x({node})").expr, sign * loop)


def test_parallel_rlc_force_current():
    circuit = vc.parse_netlist("I1 0 1 1\nR1 1 0 0.5\nL1 1 0 0.25\nC1 1 0 3",
                               domain="electrical")
    mech = to_mechanical(circuit, analogy="force-current")
    # by hand: m = C = 3, k = 1/L = 4, c = 1/R = 2, force = I pushing node 1
    assert same(vc.transfer_function(mech, "FI1", "x(1)").expr, 1 / (3 * s**2 + 2 * s + 4))


def test_force_current_capacitor_not_to_ground_is_an_inerter():
    # (once refused: a mass must stand on the frame; the inerter's row reads it back)
    circuit = vc.parse_netlist("I1 0 1 1\nR1 1 0 1\nC1 1 2 1\nR2 2 0 1", domain="electrical")
    mech = to_mechanical(circuit, analogy="force-current")
    assert {e.name: e.kind.noun for e in mech.elements}["BC1"] == "inerter"
    # by hand, the circuit: v(1) = I (R1 || (1/(C s) + R2)) = (s + 1)/(2 s + 1)
    assert same(vc.transfer_function(mech, "FI1", "v(1)").expr, (s + 1) / (2 * s + 1))


def test_force_voltage_inductors_must_share_a_mesh():
    # Three R-L rungs of a ladder: the inductors (masses) do not border one mesh.
    text = "V1 1 0 1\nR1 1 2 1\nL1 2 0 1\nR2 2 3 1\nL2 3 0 1\nR3 3 4 1\nL3 4 0 1"
    circuit = vc.parse_netlist(text, domain="electrical")
    with pytest.raises(AnalysisError, match="border one mesh"):
        to_mechanical(circuit, analogy="force-voltage")
    to_mechanical(circuit, analogy="force-current")  # fine: topology kept


# -- errors and edge cases ---------------------------------------------------------------


def k33() -> vc.Netlist:
    left, right = "abc", "def"
    lines = [f"M{n} {n} 1" for n in left + right]
    lines += [f"K{a}{b} {a} {b} 1" for a in left for b in right]
    lines.append("F1 a 0 1")
    return vc.parse_netlist("\n".join(lines))


def test_non_planar_network_force_voltage_error():
    with pytest.raises(AnalysisError, match="planar") as err:
        to_electrical(k33(), analogy="force-voltage")
    assert "force-current" in str(err.value)
    an = electrical_analogue(k33(), analogy="force-current")
    net = k33()
    assert same(an.transfer_function("F1", "x(d)"), vc.transfer_function(net, "F1", "x(d)").expr)


def test_displacement_source_has_no_analogue():
    net = vc.parse_netlist("M1 a 1\nK1 a b 4\nS1 b 0 1")
    with pytest.raises(NetlistError, match="displacement source"):
        to_electrical(net, analogy="force-current")


def test_dangling_spring_is_left_out_of_the_dual():
    # K2 hangs from node a with nothing at its far end: no force, no relative motion.
    net = vc.parse_netlist("M1 a 2\nK1 a 0 4\nK2 a tip 3\nF1 a 0 1")
    an = electrical_analogue(net, analogy="force-voltage")
    assert an.omitted == ("K2",)
    assert str(an.electrical_reading("f(K2)")) == "f(K2) = 0"
    assert same(an.transfer_function("F1", "x(a)"), 1 / (2 * s**2 + 4))
    assert same(an.transfer_function("F1", "f(K1)"), 4 / (2 * s**2 + 4))


def test_part_hanging_by_one_element():
    # A triangle of springs hangs from node a by K1: removing the bridge K1 leaves the
    # triangle on its own, and the dual cannot be drawn.
    net = vc.parse_netlist("M1 a 1\nK0 a 0 2\nF1 a 0 1\nK1 a b 1\nK2 b c 1\nK3 c d 1\n"
                           "K4 d b 1\nM2 b 1")
    # M2 ties b to the frame, so nothing hangs here: fine.
    to_electrical(net, analogy="force-voltage")
    hanging = vc.parse_netlist("M1 a 1\nK0 a 0 2\nF1 a 0 1\nK1 a b 1\nK2 b c 1\nK3 c d 1"
                               "\nK4 d b 1")
    with pytest.raises(AnalysisError, match="single element"):
        to_electrical(hanging, analogy="force-voltage")


def test_velocity_source_and_names():
    net = vc.parse_netlist("M1 a 1\nD1 a b 2\nK1 b 0 4\nV1 a 0 SIN(0 1 2)")
    for analogy in BOTH:
        an = electrical_analogue(net, analogy=analogy)
        for name in ("M1", "D1", "K1", "V1"):
            assert an.counterpart(name).endswith(name)  # the analogue names its origin
        for out in ("f(V1)", "x(b)", "f(K1)", "v(b)"):
            expected = vc.transfer_function(net, "V1", out).expr
            assert same(an.transfer_function("V1", out), expected), (analogy, out)
        assert "SIN(0 1 2)" in an.text


def test_unknown_analogy():
    with pytest.raises(AnalysisError, match="unknown analogy"):
        to_electrical(kelvin(), analogy="force-flux")


def test_format_value_reads_back():
    for value in (sp.Rational(1, 5), sp.Rational(-3, 8), sp.Integer(7), 1 / k, k**2 / (k + m)):
        text = format_value(value)
        net = vc.parse_netlist(f".param k=2 m=3\nR1 a 0 1\nV1 a 0 {text}", domain="electrical")
        assert same(net.element("V1").value, value)


# -- the analog command ------------------------------------------------------------------


def run(argv, monkeypatch, capsys):
    """The real entry point, ve_circuits.cli.app.main (monkeypatch kept for the callers)."""
    code = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_analog_kelvin(monkeypatch, capsys):
    code, out, _ = run(["analog", ROOT / "netlists" / "kelvin.net", "--analogy",
                        "force-voltage"], monkeypatch, capsys)
    assert code == 0
    assert out.startswith("* Kelvin model")  # SPICE reads the first line as the title
    assert "mass M1 (m = m) -> inductor LM1" in out and ".domain" not in out.replace(
        "'.domain'", "")
    circuit = vc.parse_netlist(out, domain="electrical")
    assert same(elec_tf(circuit, "VF1", "q(CK0)"), KELVIN_U2)


def test_cli_analog_output_file(tmp_path, monkeypatch, capsys):
    target = tmp_path / "k.cir"
    target.write_text("mine\n")
    code, _, err = run(["analog", ROOT / "netlists" / "maxwell.net", "--analogy",
                        "force-current", "-o", target], monkeypatch, capsys)
    assert code == 2 and "exists" in err and target.read_text() == "mine\n"
    code, _, _ = run(["analog", ROOT / "netlists" / "maxwell.net", "--analogy",
                      "force-current", "-o", target, "--force"], monkeypatch, capsys)
    assert code == 0
    circuit = vc.parse_netlist(target.read_text(), domain="electrical")
    assert same(elec_tf(circuit, "IF1", "i(LK1)") / k, MAXWELL_U)
    # and back again
    code, out, _ = run(["analog", target, "--electrical", "--analogy", "force-current"],
                       monkeypatch, capsys)
    assert code == 0
    back = vc.parse_netlist(out)
    assert same(vc.transfer_function(back, "F1", "x(top)").expr, MAXWELL_U)


def test_cli_analog_non_planar(tmp_path, monkeypatch, capsys):
    left, right = "abc", "def"
    lines = [f"M{n} {n} 1" for n in left + right]
    lines += [f"K{a}{b} {a} {b} 1" for a in left for b in right] + ["F1 a 0 1"]
    path = tmp_path / "k33.net"
    path.write_text("\n".join(lines) + "\n")
    code, out, err = run(["analog", path, "--analogy", "force-voltage"], monkeypatch, capsys)
    assert code == 2 and "planar" in err and "force-current" in err and not out


def electrical_outputs(circuit: vc.Netlist) -> list[str]:
    outs = [f"v({n})" for n in circuit.nodes if n != vc.FRAME]
    outs += [f"i({e.name})" for e in circuit.elements]
    outs += [f"q({e.name})" for e in circuit.elements if e.kind.letter in "CL"]
    return outs


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
@pytest.mark.parametrize("analogy", BOTH)
@pytest.mark.slow
def test_circuit_outputs_read_from_the_mechanism(path, analogy):
    # The way back: a circuit's voltages, currents and charges computed on its
    # mechanical model equal the circuit's own transfer functions.
    circuit = to_electrical(vc.read_netlist(path), analogy=analogy)
    back = mechanical_analogue(circuit, analogy=analogy)
    for source in circuit.sources:
        for out in electrical_outputs(circuit):
            expected = vc.transfer_function(circuit, source.name, out).expr
            assert same(back.transfer_function(source.name, out), expected), (out, analogy)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks(), st.sampled_from(BOTH))
@pytest.mark.slow
def test_random_circuit_outputs_read_from_the_mechanism(text, analogy):
    circuit = to_electrical(vc.parse_netlist(text), analogy=analogy)
    back = mechanical_analogue(circuit, analogy=analogy)
    source = circuit.sources[0].name
    for out in electrical_outputs(circuit)[:6]:
        expected = vc.transfer_function(circuit, source, out).expr
        assert same(back.transfer_function(source, out), expected), (out, circuit)


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 10**20), st.integers(-280, 280), st.booleans())
def test_exact_decimals_far_from_one_are_written_so_the_parser_reads_them_back(m, e, neg):
    """A value m 10^e the netlist took exactly (1e300, 1.5e-200) is written as a literal
    of at most 100 digits the parser reads back to the same rational; before, 1e300 was
    written out as 301 digits, which the parser refuses ('internal: the analogue text
    does not parse', exit 2)."""
    from ve_circuits.analog.analogy import format_value
    from ve_circuits.netlist.parser import parse_netlist

    value = (-1 if neg else 1) * sp.Integer(m) * sp.Rational(10) ** e
    text = format_value(value)
    assert len(text) <= 60 and "{" not in text
    assert parse_netlist(f"M1 a 1\nF1 a 0 {text}").element("F1").value == value


def test_an_analogue_of_extreme_exact_values_reads_back():
    from ve_circuits.analog.analogy import electrical_analogue
    from ve_circuits.netlist.parser import parse_netlist

    net = parse_netlist("M1 a 1\nK1 a 0 1e200\nD1 a 0 1.5e-200\nV1 p 0 PWL(0 0 1e250 1)\n"
                        "K2 p a 50\n")
    text = electrical_analogue(net, analogy="force-current").text
    back = parse_netlist(text)
    assert back.element("LK1").value == sp.Rational(1, 10**200)
    assert back.element("RD1").value == sp.Rational(2, 3) * sp.Integer(10) ** 200
    assert "PWL(0 0 1e250 1)" in text
