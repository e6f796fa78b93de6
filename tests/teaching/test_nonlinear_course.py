"""``phase`` and ``loop`` of netlists with friction, stops and smooth nonlinear kinds.

Until the fifteenth session both refused them ("a state space needs a linear network"),
though the phase portrait of a Coulomb or a Duffing oscillator and the hysteresis loop
of a friction damper are the figures a course on nonlinear vibration draws first.  They
run on the netlist's own engine now (``timedomain.engines``: one rule for ``simulate``
and these).  Expected values: the Coulomb oscillator in closed form, the Duffing
oscillator by scipy's DOP853 at 1e-12 in the test, the quasi-static loop of a spring and
a Coulomb slider by hand; and ``x(node)`` of the smooth engine against the linear one.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.teaching.curves import loop_data, phase_data
from ve_circuits.timedomain import engines
from ve_circuits.timedomain.netfriction import simulate_nonlinear
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.netswitches import simulate_switches
from ve_circuits.timedomain.timeresponse import simulate

ENV = {**os.environ, "MPLBACKEND": "Agg"}
COULOMB = "M1 a 1\nK1 a 0 1\nY1 a 0 Fs=0.1\n.ic x(K1)=1"
DUFFING = "M1 a 1\nK1 a 0 poly=1,0,1\nD1 a 0 0.05\n.ic x(K1)=1.5"


def _coulomb(t: np.ndarray, x0: float = 1.0, band: float = 0.1) -> tuple[np.ndarray, ...]:
    """The released Coulomb oscillator (m = k = 1, F/k = band) by hand: in half cycle n
    it swings about (-1)^n band with amplitude x0 - (2n + 1) band, until a turn ends
    inside the stick band, where it stays."""
    x, v = np.empty_like(t), np.empty_like(t)
    for i, time in enumerate(t):
        n = int(time // math.pi)
        amp = x0 - (2 * n + 1) * band
        if amp <= 0:  # stuck where the last swing ended
            last = max(k for k in range(n + 1) if x0 - (2 * k + 1) * band > 0) + 1
            x[i], v[i] = (-1) ** last * (x0 - 2 * last * band), 0.0
            continue
        s = (-1) ** n
        x[i] = s * (band + amp * math.cos(time - n * math.pi))
        v[i] = -s * amp * math.sin(time - n * math.pi)
    return x, v


def test_the_engine_rule_and_its_runs_are_each_engines_own():
    cases = [("smooth", DUFFING, simulate_smooth, ["x(K1)"]),
             ("events", COULOMB, simulate_nonlinear, ["x(a)"]),
             ("valves", ".domain hydraulic\nP1 a 0 SIN(0 10 1)\nV1 a b\nR1 b 0 2",
              simulate_switches, ["q(V1)"]),
             ("linear", "M1 a 1\nK1 a 0 1\nF1 a 0 SIN(0 1 0.2)", simulate, ["x(a)"])]
    for name, text, own, outputs in cases:
        net = parse_netlist(text)
        assert engines.engine_for(net) == name
        got = engines.transient(net, outputs=outputs, t_end=2.0, dt=0.01)
        ref = own(net, outputs=outputs, t_end=2.0, dt=0.01)
        assert np.array_equal(got[outputs[0]], ref[outputs[0]])
    assert set(engines.ENGINES) == {"smooth", "events", "valves", "linear"}


def test_the_phase_portrait_of_a_coulomb_oscillator_is_its_closed_form():
    c = phase_data(parse_netlist(COULOMB), "a", t_end=6 * math.pi, dt=6 * math.pi / 1800)
    t = np.linspace(0.0, 6 * math.pi, 1801)
    assert c.x.size == t.size
    x, v = _coulomb(t)
    assert np.max(np.abs(c.x - x)) < 1e-9 and np.max(np.abs(c.y - v)) < 1e-9
    assert c.note.startswith("engine: exact events")
    assert c.x[-1] == pytest.approx(0.0, abs=1e-9)  # it stopped at 0, inside the band


def test_the_phase_portrait_of_a_duffing_oscillator_against_dop853():
    from scipy.integrate import solve_ivp

    c = phase_data(parse_netlist(DUFFING), "a", t_end=20.0, dt=0.01)
    t = np.linspace(0.0, 20.0, 2001)
    assert c.x.size == t.size
    ref = solve_ivp(lambda _, s: [s[1], -s[0] - s[0] ** 3 - 0.05 * s[1]], (0.0, 20.0),
                    [1.5, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    assert c.x[0] == 1.5  # the released spring's stretch: x(a) of a node tied to the frame
    assert np.max(np.abs(c.x - ref.y[0])) < 1e-6 * 1.5
    assert np.max(np.abs(c.y - ref.y[1])) < 1e-6 * 2.0
    assert "smooth engine" in c.note


def test_the_loop_of_a_spring_and_a_slider_is_the_quasi_static_parallelogram(tmp_path):
    """A stiff spring (k) and a Coulomb slider (Fs) on a light mass, pushed by a slow
    triangle of +-F0: it sticks while the force turns by 2 Fs and slips along
    x = (F -+ Fs)/k between, so x reaches +-(F0 - Fs)/k and the loop's area is
    4 Fs (F0 - Fs)/k (the mode, 1,000 rad/s, is 160x the load's frequency)."""
    k, fs, f0 = 1e3, 1.0, 3.0
    (tmp_path / "f.csv").write_text(f"t [s],F [N]\n0,0\n0.25,{f0}\n0.75,{-f0}\n1,0\n")
    net = parse_netlist(f"M1 a 1e-3\nK1 a 0 {k}\nY1 a 0 Fs={fs}\nF1 a 0 0")
    c = loop_data(net, "x(a)", "F1", tmp_path / "f.csv")
    area = 0.5 * abs(np.dot(c.x, np.roll(c.y, -1)) - np.dot(c.y, np.roll(c.x, -1)))
    assert area == pytest.approx(4 * fs * (f0 - fs) / k, rel=1e-2)
    assert c.x.max() == pytest.approx((f0 - fs) / k, rel=1e-2)
    assert c.x.min() == pytest.approx(-(f0 - fs) / k, rel=1e-2)
    assert c.note.startswith("engine: exact events") and "periodic steady state" in c.note


def test_x_of_a_node_held_by_a_nonlinear_spring_is_its_stretch():
    """``x(a)`` of the smooth engine: a node tied to the frame by a nonlinear spring
    starts at the spring's ``.ic`` stretch and follows it (it started at 0 before the
    fifteenth session); through a chain of a nonlinear and a linear spring it is the sum
    of their stretches; a nonlinear spring with only a linear term is the linear engine's."""
    text = "M1 a 1\nK1 a b poly=1,0,1\nK2 b 0 3\nM2 b 1\nD1 a 0 0.05\n.ic x(K1)=1.5 x(K2)=0.2"
    r = simulate_smooth(parse_netlist(text), outputs=["x(a)", "x(b)", "x(a,b)", "x(K1)",
                                                      "f(K2)"], t_end=3.0, dt=0.01)
    assert r["x(a)"][0] == pytest.approx(1.7) and r["x(a,b)"][0] == pytest.approx(1.5)
    assert np.max(np.abs(r["x(a)"] - r["x(K1)"] - r["f(K2)"] / 3)) < 1e-8
    assert np.max(np.abs(r["x(a,b)"] - r["x(K1)"])) < 1e-8
    same = "M1 a 1\nK1 a 0 {}\nD1 a 0 0.3\n.ic x(K1)=0.7"
    smooth = simulate_smooth(parse_netlist(same.format("poly=4")), outputs=["x(a)"],
                             t_end=5.0, dt=0.05)
    linear = simulate(parse_netlist(same.format("4")), outputs=["x(a)"], t_end=5.0, dt=0.05)
    assert np.max(np.abs(smooth["x(a)"] - linear["x(a)"])) < 1e-7


def _run(tmp_path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, env=ENV, timeout=120, cwd=tmp_path)


def test_the_command_line_draws_them_and_refuses_what_it_cannot(tmp_path):
    (tmp_path / "coulomb.net").write_text(COULOMB + "\n")
    (tmp_path / "duffing.net").write_text(DUFFING + "\n")
    (tmp_path / "slider.net").write_text("M1 a 1e-3\nK1 a 0 1e3\nY1 a 0 Fs=1\nF1 a 0 0\n")
    (tmp_path / "still.net").write_text("M1 a 1\nK1 a 0 poly=1,0,1\nF1 a 0 0\n")
    (tmp_path / "f.csv").write_text("t [s],F [N]\n0,0\n0.25,3\n0.75,-3\n1,0\n")
    r = _run(tmp_path, "phase", "coulomb.net", "--node", "a", "--t-end", "20", "--csv",
             "phase.csv", "--plot", "phase.png")
    assert r.returncode == 0, r.stderr
    assert "engine: exact events" in r.stderr and (tmp_path / "phase.png").stat().st_size
    data = np.loadtxt(tmp_path / "phase.csv", delimiter=",", skiprows=1, usecols=(1, 2))
    assert data[0].tolist() == [1.0, 0.0]
    r = _run(tmp_path, "loop", "slider.net", "--to", "x(a)", "--input-csv", "F1=f.csv",
             "--csv", "loop.csv")
    assert r.returncode == 0, r.stderr
    assert np.loadtxt(tmp_path / "loop.csv", delimiter=",", skiprows=1,
                      usecols=(1, 2)).shape[1] == 2
    for args, why in [(("loop", "slider.net", "--to", "x(a)", "--input-csv", "F1=f.csv",
                        "--units", "paper"), "the paper's reading"),
                      (("phase", "still.net", "--node", "a", "--t-end", "1"),
                       "does not move")]:
        r = _run(tmp_path, *args)
        assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_still_node_is_refused_by_the_library_too():
    with pytest.raises(AnalysisError, match="does not move"):
        phase_data(parse_netlist("M1 a 1\nK1 a 0 poly=1,0,1\nF1 a 0 0"), "a", t_end=1.0)


def test_a_smooth_portraits_step_is_held_to_the_linearised_time_scales():
    """--t-end 1e300 on a Duffing oscillator: 5e296 s steps that show only where it
    settles.  The event engine refuses such a step itself; the smooth engine's portrait
    holds it to the network linearised about its equilibrium (it ran, exit 0, before)."""
    with pytest.raises(AnalysisError, match="longer than half the period of every mode"):
        phase_data(parse_netlist(DUFFING), "a", t_end=1e300)
    c = phase_data(parse_netlist(DUFFING), "a", t_end=20.0, dt=0.01)
    assert "linearised about its equilibrium" in c.note


TRIANGLE = ("M1 n0 1.79\nM2 n1 1.56\nD1 n0 0 0.529\nD2 n1 n0 0.701\nF1 n1 0 SIN(0 3 0.7)\n"
            "K1 n0 0 24.166\nK3 n1 0 9.5086\nK2 n1 n0 {}\n.ic x(K1)=0.0183{}\n")
BOTH = " x(K3)=0.01"  # K1 and K3 given: the loop fixes K2 at 0.01 - 0.0183 m


def test_a_nonlinear_spring_that_closes_a_loop_of_springs_starts_stretched_as_the_loop_says():
    """K1 (n0 to the frame), K2 (n1 to n0) and K3 (n1 to the frame) make a loop: with K1
    stretched 0.0183 m and K3 0.01 m, K2's stretch is x(n1) - x(n0) = -0.0083 m.  As a
    nonlinear spring its stretch is a state of its own, which started at 0 before the
    fifteenth session (a spring set in pre-stretched); a poly=k spring now moves as the
    linear engine's K2, whose stretch the others fix there."""
    outs = ["x(n0)", "x(n1)", "f(K1)", "f(K2)", "f(K3)"]
    lin = simulate(parse_netlist(TRIANGLE.format("33.38", BOTH)), outputs=outs, t_end=3.0,
                   dt=0.01)
    smooth = simulate_smooth(parse_netlist(TRIANGLE.format("poly=33.38", BOTH)),
                             outputs=[*outs, "x(K2)"], t_end=3.0, dt=0.01)
    assert smooth["x(K2)"][0] == pytest.approx(0.01 - 0.0183, rel=1e-12)  # by hand
    assert lin["f(K2)"][0] == pytest.approx((0.01 - 0.0183) * 33.38, rel=1e-12)
    for o in outs:
        assert np.max(np.abs(smooth[o] - lin[o])) < 1e-7 * np.abs(lin[o]).max(), o


def test_a_start_that_breaks_a_loop_of_springs_is_refused_at_its_line():
    with pytest.raises(NetlistError, match=r":10: .*x\(K2\) = 0.5 m: its stretch is fixed "
                       r"by the other springs \(and motion sources\) of its loop \(-0.0083 m\)"):
        simulate_smooth(parse_netlist(TRIANGLE.format("poly=33.38", BOTH + "\n.ic x(K2)=0.5")),
                        outputs=["x(n0)"], t_end=1.0)
    # the stretch the loop gives it, written out, is accepted
    r = simulate_smooth(parse_netlist(TRIANGLE.format("poly=33.38",
                                                      BOTH + "\n.ic x(K2)=-0.0083")),
                        outputs=["x(K2)"], t_end=0.1)
    assert r["x(K2)"][0] == pytest.approx(-0.0083)


@pytest.mark.parametrize("k2", ["33.38", "poly=33.38"])
def test_a_loop_start_that_leaves_two_stretches_open_is_refused_by_both_engines(k2):
    """Only K1's stretch given: K2 and K3 share the rest, and which one takes it was the
    netlist's order in the linear engine (K2 last: K2; K3 last: K3) and, before the
    fifteenth session, neither in the smooth one (K2 unstretched, against the loop).  Since
    the sixteenth, refused at the .ic line (tests/timedomain/test_spring_start.py)."""
    run = simulate if k2[0].isdigit() else simulate_smooth
    with pytest.raises(NetlistError, match=r":9: .*K2, K3 \(not given\)"):
        run(parse_netlist(TRIANGLE.format(k2, "")), outputs=["x(n0)"], t_end=1.0, dt=0.1)
    swapped = TRIANGLE.replace("K3 n1 0 9.5086\nK2 n1 n0 {}", "K2 n1 n0 {}\nK3 n1 0 9.5086")
    with pytest.raises(NetlistError, match=r":9: .*K2, K3 \(not given\)"):
        run(parse_netlist(swapped.format(k2, "")), outputs=["x(n0)"], t_end=1.0, dt=0.1)


def test_the_periodic_state_of_a_nonlinear_spring_in_a_loop_of_springs():
    """A poly=k spring closing a triangle of springs under a periodic pulse: the periodic
    state the shooting finds is the linear engine's (to the integrator's tolerance).  Its
    stretch follows the loop, a residual the motion conserves: a Floquet multiplier of 1,
    which refused every such network before the fifteenth session."""
    from ve_circuits.timedomain.smoothperiodic import periodic_smooth
    from ve_circuits.timedomain.timeresponse import periodic_response

    text = ("M1 n0 1.79\nM2 n1 1.56\nD1 n0 0 0.529\nD2 n1 n0 0.701\n"
            "F1 n1 0 PULSE(0 2 0.1 0.05 0.05 0.3 1)\nK1 n0 0 24.166\nK3 n1 0 9.5086\n"
            "K2 n1 n0 {}\n")
    outs = ["x(n0)", "v(n1)", "f(K1)", "f(K2)", "f(K3)"]
    lin = periodic_response(parse_netlist(text.format("33.38")), outputs=outs, period=1.0,
                            dt=0.01)
    smooth = periodic_smooth(parse_netlist(text.format("poly=33.38")), outputs=outs,
                             period=1.0, dt=0.01)
    for o in outs:
        assert np.max(np.abs(smooth[o] - lin[o])) < 1e-6 * np.abs(lin[o]).max(), o
    assert "Floquet multiplier" in smooth.engine
