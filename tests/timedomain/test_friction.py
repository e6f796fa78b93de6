"""Coulomb friction and stops (issue 21): closed forms for the exact-event engine.

Every expected value is worked out here by hand from the piecewise solutions
(harmonic arcs about a shifted centre, a damped oscillator under gravity), never
taken from the engine.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.errors import ResourceError
from ve_circuits.netlist.parser import parse_netlist, read_netlist
from ve_circuits.timedomain.friction import ChatteringError
from ve_circuits.timedomain.netfriction import simulate_nonlinear

NETLISTS = Path(__file__).resolve().parents[2] / "netlists"

# --- the Coulomb-damped oscillator -------------------------------------------------


def _coulomb_closed_form(m, k, fs, fk, x0):
    """Reversal times and positions of a block on a spring with Coulomb friction.

    Each half cycle is a harmonic arc of period 2 pi / w about the centre
    +-fk/k (the side the block comes from), so the amplitude about zero falls by
    2 fk / k per half cycle (4 fk / k per cycle); at a reversal the block sticks
    for good when the spring force k |x| is at most fs.
    """
    w = math.sqrt(k / m)
    times, xs = [], [x0]
    x, t = x0, 0.0
    while k * abs(x) > fs:
        centre = math.copysign(fk / k, x)
        x = 2 * centre - x
        t += math.pi / w
        times.append(t)
        xs.append(x)
    return times, xs


@pytest.mark.parametrize("fs,fk,x0", [(1.0, 1.0, 0.105), (1.5, 1.0, 0.15), (2.0, 0.5, -0.16)])
def test_coulomb_oscillator_amplitude_falls_4F_over_k_and_sticks_in_the_band(fs, fk, x0):
    m, k = 2.0, 50.0
    times, xs = _coulomb_closed_form(m, k, fs, fk, x0)
    assert len(times) >= 3  # the nonlinearity is exercised: several reversals
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a 0 Fs={fs} Fk={fk}\n.ic x(K1)={x0}")
    r = simulate_nonlinear(net, outputs=["x(a)", "f(Y1)"], t_end=times[-1] + 1.0, dt=0.01)
    sticks = [e.time for e in r.events if e.after == "stick"]
    assert len(sticks) == len(times)
    assert np.max(np.abs(np.array(sticks) - times)) < 1e-9
    # every swing that crosses the centre loses 2 fk / k (4 fk / k per cycle): the
    # engine's own positions at the reversals, on a grid whose samples fall on them
    # (every pi/w: at rest there, so a sample 1e-9 s off moves x by ~1e-16 m)
    w = math.sqrt(k / m)
    on = simulate_nonlinear(net, outputs=["x(a)"], t_end=times[-1] + 1e-6,
                            dt=math.pi / w / 40)
    at = [int(np.argmin(np.abs(on.t - tr))) for tr in times]
    assert np.max(np.abs(on.t[at] - times)) < 1e-12
    amps = np.abs(np.concatenate([[x0], on["x(a)"][at]]))
    assert np.allclose(amps, np.abs(xs), rtol=0, atol=1e-12)
    crossing = amps[:-1] >= 2 * fk / k
    assert crossing.sum() >= 2
    assert np.allclose((amps[:-1] - amps[1:])[crossing], 2 * fk / k, rtol=0, atol=1e-12)
    full = crossing[:-1] & crossing[1:]
    assert np.allclose((amps[:-2] - amps[2:])[full], 4 * fk / k, rtol=0, atol=1e-12)
    # it ends stuck inside the stick band |k x| <= fs, at the closed-form place
    assert k * abs(xs[-1]) <= fs
    assert r["x(a)"][-1] == pytest.approx(xs[-1], abs=1e-12)
    # between reversals the motion is the harmonic arc about +-fk/k
    t = r.t
    i = (t > 0) & (t < times[0])
    centre = math.copysign(fk / k, x0)
    expected = centre + (x0 - centre) * np.cos(w * t[i])
    assert np.max(np.abs(r["x(a)"][i] - expected)) < 1e-12
    # energy: friction dissipated fk times the distance slid, which is what the spring lost
    slid = float(np.sum(np.abs(np.diff(xs))))
    assert r.dissipated["Y1"][-1] == pytest.approx(fk * slid, rel=1e-10)
    assert r.dissipated["Y1"][-1] == pytest.approx(0.5 * k * (x0 ** 2 - xs[-1] ** 2), rel=1e-10)


def test_energy_balance_closes_at_every_grid_time():
    m, k, fs = 1.0, 100.0, 1.0
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a 0 Fs={fs}\n.ic x(K1)=0.1")
    r = simulate_nonlinear(net, outputs=["v(a)", "f(K1)"], t_end=2.0, dt=0.01)
    stored = 0.5 * m * r["v(a)"] ** 2 + 0.5 * r["f(K1)"] ** 2 / k
    total = stored + r.dissipated["Y1"]
    assert np.max(np.abs(total - 0.5 * k * 0.1 ** 2)) < 1e-11


# --- stick-slip on a belt --------------------------------------------------------------


def test_stick_slip_on_a_belt_phases_in_closed_form():
    """A block on a spring to the frame, dragged by a belt at constant speed vb.

    From rest it slips (friction +fk drags it): x = (fk/k)(1 - cos wt) until its
    speed reaches vb; then it rides the belt until the spring force reaches fs;
    then it slips on an arc about fk/k from (fs/k, vb), which reaches the speed vb
    again at (2 fk - fs)/k after (pi + 2 alpha)/w, alpha = atan2(vb/w, (fs-fk)/k);
    the stick then lasts 2 (fs - fk) / (k vb).  The cycle repeats.
    """
    m, k, fs, fk, vb = 1.0, 400.0, 10.0, 6.0, 0.1
    w = math.sqrt(k / m)
    assert vb < w * fk / k  # the first slip reaches the belt speed
    t1 = math.asin(vb * k / (w * fk)) / w
    x1 = fk / k * (1 - math.cos(w * t1))
    t2 = t1 + (fs / k - x1) / vb
    delta = (fs - fk) / k
    alpha = math.atan2(vb / w, delta)
    slip, stick = (math.pi + 2 * alpha) / w, 2 * delta / vb
    expected = [t1, t2]
    for _ in range(3):
        expected += [expected[-1] + slip, expected[-1] + slip + stick]
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a belt Fs={fs} Fk={fk}\nV1 belt 0 {vb}")
    r = simulate_nonlinear(net, outputs=["x(a)", "f(Y1)"], t_end=expected[-1] + 0.01,
                           dt=1e-3)
    got = [e.time for e in r.events]
    assert [e.after for e in r.events][:4] == ["stick", "slip-", "stick", "slip-"]
    assert len(got) == len(expected)
    assert np.max(np.abs(np.array(got) - expected)) < 1e-9
    # riding the belt, the friction holds the spring: f(Y1) = -k x (it pulls the block on)
    i = np.flatnonzero((r.t > expected[2] + 1e-3) & (r.t < expected[3] - 1e-3))
    assert np.allclose(r["f(Y1)"][i], -k * r["x(a)"][i], rtol=0, atol=1e-9)
    assert np.all(np.abs(r["f(Y1)"][i]) <= fs + 1e-9)


# --- a mass dropped onto a spring-damper stop -------------------------------------


def test_mass_dropped_onto_a_spring_damper_stop():
    """Free fall through the gap h, contact m p'' + d p' + k p = m g (p the penetration)
    from p = 0, p' = v0 = g t_c, released when the contact force k p + d p' falls to zero
    (it never pulls), then free flight until the mass is back at the gap."""
    from scipy.optimize import brentq

    m, k, d, h, g = 2.0, 8.0e4, 40.0, 0.05, 9.81
    tc = math.sqrt(2 * h / g)
    v0 = g * tc
    wn = math.sqrt(k / m)
    zeta = d / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    peq = m * g / k
    A, B = -peq, (v0 - zeta * wn * peq) / wd

    def p(s):
        return peq + math.exp(-zeta * wn * s) * (A * math.cos(wd * s) + B * math.sin(wd * s))

    def dp(s):
        e = math.exp(-zeta * wn * s)
        return e * ((-zeta * wn * A + wd * B) * math.cos(wd * s)
                    + (-zeta * wn * B - wd * A) * math.sin(wd * s))

    def force(s):
        return k * p(s) + d * dp(s)

    # the force is first zero again after p' < 0, within the first half period
    s_rel = brentq(force, 0.5 * math.pi / wd, 1.5 * math.pi / wd, xtol=1e-15)
    p_rel, v_rel = p(s_rel), dp(s_rel)
    assert p_rel > 0 and v_rel < 0  # released while still penetrated, moving up
    # then free flight: p_rel + v_rel s + g s^2 / 2 = 0 (back at the gap)
    s_free = (-v_rel - math.sqrt(v_rel ** 2 - 2 * g * p_rel)) / g
    expected = [tc, tc + s_rel, tc + s_rel + s_free]
    net = parse_netlist(f"M1 a {m}\nF1 a 0 {-m * g}\nG1 a 0 k={k} d={d} gap={h}")
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)", "f(G1)"], t_end=0.25, dt=1e-3)
    first = r.events[:3]
    assert [e.after for e in first] == ["contact (closing side)", "released (closing side)",
                                        "free"]
    assert np.max(np.abs(np.array([e.time for e in first]) - expected)) < 1e-9
    # the rebound speed at the gap, against the closed form
    v_gap = -(v_rel + g * s_free)  # upward speed
    j = np.searchsorted(r.t, expected[2])
    t_after = r.t[j]
    v_expected = v_gap - g * (t_after - expected[2])
    assert -r["v(a)"][j] == pytest.approx(-v_expected, rel=1e-9)
    assert v_gap < v0  # the damper took energy


def test_a_mass_rattling_in_a_two_sided_stop():
    """Free travel 2 gap between two undamped contacts of stiffness k: at speed v0 the mass
    flies gap / v0 to the first wall, stays pi / w in contact (a half oscillation, leaving
    at -v0 where it came in), flies 2 gap / v0 to the other wall, and so on."""
    m, k, gap, v0 = 1.0, 1.0e4, 0.1, 1.0
    w = math.sqrt(k / m)
    contact = math.pi / w
    starts = [gap / v0 + n * (contact + 2 * gap / v0) for n in range(4)]
    net = parse_netlist(f"M1 a {m}\nG1 a 0 k={k} gap={gap} sides=2\n.ic v(a)={v0}")
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)"], t_end=starts[-1] + 0.01, dt=1e-3)
    closes = [e for e in r.events if e.after.startswith("contact")]
    assert [e.after for e in closes] == ["contact (opening side)", "contact (closing side)"] * 2
    assert np.max(np.abs(np.array([e.time for e in closes]) - starts)) < 1e-9
    leaves = [e.time for e in r.events if e.before.startswith("contact")]
    assert np.max(np.abs(np.array(leaves) - (np.array(starts[:3]) + contact))) < 1e-9
    free = r.t < starts[0]
    assert np.allclose(r["x(a)"][free], v0 * r.t[free], rtol=1e-13)


@pytest.mark.parametrize("dt", [0.002, 0.0005])
def test_a_two_sided_stop_without_a_gap_is_a_linear_spring(dt):
    """A two-sided stop with gap 0 and no damping pushes back ``-k x`` on either side: a
    linear spring.  So the mass on it, pulled through ``K0`` by a point moving
    ``x_p = A (1 - cos W t)`` (a velocity source ``0.2 sin W t``, ``A = 0.2 / W``), follows
    ``x'' + w^2 x = (K0 A / m)(1 - cos W t)`` from rest, ``w^2 = (K0 + k) / m`` (by hand):
    ``x = (K0 A / m) [1/w^2 - cos(W t)/(w^2 - W^2) - (1/w^2 - 1/(w^2 - W^2)) cos(w t)]``.
    Its contacts change sides at every zero crossing, where the contact's release and
    the released phase's pressing again meet at one force; the root's residual left the
    force pushing by more than its rounding band (the band shrinks with the penetration,
    0 here), and on this grid the two phases handed the instant back and forth until
    the Zeno watch refused the run."""
    m, k0, k = 1.0, 10.0, 1000.0
    W = 2 * math.pi
    A = 0.2 / W
    net = parse_netlist(f"V1 p 0 SIN(0 0.2 1)\nK0 p a {k0}\nM1 a {m}\n"
                        f"G1 a 0 k={k} gap=0 sides=2")
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=3.0, dt=dt, energy=True)
    w2 = (k0 + k) / m
    t = r.t
    expected = k0 * A / m * (1 / w2 - np.cos(W * t) / (w2 - W**2)
                             - (1 / w2 - 1 / (w2 - W**2)) * np.cos(math.sqrt(w2) * t))
    # (the event engine takes the source linear between grid samples: second order in
    # the drive's W dt, 1.6e-6 and 1.0e-7 of the range seen at these steps)
    assert np.max(np.abs(r["x(a)"] - expected)) < 0.1 * (W * dt) ** 2 * np.ptp(expected)
    assert abs(r.energy.relative) < 1e-10
    sides = [e.after for e in r.events if e.after.startswith("contact")]
    assert len(sides) >= 6 and all(a != b for a, b in itertools.pairwise(sides))


def test_stop_energy_is_stored_plus_dissipated():
    m, k, d, h, g = 1.0, 1.0e4, 10.0, 0.01, 9.81
    net = parse_netlist(f"M1 a {m}\nF1 a 0 {-m * g}\nG1 a 0 k={k} d={d} gap={h}")
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)", "x(G1)"], t_end=2.0, dt=1e-3)
    kinetic = 0.5 * m * r["v(a)"] ** 2
    work_of_gravity = -m * g * r["x(a)"]
    # energy into the stop (stored in the contact spring + dissipated) closes the balance
    assert np.max(np.abs(work_of_gravity - kinetic - r.dissipated["G1"])) < 1e-9
    # at rest on the stop: penetration m g / k, and all the rest was dissipated
    assert r["x(a)"][-1] == pytest.approx(-h - m * g / k, rel=1e-4)


# --- Modelica MSL's ElastoGap example -------------------------------------------------


def test_msl_elastogap_example():
    """Modelica.Mechanics.Translational.Examples.ElastoGap: a 1 kg mass at s = 2 m
    between two elasto-gaps (c = 10 N/m, d = 1.5 N s/m, s_rel0 = 1.5 m) to walls at
    -2 and +2 m, beside a mass held by two spring-dampers (c = 10, d = 1.5).  Its
    documentation: gap 1 lifts off at s > -0.5 m and gap 2 at s < +0.5 m, so the
    mass moves freely while -0.5 < s < 0.5, and the gaps lower the eigenfrequency.

    In node displacements y = s - 2: gap 2 overlaps by 1.5 m at the start (a
    negative gap), gap 1 closes when y < -2.5 m."""
    net = read_netlist(NETLISTS / "msl" / "elastogap.net")  # the shipped example
    assert [(e.name, e.nodes) for e in net.elements] == [
        ("M2", ("b",)), ("G1", ("b", "0")), ("G2", ("0", "b"))]
    r = simulate_nonlinear(net, outputs=["x(b)", "f(G1)", "f(G2)"], t_end=5.0, dt=0.005)
    s = r["x(b)"] + 2.0
    free = (s > -0.5 + 1e-9) & (s < 0.5 - 1e-9)
    assert free.any()
    assert np.all(r["f(G1)"][free] == 0) and np.all(r["f(G2)"][free] == 0)
    # the spring-damper mass: m y'' + 3 y' + 20 y = 0 in s, zero crossings pi / w_d apart
    wd = math.sqrt(20 - 1.5 ** 2)
    crossings = r.t[1:][np.diff(np.sign(s)) != 0]
    assert crossings.size >= 2
    assert crossings[1] - crossings[0] > math.pi / wd  # a lower eigenfrequency


def test_msl_brake_example():
    """Modelica.Mechanics.Translational.Examples.Brake: a 1 kg mass at 1 m/s; at 0.1 s a
    brake (mu = 0.5, peak 1, normal force fn_max 1 N times the step of height 2) acts.
    Its documentation: the mass decelerates until it arrives at rest and remains at rest.
    Here the run starts when the brake acts (the first 0.1 s is free flight at 1 m/s):
    a friction mu N = 1 N stops it after m v / (mu N) = 1 s, 0.5 m on, for good."""
    net = read_netlist(NETLISTS / "msl" / "brake.net")  # the shipped example
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)", "f(Y1)"], t_end=3.0, dt=0.01)
    assert [e.after for e in r.events] == ["stick"]
    assert abs(r.events[0].time - 1.0) < 1e-9
    resting = r.t > 1.0 + 1e-9
    assert np.all(r["v(a)"][resting] == 0) and np.all(r["f(Y1)"][resting] == 0)
    assert r["x(a)"][-1] == pytest.approx(0.5, abs=1e-12)
    moving = r.t < 1.0
    assert np.allclose(r["v(a)"][moving], 1.0 - r.t[moving], rtol=0, atol=1e-13)


def test_msl_brake_example_with_its_onset_in_time():
    """The same example from t = 0 (netlists/msl/brake_onset.net): the normal force is a
    spring's, stretched 2 m in 1 ms from 0.1 s by a velocity source, so N = 2000 (t - 0.1)
    N over the rise, then 2 N.  By hand: v = 1 over 0..0.1 s, 1 - 500 (t - 0.1)^2 over the
    rise (mu N / m = 1000 (t - 0.1)), then 1 m/s^2 of deceleration from 0.9995 m/s: at rest
    at 0.1 + 0.001 + 0.9995 = 1.1005 s, x = 0.1 + (0.001 - 1e-9 * 500 / 3) + 0.9995^2 / 2."""
    net = read_netlist(NETLISTS / "msl" / "brake_onset.net")  # the shipped example
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)", "f(KN)"], t_end=2.0, dt=0.001)
    assert [(e.name, e.after) for e in r.events] == [("Y1", "stick")]
    assert abs(r.events[0].time - 1.1005) < 1e-9
    x_stop = 0.1 + (0.001 - 1e-9 * 500 / 3) + 0.9995 ** 2 / 2
    resting = r.t > 1.1005 + 1e-9
    assert np.all(r["v(a)"][resting] == 0)
    assert np.max(np.abs(r["x(a)"][resting] - x_stop)) < 1e-12
    free = r.t <= 0.1
    assert np.all(r["v(a)"][free] == 1.0) and np.all(r["f(KN)"][free] == 0)
    braking = (r.t > 0.101 + 1e-9) & (r.t < 1.1005)
    assert np.allclose(r["v(a)"][braking], 0.9995 - (r.t[braking] - 0.101), rtol=0, atol=1e-12)
    assert np.allclose(r["f(KN)"][r.t > 0.101 + 1e-9], 2.0, rtol=0, atol=1e-12)


# --- refusals ----------------------------------------------------------------------------


def test_the_event_budget_is_counted_before_it_is_spent():
    net = parse_netlist("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=0.01\n.ic x(K1)=0.1")
    with pytest.raises(ResourceError, match="event budget of 5"):
        simulate_nonlinear(net, t_end=20.0, dt=0.01, max_events=5)


def test_chattering_is_stopped_with_a_message():
    """A friction whose kinetic force exceeds its static one (the netlist refuses it;
    here it is given to the engine directly) has no consistent phase: stuck, the
    spring's 10 N beats Fs = 5 N; slipping, Fk = 20 N reverses the slip at once.
    The engine stops at t = 0 and says so, instead of flipping for ever."""
    from ve_circuits.timedomain.friction import EventSystem, Nonlinear, simulate_events

    k = 100.0
    system = EventSystem(np.array([[0.0, -1.0], [k, 0.0]]), np.zeros((2, 0)),
                         np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 0)),
                         np.eye(2), np.zeros((2, 0)), np.zeros((2, 1)),
                         (Nonlinear("Y1", "friction", fs=5.0, fk=20.0),))
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ChatteringError, match=r"chattering.*t = 0 s|t = 0 s.*chattering"):
        simulate_events(system, t, np.zeros((11, 0)), z0=np.array([0.0, 10.0, 0.0]))


def test_zeno_events_are_stopped_with_a_message():
    """Events closer together than the Zeno span: a block bouncing on a stop
    (contacts every few ms) with a span of 1 s for 3 events is refused, naming it."""
    net = parse_netlist("M1 a 1\nF1 a 0 -9.81\nG1 a 0 k=1e6 d=50 gap=0.1")
    from ve_circuits.timedomain.friction import simulate_events
    from ve_circuits.timedomain.netfriction import event_system

    system = event_system(net).system
    t = np.linspace(0.0, 1.0, 1001)
    with pytest.raises(ChatteringError, match=r"Zeno.*G1"):
        simulate_events(system, t, np.full((t.size, 1), -9.81), z0=np.zeros(2),
                        zeno_count=3, zeno_span=1.0)


def test_the_small_exponential_matches_scipy_and_a_closed_form():
    import scipy.linalg as sla

    from ve_circuits.numerics.expm_small import expm_small

    rng = np.random.default_rng(7)
    for scale in (0.01, 1.0, 20.0):
        M = rng.standard_normal((7, 7)) * scale / 3
        assert np.allclose(expm_small(M), sla.expm(M), rtol=1e-13, atol=1e-13 *
                           np.abs(sla.expm(M)).max())
    w, t = 1234.5, 0.37  # a rotation: exp([[0, w], [-w, 0]] t) is cos/sin of w t
    E = expm_small(np.array([[0.0, w], [-w, 0.0]]) * t)
    assert np.allclose(E, [[math.cos(w * t), math.sin(w * t)],
                           [-math.sin(w * t), math.cos(w * t)]], rtol=0, atol=1e-12)


def test_two_masses_stuck_together_until_the_ramp_force_breaks_them_apart():
    """A ramp force F = r t on mass 1, friction Fs between masses 1 and 2 (no frame):
    stuck, both accelerate at F / (m1 + m2) and the friction carries m2 F / (m1 + m2),
    so they part at t* = Fs (m1 + m2) / (m2 r); then mass 2 is dragged by Fk alone."""
    m1, m2, r, fs, fk = 2.0, 3.0, 10.0, 4.0, 2.5
    t_star = fs * (m1 + m2) / (m2 * r)
    net = parse_netlist(f"M1 a {m1}\nM2 b {m2}\nY1 a b Fs={fs} Fk={fk}\n"
                        f"F1 a 0 PWL(0 0 10 {10 * r})")
    out = simulate_nonlinear(net, outputs=["v(a)", "v(b)", "f(Y1)"], t_end=2.0, dt=0.01)
    assert [e.after for e in out.events] == ["slip+"]
    assert abs(out.events[0].time - t_star) < 1e-9
    stuck = out.t < t_star - 1e-6
    assert np.allclose(out["v(a)"][stuck], out["v(b)"][stuck], rtol=0, atol=1e-12)
    assert np.allclose(out["v(a)"][stuck], r * out.t[stuck] ** 2 / (2 * (m1 + m2)), rtol=1e-12,
                       atol=1e-15)
    after = out.t > t_star + 1e-6
    v_star = r * t_star ** 2 / (2 * (m1 + m2))
    assert np.allclose(out["v(b)"][after], v_star + fk / m2 * (out.t[after] - t_star),
                       rtol=1e-12)
    assert np.allclose(out["f(Y1)"][after], fk, rtol=1e-12)


def test_a_block_riding_an_accelerating_belt_slips_where_the_closed_form_says():
    """A belt speeding up at a (a velocity source PWL), a block on a spring riding it:
    stuck, x = a t^2 / 2 and the friction carries k x + m a; it slips when that reaches
    Fs, at t* = sqrt(2 (Fs - m a) / (k a)) (the constraint's du/dt term at work)."""
    m, k, a, fs = 1.0, 50.0, 2.0, 6.0
    t_star = math.sqrt(2 * (fs - m * a) / (k * a))
    net = parse_netlist(f"M1 m {m}\nK1 m 0 {k}\nY1 m belt Fs={fs}\n"
                        f"V1 belt 0 PWL(0 0 10 {10 * a})")
    out = simulate_nonlinear(net, outputs=["x(m)", "f(Y1)"], t_end=0.6, dt=0.01)
    assert out.events[0].after == "slip-"
    assert abs(out.events[0].time - t_star) < 1e-9
    stuck = out.t < t_star - 1e-6
    assert np.allclose(out["x(m)"][stuck], a * out.t[stuck] ** 2 / 2, rtol=1e-12, atol=1e-15)
    assert np.allclose(-out["f(Y1)"][stuck], k * out["x(m)"][stuck] + m * a, rtol=1e-11)


def test_property_every_coulomb_oscillator_reverses_on_time_and_ends_in_the_band():
    """For any mass, stiffness, friction forces (Fk <= Fs) and start, the reversals come
    every pi / w and the block ends stuck inside |k x| <= Fs where the arcs say."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=6, deadline=None, derandomize=True)
    @given(m=st.floats(0.1, 10.0), k=st.floats(10.0, 1e4), fk=st.floats(0.1, 5.0),
           ratio=st.floats(1.0, 2.0), reversals=st.integers(1, 6), side=st.sampled_from([-1, 1]))
    def check(m, k, fk, ratio, reversals, side):
        fs = fk * ratio
        x0 = side * (fs / k + (2 * reversals - 1) * fk / k + 0.37 * fk / k)
        times, xs = _coulomb_closed_form(m, k, fs, fk, x0)
        w = math.sqrt(k / m)
        net = parse_netlist(f"M1 a {m!r}\nK1 a 0 {k!r}\nY1 a 0 Fs={fs!r} Fk={fk!r}\n"
                            f".ic x(K1)={x0!r}")
        r = simulate_nonlinear(net, outputs=["x(a)"], t_end=times[-1] + 2 / w,
                               dt=math.pi / w / 7.3)
        sticks = np.array([e.time for e in r.events if e.after == "stick"])
        assert sticks.size == len(times)
        assert np.max(np.abs(sticks - times)) < 1e-9 * max(1.0, times[-1])
        assert k * abs(r["x(a)"][-1]) <= fs * (1 + 1e-12)
        assert r["x(a)"][-1] == pytest.approx(xs[-1], abs=1e-12 * abs(x0))

    check()


def test_the_energy_balance_closes_with_friction_contacts_dashpots_and_a_sine_force():
    """Work of the force = stored (masses, springs) + dashpot + friction + stop energy,
    each integrated on its own; with every kind of dissipation the sum closes."""
    net = parse_netlist("M1 a 1\nK1 a b 100\nM2 b 2\nK2 b 0 50\nD1 b 0 3\n"
                        "Y1 a 0 Fs=1.5 Fk=1 c=0.3\nG1 b 0 k=1e4 d=20 gap=0.01\n"
                        "F1 a 0 SIN(0 20 1.3)\n")
    r = simulate_nonlinear(net, outputs=["x(a)", "v(a)", "v(b)", "f(K1)", "f(K2)"],
                           t_end=5.0, dt=0.005, energy=True)
    assert len(r.events) > 10  # sticks, slips and contacts all happen
    assert {e.name for e in r.events} == {"Y1", "G1"}
    e = r.energy
    assert e.relative < 1e-9
    # the stored energy, computed here from the outputs, is the balance's
    mine = 0.5 * r["v(a)"] ** 2 + r["v(b)"] ** 2 + 0.5 * r["f(K1)"] ** 2 / 100 \
        + 0.5 * r["f(K2)"] ** 2 / 50
    assert np.allclose(sum(e.stored.values()), mine, rtol=1e-12, atol=1e-12)
    assert e.work["F1"][-1] > 0 and e.dissipated["D1"][-1] > 0 and e.taken["Y1"][-1] > 0


def test_the_energy_balance_refuses_kinds_it_does_not_cover():
    from ve_circuits.errors import AnalysisError

    net = parse_netlist("M1 a 1\nB1 a 0 0.5\nK1 a 0 400\nY1 a 0 Fs=1\n.ic x(K1)=0.1")
    with pytest.raises(AnalysisError, match="inerter B1 is not covered"):
        simulate_nonlinear(net, t_end=0.1, energy=True)


def test_a_velocity_sources_work_is_in_the_balance():
    """A 0.5 m/s source drags a 1 kg block through a dashpot (c = 2) against 0.4 N of dry
    friction.  By hand: it slips at once (the dashpot's 1 N beats 0.4 N), ``v' = 0.6 - 2 v``,
    ``v = 0.3 (1 - e^{-2t})``; the source's force ``c (0.5 - v) = 0.4 + 0.6 e^{-2t}``, its
    work ``0.5 int F dt``, the dashpot's ``int c (0.5 - v)^2 dt``, the friction's ``0.4 x``."""
    net = parse_netlist("V1 d 0 0.5\nD1 d a 2\nM1 a 1\nY1 a 0 Fs=0.4\n")
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=2.0, dt=1e-3, energy=True)
    t = r.energy.t
    e2 = np.exp(-2 * t)
    work = 0.5 * (0.4 * t + 0.3 * (1 - e2))
    # c (0.2 + 0.3 e^{-2t})^2 = c (0.04 + 0.12 e^{-2t} + 0.09 e^{-4t}), integrated
    dashpot = 2 * (0.04 * t + 0.12 * (1 - e2) / 2 + 0.09 * (1 - e2 ** 2) / 4)
    x = 0.3 * t - 0.15 * (1 - e2)
    assert not r.events
    assert np.max(np.abs(r.energy.work["V1"] - work)) < 1e-12
    assert np.max(np.abs(r.energy.dissipated["D1"] - dashpot)) < 1e-12
    assert np.max(np.abs(r.energy.taken["Y1"] - 0.4 * x)) < 1e-12
    assert r.energy.relative < 1e-12


def test_the_belt_drives_stick_slip_and_the_balance_closes():
    # the belt of benchmarks/nonlinear.py: its work goes into the friction, the spring
    # and the block, stick phase after slip phase (the balance is the law checked)
    net = parse_netlist("M1 a 1\nK1 a 0 400\nY1 a belt Fs=10 Fk=6\nV1 belt 0 0.1")
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=3.0, dt=1e-3, energy=True)
    assert len(r.events) > 10 and r.energy.relative < 1e-11
    assert r.energy.work["V1"][-1] > 0 and r.energy.taken["Y1"][-1] > 0


def test_many_reversals_on_a_coarse_grid_follow_the_arcs_at_every_grid_time():
    """A lightly damped Coulomb oscillator over 400 reversals on a grid of 3.7 steps a
    half cycle (so each solution piece spans several grid steps, its grid samples made
    from the piece at the end): every grid sample on its harmonic arc about +-F/k, the
    reversals at n pi / w, the friction's work F times the distance slid."""
    m, k, f, x0 = 1.0, 1.0e4, 1.0e-3, 0.5
    w = math.sqrt(k / m)
    half = math.pi / w
    n = 400
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a 0 Fs={f}\n.ic x(K1)={x0}")
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=(n + 0.5) * half, dt=half / 3.7)
    sticks = np.array([e.time for e in r.events if e.after == "stick"])
    assert sticks.size == n
    assert np.max(np.abs(sticks - half * np.arange(1, n + 1))) < 1e-9
    # the arc of half cycle j starts at x_j and turns about c_j = sign(x_j) F / k
    ends = [x0]
    for _ in range(n + 1):
        ends.append(2 * math.copysign(f / k, ends[-1]) - ends[-1])
    j = np.minimum((r.t / half).astype(int), n)
    start = np.array(ends)[j]
    centre = np.sign(start) * f / k
    expected = centre + (start - centre) * np.cos(w * (r.t - j * half))
    assert np.max(np.abs(r["x(a)"] - expected)) < 1e-10
    # each whole half cycle slides 2 |x_j - c_j|; the last part from x_n to where it ends
    slid = 2 * np.sum(np.abs(np.array(ends[:n]) - np.sign(ends[:n]) * f / k)) \
        + abs(expected[-1] - ends[n])
    assert r.dissipated["Y1"][-1] == pytest.approx(f * slid, rel=1e-9)


# --- a chain of frictions all at their break-away force at once --------------------


def _breakaway_chain(n: int, k: float, fs: float, m: float) -> str:
    """``n`` blocks in a chain (springs ``k`` between them, the last to the frame, the
    first pulled by a velocity ramp 0 -> 0.1 m/s over 1 s through ``K0``), each on a
    Coulomb friction ``Fs = Fk = fs``, the springs' stretches set so that every block's
    net spring force is exactly ``fs`` forwards at t = 0: every block at its break-away."""
    lines = ["V1 p 0 PWL(0 0 1 0.1)", f"K0 p n1 {k}"]
    for i in range(1, n + 1):
        lines += [f"M{i} n{i} {m}", f"Y{i} n{i} 0 Fs={fs}"]
        lines.append(f"K{i} n{i} n{i + 1} {k}" if i < n else f"K{i} n{i} 0 {k}")
    lines.append(".ic " + " ".join(f"x(K{i})={(n - i) * fs / k!r}" for i in range(n)))
    return "\n".join(lines)


@pytest.mark.parametrize("dt", [0.001, 0.0005])
def test_a_chain_at_its_breakaway_slips_as_the_frictionless_chain(dt):
    """Every block at exactly its break-away force and Fs = Fk: as the pull starts, each
    block's friction is a constant Fk that the initial spring forces balance, so while
    they all slide forwards the deviations from the start obey the *frictionless* chain,
    ``m d'' = -K d + k x_p(t) e_1`` with ``x_p = 0.05 t^2``, from rest: in each mode
    ``q'' + w^2 q = 0.05 b t^2``, ``q = 0.05 b (t^2/w^2 - 2/w^4 (1 - cos w t))`` (by hand).
    Its velocities stay positive here, so no block sticks again.  The pull reaches the
    n-th block at order t^(2n): the far blocks leave their stick band at so high an order
    that rounding hid the sign, and the engine handed one block's instant back and forth
    between stick and slip until the Zeno watch refused the run ("chattering"), or on
    another grid took stick/slip events that are not there."""
    n, k, fs, m = 6, 100.0, 1.0, 1.0
    r = simulate_nonlinear(parse_netlist(_breakaway_chain(n, k, fs, m)),
                           outputs=[f"x(n{i})" for i in range(1, n + 1)], t_end=1.0, dt=dt,
                           energy=True)
    assert [(e.name, e.after) for e in r.events] == [(f"Y{i}", "slip+")
                                                     for i in range(1, n + 1)]
    K = 2 * k * np.eye(n) - k * (np.eye(n, k=1) + np.eye(n, k=-1))
    w2, Phi = np.linalg.eigh(K / m)
    b = Phi[0] * k / m  # the pull on block 1 in each mode
    T = r.t[:, None]
    q = 0.05 * b * (T**2 / w2 - 2 / w2**2 * (1 - np.cos(np.sqrt(w2) * T)))
    expected = q @ Phi.T
    assert np.all(np.diff(expected, axis=0) > -1e-15)  # (all moving forwards: no stick)
    got = r.y - r.y[0]
    assert np.max(np.abs(got - expected)) < 1e-9 * np.ptp(expected)
    assert abs(r.energy.relative) < 1e-10
