"""The B-source laws in ngspice against closed forms (issue 21): ngspice evaluates the
expressions ve_circuits writes, and integrates the decks; the expected values are
worked out here by hand (or by scipy's own PCHIP for a table), not by ve_circuits."""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.analog.behavioural import behavioural_deck
from ve_circuits.analog.bsource import (
    gas_expression,
    orifice_expression,
    orifice_regularisation,
    table_expression,
    wrap,
)
from ve_circuits.analog.spice import find_ngspice
from ve_circuits.netlist.parser import parse_netlist

NGSPICE = find_ngspice()
pytestmark = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")
ATM = 101325.0  # [Pa] one standard atmosphere


def _ngspice(text: str, folder: Path, data: str = "out.data") -> np.ndarray:
    if NGSPICE is None:  # only reached with REQUIRE_NGSPICE=1
        pytest.fail("REQUIRE_NGSPICE=1 but ngspice is not on PATH")
    (folder / "deck.cir").write_text(text)
    done = subprocess.run([NGSPICE, "-b", "deck.cir"], cwd=folder, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0 and (folder / data).exists(), done.stdout + done.stderr
    return np.loadtxt(folder / data, ndmin=2)


def _sweep(expression: str, start: float, stop: float, step: float, folder: Path):
    """ngspice's value of ``expression`` of ``V(in)`` over a DC sweep of ``V(in)``."""
    card = "\n".join(wrap(f"B1 out 0 V={{{expression}}}"))
    text = (f"* sweep\nV1 in 0 0\n{card}\nR1 out 0 1\n"
            ".options reltol=1e-12 abstol=1e-15 vntol=1e-15\n.control\n"
            f"dc V1 {start!r} {stop!r} {step!r}\nset numdgt=15\nwrdata out.data V(out)\n"
            "quit\n.endc\n.end\n")
    data = _ngspice(text, folder)
    return data[:, 0], data[:, 1]


def test_a_table_is_the_engines_monotone_cubic_straight_beyond_its_ends(tmp_path):
    from scipy.interpolate import PchipInterpolator

    pts = [(-0.2, -40.0), (-0.1, -12.0), (0.0, 0.0), (0.05, 5.0), (0.1, 13.0), (0.2, 50.0)]
    x, y = _sweep(table_expression(pts, "V(in)"), -0.3, 0.3, 0.0005, tmp_path)
    xs, fs = np.array(pts).T
    pchip = PchipInterpolator(xs, fs)
    inside = (x >= xs[0]) & (x <= xs[-1])
    expected = np.where(inside, pchip(np.clip(x, xs[0], xs[-1])), np.where(
        x < xs[0], fs[0] + pchip(xs[0], 1) * (x - xs[0]),
        fs[-1] + pchip(xs[-1], 1) * (x - xs[-1])))
    assert np.max(np.abs(y - expected)) <= 1e-9 * np.ptp(fs)
    at_points = np.interp(xs, x, y)  # the sweep's grid holds every table point
    assert at_points == pytest.approx(fs, abs=1e-9)
    assert np.all(np.diff(y) > 0)  # monotone, as the table


def test_a_long_table_is_a_shallow_tree_that_ngspice_reads(tmp_path):
    from scipy.interpolate import PchipInterpolator

    xs = np.linspace(-1.0, 1.0, 1001)
    fs = xs + xs ** 3
    expression = table_expression(list(zip(xs, fs, strict=True)), "V(in)")
    depth, deepest = 0, 0
    for ch in expression:
        depth += ch == "("
        depth -= ch == ")"
        deepest = max(deepest, depth)
    assert deepest < 40  # a balanced tree of ternaries: about log2(1001) levels of choice
    x, y = _sweep(expression, -0.999, 0.999, 0.0037, tmp_path)
    assert np.max(np.abs(y - PchipInterpolator(xs, fs)(x))) <= 1e-9


def test_the_orifice_flow_solves_its_law_in_ngspice(tmp_path):
    """With a laminar part the written flow solves dp = lam Q + k Q|Q| (closed form); with
    none, the added part keeps the flow within sqrt(dp_eps/|dp|) of sqrt(|dp|/k)."""
    k, lam = 1e12, 1e8
    dp, q = _sweep(orifice_expression(k, lam, "V(in)"), -2e5, 2e5, 1e3, tmp_path)
    assert lam * q + k * q * np.abs(q) == pytest.approx(dp, rel=1e-10, abs=1e-6)
    used = orifice_regularisation(k, 0.0, dp_eps=1e-6)
    dp, q = _sweep(orifice_expression(k, used, "V(in)"), -2e5, 2e5, 1e3, tmp_path)
    far = np.abs(dp) >= 1.0
    pure = np.sign(dp[far]) * np.sqrt(np.abs(dp[far]) / k)
    assert np.all(np.abs(q[far] / pure - 1) <= np.sqrt(1e-6 / np.abs(dp[far])))
    assert q[np.argmin(np.abs(dp))] == 0.0


def test_the_gas_law_holds_pv_n_in_ngspice(tmp_path):
    volume, p0, n = 1e-3, 2e5, 1.4
    w, p = _sweep(gas_expression(volume, p0, n, "V(in)"), 0.0, 0.9e-3, 1e-5, tmp_path)
    invariant = (p + ATM) * (volume - w) ** n
    assert invariant == pytest.approx((p0 + ATM) * volume ** n, rel=1e-12)


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_a_gas_chamber_filled_at_a_constant_flow_keeps_pv_n(n, tmp_path):
    """Isothermal and adiabatic compression in the deck: the chamber takes in Q t, so
    (p + atm)(V0 - Q t)^n stays (P0 + atm) V0^n (to 1e-9) while the pressure rises 3- or
    4-fold."""
    net = parse_netlist(f".domain hydraulic\nQ1 a 0 1e-4\nC1 a V=1e-3 p0=1e5 n={n}\n")
    deck = behavioural_deck(net, t_end=7.0, dt=0.01, outputs=["p(a)", "q(C1)"], reltol=1e-10)
    data = _ngspice(deck.text, tmp_path, deck.data_file)
    t, p, q = data[:, 0], data[:, 1], data[:, 3]
    assert q == pytest.approx(1e-4, rel=1e-9)
    invariant = (p + ATM) * (1e-3 - 1e-4 * t) ** n
    assert invariant == pytest.approx((1e5 + ATM) * 1e-3 ** n, rel=1e-9)
    assert p[-1] > 3 * 1e5


def test_an_orifice_draining_a_pressure_step_into_a_compliance(tmp_path):
    """P through a turbulent orifice into C: C p' = sqrt((P - p)/K), so sqrt(P - p) =
    sqrt(P) - t / (2 C sqrt(K)) until t* = 2 C sqrt(K P) (here 63 ms); ngspice to 1e-5 of
    P over the first 80 % of it (the added laminar part matters only near dp = 0)."""
    big_p, k, c = 1e5, 1e12, 1e-10
    net = parse_netlist(f".domain hydraulic\nP1 a 0 {big_p}\nR1 a b quad={k}\nC1 b {c}\n")
    t_star = 2 * c * math.sqrt(k * big_p)
    deck = behavioural_deck(net, t_end=0.8 * t_star, dt=1e-5, outputs=["p(b)"])
    data = _ngspice(deck.text, tmp_path, deck.data_file)
    t, p = data[:, 0], data[:, 1]
    expected = big_p - (math.sqrt(big_p) - t / (2 * c * math.sqrt(k))) ** 2
    assert np.max(np.abs(p - expected)) <= 1e-5 * big_p


def test_a_table_spring_under_a_force_settles_at_the_tables_stretch(tmp_path):
    """A heavily damped mass on a table spring, pushed by 13 N: it settles where the table
    gives 13 N, 0.1 m (a table point: no interpolation in the expected value)."""
    net = parse_netlist("M1 a 1\nK1 a 0 table=0:0,0.05:5,0.1:13,0.2:50\nD1 a 0 60\n"
                        "F1 a 0 13\n")
    deck = behavioural_deck(net, t_end=20.0, dt=0.01, outputs=["x(K1)"])
    data = _ngspice(deck.text, tmp_path, deck.data_file)
    assert data[-1, 1] == pytest.approx(0.1, abs=1e-7)


def test_smoothed_coulomb_friction_amplitudes_and_its_stated_creep(tmp_path):
    """1 kg, 100 N/m, Fk = 1 N, from 0.105 m: each half swing ends 2 Fk/k = 0.02 m nearer
    (at t = j pi/10), the closed form of Coulomb damping, to 2e-5 m with v_eps = 1e-4 m/s.
    After the last swing (at -0.005 m, 0.5 N: the exact law sticks) the deck creeps, as it
    says, at w = v_eps atanh(-k x / Fk); that ODE is integrated here on its own."""
    from scipy.integrate import solve_ivp

    net = parse_netlist("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\n.ic x(K1)=0.105\n")
    v_eps = 1e-4
    deck = behavioural_deck(net, t_end=10.0, dt=5e-3, outputs=["x(K1)", "v(a)"],
                            v_eps=v_eps)
    assert any("atanh" in n for n in deck.notes)
    data = _ngspice(deck.text, tmp_path, deck.data_file)
    t, x, v = data[:, 0], data[:, 1], data[:, 3]
    for j in range(1, 6):
        near = np.abs(t - j * math.pi / 10) < 0.01
        assert np.max(np.abs(x[near])) == pytest.approx(0.105 - 0.02 * j, abs=2e-5)
    start = 6 * math.pi / 10 + 0.5  # after the last swing and its settling
    x0 = float(np.interp(start, t, x))
    creep = solve_ivp(lambda _, y: [v_eps * math.atanh(-100 * y[0] / 1.0)], (start, 10.0),
                      [x0], rtol=1e-10, atol=1e-14, dense_output=True)
    late = t >= start
    assert np.max(np.abs(x[late] - creep.sol(t[late])[0])) <= 1e-3 * abs(x0)
    assert x[-1] - x0 > 3e-4  # it crept (about 4.5e-4 m of its 5e-3 m in 8 s)
    assert np.all(np.abs(v[late]) < 2 * v_eps)
