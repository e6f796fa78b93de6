"""A PULSE's zero-time edges in the event engines, against the exact linear engine.

``mod(t - TD, PER)`` at a pulse's corner can round to just below its edge (``0.7 - 0.2``
is below ``0.5`` in floating point): the friction and valve engines evaluated their
inputs at the grid times and read a fall at 0.7 s as still high there, so the force fell
over the next step instead (1.1e-2 and 4.9e-3 of the range off).  Their inputs are now
the right limits ``simulate`` takes (``waveforms.grid_values``).

The reference is ``simulate`` (the linear engine, exact for piecewise-linear inputs); the
friction is 1e-12 N (it slides from the start and never sticks) and the valve is always
open, so each network is the linear one.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netfriction import simulate_nonlinear
from ve_circuits.timedomain.netswitches import simulate_switches
from ve_circuits.timedomain.timeresponse import simulate
from ve_circuits.timedomain.waveforms import Pulse, grid_values

DELAY = st.integers(100, 300).map(lambda k: k * 0.001 + 0.0003 * (k % 3))
WIDTH = st.sampled_from([0.123, 0.3, 0.5, 0.7])


@settings(max_examples=20, deadline=None)
@given(DELAY, WIDTH)
def test_the_friction_engine_takes_a_pulses_edges_where_they_are(delay, width):
    body = (f"F1 p 0 PULSE(0 5 {delay!r} 0 0 {width!r} 1.5)\nK0 p a 2000\nM1 a 1\n"
            "M0 p 0.5\nK9 a 0 1e-9\n")
    exact = simulate(parse_netlist(body), outputs=["v(p)"], t_end=1.0, dt=1e-3)
    events = simulate_nonlinear(parse_netlist(body + "Y1 a 0 Fs=1e-12\n"), outputs=["v(p)"],
                                t_end=1.0, dt=1e-3)
    assert np.array_equal(events.t, exact.t)
    assert np.max(np.abs(events.y - exact.y)) < 1e-9 * np.ptp(exact.y)


@settings(max_examples=20, deadline=None)
@given(DELAY, WIDTH)
def test_the_valve_engine_takes_a_pulses_edges_where_they_are(delay, width):
    body = (f".domain hydraulic\nP1 a 0 PULSE(0 1e5 {delay!r} 0 0 {width!r} 1.5)\n"
            "R1 a b 1e9\nC1 b 0 1e-10\n")
    exact = simulate(parse_netlist(body + "R2 b 0 1e9\n"), outputs=["p(b)"], t_end=1.0,
                     dt=1e-3)
    valve = simulate_switches(parse_netlist(body + "V1 b c\nR2 c 0 1e9\n"), outputs=["p(b)"],
                              t_end=1.0, dt=1e-3)
    assert np.max(np.abs(valve.y - exact.y)) < 1e-9 * np.ptp(exact.y)


def test_grid_values_are_right_limits_at_a_rounded_corner():
    """By hand: the pulse is 5 on [0.2, 0.7) and 0 from 0.7 on; 0.7 - 0.2 < 0.5 in floating
    point, so evaluating at 0.7 gives 5 and the right limit 0."""
    p = Pulse(0.0, 5.0, 0.2, 0.0, 0.0, 0.5, 1.5)
    assert 0.7 - 0.2 < 0.5 and float(p.evaluate(0.7)) == 5.0
    assert grid_values(p, [0.0, 0.2, 0.7, 0.701, 1.0]).tolist() == [0.0, 5.0, 0.0, 0.0, 0.0]
