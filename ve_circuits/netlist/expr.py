"""A small, safe parser for netlist values and ``{expressions}``.

User text is never handed to ``eval`` or ``sympify``: this module tokenises it
and builds sympy objects itself from a fixed grammar::

    expr  := term (("+" | "-") term)*
    term  := unary (("*" | "/") unary)*
    unary := ("+" | "-") unary | power
    power := atom ("**" unary)?
    atom  := NUMBER | NAME | FUNC "(" expr ")" | "(" expr ")"

``FUNC`` is one of ``sqrt exp log sin cos``; ``pi`` is the only constant.
Numbers are exact rationals and may carry a SPICE scale suffix.

Hostile text must fail fast, not hang sympy or blow the stack, so the parser
enforces limits (see :data:`LIMITS`): every number that is known while parsing
is checked in floating point *before* sympy builds it exactly (``10**10**10``
would otherwise compute a ten-billion-digit integer), exponents are capped,
nesting depth and text length are capped, and results must be finite, real
and within ``1e-300 <= |x| <= 1e300`` (or exactly zero).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation

import sympy as sp
from sympy.printing.str import StrPrinter

from ve_circuits.errors import VeCircuitsError

__all__ = [
    "LIMITS",
    "SCALE_SUFFIXES",
    "ExpressionError",
    "approximate",
    "exact_digits",
    "expr_text",
    "number_text",
    "parse_expression",
    "parse_number",
]

#: SPICE scale suffixes, case-insensitive; ``M`` is milli and ``MEG`` is mega.
SCALE_SUFFIXES: dict[str, sp.Rational] = {
    "t": sp.Integer(10) ** 12,
    "g": sp.Integer(10) ** 9,
    "meg": sp.Integer(10) ** 6,
    "k": sp.Integer(10) ** 3,
    "m": sp.Rational(1, 10**3),
    "u": sp.Rational(1, 10**6),
    "n": sp.Rational(1, 10**9),
    "p": sp.Rational(1, 10**12),
    "f": sp.Rational(1, 10**15),
}
_SUFFIX_EXPONENT = {"t": 12, "g": 9, "meg": 6, "k": 3, "m": -3, "u": -6, "n": -9, "p": -12,
                    "f": -15}

#: The limits that keep hostile input from hanging the parser or sympy.
LIMITS: Mapping[str, float] = {
    "max_magnitude": 1e300,  # |x| above this is "too large"
    "min_magnitude": 1e-300,  # nonzero |x| below this is "too small"
    "max_exponent": 1000,  # |y| in x**y (and in exp(y*log(x)), which sympy turns into x**y)
    "max_depth": 100,  # nesting of parentheses, signs, powers and function calls
    "max_length": 10_000,  # characters in one expression
    "max_digits": 100,  # digits in one number literal
    # digits of the numerator or denominator of any exact rational a value
    # computes ((1+1e-10)**1000 has 10,000): checked before sympy computes it
    "max_exact_digits": 1000,
}
_MAX = LIMITS["max_magnitude"]
_MIN = LIMITS["min_magnitude"]
_MAX_EXP = LIMITS["max_exponent"]
_MAX_DEPTH = int(LIMITS["max_depth"])
_MAX_LENGTH = int(LIMITS["max_length"])
_MAX_DIGITS = int(LIMITS["max_digits"])
_MAX_EXACT = int(LIMITS["max_exact_digits"])
_LOG10_2 = math.log10(2)

_FUNCTIONS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "log": sp.log,
    "sin": sp.sin,
    "cos": sp.cos,
}
# Names a user may type believing they are numbers; sympy would read them as
# nan/infinity if the text ever reached sympify, so they are refused outright.
_NOT_NUMBERS = {"nan", "inf", "infinity", "oo", "zoo"}
_DIGITS = "0123456789"


class ExpressionError(VeCircuitsError, ValueError):
    """An expression that is not arithmetic; ``column`` is 0-based within the text."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.message = message
        self.column = column


