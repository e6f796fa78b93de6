"""Schematics that read like textbook figures: nothing on top of anything else.

The checks here are geometry written in this file, not the layout's own
(``ve_circuits.drawing.geometry``): every symbol's box is computed from its
symbol row's strokes, outlines and circles carried to its two ends; every
label's box from the label's anchor and its text as matplotlib writes it
(checked against the rendered figure); the reference marks from the mark's
points.  Then: symbols and labels pairwise disjoint, no label on a wire,
every wire horizontal or vertical, no wire through a symbol (but a node's
wire through its own mass block: the block is at the node), every element's
terminal on a wire of its node, each node's wires one piece, no two nodes'
wires meeting.  On every shipped netlist (and its analogues), the bridge in
both analogues, and 50 seeded random mechanical networks, many not
series-parallel and some in several parts.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest

from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.drawing import layout, render
from ve_circuits.drawing.geometry import label_box
from ve_circuits.drawing.render import new_axes
from ve_circuits.errors import VeCircuitsError
from ve_circuits.netlist.parser import FRAME, parse_netlist, read_netlist

ROOT = Path(__file__).resolve().parents[2]
NETS = ROOT / "netlists"
SHIPPED = sorted(NETS.rglob("*.net"))
BRIDGE = "M1 a 1\nK1 a b 1\nK2 a c 2\nK3 b 0 3\nK4 c 0 4\nK5 b c 5\nF1 a 0 1"
EPS = 1e-6


def symbol_extent(sym):
    """Box of a placed symbol from its row's geometry in the (u, w) frame of its ends."""
    if sym.box is not None:
        return sym.box
    if sym.shaft is not None:
        (x0, y0), (x1, y1) = sym.shaft
        return (min(x0, x1) - 0.15, min(y0, y1) - 0.15 * (y0 == y1),
                max(x0, x1) + 0.15, max(y0, y1) + 0.15 * (y0 == y1))
    (xa, ya), (xb, yb) = sym.ends
    dx, dy = xb - xa, yb - ya
    length = math.hypot(dx, dy)
    nx, ny = -dy / length, dx / length

    def at(u, w):
        return (xa + u * dx + w * length * nx, ya + u * dy + w * length * ny)

    row = sym.symbol
    pts = [at(u, w) for line in (*row.strokes, *row.outlines) for u, w in line]
    for u, w, r in row.circles:
        pts += [at(u + su * r, w + sw * r) for su in (-1, 1) for sw in (-1, 1)]
    pts += [at(0, 0), at(1, 0)]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return min(xs), min(ys), max(xs), max(ys)


def mark_extent(node):
    (x0, y0), (x1, _) = node.mark
    if node.mark_kind == "hatch":
        lo, hi = min(x0, x1) - 0.3, max(x0, x1) + 0.45
        return (lo, y0, hi, y0 + 0.2) if node.mark_side > 0 else (lo, y0 - 0.2, hi, y0)
    if node.mark_kind == "reservoir":
        return (x0 - 0.36, y0 - 0.56, x0 + 0.36, y0)
    return (x0 - 0.31, y0 - 0.45, x0 + 0.31, y0)


def overlap(a, b) -> bool:
    return a[0] < b[2] - EPS and b[0] < a[2] - EPS and a[1] < b[3] - EPS and b[1] < a[3] - EPS


