"""The energy balance of the smooth kinds (``simulate --energy``, issue 21): each term
against a closed form worked out here, and the balance closing on networks of every kind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.smoothenergy import cumulative_integral, simulate_smooth_energy

ATM = 101325.0  # [Pa]


def test_the_three_point_rule_is_exact_for_quadratics_and_third_order():
    t = np.linspace(0.0, 2.0, 41)
    assert cumulative_integral(3 * t ** 2 - t + 1, t) == pytest.approx(t ** 3 - t ** 2 / 2 + t,
                                                                        abs=1e-13)
    errors = []
    for n in (161, 321):
        t = np.linspace(0.0, 2.0, n)
        errors.append(abs(cumulative_integral(np.sin(5 * t), t)[-1]
                          - (1 - math.cos(10)) / 5))
    assert errors[0] / errors[1] > 7  # halving the step: 8x for third order


def test_a_conservative_duffing_oscillator_keeps_its_energy_by_hand():
    """1 kg on f = 100 e + 1e4 e^3 released at 0.1 m: E = 100 e^2/2 + 1e4 e^4/4 = 0.75 J,
    shared between the mass and the spring at every time."""
    net = parse_netlist("M1 a 1\nK1 a 0 poly=100,0,1e4\n.ic x(K1)=0.1\n")
    r, e = simulate_smooth_energy(net, outputs=["x(K1)", "v(a)"], t_end=1.0, dt=1e-3)
    x, v = r["x(K1)"], r["v(a)"]
    assert e.stored["K1"] == pytest.approx(50 * x ** 2 + 2500 * x ** 4, abs=1e-15)
    assert e.stored["M1"] == pytest.approx(0.5 * v ** 2, abs=1e-15)
    assert e.stored["K1"] + e.stored["M1"] == pytest.approx(0.75, rel=1e-7)
    assert e.closes and not e.work and not e.dissipated


def test_quadratic_drag_dissipates_the_kinetic_energy_in_closed_form():
    """m v' = -c2 v|v| from v0: v = v0 / (1 + c2 v0 t / m); the dashpot has dissipated
    m (v0^2 - v^2) / 2."""
    m, c2, v0 = 2.0, 0.5, 3.0
    net = parse_netlist(f"M1 a {m}\nD1 a 0 poly=0,{c2}\n.ic v(a)={v0}\n")
    r, e = simulate_smooth_energy(net, outputs=["v(a)"], t_end=2.0, dt=1e-3)
    v = v0 / (1 + c2 * v0 * r.t / m)
    assert r["v(a)"] == pytest.approx(v, rel=1e-7)
    assert e.dissipated["D1"] == pytest.approx(m * (v0 ** 2 - v ** 2) / 2, rel=1e-7, abs=1e-9)
    assert e.relative < 1e-7


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_the_work_of_compressing_a_gas_chamber_in_closed_form(n):
    """A constant flow Q into a chamber (V0, P0 gauge): the work Q int p dt equals
    int_0^{Qt} p dw = P0a V0 ln(V0/V) - atm Q t (n = 1) or P0a V0^n (V^(1-n) - V0^(1-n)) /
    (n - 1) - atm Q t, V = V0 - Q t (hand integrals of the gas law)."""
    q, v0, p0 = 1e-4, 1e-3, 1e5
    net = parse_netlist(f".domain hydraulic\nQ1 a 0 {q}\nC1 a V={v0} p0={p0} n={n}\n")
    r, e = simulate_smooth_energy(net, outputs=["p(a)"], t_end=7.0, dt=1e-3)
    vol, pa = v0 - q * r.t, p0 + ATM
    if n == 1:
        expected = pa * v0 * np.log(v0 / vol) - ATM * q * r.t
    else:
        expected = pa * v0 ** n * (vol ** (1 - n) - v0 ** (1 - n)) / (n - 1) - ATM * q * r.t
    assert e.stored["C1"] == pytest.approx(expected, rel=1e-7, abs=1e-9)
    assert e.work["Q1"] == pytest.approx(expected, rel=1e-6, abs=1e-6)
    assert e.closes


def test_a_table_spring_beyond_its_last_point_stores_the_straight_ends_energy():
    """A collinear table 0:0, 0.1:10 is a 100 N/m spring everywhere (its ends straight): E
    = 50 e^2, also out at 0.15 m, past the table."""
    net = parse_netlist("M1 a 1\nK1 a 0 table=-0.1:-10,0:0,0.1:10\n.ic x(K1)=0.15\n")
    r, e = simulate_smooth_energy(net, outputs=["x(K1)"], t_end=1.0, dt=1e-3)
    assert e.stored["K1"] == pytest.approx(50 * r["x(K1)"] ** 2, rel=1e-9, abs=1e-15)
    assert e.stored["K1"][0] == pytest.approx(50 * 0.15 ** 2, rel=1e-12)


@pytest.mark.parametrize("text", [
    # a driven table spring and table dashpot, started beyond the table's end
    "M1 a 1\nK1 a 0 table=-0.2:-40,-0.1:-12,0:0,0.05:5,0.1:13,0.2:50\n"
    "D1 a 0 table=-1:-0.8,0:0,0.5:0.3,1:1\nF1 a 0 SIN(0 5 1.5)\n.ic x(K1)=0.25\n",
    # a velocity source through a linear spring onto a Duffing mass
    "M1 a 1\nK1 a 0 poly=100,0,1e4\nK2 a b 50\nV1 b 0 SIN(0 0.1 1)\nD2 a 0 0.3\n",
    # a gas shock absorber: plunger, oil compliance, orifice, adiabatic chamber
    "M1 top 10\nK1 top 0 1e3\nF1 top 0 SIN(0 200 2)\nHA1 top 0 h 0 1e-3\nHC2 h 1e-10\n"
    "HR1 h g quad=1e12\nHC1 g V=1e-4 p0=1e5 n=1.4\n",
    # flow and pressure sources, an inertance, a laminar resistance, an orifice, a chamber
    ".domain hydraulic\nQ1 a 0 SIN(0 1e-4 1)\nC2 a 1e-10\nL1 a b 1e6\nC3 b 1e-10\n"
    "R1 b c quad=1e12 lam=1e6\nC1 c V=1e-3 p0=1e5\nP1 d 0 PWL(0 0 0.01 1e5)\nR2 d c 1e9\n",
])
def test_the_balance_closes_on_every_kind(text):
    """To 1e-7 of the largest energy (2e-10 to 2e-9 seen, with the integrals on 4 steps in
    each output step); the PWL's corner at 10 ms puts a kink in its power, which the
    three-point rule straddles: 1.6e-6 there."""
    _, e = simulate_smooth_energy(parse_netlist(text), outputs=[], t_end=1.0, dt=1e-3)
    assert e.relative < (1e-5 if "PWL" in text else 1e-7), e.report()
    assert "closes to" in e.report()


def test_a_stiff_springs_balance_closes_on_the_default_grid_and_its_response_is_the_plain_run():
    """A 0.1 kg mass on ``f = 10 e + 1e7 e^3`` pushed by a PWL force over 2 s, on the
    default 1,000 steps: the balance's time integrals on the output grid alone left 6.4e-4
    of the largest energy (``simulate --energy`` said DOES NOT CLOSE and exited 1); on 4
    steps in each output step it closes (1.1e-5 seen).  The response given back is
    :func:`simulate_smooth`'s on the same grid, bit for bit (the integrator's steps do not
    follow the output times)."""
    net = parse_netlist("F1 a 0 PWL(0 0 0.5 10 1 0)\nM1 a 0.1\nK1 a 0 poly=10,0,1e7\n")
    r, e = simulate_smooth_energy(net, outputs=["x(a)", "v(a)"], t_end=2.0)
    assert e.closes and e.relative < 5e-5, e.report()
    plain = simulate_smooth(net, outputs=["x(a)", "v(a)"], t_end=2.0)
    np.testing.assert_array_equal(r.t, plain.t)
    np.testing.assert_array_equal(r.y, plain.y)


def test_a_kind_the_balance_does_not_cover_is_refused():
    net = parse_netlist("M1 a 1\nK1 a b poly=100,0,1e4\nB1 a b 0.1\nM2 b 1\n")
    with pytest.raises(AnalysisError, match="inerter B1 is not covered"):
        simulate_smooth_energy(net, t_end=0.1)


@pytest.mark.slow
def test_simulate_energy_reports_the_balance_and_exits_1_when_it_does_not_close(tmp_path, cli):
    net = tmp_path / "duffing.net"
    net.write_text("M1 a 1\nK1 a 0 poly=100,0,1e4\nD1 a 0 poly=0.5,2\n.ic x(K1)=0.1\n")
    r = cli("simulate", str(net), "--t-end", "2", "--dt", "1e-3", "--energy")
    assert r.returncode == 0, r.stderr
    assert "dissipated in D1" in r.stderr and "balance closes to" in r.stderr
    r = cli("simulate", str(net), "--t-end", "2", "--dt", "0.1", "--energy")  # too coarse
    assert r.returncode == 1 and "DOES NOT CLOSE" in r.stderr and "--dt" in r.stderr
    assert r.stdout.startswith("t,")  # the response is still written, flagged