#: An exact number printed longer than this is shown in e-notation when that is exact.
_LONG_NUMBER = 24


def number_text(value: sp.Basic) -> str:
    """``sympy.sstr(value)``, but a long exact number as its exact decimal in e-notation.

    A parameter of 1e-300 is the exact rational 1/10**300, whose 300 digits made
    ``ss`` and ``tf`` unreadable; any rational whose denominator is a product of 2s and
    5s is a terminating decimal and keeps every digit in e-notation.  Others (1/3 of
    it) and expressions print as sympy prints them.

    >>> number_text(sp.Rational(1, 10**300)), number_text(-25 * sp.Integer(10)**40)
    ('1e-300', '-2.5e+41')
    >>> number_text(sp.Rational(5, 2)), number_text(sp.Integer(10)**12)
    ('5/2', '1000000000000')
    >>> len(number_text(sp.Rational(1, 3 * 10**40)))   # not a terminating decimal
    43
    """
    text = sp.sstr(value)
    if len(text) <= _LONG_NUMBER or not isinstance(value, sp.Rational):
        return text
    p, q = int(value.p), int(value.q)
    twos = (q & -q).bit_length() - 1
    rest, fives = q >> twos, 0
    while rest % 5 == 0:
        rest, fives = rest // 5, fives + 1
    if rest != 1:
        return text
    n = max(twos, fives)  # value = digits / 10**n exactly
    digits = str(abs(p) * 2 ** (n - twos) * 5 ** (n - fives))
    mantissa = digits.rstrip("0")
    exponent = len(digits) - n - 1
    body = mantissa[0] + (f".{mantissa[1:]}" if len(mantissa) > 1 else "")
    return f"{'-' if p < 0 else ''}{body}e{exponent:+d}"


class _ReadablePrinter(StrPrinter):
    """sympy's ``str`` printer with long exact numbers in exact e-notation."""

    def _print_Integer(self, expr: sp.Integer) -> str:
        return number_text(expr)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return number_text(expr)


def expr_text(expr: object) -> str:
    """``sympy.sstr(expr)`` with every long exact number as :func:`number_text` prints it.

    >>> x = sp.Symbol("v")
    >>> expr_text(x / sp.Integer(10)**300), expr_text(sp.Rational(1, 4) * x + 2)
    ('v/1e+300', 'v/4 + 2')
    """
    return _ReadablePrinter().doprint(expr)


