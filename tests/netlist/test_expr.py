"""The safe expression parser: exact numbers, SPICE suffixes, limits, no eval."""

from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.netlist.expr import ExpressionError, approximate, parse_expression, parse_number

k, m = sp.symbols("k m")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("2.5k", sp.Integer(2500)),
        ("2.5K", sp.Integer(2500)),
        ("1MEG", sp.Integer(1_000_000)),
        ("1meg", sp.Integer(1_000_000)),
        ("3m", sp.Rational(3, 1000)),
        ("4M", sp.Rational(4, 1000)),  # SPICE: M is milli, not mega
        ("10F", sp.Rational(1, 10**14)),  # SPICE: F is femto, not farad
        ("1T", sp.Integer(10**12)),
        ("2G", sp.Integer(2 * 10**9)),
        ("7u", sp.Rational(7, 10**6)),
        ("5n", sp.Rational(5, 10**9)),
        ("6p", sp.Rational(6, 10**12)),
        ("0.2", sp.Rational(1, 5)),
        (".5", sp.Rational(1, 2)),
        ("1.", sp.Integer(1)),
        ("1e3", sp.Integer(1000)),
        ("1E-3", sp.Rational(1, 1000)),
        ("2.5e-3k", sp.Rational(5, 2)),
        ("0", sp.Integer(0)),
        ("1e-300", sp.Rational(1, 10**300)),
    ],
)
def test_numbers_are_exact(text: str, expected: sp.Rational) -> None:
    value = parse_number(text)
    assert value == expected
    assert value.is_Rational  # never a float


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("4q", "unknown scale suffix 'q'"),
        ("10uF", "unknown scale suffix 'uF'"),  # unit letters after a suffix: not allowed
        ("4megx", "unknown scale suffix 'megx'"),
        ("1e", "unknown scale suffix 'e'"),
        ("1.2.3", "malformed number"),
        ("", "malformed number"),
        ("k", "malformed number"),
        ("-1", "malformed number"),  # a sign belongs to an expression, not a number
        ("1e999", "too large"),
        ("1.5e300", "too large"),
        ("1e298k", "too large"),  # the suffix counts
        ("1e99999999999", "too large"),  # must not compute 10**99999999999
        ("1e-999", "too small"),
        ("1" * 101, "101 digits"),
    ],
)
def test_bad_numbers(text: str, fragment: str) -> None:
    with pytest.raises(ExpressionError) as info:
        parse_number(text)
    assert fragment in info.value.message


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("k*m/(k+m)", k * m / (k + m)),
        ("2**3 - 1k", sp.Integer(-992)),
        ("2**-1", sp.Rational(1, 2)),
        ("-2**2", sp.Integer(-4)),  # ** binds tighter than unary minus, as in Python
        ("2**3**2", sp.Integer(512)),  # right-associative
        ("sqrt(4)", sp.Integer(2)),
        ("exp(0) + log(1) + sin(0) + cos(0)", sp.Integer(2)),
        ("2*pi", 2 * sp.pi),
        ("((((k))))", k),
        ("+k", k),
        ("--k", k),
        ("1/3 + 1/6", sp.Rational(1, 2)),
        ("  k\t*\t2  ", 2 * k),
    ],
)
def test_expressions(text: str, expected: sp.Expr) -> None:
    assert parse_expression(text, sp.Symbol) == expected


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("__import__('os')", "unexpected character \"'\""),
        ("k.__class__", "unexpected character '.'"),
        ("[1]", "unexpected character '['"),
        ("k^2", "use ** for powers"),
        ("lambda: 1", "unexpected character ':'"),
        ("open(1)", "unknown function 'open'"),
        ("sqrt", "needs '(' argument ')'"),
        ("sqrt(1", "expected ')'"),
        ("(1", "expected ')'"),
        ("1)", "unexpected ')'"),
        ("", "empty expression"),
        ("1 +", "found 'end of expression'"),
        ("1/0", "division by zero"),
        ("1/(2-2)", "division by zero"),
        ("0**-1", "division by zero"),
        ("10**10**10", "exponent 1e+10 is too large"),
        ("2**(2**64)", "too large"),
        ("k**2000", "exponent 2000 is too large"),
        ("(10**100)**(10**5)", "too large"),
        ("exp(1000)", "exp is too large"),
        ("exp(exp(exp(100)))", "too large"),
        ("exp(10**10*log(1+10**-12))", "exponent 1e+10 is too large"),  # sympy -> x**1e10
        ("9" + "*9" * 400, "too large"),
        ("10**-200*10**-200", "too small"),
        ("sqrt(-1)", "not a real number"),
        ("log(0)", "not a real number"),
        ("(-8)**(1/3)", "not a real number"),
        ("nan", "'nan' is not allowed"),
        ("inf", "'inf' is not allowed"),
        ("2*Infinity", "'Infinity' is not allowed"),
        ("oo", "'oo' is not allowed"),
        ("zoo", "'zoo' is not allowed"),
        ("\u00b2", "unexpected character '\u00b2'"),  # str.isdigit() is True for it
        ("\u0663", "unexpected character"),  # Arabic-Indic three
        ("k\u00e4", "unexpected character '\u00e4'"),
        ("(" * 101 + "1" + ")" * 101, "nested too deeply"),
        ("-" * 101 + "1", "nested too deeply"),
        ("(" * 5000 + "1" + ")" * 5000, "characters long"),
    ],
)
def test_rejected_expressions(text: str, fragment: str) -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, sp.Symbol)
    assert fragment in info.value.message


