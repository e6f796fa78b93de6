"""``spice`` of the smooth kinds and of friction: behavioural (B-source) decks that ngspice
runs, against the smooth engine and the exact-event engine (issue 21)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ve_circuits.analog.behavioural import (
    behavioural_cross_check,
    behavioural_deck,
    needs_behavioural_deck,
)
from ve_circuits.analog.spice import find_ngspice
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist

NETLISTS = Path(__file__).resolve().parents[2] / "netlists"

NGSPICE = find_ngspice()
needs_ngspice = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")


def _require() -> None:
    if NGSPICE is None:  # only reached with REQUIRE_NGSPICE=1
        pytest.fail("REQUIRE_NGSPICE=1 but ngspice is not on PATH")


DUFFING = ("M1 a 1\nK1 a 0 poly=100,0,1e4\nD1 a 0 poly=0.3,0.5\nK2 a b 50\nM2 b 0.5\n"
           "D2 b 0 0.2\nF1 a 0 SIN(0 5 1.5)\n.ic x(K1)=0.1\n")
# A hardening table spring and a table dashpot (neither a polynomial), driven.
TABLE = ("M1 a 1\nK1 a 0 table=-0.2:-40,-0.1:-12,0:0,0.05:5,0.1:13,0.2:50\n"
         "D1 a 0 table=-1:-0.8,0:0,0.5:0.3,1:1\nF1 a 0 SIN(0 5 1.5)\n.ic x(K1)=0.1\n")
# A gas shock absorber: a mass on a spring pushes a plunger; the oil (a small linear
# compliance) goes through a turbulent orifice into an adiabatic gas chamber.
SHOCK = (NETLISTS / "nonlinear" / "gas_shock_absorber.net").read_text(encoding="utf-8")
# The Coulomb-damped oscillator: 1 kg, 100 N/m, 1 N of friction, released 0.105 m out:
# swings to 0.105 - 0.02 j (j = 1..5), then sticks at -0.005 m (0.5 N < 1 N).
COULOMB = (NETLISTS / "nonlinear" / "coulomb_oscillator.net").read_text(encoding="utf-8")


def test_the_deck_states_its_approximations_and_writes_the_laws_as_products():
    deck = behavioural_deck(parse_netlist(DUFFING), t_end=1.0, dt=0.01,
                            outputs=["x(K1)"]).text
    assert "approximations:" in deck and "1e15 ohm leak" in deck
    assert "BK1 n_a 0 I={(100.0*(V(x_k1)) + 10000.0*(V(x_k1))*(V(x_k1))*(V(x_k1)))}" in deck
    assert "sgn(V(n_a,0))" in deck and "IC=0.1" in deck


def test_friction_is_smoothed_and_the_deck_says_so_with_v_eps():
    deck = behavioural_deck(parse_netlist(COULOMB), t_end=1.0, dt=0.01, v_eps=2e-4)
    assert "BY1 n_a 0 I={(1.0*tanh((V(n_a,0))/0.0002))}" in deck.text
    said = [line for line in deck.text.splitlines() if "smoothed" in line]
    assert said and said[0].startswith("*") and "v_eps = 0.0002 m/s" in said[0]
    assert "does not stick" in said[0]
    assert any("v_eps = 0.0002" in n for n in deck.notes)
    assert needs_behavioural_deck(parse_netlist(COULOMB))


def test_an_orifice_with_no_laminar_part_gets_one_and_the_deck_says_how_large():
    net = parse_netlist(".domain hydraulic\nP1 a 0 1e5\nR1 a b quad=1e12\nC1 b 1e-10\n")
    deck = behavioural_deck(net, t_end=0.01, dt=1e-4, dp_eps=1e-6)
    # 2 sqrt(k dp_eps) = 2 sqrt(1e12 * 1e-6) = 2000 Pa*s/m^3
    assert any("lam = 2e+03 Pa*s/m^3" in n for n in deck.notes)
    assert "(2000.0 + sqrt(4000000.0 + 4000000000000.0*abs(V(n_a,n_b))))" in deck.text
    laminar = parse_netlist(".domain hydraulic\nP1 a 0 1e5\nR1 a b quad=1e12 lam=1e8\n"
                            "C1 b 1e-10\n")
    assert not any("laminar" in n for n in behavioural_deck(laminar, t_end=0.01,
                                                            dt=1e-4).notes)


@pytest.mark.parametrize(("text", "error", "match"), [
    ("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=2 Fk=1\n", NetlistError, "holds no force above Fk"),
    ("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\nB1 a 0 0.1\n", NetlistError, "not written"),
    (".domain hydraulic\nQ1 a 0 1\nC1 a V=1e-3 p0=0\nV1 a 0\n", NetlistError, "not written"),
    ("M1 a 1\nK1 a 0 poly=1\nB1 a 0 1\n", NetlistError, "not written"),
    ("M1 a 1\nK1 a 0 poly=1\nS1 a 0 1\n", NetlistError, "not written"),
    ("M1 a 1\nK1 a 0 poly=1\n.ic v(K1)=1\n", AnalysisError, "takes x\\(K\\) or f\\(K\\)"),
])
def test_what_the_deck_does_not_write_is_refused(text, error, match):
    with pytest.raises(error, match=match):
        behavioural_deck(parse_netlist(text), t_end=1.0, dt=0.01)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"outputs": ["i(a)"]}, "writes v\\(node\\)"), ({"v_eps": 0.0}, "v_eps"),
    ({"dp_eps": float("nan")}, "dp_eps"), ({"dt": 2.0}, "need 0 < dt"),
])
def test_bad_outputs_steps_and_smoothing_are_refused(kwargs, match):
    args = {"t_end": 1.0, "dt": 0.01, **kwargs}
    with pytest.raises(AnalysisError, match=match):
        behavioural_deck(parse_netlist(COULOMB), **args)


def test_an_electrical_netlist_is_refused():
    with pytest.raises(AnalysisError, match="mechanical and hydraulic"):
        behavioural_deck(parse_netlist(".domain electrical\nR1 a 0 1\nV1 a 0 1\n"),
                         t_end=1.0, dt=0.01)


# -- ngspice against the engines ---------------------------------------------------------


@needs_ngspice
@pytest.mark.slow
def test_ngspice_runs_the_polynomial_deck_and_matches_the_smooth_engine():
    """A Duffing mass with a quadratic-drag dashpot, coupled to a second mass: ngspice's
    trapezoidal integration of the B-source deck against Radau, to 1e-4 of each range."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(DUFFING), t_end=2.0, dt=0.001,
                                             outputs=["x(K1)", "v(a)", "v(b)"],
                                             tolerance=1e-4)
    assert agrees, report
    assert report.count("within") == 3


