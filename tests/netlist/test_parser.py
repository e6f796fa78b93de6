"""The netlist parser on good input: the format of docs/netlist.md, exactly."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from ve_circuits.errors import NetlistError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import FRAME, Location, SourceSpec, parse_netlist, read_netlist

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data"
m, k, k0, c0, W0 = sp.symbols("m k k0 c0 W0")


def test_kelvin_example() -> None:
    net = read_netlist(ROOT / "netlists" / "kelvin.net")
    assert net.title == "Kelvin model"
    assert net.domain is Domain.MECHANICAL
    assert [e.name for e in net.elements] == ["M1", "K1", "K0", "D0", "F1"]
    assert net.nodes == ("0", "top", "mid")
    assert dict(net.defaults) == {m: 1, k: 4, c0: sp.Rational(1, 5), k0: 4, W0: 10}
    assert net.element("K1").nodes == ("top", "mid")
    assert net.element("K1").value == k
    assert net.element("M1").nodes == ("top",)
    assert net.element("M1").b == FRAME
    assert net.element("F1").value == W0
    assert net.element("F1").source == SourceSpec("DC", (W0,))
    assert net.element("K1").location.line == 8
    assert net.free_symbols == frozenset()
    assert [e.name for e in net.sources] == ["F1"]
    assert net.warnings == ()


def test_mass_three_field_form_and_roles() -> None:
    net = parse_netlist("M1 a 0 2\nM2 b gnd 3\nK1 a b 1\nF1 a 0 1")
    assert net.element("M1").nodes == ("a", "0")
    assert net.element("M2").nodes == ("b", "0")
    assert net.element("m1").role is Role.A_STORE
    assert net.nodes == ("0", "a", "b")


def test_continuation_comments_and_end() -> None:
    text = (
        "* a comment line\n"
        "K1 a   ; the nodes and value follow on\n"
        "+ 0\n"
        "* a comment between continuation lines\n"
        "+ 4\n"
        "M1 a 1 ; trailing comment\n"
        "F1 a 0 1\n"
        ".end\n"
        "this is after .end and ignored\n"
    )
    net = parse_netlist(text)
    assert net.element("K1").nodes == ("a", "0")
    assert net.element("K1").value == 4
    assert net.element("K1").location.line == 2
    assert len(net.elements) == 3


def test_tabs_crlf_bom_and_lone_cr() -> None:
    for text in ("\ufeffK1\ta\t0\t4\r\nM1 a 1\r\nF1 a 0 1\r\n", "K1 a 0 4\rM1 a 1\rF1 a 0 1"):
        net = parse_netlist(text)
        assert [e.name for e in net.elements] == ["K1", "M1", "F1"]
        assert net.element("M1").location.line == 2


def test_names_are_case_insensitive_nodes_lower_case() -> None:
    net = parse_netlist("m1 TOP 1\nk1 Top GND 4\nF1 top 0 1")
    assert net.element("M1").name == "M1"
    assert net.has_element("k1") and net.has_element("K1")
    assert not net.has_element("K2")
    assert net.element("K1").nodes == ("top", "0")
    with pytest.raises(KeyError):
        net.element("D1")


def test_suffixes_are_exact() -> None:
    net = parse_netlist("M1 a 2.5k\nK1 a 0 1MEG\nD1 a 0 3m\nF1 a 0 10F\nV1 b 0 4M\nK2 a b 1")
    assert net.element("M1").value == 2500
    assert net.element("K1").value == 1_000_000
    assert net.element("D1").value == sp.Rational(3, 1000)
    assert net.element("F1").value == sp.Rational(1, 10**14)
    assert net.element("V1").value == sp.Rational(4, 1000)


def test_params_expressions_and_free_symbols() -> None:
    net = parse_netlist(
        ".param k=4 m=2.5k\n"
        ".param kk={2*k} w=sqrt(k/m) q='k+1'\n"
        "M1 a m\nK1 a 0 kk\nD1 a 0 {c*w}\nK2 a 0 q\nF1 a 0 {W*2}\n")
    c, w_ = sp.symbols("c W")
    assert net.element("K1").value == 2 * k  # a derived parameter is an expression
    assert net.element("D1").value == c * sp.sqrt(k / m)
    assert net.element("K2").value == k + 1
    assert net.element("F1").value == 2 * w_
    assert dict(net.defaults) == {k: 4, m: 2500}
    assert net.free_symbols == frozenset({c, w_})
    assert set(net.symbols) == {"k", "m", "c", "W"}


def test_param_names_are_case_sensitive_with_a_warning() -> None:
    net = parse_netlist(".param K=4\nK1 a 0 k\nM1 a 1\nF1 a 0 1")
    assert net.free_symbols == frozenset({k})
    assert any("'k' has no value but 'K' has" in w for w in net.warnings)


def test_with_values_and_numeric() -> None:
    net = parse_netlist(".param m=1 k=4\nM1 a m\nK1 a 0 k\nD1 a 0 c\nF1 a 0 {W}")
    half = net.with_values({"c": "500m"})
    assert half.element("D1").value == sp.Rational(1, 2)
    assert half.element("K1").value == k  # defaults stay symbols until numeric()
    num = net.numeric({"c": 2, "W": "-3"})
    assert [e.value for e in num.elements] == [1, 4, 2, -3]
    assert num.free_symbols == frozenset()
    assert net.numeric({"c": 0.1, "W": 1}).element("D1").value == sp.Rational(1, 10)
    with pytest.raises(KeyError, match="no parameter 'x'"):
        net.with_values({"x": 1})


def test_numeric_needs_every_value() -> None:
    net = parse_netlist(".param m=1\nM1 a m\nK1 a 0 k\nF1 a 0 1")
    with pytest.raises(NetlistError) as info:
        net.numeric()
    assert info.value.line == 3
    assert "parameter k of K1 has no value" in info.value.message


@pytest.mark.parametrize("bad", ["-4", "0", "nan", "1e999", "abc", float("inf")])
def test_with_values_refuses_bad_numbers(bad: object) -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 k\nF1 a 0 1")
    with pytest.raises(NetlistError):
        net.with_values({"k": bad})


def test_subcircuits_params_overrides_ports_and_internal_nodes() -> None:
    net = read_netlist(DATA / "kelvin_sub.net")
    kk = sp.Symbol("kk")
    got = {e.name: (e.nodes, e.value) for e in net.elements}
    assert got == {
        "M1": (("load",), sp.Symbol("m")),
        "X1.K1": (("load", "x1.mid"), kk),
        "X1.D1": (("x1.mid", "link"), kk / 10),  # default c={k/10} sees the override
        "X1.K2": (("load", "link"), 2 * kk),
        "X2.K1": (("link", "x2.mid"), 3),
        "X2.D1": (("x2.mid", "0"), sp.Rational(1, 2)),
        "X2.K2": (("link", "0"), 6),
        "F1": (("load", "0"), 0),
    }
    assert net.nodes == ("0", "load", "x1.mid", "link", "x2.mid")
    assert net.element("X1.D1").location.line == 6  # the line inside the .subckt
    assert net.element("X1.D1").location.via.startswith("X1 at ")


def test_nested_instances_and_frame_inside() -> None:
    net = parse_netlist(
        ".subckt spring2 p q k=1\nK1 p q k\nK2 q 0 k\n.ends\n"
        ".subckt outer a b k=5\nXin a b spring2 k={2*k}\nD1 a 0 1\n.ends\n"
        "M1 n 1\nXo n m outer k=7\nF1 n 0 1\n")
    got = {e.name: (e.nodes, e.value) for e in net.elements}
    assert got["XO.XIN.K1"] == (("n", "m"), 14)
    assert got["XO.XIN.K2"] == (("m", "0"), 14)  # 0 inside a subcircuit is the frame
    assert got["XO.D1"] == (("n", "0"), 1)


def test_waveforms_in_spice_order() -> None:
    net = parse_netlist(
        "M1 a 1\nK1 a 0 4\n"
        "F1 a 0 SIN(0.5 2 10 1m 0 90)\n"
        "F2 a 0 PULSE(0, 1, 0, 1u, 1u, 1, 2)\n"
        "F3 a 0 PWL(0 0 1 5 1 2)\n"
        "F4 a 0 DC 3\n"
        "F5 a 0 sin (0 1 2)\n")
    f1, f2, f3, f4, f5 = (net.element(f"F{i}") for i in range(1, 6))
    assert f1.source == SourceSpec("SIN", (sp.Rational(1, 2), 2, 10, sp.Rational(1, 1000), 0, 90))
    assert f1.value == sp.Rational(1, 2)  # the offset is the DC value
    assert f2.source is not None and f2.source.kind == "PULSE"
    assert f2.source.args[3] == sp.Rational(1, 10**6)
    assert f2.value == 0
    assert f3.source == SourceSpec("PWL", (0, 0, 1, 5, 1, 2))  # a repeated time is a jump
    assert f4.source == SourceSpec("DC", (3,))
    assert f5.source == SourceSpec("SIN", (0, 1, 2))


def test_csv_path_is_relative_to_the_netlist() -> None:
    net = read_netlist(DATA / "source_csv.net")
    spec = net.element("F1").source
    assert spec is not None and spec.kind == "CSV"
    assert spec.path == (DATA / "force.csv").resolve()


def test_csv_and_include_from_text_use_base_dir(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "f.csv").write_text("0,1\n")
    (tmp_path / "sub" / "parts.net").write_text("K1 a 0 4\nF2 a 0 CSV(f.csv)\n")
    net = parse_netlist(".include sub/parts.net\nM1 a 1\nF1 a 0 CSV(sub/f.csv)",
                        base_dir=tmp_path)
    assert net.element("F1").source.path == tmp_path / "sub" / "f.csv"
    # relative to the included file, not to the top one
    assert net.element("F2").source.path == tmp_path / "sub" / "f.csv"


def test_include_relative_nested_and_end_inside(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "a.net").write_text(".param k=4\n.include b.net\nK1 top 0 k\n")
    (tmp_path / "lib" / "b.net").write_text("D1 top 0 1\n.end\nK9 nonsense\n")
    top = tmp_path / "top.net"
    top.write_text("M1 top 1\n.include lib/a.net\nF1 top 0 1\n")
    net = read_netlist(top)
    assert [e.name for e in net.elements] == ["M1", "D1", "K1", "F1"]
    assert net.element("D1").location.source == str((tmp_path / "lib" / "b.net").resolve())
    assert net.element("D1").location.line == 1
    assert dict(net.defaults) == {k: 4}


def test_electrical_domain() -> None:
    net = parse_netlist(".domain electrical\nR1 in out 1k\nC1 out 0 1u\nL1 out 0 1m\nV1 in 0 5\n"
                        "I1 out 0 1m\n.tran 1u 1m\n")
    assert net.domain is Domain.ELECTRICAL
    assert [e.kind.noun for e in net.elements] == [
        "resistor", "capacitor", "inductor", "voltage source", "current source"]
    assert net.element("C1").nodes == ("out", "0")
    assert any(".tran ignored" in w for w in net.warnings)
    forced = parse_netlist("R1 a 0 1\nV1 a 0 1", domain="electrical")
    assert forced.domain is Domain.ELECTRICAL


# --- sign conventions, where they live in the parser: node order and value ---


def test_sign_conventions_node_order() -> None:
    net = parse_netlist("M1 a 1\nM2 b 1\nK1 a b 4\nD1 a b 2\nF1 a b 7\nV1 b 0 U\nS1 a 0 X")
    # Every two-node element keeps (a, b) in the written order: F1 pushes a with +7
    # and b with -7; K1's force is k*(x(a) - x(b)); V1 imposes v(b) - v(0) = U.
    for name, nodes in [("K1", ("a", "b")), ("D1", ("a", "b")), ("F1", ("a", "b")),
                        ("V1", ("b", "0")), ("S1", ("a", "0"))]:
        assert net.element(name).nodes == nodes
        assert (net.element(name).a, net.element(name).b) == nodes
    assert net.element("F1").value == 7  # no sign flip on the way in
    assert net.element("V1").value == sp.Symbol("U")
    # The element table carries the rest: a force source's passive through
    # variable is -F (it delivers F into node a), sources report the force on a.
    assert net.element("F1").kind.through_sign == -1
    assert net.element("F1").kind.output_sign == -1
    assert net.element("S1").kind.integrated


def test_negative_source_values_are_allowed() -> None:
    net = parse_netlist("M1 a 1\nK1 a 0 1\nF1 a 0 -10\nV1 a 0 {-2}")
    assert net.element("F1").value == -10
    assert net.element("V1").value == -2


def test_location_error_format() -> None:
    loc = Location("a.net", 3, "  K1 a 0 -4  ")
    err = loc.error("stiffness k must be positive, got -4", expected="a positive stiffness")
    assert str(err) == ("a.net:3: error: stiffness k must be positive, got -4 "
                        "(expected a positive stiffness)\n    K1 a 0 -4")
    assert (err.source, err.line, err.expected) == ("a.net", 3, "a positive stiffness")


def test_long_line_text_is_shortened_in_errors() -> None:
    with pytest.raises(NetlistError) as info:
        parse_netlist("M1 a 1\nF1 a 0 PWL(" + "0 1 " * 2000 + "bad$)")
    assert info.value.line == 2
    assert info.value.text is not None and len(info.value.text) <= 240
    assert info.value.text.endswith(" ...")
