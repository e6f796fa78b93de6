"""``simulate --periodic`` of the smooth kinds (issue 21): shooting, against the exact LTI
periodic state in the linear limit and against a long transient, and its refusals."""

from __future__ import annotations

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.smoothenergy import simulate_smooth_energy
from ve_circuits.timedomain.smoothperiodic import periodic_smooth
from ve_circuits.timedomain.timeresponse import periodic_response

# 1 kg on 4 N/m (hardened by 40 e^3), 1 N*s/m, driven at 0.25 Hz: the Floquet multiplier of
# the linear part is exp(-c T / 2m) = exp(-2) = 0.135.
DRIVEN = "M1 a 1\nK1 a 0 poly=4,0,40\nD1 a 0 1\nF1 a 0 SIN(0 1 0.25)\n"


@pytest.mark.slow
def test_the_linear_limit_is_the_exact_periodic_state():
    """``poly=4`` is a linear spring: the shooting state equals the LTI engine's exact
    periodic response ((I - e^{AT}) x0 = x_zs(T)) to 1e-8 of the range."""
    smooth = periodic_smooth(parse_netlist(DRIVEN.replace("poly=4,0,40", "poly=4")),
                             outputs=["v(a)", "f(K1)"], period=4.0, dt=0.02)
    exact = periodic_response(parse_netlist(DRIVEN.replace("poly=4,0,40", "4")),
                              outputs=["v(a)", "f(K1)"], period=4.0, dt=0.02)
    assert np.allclose(smooth.t, exact.t)
    rel = np.abs(smooth.y - exact.y).max(axis=0) / np.ptp(exact.y, axis=0)
    assert np.all(rel < 1e-8), rel
    assert "shooting" in smooth.engine and "0.135" in smooth.engine


@pytest.mark.slow
def test_the_hardening_spring_cycle_is_where_a_long_transient_ends():
    """With 2 N*s/m, 7 periods from rest decay the start by about exp(-4)^7 = 7e-13: the
    last period of that transient is the periodic state, to 1e-8 of the range; over the
    cycle the work of the force equals the dashpot's loss and the stored energy returns."""
    net = parse_netlist(DRIVEN.replace("D1 a 0 1", "D1 a 0 2"))
    cycle = periodic_smooth(net, outputs=["x(K1)", "v(a)"], period=4.0, dt=0.02)
    long = simulate_smooth(net, outputs=["x(K1)", "v(a)"], t_end=28.0, dt=0.02)
    rel = np.abs(long.y[-cycle.t.size:] - cycle.y).max(axis=0) / np.ptp(cycle.y, axis=0)
    assert np.all(rel < 1e-8), rel
    _, e = simulate_smooth_energy(net, outputs=[], t_end=4.0, dt=0.02, z0=cycle.z[0])
    assert e.work["F1"][-1] == pytest.approx(e.dissipated["D1"][-1], rel=1e-6)
    assert abs(e.stored["K1"][-1] - e.stored["K1"][0]) < 1e-9 * e.work["F1"][-1]


@pytest.mark.parametrize(("text", "period", "match"), [
    # no damping: a periodic solution exists but nothing settles onto it
    ("M1 a 1\nK1 a 0 poly=4,0,40\nF1 a 0 SIN(0 1 0.25)\n", 4.0, "Floquet multiplier"),
    # a sine of 0.25 Hz does not repeat every 3 s
    (DRIVEN, 3.0, "does not repeat with the period 3 s"),
])
@pytest.mark.slow
def test_no_steady_state_is_refused_with_the_reason(text, period, match):
    with pytest.raises(AnalysisError, match=match):
        periodic_smooth(parse_netlist(text), outputs=["v(a)"], period=period, dt=0.04)


def test_a_gas_chamber_and_leak_cycle_repeats():
    """A pulsing flow into a gas chamber drained by a laminar leak (one state): the state
    returns after the period, and a second period from it is the same cycle."""
    net = parse_netlist(".domain hydraulic\nQ1 a 0 SIN(1e-5 1e-5 1)\nC1 a V=1e-3 p0=0\n"
                        "R1 a 0 1e9\n")
    cycle = periodic_smooth(net, outputs=["p(a)"], period=1.0, dt=0.01)
    again = simulate_smooth(net, outputs=["p(a)"], t_end=1.0, dt=0.01, z0=cycle.z[-1])
    assert np.max(np.abs(again.y - cycle.y)) < 1e-9 * np.ptp(cycle.y)
    # the leak carries the mean inflow 1e-5 m^3/s: the mean pressure is near 1e-5 * 1e9 Pa
    assert np.mean(cycle.y[:-1]) == pytest.approx(1e4, rel=0.05)


@pytest.mark.slow
def test_simulate_periodic_with_energy_and_its_refusals(tmp_path, cli):
    net = tmp_path / "gas.net"
    net.write_text(".domain hydraulic\nQ1 a 0 SIN(1e-5 1e-5 1)\nC1 a V=1e-3 p0=0\n"
                   "R1 a 0 1e9\n")
    r = cli("simulate", str(net), "--t-end", "1", "--dt", "0.01", "--periodic", "--energy",
             "--to", "p(a)")
    assert r.returncode == 0, r.stderr
    assert "shooting" in r.stderr and "balance closes to" in r.stderr
    rows = [line.split(",") for line in r.stdout.splitlines()[1:]]
    assert float(rows[0][1]) == pytest.approx(float(rows[-1][1]), rel=1e-9)
    r = cli("simulate", str(net), "--t-end", "1", "--periodic", "--ic", "x(C1)=0")
    assert r.returncode == 2 and "--ic with --periodic" in r.stderr
    assert "Traceback" not in r.stderr
    r = cli("simulate", str(net), "--t-end", "0.7", "--periodic")
    assert r.returncode == 2 and "does not repeat" in r.stderr and "Traceback" not in r.stderr
