"""Schematics: the drawing record against the netlist, the rendered figure, the CLI.

The checks are on the record :func:`ve_circuits.drawing.layout` returns, with a
connectivity test written here (segments touching segments), not with the
layout code: every element is drawn once; each of its terminals lies on a wire
of its own node; each node's wires form one connected piece; no two nodes'
wires touch (that would be a short the netlist does not have).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.cli import main
from ve_circuits.drawing import NONLINEAR_MARK, SYMBOLS, draw, layout, symbol_for
from ve_circuits.netlist.elements import KINDS, Domain, Role
from ve_circuits.netlist.parser import FRAME, parse_netlist, read_netlist

ROOT = Path(__file__).resolve().parents[2]
NETS = ROOT / "netlists"
TOL = 1e-9


def _on_segment(p, seg) -> bool:
    (x0, y0), (x1, y1) = seg
    cross = (x1 - x0) * (p[1] - y0) - (y1 - y0) * (p[0] - x0)
    if abs(cross) > TOL:
        return False
    return (min(x0, x1) - TOL <= p[0] <= max(x0, x1) + TOL
            and min(y0, y1) - TOL <= p[1] <= max(y0, y1) + TOL)


def _touch(s, t) -> bool:
    return any(_on_segment(p, t) for p in s) or any(_on_segment(p, s) for p in t)


def _connected(segments) -> bool:
    segments = list(segments)
    seen, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for j, seg in enumerate(segments):
            if j not in seen and _touch(segments[i], seg):
                seen.add(j)
                todo.append(j)
    return len(seen) == len(segments)


def check_drawing(netlist) -> None:
    d = layout(netlist)
    drawn = [s.element for s in d.symbols]
    assert sorted(drawn) == sorted(e.name for e in netlist.elements), "each element once"
    wires: dict[str, tuple] = {}
    for n in d.nodes:  # node 0 is drawn once per part that meets it
        wires[n.name] = wires.get(n.name, ()) + n.segments
        assert _connected(n.segments), f"wires of node {n.name} fall apart"
    for sym in d.symbols:
        e = netlist.element(sym.element)
        one_ended = (e.kind.domain is Domain.MECHANICAL
                     and (e.role is Role.A_STORE
                          or (e.role is Role.T_SOURCE and FRAME in e.nodes)))
        if one_ended:  # mass block at its node; force arrow at the node it loads
            node = e.a if e.a != FRAME else e.b
            assert set(sym.nodes) == {node}
        else:
            assert sym.nodes == (e.a, e.b)
        for node, end in zip(sym.nodes * len(sym.ends), sym.ends, strict=False):
            assert any(_on_segment(end, seg) for seg in wires[node]), \
                f"{sym.element}: end {end} not on a wire of node {node}"
    names = list(wires)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not any(_touch(s, t) for s in wires[a] for t in wires[b]), \
                f"nodes {a} and {b} touch"
    # every node where elements meet is drawn (masses alone are referred to the frame)
    meeting = {n for e in netlist.elements for n in e.nodes}
    assert meeting <= set(wires) | {FRAME}


CASES = [(name, analogy) for name in ("kelvin", "maxwell", "generalized")
         for analogy in (None, "force-voltage", "force-current")]


@pytest.mark.parametrize(("name", "analogy"), CASES)
def test_shipped_networks_are_drawn_faithfully(name, analogy):
    net = read_netlist(NETS / f"{name}.net")
    if analogy:
        net = electrical_analogue(net, analogy=analogy).electrical
    check_drawing(net)
    # mechanical networks as the paper's Fig. 1; circuits as circuits (rails and shunts)
    assert layout(net).arrangement == ("series-parallel" if analogy is None else "orthogonal")


def test_kelvin_looks_like_the_papers_figure_1():
    d = layout(read_netlist(NETS / "kelvin.net"))
    by = {s.element: s for s in d.symbols}
    # frame on top, the Kelvin unit side by side under it, then k, the mass, the load
    k0, d0, k1, m1, f1 = (by[n] for n in ("K0", "D0", "K1", "M1", "F1"))
    assert k0.ends[0][1] == pytest.approx(d0.ends[0][1])  # K0 and D0 side by side
    assert k0.ends[0][0] != pytest.approx(d0.ends[0][0])
    assert max(p[1] for p in k1.ends) < min(p[1] for p in k0.ends)  # K1 below them
    assert m1.box[3] <= min(p[1] for p in k1.ends) + 1e-9  # mass below K1
    tail, head = f1.shaft
    assert head[1] < tail[1] == pytest.approx(m1.box[1])  # load points down from the block
    frame = d.node(FRAME)
    assert frame.mark[0][1] == pytest.approx(max(p[1] for s in frame.segments for p in s))
    assert "k0 = 4 N/m" in k0.label and "c0 = 0.2" in d0.label


def test_maxwell_arm_is_series_beside_the_spring():
    d = layout(read_netlist(NETS / "maxwell.net"))
    by = {s.element: s for s in d.symbols}
    assert by["K0"].ends[0][0] == pytest.approx(by["D0"].ends[0][0])  # one column
    assert by["K1"].ends[0][0] != pytest.approx(by["K0"].ends[0][0])


def test_bridge_is_laid_out_orthogonally_and_stays_faithful():
    net = parse_netlist("M1 a 1\nM2 b 1\nK1 a 0 1\nK2 b 0 1\nK3 a b 1\nK4 a c 1\n"
                        "K5 b c 1\nD1 c 0 1\nF1 a 0 1")
    assert layout(net).arrangement == "orthogonal"
    check_drawing(net)


def test_source_orientation_and_other_sources():
    net = parse_netlist("K1 a 0 1\nD1 a b 1\nM1 b 1\nS1 a 0 0.1\nF1 0 b 2")
    check_drawing(net)
    d = layout(net)
    f1 = next(s for s in d.symbols if s.element == "F1")
    _tail, head = f1.shaft
    assert head == f1.ends[0]  # F1 0 b pulls b toward the frame: the arrow points at b


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.sampled_from("KD"), st.integers(0, 3), st.integers(0, 3)),
                min_size=1, max_size=6), st.integers(1, 3))
def test_random_ladders_are_drawn_faithfully(edges, loaded):
    lines = [f"{kind}{i} n{a} n{b} 1" if a != b else f"{kind}{i} n{a} 0 1"
             for i, (kind, a, b) in enumerate(edges)]
    lines.append(f"M1 n{loaded} 1")
    lines.append(f"F1 n{loaded} 0 1")
    net = parse_netlist("\n".join(lines))
    check_drawing(net)


def test_every_element_kind_has_a_symbol_row():
    for kind in KINDS:
        row = symbol_for(kind.domain, kind.letter, kind.noun)
        assert row.name != "box", kind
    assert len({(r.domain, r.letter, r.noun) for r in SYMBOLS}) == len(SYMBOLS)  # one a kind
    assert symbol_for("hydraulic", "Q").text == "Q"  # a new kind still draws, as a box


def test_a_smooth_kind_is_drawn_apart_from_the_linear_kind_of_its_letter():
    """A nonlinear spring, dashpot or orifice carries IEC 60617's nonlinear mark over its
    linear kind's symbol; a gas chamber is ISO 1219's gas-loaded accumulator, not the
    linear compliance's symbol (the same letters, told apart by their options)."""
    smooth = [kind for kind in KINDS if kind.role is Role.SMOOTH]
    assert len(smooth) == 4
    for kind in smooth:
        row = symbol_for(kind.domain, kind.letter, kind.noun)
        linear = symbol_for(kind.domain, kind.letter)
        assert row != linear and row.noun == kind.noun
        assert (NONLINEAR_MARK in row.strokes) == (kind.noun != "gas chamber")
    drawn = {s.element: s.symbol for s in
             layout(read_netlist(NETS / "nonlinear" / "gas_shock_absorber.net")).symbols}
    assert drawn["HC1"].noun == "gas chamber" and drawn["HC2"].noun == ""
    assert NONLINEAR_MARK in drawn["HR1"].strokes


