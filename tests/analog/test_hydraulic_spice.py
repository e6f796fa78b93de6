"""ngspice decks of hydraulic networks, plungers and valves, run in ngspice.

The independent program is ngspice: the deck ve_circuits writes is run there and
its outputs are compared with ve_circuits' own simulation on the same grid.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.analog.hydraulic import hydraulic_cross_check, hydraulic_deck
from ve_circuits.analog.spice import find_ngspice
from ve_circuits.netlist.parser import parse_netlist

needs_ngspice = pytest.mark.skipif(find_ngspice() is None and not os.environ.get(
    "REQUIRE_NGSPICE"), reason="ngspice is not installed")

MIXED = (Path(__file__).resolve().parents[2] / "netlists" / "hydraulic"
         / "plunger_spring.net").read_text(encoding="utf-8")  # the shipped example

PUMP = (Path(__file__).resolve().parents[2] / "netlists" / "valves" / "pump_valves.net"
        ).read_text(encoding="utf-8")  # the shipped example (docs/valves.md)


def _doc_row(network: str) -> list[tuple[float, float]]:
    """docs/valves.md's ngspice table: the (measured, test bound) pairs of the row whose
    network cell starts with ``network``; each test below asserts both, so the row cannot
    drift from what the test measures."""
    doc = (Path(__file__).resolve().parents[2] / "docs" / "valves.md").read_text(encoding="utf-8")
    for line in doc.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith(network):
            pairs = re.findall(r"([\d.]+e-\d+)[^;(]*\(test: ([\d.]+e-\d+)\)", cells[2])
            if pairs:  # the closed-form table above has no "(test: ...)" cells
                return [(float(m), float(b)) for m, b in pairs]
    raise AssertionError(f"docs/valves.md: no ngspice row for {network!r}: update this test")


def _as_measured(worst: float, network: str, which: int = 0) -> None:
    measured, bound = _doc_row(network)[which]
    assert worst < bound, (worst, bound)
    assert worst == pytest.approx(measured, rel=0.15), (network, worst, measured)


def test_plunger_is_a_pair_of_vccs_with_the_netlist_signs():
    net = parse_netlist(MIXED)
    deck = hydraulic_deck(net, t_end=1, dt=1e-3, outputs=["v(top)", "f(HA1)", "q(HA1)"])
    lines = deck.text.splitlines()
    # current A p(h) from top to 0 through the mechanical pair (it resists the motion) and
    # A v(top) delivered into h
    assert "g_ha1_m top 0 h 0 0.01" in lines
    assert "g_ha1_h 0 h top 0 0.01" in lines
    assert "let out1 = 0.01*v(h)" in lines and "let out2 = 0.01*v(top)" in lines


@needs_ngspice
def test_mixed_network_agrees_with_ngspice():
    outs = ["x(top)", "v(top)", "p(h)", "p(c)", "q(HR1)", "f(K1)", "f(HA1)", "q(HA1)"]
    check = hydraulic_cross_check(parse_netlist(MIXED), t_end=2.0, dt=1e-3, outputs=outs)
    rel = check.relative()
    _as_measured(max(rel), "mass–spring on a plunger through a resistance")
    assert min(check.peak) > 0


def _away_from_switches(check, events, dt):
    near = np.zeros(check.t.size, dtype=bool)
    for e in events:
        near |= np.abs(check.t - e.time) < 3 * dt
    return ~near


@needs_ngspice
def test_rectifier_agrees_with_ngspice():
    """Exact in ve_circuits; ngspice's switch acts up to one time step late, and elsewhere
    the two differ by the switch's RON (1e-6 R) and the sampled sine (dt^2 w^2 / 8)."""
    from ve_circuits.timedomain.netswitches import simulate_switches

    net = parse_netlist(".domain hydraulic\nP1 a 0 SIN(0 1e5 1)\nV1 a b\nR1 b 0 1e9\n")
    dt, outs = 1e-3, ["q(V1)", "p(b)"]
    check = hydraulic_cross_check(net, t_end=2.0, dt=dt, outputs=outs)
    events = simulate_switches(net, outputs=outs, t_end=2.0, dt=dt).events
    assert [round(e.time, 6) for e in events] == [0.0, 0.5, 1.0, 1.5]  # open, shut, ...
    _as_measured(max(check.relative()), "rectifier (ideal valve)")  # at t = 1.5 (ngspice's step)
    keep = _away_from_switches(check, events, dt)
    away = np.max(np.abs(check.ngspice[keep] - check.reference[keep]), axis=0) / check.peak
    _as_measured(float(np.max(away)), "rectifier (ideal valve)", 1)


PUMPS = {
    "no-leak": PUMP.replace("Popen=5e3 Roff=5e10", "Popen=5e3"),
    "leak": PUMP.replace("Popen=5e3 Roff=5e10", "Roff=5e10"),
}


