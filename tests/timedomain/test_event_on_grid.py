"""An event exactly at a grid time: the sample there is the state just after it.

The exact-event engine's grid samples are right limits at an event, as the linear
engine's are at an input's jump: at the instant a sliding mass sticks its friction
force is the stuck one, at the instant a mass meets a stop the contact force is
there.  (The last sample of a run is a left limit: no input past it is known.)

Each case is built so that its event falls on a grid time exactly in floating
point, and is checked against its closed form, worked out here by hand, through the
three loops of :mod:`ve_circuits.timedomain.friction`: the small systems' lean loop,
the general loop and the large systems' reduced forms (the last two forced on these
small networks by their size thresholds).
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain import friction
from ve_circuits.timedomain.netfriction import simulate_nonlinear

LOOPS = ["lean", "general", "reduced"]


def test_a_mass_that_sticks_on_a_grid_time_shows_the_stuck_force_there(friction_loop):
    """1 kg at 1 m/s against mu N = 1 N: v = 1 - t, at rest at t = 1 s exactly (a grid
    time of dt = 0.01 s: 1 - 1.0 = 0 in floats).  Sliding, the friction force is 1 N;
    stuck, with nothing else on the mass, 0.  So at t = 1 s, 0 N, and v = 0."""
    net = parse_netlist("M1 a 1\nY1 a 0 mu=0.5 N=2\n.ic v(a)=1")
    r = simulate_nonlinear(net, outputs=["v(a)", "f(Y1)"], t_end=2.0, dt=0.01)
    assert [(e.time, e.after) for e in r.events] == [(1.0, "stick")]
    at = int(np.flatnonzero(r.t == 1.0)[0])
    assert r["f(Y1)"][at] == 0.0 and r["v(a)"][at] == 0.0
    assert abs(r["f(Y1)"][at - 1]) == pytest.approx(1.0, abs=1e-12)  # still sliding
    assert np.all(r["f(Y1)"][at:] == 0.0)
    assert "(1 stick/slip/contact event located" in r.engine  # one event, said as one


def test_a_mass_that_meets_a_stop_on_a_grid_time_shows_the_contact_force_there(friction_loop):
    """1 kg at 1 m/s towards a stop 0.5 m away (k = 100 N/m, d = 2 N*s/m): x = t meets
    it at t = 0.5 s exactly.  Free, the stop's force is 0; in contact it is k p + d p'
    with p = 0 and p' = 1 m/s at that instant: 2 N.  Just before (t = 0.49 s), 0."""
    net = parse_netlist("M1 a 1\nG1 0 a k=100 d=2 gap=0.5\n.ic v(a)=1")
    r = simulate_nonlinear(net, outputs=["x(a)", "f(G1)"], t_end=0.6, dt=0.01)
    assert r.events[0].time == 0.5 and r.events[0].after.startswith("contact")
    at = int(np.flatnonzero(r.t == 0.5)[0])
    assert r["x(a)"][at] == pytest.approx(0.5, abs=1e-15)
    assert abs(r["f(G1)"][at]) == pytest.approx(2.0, abs=1e-12)
    assert r["f(G1)"][at - 1] == 0.0


@st.composite
def _dyadic_network(draw):
    """Masses in a chain on springs, each with a friction, a damped stop or neither (the
    first one of the two), and an initial velocity: every value a power of 2, so that
    stops and stick instants often fall on the grid of dt = 2^-6 s exactly in floats."""
    n = draw(st.integers(1, 3))
    power = partial(draw_power, draw)
    lines, ics = [], []
    for i in range(n):
        lines.append(f"M{i} n{i} {power(-1, 2)}")
        if i:
            lines.append(f"K{i} n{i - 1} n{i} {power(2, 6)}")
        kind = draw(st.sampled_from(["friction", "stop", "none"][:3 if i else 2]))
        if kind == "friction":
            lines.append(f"Y{i} n{i} 0 Fs={power(-2, 1)}")
        elif kind == "stop":
            d = draw(st.sampled_from([0, 0.5, 2]))
            lines.append(f"G{i} 0 n{i} k={power(4, 8)} d={d} gap={power(-3, 0)}")
        sign = draw(st.sampled_from([-1, 1]))
        ics.append(f"v(n{i})={sign * power(-1, 1)}")
    return "\n".join([*lines, ".ic " + " ".join(ics)])


def draw_power(draw, lo: int, hi: int) -> float:
    return 2.0 ** draw(st.integers(lo, hi))


@settings(max_examples=15, deadline=None)
@given(_dyadic_network())
def test_every_event_on_a_grid_time_is_in_its_sample_and_the_loops_agree(text):
    """The law: at a grid time (but the last) where events fall, the sample's phases are
    the ones the last of those events left; and the three loops give the same run (to
    1e-8 of each output's range)."""
    net = parse_netlist(text)
    runs = {}
    for name in LOOPS:
        with pytest.MonkeyPatch.context() as mp:
            if name != "lean":
                mp.setattr(friction, "LEAN_STATES", -1)
            if name == "reduced":
                mp.setattr(friction, "_REDUCED_STATES", 0)
            runs[name] = simulate_nonlinear(net, t_end=2.0, dt=2.0 ** -6)
    lean = runs["lean"]
    for other in ("general", "reduced"):
        scale = np.ptp(lean.y, axis=0) + 1e-12
        assert np.max(np.abs(runs[other].y - lean.y) / scale, initial=0.0) <= 1e-8
    names = list(lean.dissipated)  # the elements, in the phases' order
    raw = lean.raw
    for time in {e.time for e in lean.events} & set(raw.t[:-1].tolist()):
        at = int(np.flatnonzero(raw.t == time)[0])
        for e in [e for e in lean.events if e.time == time]:
            j = names.index(e.name)
            kind = "friction" if e.name.startswith("Y") else "stop"
            last = [x for x in lean.events if x.time == time and x.name == e.name][-1]
            assert friction.PHASE_NAMES[(kind, int(raw.phases[at][j]))] == last.after
