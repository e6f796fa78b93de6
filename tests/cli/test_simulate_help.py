"""What ``simulate --help`` says of the start, against what the command does: the help had
drifted behind the sixteenth session's starts (hydraulic ``--ic``, the ``.ic`` under
``--repeat``)."""

from __future__ import annotations

import numpy as np


def test_the_ic_help_names_the_hydraulic_starts_and_the_command_line_takes_them(tmp_path, cli):
    """``simulate --help`` listed only the mechanical quantities of ``--ic``; a pressure
    and a flow are taken too (sixteenth session): the help names them, and an inertance
    L1 = 2 draining 0.7 m^3/s through R1 = 4 falls as 0.7 e^(-t R/L) from the one given."""
    text = " ".join(cli("simulate", "--help").stdout.split())
    assert "hydraulic: p(node)= a compliance's pressure [Pa], q(L1)= an inertance's flow " \
        "[m^3/s]" in text
    path = tmp_path / "l.net"
    path.write_text(".domain hydraulic\nL1 a 0 2\nR1 a 0 4\n")
    done = cli("simulate", str(path), "--t-end", "0.5", "--dt", "0.01", "--to", "q(L1)",
               "--ic", "q(L1)=0.7")
    assert done.returncode == 0, done.stderr
    rows = np.array([[float(v) for v in line.split(",")]
                     for line in done.stdout.splitlines()[1:]])
    np.testing.assert_allclose(rows[:, 1], 0.7 * np.exp(-rows[:, 0] * 4 / 2), rtol=1e-8)


def test_repeat_runs_the_transient_from_the_ic_as_its_help_says(tmp_path, cli):
    """``--repeat``'s help said "transient from rest"; the run starts from the .ic: a
    1 kg mass on 100 N/m released at 0.1 m (no load: the load file is all zeros) follows
    0.1 cos(10 t) damped by D1 = 0.5 (zeta = 0.025), by hand."""
    text = " ".join(cli("simulate", "--help").stdout.split())
    assert "transient from rest" not in text
    assert "(the transient from the netlist's start: rest, or its .ic and --ic)" in text
    load = tmp_path / "load.csv"
    load.write_text("t [s],F [N]\n0,0\n0.5,0\n1,0\n")
    net = tmp_path / "r.net"
    net.write_text("M1 a 1\nK1 a 0 100\nD1 a 0 0.5\nF1 a 0 0\n.ic x(K1)=0.1\n")
    done = cli("simulate", str(net), "--t-end", "2", "--dt", "0.01", "--input-csv",
               f"F1={load}", "--repeat", "--to", "x(a)")
    assert done.returncode == 0, done.stderr
    t, x = np.loadtxt(done.stdout.splitlines()[1:], delimiter=",").T
    zeta, wn = 0.25 / 10, 10.0
    wd = wn * np.sqrt(1 - zeta ** 2)
    exact = 0.1 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    np.testing.assert_allclose(x, exact, atol=1e-9)


def test_the_valve_routes_refusal_says_where_the_engine_starts(tmp_path, cli):
    """The valve engine's refusal of ``--energy`` said it "runs from rest over --t-end";
    it runs from the netlist's start (the .ic here puts 3 Pa on C1)."""
    net = tmp_path / "v.net"
    net.write_text(".domain hydraulic\nP1 a 0 0\nV1 a b Ron=1\nC1 b 0 0.5\nR1 b 0 4\n"
                   ".ic p(b)=3\n")
    done = cli("simulate", str(net), "--t-end", "1", "--to", "p(b)", "--energy")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    message = " ".join(done.stderr.split())
    assert "runs from rest" not in message
    assert "the piecewise-linear engine runs over --t-end from the netlist's start" in message
