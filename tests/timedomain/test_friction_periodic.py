"""``simulate --periodic`` of a netlist with Coulomb friction or stops: closed forms.

The case worked by hand: a block of mass ``m`` with Coulomb friction ``Fk`` (= Fs) and no
spring, pushed by a square wave of ``+-F0`` (``F0 > Fs``), period ``T``.  In the half period
of ``+F0`` it starts at ``-V``: the friction helps the force while it slides backwards
(``a1 = (F0 + Fk)/m``), so it turns round after ``t1 = V/a1``, sticks and slips forwards at
once (``F0 > Fs``), then gains ``a2 = (F0 - Fk)/m`` to ``+V`` at ``T/2``:
``V = a2 (T/2 - t1)``, so ``V = T (F0^2 - Fk^2) / (4 m F0)`` and ``t1 = T (F0 - Fk)/(4 F0)``;
the other half the mirror image.  The friction takes ``Fk`` times the distance slid,
``Fk V T / 2`` a period, which the force must supply (nothing is stored from period to
period).  Each period shrinks the start's error by ``(a2/a1)^2``: geometric, so the
tolerance decides how near.

The square wave jumps at T/2, a grid time: the periodic run takes the inputs' left limits
there, as a transient does.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netfriction import periodic_nonlinear, simulate_nonlinear

M, FK, F0, T = 1.0, 1.0, 3.0, 1.0
SQUARE = f"M1 a {M}\nY1 a 0 Fs={FK}\nF1 a 0 PULSE(-{F0} {F0} 0 0 0 {T / 2} {T})"
V = T * (F0 ** 2 - FK ** 2) / (4 * M * F0)
T1 = T * (F0 - FK) / (4 * F0)


def _velocity(t: np.ndarray) -> np.ndarray:
    """The periodic velocity by hand, over [0, T]."""
    a1, a2 = (F0 + FK) / M, (F0 - FK) / M
    half = np.where(t < T / 2, t, t - T / 2)
    sign = np.where(t < T / 2, 1.0, -1.0)
    v = np.where(half < T1, -V + a1 * half, a2 * (half - T1))
    return sign * v


def test_a_block_pushed_by_a_square_wave_settles_on_its_closed_form(friction_loop):
    r = periodic_nonlinear(parse_netlist(SQUARE), outputs=["v(a)"], period=T, dt=0.01,
                           tol=1e-13, energy=True)
    inside = r.t < T  # the last sample is the next period's first, a left limit
    assert np.max(np.abs(r["v(a)"][inside] - _velocity(r.t[inside]))) < 1e-11
    turns = [(e.time, e.after) for e in r.events]
    assert turns == [(pytest.approx(T1, abs=1e-11), "stick"), (pytest.approx(T1, abs=1e-11),
                     "slip+"), (pytest.approx(T / 2 + T1, abs=1e-11), "stick"),
                     (pytest.approx(T / 2 + T1, abs=1e-11), "slip-")]
    supplied = r.energy.work["F1"][-1]
    assert supplied == pytest.approx(FK * V * T / 2, rel=1e-10)
    assert r.energy.taken["Y1"][-1] == pytest.approx(FK * V * T / 2, rel=1e-10)
    assert r.energy.relative < 1e-10
    assert "periodic steady state after" in r.engine


def test_the_periodic_state_is_where_a_long_transient_ends():
    """A mass on a spring and a dashpot, with friction and a damped stop, under a sine
    force: the periodic run equals the last period of 40 periods from the same start (the
    dashpot alone decays the transient by e^-27), to 1e-9 of each output's range."""
    net = parse_netlist("M1 a 1\nK1 a 0 40\nD1 a 0 2\nY1 a 0 Fs=0.5\n"
                        "G1 0 a k=400 d=4 gap=0.05\nF1 a 0 SIN(0 6 1.5)")
    period, dt = 1 / 1.5, 1 / 1.5 / 200
    outs = ["x(a)", "v(a)", "f(Y1)", "f(G1)"]
    r = periodic_nonlinear(net, outputs=outs, period=period, dt=dt, tol=1e-12)
    long = simulate_nonlinear(net, outputs=outs, t_end=40 * period, dt=dt)
    last = long.y[-201:]
    scale = np.ptp(r.y, axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(last[:-1] - r.y[:-1]) / scale) < 1e-9