def seg_box(seg):
    (x0, y0), (x1, y1) = seg
    return (min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


def crosses(seg, box) -> bool:
    """A horizontal/vertical segment passing through the inside of ``box``."""
    x0, y0, x1, y1 = seg_box(seg)
    if y0 == y1:
        return box[1] + EPS < y0 < box[3] - EPS and x0 < box[2] - EPS and x1 > box[0] + EPS
    return box[0] + EPS < x0 < box[2] - EPS and y0 < box[3] - EPS and y1 > box[1] + EPS


def on(p, seg) -> bool:
    (x0, y0), (x1, y1) = seg
    if abs((x1 - x0) * (p[1] - y0) - (y1 - y0) * (p[0] - x0)) > 1e-9:
        return False
    return (min(x0, x1) - 1e-9 <= p[0] <= max(x0, x1) + 1e-9
            and min(y0, y1) - 1e-9 <= p[1] <= max(y0, y1) + 1e-9)


def touch(s, t) -> bool:
    return any(on(p, t) for p in s) or any(on(p, s) for p in t)


def one_piece(segs) -> bool:
    seen, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for j, seg in enumerate(segs):
            if j not in seen and touch(segs[i], seg):
                seen.add(j)
                todo.append(j)
    return len(seen) == len(segs)


def things(d):
    """(name, box, own node) of every symbol, mark and label of ``d``."""
    out = []
    for s in d.symbols:
        out.append((s.element, symbol_extent(s), s.nodes[0] if s.box is not None else None))
        out.append((f"label {s.element}", label_box(s.label, s.label_at), None))
    for n in d.nodes:
        if n.is_frame and n.mark is not None:
            out.append((f"mark {n.name}", mark_extent(n), None))
        if not n.is_frame and n.named:
            out.append((f"name {n.name}", label_box(n.name, n.label_at), None))
    return out


def check_clear(d) -> None:
    items = things(d)
    for i, (a, box_a, _) in enumerate(items):
        for b, box_b, _ in items[i + 1:]:
            assert not overlap(box_a, box_b), f"{a} overlaps {b}"
    for n in d.nodes:
        for seg in n.segments:
            (x0, y0), (x1, y1) = seg
            assert x0 == x1 or y0 == y1, f"slanted wire of {n.name}: {seg}"
            for name, box, own in items:
                if own == n.name:
                    continue
                if name.startswith(("label", "name")):
                    assert not overlap(seg_box(seg), box) and not crosses(seg, box), \
                        f"{name} lies on a wire of {n.name}"
                else:
                    assert not crosses(seg, box), f"a wire of {n.name} runs through {name}"


def check_faithful(net, d) -> None:
    assert sorted(s.element for s in d.symbols if s.symbol.letter != "HA") == \
        sorted(e.name for e in net.elements if e.role.name != "GYRATOR")
    wires: dict[str, list] = {}
    for n in d.nodes:
        wires.setdefault(n.name, []).extend(n.segments)
        assert one_piece(list(n.segments)), f"the wires of {n.name} fall apart"
    for s in d.symbols:
        for node, end in zip(s.nodes * len(s.ends), s.ends, strict=False):
            assert any(on(end, seg) for seg in wires[node]), (s.element, node, end)
    names = list(wires)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not any(touch(s, t) for s in wires[a] for t in wires[b]), f"{a} touches {b}"


def check(net) -> None:
    d = layout(net)
    check_faithful(net, d)
    check_clear(d)
    assert not any("overlap" in note for note in d.notes)


def _cases():
    out = [pytest.param(p, None, id=str(p.relative_to(NETS))) for p in SHIPPED]
    for p in SHIPPED:
        if read_netlist(p).domain.value == "mechanical":
            out += [pytest.param(p, a, id=f"{p.relative_to(NETS)}-{a}")
                    for a in ("force-voltage", "force-current")]
    return out


@pytest.mark.parametrize(("path", "analogy"), _cases())
def test_every_shipped_netlist_is_drawn_clear(path, analogy):
    net = read_netlist(path)
    if analogy:
        try:
            net = electrical_analogue(net, analogy=analogy).electrical
        except VeCircuitsError:
            pytest.skip(f"no {analogy} analogue")
    check(net)


@pytest.mark.parametrize("analogy", [None, "force-voltage", "force-current"])
def test_the_bridge_is_a_diamond_with_its_rung_across(analogy):
    net = parse_netlist(BRIDGE)
    if analogy:
        net = electrical_analogue(net, analogy=analogy).electrical
    check(net)
    d = layout(net)
    assert d.arrangement == "orthogonal"
    if analogy != "force-voltage":  # the same graph: K5's ends b and c side by side
        rung = next(s for s in d.symbols if s.element.endswith("K5"))
        (xa, ya), (xb, yb) = rung.ends
        assert ya == yb and xa != xb  # the rung is horizontal ...
        arms = [s for s in d.symbols if s.element[-2:] in ("K1", "K2", "K3", "K4")]
        assert all(s.ends[0][0] == s.ends[1][0] for s in arms)  # ... the arms vertical
        left = [s for s in arms if s.element[-2:] in ("K1", "K3")]
        assert left[0].ends[0][0] == left[1].ends[0][0]  # K1 over K3, one straight side
        assert min(xa, xb) >= left[0].ends[0][0]


def test_the_cauer_ladder_is_a_rail_over_the_ground():
    net = read_netlist(NETS / "msl" / "cauer_low_pass.net")
    d = layout(net)
    by = {s.element: s for s in d.symbols}
    rail = by["R1"].ends[0][1]
    for name in ("R1", "L1", "C2", "L2", "C4"):  # the series elements: horizontal
        assert by[name].ends[0][1] == by[name].ends[1][1]
    for coil, cap in (("L1", "C2"), ("L2", "C4")):  # each tank: the capacitor on the rail,
        assert by[cap].ends[0][1] == rail < by[coil].ends[0][1]  # its inductor on a track over
        spans = {tuple(sorted(p[0] for p in by[n].ends)) for n in (coil, cap)}
        assert len(spans) == 1  # one over the other, between the same two joints
    assert by["R1"].ends[0][0] < by["L1"].ends[0][0] < by["L2"].ends[0][0]
    for name in ("C1", "C3", "C5", "R2", "V1"):  # shunts: vertical, below the rail
        (xa, ya), (xb, yb) = by[name].ends
        assert xa == xb and max(ya, yb) < rail
    assert d.node(FRAME).mark_kind == "ground"


def test_the_oscillator_is_two_systems_side_by_side():
    d = layout(read_netlist(NETS / "msl" / "oscillator.net"))
    assert d.arrangement.startswith("2 parts")
    by = {s.element: s for s in d.symbols}
    first = max(x for n in ("K1", "M1") for x in (symbol_extent(by[n])[2],))
    second = min(symbol_extent(by[n])[0] for n in ("K2", "D1", "M2"))
    assert first < second
    frames = [n for n in d.nodes if n.name == FRAME]
    assert len(frames) == 2 and all(f.mark_kind == "hatch" for f in frames)


def test_hydraulic_reference_is_a_reservoir_not_a_frame():
    d = layout(read_netlist(NETS / "valves" / "pump_valves.net"))
    kinds = sorted(n.mark_kind for n in d.nodes if n.name == FRAME)
    assert kinds == ["hatch", "reservoir"]
    d = layout(read_netlist(NETS / "hydraulic" / "rlc.net"))
    assert d.node(FRAME).mark_kind == "reservoir"


def random_network(seed: int) -> str:
    """A connected mechanical network: a random tree on 2-7 nodes plus extra springs
    and dashpots (so often not series-parallel), masses, loads, sometimes a second
    part or a velocity source."""
    rng = random.Random(seed)
    n = rng.randint(2, 7)
    names = ["0"] + [f"n{i}" for i in range(1, n + 1)]
    lines, k = [], 0

    def element(kind, a, b):
        nonlocal k
        k += 1
        lines.append(f"{kind}{k} {a} {b} {rng.choice([1, 2, 0.5, 10])}")

    for i in range(1, n + 1):
        element(rng.choice("KD"), names[i], names[rng.randrange(i)])
    for _ in range(rng.randint(0, n + 1)):
        a, b = rng.sample(names, 2)
        element(rng.choice("KKD"), a, b)
    for name in rng.sample(names[1:], rng.randint(1, n)):
        k += 1
        lines.append(f"M{k} {name} {rng.choice([1, 2])}")
    k += 1
    lines.append(f"F{k} {rng.choice(names[1:])} 0 1")
    if rng.random() < 0.2:
        k += 1
        lines.append(f"V{k} {rng.choice(names[1:])} 0 0.1")
    if rng.random() < 0.25:  # a second system hanging from the frame
        lines += [f"K{k + 1} p1 0 3", f"M{k + 2} p1 1", f"D{k + 3} p1 p2 1", f"K{k + 4} p2 0 1"]
    return "\n".join(lines)


@pytest.mark.parametrize("seed", range(50))
def test_random_networks_are_drawn_clear(seed):
    check(parse_netlist(random_network(seed)))


def test_rendered_text_stays_in_its_box(tmp_path):
    """The label boxes the checks use are true of the picture: each label's ink, as
    matplotlib renders it, lies inside its box (at two figure scales)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    d = layout(read_netlist(NETS / "msl" / "cauer_low_pass.net"))
    for ax in (new_axes(d), Figure(figsize=(4, 3)).add_subplot()):
        render(d, ax=ax)
        renderer = FigureCanvasAgg(ax.figure).get_renderer()
        inverse = ax.transData.inverted()
        labels = {s.label: label_box(s.label, s.label_at) for s in d.symbols}
        checked = 0
        for text in ax.texts:
            if text.get_text() not in labels:
                continue
            bb = text.get_window_extent(renderer)
            (x0, y0), (x1, y1) = inverse.transform([(bb.x0, bb.y0), (bb.x1, bb.y1)])
            box = labels[text.get_text()]
            assert box[0] - 0.02 <= x0 and x1 <= box[2] + 0.02, text.get_text()
            assert box[1] - 0.02 <= y0 and y1 <= box[3] + 0.02, text.get_text()
            checked += 1
        assert checked == len(d.symbols)


def test_a_3000_mass_chain_is_refused_before_any_work(tmp_path):
    """The symbol budget: 6,001 elements are refused at once (exit 2, the budget named),
    not laid out for minutes."""
    import subprocess
    import sys
    import time

    lines = ["K1 n1 0 1"] + [f"K{i} n{i} n{i - 1} 1" for i in range(2, 3001)]
    lines += [f"M{i} n{i} 1" for i in range(1, 3001)] + ["F1 n3000 0 1"]
    path = tmp_path / "chain.net"
    path.write_text("\n".join(lines) + "\n")
    start = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "ve_circuits", "draw", str(path), "-o",
                        str(tmp_path / "chain.png")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert "budget of 2,000" in r.stderr and "Traceback" not in r.stderr
    assert time.perf_counter() - start < 30
    assert not (tmp_path / "chain.png").exists()


def _complete(kind: str) -> str:
    import itertools

    if kind == "K5":
        pairs = itertools.combinations(["0", "a", "b", "c", "d"], 2)
    else:  # K3,3
        pairs = itertools.product(["0", "a", "b"], ["c", "d", "e"])
    lines = [f"K{i} {u} {v} {i + 1}" for i, (u, v) in enumerate(pairs)]
    return "\n".join([*lines, "M1 a 1", "F1 a 0 1"])


@pytest.mark.parametrize("kind", ["K5", "K3,3"])
def test_non_planar_networks_are_drawn_clear(kind):
    """No planar drawing exists: wires must cross, but only wire over wire (no symbol or
    label on a wire, no junction where there is none)."""
    check(parse_netlist(_complete(kind)))


def test_the_last_resort_gives_every_node_a_row_of_its_own():
    from ve_circuits.drawing.grid import levels

    net = parse_netlist(_complete("K5"))
    rows = levels(list(net.nodes), list(net.elements), FRAME, one_per_row=True)
    assert rows[FRAME] == 0 and sorted(rows.values()) == list(range(len(net.nodes)))


@pytest.mark.slow
def test_cli_draws_the_bridge_and_says_how(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "bridge_fc.png"
    r = subprocess.run([sys.executable, "-m", "ve_circuits", "draw", str(NETS / "bridge.net"),
                        "--analogy", "force-current", "-o", str(out)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "orthogonal layout, 7 symbols" in r.stderr and "warning" not in r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
