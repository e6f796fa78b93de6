"""The small-system event loop (timedomain/leanevents.py): its fast paths against closed
forms worked out here and against the general numpy loop of timedomain/friction.py.

The one-guard piece (a guard ``Re(c e^(lam tau)) + p``: the slip of a block on a spring)
takes its root from the closed form; the event record's budget and Zeno watch are
checked inline.  Expected values come from the harmonic arcs of the Coulomb oscillator
(as tests/timedomain/test_friction.py), a bisection written here, or the general loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import ResourceError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain import friction, leanevents
from ve_circuits.timedomain.friction import (
    ChatteringError,
    EventSystem,
    Nonlinear,
    PhaseEvent,
    simulate_events,
)
from ve_circuits.timedomain.netfriction import simulate_nonlinear


def _first_falling_root(lam: complex, c: complex, p: float, lo: float, hi: float):
    """The first tau in (lo, hi) where Re(c e^(lam tau)) + p goes from + to -, by a dense
    scan and bisection (independent of the engine), or None."""
    def g(x):
        return (c * np.exp(lam * x)).real + p
    xs = np.linspace(lo, hi, 40001)
    gs = g(xs)
    down = np.flatnonzero((gs[:-1] > 0) & (gs[1:] <= 0))
    if down.size == 0:
        return None
    a, b = xs[down[0]], xs[down[0] + 1]
    for _ in range(200):
        mid = 0.5 * (a + b)
        if g(mid) > 0:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


def test_the_closed_form_start_is_the_first_falling_root_in_the_bracket():
    """For an imaginary lam (an undamped arc) and a real lam (an exponential), the closed
    form's root is the scan's first falling root, to 1e-12 of the bracket; where the loop
    takes it without a Halley step, to a few ulps."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=30, deadline=None, derandomize=True)
    @given(w=st.floats(0.5, 200.0), sign=st.sampled_from([-1.0, 1.0]),
           phase=st.floats(-3.1, 3.1), size=st.floats(0.1, 10.0),
           ratio=st.floats(-0.95, 0.95), lo=st.floats(0.0, 0.5), span=st.floats(0.01, 2.0))
    def imaginary(w, sign, phase, size, ratio, lo, span):
        lam, c, p = complex(0.0, sign * w), size * complex(math.cos(phase), math.sin(phase)), \
            ratio * size
        hi = lo + span
        expected = _first_falling_root(lam, c, p, lo, hi)
        got = leanevents._start1(lam, c, p, lo, hi)
        if expected is None or abs(expected - hi) < 1e-6 * span:
            # (none in the bracket, or one at its very end: either answer is right)
            assert got is None or abs(got - hi) < 1e-6 * span
            return
        assert got is not None and abs(got - expected) <= 1e-12 * max(1.0, hi)
        if leanevents._trusted1(lam, c, p, got, 1e-12):  # taken without a Halley step:
            # to a few ulps of the root and of 1 / w (the bisection's own error included)
            assert abs(got - expected) <= 8e-15 * (1 / w + abs(expected))
            trusted.append(got)

    @settings(max_examples=30, deadline=None, derandomize=True)
    @given(s=st.floats(-20.0, 20.0).filter(lambda s: abs(s) > 0.05),
           cr=st.floats(-5.0, 5.0).filter(lambda c: abs(c) > 0.01),
           p=st.floats(-5.0, 5.0), span=st.floats(0.05, 2.0))
    def real(s, cr, p, span):
        lam, c = complex(s, 0.0), complex(cr, 0.7)  # (the imaginary part plays no role)
        expected = _first_falling_root(lam, c, p, 0.0, span)
        got = leanevents._start1(lam, c, p, 0.0, span)
        if expected is None or expected > span * (1 - 1e-6):
            assert got is None or got > span * (1 - 1e-6)
            return
        assert got is not None and abs(got - expected) <= 1e-12 * max(1.0, abs(expected))
        if leanevents._trusted1(lam, c, p, got, 1e-12):
            assert abs(got - expected) <= 8e-15 * (1 / abs(s) + abs(expected))

    trusted: list[float] = []
    imaginary()
    real()
    assert len(trusted) >= 3  # the closed form alone was checked, not only as a start


def test_a_rising_or_missing_root_gives_no_closed_form_start():
    # e^(-t) - 0.5 falls through zero at ln 2; -e^(-t) + 0.5 rises there
    assert leanevents._start1(-1.0 + 0j, 1.0 + 0j, -0.5, 0.0, 2.0) == pytest.approx(math.log(2),
                                                                                   abs=1e-15)
    assert leanevents._start1(-1.0 + 0j, -1.0 + 0j, 0.5, 0.0, 2.0) is None
    # cos t + 2 never reaches zero; a damped arc has no closed form here
    assert leanevents._start1(1j, 1.0 + 0j, 2.0, 0.0, 10.0) is None
    assert leanevents._start1(-0.1 + 1j, 1.0 + 0j, 0.0, 0.0, 10.0) is None


