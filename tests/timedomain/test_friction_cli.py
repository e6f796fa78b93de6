"""The command line with friction and stops: hostile input refused at FILE:LINE, exit 2;
linear-only commands refuse them with the reason; simulate runs them."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
NETLISTS = ROOT / "netlists"


@pytest.mark.parametrize("line,why", [
    ("Y1 a 0 Fs=-3", "must be finite and > 0"),
    ("Y1 a 0 Fs=3 Fk=-1", "must be finite and >= 0"),
    ("Y1 a 0 Fs=3 Fk=4", "exceeds the static force"),
    ("Y1 a 0 Fs=3 c=-2", "viscous friction coefficient"),
    ("Y1 a 0 mu=0.3", "mu and N go together"),
    ("Y1 a 0", "has no friction force"),
    ("Y1 a 0 Fs=1 speed=3", "has no option"),
    ("G1 a 0 gap=0.01", "no contact stiffness"),
    ("G1 a 0 k=0 gap=0.01", "must be finite and > 0"),
    ("G1 a 0 k=1e4 d=-1", "contact damping"),
    ("G1 a 0 k=1e4 gap=-0.1 sides=2", "two-sided stop"),
    ("G1 a 0 k=1e4 sides=3", "sides=1 or sides=2"),
    ("G1 a a k=1e4", "both ends"),
])
def test_bad_nonlinear_lines_are_refused_at_their_line(tmp_path, line, why):
    from ve_circuits.errors import NetlistError
    from ve_circuits.netlist.parser import read_netlist

    net = tmp_path / "bad.net"
    net.write_text(f"M1 a 1\nK1 a 0 100\n{line}\n")
    with pytest.raises(NetlistError) as err:
        read_netlist(net)
    assert f"{net}:3: error:" in str(err.value) and why in str(err.value)


def test_the_command_line_exits_2_on_a_bad_friction_line(tmp_path, cli):
    net = tmp_path / "bad.net"
    net.write_text("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=-3\n")
    r = cli("simulate", str(net), "--t-end", "1")
    assert r.returncode == 2, r.stderr
    assert f"{net}:3: error: static friction force Fs of Y1 must be finite and > 0" in r.stderr
    assert "Traceback" not in r.stderr


def test_linear_only_commands_refuse_friction_with_the_reason(tmp_path, cli):
    from ve_circuits.analog.analogy import electrical_analogue
    from ve_circuits.analysis.laplace import transfer_function
    from ve_circuits.analysis.statespace import state_space
    from ve_circuits.errors import NetlistError
    from ve_circuits.netlist.parser import read_netlist

    net = tmp_path / "f.net"
    net.write_text("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\nF1 a 0 2\n")
    netlist = read_netlist(net)
    for call in (lambda: state_space(netlist), lambda: transfer_function(netlist, "F1", "x(a)"),
                 lambda: electrical_analogue(netlist, analogy="force-voltage")):
        with pytest.raises(NetlistError, match="Coulomb friction Y1 is nonlinear") as err:
            call()
        assert f"{net}:3: error:" in str(err.value) and "simulate" in str(err.value)
    r = cli("ss", str(net), "--steps")
    assert r.returncode == 2 and f"{net}:3: error: Coulomb friction Y1" in r.stderr


@pytest.mark.slow
def test_simulate_and_check_run_friction(tmp_path, cli):
    net = tmp_path / "f.net"
    net.write_text("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\nF1 a 0 2\n")
    r = cli("check", str(net))
    assert r.returncode == 0 and "x(Y1)" in r.stdout and "exact" in r.stderr
    r = cli("simulate", str(net), "--t-end", "1", "--dt", "0.1", "--to", "x(a)", "--to",
             "f(Y1)", "--energy")
    assert r.returncode == 0, r.stderr
    rows = [line.split(",") for line in r.stdout.splitlines()]
    assert rows[0] == ["t", "x(a)", "f(Y1)"]
    # from rest the 2 N push beats Fs = 1 N: it slips to 2 (F - Fk)/k = 0.02 m and sticks
    # there (the spring's 2 N then balances the push, 0 N left for the friction)
    assert float(rows[-1][1]) == pytest.approx(0.02, abs=1e-12)
    assert float(rows[-1][2]) == pytest.approx(0.0, abs=1e-9)
    assert "energy into Y1 over the run: 0.02 " in r.stderr  # Fk * 0.02 m, in J
    assert "work of F1: 0.04" in r.stderr  # 2 N * 0.02 m
    closes = float(r.stderr.split("balance closes to ")[1].split()[0])
    assert closes < 1e-9
    r = cli("simulate", str(net), "--t-end", "1", "--periodic", "--to", "x(a)", "--to",
            "f(Y1)")
    # the periodic state this start reaches is that rest, the whole period through
    assert r.returncode == 0 and "periodic steady state after" in r.stderr, r.stderr
    rows = [[float(x) for x in line.split(",")] for line in r.stdout.splitlines()[1:]]
    assert all(x == pytest.approx(0.02, abs=1e-12) and f == pytest.approx(0.0, abs=1e-9)
               for _, x, f in rows)


def test_draw_labels_friction_and_stops_with_their_options():
    from ve_circuits.drawing.layout import layout
    from ve_circuits.netlist.parser import parse_netlist

    net = parse_netlist("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1.5 Fk=1 c=0.2\n"
                        "G1 a 0 k=1e4 d=3 gap=0.01 sides=2\n")
    labels = {s.element: s.label for s in layout(net).symbols}
    assert labels["Y1"] == "Y1 friction\nFs=1.5 N Fk=1 N c=0.2 N·s/m"
    assert labels["G1"] == "G1 stop k=1e+04 N/m\ngap=0.01 m d=3 N·s/m two-sided"


def test_parameter_values_that_break_the_friction_law_are_refused_at_the_line(tmp_path):
    from ve_circuits.errors import NetlistError

    net = tmp_path / "p.net"
    net.write_text(".param fk=1\nM1 a 1\nK1 a 0 100\nY1 a 0 Fs=2 Fk={fk}\n")
    from ve_circuits.netlist.parser import read_netlist
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    with pytest.raises(NetlistError, match=r"p.net:4: error: friction Y1: Fs = 2 N, Fk = 5 N"):
        simulate_nonlinear(read_netlist(net), t_end=1.0, values={"fk": 5})


def test_friction_on_a_massless_node_is_refused_with_the_reason():
    from ve_circuits.errors import AnalysisError
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    with pytest.raises(AnalysisError, match="node without mass"):
        simulate_nonlinear(parse_netlist("M1 a 1\nK1 a b 100\nY1 b 0 Fs=1\nF1 a 0 2"),
                           t_end=1.0)
    with pytest.raises(AnalysisError, match="stick constraint is singular"):
        simulate_nonlinear(parse_netlist("M1 a 1\nM2 b 1\nK1 a 0 10\nY1 a b Fs=1\n"
                                         "Y2 a b Fs=2\n.ic x(K1)=0.5"), t_end=1.0)


def test_a_displacement_source_with_friction_is_refused_naming_it():
    from ve_circuits.errors import AnalysisError
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    net = parse_netlist("S1 top 0 SIN(0 0.5 0.1)\nK1 top a 1e3\nM1 a 1\nY1 a 0 Fs=1")
    with pytest.raises(AnalysisError, match=r"source\(s\) S1 enter the states"):
        simulate_nonlinear(net, t_end=1.0)


def test_a_source_that_sets_a_frictions_motion_is_refused_for_that_reason(tmp_path, cli):
    """A velocity source on the friction's node (its relative velocity is the source's:
    no force of it changes it) and a displacement source there (its derivative) are
    refused naming the source; before, both blamed a missing mass (M1 is on the node)."""
    cases = [("V1 a 0 SIN(0 0.1 1)", "relative velocity is set by source(s) V1 alone"),
             ("S1 a 0 SIN(0 0.1 1)", "relative velocity of Y1 is the derivative of source(s) S1")]
    for line, why in cases:
        net = tmp_path / "driven.net"
        net.write_text(f"M1 a 1\nK1 a 0 10\nY1 a 0 Fs=1\n{line}\n")
        r = cli("simulate", str(net), "--t-end", "1")
        assert r.returncode == 2 and why in r.stderr, r.stderr
        assert "Traceback" not in r.stderr and "without mass" not in r.stderr


def test_a_displacement_source_through_a_spring_is_a_force_source(tmp_path, cli):
    """``K2 a b 100`` to ``S1 b 0 SIN(0 0.1 1)`` pushes the mass with ``100 (x_b - x_a)``:
    the same as ``K2 a 0 100`` and a force ``SIN(0 10 1)`` on it (hand algebra), events
    and all.  Only the output ``v(b)`` (the source's derivative) is refused, by name."""
    common = "M1 a 1\nK1 a 0 10\nY1 a 0 Fs=1\n"
    runs = []
    for tail in ("K2 a b 100\nS1 b 0 SIN(0 0.1 1)\n", "K2 a 0 100\nF1 a 0 SIN(0 10 1)\n"):
        net = tmp_path / f"n{len(runs)}.net"
        net.write_text(common + tail)
        r = cli("simulate", str(net), "--t-end", "2", "--to", "x(a)")
        assert r.returncode == 0, r.stderr
        runs.append(np.array([[float(v) for v in row] for row in
                              csv.reader(r.stdout.splitlines()[1:])]))
    assert runs[0].shape == runs[1].shape
    assert np.max(np.abs(runs[0] - runs[1])) <= 1e-9 * np.max(np.abs(runs[1][:, 1]))
    r = cli("simulate", str(tmp_path / "n0.net"), "--t-end", "2")  # default outputs: v(b)
    assert r.returncode == 2 and "the output(s) v(b) are the derivative of source(s) S1" \
        in r.stderr, r.stderr


def test_the_shipped_coulomb_oscillator_and_its_plot(tmp_path, cli):
    # closed form: half swings end at (-1)^j (0.105 - 0.02 j), j = 1..5, pi/10 s apart;
    # then stuck at -0.005 m (0.5 N < Fs = 1 N); the friction took 0.5 k (x0^2 - x5^2)
    out, png = tmp_path / "co.csv", tmp_path / "co.png"
    done = cli("simulate", str(NETLISTS / "nonlinear" / "coulomb_oscillator.net"),
                "--t-end", "3", "--dt", "0.001", "--to", "x(a)", "--csv", str(out),
                "--plot", str(png), "--energy")
    assert done.returncode == 0, done.stderr
    rows = list(csv.reader(out.open()))[1:]
    t = [float(r[0]) for r in rows]
    x = [float(r[1]) for r in rows]
    for j in range(1, 6):
        k = round(j * math.pi / 10 / 0.001)  # the grid point nearest the turning time
        assert abs(x[k] - (-1) ** j * (0.105 - 0.02 * j)) < 1e-6, (j, t[k], x[k])
    assert all(abs(v + 0.005) < 1e-12 for v in x[round(1.6 / 0.001):])
    assert "energy into Y1 over the run: 0.55" in done.stderr
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_smooth_network_is_plotted_one_panel_a_unit(tmp_path, cli):
    png = tmp_path / "gs.png"
    done = cli("simulate", str(NETLISTS / "nonlinear" / "gas_shock_absorber.net"),
                "--t-end", "0.5", "--dt", "0.005", "--to", "x(top)", "--to", "p(g)",
                "--plot", str(png))
    assert done.returncode == 0, done.stderr
    assert f"wrote {png}" in done.stderr and png.stat().st_size > 10_000


def test_an_energy_balance_out_of_floating_point_range_is_a_negative_verdict(tmp_path, cli):
    # x0 = 1e300 on a 100 N/m spring stores 5e601 J: inf in floats; the balance cannot
    # close, and says so with exit 1 (it printed 'closes to nan' with exit 0 before)
    net = tmp_path / "huge.net"
    net.write_text("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1e300\n.ic x(K1)=1e300\n")
    r = cli("simulate", str(net), "--t-end", "1", "--to", "x(a)", "--energy")
    assert r.returncode == 1, r.stderr
    assert "balance DOES NOT CLOSE: residual nan" in r.stderr
    assert "Warning" not in r.stderr and "Traceback" not in r.stderr


def test_a_friction_beside_springs_through_massless_nodes_is_not_refused(tmp_path):
    """Before, a rounding residue of the assembly (-5.6e-17 where a force's derivative
    does not enter) made the event engine refuse this network as driven by "a
    displacement or acceleration source".  Slipping all along (w > 0 from the first
    instant: 0 events), the friction is the constant force -Fs on n1: the linear engine
    with that force source instead is the independent reference."""
    base = ("M1 n1 1\nM3 n3 1\nK0 n1 n2 1\nK1 n1 n3 1\nK2 n1 n2 1\nK3 n1 n2 1\n"
            "K4 n1 n4 1\nK5 n4 n2 1\nK6 n2 n3 2\nF1 n2 0 1\n")
    rows = {}
    for name, last in (("friction", "Y1 n1 0 Fs=0.1\n"), ("force", "F2 n1 0 -0.1\n")):
        (tmp_path / f"{name}.net").write_text(base + last)
        done = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate",
                               str(tmp_path / f"{name}.net"), "--t-end", "2", "--to", "x(n1)",
                               "--csv", str(tmp_path / f"{name}.csv")],
                              capture_output=True, text=True, cwd=ROOT, timeout=120)
        assert done.returncode == 0, done.stderr
        with open(tmp_path / f"{name}.csv", encoding="utf-8") as fh:
            rows[name] = [float(r[1]) for r in csv.reader(line for line in fh
                                                          if not line.startswith("#"))
                          if r[0] != "t"]
    got, ref = np.array(rows["friction"]), np.array(rows["force"])
    assert got.size == ref.size == 1001
    assert np.max(np.abs(got - ref)) <= 1e-9 * np.ptp(ref)


