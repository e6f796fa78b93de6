"""Every row of the errata table, checked two ways.

1. Against the paper's own first-principles relations, solved here in the
   Laplace domain (zero initial state): Kelvin ``k u1 = k0 u2 + c0 u2'``,
   ``k u1 = F - m u''``, ``u = u1 + u2``; Maxwell ``F - m u'' = k u + F0``,
   ``u' = F0'/k0 + F0/c0``.  A corrected equation must hold identically; a
   printed one marked as an erratum must not (and one marked right must).
2. Against the netlists, through the package's exact transfer functions.

The written-out texts are parsed back and compared with the sympy forms, so the
table a reader sees is the one checked.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import sympy as sp

from ve_circuits.analysis.errata import ERRATA, as_text, errata_table
from ve_circuits.analysis.laplace import transfer_function
from ve_circuits.netlist.parser import read_netlist

NETS = Path(__file__).resolve().parents[2] / "netlists"
s = sp.Symbol("s")
m, k, c0, k0 = sp.symbols("m k c0 k0", positive=True)
U, U1, U2, UF0, UF = sp.symbols("U U1 U2 UF0 UF")
HAT = {"u": U, "u1": U1, "u2": U2, "F0": UF0, "F": UF}


def _kelvin() -> dict:
    sol = sp.solve([sp.Eq(k * U1, k0 * U2 + c0 * s * U2), sp.Eq(k * U1, UF - m * s**2 * U),
                    sp.Eq(U, U1 + U2)], [U, U1, U2], dict=True)[0]
    return {**sol, UF0: 0}


def _maxwell() -> dict:
    sol = sp.solve([sp.Eq(UF - m * s**2 * U, k * U + UF0),
                    sp.Eq(s * U, s * UF0 / k0 + UF0 / c0)], [U, UF0], dict=True)[0]
    # u2: the spring k0's stretch (F0 / k0), u1: the dashpot's (u - u2)
    return {**sol, U2: sol[UF0] / k0, U1: sol[U] - sol[UF0] / k0}


MODELS = {"Kelvin": _kelvin(), "Maxwell": _maxwell()}


def _laplace(expr):
    """A linear combination of u(t), u'(t), ... -> the same in U, s U, ... (zero start)."""
    expr = sp.sympify(expr)
    expr = expr.replace(lambda e: isinstance(e, sp.Derivative),
                        lambda e: s**e.derivative_count * HAT[e.expr.func.__name__])
    return expr.replace(lambda e: isinstance(e, sp.core.function.AppliedUndef),
                        lambda e: HAT[e.func.__name__])


def _residual(eq, model: dict, limit) -> sp.Expr:
    res = _laplace(eq.lhs - eq.rhs).subs(model) / UF
    res = sp.cancel(sp.together(res))
    if limit is not None:
        symbol, value = limit
        res = sp.limit(res, symbol, value) if value is sp.oo else sp.cancel(res.subs(symbol, value))
    return sp.simplify(res)


def _state_form_tf(form) -> sp.Expr:
    """First state over F for y' = A y + f(F, F'), from rest."""
    _names, A, f = form
    b = sp.Matrix([_laplace(x) / UF for x in f])
    y = (s * sp.eye(3) - A).LUsolve(b)
    return sp.cancel(y[0])


EQ_ROWS = [r for r in ERRATA if not isinstance(r.printed, tuple)]
FORM_ROWS = [r for r in ERRATA if isinstance(r.printed, tuple)]


@pytest.mark.parametrize("row", EQ_ROWS, ids=lambda r: r.key)
def test_equation_rows_against_first_principles(row):
    model = MODELS[row.model]
    assert _residual(row.corrected, model, row.limit) == 0, row.corrected_text
    printed = _residual(row.printed, model, row.limit)
    if row.ok:
        assert printed == 0 and row.printed == row.corrected
    else:
        assert printed != 0, f"{row.key} is marked as an erratum but the printed form holds"


@pytest.mark.parametrize("row", FORM_ROWS, ids=lambda r: r.key)
def test_state_form_rows(row):
    model = MODELS[row.model]
    names, _, _ = row.corrected
    first = {"u2": U2, "u": U}[names[0]]
    assert sp.cancel(_state_form_tf(row.corrected) - model[first] / UF) == 0
    if not row.ok:  # the Maxwell form: right matrices, the state misnamed u2
        pnames, _, _ = row.printed
        assert sp.cancel(_state_form_tf(row.printed)
                         - model[{"u2": U2, "u": U}[pnames[0]]] / UF) != 0


