"""A netlist's ``.ic`` start in its SPICE deck (``IC=`` on the analogue's stores).

Until the sixteenth session every deck started from rest (``.tran ... uic`` with
``.ic v(node)=0``) whatever the netlist's ``.ic`` lines said: ngspice then ran another
motion than ``simulate``, and the cross-check of a spring released from a stretch failed
by the whole motion (a deviation of 100 % of the peak), said nowhere.  ngspice is the
independent reference; the starts are checked against the ``.ic`` values themselves.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.analog.spice import cross_check, find_ngspice, spice_deck, start_values
from ve_circuits.netlist.parser import parse_netlist

BOTH = ["force-voltage", "force-current"]
NGSPICE = find_ngspice()
needs_ngspice = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")

#: two masses, a spring to the frame stretched 0.01 m, both masses moving at t = 0
TWO = ("M1 a 0 1\nM2 b 0 2\nK1 a 0 100\nK2 a b 50\nD1 a b 1\nF1 b 0 1\n"
       ".ic x(K1)=0.01 v(b)=0.3 v(a)=-0.2\n")
#: K2 in parallel with K1: the assembly keeps K1's force, K2's is an output
PARALLEL = "M1 a 0 1\nK1 a 0 100\nK2 a 0 50\nD1 a 0 2\n.ic x(K2)=0.01 v(a)=0.5\n"


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
@pytest.mark.parametrize("text", [TWO, PARALLEL], ids=["two masses", "parallel springs"])
def test_ngspice_runs_the_deck_from_the_netlists_start(analogy, text):
    net = parse_netlist(text)
    outs = ["x(a)", "v(a)", "f(K1)", "f(K2)"]
    check = cross_check(net, analogy=analogy, t_end=1.0, dt=0.001, outputs=outs)
    # ngspice's first sample, at t0 ~ 1e-4 s: the .ic values moved on by their velocity
    # (x(a) = x0 + v0 t0 to t0^2 |a| / 2, a few 1e-8 m here)
    t0 = float(check.result.t[0])
    first = dict(zip(outs, check.result.y[0].tolist(), strict=True))
    v0 = -0.2 if text is TWO else 0.5
    assert first["x(a)"] == pytest.approx(0.01 + v0 * t0, abs=1e-7)
    assert first["v(a)"] == pytest.approx(v0, rel=1e-2)
    assert first["f(K1)"] == pytest.approx(100 * (0.01 + v0 * t0), abs=1e-5)
    if text is PARALLEL:  # K2 parallel: 50 N/m at the same stretch
        assert first["f(K2)"] == pytest.approx(50 * (0.01 + v0 * t0), abs=1e-5)
    for out, dev, peak in zip(outs, check.deviation, check.peak, strict=True):
        assert dev <= 1e-4 * peak, (out, dev / peak)


@pytest.mark.parametrize("analogy", BOTH)
def test_the_stores_start_values_are_the_ic_read_through_the_analogue(analogy):
    """Hand algebra: FV, a mass's inductor carries its velocity and a spring's capacitor
    its force; FC, a mass's capacitor its velocity and a spring's inductor its force."""
    net = parse_netlist(PARALLEL)
    got = start_values(net, electrical_analogue(net, analogy=analogy))
    mass, k1, k2 = (("LM1", "CK1", "CK2") if analogy == "force-voltage" else
                    ("CM1", "LK1", "LK2"))
    assert {name: round(abs(v), 12) for name, v in got.items()} == {mass: 0.5, k1: 1.0,
                                                                    k2: 0.5}
    deck = spice_deck(net, analogy=analogy, t_end=1.0, dt=0.01, outputs=["x(a)"]).text
    assert "IC=" in deck and "The netlist's .ic start" in deck


def test_a_deck_from_rest_is_written_as_before():
    net = parse_netlist(PARALLEL.replace(".ic x(K2)=0.01 v(a)=0.5\n", ""))
    assert start_values(net, electrical_analogue(net, analogy="force-voltage")) == {}
    deck = spice_deck(net, analogy="force-voltage", t_end=1.0, dt=0.01, outputs=["x(a)"])
    assert "IC=" not in deck.text and "starts all capacitor voltages" in deck.text


#: a compliance at 3 Pa behind a check valve, an inertance L1 carrying 0.7 m^3/s out of it
HYDRAULIC = (".domain hydraulic\nP1 a 0 SIN(0 10 1)\nV1 a b Ron=1\nC1 b 0 0.5\nR1 b 0 4\n"
             "L1 b c 0.3\nR3 c 0 2\n.ic p(b)=3 q(L1)=0.7\n")


@needs_ngspice
def test_a_hydraulic_deck_starts_from_the_ic_and_ngspice_follows():
    from ve_circuits.analog.hydraulic import hydraulic_cross_check

    check = hydraulic_cross_check(parse_netlist(HYDRAULIC), t_end=1.0, dt=0.001,
                                  outputs=["p(b)", "q(L1)"])
    assert "c_c1 b 0 0.5 IC=3" in check.deck.text and "IC=0.7" in check.deck.text
    assert max(check.relative()) < 1e-4, check.relative()


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_a_plunger_deck_starts_the_mass_where_the_ic_puts_it(analogy):
    """A mass on a spring driving a plunger into a compliance, released from a 0.01 m
    stretch at 0.2 m/s: the first samples are x = 0.01 + 0.2 t (its displacement, the
    deck's integral of its velocity, offset by its start), v = 0.2 m/s and f(K1) = 1 N,
    in force-current and in the mechanical part's dual (force-voltage)."""
    from ve_circuits.analog.hydraulic import hydraulic_deck, run_hydraulic_deck

    net = parse_netlist("M1 top 2\nK1 top 0 100\nHA1 top 0 h 0 0.01\nHC1 h 0 1e-9\n"
                        "HR1 h 0 1e9\n.ic x(K1)=0.01 v(top)=0.2\n")
    deck = hydraulic_deck(net, t_end=1e-3, dt=1e-5, outputs=["x(top)", "v(top)", "f(K1)"],
                          analogy=analogy)
    t, y = run_hydraulic_deck(deck)
    early = t < 2e-4
    assert early.sum() >= 3
    assert np.max(np.abs(y[early, 0] - (0.01 + 0.2 * t[early]))) < 1e-6
    assert y[0, 1] == pytest.approx(0.2, rel=1e-4)
    assert y[0, 2] == pytest.approx(1.0, rel=1e-4)


def test_the_analogue_text_says_it_does_not_carry_the_ic(cli, tmp_path):
    """``analog`` writes the circuit, which runs from rest: it says so of the .ic lines
    (before: dropped without a word), and what the deck does with them."""
    path = tmp_path / "k.net"
    path.write_text(PARALLEL)
    done = cli("analog", str(path), "--analogy", "force-voltage")
    assert done.returncode == 0, done.stderr
    text = " ".join(line.lstrip("* ") for line in done.stdout.splitlines())
    assert "The netlist's .ic (x(K2)=0.01 v(a)=0.5) is not carried into this text" in text
    assert "writes it as IC= on the inductors and capacitors" in text
    hyd = tmp_path / "v.net"
    hyd.write_text(HYDRAULIC)
    done = cli("analog", str(hyd), "--analogy", "force-voltage")
    assert done.returncode == 0, done.stderr
    assert "The netlist's .ic (p(b)=3 q(L1)=0.7) is not carried" in " ".join(
        done.stdout.split())


def test_the_spice_help_says_the_deck_starts_from_the_ic_and_the_deck_does(cli, tmp_path):
    """``spice --help`` said ".tran with initial conditions at rest" after the deck had
    started carrying the .ic (sixteenth session): the help now says what the deck does,
    and the deck written for a netlist with .ic lines has the IC= it names."""
    done = cli("spice", "--help")
    assert done.returncode == 0
    text = " ".join(done.stdout.split())
    assert "at rest, and a .control" not in text
    assert ".tran from the netlist's .ic start (IC= on every inductor and capacitor; at rest " \
        "without .ic lines)" in text
    path = tmp_path / "k.net"
    path.write_text(PARALLEL)
    deck = cli("spice", str(path), "--analogy", "force-current", "--t-end", "0.1",
               "--dt", "1e-3")
    assert deck.returncode == 0, deck.stderr
    assert any(" IC=" in line and not line.startswith("*") for line in deck.stdout.splitlines())
