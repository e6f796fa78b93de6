"""Element values that are plain exact numbers (``fractions.Fraction``), beside sympy's.

:func:`ve_circuits.netlist.parser.parse_plain` reads a netlist whose every value is a
number without importing sympy (0.3-0.6 s of a command's start-up); its values are
``Fraction`` objects, exact like sympy's ``Rational``.  The numeric consumers ask these
helpers, which answer for a plain number at once and hand anything else to sympy.

>>> from fractions import Fraction
>>> is_plain(Fraction(1, 4)), value_text(Fraction(1, 4)), value_is_zero(Fraction(0))
(True, '1/4', True)
"""

from __future__ import annotations

from fractions import Fraction

__all__ = ["is_plain", "value_float", "value_is_zero", "value_text"]

_PLAIN = (Fraction, int)
_LONG = 24  # longer numbers are written as decimals by the expression printer


def is_plain(value: object) -> bool:
    """Whether ``value`` is a plain exact number (a ``Fraction`` or an ``int``, not a bool).

    >>> is_plain(3), is_plain(True), is_plain(0.5)
    (True, False, False)
    """
    return type(value) in _PLAIN


def value_float(value: object) -> float:
    """The float of an element value (plain, or a sympy number).

    >>> value_float(Fraction(1, 8))
    0.125
    """
    if is_plain(value):
        return float(value)
    import sympy as sp

    return float(sp.sympify(value))


def value_is_zero(value: object) -> bool:
    """Whether an element value is exactly zero (sympy's ``is_zero is True``).

    >>> value_is_zero(Fraction(0)), value_is_zero(Fraction(1, 3))
    (True, False)
    """
    if is_plain(value):
        return value == 0
    import sympy as sp

    return sp.sympify(value).is_zero is True


def value_text(value: object) -> str:
    """An element value as the state definitions write it (``expr_text``), in
    parentheses unless it is a single atom (a number or a symbol).

    >>> value_text(Fraction(5, 2)), value_text(Fraction(-3))
    ('5/2', '-3')
    """
    if is_plain(value) and len(text := str(value)) <= _LONG:
        return text  # what sympy's printer writes for a short Rational or Integer
    import sympy as sp

    from ve_circuits.netlist.expr import expr_text

    expr = sp.sympify(value)
    text = expr_text(expr)
    return text if expr.is_Atom else f"({text})"