def test_a_source_that_does_not_repeat_is_refused():
    net = parse_netlist("M1 a 1\nY1 a 0 Fs=1\nF1 a 0 SIN(0 3 1.5)")
    with pytest.raises(Exception, match="source F1 does not repeat with the period 1 s"):
        periodic_nonlinear(net, period=1.0, dt=0.01)


def test_a_block_pushed_for_ever_has_no_periodic_state():
    """A constant 2 N against 1 N of friction: 1 m/s^2 for ever, never periodic."""
    net = parse_netlist("M1 a 1\nY1 a 0 Fs=1\nF1 a 0 2")
    with pytest.raises(Exception, match="no periodic steady state after 200 periods"):
        periodic_nonlinear(net, period=1.0, dt=0.1)


ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MPLBACKEND": "Agg"}
ENV.pop("VE_CIRCUITS_DEBUG", None)


def _cli(tmp_path, *args: str) -> subprocess.CompletedProcess:
    path = tmp_path / "square.net"
    path.write_text(SQUARE + "\n")
    return subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(path), *args],
                          capture_output=True, text=True, env=ENV, timeout=120, cwd=tmp_path)


def test_the_command_line_writes_one_period_of_the_steady_state(tmp_path):
    out = tmp_path / "period.csv"
    r = _cli(tmp_path, "--periodic", "--t-end", "1", "--dt", "0.01", "--to", "v(a)", "--csv",
             str(out), "--energy")
    assert r.returncode == 0, r.stderr
    assert "periodic steady state after" in r.stderr and "closes" in r.stderr
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data[0, 0] == 0.0 and data[-1, 0] == 1.0 and data.shape == (101, 2)
    # the default tolerance, 1e-8 of the range (4/3 m/s), and the error a third of the last
    # period's change (the contraction is 1/4 a period)
    assert np.max(np.abs(data[:-1, 1] - _velocity(data[:-1, 0]))) < 1e-8 * 2 * V


@pytest.mark.parametrize("args,why", [
    (["--periodic", "--dt", "0.01"], "--t-end is needed"),
    (["--periodic", "--t-end", "0.7", "--dt", "0.01"], "does not repeat with the period 0.7 s"),
    (["--periodic", "--t-end", "-1"], "positive"),
    (["--periodic", "--t-end", "nan"], "positive"),
    # 1e308 m/s carries the position past floating point's range in the second period
    (["--periodic", "--t-end", "1", "--ic", "v(a)=1e308"], "left floating point's range"),
])
def test_the_command_line_refuses_what_has_no_periodic_state(tmp_path, args, why):
    r = _cli(tmp_path, *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert why in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_repeat_runs_a_csv_force_again_and_again_as_the_same_force_written_out(tmp_path):
    """``--repeat``: a triangle force of one period in a CSV, repeated over 3 s from rest,
    is the same run as that force written as one PWL over the 3 s (to 1e-12 of the
    range): the block sticks and slips through both alike."""
    (tmp_path / "f.csv").write_text("t [s],F [N]\n0,0\n0.25,3\n0.75,-3\n1,0\n")
    points = " ".join(f"{k + t:g} {f:g}" for k in range(3) for t, f in
                      ((0, 0), (0.25, 3), (0.75, -3))) + " 3 0"
    base = f"M1 a {M}\nK1 a 0 20\nY1 a 0 Fs={FK}\n"
    runs, said = [], []
    for name, text, extra in (("csv.net", base + "F1 a 0 0\n", ("--input-csv",
                               f"F1={tmp_path / 'f.csv'}", "--repeat")),
                              ("pwl.net", base + f"F1 a 0 PWL({points})\n", ())):
        (tmp_path / name).write_text(text)
        r = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", name, "--t-end",
                            "3", "--dt", "0.01", "--to", "x(a)", "--to", "f(Y1)", *extra],
                           capture_output=True, text=True, env=ENV, timeout=120, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        runs.append(np.loadtxt(r.stdout.splitlines()[1:], delimiter=","))
        said.append(r.stderr.split("engine: exact events (")[1].split()[0])
    csv, pwl = runs
    assert csv.shape == pwl.shape == (301, 3)
    assert np.max(np.abs(csv - pwl) / (np.ptp(pwl, axis=0) + 1e-300)) < 1e-12
    assert said[0] == said[1] and int(said[0]) >= 6  # it sticks and slips, both alike
