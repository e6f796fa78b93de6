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
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

__all__ = ["ExpressionError", "parse_expression", "parse_number", "SCALE_SUFFIXES"]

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

_FUNCTIONS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "log": sp.log,
    "sin": sp.sin,
    "cos": sp.cos,
}

_NUMBER_RE = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NUMBER_WITH_SUFFIX_RE = re.compile(r"^((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)([A-Za-z]*)$")
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class ExpressionError(ValueError):
    """An expression that is not arithmetic; ``column`` is 0-based within the text."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.message = message
        self.column = column


def parse_number(text: str) -> sp.Rational:
    """Parse a number with an optional SPICE scale suffix, exactly.

    Examples
    --------
    >>> parse_number("2.5k")
    2500
    >>> parse_number("1MEG"), parse_number("3m"), parse_number("0.2")
    (1000000, 3/1000, 1/5)
    """
    match = _NUMBER_WITH_SUFFIX_RE.match(text.strip())
    if not match:
        raise ExpressionError(f"malformed number {text!r}", 0)
    mantissa, suffix = match.groups()
    value = sp.Rational(mantissa)
    if suffix:
        scale = SCALE_SUFFIXES.get(suffix.lower())
        if scale is None:
            raise ExpressionError(
                f"malformed number {text!r}: unknown scale suffix {suffix!r} "
                "(known: T G MEG K M U N P F, case-insensitive)",
                len(mantissa),
            )
        value = value * scale
    return sp.Rational(value)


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
        if ch.isdigit() or (ch == "." and i + 1 < len(text) and text[i + 1].isdigit()):
            match = _NUMBER_RE.match(text, i)
            assert match is not None
            end = match.end()
            # A scale suffix is letters glued to the number (2.5k, 1meg).
            suffix = re.compile(r"[A-Za-z]*").match(text, end)
            assert suffix is not None
            end = suffix.end()
            tokens.append(_Token("num", text[i:end], i))
            i = end
            continue
        if ch.isalpha() or ch == "_":
            match = _NAME_RE.match(text, i)
            assert match is not None
            tokens.append(_Token("name", match.group(), i))
            i = match.end()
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
        raise ExpressionError(f"unexpected character {ch!r} in expression{hint}", i)
    tokens.append(_Token("end", "", len(text)))
    return tokens


class _Parser:
    def __init__(self, text: str, resolve: Callable[[str], sp.Expr]) -> None:
        self.tokens = _tokenise(text)
        self.pos = 0
        self.resolve = resolve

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

    def parse(self) -> sp.Expr:
        if self.peek().kind == "end":
            raise ExpressionError("empty expression", 0)
        value = self.expr()
        token = self.peek()
        if token.kind != "end":
            raise ExpressionError(f"unexpected {token.text!r} after expression", token.column)
        return value

    def expr(self) -> sp.Expr:
        value = self.term()
        while self.peek().kind == "op" and self.peek().text in "+-":
            op = self.take().text
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self) -> sp.Expr:
        value = self.unary()
        while self.peek().kind == "op" and self.peek().text in ("*", "/"):
            token = self.take()
            rhs = self.unary()
            if token.text == "/":
                if rhs == 0:
                    raise ExpressionError("division by zero", token.column)
                value = value / rhs
            else:
                value = value * rhs
        return value

    def unary(self) -> sp.Expr:
        token = self.peek()
        if token.kind == "op" and token.text in "+-":
            self.take()
            operand = self.unary()
            return -operand if token.text == "-" else operand
        return self.power()

    def power(self) -> sp.Expr:
        base = self.atom()
        if self.peek().kind == "op" and self.peek().text == "**":
            self.take()
            return base ** self.unary()
        return base

    def atom(self) -> sp.Expr:
        token = self.take()
        if token.kind == "num":
            try:
                return parse_number(token.text)
            except ExpressionError as err:
                raise ExpressionError(err.message, token.column) from None
        if token.kind == "name":
            nxt = self.peek()
            if nxt.kind == "op" and nxt.text == "(":
                func = _FUNCTIONS.get(token.text)
                if func is None:
                    raise ExpressionError(
                        f"unknown function {token.text!r} (known: {' '.join(_FUNCTIONS)})",
                        token.column,
                    )
                self.take()
                arg = self.expr()
                self.expect(")")
                return func(arg)
            if token.text == "pi":
                return sp.pi
            if token.text in _FUNCTIONS:
                raise ExpressionError(f"function {token.text!r} needs '(' argument ')'", token.column)
            return self.resolve(token.text)
        if token.kind == "op" and token.text == "(":
            value = self.expr()
            self.expect(")")
            return value
        shown = token.text or "end of expression"
        raise ExpressionError(f"expected a number, name or '(', found {shown!r}", token.column)


def parse_expression(text: str, resolve: Callable[[str], sp.Expr]) -> sp.Expr:
    """Parse arithmetic ``text`` into a sympy expression.

    ``resolve`` turns a parameter name into its sympy value (a symbol, a number
    or an expression); it may raise :class:`ExpressionError`.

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
    ve_circuits.expr.ExpressionError: unexpected character "'" in expression
    """
    return _Parser(text, resolve).parse()
