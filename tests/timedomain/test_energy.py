"""Energy balance: each term integrated on its own; the balance is the check."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import trapezoid

from ve_circuits.netlist.parser import parse_netlist, read_netlist
from ve_circuits.timedomain.energy import energy_balance, loop_area
from ve_circuits.timedomain.timeresponse import load_series, periodic_response, simulate

NETS = Path(__file__).resolve().parents[2] / "netlists"


@pytest.mark.parametrize("name", ["kelvin", "maxwell"])
def test_dead_weight_balance_and_independent_terms(name):
    net = read_netlist(NETS / f"{name}.net")
    r = simulate(net, outputs=["v(top)", "f(D0)", "f(K1)"], t_end=30.0, dt=0.001)
    e = energy_balance(r)
    assert e.relative_residual < 1e-9
    assert e.initial_stored == 0.0
    # Independent checks from the sampled outputs (trapezoid on a fine grid: ~1e-6).
    work = trapezoid(10.0 * r["v(top)"], r.t)
    assert e.work["F1"][-1] == pytest.approx(work, rel=1e-5)
    assert e.dissipated["D0"][-1] == pytest.approx(trapezoid(r["f(D0)"] ** 2 / 0.2, r.t),
                                                   rel=1e-5)
    assert e.stored["M1"][-1] == pytest.approx(0.5 * 1.0 * r["v(top)"][-1] ** 2, rel=1e-12)
    assert e.stored["K1"][-1] == pytest.approx(r["f(K1)"][-1] ** 2 / 8.0, rel=1e-12)


def test_velocity_source_jump_shows_as_initial_stored():
    net = parse_netlist("M1 a 2\nK1 a b 4\nD1 b 0 1\nK2 b 0 3\nV1 a 0 PWL(0 1 1 2 3 -1)")
    e = energy_balance(simulate(net, outputs=["x(b)"], t_end=5.0, dt=0.01))
    assert e.initial_stored == pytest.approx(0.5 * 2 * 1.0**2)
    assert e.relative_residual < 1e-9


def test_electrical_balance():
    net = parse_netlist(".domain electrical\nR1 a b 2\nL1 b 0 1\nC1 a 0 1\n"
                        "V1 c 0 SIN(0 1 1)\nR2 c a 1\nI1 b 0 PWL(0 0 2 1)")
    e = energy_balance(simulate(net, outputs=["v(a)"], t_end=5.0, dt=0.001))
    assert e.relative_residual < 1e-9
    assert e.work["V1"][-1] > 0


@st.composite
def networks(draw):
    nodes = ["n1", "n2", "n3"][: draw(st.integers(1, 3))]
    value = st.floats(0.1, 10.0).map(lambda v: round(v, 3))
    lines = []
    for i, node in enumerate(nodes):
        lines.append(f"M{i} {node} {draw(value)}")
        lines.append(f"K{i} {node} 0 {draw(value)}")  # every node held by a spring
        if draw(st.booleans()):
            lines.append(f"D{i} {node} 0 {draw(value)}")
    for j, (a, b) in enumerate(itertools.pairwise(nodes)):
        lines.append(f"{draw(st.sampled_from('KD'))}L{j} {a} {b} {draw(value)}")
    pts = draw(st.lists(st.floats(-5, 5).map(lambda v: round(v, 3)), min_size=2, max_size=5))
    times = np.cumsum([0.0] + [0.7] * (len(pts) - 1))
    pwl = " ".join(f"{t:g} {v:g}" for t, v in zip(times, pts, strict=True))
    lines.append(f"F1 {nodes[-1]} 0 PWL({pwl})")
    if draw(st.booleans()):
        lines.append(f"F2 {nodes[0]} 0 SIN(0 {draw(value)} 0.5)")
    return "\n".join(lines)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=networks())
def test_balance_closes_on_random_networks(text):
    net = parse_netlist(text)
    e = energy_balance(simulate(net, outputs=["v(n1)"], t_end=4.0, dt=0.01))
    assert e.relative_residual < 1e-9


@pytest.mark.parametrize("name", ["kelvin", "maxwell"])
def test_loop_area_equals_dissipated_per_cycle(name):
    load = load_series(NETS / "data" / "polished_rod_load.csv", periodic=True)
    net = read_netlist(NETS / f"{name}.net")
    areas = []
    for dt in (0.01, 0.005):
        r = periodic_response(net, outputs=["x(top)", "f(F1)"], inputs={"F1": load}, dt=dt)
        e = energy_balance(r)
        cycle = e.total_dissipated[-1]
        # exact: oint F dx = int F v dt over one period = work of F1 = dissipated per cycle
        assert e.work["F1"][-1] == pytest.approx(cycle, rel=1e-9)
        for stored in e.stored.values():  # stores come back to where they started
            assert stored[-1] == pytest.approx(stored[0], rel=1e-9, abs=1e-9 * cycle)
        areas.append(loop_area(r["x(top)"][:-1], r["f(F1)"][:-1]))
    # The shoelace area of the sampled loop converges to it (O(h^2)): looser tolerance.
    err = [abs(a - cycle) / cycle for a in areas]
    assert err[0] < 1e-4 and err[1] < err[0] / 2.5


def test_loop_area_of_polygons():
    assert loop_area([0, 1, 1, 0], [0, 0, 1, 1]) == -1.0
    assert loop_area([0, 0, 1, 1], [0, 1, 1, 0]) == 1.0  # clockwise: load high going right
    theta = np.linspace(0, 2 * np.pi, 2001)[:-1]
    assert loop_area(np.cos(theta), -np.sin(theta)) == pytest.approx(np.pi, rel=1e-5)