def test_depth_limit_is_not_off_by_much() -> None:
    assert parse_expression("(" * 99 + "1" + ")" * 99, sp.Symbol) == 1


def test_column_points_at_the_problem() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("1 + 2 $ 3", sp.Symbol)
    assert info.value.column == 6


def test_resolve_is_called_for_names_only() -> None:
    seen: list[str] = []

    def resolve(name: str) -> sp.Expr:
        seen.append(name)
        return sp.Integer(3)

    assert parse_expression("a*b + sqrt(c) + pi", resolve) == 9 + sp.sqrt(3) + sp.pi
    assert seen == ["a", "b", "c"]


def test_resolved_values_are_range_checked() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("2*a", lambda name: sp.Integer(10) ** 300)
    assert "too large" in info.value.message


def test_approximate() -> None:
    assert approximate(2 * k + 1, {k: 1.5}) == 4.0
    assert approximate(2 * k + 1) is None
    assert approximate(sp.sqrt(2) * sp.pi) == pytest.approx(4.442882938158366)
    with pytest.raises(ExpressionError, match="exponent 1e\\+10 is too large"):
        approximate(2**k, {k: 1e10})  # would hang sympy's exact subs
    with pytest.raises(ExpressionError, match="not a finite number"):
        approximate(sp.zoo)
    with pytest.raises(ExpressionError, match="not a real number"):
        approximate(sp.I)


# Characters that build both good and bad expressions.
_ALPHABET = st.sampled_from([
    *"0123456789.eEkKmMgGuU+-*/()_ abcsqrtxplno^{}'\"[]:=,;\\\t",
    "**", "sqrt(", "exp(", "log(", "1e308", "10**", "\u00e4", "\u00b2",
])


# The deadline is the "never hangs" bound, generous so a loaded CI machine cannot trip it.
@settings(deadline=5000, max_examples=300)
@given(st.lists(_ALPHABET, max_size=60).map("".join))
def test_fuzz_only_expression_error(text: str) -> None:
    try:
        value = parse_expression(text, sp.Symbol)
    except ExpressionError:
        return
    assert isinstance(value, sp.Basic)


@settings(max_examples=60, deadline=None)
@given(p=st.integers(1, 10**12), q=st.integers(1, 10**12), n=st.integers(1, 1000))
def test_exact_powers_are_exact_or_refused_by_size(p: int, q: int, n: int) -> None:
    """(p/q)**n is either the exact rational or refused for its size - never a hang,
    never an approximation - and the limit is the documented 1000 digits."""
    import time

    from ve_circuits.netlist.expr import LIMITS

    exact = sp.Rational(p, q)
    start = time.monotonic()
    try:
        value = parse_expression(f"({p}/{q})**{n}", sp.Symbol)
    except ExpressionError as err:
        assert "digits" in err.message or "too large" in err.message or "too small" in \
            err.message, err.message
        digits = max(len(str(exact.p)), len(str(exact.q))) * n
        assert digits > LIMITS["max_exact_digits"] * 0.9 or "digits" not in err.message
    else:
        assert value == exact**n
        assert max(len(str(value.p)), len(str(value.q))) <= LIMITS["max_exact_digits"]
    assert time.monotonic() - start < 2.0
