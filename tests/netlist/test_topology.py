"""Checks made before any algebra: each names the elements and their lines."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from ve_circuits.cli.app import main
from ve_circuits.errors import AnalysisError, TopologyError
from ve_circuits.netlist.outputs import parse_output
from ve_circuits.netlist.parser import Netlist, parse_netlist
from ve_circuits.netlist.topology import check_network, dangling_nodes, normal_tree


def _raises(text: str) -> TopologyError:
    with pytest.raises(TopologyError) as info:
        check_network(parse_netlist(text))
    return info.value


def test_kelvin_is_clean() -> None:
    net = parse_netlist("M1 top 1\nK1 top mid 4\nK0 mid 0 4\nD0 mid 0 1\nF1 top 0 10")
    assert check_network(net) == ()


def test_floating_part() -> None:
    err = _raises("M1 a 1\nK1 a 0 1\nK2 b c 1\nD1 c b 2")
    assert err.line == 3
    assert "nodes b, c have no path to the frame or to a mass" in err.message
    assert "K2 (line 3), D1 (line 4)" in err.message


def test_a_mass_anchors_its_node() -> None:
    # a free mass pushed by a force: no spring to the frame, still determined
    assert check_network(parse_netlist("M1 a 2\nF1 a 0 1")) == ()


def test_loop_of_velocity_sources() -> None:
    err = _raises("M1 a 1\nK1 a 0 1\nV1 a 0 1\nV2 a 0 2")
    assert err.line == 3
    assert "loop made only of velocity/displacement sources" in err.message
    assert "V1 (line 3)" in err.message and "V2 (line 4)" in err.message


def test_loop_of_mixed_sources_through_nodes() -> None:
    err = _raises("M1 a 1\nK1 a 0 1\nV1 a b 1\nS1 b 0 1m\nS2 a 0 2m")
    assert {"V1 (line 3)", "S1 (line 4)", "S2 (line 5)"} <= set(
        part.strip() for part in err.message.split(":")[-1].split(","))


def test_force_cut_set() -> None:
    err = _raises("M1 a 1\nK1 a 0 1\nF1 b 0 1\nK2 b c 3")
    assert err.line == 3
    assert "cut set made only of force sources" in err.message
    assert "F1 (line 3) separate node(s) b, c from the frame" in err.message


def test_electrical_words() -> None:
    err = _raises(".domain electrical\nR1 a 0 1\nV1 a 0 1\nV2 0 a 1")
    assert "voltage sources" in err.message
    err = _raises(".domain electrical\nR1 a 0 1\nI1 b 0 1")
    assert "current sources" in err.message


def test_mass_with_second_node_built_in_python() -> None:
    net = parse_netlist("M1 a 1\nK1 a b 1\nK2 b 0 1")
    mass = net.element("M1")
    bad = Netlist(net.title, net.domain, (replace(mass, nodes=("a", "b")), *net.elements[1:]),
                  net.defaults, net.symbols, net.source)
    with pytest.raises(TopologyError) as info:
        check_network(bad)
    assert info.value.line == 1
    assert "mass M1 has second node 'b'" in info.value.message


def test_dangling_node_is_a_warning() -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 1\nD1 a tip 2\nF1 a 0 1")
    assert dangling_nodes(net) == {"tip": net.element("D1")}
    assert check_network(net) == ("<string>:3: warning: node 'tip' is connected only to D1",)


def test_dangling_node_is_an_error_as_an_output() -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 1\nD1 a tip 2\nF1 a 0 1")
    for output in ("x(tip)", "v(a, tip)", "a(TIP)"):
        with pytest.raises(TopologyError) as info:
            parse_output(output, net)
        assert info.value.line == 3
        assert "asks for node 'tip', which is dangling: only D1 touches it" in info.value.message
        assert info.value.text == "D1 a tip 2"
    assert parse_output("x(a)", net).a == "a"
    assert parse_output("f(D1)", net).element == "D1"  # the element itself is fine
    assert parse_output("x(tip)", net, allow_dangling=True).a == "tip"  # explicit opt-out


def test_outputs_and_internal_nodes() -> None:
    net = parse_netlist(".subckt u p q\nK1 p mid 1\nD1 mid q 1\n.ends\nM1 a 1\nX1 a 0 u\n"
                        "F1 a 0 1")
    out = parse_output("x(X1.mid)", net)
    assert (out.name, out.variable, out.order, out.a, out.b) == (
        "x(x1.mid)", "across", -1, "x1.mid", "0")
    assert parse_output("f(x1.k1)", net).element == "X1.K1"
    assert parse_output("v(a,gnd)", net).b == "0"


@pytest.mark.parametrize(
    ("output", "fragment"),
    [("x(nope)", "no node 'nope'"), ("f(K9)", "no element 'K9'"), ("q(M1)", "unknown output"),
     ("x(a", "malformed output"), ("f(a,b)", "takes one element name")],
)
def test_unknown_outputs(output: str, fragment: str) -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 1\nF1 a 0 1")
    with pytest.raises(AnalysisError, match=fragment.replace("(", r"\(")):
        parse_output(output, net)


def test_normal_tree_prefers_sources_then_masses() -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 1\nD1 a 0 1\nV1 b 0 1\nK2 a b 1")
    tree = normal_tree(net)
    assert [e.name for e in tree.tree] == ["V1", "M1"]
    assert sorted(e.name for e in tree.links) == ["D1", "K1", "K2"]
    # K2 spans a -> b: its across variable is v(M1) - v(V1)
    assert tree.loops["K2"] == {"M1": 1, "V1": -1}


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [("M1 a 1\nK1 a 0 1\nK2 b c 1\n", 3, "no path to the frame"),
     ("M1 a 1\nK1 a 0 1\nV1 a 0 1\nV2 a 0 2\n", 3, "loop made only of"),
     ("M1 a 1\nK1 a 0 1\nF1 b 0 1\n", 3, "cut set made only of force sources")],
)
def test_cli_exit_2(text: str, line: int, fragment: str, tmp_path: Path,
                    capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "t.net"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:{line}: error: ")
    assert fragment in err


def test_cli_dangling_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "t.net"
    path.write_text("M1 a 1\nK1 a 0 1\nD1 a tip 2\nF1 a 0 1\n")
    assert main(["tf", str(path), "--from", "F1", "--to", "x(tip)"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:3: error: output 'x(tip)' asks for node 'tip'")