@needs_ngspice
@pytest.mark.slow
def test_ngspice_runs_the_table_deck_and_matches_the_smooth_engine():
    """Tables written as the engine's PCHIP cubics: the stretch, the velocity and the
    table dashpot's force agree to 1e-4 of their range (6e-7 seen)."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(TABLE), t_end=1.0, dt=0.001,
                                             outputs=["x(K1)", "v(a)", "f(D1)"],
                                             tolerance=1e-4)
    assert agrees, report


@needs_ngspice
@pytest.mark.slow
def test_ngspice_runs_the_gas_shock_absorber_and_matches_the_smooth_engine():
    """A plunger, a turbulent orifice and an adiabatic gas chamber in one mechanical netlist.
    The motion and the pressure agree to 1e-5 of their range (2e-6 seen); the orifice's flow,
    whose slope is infinite where it reverses, to 3e-4 (1.2e-4 seen, at 1e-3 s steps)."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(SHOCK), t_end=0.5, dt=0.001,
                                             outputs=["v(top)", "p(h)"], tolerance=1e-5)
    assert agrees, report
    agrees, report = behavioural_cross_check(parse_netlist(SHOCK), t_end=0.5, dt=0.001,
                                             outputs=["q(HC1)", "q(HR1)"], tolerance=3e-4)
    assert agrees, report and "lam = 2e+03" in report


