"""A source's waveform from a CSV file, ``--input`` or ``--input-csv``, in every engine.

Three things a user met refused before:

* a CSV value column in a pressure, flow or acceleration unit (``p [psi]``, ``q [bbl/d]``,
  ``a [ft/s^2]``): only force, length and velocity units were read;
* a netlist's own ``CSV(...)`` source under ``simulate --periodic`` in the valve, friction
  and smooth engines ("does not repeat with the period"), though the help says CSV inputs
  are repeated there (the linear engine always did);
* ``--input``, ``--input-csv`` and ``--repeat`` for a netlist with smooth nonlinear
  elements.

Expected values: the unit factors from their definitions (1 lbf = 0.45359237 kg x
9.80665 m/s^2, 1 in = 0.0254 m, 1 bbl = 42 US gal of 3.785411784 L), a rectifier's
``q = max(p, 0)/R`` at the samples, and each path against another that does not share it
(the netlist's CSV against ``--input-csv``, a periodic state against the end of a long
transient, a waveform given by ``--input`` against the same written in the netlist).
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
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.series import load_series
from ve_circuits.timedomain.smoothenergy import simulate_smooth_energy
from ve_circuits.timedomain.smoothperiodic import periodic_smooth
from ve_circuits.timedomain.timeresponse import simulate

ENV = {**os.environ, "MPLBACKEND": "Agg"}
PSI = 0.45359237 * 9.80665 / 0.0254 ** 2  # lbf / in^2, from the definitions
BBL_PER_DAY = 42 * 3.785411784e-3 / 86400.0
R = 1e9  # Pa s / m^3


def _run(tmp_path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", *args],
                          capture_output=True, text=True, env=ENV, timeout=120, cwd=tmp_path)


def _table(r: subprocess.CompletedProcess) -> np.ndarray:
    assert r.returncode == 0, r.stderr
    return np.loadtxt(r.stdout.splitlines()[1:], delimiter=",", ndmin=2)


# --- units of a CSV value column --------------------------------------------------------

@pytest.mark.parametrize("header,factor", [("psi", PSI), ("bar", 1e5), ("kPa", 1e3),
                                           ("Pa", 1.0)])
def test_a_pressure_csv_in_field_units_drives_a_pressure_source(tmp_path, header, factor):
    (tmp_path / "p.csv").write_text(f"t [s],p [{header}]\n0,0\n1,2\n2,-1\n")
    net = parse_netlist(f".domain hydraulic\nP1 a 0 CSV({tmp_path / 'p.csv'})\nR1 a 0 {R:g}")
    r = simulate(net, outputs=["q(R1)"], t_end=2.0, dt=0.5)
    p = np.interp(r.t, [0, 1, 2], [0, 2, -1]) * factor
    assert np.allclose(r["q(R1)"], p / R, rtol=1e-12, atol=0)


@pytest.mark.parametrize("header,factor", [("bbl/d", BBL_PER_DAY), ("l/s", 1e-3),
                                           ("m^3/s", 1.0)])
def test_a_flow_csv_in_field_units_drives_a_flow_source(tmp_path, header, factor):
    (tmp_path / "q.csv").write_text(f"t [s],q [{header}]\n0,100\n1,300\n")
    net = parse_netlist(f".domain hydraulic\nQ1 a 0 CSV({tmp_path / 'q.csv'})\nR1 a 0 {R:g}")
    r = simulate(net, outputs=["p(a)"], t_end=1.0, dt=0.25)
    assert np.allclose(r["p(a)"], (100 + 200 * r.t) * factor * R, rtol=1e-12, atol=0)


def test_an_acceleration_csv_in_feet_per_second_squared(tmp_path):
    (tmp_path / "a.csv").write_text("t [s],a [ft/s^2]\n0,2\n1,2\n")
    net = parse_netlist(f"A1 a 0 CSV({tmp_path / 'a.csv'})\nD1 a 0 1")
    r = simulate(net, outputs=["v(a)"], t_end=1.0, dt=0.25)
    assert np.allclose(r["v(a)"], 2 * 0.3048 * r.t, rtol=1e-12, atol=1e-15)


def test_a_unit_of_another_quantity_is_refused_at_its_line(tmp_path):
    (tmp_path / "p.csv").write_text("t [s],p [lbf]\n0,0\n1,2\n")
    with pytest.raises(NetlistError, match=r"p\.csv:1: .*in 'lbf', a quantity in N, but the "
                       "source it drives is in Pa"):
        load_series(tmp_path / "p.csv", unit="Pa")
    (tmp_path / "bad.csv").write_text("t [s],p [furlong]\n0,0\n1,2\n")
    with pytest.raises(NetlistError, match=r"unknown unit 'furlong'.*pressure unit: .*psi"):
        load_series(tmp_path / "bad.csv", unit="Pa")
    (tmp_path / "p.net").write_text(".domain hydraulic\nP1 a 0 CSV(p.csv)\nR1 a 0 1e9\n")
    r = _run(tmp_path, "p.net", "--t-end", "1", "--to", "q(R1)")
    assert r.returncode == 2 and "p.csv:1:" in r.stderr and "Traceback" not in r.stderr


# --- a netlist's own CSV source under --periodic ------------------------------------------

def _one_period(path, values, unit: str, column: str = "F") -> np.ndarray:
    """One period of samples at 0.01 s (the last the first again: it closes); the values
    as written."""
    t = np.arange(101) / 100
    written = [f"{b:.9g}" for b in values(t)]
    rows = [f"{a:.2f},{b}" for a, b in zip(t, written, strict=True)]
    path.write_text(f"t [s],{column} [{unit}]\n" + "\n".join(rows) + "\n")
    return np.array([float(b) for b in written])


def test_a_rectifier_driven_by_a_netlist_csv_reaches_its_closed_form_periodically(tmp_path):
    p = _one_period(tmp_path / "p.csv", lambda t: 14.5 * np.sin(2 * np.pi * t), "psi", "p")
    (tmp_path / "rect.net").write_text(".domain hydraulic\nP1 a 0 CSV(p.csv)\nV1 a b\n"
                                       f"R1 b 0 {R:g}\n")
    out = _table(_run(tmp_path, "rect.net", "--periodic", "--t-end", "1", "--dt", "0.01",
                      "--to", "q(V1)"))
    assert out.shape == (101, 2)
    assert np.allclose(out[:, 1], np.maximum(p * PSI, 0) / R, rtol=1e-9,
                       atol=1e-9 * 14.5 * PSI / R)


FRICTION = "M1 a 1\nK1 a 0 100\nD1 a 0 10\nY1 a 0 Fs=20 Fk=15\n"
SMOOTH = "M1 a 1\nK1 a 0 poly=100,0,1e3\nD1 a 0 20\n"


def _force(t):
    return 40 * np.sin(2 * np.pi * t) + 10 * np.cos(4 * np.pi * t)


@pytest.mark.parametrize("body,what", [(FRICTION, "exact events"), (SMOOTH, "smooth engine")])
def test_a_netlist_csv_repeats_under_periodic_as_the_same_file_given_by_input_csv(
        tmp_path, body, what):
    _one_period(tmp_path / "f.csv", _force, "N")
    (tmp_path / "own.net").write_text(body + "F1 a 0 CSV(f.csv)\n")
    (tmp_path / "given.net").write_text(body + "F1 a 0 0\n")
    common = ("--periodic", "--t-end", "1", "--dt", "0.01", "--to", "x(a)", "--to", "v(a)")
    own = _run(tmp_path, "own.net", *common)
    given = _run(tmp_path, "given.net", *common, "--input-csv", "F1=f.csv")
    assert what in own.stderr and "periodic steady state" in own.stderr, own.stderr
    a, b = _table(own), _table(given)
    assert a.shape == b.shape == (101, 3)
    assert np.max(np.abs(a - b)) <= 1e-12 * np.abs(b).max()


@pytest.mark.parametrize("body,tol", [(FRICTION, 1e-7), (SMOOTH, 1e-7)])
def test_the_periodic_state_of_a_csv_force_is_where_its_repeated_transient_ends(
        tmp_path, body, tol):
    """The friction engine's periodic iteration, and the smooth engine's shooting, against
    a transient from rest with the force repeated (``--repeat``) for 12 periods: its last
    period (free motions decay as e^(-5 t) and e^(-10 t): by e^(-55) at its start)."""
    _one_period(tmp_path / "f.csv", _force, "N")
    (tmp_path / "own.net").write_text(body + "F1 a 0 CSV(f.csv)\n")
    steady = _table(_run(tmp_path, "own.net", "--periodic", "--t-end", "1", "--dt", "0.01",
                         "--to", "v(a)"))
    long = _table(_run(tmp_path, "own.net", "--repeat", "--t-end", "12", "--dt", "0.01",
                       "--to", "v(a)"))
    last = long[-101:]
    assert np.allclose(last[:, 0] - 11, steady[:, 0], atol=1e-9)
    assert np.max(np.abs(last[:, 1] - steady[:, 1])) < tol * np.ptp(steady[:, 1])


# --- the smooth engine takes inputs --------------------------------------------------------

def test_a_smooth_netlist_takes_input_as_if_written_in_the_netlist(tmp_path):
    (tmp_path / "zero.net").write_text(SMOOTH + "F1 a 0 0\n")
    (tmp_path / "sin.net").write_text(SMOOTH + "F1 a 0 SIN(0 40 1)\n")
    common = ("--t-end", "2", "--dt", "0.01", "--to", "x(a)", "--to", "f(K1)")
    a = _table(_run(tmp_path, "zero.net", *common, "--input", "F1=SIN(0 40 1)"))
    b = _table(_run(tmp_path, "sin.net", *common))
    assert np.array_equal(a, b)
    assert np.ptp(b[:, 1]) > 0.1  # it moved: the input reached the engine


def test_the_energy_balance_counts_the_work_of_the_waveform_given(tmp_path):
    _one_period(tmp_path / "f.csv", _force, "N")
    force = load_series(tmp_path / "f.csv", unit="N")
    net = parse_netlist(SMOOTH + "F1 a 0 0\n")
    r, balance = simulate_smooth_energy(net, outputs=["v(a)"], t_end=1.0, dt=1e-3,
                                        inputs={"F1": force})
    assert balance.relative < 1e-6
    # the force's work, by the test's own trapezoid over the 1 ms grid
    power = np.interp(r.t, force.times, force.values) * r["v(a)"]
    by_hand = float(np.sum(np.diff(r.t) * (power[1:] + power[:-1]) / 2))
    assert balance.work["F1"][-1] == pytest.approx(by_hand, rel=1e-4)
    assert abs(by_hand) > 1.0  # the force did work: the sum is not a zero matched to zero


def test_smooth_inputs_refused_with_the_reason():
    net = parse_netlist(SMOOTH + "F1 a 0 0\n")
    with pytest.raises(AnalysisError, match=r"unknown source\(s\) F9 \(sources: F1\)"):
        simulate_smooth(net, outputs=["x(a)"], t_end=1.0, inputs={"F9": wf.Step(1.0)})
    with pytest.raises(AnalysisError, match="must be a waveform"):
        simulate_smooth(net, outputs=["x(a)"], t_end=1.0, inputs={"F1": np.zeros(11)})
    with pytest.raises(AnalysisError, match="does not repeat with the period 1 s"):
        periodic_smooth(net, outputs=["x(a)"], period=1.0, dt=0.01,
                        inputs={"F1": wf.Sine(0.0, 40.0, 1.5)})


@pytest.mark.parametrize("args,why", [
    (["--input", "F9=SIN(0 1 1)"], "no source 'F9' in zero.net (sources: F1)"),
    (["--input-csv", "F1=nan.csv"], "nan.csv:3:"),
    (["--input-csv", "F1=missing.csv"], "missing.csv"),
    (["--periodic", "--ic", "v(a)=1"], "--ic with --periodic"),
])
def test_the_command_line_refuses_bad_smooth_inputs(tmp_path, args, why):
    (tmp_path / "zero.net").write_text(SMOOTH + "F1 a 0 0\n")
    (tmp_path / "nan.csv").write_text("t [s],F [N]\n0,0\n1,nan\n")
    r = _run(tmp_path, "zero.net", "--t-end", "1", "--dt", "0.01", "--to", "x(a)", *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert why in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_repeat_runs_a_smooth_netlists_csv_again_and_again(tmp_path):
    """``--repeat``: a triangle force of one period in the netlist's CSV, over 3 s, is the
    same run as the force written out as one PWL over the 3 s (the integrator's steps are
    its own: to its tolerance)."""
    (tmp_path / "f.csv").write_text("t [s],F [N]\n0,0\n0.25,30\n0.75,-30\n1,0\n")
    points = " ".join(f"{k + t:g} {f:g}" for k in range(3) for t, f in
                      ((0, 0), (0.25, 30), (0.75, -30))) + " 3 0"
    (tmp_path / "csv.net").write_text(SMOOTH + "F1 a 0 CSV(f.csv)\n")
    (tmp_path / "pwl.net").write_text(SMOOTH + f"F1 a 0 PWL({points})\n")
    common = ("--t-end", "3", "--dt", "0.01", "--to", "x(a)")
    a = _table(_run(tmp_path, "csv.net", *common, "--repeat"))
    b = _table(_run(tmp_path, "pwl.net", *common))
    assert a.shape == b.shape == (301, 2)
    assert np.max(np.abs(a[:, 1] - b[:, 1])) < 1e-6 * np.ptp(b[:, 1])
    assert math.isclose(np.ptp(b[:, 1]), np.ptp(a[:, 1]), rel_tol=1e-5)


@pytest.mark.parametrize("extra,text", [
    (("--input-csv", "F1=huge.csv"), "F1 a 0 0"),
    (("--input", "F1=SIN(0 1e300 1)"), "F1 a 0 0"),
    ((), "F1 a 0 SIN(0 1e300 1)"),
    (("--periodic",), "F1 a 0 SIN(0 1e300 1)"),
    (("--energy",), "F1 a 0 SIN(0 1e300 1)"),
])
def test_a_force_past_floating_points_range_is_refused_not_an_internal_error(
        tmp_path, extra, text):
    """A 1e300 N force: the integrator's step sizes overflow.  It was an "internal error"
    (exit 1, numpy's warnings on stderr) before the fifteenth session."""
    (tmp_path / "huge.csv").write_text("t,F\n0,0\n1,1e308\n")
    (tmp_path / "big.net").write_text(SMOOTH + text + "\n")
    r = _run(tmp_path, "big.net", "--t-end", "1", "--dt", "0.01", "--to", "x(a)", *extra)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "left floating point's range" in r.stderr and "Traceback" not in r.stderr
    assert "internal error" not in r.stderr and "Warning" not in r.stderr, r.stderr