def _shorten(text: str, limit: int = 40) -> str:
    """``text`` cut to ``limit`` characters for an error message."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _scan_number(text: str, i: int) -> int:
    """End of the number literal (mantissa, exponent and suffix letters) starting at ``i``."""
    n = len(text)
    j = i
    while j < n and text[j] in _DIGITS:
        j += 1
    if j < n and text[j] == ".":
        j += 1
        while j < n and text[j] in _DIGITS:
            j += 1
    # An exponent only when digits follow "e" / "e+" / "e-"; otherwise "e" is a suffix letter.
    if j < n and text[j] in "eE":
        k = j + 1
        if k < n and text[k] in "+-":
            k += 1
        if k < n and text[k] in _DIGITS:
            while k < n and text[k] in _DIGITS:
                k += 1
            j = k
    while j < n and text[j].isascii() and text[j].isalpha():
        j += 1
    return j


def parse_number(text: str) -> sp.Rational:
    """Parse a number with an optional SPICE scale suffix, exactly.

    The number must be zero or have a magnitude between ``1e-300`` and
    ``1e300`` (after the suffix), and have at most 100 digits.

    Examples
    --------
    >>> parse_number("2.5k")
    2500
    >>> parse_number("1MEG"), parse_number("3m"), parse_number("0.2"), parse_number("10F")
    (1000000, 3/1000, 1/5, 1/100000000000000)
    >>> parse_number("1e999")
    Traceback (most recent call last):
    ...
    ve_circuits.netlist.expr.ExpressionError: number '1e999' is too large (the limit is 1e300)
    """
    body = text.strip()
    if not body or not (body[0] in _DIGITS or (body[0] == "." and body[1:2].isdigit())):
        raise ExpressionError(f"malformed number {_shorten(body)!r}", 0)
    end = _scan_number(body, 0)
    if end != len(body):
        raise ExpressionError(f"malformed number {_shorten(body)!r}", end)
    mantissa = body
    while mantissa and mantissa[-1].isalpha():
        mantissa = mantissa[:-1]
    suffix = body[len(mantissa):]
    scale = 0
    if suffix:
        if suffix.lower() not in SCALE_SUFFIXES:
            raise ExpressionError(
                f"malformed number {_shorten(body)!r}: unknown scale suffix {_shorten(suffix)!r} "
                "(known: T G MEG K M U N P F, case-insensitive; unit letters are not allowed)",
                len(mantissa),
            )
        scale = _SUFFIX_EXPONENT[suffix.lower()]
    digits = sum(ch in _DIGITS for ch in mantissa.split("e")[0].split("E")[0])
    if digits > _MAX_DIGITS:
        raise ExpressionError(f"number {_shorten(body)!r} has {digits} digits "
                              f"(the limit is {_MAX_DIGITS})", 0)
    try:
        # Decimal reads any exponent without computing 10**exponent, so the
        # range check below costs nothing even for "1e99999999999".
        decimal = Decimal(mantissa)
    except InvalidOperation:
        raise ExpressionError(f"malformed number {_shorten(body)!r}", 0) from None
    if decimal.is_zero():
        return sp.Integer(0)
    magnitude = decimal.adjusted() + scale  # floor(log10(|x|)), up to the last digit
    # 1e300 itself is allowed (|x| <= 1e300, as documented); 1.0000001e300 is not.
    if magnitude > 300 or (magnitude == 300 and abs(decimal).scaleb(-decimal.adjusted()) > 1):
        raise ExpressionError(f"number {_shorten(body)!r} is too large (the limit is 1e300)", 0)
    if magnitude < -300:
        raise ExpressionError(f"number {_shorten(body)!r} is too small "
                              "(nonzero numbers must be at least 1e-300)", 0)
    value = sp.Rational(mantissa)
    if suffix:
        value = value * SCALE_SUFFIXES[suffix.lower()]
    return sp.Rational(value)


# ---------------------------------------------------------------------------
# Size shadow: the digits of the exact rationals a value computes
# ---------------------------------------------------------------------------


def _rational_digits(value: sp.Rational) -> float:
    """Decimal digits of the longer of numerator and denominator (from bit lengths)."""
    bits = max(abs(int(value.p)).bit_length(), int(value.q).bit_length())  # type: ignore[attr-defined]
    return bits * _LOG10_2


def exact_digits(expr: sp.Basic, sizes: Mapping[sp.Symbol, float] | None = None) -> float:
    """An upper estimate of the digits of the exact rationals in ``expr`` once the
    symbols take exact values of ``sizes[symbol]`` digits (unknown symbols: 0).

    A sum or product of rationals has at most the sum of their digits, and
    ``x**n`` about ``n`` times those of ``x`` - which is what lets a value be
    refused *before* sympy spends minutes computing a million-digit power.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> round(exact_digits(x**1000, {x: 11.0}), -2)
    11000.0
    >>> exact_digits(sp.Rational(1, 3) * x) < 1
    True
    """
    env = sizes or {}

    def walk(e: sp.Basic) -> float:
        if e.is_Rational:
            return _rational_digits(e)  # type: ignore[arg-type]
        if e.is_Symbol:
            return float(env.get(e, 0.0))  # type: ignore[call-overload]
        if e.is_Pow:
            base, exponent = e.args
            if exponent.is_number and exponent.is_real:
                try:
                    power = abs(float(exponent))
                except (TypeError, ValueError):
                    power = 1.0
                return walk(base) * max(power, 1.0) + walk(exponent)
            return walk(base) + walk(exponent)
        return sum((walk(arg) for arg in e.args), 0.0)

    return walk(expr)


def _check_exact(digits: float, column: int, what: str = "the exact value") -> None:
    if digits > _MAX_EXACT:
        raise ExpressionError(
            f"{what} would need about {digits:.3g} digits, more than the limit of "
            f"{_MAX_EXACT} for exact numbers (write the number as a decimal, e.g. "
            "1.00000010000005, instead of a long exact power or product)", column)


# ---------------------------------------------------------------------------
# Floating-point shadow: checks a number before sympy builds it exactly
# ---------------------------------------------------------------------------


def _in_range(value: float, what: str, column: int, *, exact_zero: bool = False) -> float:
    if isinstance(value, complex) or math.isnan(value):
        raise ExpressionError(f"{what} is not a real number", column)
    if math.isinf(value) or abs(value) > _MAX:
        raise ExpressionError(f"{what} is too large (the limit is 1e300)", column)
    if (value == 0.0 and not exact_zero) or 0.0 < abs(value) < _MIN:
        raise ExpressionError(f"{what} is too small (nonzero numbers must be at least 1e-300)",
                              column)
    return value


def _f_add(a: float | None, b: float | None, column: int) -> float | None:
    if a is None or b is None:
        return None
    # Cancellation to exactly zero (1 - 1) is fine; overflow is not.
    return _in_range(a + b, "the sum", column, exact_zero=True)


def _f_mul(a: float | None, b: float | None, column: int) -> float | None:
    if a is None or b is None:
        return None
    return _in_range(a * b, "the product", column, exact_zero=a == 0.0 or b == 0.0)


def _f_div(a: float | None, b: float | None, column: int) -> float | None:
    if b == 0.0:
        raise ExpressionError("division by zero", column)
    if a is None or b is None:
        return None
    return _in_range(a / b, "the quotient", column, exact_zero=a == 0.0)


def _f_pow(a: float | None, b: float | None, column: int) -> float | None:
    if b is not None and abs(b) > _MAX_EXP:
        raise ExpressionError(f"exponent {b:.6g} is too large (the limit is {_MAX_EXP:g})",
                              column)
    if a is None or b is None:
        return None
    if a == 0.0:
        if b < 0:
            raise ExpressionError("division by zero (0 to a negative power)", column)
        return 0.0 if b > 0 else 1.0
    if a < 0 and b != int(b):
        raise ExpressionError("a negative number to a fractional power is not a real number",
                              column)
    try:
        result = math.pow(a, b)
    except OverflowError:
        raise ExpressionError("the power is too large (the limit is 1e300)", column) from None
    return _in_range(result, "the power", column)


def _f_func(name: str, a: float | None, column: int) -> float | None:
    if a is None:
        return None
    if name == "sqrt":
        if a < 0:
            raise ExpressionError("sqrt of a negative number is not a real number", column)
        return _in_range(math.sqrt(a), "sqrt", column, exact_zero=a == 0.0)
    if name == "log":
        if a <= 0:
            raise ExpressionError("log of a number <= 0 is not a real number", column)
        return _in_range(math.log(a), "log", column, exact_zero=a == 1.0)
    if name == "exp":
        try:
            return _in_range(math.exp(a), "exp", column)
        except OverflowError:
            raise ExpressionError("exp is too large (the limit is 1e300)", column) from None
    value = math.sin(a) if name == "sin" else math.cos(a)
    # sin(pi) is exactly 0 for sympy but 1.2e-16 in floats: never "too small".
    return value if abs(value) >= _MIN else 0.0


def _check_exp_of_log(arg: sp.Expr, value: Callable[[sp.Expr], float | None]) -> None:
    """Cap ``y`` in ``exp(y*log(x))``: sympy rewrites it as ``x**y`` as soon as ``y`` is a
    number, which for a huge ``y`` computes a huge exact rational."""
    for term in sp.Add.make_args(arg):
        factors = sp.Mul.make_args(term)
        if any(isinstance(f, sp.log) for f in factors):
            coefficient = value(sp.Mul(*(f for f in factors if not isinstance(f, sp.log))))
            _f_pow(None, coefficient, 0)


def approximate(expr: sp.Basic, values: Mapping[sp.Symbol, float] | None = None) -> float | None:
    """The float value of a sympy expression built by this module, checked.

    ``values`` gives floats for symbols; the result is ``None`` when the
    expression depends on a symbol without one.  Raises
    :class:`ExpressionError` (column 0) when a part that can be evaluated is
    not finite and real, is out of range, or has an exponent beyond the
    limit - the checks that make a later exact ``subs`` safe.

    Examples
    --------
    >>> k = sp.Symbol("k")
    >>> approximate(2 * k + 1, {k: 1.5}), approximate(2 * k) is None
    (4.0, True)
    >>> approximate(2 ** k, {k: 1e10})
    Traceback (most recent call last):
    ...
    ve_circuits.netlist.expr.ExpressionError: exponent 1e+10 is too large (the limit is 1000)
    """
    env = values or {}
    _check_exact(exact_digits(expr), 0)

    def walk(e: sp.Basic) -> float | None:
        if e.is_Rational:
            p, q = int(e.p), int(e.q)  # type: ignore[attr-defined]
            if p == 0:
                return 0.0
            try:
                value = p / q
            except OverflowError:
                raise ExpressionError(f"number {_shorten(str(e))} is too large "
                                      "(the limit is 1e300)", 0) from None
            if _MIN <= abs(value) <= _MAX:  # the usual case: no message to print
                return value
            return _in_range(value, f"number {_shorten(str(e))}", 0)
        if e.is_Symbol:
            got = env.get(e)  # type: ignore[call-overload]
            return None if got is None else float(got)
        if e is sp.pi:
            return math.pi
        if e is sp.E:
            return math.e
        if e is sp.I:
            raise ExpressionError("the value is not a real number", 0)
        if e in (sp.nan, sp.zoo, sp.oo, -sp.oo):
            raise ExpressionError(f"the value {e} is not a finite number", 0)
        if e.is_Add:
            total: float | None = 0.0
            for arg in e.args:
                total = _f_add(total, walk(arg), 0)
            return total
        if e.is_Mul:
            product: float | None = 1.0
            for arg in e.args:
                product = _f_mul(product, walk(arg), 0)
            return product
        if e.is_Pow:
            base, exponent = e.args
            return _f_pow(walk(base), walk(exponent), 0)
        if isinstance(e, sp.exp):
            (arg,) = e.args
            _check_exp_of_log(arg, walk)
            return _f_func("exp", walk(arg), 0)
        for name, func in (("log", sp.log), ("sin", sp.sin), ("cos", sp.cos)):
            if isinstance(e, func):
                return _f_func(name, walk(e.args[0]), 0)
        raise ExpressionError(f"cannot evaluate {type(e).__name__} in a value", 0)

    return walk(expr)


# ---------------------------------------------------------------------------
# Tokens and the recursive-descent parser
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Token:
    kind: str  # "num", "name", "op", "end"
    text: str
    column: int


def _tokenise(text: str) -> list[_Token]:
    tokens: list[_Token] = []
    i = 0
    while i < len(text):
        ch = text[i]
        if ch.isspace():
            i += 1
            continue
        # ASCII only: str.isdigit() is also true for "²" and "٣", which are not numbers here.
        if ch in _DIGITS or (ch == "." and i + 1 < len(text) and text[i + 1] in _DIGITS):
            end = _scan_number(text, i)
            tokens.append(_Token("num", text[i:end], i))
            i = end
            continue
        if (ch.isascii() and ch.isalpha()) or ch == "_":
            end = i + 1
            while end < len(text) and ((text[end].isascii() and text[end].isalnum())
                                       or text[end] == "_"):
                end += 1
            tokens.append(_Token("name", text[i:end], i))
            i = end
            continue
        if text.startswith("**", i):
            tokens.append(_Token("op", "**", i))
            i += 2
            continue
        if ch in "+-*/()":
            tokens.append(_Token("op", ch, i))
            i += 1
            continue
        hint = " (use ** for powers)" if ch == "^" else ""
        shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
        raise ExpressionError(f"unexpected character {shown} in expression{hint}", i)
    tokens.append(_Token("end", "", len(text)))
    return tokens


# A value while parsing: the exact sympy expression and its float shadow
# (None when it depends on a symbol).
_Value = tuple[sp.Expr, float | None]


class _Parser:
    def __init__(self, text: str, resolve: Callable[[str], sp.Expr]) -> None:
        self.tokens = _tokenise(text)
        self.pos = 0
        self.resolve = resolve
        self.depth = 0

    def peek(self) -> _Token:
        return self.tokens[self.pos]

    def take(self) -> _Token:
        token = self.tokens[self.pos]
        self.pos += 1
        return token

    def expect(self, op: str) -> None:
        token = self.take()
        if token.kind != "op" or token.text != op:
            shown = token.text or "end of expression"
            raise ExpressionError(f"expected {op!r}, found {shown!r}", token.column)

    def enter(self, token: _Token) -> None:
        # Each level costs a few Python frames; stop well before RecursionError.
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            raise ExpressionError(f"expression nested too deeply (the limit is {_MAX_DEPTH} "
                                  "levels of parentheses, signs and powers)", token.column)

    def parse(self) -> sp.Expr:
        if self.peek().kind == "end":
            raise ExpressionError("empty expression", 0)
        value, _ = self.expr()
        token = self.peek()
        if token.kind != "end":
            raise ExpressionError(f"unexpected {_shorten(token.text)!r} after expression",
                                  token.column)
        return value

    def expr(self) -> _Value:
        value, approx = self.term()
        # Collect the terms and add them once: repeated a + b + ... is quadratic in sympy.
        terms = [value]
        while self.peek().kind == "op" and self.peek().text in "+-":
            token = self.take()
            rhs, rhs_approx = self.term()
            if token.text == "-":
                rhs, rhs_approx = -rhs, (None if rhs_approx is None else -rhs_approx)
            approx = _f_add(approx, rhs_approx, token.column)
            terms.append(rhs)
        if len(terms) > 1:
            _check_exact(sum(exact_digits(x) for x in terms), 0, "the exact sum")
        return (terms[0] if len(terms) == 1 else sp.Add(*terms)), approx

    def term(self) -> _Value:
        value, approx = self.unary()
        factors = [value]
        while self.peek().kind == "op" and self.peek().text in ("*", "/"):
            token = self.take()
            rhs, rhs_approx = self.unary()
            if token.text == "/":
                if rhs == 0:
                    raise ExpressionError("division by zero", token.column)
                approx = _f_div(approx, rhs_approx, token.column)
                factors.append(1 / rhs)
            else:
                approx = _f_mul(approx, rhs_approx, token.column)
                factors.append(rhs)
        if len(factors) > 1:
            _check_exact(sum(exact_digits(x) for x in factors), 0, "the exact product")
        return (factors[0] if len(factors) == 1 else sp.Mul(*factors)), approx

    def unary(self) -> _Value:
        token = self.peek()
        if token.kind == "op" and token.text in "+-":
            self.take()
            self.enter(token)
            operand, approx = self.unary()
            self.depth -= 1
            if token.text == "-":
                return -operand, (None if approx is None else -approx)
            return operand, approx
        return self.power()

    def power(self) -> _Value:
        base, base_approx = self.atom()
        token = self.peek()
        if token.kind == "op" and token.text == "**":
            self.take()
            self.enter(token)
            exponent, exp_approx = self.unary()
            self.depth -= 1
            if base == 0 and exponent.is_number and exponent.is_negative:
                raise ExpressionError("division by zero (0 to a negative power)", token.column)
            # Checked in floats first: sympy would compute 10**10**10 exactly.
            approx = _f_pow(base_approx, exp_approx, token.column)
            _check_exact(exact_digits(sp.Pow(base, exponent, evaluate=False)), token.column,
                         "the exact power")
            return base**exponent, approx
        return base, base_approx

    def atom(self) -> _Value:
        token = self.take()
        if token.kind == "num":
            try:
                number = parse_number(token.text)
            except ExpressionError as err:
                raise ExpressionError(err.message, token.column + err.column) from None
            return number, float(number)
        if token.kind == "name":
            nxt = self.peek()
            if nxt.kind == "op" and nxt.text == "(":
                func = _FUNCTIONS.get(token.text)
                if func is None:
                    raise ExpressionError(
                        f"unknown function {_shorten(token.text)!r} "
                        f"(known: {' '.join(_FUNCTIONS)})",
                        token.column,
                    )
                self.take()
                self.enter(token)
                arg, arg_approx = self.expr()
                self.expect(")")
                self.depth -= 1
                approx = _f_func(token.text, arg_approx, token.column)
                if token.text == "exp":
                    try:
                        _check_exp_of_log(arg, approximate)
                    except ExpressionError as err:
                        raise ExpressionError(err.message, token.column) from None
                return func(arg), approx
            if token.text == "pi":
                return sp.pi, math.pi
            if token.text in _FUNCTIONS:
                raise ExpressionError(f"function {token.text!r} needs '(' argument ')'",
                                      token.column)
            if token.text.lower() in _NOT_NUMBERS:
                raise ExpressionError(f"{token.text!r} is not allowed: values must be finite "
                                      "numbers", token.column)
            value = self.resolve(token.text)
            try:
                return value, approximate(value)
            except ExpressionError as err:
                raise ExpressionError(f"parameter {token.text!r}: {err.message}",
                                      token.column) from None
        if token.kind == "op" and token.text == "(":
            self.enter(token)
            value = self.expr()
            self.expect(")")
            self.depth -= 1
            return value
        shown = _shorten(token.text) or "end of expression"
        raise ExpressionError(f"expected a number, name or '(', found {shown!r}", token.column)


def parse_expression(text: str, resolve: Callable[[str], sp.Expr]) -> sp.Expr:
    """Parse arithmetic ``text`` into a sympy expression.

    ``resolve`` turns a parameter name into its sympy value (a symbol, a number
    or an expression); it may raise :class:`ExpressionError`.

    Raises :class:`ExpressionError` (a :class:`~ve_circuits.errors.VeCircuitsError`
    and ``ValueError``, with the 0-based ``column``) for text that is not
    arithmetic or breaks a limit of :data:`LIMITS` - see ``docs/errors.md``.

    Examples
    --------
    >>> import sympy as sp
    >>> parse_expression("k*k0/(k+k0)", sp.Symbol)
    k*k0/(k + k0)
    >>> parse_expression("2**3 - 1k", sp.Symbol)
    -992
    >>> parse_expression("__import__('os')", sp.Symbol)
    Traceback (most recent call last):
    ...
    ve_circuits.netlist.expr.ExpressionError: unexpected character "'" in expression
    >>> parse_expression("10**10**10", sp.Symbol)
    Traceback (most recent call last):
    ...
    ve_circuits.netlist.expr.ExpressionError: exponent 1e+10 is too large (the limit is 1000)
    """
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression is {len(text)} characters long "
                              f"(the limit is {_MAX_LENGTH})", 0)
    try:
        return _Parser(text, resolve).parse()
    except RecursionError:
        # Belt and braces: the depth limit should make this unreachable.
        raise ExpressionError("expression nested too deeply", 0) from None