@pytest.mark.parametrize("per_half", [3.7, 4.0])
def test_the_coulomb_oscillator_on_the_fast_path_reverses_at_n_pi_over_w(per_half):
    """Each slip is one guard of one exponential pair, its root started from the closed
    form (counted here: every reversal inside a grid step).  The reversals come at
    n pi / w to 1e-9, the friction's work is F times the distance slid, and with 4 steps
    a half cycle (each reversal on the float nearest a grid time: the bracket's hardest
    case, where the start falls back to regula falsi) the grid samples the turning points,
    the amplitude falling by 4 F / k a cycle."""
    m, k, f, x0, n = 1.0, 400.0, 0.5, 0.2, 24
    w = math.sqrt(k / m)
    half = math.pi / w
    ends = [x0]  # the reversal positions: arcs about +-f/k, 2 f/k nearer the centre each
    for _ in range(n):
        ends.append(2 * math.copysign(f / k, ends[-1]) - ends[-1])
    assert k * abs(ends[-1]) > f  # it is still reversing at the end of the run
    used = []
    start1 = leanevents._start1

    def counted(*args):
        x = start1(*args)
        used.append(x is not None)
        return x

    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a 0 Fs={f}\n.ic x(K1)={x0}")
    mp = pytest.MonkeyPatch()
    mp.setattr(leanevents, "_start1", counted)
    try:
        r = simulate_nonlinear(net, outputs=["x(a)"], t_end=(n + 0.5) * half,
                               dt=half / per_half)
    finally:
        mp.undo()
    sticks = np.array([e.time for e in r.events if e.after == "stick"])
    assert sticks.size == n and len(r.events) == 2 * n
    assert len(used) >= n
    assert np.max(np.abs(sticks - half * np.arange(1, n + 1))) < 1e-9
    centre = np.sign(ends[n]) * f / k  # the last arc, from the last reversal to the end
    last = centre + (ends[n] - centre) * math.cos(w * (r.t[-1] - n * half))
    slid = 2 * sum(abs(e - math.copysign(f / k, e)) for e in ends[:n]) + abs(last - ends[n])
    assert r.dissipated["Y1"][-1] == pytest.approx(f * slid, rel=1e-10)
    if per_half != 4.0:  # (a reversal on a grid time, as the 10th here, may fall back)
        on_grid = sum(abs(j * per_half - round(j * per_half)) < 1e-9 for j in range(1, n + 1))
        assert on_grid < n // 4 and sum(used) >= n - on_grid
        return
    # the grid times nearest the reversals sample the turning points (the arc is flat
    # there: an error of 1e-15 s in time is nothing in x)
    at = np.flatnonzero(np.abs(r.t / half - np.rint(r.t / half)) < 1e-9)
    x_turn = r["x(a)"][at][1:n + 1]
    assert np.allclose(x_turn, ends[1:], rtol=0, atol=1e-12)
    drops = np.abs(x_turn[:-2]) - np.abs(x_turn[2:])
    assert np.allclose(drops, 4 * f / k, rtol=0, atol=1e-12)


