"""The piecewise-linear (switched) engine: known answers and an independent integrator.

Known answers: a mass bouncing on a one-sided spring (period in closed form);
a half-wave rectifier (the check valve's electrical analogue) whose off pieces
are exact exponential decays.  Reference: scipy's solve_ivp with event location
(Radau, tight tolerances) on the same piecewise-linear input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ve_circuits.timedomain.switching import (
    SwitchedMode,
    periodic_switched,
    simulate_switched,
    tabulate,
)


def _ball(m=2.0, k=5e3, g=9.81):
    def build(on):
        kk = k if on[0] else 0.0
        return SwitchedMode(np.array([[0.0, 1.0], [-kk / m, 0.0]]), np.array([[0.0], [-g]]),
                            np.eye(2), np.zeros((2, 1)), np.array([[-1.0, 0.0]]),
                            np.zeros((1, 1)))
    return tabulate(("contact",), build)


def test_bouncing_mass_period_in_closed_form():
    m, k, g, h0 = 2.0, 5e3, 9.81, 0.3
    t_fall = math.sqrt(2 * h0 / g)
    v0 = math.sqrt(2 * g * h0)
    w = math.sqrt(k / m)
    # in contact x'' = -w^2 x - g from x = 0, x' = -v0: back at x = 0 after
    t_contact = (math.pi + 2 * math.atan(g / (w * v0))) / w
    period = 2 * t_fall + t_contact
    t = np.linspace(0.0, 5 * period, 2001)  # step ~ 1/8 of the contact time
    r = simulate_switched(_ball(m, k, g), t, np.ones((t.size, 1)), x0=np.array([h0, 0.0]),
                          time_tol=1e-12)
    on_times = np.array([e.time for e in r.events if e.on])
    off_times = np.array([e.time for e in r.events if not e.on])
    expected_on = t_fall + period * np.arange(on_times.size)
    assert on_times.size >= 5
    np.testing.assert_allclose(on_times, expected_on, atol=1e-9)
    np.testing.assert_allclose(off_times - on_times[: off_times.size], t_contact, atol=1e-9)
    # energy is conserved across every switch (no state jump, elastic contact)
    x, v = r.x[:, 0], r.x[:, 1]
    energy = 0.5 * m * v**2 + m * g * x + 0.5 * k * np.minimum(x, 0.0) ** 2
    np.testing.assert_allclose(energy, m * g * h0, rtol=1e-9)


def _rectifier(r_on=10.0, r_load=1e3, c=1e-4, v_drop=0.7):
    def build(on):
        g = 1 / r_on if on[0] else 0.0
        A = np.array([[-(g + 1 / r_load) / c]])
        B = np.array([[g / c, -g * v_drop / c]])
        return SwitchedMode(A, B, np.eye(1), np.zeros((1, 2)), np.array([[-1.0]]),
                            np.array([[1.0, -v_drop]]))
    return tabulate(("diode",), build)


def _source(t, amp=10.0, f=50.0):
    return np.column_stack((amp * np.sin(2 * math.pi * f * t), np.ones_like(t)))


@pytest.mark.slow
def test_half_wave_rectifier_against_solve_ivp_with_events():
    r_on, r_load, c, v_drop = 10.0, 1e3, 1e-4, 0.7
    t = np.linspace(0.0, 0.1, 801)
    u = _source(t)
    got = simulate_switched(_rectifier(r_on, r_load, c, v_drop), t, u, x0=np.zeros(1),
                            time_tol=1e-12)

    def vs(tt):
        return np.interp(tt, t, u[:, 0])  # the same piecewise-linear input

    def rhs(tt, y, on):
        g = 1 / r_on if on else 0.0
        return [(g * (vs(tt) - v_drop - y[0]) - y[0] / r_load) / c]

    def crossing(tt, y, on):
        return vs(tt) - v_drop - y[0]

    crossing.terminal = True
    ts, now, y, on, switches = [], 0.0, [0.0], False, []
    while now < t[-1]:
        sol = solve_ivp(rhs, (now, t[-1]), y, args=(on,), method="Radau", rtol=1e-11,
                        atol=1e-13, events=crossing, dense_output=True, max_step=1e-4,
                        first_step=1e-9)
        end = sol.t[-1]
        ts.append((now, end, sol.sol))
        if sol.status == 1:
            switches.append(end)
            on, y, now = not on, sol.y[:, -1], end + 1e-12
        else:
            break
    ref = np.empty(t.size)
    for a, b, dense in ts:
        inside = (t >= a) & (t <= b)
        ref[inside] = dense(t[inside])[0]
    np.testing.assert_allclose(got.x[:, 0], ref, atol=2e-6 * 10)
    ours = np.array([e.time for e in got.events])
    assert ours.size == len(switches) >= 8
    np.testing.assert_allclose(ours, switches, atol=1e-7)


def test_rectifier_off_pieces_are_exact_exponential_decays():
    r_load, c = 1e3, 1e-4
    t = np.linspace(0.0, 0.06, 241)
    got = simulate_switched(_rectifier(r_load=r_load, c=c), t, _source(t), x0=np.zeros(1),
                            time_tol=1e-12)
    offs = [e.time for e in got.events if not e.on]
    ons = [e.time for e in got.events if e.on][1:]
    assert len(offs) >= 2
    for t_off, t_on in zip(offs, ons, strict=False):
        inside = (t > t_off) & (t < t_on)
        k_off = np.searchsorted(t, t_off)
        v_at_grid = got.x[k_off, 0]
        expected = v_at_grid * np.exp(-(t[inside] - t[k_off]) / (r_load * c))
        np.testing.assert_allclose(got.x[inside, 0], expected, rtol=1e-10)
        # at the switch-on the diode sees exactly its forward drop
        vs = np.interp(t_on, t, _source(t)[:, 0])
        v_cap = v_at_grid * math.exp(-(t_on - t[k_off]) / (r_load * c))
        assert vs - 0.7 - v_cap == pytest.approx(0.0, abs=1e-6)


def test_periodic_steady_state_of_the_rectifier_repeats():
    t = np.linspace(0.0, 0.02, 161)
    u = _source(t)
    r, periods = periodic_switched(_rectifier(), t, u, x0=np.zeros(1), tol=1e-10)
    assert periods > 3
    assert r.x[-1, 0] == pytest.approx(r.x[0, 0], rel=1e-9)


def test_chattering_and_bad_grids_are_refused():
    with pytest.raises(ValueError, match="strictly increasing"):
        simulate_switched(_ball(), np.array([0.0, 0.0, 1.0]), np.ones((3, 1)),
                          x0=np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        simulate_switched(_ball(), np.linspace(0, 1, 5), np.ones((4, 1)),
                          x0=np.array([1.0, 0.0]))
    # a switch whose either state drives it back across (sliding mode) chatters: refused
    def build(on):
        return SwitchedMode(np.zeros((1, 1)), np.array([[-1.0 if on[0] else 1.0]]),
                            np.eye(1), np.zeros((1, 1)), np.eye(1), np.zeros((1, 1)))

    sliding = tabulate(("relay",), build)
    with pytest.raises(ValueError, match="chattering"):
        simulate_switched(sliding, np.linspace(0, 1, 3), np.ones((3, 1)), x0=np.array([0.25]),
                          max_switches_per_step=8)
