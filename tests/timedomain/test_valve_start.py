"""The start of a hydraulic network, with and without check valves: ``.ic p(node)=`` and
``--ic``.  Until the sixteenth session the parser refused ``p(...)`` and ``q(...)`` in an
``.ic`` line (no hydraulic start could be given in any engine), and the valve engine ran
from rest whatever its ``.ic`` lines said, without a word, and refused ``--ic``.  The
expected responses are the closed forms of a compliance discharging through resistances.
"""

from __future__ import annotations

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netswitches import periodic_switches, simulate_switches
from ve_circuits.timedomain.timeresponse import simulate

#: a compliance C1 = 0.5 charged to 3 Pa behind a check valve V1 from a reservoir at 0:
#: the valve shut (3 > 0), C1 drains through R1 = 4 alone, p(b) = 3 e^(-t / (R1 C1))
VALVE = ".domain hydraulic\nP1 a 0 0\nV1 a b Ron=1\nC1 b 0 0.5\nR1 b 0 4\n.ic p(b)=3\n"


def test_a_valve_network_starts_from_its_ic_line():
    r = simulate_switches(parse_netlist(VALVE), outputs=["p(b)", "q(V1)"], t_end=1.0,
                          dt=0.01)
    np.testing.assert_allclose(r["p(b)"], 3 * np.exp(-r.t / 2.0), rtol=1e-9)
    assert np.all(r["q(V1)"] == 0) and not r.events  # shut all along


def test_the_valve_engine_takes_initial_values_over_the_ic_lines():
    r = simulate_switches(parse_netlist(VALVE), outputs=["p(b)"], t_end=1.0, dt=0.01,
                          initial={"p(b)": 5.0})
    np.testing.assert_allclose(r["p(b)"], 5 * np.exp(-r.t / 2.0), rtol=1e-9)


def test_an_ic_the_valve_network_has_no_state_for_is_refused_at_its_line():
    with pytest.raises(AnalysisError, match=r":6: cannot start from p\(a\): no such state"):
        simulate_switches(parse_netlist(VALVE.replace("p(b)=3", "p(a)=3")), outputs=["p(b)"],
                          t_end=1.0, dt=0.01)


def test_the_periodic_valve_state_is_the_same_from_rest_and_from_an_ic():
    """A sine through the valve into C1, drained by R1: one attracting cycle, whatever the
    start (each state to 1e-7 of its range)."""
    text = VALVE.replace("P1 a 0 0", "P1 a 0 SIN(0 10 1)")
    rest = periodic_switches(parse_netlist(text.replace(".ic p(b)=3\n", "")),
                             outputs=["p(b)"], period=1.0, dt=0.01)
    start = periodic_switches(parse_netlist(text), outputs=["p(b)"], period=1.0, dt=0.01)
    span = np.ptp(rest["p(b)"])
    assert span > 1.0
    assert np.max(np.abs(start["p(b)"] - rest["p(b)"])) < 1e-7 * span


def test_a_hydraulic_network_without_valves_takes_a_pressure_and_a_flow():
    """C1 = 0.5 at 3 Pa drained by R1 = 4 and R2 = 1 to a reservoir at 0 (in parallel:
    0.8, tau 0.4 s); an inertance L1 = 2 with 0.5 m^3/s into a resistance R3 = 4
    (tau L/R = 0.5 s)."""
    net = parse_netlist(".domain hydraulic\nP1 a 0 0\nR2 a b 1\nC1 b 0 0.5\nR1 b 0 4\n"
                        "L1 a c 2\nR3 c 0 4\n.ic p(b)=3 q(L1)=0.5\n")
    r = simulate(net, outputs=["p(b)", "q(L1)"], t_end=1.0, dt=0.01)
    np.testing.assert_allclose(r["p(b)"], 3 * np.exp(-r.t / 0.4), rtol=1e-9)
    np.testing.assert_allclose(r["q(L1)"], 0.5 * np.exp(-r.t / 0.5), rtol=1e-9)


def test_the_command_line_gives_a_valve_network_its_ic(tmp_path, cli):
    path = tmp_path / "valve.net"
    path.write_text(VALVE)
    done = cli("simulate", str(path), "--t-end", "0.02", "--dt", "0.01", "--to", "p(b)",
               "--ic", "p(b)=5")
    assert done.returncode == 0, done.stderr
    assert [float(v) for v in done.stdout.splitlines()[1].split(",")] == [0.0, 5.0]
    bad = cli("simulate", str(path), "--t-end", "0.02", "--to", "p(b)", "--ic", "x(Q9)=1")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr

