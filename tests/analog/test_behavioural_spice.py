"""``spice`` of the smooth kinds: behavioural (B-source) decks that ngspice runs, against the
smooth engine (issue 21)."""

from __future__ import annotations

import shutil

import pytest

from ve_circuits.analog.behavioural import behavioural_cross_check, behavioural_deck
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist

DUFFING = ("M1 a 1\nK1 a 0 poly=100,0,1e4\nD1 a 0 poly=0.3,0.5\nK2 a b 50\nM2 b 0.5\n"
           "D2 b 0 0.2\nF1 a 0 SIN(0 5 1.5)\n.ic x(K1)=0.1\n")


def test_the_deck_states_its_approximations_and_writes_the_laws_as_products():
    deck = behavioural_deck(parse_netlist(DUFFING), t_end=1.0, dt=0.01, outputs=["x(K1)"])
    assert "approximations:" in deck and "1e15 ohm leak" in deck
    assert "BK1 n_a 0 I={(100.0*(V(x_k1)) + 10000.0*(V(x_k1))*(V(x_k1))*(V(x_k1)))}" in deck
    assert "sgn(V(n_a,0))" in deck and "IC=0.1" in deck


@pytest.mark.skipif(shutil.which("ngspice") is None, reason="ngspice is not installed")
@pytest.mark.slow
def test_ngspice_runs_the_deck_and_matches_the_smooth_engine():
    """A Duffing mass with a quadratic-drag dashpot, coupled to a second mass: ngspice's
    trapezoidal integration of the B-source deck against Radau, to 1e-4 of each range."""
    agrees, report = behavioural_cross_check(parse_netlist(DUFFING), t_end=2.0, dt=0.001,
                                             outputs=["x(K1)", "v(a)", "v(b)"],
                                             tolerance=1e-4)
    assert agrees, report
    assert report.count("within") == 3


@pytest.mark.parametrize(("text", "error", "match"), [
    ("M1 a 1\nK1 a 0 table=0:0,1:10\n", NetlistError, "not written"),
    (".domain hydraulic\nQ1 a 0 1\nC1 a V=1e-3 p0=0\n", AnalysisError, "mechanical"),
    ("M1 a 1\nK1 a 0 poly=1\nV1 a 0 1\n", NetlistError, "not written"),
])
def test_what_the_deck_does_not_write_is_refused(text, error, match):
    with pytest.raises(error, match=match):
        behavioural_deck(parse_netlist(text), t_end=1.0, dt=0.01)