@pytest.mark.parametrize(("net", "dt", "half_period"), [
    # 1 kg on 1e6 N/m: 1000 rad/s; on a 10 ms grid the reversals (and sticks) 3.14 ms apart
    # were found at every third one, and the event times printed were wrong
    ("M1 a 1\nK1 a 0 1e6\nY1 a 0 Fs=100\n.ic x(K1)=0.001\n", "0.01", math.pi / 1000),
    # pressed by its own spring with mu = 1e6: slipping, sqrt(k2 (1 + mu) / m) = 5000 rad/s
    ("M1 a 2\nK2 a 0 50\nY1 a 0 mu=1e6 N=f(K2)\n.ic v(a)=1.5\n", "0.001",
     math.pi / math.sqrt(50 * (1 + 1e6) / 2)),
])
def test_a_grid_too_coarse_for_a_small_networks_oscillation_is_refused(tmp_path, net, dt,
                                                                      half_period):
    path = tmp_path / "fast.net"
    path.write_text(net)
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(path),
                           "--t-end", "0.05", "--dt", dt], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "(--dt) is longer than half a period" in done.stderr
    assert f"({half_period:.3g} s)" in done.stderr and "Traceback" not in done.stderr
    ok = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(path),
                         "--t-end", "0.05", "--dt", f"{half_period / 2:.3g}", "--csv",
                         str(tmp_path / "ok.csv")], capture_output=True, text=True, cwd=ROOT,
                        timeout=120)
    assert ok.returncode == 0, ok.stderr


