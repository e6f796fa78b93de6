"""Check valves as netlist elements: known answers, an independent integrator, bad input.

Expected values come from closed forms worked out here (a half-wave rectifier;
a valve charging a compliance from a ramp, solved by hand piece by piece) or
from a fixed-step Runge-Kutta integrator written in this file, never from the
package.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netswitches import periodic_switches, simulate_switches, switch_network


def _run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, timeout=120)


# -- known answers ------------------------------------------------------------------------


@pytest.mark.parametrize("ron,popen", [(None, None), (3e8, None), (None, 2e4), (3e8, 2e4)])
def test_half_wave_rectifier_flow_is_max_p_over_r(ron, popen):
    """P source, valve, resistance: q = max(p - Popen, 0)/(Ron + R), exactly (no states)."""
    R, P0 = 1e9, 1e5
    opts = "".join(f" {k}={v}" for k, v in (("Ron", ron), ("Popen", popen)) if v is not None)
    net = parse_netlist(f".domain hydraulic\nP1 a 0 SIN(0 {P0} 1)\nV1 a b{opts}\nR1 b 0 {R}")
    r = simulate_switches(net, outputs=["q(V1)", "p(b)", "q(R1)"], t_end=2.0, dt=1 / 64)
    p = P0 * np.sin(2 * np.pi * r.t)
    q = np.maximum(p - (popen or 0.0), 0.0) / ((ron or 0.0) + R)
    np.testing.assert_allclose(r["q(V1)"], q, rtol=1e-12, atol=1e-12 * q.max())
    np.testing.assert_allclose(r["q(R1)"], q, rtol=1e-12, atol=1e-12 * q.max())
    np.testing.assert_allclose(r["p(b)"], R * q, rtol=1e-12, atol=1e-12 * P0)
    # it opens where the input, linear between samples (a SIN is sampled on the grid),
    # crosses Popen: within O(dt^2) of the sine's own crossing
    opened = np.array([e.time for e in r.events if e.on])
    c = popen or 0.0
    up = np.flatnonzero((p[:-1] <= c) & (p[1:] > c))
    crossing = r.t[up] + (c - p[up]) / (p[up + 1] - p[up]) * (r.t[up + 1] - r.t[up])
    np.testing.assert_allclose(opened[-crossing.size:], crossing, atol=1e-8)
    exact = math.asin(c / P0) / (2 * math.pi) + np.arange(crossing.size)
    np.testing.assert_allclose(crossing[-exact.size:], exact[-crossing.size:], atol=(1 / 64) ** 2)


def _peak_detector_closed_form(k, T1, k2, tau):
    """Ramp p_s = k t up to T1, then p_s = k T1 - k2 (t - T1), through Ron into a compliance
    (tau = Ron C, no load, no opening pressure).  Returns p_c(t), the shut time, the held p."""
    e1 = k * tau * (1 - math.exp(-T1 / tau))  # drive p_s - p_c at T1
    t_shut = T1 + tau * math.log((e1 + k2 * tau) / (k2 * tau))
    p_hold = k * T1 - k2 * (t_shut - T1)

    def p(t):
        t = np.asarray(t, dtype=float)
        rise = k * (t - tau * (1 - np.exp(-t / tau)))
        ps_fall = k * T1 - k2 * (t - T1)
        e = -k2 * tau + (e1 + k2 * tau) * np.exp(-(t - T1) / tau)
        fall = ps_fall - e
        return np.where(t <= T1, rise, np.where(t <= t_shut, fall, p_hold))

    return p, t_shut, p_hold


def test_peak_detector_against_closed_form():
    Ron, C = 2e9, 1e-10  # tau = 0.2 s
    k, T1, k2 = 1e5, 1.0, 2e5  # Pa/s up for 1 s, then down at 2e5 Pa/s
    net = parse_netlist(f".domain hydraulic\nP1 a 0 PWL(0 0 {T1} {k * T1} 2 {k * T1 - k2})\n"
                        f"V1 a b Ron={Ron}\nC1 b {C}")
    r = simulate_switches(net, outputs=["p(b)", "q(V1)"], t_end=2.0, dt=0.01, time_tol=1e-12)
    p, t_shut, p_hold = _peak_detector_closed_form(k, T1, k2, Ron * C)
    shut = [e.time for e in r.events if not e.on]
    assert len(shut) == 1
    assert abs(shut[0] - t_shut) < 1e-9
    np.testing.assert_allclose(r["p(b)"], p(r.t), rtol=1e-9, atol=1e-9 * p_hold)
    assert r["p(b)"][-1] == pytest.approx(p_hold, rel=1e-10)
    assert np.all(r["q(V1)"][r.t > t_shut + 1e-9] == 0.0)  # held: no flow, no leak


def test_input_jump_is_exact():
    """A pressure step at t = 0.5 (repeated PWL time) into an RC charge through a valve."""
    Ron, C, P = 1e9, 1e-10, 5e4  # tau = 0.1
    net = parse_netlist(f".domain hydraulic\nP1 a 0 PWL(0 0 0.5 0 0.5 {P} 2 {P})\n"
                        f"V1 a b Ron={Ron}\nC1 b {C}")
    r = simulate_switches(net, outputs=["p(b)"], t_end=1.0, dt=0.03)
    expected = np.where(r.t < 0.5, 0.0, P * (1 - np.exp(-(r.t - 0.5) / (Ron * C))))
    np.testing.assert_allclose(r["p(b)"], expected, rtol=1e-11, atol=1e-9 * P)
    assert r.jumps.tolist() == [0.5]


# -- against an independent integrator ---------------------------------------------------------


def _rk4(f, x0, t_end, h):
    x, t = np.array(x0, dtype=float), 0.0
    ts, xs = [0.0], [x.copy()]
    for _ in range(round(t_end / h)):
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        ts.append(t)
        xs.append(x.copy())
    return np.array(ts), np.array(xs)


@pytest.mark.slow
def test_plunger_pump_with_two_valves_against_rk4():
    """A mass on a plunger, a chamber compliance, a standing valve from an intake and a
    leaking travelling valve to a discharge line: the hand-written ODE integrated by RK4."""
    m, k, A, Cc = 5.0, 2e4, 1e-3, 2e-11  # kg, N/m, m^2, m^3/Pa
    p_in, p_out, Rin, Rt, Rs, Popen, Roff = 1e5, 3e5, 4e8, 6e8, 2e8, 5e3, 5e10
    F0, f = 400.0, 2.0
    text = f"""* plunger pump
