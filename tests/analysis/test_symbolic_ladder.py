"""Ladders and chains by continuants (issue 13 item 3) against hand algebra and the
general route.

The expected values come from closed forms written here by hand (N = 1, 2), from
sympy's own determinant and adjugate, and from the independent general route
(``method="minors"``: the expansion by minors that every network takes).
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from fractions import Fraction
from functools import cache
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits import parse_netlist, transfer_function
from ve_circuits.analysis.ladder import Tridiagonal, path_order
from ve_circuits.analysis.laplace import _fast_expr, ladder_form
from ve_circuits.errors import AnalysisError

s = sp.Symbol("s")
ROOT = Path(__file__).resolve().parents[2]


def ladder(n: int, *, shuffle: int | None = None) -> str:
    """The benchmark's rod-string ladder: mass and dashpot to the frame at every node,
    a spring to the next node, the last spring to the frame, a force at node 1."""
    lines = []
    for i in range(1, n + 1):
        nxt = f"n{i + 1}" if i < n else "0"
        lines += [f"M{i} n{i} m{i}", f"D{i} n{i} 0 c{i}", f"K{i} n{i} {nxt} k{i}"]
    lines.append("F1 n1 0 1")
    if shuffle is not None:
        random.Random(shuffle).shuffle(lines)
    return "\n".join(lines)


def chain(n: int) -> str:
    """Cells of a mass joined to the previous node by a spring || dashpot, driven by a
    velocity source at node n0."""
    lines = ["V1 n0 0 U"]
    for i in range(1, n + 1):
        lines += [f"K{i} n{i - 1} n{i} k{i}", f"D{i} n{i - 1} n{i} c{i}", f"M{i} n{i} m{i}"]
    return "\n".join(lines)


def same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.cancel(sp.together(a - b)) == 0


def syms(text: str):
    return sp.symbols(text)


# --- the path ordering -------------------------------------------------------------

def test_path_order_walks_a_scrambled_path_end_to_end():
    # 3 - 0 - 4 - 1 - 2 as a symmetric pattern with diagonals
    edges = [(3, 0), (0, 4), (4, 1), (1, 2)]
    pattern = [{i} for i in range(5)]
    for a, b in edges:
        pattern[a].add(b)
        pattern[b].add(a)
    order = path_order(pattern)
    assert order in ([3, 0, 4, 1, 2], [2, 1, 4, 0, 3])


def test_path_order_refuses_a_branch_and_a_cycle_and_accepts_separate_paths():
    star = [{0, 1, 2, 3}, {0, 1}, {0, 2}, {0, 3}]
    assert path_order(star) is None
    ring = [{0, 1, 3}, {0, 1, 2}, {1, 2, 3}, {0, 2, 3}]
    assert path_order(ring) is None
    two_paths = [{0, 2}, {1}, {0, 2}, {3, 4}, {3, 4}]  # 0-2, 1 alone, 3-4
    order = path_order(two_paths)
    assert sorted(order) == [0, 1, 2, 3, 4]
    pos = {v: k for k, v in enumerate(order)}
    assert abs(pos[0] - pos[2]) == 1 and abs(pos[3] - pos[4]) == 1


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.randoms(use_true_random=False))
def test_path_order_makes_any_relabelled_path_tridiagonal(n, rnd):
    labels = list(range(n))
    rnd.shuffle(labels)
    pattern = [set() for _ in range(n)]
    for k in range(n - 1):
        a, b = labels[k], labels[k + 1]
        pattern[a].add(b)  # one-sided entries: the order symmetrises them
    order = path_order(pattern)
    pos = {v: k for k, v in enumerate(order)}
    assert all(abs(pos[a] - pos[b]) <= 1 for a in range(n) for b in pattern[a])


# --- continuants against sympy's determinant and adjugate ---------------------------

@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7).flatmap(lambda n: st.tuples(
    st.lists(st.integers(-5, 5), min_size=n, max_size=n),
    st.lists(st.integers(-5, 5), min_size=n - 1, max_size=n - 1),
    st.lists(st.integers(-5, 5), min_size=n - 1, max_size=n - 1))))
def test_continuants_give_the_determinant_and_every_adjugate_entry(diagonals):
    diag, upper, lower = diagonals
    n = len(diag)
    M = sp.zeros(n, n)
    for k in range(n):
        M[k, k] = diag[k]
    for k in range(n - 1):
        M[k, k + 1], M[k + 1, k] = upper[k], lower[k]
    tri = Tridiagonal(tuple(diag), tuple(upper), tuple(lower), 1)
    assert tri.forward()[n] == M.det()
    assert tri.backward(1)[1] == M.det()
    adj = M.adjugate()
    theta, phi = tri.forward(), tri.backward(1)
    for i in range(n):
        for j in range(n):
            assert tri.adjugate(i, j, theta, phi) == adj[i, j], (i, j)
            assert tri.adjugate(i, j) == adj[i, j]


# --- hand closed forms --------------------------------------------------------------

def test_one_segment_is_the_single_mass_closed_form():
    m1, c1, k1 = syms("m1 c1 k1")
    net = parse_netlist(ladder(1))
    expected = s / (m1 * s**2 + c1 * s + k1)  # v = s x, (m s^2 + c s + k) x = F
    tf = transfer_function(net, "F1", "v(n1)", method="continuant")
    assert same(tf.expr, expected)
    form = ladder_form(net, "F1", "v(n1)")
    point = {m1: 3, c1: Fraction(1, 2), k1: 7}
    assert form.evaluate(point, Fraction(2, 3)) == expected.subs(point).subs(s, sp.Rational(2, 3))
    assert (form.num_terms, form.den_terms) == (1, 3)


def test_two_segments_are_the_hand_solved_pair_of_force_balances():
    # (m1 s^2 + c1 s + k1) X1 - k1 X2 = F ;  -k1 X1 + (m2 s^2 + c2 s + k1 + k2) X2 = 0
    m1, c1, k1, m2, c2, k2 = syms("m1 c1 k1 m2 c2 k2")
    a1 = m1 * s**2 + c1 * s + k1
    a2 = m2 * s**2 + c2 * s + k1 + k2
    delta = a1 * a2 - k1**2
    net = parse_netlist(ladder(2))
    cases = {"v(n2)": k1 * s / delta, "x(n1)": a2 / delta, "x(n2)": k1 / delta,
             "f(K2)": k2 * k1 / delta}
    for out, expected in cases.items():
        assert same(transfer_function(net, "F1", out, method="continuant").expr, expected), out
        form = ladder_form(net, "F1", out)
        point = {m1: 2, c1: 1, k1: 5, m2: Fraction(3, 2), c2: Fraction(1, 4), k2: 3}
        z = sp.Rational(-1, 3)
        assert form.evaluate(point, z) == sp.nsimplify(expected.subs(point).subs(s, z)), out
    # the expanded denominator, counted from the hand form: 11 terms
    assert ladder_form(net, "F1", "v(n2)").den_terms == len(sp.Poly(delta, s, *syms(
        "m1 c1 k1 m2 c2 k2")).terms()) == 11


# --- the continuant route equals the general route ----------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_continuants_equal_the_expansion_by_minors_fully_symbolic(n):
    net = parse_netlist(ladder(n))
    for out in (f"v(n{n})", "x(n1)", f"f(K{n})") + ((f"x(n{n - 1})",) if n > 1 else ()):
        fast = transfer_function(net, "F1", out, method="continuant")
        slow = transfer_function(net, "F1", out, method="minors")
        assert fast.num_coeffs == slow.num_coeffs and fast.den_coeffs == slow.den_coeffs, out


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_continuants_equal_the_expansion_by_minors_with_some_numbers(n):
    net = parse_netlist(ladder(n))
    values = {"m1": 2, f"k{n}": sp.Rational(1, 3), "c2": 0, f"m{n}": sp.Rational(7, 2)}
    for out in (f"v(n{n})", "x(n2)"):
        fast = transfer_function(net, "F1", out, values=values, method="continuant")
        slow = transfer_function(net, "F1", out, values=values, method="minors")
        assert fast.num_coeffs == slow.num_coeffs and fast.den_coeffs == slow.den_coeffs, out
        assert fast.parameters == slow.parameters


def test_a_shuffled_netlist_and_a_velocity_driven_chain_are_recognised():
    shuffled = parse_netlist(ladder(4, shuffle=3))
    assert ladder_form(shuffled, "F1", "v(n4)") is not None
    for out in ("v(n4)", "x(n2)"):
        assert transfer_function(shuffled, "F1", out, method="continuant").expr == \
            transfer_function(shuffled, "F1", out, method="minors").expr
    driven = parse_netlist(chain(3))
    form = ladder_form(driven, "V1", "v(n3)")
    assert form is not None and "i(V1)" in form.unknowns  # the source's through variable
    for out in ("v(n3)", "f(V1)", "f(K2)"):
        assert same(transfer_function(driven, "V1", out, method="continuant").expr,
                    transfer_function(driven, "V1", out, method="minors").expr), out


def test_networks_that_are_no_path_fall_back_to_the_general_route():
    # a T: node b meets three springs; and a ring of springs through the frame
    tee = parse_netlist("M1 a 1\nM2 b 2\nM3 c 3\nM4 d 4\nK1 a b k1\nK2 b c k2\nK3 b d k3\n"
                        "K4 c 0 k4\nF1 a 0 1")
    ring = parse_netlist("M1 a m\nM2 b m\nM3 c m\nK1 a b k\nK2 b c k\nK3 c a k\nK4 a 0 k\n"
                         "F1 a 0 1")
    for net, out in ((tee, "x(d)"), (ring, "x(c)")):
        assert ladder_form(net, "F1", out) is None
        with pytest.raises(AnalysisError, match="not tridiagonal"):
            transfer_function(net, "F1", out, method="continuant")
        assert transfer_function(net, "F1", out).expr == \
            transfer_function(net, "F1", out, method="minors").expr
    with pytest.raises(AnalysisError, match="unknown method"):
        transfer_function(tee, "F1", "x(d)", method="fast")


def test_a_force_in_the_middle_needs_trailing_continuants():
    # source at n2 and output at n3 of a 4-segment ladder: D and E both appear
    text = ladder(4).replace("F1 n1 0 1", "F1 n2 0 1")
    net = parse_netlist(text)
    form = ladder_form(net, "F1", "x(n3)")
    assert any(j <= form.size for _, _, j in form.numerator)
    general = transfer_function(net, "F1", "x(n3)", method="minors").expr
    point = {sp.Symbol(f"{p}{i}"): sp.Rational(i + 1, 2 + ord(p) % 3)
             for i in range(1, 5) for p in "mck"}
    z = sp.Rational(5, 7)
    assert form.evaluate(point, z) == general.subs(point).subs(s, z)


@cache
def _general(n: int, out: str) -> tuple[sp.Expr, sp.Expr]:
    tf = transfer_function(parse_netlist(ladder(n)), "F1", out, method="minors")
    return tf.num, tf.den


@cache
def _form(n: int, out: str):
    return ladder_form(parse_netlist(ladder(n)), "F1", out)


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 4), st.sampled_from(["v(last)", "x(n1)", "f(K1)"]),
       st.lists(st.fractions(min_value=Fraction(1, 30), max_value=50, max_denominator=30),
                min_size=12, max_size=12),
       st.fractions(min_value=-20, max_value=20, max_denominator=40))
def test_nested_form_at_random_points_equals_the_general_route_exactly(n, out, numbers, z):
    out = out.replace("last", f"n{n}")
    form = _form(n, out)
    point = {sp.Symbol(f"{p}{i}"): sp.Rational(numbers[3 * (i - 1) + j].numerator,
                                                numbers[3 * (i - 1) + j].denominator)
             for i in range(1, n + 1) for j, p in enumerate("mck")}
    zs = sp.Rational(z.numerator, z.denominator)
    num, den = (p.subs(point).subs(s, zs) for p in _general(n, out))
    if den == 0:
        return  # a pole exactly at the point
    assert form.evaluate(point, zs) == num / den


def test_term_counts_are_the_expanded_forms():
    for n in (3, 4):
        net = parse_netlist(ladder(n))
        tf = transfer_function(net, "F1", "x(n1)")
        form = ladder_form(net, "F1", "x(n1)")
        counted = [sum(len(sp.Add.make_args(sp.expand(c))) for c in coeffs)
                   for coeffs in (tf.num_coeffs, tf.den_coeffs)]
        assert [form.num_terms, form.den_terms] == counted
        assert form.term_bound >= form.den_terms
    bare = ladder_form(parse_netlist(ladder(4)), "F1", "x(n1)", count_limit=0)
    assert bare.expanded_terms is None and bare.term_bound > 0


# --- the canonical sympy expressions built from the ring ----------------------------

@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["ZZ", "QQ"]), st.lists(st.tuples(
    st.lists(st.sampled_from([0, 0, 0, 1, 2, 3]), min_size=8, max_size=8),
    st.fractions(min_value=-9, max_value=9, max_denominator=4).filter(bool)), max_size=14))
def test_fast_expressions_are_exactly_sympys(domain, terms):
    from sympy import QQ, ZZ, ring

    dom = ZZ if domain == "ZZ" else QQ
    R, *_ = ring("s a b c10 c2 k_1 X zeta", dom)
    poly = R.from_dict({tuple(m): dom(int(c.numerator)) if dom is ZZ else
                        dom(int(c.numerator), int(c.denominator)) for m, c in terms})
    assert sp.srepr(_fast_expr(dict(poly.items()), R)) == sp.srepr(poly.as_expr())


# --- the command line ---------------------------------------------------------------

def _tf(tmp_path: Path, text: str, *args: str) -> subprocess.CompletedProcess:
    path = tmp_path / "ladder.net"
    path.write_text(text + "\n", encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "ve_circuits", "tf", str(path), *args],
                          capture_output=True, text=True, env=env, timeout=120, check=False)


def _rebuild(lines: list[list[str]], num: str, den: str) -> sp.Expr:
    names: dict[str, sp.Expr] = {"D0": sp.Integer(1)}
    for name, rhs in lines:
        names[name] = sp.sympify(rhs, locals=names)
    return sp.sympify(num, locals=names) / sp.sympify(den, locals=names)


@pytest.mark.slow
def test_cli_prints_the_nested_form_of_a_big_ladder_and_expands_on_request(tmp_path):
    run = _tf(tmp_path, ladder(6), "--from", "F1", "--to", "v(n6)")
    assert run.returncode == 0, run.stderr
    assert "expanded form has 2,132 terms" in run.stdout and "use --expand" in run.stdout
    lines = run.stdout.splitlines()
    assert lines[0] == "v(n6)/F1 = (k1*k2*k3*k4*k5*s) / (D6)"
    assert lines[2] == "  D1 = m1*s**2 + c1*s + k1"
    assert lines[3] == "  D2 = (m2*s**2 + c2*s + k1 + k2)*D1 - k1**2"
    expanded = _tf(tmp_path, ladder(6), "--from", "F1", "--to", "v(n6)", "--expand")
    assert expanded.returncode == 0 and "D6" not in expanded.stdout
    as_json = _tf(tmp_path, ladder(6), "--from", "F1", "--to", "v(n6)", "--json")
    obj = json.loads(as_json.stdout)
    assert obj["form"] == "nested" and obj["expanded_terms"] == {"num": 1, "den": 2131}
    rebuilt = _rebuild(obj["recurrences"], obj["num"], obj["den"])
    exact = transfer_function(parse_netlist(ladder(6)), "F1", "v(n6)").expr
    rnd = random.Random(6)
    point = {x: sp.Rational(rnd.randint(1, 30), rnd.randint(1, 7)) for x in exact.free_symbols}
    assert rebuilt.subs(point) == exact.subs(point)


@pytest.mark.slow
def test_cli_keeps_the_expanded_form_of_a_small_ladder_and_of_numbers(tmp_path):
    small = _tf(tmp_path, ladder(3), "--from", "F1", "--to", "v(n3)")
    assert small.returncode == 0 and "nested" not in small.stdout and "D3" not in small.stdout
    numbers = ".param " + " ".join(f"{p}{i}=1" for i in range(1, 7) for p in "mck")
    run = _tf(tmp_path, numbers + "\n" + ladder(6), "--from", "F1", "--to", "v(n6)",
              "--param", "m1=2")
    assert run.returncode == 0 and "nested" in run.stdout  # symbols kept: the .param defaults
    numeric = _tf(tmp_path, numbers + "\n" + ladder(6), "--from", "F1", "--to", "v(n6)",
                  "--numeric")
    assert numeric.returncode == 0 and "nested" not in numeric.stdout
