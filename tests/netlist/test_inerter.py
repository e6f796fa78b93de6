"""The inerter ``B``: force = b (a1 - a2) between two nodes, added as one row of the
element table (issue 18 item 6).  Every expected value is a closed form worked here.
"""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
import sympy as sp

import ve_circuits as vc
from ve_circuits.analog.spice import run_ngspice, spice_deck
from ve_circuits.drawing import layout
from ve_circuits.netlist.elements import Domain, Role, kind_of_name

# An inerter b to the frame and a spring k: b x'' + k x = F, omega^2 = k/b.
OSCILLATOR = ".param b=2 k=8\nB1 a 0 {b}\nK1 a 0 {k}\nF1 a 0 1\n"
B, K = 2.0, 8.0
OMEGA = np.sqrt(K / B)  # 2 rad/s


def test_the_row():
    kind = kind_of_name(Domain.MECHANICAL, "B1")
    assert (kind.noun, kind.role, kind.unit, kind.grounded) == ("inerter", Role.A_STORE,
                                                                "kg", False)
    assert kind.analogue == ("L", "C")  # force-voltage: an inductor; force-current: a capacitor


def test_oscillator_state_space_poles_are_plus_minus_i_omega():
    net = vc.parse_netlist(OSCILLATOR)
    nss = vc.numeric_state_space(net, outputs=["x(a)"])
    poles = np.sort_complex(np.linalg.eigvals(nss.A))
    assert np.allclose(poles, [-1j * OMEGA, 1j * OMEGA], atol=1e-12)


def test_oscillator_transfer_function_is_one_over_b_s2_plus_k():
    net = vc.parse_netlist(OSCILLATOR)
    tf = vc.transfer_function(net, "F1", "x(a)")
    s, b, k = sp.symbols("s b k")
    assert sp.simplify(tf.num / tf.den - 1 / (b * s**2 + k)) == 0


def test_oscillator_step_response_is_one_minus_cos():
    # from rest under a unit force: x = (1/k) (1 - cos(omega t))
    net = vc.parse_netlist(OSCILLATOR)
    r = vc.simulate(net, outputs=["x(a)"], t_end=5.0, dt=0.01)
    exact = (1 - np.cos(OMEGA * r.t)) / K
    assert np.max(np.abs(r["x(a)"] - exact)) < 1e-10 * np.max(exact)


def test_inerter_to_the_frame_adds_to_the_mass():
    # m x'' + b x'' + k x = F: x/F = 1/((m + b) s^2 + k)
    net = vc.parse_netlist("M1 a 3\nB1 a 0 2\nK1 a 0 10\nF1 a 0 1\n")
    tf = vc.transfer_function(net, "F1", "x(a)")
    s = sp.Symbol("s")
    assert sp.simplify(tf.num / tf.den - 1 / (5 * s**2 + 10)) == 0


def test_inerter_between_two_masses():
    # [[m1+b, -b], [-b, m2+b]] x'' + diag(k1, k2) x = (F, 0); Cramer for x(c):
    # x(c)/F = b s^2 / ((m1+b) s^2 + k1)((m2+b) s^2 + k2) - b^2 s^4)
    m1, m2, b, k1, k2 = 1, 1, 2, 10, 10
    net = vc.parse_netlist(f"M1 a {m1}\nM2 c {m2}\nB1 a c {b}\nK1 a 0 {k1}\nK2 c 0 {k2}\n"
                           "F1 a 0 1\n")
    tf = vc.transfer_function(net, "F1", "x(c)")
    s = sp.Symbol("s")
    hand = b * s**2 / (((m1 + b) * s**2 + k1) * ((m2 + b) * s**2 + k2) - b**2 * s**4)
    assert sp.simplify(tf.num / tf.den - hand) == 0


def test_inerter_between_two_nodes_is_a_state_across_it():
    # no mass: the inerter's relative velocity v(a) - v(c) is the state
    net = vc.parse_netlist("K1 a 0 10\nB1 a c 2\nK2 c 0 10\nF1 a 0 1\n")
    ss = vc.state_space(net, outputs=["x(c)"])
    assert "v(a,c)" in ss.states
    tf = vc.transfer_function(net, "F1", "x(c)")
    s = sp.Symbol("s")
    # node c: b s^2 (x_c - x_a) + k2 x_c = 0; node a: k1 x_a + b s^2 (x_a - x_c) = F
    b, k1, k2 = 2, 10, 10
    hand = b * s**2 / (k1 * (b * s**2 + k2) + k2 * b * s**2)
    assert sp.simplify(tf.num / tf.den - hand) == 0


