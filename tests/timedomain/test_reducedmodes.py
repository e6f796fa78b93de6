"""Guards bounded over a grid step (timedomain/reducedmodes.py, the large-system friction loop).

A guard of a large network along one piece is ``Re(sum c d e^(lam tau)) + P(tau)``; a dip
below zero that starts and ends inside one grid step must be found, not skipped.  The
closed forms here are written out by hand; the engine check compares a coarse grid with a
16x finer one (the inputs are exact on both: a triangle velocity with its corners on the
coarse grid), so every event the coarse grid's steps hide shows as a difference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.timedomain.reducedmodes import GuardPiece, earliest_dip


def _cosine_piece(omega: float, tau0: float, level: float, h: float) -> GuardPiece:
    """g(tau) = level - cos(omega (tau - tau0)) as one oscillating mode pair."""
    # -cos(w (t - t0)) = Re(-e^(-i w t0) e^(i w t)): one complex mode is enough for Re
    return GuardPiece(np.array([[-np.exp(-1j * omega * tau0)]]), np.ones(1, complex),
                      np.array([1j * omega]), np.array([[level, 0, 0, 0, 0, 0, 0]]), h)


def test_a_dip_inside_a_step_is_found_where_the_closed_form_says():
    from scipy.optimize import brentq

    omega, tau0, level, h = 800.0, 0.004, 0.95, 0.0094  # a 7.9 ms oscillation, a 9.4 ms step
    p = _cosine_piece(omega, tau0, level, h)

    def g(tau):
        return float(p(tau, 0))

    assert g(0.0) > 0 and g(h) > 0  # both ends of the step say nothing
    dip = earliest_dip(g, p, 0, 0.0, h, g(0.0), g(h), 1e-12, h / 64)
    assert dip is not None
    root = brentq(g, dip[0], dip[1], xtol=1e-15)
    assert root == pytest.approx(tau0 - math.acos(level) / omega, abs=1e-13)  # by hand


def test_a_guard_that_stays_positive_is_ruled_out_without_sampling():
    calls = []
    p = _cosine_piece(800.0, 0.004, 1.05, 0.0094)  # 1.05 - cos >= 0.05 everywhere

    def g(tau):
        calls.append(tau)
        return float(p(tau, 0))

    assert earliest_dip(g, p, 0, 0.0, 0.0094, g(0.0), g(0.0094), 1e-12, 0.0094 / 64) is None
    assert len(calls) - 2 < 64  # the bounds ruled most of the step out, not 64 samples


def test_property_the_bounds_hold_and_no_dip_deeper_than_the_graze_is_missed():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=40, deadline=None)
    @given(st.lists(st.tuples(st.floats(-3, 0), st.floats(-900, 900), st.floats(-1, 1),
                              st.floats(-1, 1)), min_size=1, max_size=5),
           st.floats(-0.5, 2.0), st.floats(-20, 20))
    def check(modes, level, slope):
        h = 0.01
        lam = np.array([complex(a, b) for a, b, _, _ in modes])
        c = np.array([[complex(x, y) for _, _, x, y in modes]])
        p = GuardPiece(c, np.ones(lam.size, complex), lam,
                       np.array([[level, slope, 0, 0, 0, 0, 0]]), h)
        fine = np.linspace(0.0, h, 2001)
        values = (c[0] @ np.exp(np.outer(lam, fine))).real + level + slope * fine  # by hand
        # the derivative bounds hold on the fine grid (finite differences)
        d1 = np.abs(np.diff(values)) / np.diff(fine)
        assert np.all(d1 <= p.slope[0] * (1 + 1e-9) + 1e-9)

        def g(tau):
            return float(p(tau, 0))

        tol, width = 1e-9, h / 64
        if values[0] < -tol:
            return
        dip = earliest_dip(g, p, 0, 0.0, h, values[0], values[-1], tol, width)
        graze = p.curve[0] * width * width / 8 + tol
        if dip is None:
            assert values.min() >= -graze  # nothing deeper than a graze was missed
        else:
            assert g(dip[1]) < -tol <= g(dip[0])
            before = values[fine <= dip[0]]
            assert before.min() >= -graze  # nothing deeper earlier

    check()


def _chain(n: int):
    from ve_circuits.netlist.parser import parse_netlist

    lines = ["V1 n0 0 PWL(0 0 0.2 0.3 0.6 -0.3 1.0 0.3)"]
    for i in range(1, n + 1):
        lines += [f"K{i} n{i - 1} n{i} 2e6", f"M{i} n{i} 20", f"Y{i} n{i} 0 Fs=200"]
    lines.append(f"D1 n{n} 0 500")
    return parse_netlist("\n".join(lines))


def test_a_chain_with_friction_at_every_node_has_its_events_on_a_coarse_grid():
    """8 masses of 20 kg on 2e6 N/m springs (fastest mode ~630 rad/s: a 10 ms period)
    with 200 N of Coulomb friction at every node: a 20 ms grid hides stick/slip dips
    inside its steps, a 1.25 ms grid resolves them; the events must agree."""
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    runs = [simulate_nonlinear(_chain(8), outputs=["x(n8)"], t_end=0.8, dt=dt)
            for dt in (0.02, 0.02 / 16)]
    coarse, fine = ([(e.time, e.name, e.after) for e in r.events] for r in runs)
    assert len(coarse) > 20
    assert [e[1:] for e in coarse] == [e[1:] for e in fine]
    assert np.max(np.abs(np.array([e[0] for e in coarse]) - [e[0] for e in fine])) < 1e-9


def test_the_energy_balance_of_the_chain_closes_on_the_coarse_grid():
    """The same chain pushed by a force (the balance covers force sources): the work of
    the force, the frictions' and the dashpot's dissipation and the stored energy close
    on the 20 ms grid, its events those of the 1.25 ms grid (main: 39 of 53 events and a
    balance off by 7e-5; the force's work by one 6-point rule over two periods of the
    fastest mode: 3e-5)."""
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    lines = ["F1 n1 0 PWL(0 0 0.2 3000 0.6 -3000 1.0 3000)", "K0 n1 0 2e6"]
    for i in range(1, 9):
        if i > 1:
            lines.append(f"K{i} n{i - 1} n{i} 2e6")
        lines += [f"M{i} n{i} 20", f"Y{i} n{i} 0 Fs=200"]
    lines.append("D1 n8 0 500")
    runs = [simulate_nonlinear(parse_netlist("\n".join(lines)), outputs=["x(n8)"], t_end=0.8,
                               dt=dt, energy=True) for dt in (0.02, 0.02 / 16)]
    coarse, fine = ([(e.time, e.name, e.after) for e in r.events] for r in runs)
    assert len(coarse) > 40
    assert [e[1:] for e in coarse] == [e[1:] for e in fine]
    assert runs[0].energy.relative < 1e-9
    assert runs[0].energy.work["F1"][-1] > 0 and runs[0].energy.taken["Y1"][-1] > 0
