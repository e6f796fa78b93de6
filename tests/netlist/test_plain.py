"""parse_plain, the sympy-free reader of plain netlists, against the full parser.

The reference is the full parser (``parse_netlist(text).numeric()``): a plain netlist
must come back with the same elements, nodes, order, locations, sources and exact
values; anything the fast reader does not take must be left to the full parser (None).
"""

from __future__ import annotations

import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.errors import VeCircuitsError
from ve_circuits.netlist.parser import parse_netlist, parse_plain

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "netlists").rglob("*.net"))


def _same(text: str, source: str = "<string>") -> bool:
    """Assert parse_plain agrees with the full parser; False when it declined."""
    plain = parse_plain(text, source=source)
    if plain is None:
        return False
    full = parse_netlist(text, source=source).numeric()
    assert (plain.title, plain.domain, plain.source) == (full.title, full.domain, full.source)
    assert plain.nodes == full.nodes
    assert len(plain.elements) == len(full.elements)
    for p, f in zip(plain.elements, full.elements, strict=True):
        assert (p.name, p.kind, p.nodes, p.location) == (f.name, f.kind, f.nodes, f.location)
        assert isinstance(p.value, Fraction)
        assert sp.Rational(p.value.numerator, p.value.denominator) == f.value
        if f.source is None:
            assert p.source is None
        else:
            assert p.source.kind == f.source.kind == "DC"
            assert [sp.Rational(a.numerator, a.denominator) for a in p.source.args] == \
                list(f.source.args)
    assert not full.warnings and not full.initial
    return True


def test_kelvin_and_a_generated_ladder_are_plain_and_agree():
    assert _same((ROOT / "netlists" / "kelvin.net").read_text(), "kelvin.net")
    n = 50
    lines = [".param m=0.5 k=2.5k c=1e-3", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, n)] + [f"K{n} n{n} 0 k"]
    lines += [f"D{i} n{i} 0 {{c}}" for i in range(1, n + 1)]
    assert _same("\n".join(lines))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_every_shipped_netlist_agrees_or_is_left_to_the_full_parser(path):
    text = path.read_text(encoding="utf-8")
    try:
        parse_netlist(text, source=str(path), base_dir=path.parent).numeric()
    except VeCircuitsError:  # a netlist that needs values or includes: not plain
        assert parse_plain(text, source=str(path)) is None
        return
    _same(text, str(path))


@pytest.mark.parametrize("text", [
    "K1 a 0 {2*k}\nF1 a 0 1",  # an expression
    "M1 a 1\nK1 a 0 4\nF1 a 0 SIN(0 1 2)",  # a waveform
    "M1 a 1\nK1 a 0 10M\nF1 a 0 1",  # SPICE's milli, warned of by the full parser
    "M1 a 1\nK1 a 0 k\nF1 a 0 1",  # a free parameter
    "M1 a 1\nK1 a 0 -4\nF1 a 0 1",  # a negative stiffness: the full parser says so
    "M1 a 1\nK1 a a 4\nF1 a 0 1",  # both ends on one node
    "M1 a 1\nK1 a 0 4\nk1 a 0 4\nF1 a 0 1",  # a duplicate name
    "M1 a 1\n+ 2\nK1 a 0 4",  # a continuation
    ".subckt X a\nK1 a 0 1\n.ends\nX1 b X\nM1 b 1",  # a subcircuit
    ".ic x(a)=1\nM1 a 1\nK1 a 0 4",  # initial conditions
    ".domain electrical\nR1 a 0 1\nI1 a 0 1",  # another domain
    "M1 a 1\nK1 a 0 4\nF1 a 0 DC 1",  # the DC keyword
    "M1 0 1\nK1 a 0 4",  # a mass on the frame
    "M1 a b 1\nK1 a b 4",  # a mass with a second node
    "M1 a 1\nK1 a 0 1e400",  # out of range
    "M1 a 1\nY1 a 0 Fs=1",  # friction
    "",  # empty
])
def test_what_is_not_plain_goes_to_the_full_parser(text):
    assert parse_plain(text) is None


_NUMBERS = st.builds(
    lambda mant, exp, suffix: f"{mant}e{exp}{suffix}" if exp is not None else f"{mant}{suffix}",
    st.sampled_from(["1", "0.5", "2.5", "12", ".25", "3.", "7.125"]),
    st.one_of(st.none(), st.integers(-30, 30)),
    st.sampled_from(["", "k", "meg", "m", "u", "n", "p", "f", "g", "t", "K", "Meg", "MEG"]))


@settings(max_examples=60, deadline=None)
@given(st.lists(_NUMBERS, min_size=3, max_size=3))
def test_numbers_with_suffixes_read_as_the_full_parser_reads_them(values):
    m, k, c = values
    text = f".param c={c}\nM1 a {m}\nK1 a b {k}\nD1 b 0 {{c}}\nK2 b 0 1\nF1 a 0 -{m}"
    taken = _same(text)
    assert taken or any("M" in v for v in values)  # only a capital M is left alone


def test_simulate_of_a_plain_netlist_writes_what_the_full_parser_gives(tmp_path):
    # the same CSV through both readers (--param forces the full parser)
    kelvin = str(ROOT / "netlists" / "kelvin.net")
    runs = []
    for extra in ([], ["--param", "k=4"]):
        done = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", kelvin,
                               "--t-end", "2", "--to", "x(mid)", "--to", "f(K1)", *extra],
                              capture_output=True, text=True, timeout=120, check=True)
        runs.append(done.stdout)
    assert runs[0] == runs[1] and runs[0].count("\n") == 1002


def test_what_one_line_allowed_is_checked_again_for_another_kind():
    # parse_plain remembers the kinds, nodes and values it has read (a generated netlist
    # repeats them); a zero is a dashpot's value but not a spring's, and a node or value
    # refused once is refused on every line, wherever it comes
    assert _same("M1 a 1\nD1 a 0 0\nK1 a 0 1\nF1 a 0 1")
    assert parse_plain("M1 a 1\nD1 a 0 0\nK1 a 0 0\nF1 a 0 1") is None
    with pytest.raises(VeCircuitsError, match=r":3: .*stiffness k must be positive"):
        parse_netlist("M1 a 1\nD1 a 0 0\nK1 a 0 0\nF1 a 0 1")
    assert _same("M1 a 1\nd1 a 0 1\nD2 a 0 1\nk1 a 0 1\nK2 a GND 2\nF1 a gnd 1")
    assert parse_plain("M1 a 1\nK1 a 0 1\nK2 a b 1\nM2 b 1\nK3 b a+ 1\nF1 a 0 1") is None
    assert parse_plain("M1 a 1\nK1 a 0 1\nK2 a 0 1M\nF1 a 0 1") is None