def test_check_refuses_smooth_kinds_beside_friction_as_simulate_does(tmp_path, cli):
    """A polynomial spring and a friction: ``check`` gave the state-space refusal (``use
    simulate``), which simulate then refuses; now both say the engines are not joined."""
    net = tmp_path / "both.net"
    net.write_text("M1 a 1\nK1 a 0 poly=100,0,1e4\nY1 a 0 Fs=1\n.ic x(K1)=0.1\n")
    for command in ("check", "simulate"):
        r = cli(command, str(net), *(["--t-end", "1"] if command == "simulate" else []))
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert f"{net}:3: error: Coulomb friction Y1 with smooth nonlinear elements in one " \
            "netlist" in r.stderr, (command, r.stderr)


def test_simulate_runs_a_chain_started_at_its_breakaway(tmp_path, cli):
    """The chain of tests/timedomain/test_friction.py (every block at exactly its
    break-away force) as the user runs it, on simulate's own grid (t_end/1000): exit 0,
    the last block moving forwards only (no stick comes: its frictionless closed form is
    there), not the chattering refusal it met before."""
    lines = ["V1 p 0 PWL(0 0 1 0.1)", "K0 p n1 100"]
    for i in range(1, 7):
        lines += [f"M{i} n{i} 1", f"Y{i} n{i} 0 Fs=1",
                  f"K{i} n{i} n{i + 1} 100" if i < 6 else f"K{i} n{i} 0 100"]
    lines.append(".ic " + " ".join(f"x(K{i})={(6 - i) / 100!r}" for i in range(6)))
    net = tmp_path / "chain.net"
    net.write_text("\n".join(lines) + "\n")
    r = cli("simulate", str(net), "--t-end", "0.5", "--to", "x(n6)")
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(r.stdout.splitlines()))[1:]
    x = np.array([float(row[1]) for row in rows])
    assert x[-1] > x[0] and np.all(np.diff(x) >= -1e-15)