M1 top {m}
K1 top 0 {k}
F1 top 0 SIN(0 {F0} {f})
HA1 top 0 c 0 {A}
HC1 c {Cc}
HP1 inlet 0 {p_in}
HR1 inlet s {Rin}
HV1 s c Ron={Rs}
HV2 c out Ron={Rt} Popen={Popen} Roff={Roff}
HP2 out 0 {p_out}
"""
    net = parse_netlist(text, source="pump.net")

    def rhs(t, x):
        v, fk, pc = x
        # standing valve: intake pressure through Rin + Rs while p_in > pc
        qs = max(p_in - pc, 0.0) / (Rin + Rs)
        dp = pc - p_out  # travelling valve: open while dp > Popen, else the leak Roff
        qt = (dp - Popen) / Rt if dp - Popen > 0 else dp / Roff
        force = F0 * math.sin(2 * math.pi * f * t)
        dv = (force - fk - A * pc) / m
        dfk = k * v
        dpc = (qs - qt + A * v) / Cc  # HA1 delivers q = A v(top) into node c
        return np.array([dv, dfk, dpc])

    T = 1.0
    r = simulate_switches(net, outputs=["v(top)", "p(c)", "q(HV1)", "q(HV2)"], t_end=T,
                        dt=1e-3)
    _, xs = _rk4(rhs, [0.0, 0.0, 0.0], T, 1e-5)
    pick = np.rint(r.t / 1e-5).astype(int)
    for name, col in (("v(top)", 0), ("p(c)", 2)):
        ref = xs[pick, col]
        err = np.max(np.abs(r[name] - ref)) / np.max(np.abs(ref))
        assert err < 1e-4, (name, err)  # measured 2.5e-5 (v), 9.5e-6 (p)
    assert sum(e.name == "HV1" for e in r.events) >= 4
    assert sum(e.name == "HV2" for e in r.events) >= 4
    assert np.all(r["q(HV1)"] >= 0.0)


# -- refusals -------------------------------------------------------------------------------


def test_ideal_valve_that_changes_the_states_is_refused():
    net = parse_netlist(".domain hydraulic\nP1 a 0 SIN(0 1 1)\nV1 a b\nC1 b 1e-9")
    with pytest.raises(AnalysisError, match=r"every valve state.*Ron="):
        switch_network(net)


BAD = [
    ("floating.net", ".domain hydraulic\nP1 a 0 1\nR1 a 0 1e9\nV1 b c\nR2 b c 1e9\n",
     "floating.net:4: error: check valve V1: node 'b' has no pressure path"),
    ("series_q.net", ".domain hydraulic\nQ1 a 0 1e-6\nV1 a b\nR1 b 0 1e9\n",
     "series_q.net:3: error: check valve V1: node 'a' has no pressure path"),
    ("mech.net", "M1 top 1\nK1 top 0 4\nF1 top 0 1\nHV1 top 0 Ron=1e9\n",
     "mech.net:4: error: check valve HV1 joins node 'top'"),
    ("neg_ron.net", ".domain hydraulic\nP1 a 0 1\nV1 a b Ron=-1e9\nR1 b 0 1e9\n",
     "neg_ron.net:3: error: open resistance Ron of check valve V1 must be >= 0, got -1"),
    ("neg_roff.net", ".domain hydraulic\nP1 a 0 1\nV1 a b Roff=-5\nR1 b 0 1e9\n",
     "neg_roff.net:3: error: shut (leak) resistance Roff must be positive"),
    ("neg_popen.net", ".domain hydraulic\nP1 a 0 1\nV1 a b Popen=-5\nR1 b 0 1e9\n",
     "neg_popen.net:3: error: opening pressure Popen of check valve V1 must be >= 0, got -5"),
    ("bad_key.net", ".domain hydraulic\nP1 a 0 1\nV1 a b Rx=5\nR1 b 0 1e9\n",
     "bad_key.net:3: error: bad field 'Rx=5' for check valve V1"),
]


@pytest.mark.parametrize("name,text,message", BAD, ids=[b[0] for b in BAD])
def test_bad_valves_exit_2_with_file_and_line(tmp_path, capsys, name, text, message):
    from ve_circuits.cli import main

    path = tmp_path / name
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message.replace(name, str(path))), err[:300]
    assert "Traceback" not in err


def test_bad_valve_as_a_user_meets_it(tmp_path):
    """One of the above in a process, as a user runs it."""
    name, text, message = BAD[1]
    path = tmp_path / name
    path.write_text(text)
    proc = _run_cli("simulate", str(path), "--t-end", "1")
    assert proc.returncode == 2 and proc.stderr.startswith(f"{tmp_path}/{message}")
    assert "Traceback" not in proc.stderr


def test_leak_gives_a_pressure_path(tmp_path):
    net = parse_netlist(".domain hydraulic\nQ1 a 0 1e-6\nV1 a b Roff=1e12\nR1 b 0 1e9\n")
    r = simulate_switches(net, outputs=["p(a)"], t_end=1.0, dt=0.5)
    # shut: 1e-6 m^3/s through Roff + R: p(a) = 1e-6 (1e12 + 1e9), so it opens (Popen 0) and
    # then the ideal valve shorts: p(a) = 1e-6 * 1e9
    np.testing.assert_allclose(r["p(a)"], 1e3, rtol=1e-12)


@pytest.mark.slow
def test_tf_ss_refuse_and_simulate_runs(tmp_path, capsys):
    from ve_circuits.cli import main

    path = tmp_path / "rect.net"
    path.write_text(".domain hydraulic\nP1 a 0 SIN(0 1e5 1)\nV1 a b\nR1 b 0 1e9\n")
    for args in (["tf", str(path), "--from", "P1", "--to", "q(R1)"], ["ss", str(path)],
                 ["ss", str(path), "--steps"]):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{path}:3: error: check valve V1 is piecewise linear"), err
        assert "use simulate" in err
    proc = _run_cli("simulate", str(path), "--to", "q(V1)", "--t-end", "1", "--dt", "0.25")
    assert proc.returncode == 0, proc.stderr
    rows = [line.split(",") for line in proc.stdout.split()[1:]]
    q = [float(row[1]) for row in rows]
    np.testing.assert_allclose(q, [0.0, 1e-4, 0.0, 0.0, 0.0], atol=1e-15)
    assert "valves: " in proc.stderr
    # --ic is read (since the sixteenth session: before, refused for every valve network);
    # this network has no state to start
    assert main(["simulate", str(path), "--to", "q(V1)", "--t-end", "1", "--ic", "p(a)=1"]) == 2
    assert "cannot start from p(a): no such state" in capsys.readouterr().err


def test_valve_values_from_parameters_are_checked_when_numbers_arrive():
    net = parse_netlist(".param r=1e9\n.domain hydraulic\nP1 a 0 1\nV1 a b Ron={r}\nR1 b 0 1e9")
    with pytest.raises(NetlistError, match="positive"):
        simulate_switches(net, t_end=1.0, values={"r": -1.0})


def test_too_many_valves_are_refused_before_assembling(tmp_path):
    lines = [".domain hydraulic", "P1 a 0 1"]
    lines += [f"V{i} a b{i}\nR{i} b{i} 0 1e9" for i in range(11)]
    path = tmp_path / "many.net"
    path.write_text("\n".join(lines) + "\n")
    proc = _run_cli("simulate", str(path), "--t-end", "1")
    assert proc.returncode == 2
    assert "11 check valves make 2.05e+03 valve states" in proc.stderr


@settings(max_examples=15, deadline=None)
@given(ron=st.sampled_from([0.0, 1e6, 3e8, 2e9]), popen=st.sampled_from([0.0, 1.0, 5e3]),
       r=st.floats(1e6, 1e10), values=st.lists(st.integers(-10**4, 10**4), min_size=3, max_size=8))
def test_property_resistive_rectifier_law(ron, popen, r, values):
    """Any PWL pressure through any valve into a resistance: q = max(p - Popen, 0)/(Ron + R)."""
    times = np.linspace(0.0, 1.0, len(values))
    pwl = " ".join(f"{t:.17g} {v}" for t, v in zip(times, values, strict=True))
    opts = (f" Ron={ron:g}" if ron else "") + (f" Popen={popen:g}" if popen else "")
    net = parse_netlist(f".domain hydraulic\nP1 a 0 PWL({pwl})\nV1 a b{opts}\nR1 b 0 {r!r}")
    res = simulate_switches(net, outputs=["q(V1)"], t_end=1.0, dt=0.01)
    p = np.interp(res.t, times, values)
    q = np.maximum(p - popen, 0.0) / (ron + r)
    np.testing.assert_allclose(res["q(V1)"], q, rtol=1e-9, atol=1e-9 * (q.max() + 1e-300))


def test_periodic_rectifier_is_the_closed_form():
    """No storage: the steady state of a half-wave rectifier is q = max(p, 0) / R itself."""
    net = parse_netlist(".domain hydraulic\nP1 a 0 SIN(0 1e5 2)\nV1 a b Ron=1e8\nR1 b 0 4e8")
    r = periodic_switches(net, outputs=["q(V1)"], period=0.5, dt=0.01)
    want = np.maximum(1e5 * np.sin(2 * np.pi * 2 * r.t), 0.0) / 5e8
    np.testing.assert_allclose(r["q(V1)"], want, rtol=0, atol=1e-12 * want.max())
    assert r.periodic


def test_periodic_peak_detector_is_the_cycle_a_long_run_reaches():
    """A valve charging a leaky compliance: from rest the cycle settles (time constant
    R C = 0.5 s); after 30 periods the last one is the periodic steady state."""
    text = ".domain hydraulic\nP1 a 0 SIN(0 10 1)\nV1 a b Ron=1\nC1 b 0.5\nR1 b 0 1\n"
    periodic = periodic_switches(parse_netlist(text), outputs=["p(b)"], period=1.0, dt=0.01)
    long = simulate_switches(parse_netlist(text), outputs=["p(b)"], t_end=30.0, dt=0.01)
    np.testing.assert_allclose(periodic["p(b)"], long["p(b)"][-101:], rtol=0,
                               atol=1e-8 * np.abs(periodic["p(b)"]).max())
    p = periodic["p(b)"]
    assert abs(p[-1] - p[0]) <= 1e-8 * np.abs(p).max()


def test_periodic_valves_refuse_inputs_that_do_not_repeat(tmp_path, capsys):
    from ve_circuits.cli.app import main

    path = tmp_path / "ramp.net"
    path.write_text(".domain hydraulic\nP1 a 0 PWL(0 0 1 5)\nV1 a b Ron=1\nC1 b 0.5\n"
                    "R1 b 0 1\n")
    assert main(["simulate", str(path), "--to", "p(b)", "--t-end", "1", "--periodic"]) == 2
    err = capsys.readouterr().err
    assert "source P1 does not repeat with the period 1 s" in err and "Traceback" not in err


def test_check_states_returns_its_notes_and_prints_nothing(capsys):
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.netswitches import check_states

    counted = check_states(parse_netlist(".domain hydraulic\nP1 a 0 1\nV1 a b Ron=1\n"
                                         "C1 b 1e-3\nR1 b 0 2\n"))
    assert capsys.readouterr() == ("", "")  # the library computes; the CLI prints
    assert counted.order == 1 and counted.states == ("p(b)",)
    assert counted.notes == ["<string>: note: check valves V1: piecewise linear, 2 valve "
                             "states, the same states in each (simulate runs them; ss and tf "
                             "refuse)"]
