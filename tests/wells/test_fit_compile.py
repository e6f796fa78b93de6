"""The card fit's matrix evaluator against sympy's own evaluation (``evalf``)."""

from __future__ import annotations

import cmath

import pytest
import sympy as sp

from ve_circuits.wells.fit_compile import compile_matrices

m, k, c = sp.symbols("m k c", positive=True)
EXPRS = [0, 1, -k / m, c * k**2 / (k + m) ** 2, sp.sqrt(k / m), sp.exp(-c / m) + sp.log(k),
         sp.sin(k) * sp.cos(m) - sp.pi * c, k ** sp.Rational(3, 2) / (1 + c), m**c,
         sp.Rational(1, 3) * k - 2.5 * m]


@pytest.mark.parametrize("values", [(1.0, 4.0, 0.2), (3.0, 0.5, 7.0)])
def test_compiled_entries_equal_evalf(values):
    mat = sp.Matrix(2, 5, EXPRS)
    f = compile_matrices([mat, sp.Matrix([[k]])], [m, k, c])
    out = f(*values)
    subs = dict(zip((m, k, c), values, strict=True))
    for r in range(2):
        for j in range(5):
            assert out[0][r][j] == pytest.approx(float(mat[r, j].evalf(30, subs=subs)), rel=1e-14)
    assert out[1] == [[values[1]]]


def test_complex_arguments_give_the_complex_step():
    f = compile_matrices([sp.Matrix([[sp.exp(-c / m) * k**2]])], [m, k, c])
    h = 1e-20
    value = f(2.0, 3.0 + 1j * h, 0.5)[0][0][0]
    assert value.imag / h == pytest.approx(2 * 3.0 * cmath.exp(-0.25).real, rel=1e-14)


def test_an_expression_outside_the_grammar_falls_back_to_lambdify():
    f = compile_matrices([sp.Matrix([[sp.Abs(k - m)]])], [m, k])  # Abs: not a netlist function
    assert float(f(3.0, 1.0)[0][0][0]) == 2.0