@needs_ngspice
@pytest.mark.parametrize("case", sorted(PUMPS))
def test_pump_with_valves_agrees_with_ngspice(case):
    """Measured at dt = 2.5e-4: 2.3e-4 (no leak), 1.8e-4 (leak) of the peak; ngspice's
    switching within a step (the deviation falls with dt: 2.1e-3 and 1.5e-3 at 1e-3)."""
    outs = ["v(top)", "p(c)", "q(HV1)", "q(HV2)"]
    check = hydraulic_cross_check(parse_netlist(PUMPS[case]), t_end=2.0, dt=2.5e-4,
                                  outputs=outs)
    rel = check.relative()
    _as_measured(max(rel), {"no-leak": "pump, travelling valve with Popen, no leak",
                            "leak": "pump, leaking travelling valve without Popen"}[case])


@needs_ngspice
def test_leaking_valve_with_opening_pressure_shows_the_stated_approximation():
    """The switch leaks (dp - Popen)/Roff instead of dp/Roff: the deck says so, and the
    difference (Popen/Roff = 1e-7 m^3/s into the chamber) stays at about 1.5e-3 however
    fine the step."""
    outs = ["v(top)", "p(c)"]
    check = hydraulic_cross_check(parse_netlist(PUMP), t_end=2.0, dt=2.5e-4, outputs=outs)
    assert any("(dp - Popen)/Roff" in n for n in check.deck.notes)
    _as_measured(max(check.relative()), "pump, leaking travelling valve with Popen")


@needs_ngspice
@pytest.mark.slow
def test_spice_cli_runs_a_valve_deck(tmp_path):
    path = tmp_path / "pump.net"
    path.write_text(PUMP)
    deck = tmp_path / "pump.cir"
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "spice", str(path),
                           "--analogy", "force-current", "--t-end", "1", "--dt", "1e-3",
                           "--to", "p(c)", "--to", "q(HV2)", "-o", str(deck), "--run"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert "s_hv2 hv2_2 out hv2_2 out sw_hv2" in deck.read_text()
    assert "p(c)" in proc.stdout and "agree" in proc.stdout


@needs_ngspice
def test_force_voltage_deck_makes_the_plunger_a_transformer_and_agrees_with_ngspice():
    outs = ["x(top)", "v(top)", "p(h)", "p(c)", "q(HR1)", "f(K1)", "f(HA1)", "q(HA1)"]
    net = parse_netlist(MIXED)
    deck = hydraulic_deck(net, t_end=2.0, dt=1e-3, outputs=outs, analogy="force-voltage")
    lines = deck.text.splitlines()
    # VCVS: the force A p(h) is a voltage on the dual of the mechanical pair; its ammeter's
    # current is the velocity, and the CCCS delivers A times it into node h
    e_line = next(line for line in lines if line.startswith("e_ha1 "))
    assert e_line.split()[3:] == ["h", "0", "0.01"]
    assert "f_ha1 0 h vam_ha1 0.01" in lines
    assert not any(line.startswith("g_") for line in lines)
    check = hydraulic_cross_check(net, t_end=2.0, dt=1e-3, outputs=outs,
                                  analogy="force-voltage")
    rel = check.relative()
    _as_measured(max(rel), "force–voltage deck (transformer)")


@needs_ngspice
def test_force_voltage_pump_with_valves_agrees_with_ngspice():
    outs = ["x(top)", "v(top)", "f(K1)", "p(c)", "q(HV1)", "q(HV2)"]
    check = hydraulic_cross_check(parse_netlist(PUMPS["leak"]), t_end=2.0, dt=2.5e-4,
                                  outputs=outs, analogy="force-voltage")
    rel = check.relative()
    _as_measured(max(rel), "force–voltage deck of the leaking pump")


@pytest.mark.slow
def test_analog_cli_writes_the_circuit_of_a_pump(tmp_path):
    path = tmp_path / "pump.net"
    path.write_text(PUMP)
    fv = subprocess.run([sys.executable, "-m", "ve_circuits", "analog", str(path),
                         "--analogy", "force-voltage"], capture_output=True, text=True,
                        timeout=120)
    assert fv.returncode == 0, fv.stderr
    assert "f_ha1 0 c vam_ha1 0.001" in fv.stdout.splitlines()
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "analog", str(path),
                           "--analogy", "force-current"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "g_ha1_m top 0 c 0 0.001" in lines and "g_ha1_h 0 c top 0 0.001" in lines
    assert "vpo_hv2 hv2_1 hv2_2 5000" in lines  # HV2's opening pressure
    assert ".model sw_hv2 sw(vt=0 vh=0 ron=600000000 roff=50000000000)" in lines
    assert "v_hp1 inlet 0 100000" in lines and lines[-1] == ".end"
