"""Numeric evaluation of the card fit's symbolic state-space matrices.

:class:`ve_circuits.wells.fit.PeriodicModel` evaluates ``A, B, C, D, D1`` (sympy
matrices in the free parameters) hundreds of times per fit.  ``sympy.lambdify``
would print them as Python source and compile it, which costs a ``fit`` process
~0.1-0.2 s (printing, and the import of ``sympy.codegen`` and
``sympy.tensor``).  Here each entry becomes a tree of small closures over the
grammar a netlist value can hold after the state-space assembly: numbers,
symbols, ``+``, ``*``, powers, ``exp log sin cos`` and ``pi``; anything else
falls back to ``lambdify``.  The closures evaluate on floats or complex
numbers alike (the complex-step derivative of
:meth:`~ve_circuits.wells.fit.PeriodicModel.matrix_derivatives` needs the latter).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Sequence

import sympy as sp

__all__ = ["compile_matrices"]

Node = Callable[[Sequence[complex]], complex]


class _Unsupported(Exception):
    """An expression outside the closure grammar (then ``lambdify``)."""


def _product(parts: list[Node]) -> Node:
    def mul(v: Sequence[complex]) -> complex:
        out = parts[0](v)
        for f in parts[1:]:
            out = out * f(v)
        return out
    return mul


def _sum(parts: list[Node]) -> Node:
    def add(v: Sequence[complex]) -> complex:
        out = parts[0](v)
        for f in parts[1:]:
            out = out + f(v)
        return out
    return add


def _power(base: Node, exponent: sp.Expr, index: dict[sp.Symbol, int]) -> Node:
    if exponent.is_Integer:
        n = int(exponent)
        if n == -1:
            return lambda v: 1.0 / base(v)
        return lambda v: base(v) ** n
    if exponent.is_Number:
        e = float(exponent)
        return lambda v: base(v) ** e
    power = _node(exponent, index)
    return lambda v: base(v) ** power(v)


_FUNCTIONS = {sp.exp: cmath.exp, sp.log: cmath.log, sp.sin: cmath.sin, sp.cos: cmath.cos}
_REAL = {sp.exp: math.exp, sp.log: math.log, sp.sin: math.sin, sp.cos: math.cos}


def _call(fn: type, arg: Node) -> Node:
    complex_fn, real_fn = _FUNCTIONS[fn], _REAL[fn]

    def call(v: Sequence[complex]) -> complex:
        x = arg(v)
        return complex_fn(x) if isinstance(x, complex) else real_fn(x)
    return call


def _node(expr: sp.Expr, index: dict[sp.Symbol, int]) -> Node:
    if expr.is_Number or expr is sp.pi:
        value = float(expr)
        return lambda v: value
    if expr.is_Symbol:
        if expr not in index:
            raise _Unsupported(str(expr))
        i = index[expr]
        return lambda v: v[i]
    if expr.is_Add:
        return _sum([_node(a, index) for a in expr.args])
    if expr.is_Mul:
        return _product([_node(a, index) for a in expr.args])
    if expr.is_Pow:
        return _power(_node(expr.args[0], index), expr.args[1], index)
    if expr.func in _FUNCTIONS and len(expr.args) == 1:
        return _call(expr.func, _node(expr.args[0], index))
    raise _Unsupported(type(expr).__name__)


def compile_matrices(matrices: Sequence[sp.Matrix], symbols: Sequence[sp.Symbol]
                     ) -> Callable[..., list[list[list[complex]]]]:
    """``f(*values)`` -> each matrix as nested lists, the symbols taking ``values``.

    Examples
    --------
    >>> m, k = sp.symbols("m k", positive=True)
    >>> f = compile_matrices([sp.Matrix([[0, 1], [-k / m, sp.exp(-m)]])], [m, k])
    >>> f(2.0, 8.0)[0][1]
    [-4.0, 0.1353352832366127]
    """
    index = {s: i for i, s in enumerate(symbols)}
    try:
        nodes = [[[_node(sp.sympify(e), index) for e in mat.row(r)] for r in range(mat.rows)]
                 for mat in matrices]
    except _Unsupported:
        fn = sp.lambdify(list(symbols), list(matrices), modules="numpy", cse=True)
        return lambda *values: fn(*values)

    def evaluate(*values: complex) -> list[list[list[complex]]]:
        return [[[f(values) for f in row] for row in mat] for mat in nodes]
    return evaluate