def test_draw_returns_the_axes_it_was_given():
    ax = Figure().add_subplot()
    assert draw(read_netlist(NETS / "kelvin.net"), ax=ax) is ax
    assert len(ax.patches) == 1  # the mass block (springs and dashpot are strokes)
    texts = " ".join(t.get_text() for t in ax.texts)
    for name in ("K1", "K0", "D0", "M1", "F1", "mid"):
        assert name in texts
    # a node's name is written unless no clear place was found for it (and then it says so)
    d = layout(read_netlist(NETS / "kelvin.net"))
    assert ("top" in texts) == d.node("top").named
    assert d.node("top").named or any("top" in note for note in d.notes)


def _cli(*args):
    """The command line in this process: (exit status, stdout, stderr)."""
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def test_cli_draw_writes_png_and_svg_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "k.png"
    code, _, err = _cli("draw", str(NETS / "kelvin.net"), "-o", str(out))
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = _cli("draw", str(NETS / "kelvin.net"), "-o", str(out))
    assert code == 2 and "--force" in err
    assert _cli("draw", str(NETS / "kelvin.net"), "-o", str(out), "--force")[0] == 0
    code, _, err = _cli("draw", str(NETS / "maxwell.net"), "--analogy", "force-current", "-o",
                        str(tmp_path / "m.svg"))
    assert code == 0, err
    svg = (tmp_path / "m.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    code, _, err = _cli("draw", str(NETS / "kelvin.net"), "-o", str(tmp_path / "k.txt"))
    assert code == 2 and ".png" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.png", "m.svg"]  # no temp files


def test_cli_checks_the_analogue_decks_it_writes(tmp_path):
    for analogy in ("force-voltage", "force-current"):
        deck = tmp_path / f"{analogy}.cir"
        code, _, err = _cli("analog", str(NETS / "kelvin.net"), "--analogy", analogy, "-o",
                            str(deck))
        assert code == 0, err
        code, out, err = _cli("check", str(deck))
        assert code == 0, err
        assert "(electrical)" in out and "3 states" in out
    plain = tmp_path / "plain.cir"
    plain.write_text("R1 a 0 1\nC1 a 0 1\nI1 0 a 1\n")
    assert _cli("check", str(plain))[0] == 2  # no header: read as mechanical
    code, out, _ = _cli("check", "--domain", "electrical", str(plain))
    assert code == 0 and "1 state" in out


@pytest.mark.slow
def test_cli_draw_as_a_user_runs_it(tmp_path):
    r = subprocess.run([sys.executable, "-m", "ve_circuits", "draw", str(NETS / "kelvin.net"),
                        "--analogy", "force-voltage"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "kelvin_force-voltage.png").stat().st_size > 5000