def _oscillator(m=1.0, k=100.0, fs=1.0, fk=1.0):
    """The friction doctest's block on a spring as an event system (v, spring force, stretch)."""
    return EventSystem(np.array([[0.0, -1 / m], [k, 0.0]]), np.zeros((2, 0)),
                       np.array([[1 / m], [0.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 0)),
                       np.eye(2), np.zeros((2, 0)), np.zeros((2, 1)),
                       (Nonlinear("Y1", "friction", fs=fs, fk=fk),))


NETWORKS = [
    ("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1.5 Fk=1\n.ic x(K1)=0.2", 4.0, 0.003),
    ("M1 a 1\nK1 a 0 400\nY1 a belt Fs=10 Fk=6\nV1 belt 0 0.1", 3.0, 0.007),
    ("M1 a 1\nK1 a b 100\nM2 b 2\nK2 b 0 50\nY1 a 0 Fs=0.8\nY2 b 0 Fs=1.2 Fk=1\n"
     "F1 a 0 SIN(0 6 1.3)", 4.0, 0.01),
    ("M1 a 1\nK1 a b 100\nM2 b 2\nK2 b 0 50\nY1 a 0 Fs=0.8 Fk=0.5\nY2 b 0 Fs=1.2 Fk=1\n"
     ".ic x(K1)=0.3 x(K2)=-0.2", 4.0, 0.01),
    ("M1 a 1\nK1 a 0 100\nG1 a 0 k=1e4 gap=0.01\n.ic x(K1)=0.05", 2.0, 0.004),
    ("M1 a 1\nF1 a 0 -9.81\nG1 a 0 k=1e4 gap=0.01", 2.0, 0.004),
]


@pytest.mark.parametrize("text,t_end,dt", NETWORKS)
def test_the_small_system_loop_gives_what_the_general_loop_gives(text, t_end, dt):
    """Friction, a belt, two frictions (under a sine force, and free), stops: the same
    events (to 1e-9 s), states, forces, outputs and dissipated energy (to 1e-9 of their
    size) from the small-system loop and from the general loop (forced by a limit of no
    states)."""
    net = parse_netlist(text)
    lean = simulate_nonlinear(net, t_end=t_end, dt=dt)
    mp = pytest.MonkeyPatch()
    mp.setattr(friction, "LEAN_STATES", -1)
    try:
        general = simulate_nonlinear(net, t_end=t_end, dt=dt)
    finally:
        mp.undo()
    assert len(lean.events) >= 4  # the nonlinearity is exercised
    assert [(e.name, e.before, e.after) for e in lean.events] == \
        [(e.name, e.before, e.after) for e in general.events]
    assert np.max(np.abs(np.array([e.time for e in lean.events])
                         - [e.time for e in general.events])) < 1e-9
    assert lean.names == general.names and lean.engine == general.engine
    pairs = [(name, lean[name], general[name]) for name in lean.names]
    pairs += [("z", lean.raw.z, general.raw.z), ("f", lean.raw.f, general.raw.f)]
    for name, a, b in pairs:
        assert np.max(np.abs(a - b)) <= 1e-9 * (np.max(np.abs(b)) + 1e-12), name
    assert np.array_equal(lean.raw.phases, general.raw.phases)
    for name, d in lean.dissipated.items():
        assert d[-1] == pytest.approx(general.dissipated[name][-1], rel=1e-9, abs=1e-15)


def test_the_event_budget_on_the_fast_path_is_exact():
    """A Coulomb oscillator that sticks for good after its 5th reversal has 2 * 5 - 1 = 9
    events (stick, slip, ..., stick): a budget of 9 runs, one of 8 is refused before the
    9th is spent."""
    system, t = _oscillator(), np.linspace(0.0, 3.0, 301)
    z0 = np.array([0.0, 10.0, 0.0])
    r = simulate_events(system, t, np.zeros((301, 0)), z0=z0, max_events=9)
    assert len(r.events) == 9 and r.events[-1].after == "stick"
    with pytest.raises(ResourceError, match="event budget of 8"):
        simulate_events(system, t, np.zeros((301, 0)), z0=z0, max_events=8)


def test_zeno_on_the_fast_path_is_stopped_naming_the_element():
    """Reversals every pi / 10 s, two events each: 5 events span two half cycles
    (0.63 s), so a Zeno span of 1 s for 5 events refuses, one of 0.5 s does not."""
    system, t = _oscillator(), np.linspace(0.0, 3.0, 301)
    z0 = np.array([0.0, 10.0, 0.0])
    with pytest.raises(ChatteringError, match=r"Zeno.*5 events of Y1"):
        simulate_events(system, t, np.zeros((301, 0)), z0=z0, zeno_count=5, zeno_span=1.0)
    r = simulate_events(system, t, np.zeros((301, 0)), z0=z0, zeno_count=5, zeno_span=0.5)
    assert len(r.events) == 9


def test_the_event_records_are_the_dataclass_the_api_gives():
    """The records read back in one pass are equal to, hash as and copy as PhaseEvents
    made by their constructor."""
    from dataclasses import FrozenInstanceError, replace

    r = simulate_events(_oscillator(), np.linspace(0.0, 1.0, 101), np.zeros((101, 0)),
                        z0=np.array([0.0, 10.0, 0.0]))
    first = r.events[0]
    assert type(first) is PhaseEvent
    made = PhaseEvent(first.time, "Y1", "slip-", "stick")
    assert first == made and hash(first) == hash(made) and repr(first) == repr(made)
    assert first.time == pytest.approx(math.pi / 10, abs=1e-12)
    assert replace(first, time=0.0) == PhaseEvent(0.0, "Y1", "slip-", "stick")
    with pytest.raises(FrozenInstanceError):
        first.time = 1.0


@pytest.mark.parametrize("text,t_end,dt", [NETWORKS[0], NETWORKS[3]])
def test_a_predicted_settling_gives_what_settling_one_by_one_gives(text, t_end, dt):
    """Stick then slip the other way, settled from one product (the prediction), against
    the same run with no prediction kept: the same events and states (to rounding), for one
    friction and for two frictions on two masses.  (The belt's stick holds for a while, and
    a ramp's events are not predicted: nothing to predict there.)"""
    net = parse_netlist(text)
    kept = []
    keep = leanevents._Lean._keep

    def counted(self, key, step, last):
        keep(self, key, step, last)
        kept.append(bool(self.chains[key]))

    mp = pytest.MonkeyPatch()
    mp.setattr(leanevents._Lean, "_keep", counted)
    try:
        predicted = simulate_nonlinear(net, t_end=t_end, dt=dt)
    finally:
        mp.undo()
    mp.setattr(leanevents._Lean, "_keep", lambda self, key, step, last: None)
    try:
        plain = simulate_nonlinear(net, t_end=t_end, dt=dt)
    finally:
        mp.undo()
    assert any(kept)  # a prediction was made
    assert [(e.name, e.before, e.after) for e in predicted.events] == \
        [(e.name, e.before, e.after) for e in plain.events]
    assert np.max(np.abs(np.array([e.time for e in predicted.events])
                         - [e.time for e in plain.events])) < 1e-13
    scale = np.max(np.abs(plain.raw.z), axis=0) + 1e-300
    assert np.max(np.abs(predicted.raw.z - plain.raw.z) / scale) < 1e-12
    assert np.allclose(predicted.y, plain.y, rtol=1e-12, atol=1e-15)


def _stop_closed_form(m: float, k: float, F: float, v0: float) -> tuple[float, float]:
    """A mass ``m`` on a spring ``k`` from x = 0 at ``v0`` > 0 against a Coulomb force
    ``F`` (``m x'' = -F - k x``): ``x = (v0/w) sin wt + (F/k)(cos wt - 1)`` stops at
    ``tan wt = v0 k / (F w)``, where energy gives ``m v0^2 / 2 = F x + k x^2 / 2``,
    ``x = m v0^2 / (F + sqrt(F^2 + k m v0^2))`` (the root without cancellation)."""
    w = math.sqrt(k / m)
    return (math.atan2(v0 * k, F * w) / w,
            m * v0 * v0 / (F + math.sqrt(F * F + k * m * v0 * v0)))


@pytest.mark.parametrize("F", [1e-2, 1e2, 1e4, 1e6, 1e8, 1e10, 1e12])
def test_a_huge_friction_on_a_light_mass_stops_it_where_the_closed_form_does(F):
    """2 kg on 50 N/m at 1.5 m/s against Fs = Fk = F, 1 ms grid: from 1e-2 N (it never
    stops in 5 ms) to 1e12 N (it stops within 3 ps). The lean loop's modal form of the
    slip is a difference of the particular solution (F/k = 2e10 m at 1e12 N) and the
    free part: before, 1e8 N stopped it 0.7 % short and 1e12 N 2.4 um on the wrong side
    (1e6 times the distance); now such a run is taken by the general loop, exactly."""
    m, k, v0 = 2.0, 50.0, 1.5
    net = parse_netlist(f"M1 a {m}\nK2 a 0 {k}\nY1 a 0 Fs={F:g}\n.ic v(a)={v0}")
    t = 0.005
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)"], t_end=t, dt=1e-3)
    t_stop, x_stop = _stop_closed_form(m, k, F, v0)
    if t_stop > t:  # still slipping at the end: the arc itself
        w = math.sqrt(k / m)
        x_end = v0 / w * math.sin(w * t) + F / k * (math.cos(w * t) - 1)
        assert not r.events
        assert r.y[-1, 0] == pytest.approx(x_end, rel=1e-10)
        return
    assert [e.after for e in r.events] == ["stick"]
    assert r.events[0].time == pytest.approx(t_stop, rel=1e-6, abs=2e-12)
    assert r.y[-1, 0] == pytest.approx(x_stop, rel=1e-9)
    assert r.y[-1, 1] == 0.0


def test_the_cancellation_check_leaves_an_ordinary_run_on_the_lean_loop(monkeypatch):
    """The Coulomb oscillator of the benchmark (1 kg, 1e4 N/m, 1e-3 N, 0.5 m out) keeps
    the lean loop: its terms are of the state's own size."""
    seen = []
    real = leanevents.cancelled

    def spy(rec, Z):
        seen.append(real(rec, Z))
        return seen[-1]

    monkeypatch.setattr(leanevents, "cancelled", spy)
    net = parse_netlist("M1 a 1\nK1 a 0 1e4\nY1 a 0 Fs=1e-3\n.ic x(K1)=0.5")
    simulate_nonlinear(net, outputs=["x(a)"], t_end=1.0, dt=1e-2)
    assert seen == [False]