@needs_ngspice
def test_ngspice_smoothed_friction_matches_the_exact_events_while_it_slides():
    """Over the five swings (sliding; it sticks at t = 6 pi / 10 = 1.885 s), the tanh
    friction with v_eps = 1e-4 m/s agrees with the exact-event engine to 1e-4 of the range."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(COULOMB), t_end=1.8, dt=0.001,
                                             outputs=["f(K1)", "v(a)"], tolerance=1e-4,
                                             v_eps=1e-4)
    assert agrees, report
    assert "smoothed" in report and "v_eps = 0.0001 m/s" in report


@needs_ngspice
@pytest.mark.parametrize(("name", "bound"), [
    ("nonlinear/coulomb_oscillator.net", 1e-4),
    pytest.param("msl/brake.net", 1e-5, marks=pytest.mark.slow),
    pytest.param("msl/brake_onset.net", 1e-5, marks=pytest.mark.slow),
    pytest.param("nonlinear/pressed_ramp.net", 1e-5, marks=pytest.mark.slow),
    pytest.param("msl/elastogap.net", 2e-4, marks=pytest.mark.slow),
])
def test_the_shipped_friction_and_stop_netlists_agree_with_ngspice_as_the_user_runs_them(
        name, bound):
    """With the defaults, through the stick phases too: every output (each friction's
    and stop's force, each node's velocity) within ``bound`` of its range (seen: 1.2e-5,
    ~1e-26, 1.3e-6, 1.7e-7, 7.1e-5).  Before, v_eps = 1e-4 m/s left the Coulomb
    oscillator's force 5.2e-2 off after it stuck (its creep), the brake onset's 3.4e-3;
    and the brake's one sample at its stick instant (t = 1 s, where the exact force jumps)
    counted 55 %: samples within dt/10 of an event are now left out, and counted."""
    _require()
    net = parse_netlist((NETLISTS / name).read_text(encoding="utf-8"))
    agrees, report = behavioural_cross_check(net, t_end=2.0, dt=0.001, tolerance=bound)
    assert agrees, report
    assert "v_eps = 1e-06 m/s" in report or "friction" not in report
    if name == "msl/brake.net":
        assert "1 within 0.0001 s of an event" in report


@needs_ngspice
@pytest.mark.parametrize(("text", "outputs"), [
    # a velocity source (a voltage source) shaking a Duffing spring and a drag dashpot
    ("V1 a 0 SIN(0 0.5 1)\nK1 a b poly=100,0,1e4\nM1 b 1\nD1 b 0 poly=0.2,0.3\n",
     ["x(K1)", "v(b)", "f(D1)"]),
    # a PULSE force and an initial velocity (.ic v(a): the mass capacitor's IC=)
    ("M1 a 1\nK1 a 0 poly=100,0,1e4\nF1 a 0 PULSE(0 5 0.1 0.01 0.01 0.3 1)\nD1 a 0 0.3\n"
     ".ic v(a)=0.2\n", ["x(K1)", "v(a)"]),
    # a plunger into a linear resistance and a gas chamber, fed through an orifice from a
    # pressure source (HP, HR: hydraulic letters in a mechanical netlist)
    ("M1 top 10\nF1 top 0 SIN(0 100 1)\nHA1 top 0 h 0 1e-3\nHC2 h 1e-10\nHR2 h g 1e9\n"
     "HC1 g V=1e-4 p0=0 n=1.4\nHP1 s 0 1e5\nHR3 s g quad=1e13\n",
     ["v(top)", "p(g)", "q(HR3)"]),
])
def test_the_other_sources_and_hydraulic_letters_agree_with_the_smooth_engine(text, outputs):
    """Each within 1e-5 of its range (6e-7 to 4e-6 seen)."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(text), t_end=1.0, dt=0.001,
                                             outputs=outputs, tolerance=1e-5)
    assert agrees, report


@needs_ngspice
@pytest.mark.parametrize(("text", "outputs", "tolerance"), [
    # an undamped two-sided stop with friction: the contact force is continuous
    ("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\nG1 a 0 k=1e4 gap=0.03 sides=2\n.ic x(K1)=0.1\n",
     ["f(K1)", "v(a)"], 1e-4),
    # a mass dropped 5 cm onto a damped stop: the damping force jumps to d v at impact
    ("M1 a 1\nF1 a 0 -9.81\nG1 a 0 k=1e4 d=20 gap=0.05\n", ["x(G1)", "v(a)"], 1e-2),
])
def test_a_stop_is_its_law_exactly_with_the_contacts_where_ngspice_steps(text, outputs,
                                                                         tolerance):
    """The stop's B-source is the event engine's law (it pushes only); ngspice does not
    locate the contacts, its step control resolves them: 8.4e-5 of the range seen where the
    force is continuous (5.5e-5 with v_eps = 1e-4 m/s), 2.4e-3 where contact damping makes
    it jump at impact."""
    _require()
    agrees, report = behavioural_cross_check(parse_netlist(text), t_end=1.0, dt=0.001,
                                             outputs=outputs, tolerance=tolerance)
    assert agrees, report
    assert "contact instants are not located" in report