def test_analogues_map_it_to_the_dual_of_the_mass():
    net = vc.parse_netlist("M1 a 1\nB1 a c 2\nK1 a 0 10\nK2 c 0 10\nF1 a 0 1\n")
    fc = vc.electrical_analogue(net, analogy="force-current")
    fv = vc.electrical_analogue(net, analogy="force-voltage")
    cb = next(e for e in fc.analogue.elements if e.name.endswith("B1"))
    lb = next(e for e in fv.analogue.elements if e.name.endswith("B1"))
    assert (cb.kind.noun, float(cb.value), set(cb.nodes)) == ("capacitor", 2.0, {"a", "c"})
    assert (lb.kind.noun, float(lb.value)) == ("inductor", 2.0)


def test_drawn_with_its_own_symbol():
    drawing = layout(vc.parse_netlist(OSCILLATOR))
    names = {s.element: s.symbol.name for s in drawing.symbols}
    assert names["B1"] == "inerter"


NGSPICE = shutil.which("ngspice")
needs_ngspice = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")


@needs_ngspice
def test_ngspice_runs_the_inerter_as_a_capacitor_in_force_current():
    net = vc.parse_netlist(OSCILLATOR)
    deck = spice_deck(net, analogy="force-current", t_end=5.0, dt=1e-3, outputs=["x(a)"])
    assert "CB1 a 0 2" in deck.text  # the ideal capacitor C = b
    result = run_ngspice(deck)
    exact = (1 - np.cos(OMEGA * result.t)) / K
    ours = vc.simulate(net, outputs=["x(a)"], t=result.t)["x(a)"]
    peak = np.max(exact)
    # ngspice's trapezoidal rule: phase error ~ t_end dt^2 omega^3 / 12 = 3e-6 of the peak
    assert np.max(np.abs(result.y[:, 0] - exact)) < 2e-5 * peak
    assert np.max(np.abs(ours - exact)) < 1e-10 * peak


def test_every_command_takes_it(tmp_path, capsys):
    from ve_circuits.cli.app import main

    path = tmp_path / "osc.net"
    path.write_text(OSCILLATOR, encoding="utf-8")
    commands = [["check", str(path)], ["ss", str(path)], ["ss", str(path), "--steps"],
                ["tf", str(path), "--from", "F1", "--to", "x(a)"],
                ["simulate", str(path), "--t-end", "1", "--dt", "0.1", "--to", "x(a)"],
                ["analog", str(path), "--analogy", "force-current"],
                ["spice", str(path), "--analogy", "force-voltage", "--t-end", "1", "--dt",
                 "0.01", "-o", str(tmp_path / "osc.cir")],
                ["draw", str(path), "-o", str(tmp_path / "osc.png")]]
    outputs = {}
    for command in commands:
        status = main(command)
        out, err = capsys.readouterr()
        assert status == 0, (command, err)
        outputs[command[0] + ("-steps" if "--steps" in command else "")] = out
    assert "1 inerter" in outputs["check"]
    assert "B1: inerter, a -> 0, value b [kg]" in outputs["ss-steps"]
    assert "(b*s**2 + k)" in outputs["tf"]
    assert "LB1" in (tmp_path / "osc.cir").read_text(encoding="utf-8")  # force-voltage: L = b
    assert (tmp_path / "osc.png").stat().st_size > 0



def test_energy_stored_in_the_inerter_is_half_b_v_squared():
    # the balance closes, and the inerter's share is (1/2) b (v(a) - v(b))^2
    net = vc.parse_netlist("M1 a 1\nB1 a c 2\nK1 a 0 10\nK2 c 0 10\nD1 c 0 0.3\n"
                           "F1 a 0 PWL(0 0 1 1 5 1)\n")
    r = vc.simulate(net, outputs=["v(a)", "v(c)"], t_end=5.0, dt=0.01)
    e = vc.energy_balance(r)
    assert e.relative_residual < 1e-10
    assert np.allclose(e.stored["B1"], 0.5 * 2.0 * (r["v(a)"] - r["v(c)"]) ** 2,
                       rtol=1e-9, atol=1e-14)
