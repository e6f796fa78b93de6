"""``simulate --periodic`` with pulses and with node displacements.

* A PULSE with zero-time edges repeats with its period; the periodic checks read it on
  a grid and one period on, and where a grid time was a corner, rounding put one
  reading on the other side of the edge: "does not repeat" (the valve engine for every
  such pulse on its grid; the smooth engine for 2 of 21 timings tried).
* The valve engine's switches at an input's jump were not events: a rectified pulse
  train said "valves: 0 switches" while its valve opened and shut each period.
* ``x(node)`` of a smooth network (the integral of the node's velocity) made the
  periodic run fail: "z0 must be 3 finite numbers".  It is now the value the springs
  tie it to, or refused when none does.

References: a long transient of the same engine from rest (the periodic state is where
it settles), and hand relations (a spring's stretch between its nodes).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.netswitches import periodic_switches, simulate_switches
from ve_circuits.timedomain.smoothperiodic import periodic_smooth

ROOT = Path(__file__).resolve().parents[2]
RECTIFIED = (".domain hydraulic\nP1 a 0 PULSE(-1e5 1e5 0.2 0 0 0.5 1)\nV1 a b\nR1 b c 1e9\n"
             "C1 c 0 1e-10\nR2 c 0 1e9\n")


def test_a_rectified_pulse_train_is_periodic_with_its_switches_at_the_edges():
    """tau = 0.1 s (R1 C1; the valve shut, C1 drains through R2, tau 0.1 s): after 10
    periods the transient is the periodic state to e^-50; the valve opens at 0.2 s and
    shuts at 0.7 s of each period."""
    net = parse_netlist(RECTIFIED)
    cycle = periodic_switches(net, outputs=["p(c)"], period=1.0, dt=1e-3)
    long = simulate_switches(net, outputs=["p(c)"], t_end=10.0, dt=1e-3)
    assert np.max(np.abs(long.y[-cycle.t.size:] - cycle.y)) < 1e-9 * np.ptp(cycle.y)
    assert [(round(e.time, 12), e.on) for e in long.events[:4]] == [
        (0.2, True), (0.7, False), (1.2, True), (1.7, False)]
    assert len(long.events) == 20


def test_the_command_line_counts_the_switches_at_the_pulses_edges(tmp_path):
    path = tmp_path / "rectified.net"
    path.write_text(RECTIFIED, encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(path),
                           "--t-end", "1", "--dt", "1e-3", "--periodic", "--to", "p(c)"],
                          capture_output=True, text=True, timeout=120, check=False,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    assert "valves: 2 switches" in done.stdout + done.stderr


@pytest.mark.parametrize(("delay", "width"), [(0.3, 0.45), (0.05, 0.45), (0.2, 0.5)])
def test_a_smooth_network_under_a_pulse_train_is_periodic(delay, width):
    net = parse_netlist(f"M1 a 1\nK1 a 0 poly=100,0,1e4\nD1 a 0 2\n"
                        f"F1 a 0 PULSE(-1 1 {delay} 0 0 {width} 1)")
    cycle = periodic_smooth(net, outputs=["x(K1)"], period=1.0, dt=0.01)
    assert abs(cycle.z[-1] - cycle.z[0]).max() < 1e-8 * np.ptp(cycle.z, axis=0).max()


TIED = ("M1 a 1\nK1 a 0 poly=100,0,1e4\nD0 a 0 2\nK2 a b 50\nM2 b 1\nD1 b 0 3\n"
        "F1 b 0 SIN(0 3 1)")
OUTS = ["x(b)", "x(a)", "x(K1)", "f(K2)"]


def test_node_displacements_of_a_periodic_smooth_network_are_the_springs():
    """By hand: x(a) is K1's own stretch (K1 ties a to the frame), and x(b) = x(a) -
    f(K2)/k2 (K2 from a to b, f = k2 (x(a) - x(b)))."""
    cycle = periodic_smooth(parse_netlist(TIED), outputs=OUTS, period=1.0, dt=0.01)
    xb, xa, x1, f2 = cycle.y.T
    assert np.max(np.abs(xa - x1)) < 1e-12 * np.ptp(x1)
    assert np.max(np.abs(xb - (xa - f2 / 50))) < 1e-12 * np.ptp(xb)
    assert np.max(np.abs(cycle.z[-1] - cycle.z[0])) < 1e-9 * np.ptp(cycle.z, axis=0).max()


@pytest.mark.slow
def test_node_displacements_of_a_periodic_smooth_network_are_where_the_transient_settles():
    """40 periods from rest (the largest Floquet multiplier 0.35: 0.35^40 ~ 1e-18)."""
    net = parse_netlist(TIED)
    cycle = periodic_smooth(net, outputs=OUTS, period=1.0, dt=0.01)
    long = simulate_smooth(net, outputs=OUTS, t_end=40.0, dt=0.01)
    assert np.max(np.abs(long.y[-cycle.t.size:] - cycle.y) / np.ptp(cycle.y, axis=0)) < 1e-9


def test_a_displacement_no_spring_ties_is_refused():
    net = parse_netlist("M1 a 1\nD1 a 0 poly=1,0,1\nF1 a 0 SIN(0 1 1)")
    with pytest.raises(AnalysisError, match=r"x\(a\) is the integral of the node's velocity"):
        periodic_smooth(net, outputs=["x(a)"], period=1.0, dt=0.01)
    assert periodic_smooth(net, outputs=["v(a)"], period=1.0, dt=0.01).y.size