def _parse(text: str):
    """'m*u'' + k*u = F' -> sympy, primes as derivative symbols d2_u."""
    def prime(match):
        return f"d{len(match.group(2))}_{match.group(1)}"

    lhs, rhs = text.split(" = ")
    names = {n: sp.Symbol(n) for n in ("m", "k", "c0", "k0")}
    out = []
    for side in (lhs, rhs):
        side = re.sub(r"\b(u2|u1|u|F0|F)('+)", prime, side)
        out.append(sp.sympify(side, locals={**names, **{n: sp.Symbol(n) for n in HAT}}))
    return sp.expand(out[0] - out[1])


def _as_symbols(expr):
    expr = expr.replace(lambda e: isinstance(e, sp.Derivative),
                        lambda e: sp.Symbol(f"d{e.derivative_count}_{e.expr.func.__name__}"))
    expr = expr.replace(lambda e: isinstance(e, sp.core.function.AppliedUndef),
                        lambda e: sp.Symbol(e.func.__name__))
    plain = {sym: sp.Symbol(sym.name) for sym in expr.free_symbols}
    return sp.expand(expr.subs(plain))


@pytest.mark.parametrize("row", EQ_ROWS, ids=lambda r: r.key)
def test_texts_say_what_is_checked(row):
    for text, eq in ((row.printed_text, row.printed), (row.corrected_text, row.corrected)):
        assert sp.simplify(_parse(text) - _as_symbols(eq.lhs - eq.rhs)) == 0, text


def test_the_issues_errata_are_all_there():
    keys = {r.key: r for r in ERRATA}
    kelvin = keys["kelvin-third-order"]  # u2-dot for u2'' and u2-double-dot for u2'''
    assert not kelvin.ok and "u2'' +" in kelvin.printed_text and "u2'''" not in \
        kelvin.printed_text
    assert "u2'''" in kelvin.corrected_text
    maxwell = keys["maxwell-third-order"]  # every order one too low
    assert not maxwell.ok and "u'''" in maxwell.corrected_text
    assert keys["maxwell-k0-infinite"].ok  # m u'' + c0 u' + k u = F, which is right
    assert keys["maxwell-k0-infinite"].corrected_text == "m*u'' + c0*u' + k*u = F"
    table = errata_table()
    assert table.count("\n") == len(ERRATA) + 1 and "**erratum**" in table


def test_corrected_forms_are_the_netlists():
    # Kelvin u2 = x(mid), Maxwell u = x(top): the netlist's exact transfer functions
    sym = {"m": m, "k": k, "c0": c0, "k0": k0}
    for model, net, out, var in (("Kelvin", "kelvin", "x(mid)", U2),
                                 ("Maxwell", "maxwell", "x(top)", U)):
        tf = transfer_function(read_netlist(NETS / f"{net}.net"), "F1", out).expr
        tf = tf.subs({sp.Symbol(n): v for n, v in sym.items()})
        assert sp.cancel(tf - MODELS[model][var] / UF) == 0
    # and the limits, from the netlists
    kel = transfer_function(read_netlist(NETS / "kelvin.net"), "F1", "x(top)").expr
    kel = kel.subs({sp.Symbol(n): v for n, v in sym.items()})
    assert sp.cancel(kel.subs(c0, 0) - 1 / (m * s**2 + k * k0 / (k + k0))) == 0
    mx = transfer_function(read_netlist(NETS / "maxwell.net"), "F1", "x(top)").expr
    mx = mx.subs({sp.Symbol(n): v for n, v in sym.items()})
    assert sp.simplify(sp.limit(mx, k0, sp.oo) - 1 / (m * s**2 + c0 * s + k)) == 0
    assert sp.cancel(mx.subs(c0, 0) - 1 / (m * s**2 + k)) == 0


def test_state_form_text_is_generated_from_the_matrices():
    row = next(r for r in FORM_ROWS if r.key == "maxwell-state-form")
    assert as_text(row.corrected).startswith("y = (u, u', u'')")
    assert "F'" in row.corrected_text
