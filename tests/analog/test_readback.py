"""Analogue decks of plungers and valves read back (ve_circuits.analog.readback).

Round trips: every shipped hydraulic and valve netlist, both analogies, netlist ->
deck (the writer) -> netlist (the reader) must be the same network: the same
poles and the same frequency response (DC included) from every source to outputs
both netlists have, valve state by valve state for the valve netlists.  The
expected values are the original netlist's, and for the mass-spring plunger and
the hydraulic RLC a closed form written here by hand.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import ve_circuits as vc
from ve_circuits.analog.hydraulic import HydraulicDeck, hydraulic_analogue_text, run_hydraulic_deck
from ve_circuits.analog.readback import parse_deck, read_back
from ve_circuits.analog.spice import find_ngspice
from ve_circuits.cli import app as cli
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netswitches import switch_network

ROOT = Path(__file__).resolve().parents[2]
HYD = ROOT / "netlists" / "hydraulic"
VALVES = ROOT / "netlists" / "valves"
ANALOGIES = ("force-current", "force-voltage")
POINTS = (0.0, 0.3j, 3j, 30j, 1e3j, 1e5j, 0.5 + 2j)


def _round_trip(path: Path, analogy: str):
    original = vc.read_netlist(path)
    deck_text = hydraulic_analogue_text(original, analogy=analogy)
    back = read_back(parse_deck(deck_text, source="deck.cir"), analogy=analogy)
    return original, back.netlist


def _mass_node(net, name="M1"):
    return net.element(name).a


def _response(A, B, C, D, s):
    n = A.shape[0]
    if n == 0:
        return D.astype(complex)
    if s == 0 and np.linalg.matrix_rank(A) < n:
        # A pole at 0 from a conservation law (plunger_spring: C p(c) = A x(top) from
        # rest, an uncontrollable store): the DC gain is the limit, taken at s = 1e-9 j.
        s = 1e-9j
    return C @ np.linalg.solve(s * np.eye(n) - A, B) + D


def _frequency_response(net, outputs):
    num = vc.numeric_state_space(net, outputs=outputs)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (num.A, num.B, num.C, num.D))
    return num, {s: _response(A, B, C, D, s) for s in POINTS}


def _same_poles(a, b):
    a, b = np.sort_complex(np.asarray(a, complex)), np.sort_complex(np.asarray(b, complex))
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(a).max(initial=0)))


# The outputs compared: hydraulic nodes keep their names in both analogies; a mechanical
# node is named after the mass on it (force-voltage renames the mechanical nodes).
LTI = {
    "plunger.net": lambda net: [f"v({_mass_node(net)})", "p(c)", "p(h)", "q(HR1)", "f(HA1)"],
    "plunger_spring.net": lambda net: [f"v({_mass_node(net)})", "x(" + _mass_node(net) + ")",
                                       "p(c)", "q(HR1)", "f(K1)"],
    "rlc.net": lambda net: ["p(out)", "p(a)", "q(R1)", "q(L1)"],
}


@pytest.mark.parametrize("analogy", ANALOGIES)
@pytest.mark.parametrize("name", sorted(LTI))
def test_lti_round_trip_is_the_same_network(name, analogy):
    original, back = _round_trip(HYD / name, analogy)
    assert back.domain is original.domain
    assert sorted(e.name for e in back.elements) == sorted(e.name for e in original.elements)
    assert sorted(e.kind.noun for e in back.elements) == \
        sorted(e.kind.noun for e in original.elements)
    one, h_orig = _frequency_response(original, LTI[name](original))
    two, h_back = _frequency_response(back, LTI[name](back))
    assert one.inputs == two.inputs and one.A.shape == two.A.shape
    _same_poles(np.linalg.eigvals(np.asarray(one.A, float)),
                np.linalg.eigvals(np.asarray(two.A, float)))
    for s in POINTS:  # s = 0 is the DC gain
        np.testing.assert_allclose(h_back[s], h_orig[s], rtol=1e-9,
                                   atol=1e-12 * np.abs(h_orig[s]).max())


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_mass_spring_plunger_back_matches_the_closed_form(analogy):
    # Seen from the mass: F = (m s + k/s + A^2 (R + 1/(C s))) v, so by hand
    # v(top)/F1 = C s / (m C s^2 + A^2 R C s + k C + A^2) and p(c)/F1 = A v / (C s).
    m, k, A, R, C = 2.0, 2000.0, 0.01, 1e9, 1e-10
    _, back = _round_trip(HYD / "plunger_spring.net", analogy)
    top = _mass_node(back)
    num, h = _frequency_response(back, [f"v({top})", "p(c)"])
    column = num.inputs.index("F1")
    for s in POINTS[1:]:
        velocity = C * s / (m * C * s**2 + A**2 * R * C * s + k * C + A**2)
        np.testing.assert_allclose(h[s][0, column], velocity, rtol=1e-9)
        np.testing.assert_allclose(h[s][1, column], A * velocity / (C * s), rtol=1e-9)
    _same_poles(np.linalg.eigvals(np.asarray(num.A, float)),
                np.roots([m * C, A**2 * R * C, k * C + A**2, 0.0])[:3])


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_hydraulic_rlc_back_matches_the_closed_form(analogy):
    inertance, R, C = 4e6, 1e6, 1e-7  # p(out)/P1 = 1 / (I C s^2 + R C s + 1)
    _, back = _round_trip(HYD / "rlc.net", analogy)
    assert back.domain.value == "hydraulic"
    _, h = _frequency_response(back, ["p(out)"])
    for s in POINTS:
        np.testing.assert_allclose(h[s][0, 0], 1 / (inertance * C * s**2 + R * C * s + 1),
                                   rtol=1e-9)


VALVE_OUTPUTS = {
    "pump_valves.net": lambda net: [f"v({_mass_node(net)})", "p(c)", "p(s)", "q(HV1)",
                                    "q(HV2)", "f(K1)"],
    "rectifier.net": lambda net: ["p(b)", "q(V1)", "q(R1)"],
}


def _valves(net):
    return {e.name: (e.value, e.source.args) for e in net.elements
            if e.role.value == "one-way switch"}


@pytest.mark.parametrize("analogy", ANALOGIES)
@pytest.mark.parametrize("name", sorted(VALVE_OUTPUTS))
def test_valve_round_trip_is_the_same_network_in_every_valve_state(name, analogy):
    original, back = _round_trip(VALVES / name, analogy)
    # Ron, Popen and 1/Roff as written, the writer's stand-ins for an ideal or
    # leak-free valve undone (rectifier's V1 is ideal and leak-free: 0, (0, 0)).
    assert _valves(back) == _valves(original)
    if name == "rectifier.net":
        assert _valves(back) == {"V1": (0, (0, 0))}
    one = switch_network(original, outputs=VALVE_OUTPUTS[name](original))
    two = switch_network(back, outputs=VALVE_OUTPUTS[name](back))
    assert one.inputs == two.inputs and one.system.names == two.system.names
    np.testing.assert_array_equal(one.offsets, two.offsets)
    assert set(one.system.modes) == set(two.system.modes)
    for state, mode in one.system.modes.items():
        other = two.system.modes[state]
        _same_poles(np.linalg.eigvals(mode.A), np.linalg.eigvals(other.A))
        for s in POINTS[1:]:
            expected = _response(mode.A, mode.B, mode.C, mode.D, s)
            np.testing.assert_allclose(_response(other.A, other.B, other.C, other.D, s),
                                       expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


@pytest.mark.slow
def test_cli_round_trip_and_check_as_a_user_runs_them(tmp_path):
    deck = tmp_path / "pump.cir"
    back = tmp_path / "pump.net"
    run = [sys.executable, "-m", "ve_circuits"]
    done = subprocess.run([*run, "analog", str(VALVES / "pump_valves.net"), "--analogy",
                           "force-voltage", "-o", str(deck)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    done = subprocess.run([*run, "check", str(deck)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "plunger HA1: E_HA1 + VAM_HA1 + F_HA1" in done.stdout
    assert "2 check valves, 1 plunger" in done.stdout and "3 states" in done.stdout
    done = subprocess.run([*run, "analog", "--electrical", "--analogy", "force-voltage",
                           str(deck), "-o", str(back)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    net = vc.read_netlist(back)
    assert _valves(net) == _valves(vc.read_netlist(VALVES / "pump_valves.net"))
    # ss of the deck itself: refused, saying why and what to run instead
    done = subprocess.run([*run, "ss", str(deck)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{deck}:" in done.stderr and ": error: " in done.stderr
    assert "analog --electrical" in done.stderr


def _cli(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_check_and_tf_on_force_current_deck(tmp_path, capsys):
    deck = tmp_path / "p.cir"
    code, _, err = _cli(["analog", HYD / "plunger_spring.net", "--analogy", "force-current",
                         "-o", deck], capsys)
    assert code == 0, err
    code, out, err = _cli(["check", deck], capsys)
    assert code == 0, err
    assert "force-current" in out and "G_HA1_M + G_HA1_H" in out
    assert "3 states (v(top), p(c), f(K1))" in out
    code, _, err = _cli(["tf", deck, "--from", "I_F1", "--to", "v(top)"], capsys)
    assert code == 2 and "voltage-controlled current source G_HA1_M" in err
    assert f"{deck}:" in err
    # the analogy is told by the plungers: force-voltage on a G deck is refused
    code, out, err = _cli(["analog", "--electrical", "--analogy", "force-voltage", deck],
                          capsys)
    assert code == 2 and "--analogy force-current" in err and not out


# -- bad decks --------------------------------------------------------------------------

BAD = {
    "lone G": ("C1 a 0 2\nG1 a 0 h 0 0.01\nR1 h 0 1e9\n", 2, "gyrator pair"),
    "G pair not lossless": ("C1 a 0 2\nG1 a 0 h 0 0.01\nG2 h 0 a 0 0.01\nR1 h 0 1e9\n", 2,
                            "gyrator pair"),
    "E without its ammeter": ("L1 0 a 2\nE1 a 0 h 0 0.01\nR1 h 0 1e9\n", 2, "ammeter"),
    "F naming a missing V": ("L1 0 a 2\nE1 a x h 0 0.01\nV1 x 0 0\nF1 0 h VX 0.01\n"
                             "R1 h 0 1e9\n", 4, "VX, which is not a V source"),
    "F gain not E's": ("L1 0 a 2\nE1 a x h 0 0.01\nV1 x 0 0\nF1 0 h V1 0.02\nR1 h 0 1e9\n",
                       4, "ideal-transformer pattern"),
    "switch without a model": ("V1 a 0 1\nS1 a b a b swx\nR1 b 0 1e9\n", 2, "no .model"),
    "switch model with hysteresis": ("V1 a 0 1\nS1 a b a b swx\nR1 b 0 1e9\n"
                                     ".model swx sw(vt=0 vh=1 ron=1 roff=1e12)\n", 4,
                                     "hysteresis"),
    "switch model without ron": ("V1 a 0 1\nS1 a b a b swx\nR1 b 0 1e9\n"
                                 ".model swx sw(vt=0 vh=0 roff=1e12)\n", 4, "ron"),
    "switch on other nodes": ("V1 a 0 1\nS1 a b c 0 swx\nR1 b 0 1e9\nR2 c 0 1\n"
                              ".model swx sw(ron=1 roff=1e12)\n", 2, "other nodes"),
    "diode": ("V1 a 0 1\nD1 a b dmod\nR1 b 0 1e9\n", 2, "E F G S"),
    "CCVS": ("V1 a 0 1\nH1 a b V1 2\nR1 b 0 1e9\n", 2, "E F G S"),
    "polynomial E": ("L1 0 a 2\nE1 a 0 poly(1) h 0 0 0.01\nR1 h 0 1e9\n", 2,
                     "cannot read this form"),
    "expression gain": ("C1 a 0 2\nG1 a 0 h 0 {A}\nG2 0 h a 0 {A}\nR1 h 0 1e9\n", 2,
                        "not a number"),
    "diode model": ("V1 a 0 1\nS1 a b a b m\nR1 b 0 1e9\n.model m d(is=1e-14)\n", 4,
                    "only voltage-switch models"),
    "G inside a subcircuit": (".subckt p a h\nG1 a 0 h 0 0.01\nG2 0 h a 0 0.01\n.ends\n"
                              "C1 a 0 1\nX1 a h p\nR1 h 0 1\n", 2, "inside a .subckt"),
    "mixed analogies": ("C1 a 0 2\nG1 a 0 h 0 0.01\nG2 0 h a 0 0.01\nL1 0 b 2\n"
                        "E1 b x g 0 0.01\nV1 x 0 0\nF1 0 g V1 0.01\nR1 h 0 1e9\nR2 g 0 1\n",
                        5, "no one analogy"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_deck_is_refused_at_its_line(case, tmp_path, capsys):
    text, line, words = BAD[case]
    path = tmp_path / "bad.cir"
    path.write_text(text)
    with pytest.raises(NetlistError) as err:
        read_back(parse_deck(text, source=str(path)))
    assert str(err.value).startswith(f"{path}:{line}: error: "), str(err.value)
    assert words in str(err.value)
    code, out, err_text = _cli(["analog", "--electrical", "--analogy", "force-current", path],
                               capsys)
    assert code == 2 and not out and "Traceback" not in err_text
    assert f"{path}:{line}: error: " in err_text


@pytest.mark.slow
def test_lone_g_refused_by_the_cli_as_a_subprocess(tmp_path):
    path = tmp_path / "lone.cir"
    path.write_text("* hand-written\nC1 a 0 2\nG1 a 0 h 0 0.01\nR1 h 0 1e9\n")
    for argv in (["analog", "--electrical", "--analogy", "force-current", str(path)],
                 ["check", "--domain", "electrical", str(path)]):
        done = subprocess.run([sys.executable, "-m", "ve_circuits", *argv],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        assert done.stderr.startswith(f"{path}:3: error: G source G1 is not one of a "
                                      "plunger's gyrator pair"), done.stderr
        assert "expected the plunger's gyrator pair" in done.stderr
        assert "Traceback" not in done.stderr and not done.stdout


def test_wrong_analogy_is_refused():
    # (a capacitor off ground once was refused as "a mass off ground"; it reads back as the
    # inerter now: tests/analog/test_readback_inerter.py)
    deck = parse_deck("C_M1 top 0 2\nG_HA1_M top 0 h 0 0.01\nG_HA1_H 0 h top 0 0.01\n"
                      "R_HR1 h 0 1e9\n")
    with pytest.raises(AnalysisError, match="--analogy force-current"):
        read_back(deck, analogy="force-voltage")


def test_hand_written_deck_with_plain_spice_names():
    # Not the writer's names: the first G of the pair is the mechanical side.
    deck = parse_deck("* mass on a plunger\nI1 0 top 100\nCm top 0 2\n"
                      "Ga top 0 h 0 0.01\nGb 0 h top 0 0.01\nRh h c 1e9\nCh c 0 1e-10\n")
    back = read_back(deck).netlist
    assert {e.name: e.kind.noun for e in back.elements} == {
        "FI1": "force source", "MCM": "mass", "HRH": "hydraulic resistance",
        "HCH": "compliance", "HAGA": "plunger"}
    original = parse_netlist((HYD / "plunger.net").read_text())
    _, h_orig = _frequency_response(original, ["v(top)", "p(c)"])
    _, h_back = _frequency_response(back, ["v(top)", "p(c)"])
    for s in POINTS[1:]:
        np.testing.assert_allclose(h_back[s], h_orig[s], rtol=1e-9)


def test_plain_circuits_still_map_back_as_before(capsys):
    # No controlled source and no writer-named hydraulic element: the old path.
    text = "V1 a 0 1\nL1 a b 2\nC1 b 0 0.25\n"
    assert not parse_deck(text).needs_read_back


# -- ngspice runs the very deck that is read back ----------------------------------------

needs_ngspice = pytest.mark.skipif(find_ngspice() is None and not os.environ.get(
    "REQUIRE_NGSPICE"), reason="ngspice is not installed")


def _ngspice_pressure(deck_text: str, t_end: float, dt: float):
    """Run the `analog` deck as written, with only an analysis and a data card added."""
    lines = deck_text.splitlines()
    assert lines[-1] == ".end"
    card = [".options reltol=1e-6 abstol=1e-15 vntol=1e-6 chgtol=1e-18",
            f".tran {dt:g} {t_end:g} 0 {dt:g} uic", ".control", "run", "let out0 = v(c)",
            "set wr_singlescale", "set wr_vecnames", "wrdata ve.data out0", "quit 0", ".endc"]
    deck = HydraulicDeck("\n".join([*lines[:-1], *card, ".end"]) + "\n", ("p(c)",),
                         ("out0",), "ve.data", t_end, dt, 0.0, ())
    t, y = run_hydraulic_deck(deck)
    return t, y[:, 0]


@needs_ngspice
@pytest.mark.parametrize("analogy", ANALOGIES)
@pytest.mark.parametrize("path", [HYD / "plunger_spring.net", VALVES / "pump_valves.net"],
                         ids=["plunger_spring", "pump_valves"])
def test_ngspice_runs_the_deck_and_its_read_back_netlist_agrees(path, analogy):
    from ve_circuits.timedomain.netswitches import simulate_switches
    from ve_circuits.timedomain.timeresponse import simulate

    original = vc.read_netlist(path)
    text = hydraulic_analogue_text(original, analogy=analogy)
    back = read_back(parse_deck(text, source="deck.cir"), analogy=analogy).netlist
    valves = path.parent == VALVES
    dt = 2.5e-4 if valves else 1e-3
    t_sp, p_sp = _ngspice_pressure(text, 1.0, dt)
    run = simulate_switches if valves else simulate
    ref = run(back, outputs=["p(c)"], t_end=1.0, dt=dt)
    mine = np.interp(ref.t, t_sp, p_sp)
    peak = np.abs(ref.y[:, 0]).max()
    # tolerances as tests/analog/test_hydraulic_spice.py's for these networks: the valves'
    # switches act within one ngspice step
    # measured 2.4e-5 (plunger_spring) and 6.4e-4 (pump_valves) of the peak, both analogies
    assert np.abs(mine - ref.y[:, 0]).max() <= (5e-3 if valves else 1e-4) * peak


EVERY = """* every element kind the hydraulic deck writes, both source kinds of both domains
.title every kind
M1  top 2
K1  top mid 2000
D1  mid 0 30
M2  mid 1
F1  top 0 SIN(0 10 1)
V1  base 0 0.1
K2  base top 500
HA1 mid 0 h 0 0.01
HR1 h c 1e9
HC1 c 1e-10
HL1 c d 4e6
HR2 d 0 2e9
HQ1 h 0 1e-6
HP1 e 0 1e5
HR3 e c 5e8
.end
"""


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_every_kind_round_trips_with_its_sources_the_right_way(analogy):
    # A source read back the wrong way round flips the sign of its column; a value
    # inverted twice or not at all moves the poles.
    original = parse_netlist(EVERY)
    text = hydraulic_analogue_text(original, analogy=analogy)
    back = read_back(parse_deck(text), analogy=analogy).netlist
    assert {e.name: e.kind.noun for e in back.elements} == \
        {e.name: e.kind.noun for e in original.elements}

    def outputs(net):
        return [f"v({net.element('M1').a})", f"v({net.element('M2').a})", "p(c)", "p(h)",
                "q(HL1)", "f(K1)", "f(D1)", "f(V1)", "q(HP1)", "f(HA1)"]

    one, h_orig = _frequency_response(original, outputs(original))
    two, h_back = _frequency_response(back, outputs(back))
    assert one.inputs == two.inputs == ("F1", "V1", "HQ1", "HP1")
    _same_poles(np.linalg.eigvals(np.asarray(one.A, float)),
                np.linalg.eigvals(np.asarray(two.A, float)))
    for s in POINTS:
        # the force-current deck writes 1/c of D1 to 12 digits: 1e-12 apart
        np.testing.assert_allclose(h_back[s], h_orig[s], rtol=1e-9,
                                   atol=1e-10 * np.abs(h_orig[s]).max())


# -- random networks (hypothesis) --------------------------------------------------------

VALUES = st.floats(min_value=0.1, max_value=10.0)


@st.composite
def plunger_networks(draw):
    """A chain of masses on springs (some with dashpots) driven by a force, a plunger on
    one mass, and a hydraulic chain of resistances, compliances and an inertance with a
    flow or pressure source."""
    n = draw(st.integers(1, 3))
    lines = ["F1 n1 0 SIN(0 10 1)"]
    for i in range(1, n + 1):
        below = "0" if i == 1 else f"n{i - 1}"
        lines += [f"M{i} n{i} {draw(VALUES):.6g}", f"K{i} n{i} {below} {100 * draw(VALUES):.6g}"]
        if draw(st.booleans()):
            lines.append(f"D{i} n{i} {below} {draw(VALUES):.6g}")
    lines.append(f"HA1 n{draw(st.integers(1, n))} 0 h1 0 {0.01 * draw(VALUES):.6g}")
    lines += [f"HR1 h1 h2 {1e8 * draw(VALUES):.6g}", f"HC1 h2 {1e-10 * draw(VALUES):.6g}"]
    if draw(st.booleans()):
        lines += [f"HL1 h2 h3 {1e6 * draw(VALUES):.6g}", f"HR2 h3 0 {1e8 * draw(VALUES):.6g}"]
    source = draw(st.sampled_from(["none", "flow", "pressure"]))
    if source == "flow":
        lines.append(f"HQ1 h2 0 {1e-6 * draw(VALUES):.6g}")
    elif source == "pressure":
        lines += [f"HP1 p 0 {1e5 * draw(VALUES):.6g}", f"HR3 p h1 {1e8 * draw(VALUES):.6g}"]
    return "\n".join(lines) + "\n"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=plunger_networks(), analogy=st.sampled_from(ANALOGIES))
def test_random_plunger_networks_round_trip(text, analogy):
    original = parse_netlist(text)
    try:
        deck = hydraulic_analogue_text(original, analogy=analogy)
    except AnalysisError:  # the force-voltage deck refuses bridges (a dashpot-free chain)
        assume(False)
    back = read_back(parse_deck(deck), analogy=analogy).netlist
    outputs = ["p(h1)", "p(h2)", "q(HR1)", "f(HA1)", "f(K1)"]
    one, h_orig = _frequency_response(original, outputs)
    two, h_back = _frequency_response(back, outputs)
    assert one.inputs == two.inputs
    _same_poles(np.linalg.eigvals(np.asarray(one.A, float)),
                np.linalg.eigvals(np.asarray(two.A, float)))
    for s in POINTS[1:]:
        np.testing.assert_allclose(h_back[s], h_orig[s], rtol=1e-8,
                                   atol=1e-10 * np.abs(h_orig[s]).max())


SUBCKT = """* a rod of two segments as subcircuit instances, on a plunger
.subckt seg a b
M1 b 1
K1 a b 1000
D1 a b 2
.ends
F1 top 0 SIN(0 10 1)
M0 top 1
X1 top mid seg
X2 mid bot seg
HA1 bot 0 h 0 0.01
HR1 h c 1e9
HC1 c 1e-10
.end
"""


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_subcircuit_elements_named_by_path_read_back(analogy):
    # The writer names X1.M1's capacitor c_x1.m1; a netlist name has no '.', so X1_M1.
    original = parse_netlist(SUBCKT)
    text = hydraulic_analogue_text(original, analogy=analogy)
    assert "x1.m1 " in text
    back = read_back(parse_deck(text), analogy=analogy).netlist
    assert {"MX1_M1", "KX1_K1", "DX1_D1", "MX2_M1", "HA1", "F1"} <= \
        {e.name for e in back.elements}
    outputs = ["p(c)", "q(HR1)", "f(HA1)"]
    one, h_orig = _frequency_response(original, outputs)
    two, h_back = _frequency_response(back, outputs)
    _same_poles(np.linalg.eigvals(np.asarray(one.A, float)),
                np.linalg.eigvals(np.asarray(two.A, float)))
    for s in POINTS:
        np.testing.assert_allclose(h_back[s], h_orig[s], rtol=1e-9,
                                   atol=1e-10 * np.abs(h_orig[s]).max())


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_check_reads_a_valve_deck_with_no_plunger(analogy, tmp_path, capsys):
    deck = tmp_path / "r.cir"
    code, _, err = _cli(["analog", VALVES / "rectifier.net", "--analogy", analogy, "-o", deck],
                        capsys)
    assert code == 0, err
    code, out, err = _cli(["check", deck], capsys)
    assert code == 0, err
    assert "(no plungers); valve V1: VAM_V1 + VPO_V1 + S_V1; ideal" in out
    assert "(hydraulic). 3 elements (1 pressure source, 1 hydraulic resistance, 1 check " \
        "valve)" in out
