"""The schematic of networks with plungers and valves, and the derivation steps of a plunger."""

from __future__ import annotations

import itertools
import subprocess
import sys
from pathlib import Path

import pytest

from ve_circuits.drawing import layout, symbol_for
from ve_circuits.netlist.parser import FRAME, parse_netlist

MIXED = (Path(__file__).resolve().parents[2] / "netlists" / "hydraulic"
         / "plunger_spring.net").read_text(encoding="utf-8")  # the shipped example

PUMP = (Path(__file__).resolve().parents[2] / "netlists" / "valves" / "pump_valves.net"
        ).read_text(encoding="utf-8")  # the shipped example (docs/valves.md)


def _on(p, seg, tol=1e-9):
    (x0, y0), (x1, y1) = seg
    if abs((x1 - x0) * (p[1] - y0) - (y1 - y0) * (p[0] - x0)) > tol:
        return False
    return min(x0, x1) - tol <= p[0] <= max(x0, x1) + tol and \
        min(y0, y1) - tol <= p[1] <= max(y0, y1) + tol


@pytest.mark.parametrize("text", [MIXED, PUMP], ids=["mixed", "pump"])
def test_plunger_drawn_on_both_sides_with_every_end_on_its_nodes_wire(text):
    net = parse_netlist(text)
    d = layout(net)
    halves = [s for s in d.symbols if s.element == "HA1"]
    assert [s.symbol.name for s in halves] == ["plunger, mechanical side (piston rod)",
                                               "plunger, hydraulic side (cylinder)"]
    assert halves[0].nodes == ("top", "0") and halves[1].nodes == net.element("HA1").nodes[2:]
    assert "F = A·Δp" in halves[0].label and "Q = A·v" in halves[1].label
    # every other element once, every end on a wire of its node (node 0 is drawn twice:
    # the frame and the reservoir, so its wires are looked up among all its entries)
    assert sorted(s.element for s in d.symbols if s.element != "HA1") == \
        sorted(e.name for e in net.elements if e.name != "HA1")
    wires: dict[str, list] = {}
    for n in d.nodes:
        wires.setdefault(n.name, []).extend(n.segments)
    for s in d.symbols:
        for node, end in zip(s.nodes * len(s.ends), s.ends, strict=False):
            assert any(_on(end, seg) for seg in wires[node]), (s.element, node, end)
    # the hydraulic part lies to the right of the mechanical part
    mech_x = max(p[0] for s in d.symbols if s.symbol.domain == "mechanical" for p in s.ends)
    hyd_x = min(p[0] for s in d.symbols if s.symbol.domain == "hydraulic" for p in s.ends)
    assert hyd_x > mech_x
    # the dashed link starts at the middle of one side and ends at the other's
    (points, label), = d.links
    for half, point in ((halves[0], points[0]), (halves[1], points[-1])):
        (xa, ya), (xb, yb) = half.ends
        assert point == pytest.approx(((xa + xb) / 2, (ya + yb) / 2))
    assert label.startswith("plunger HA1, area ")
    # it runs over the top of the drawing, horizontally and vertically only
    assert all(p[1] > max(q[1] for s in d.symbols for q in s.ends) for p in points[2:4])
    assert all(p[0] == q[0] or p[1] == q[1] for p, q in itertools.pairwise(points))
    assert sum(n.name == FRAME for n in d.nodes) == 2


def test_valve_symbol_and_label():
    row = symbol_for("hydraulic", "V")
    assert row.name == "check valve" and row.outlines
    d = layout(parse_netlist(PUMP))
    hv2 = next(s for s in d.symbols if s.element == "HV2")
    assert hv2.label == "HV2 check valve\nRon=6e+08 Popen=5000 Pa Roff=5e+10"
    assert hv2.nodes == ("c", "out")


@pytest.mark.slow
def test_draw_cli_writes_the_plunger_schematic(tmp_path):
    path = tmp_path / "pump.net"
    path.write_text(PUMP)
    out = tmp_path / "pump.png"
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "draw", str(path), "-o",
                           str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_steps_of_a_plunger_write_the_transformer_relations_and_give_the_state_space():
    import sympy as sp

    from ve_circuits.analysis.steps import derive

    net = parse_netlist(MIXED)
    d = derive(net, outputs=["v(top)"])
    A_, m, k, R, C = sp.symbols("A m k R C")
    fm, vm, fh, vh = sp.symbols("f_HA1_mech v_HA1_mech f_HA1_hyd v_HA1_hyd")
    assert sp.Eq(fm, A_ * vh) in d.laws and sp.Eq(fh, -A_ * vm) in d.laws
    assert sp.expand(fm * vm + fh * vh).subs({fm: A_ * vh, fh: -A_ * vm}) == 0  # lossless
    step = next(s for s in d.steps if s.title.startswith("The plunger HA1"))
    assert any("F = A dp" in line for line in step.lines)
    assert any("Q = A v" in line for line in step.lines)
    # the elimination gives, by hand: m v' = F1 - f_K1 - A^2 R v - A p_c, p_c' = A v / C,
    # f_K1' = k v (states v(top), p(c), f(K1)), and the same matrices as the assembly
    assert d.state_space.states == ("v(top)", "p(c)", "f(K1)")
    hand_A = sp.Matrix([[-A_**2 * R / m, -A_ / m, -1 / m], [A_ / C, 0, 0], [k, 0, 0]])
    assert sp.simplify(d.A - hand_A) == sp.zeros(3, 3)
    assert sp.simplify(sp.Matrix(d.state_space.A) - hand_A) == sp.zeros(3, 3)
    assert sp.simplify(d.B - sp.Matrix([1 / m, 0, 0])) == sp.zeros(3, 1)


@pytest.mark.slow
def test_ss_steps_cli_takes_a_plunger(tmp_path):
    path = tmp_path / "mixed.net"
    path.write_text(MIXED)
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "ss", str(path), "--steps"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "The plunger HA1: a transformer between the domains" in proc.stdout
    assert "v_HA1_hyd = v_HC1 + v_HR1" in proc.stdout  # KVL round the hydraulic pair's loop
