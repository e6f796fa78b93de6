"""Text, LaTeX and JSON renderings of analysis results (no computation here)."""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ve_circuits.analysis.laplace import TransferFunction
from ve_circuits.analysis.statespace import StateSpace, s

__all__ = ["poly_str", "state_space_json", "state_space_text", "tf_json", "tf_text"]


def poly_str(poly: sp.Expr | Sequence[sp.Expr], *, latex: bool = False) -> str:
    """A polynomial in ``s`` in descending powers (an expression, or its
    coefficients highest power first).  The plain form is sympy-parsable.

    >>> k, m, c = sp.symbols("k m c")
    >>> poly_str(m*s**2 + c*s + k + k*s**2)
    '(k + m)*s**2 + c*s + k'
    >>> poly_str([m, 0, k])
    'm*s**2 + k'
    """
    if isinstance(poly, sp.Basic):
        p = sp.Poly(poly, s)
        coeffs = [sp.factor(c) for c in p.all_coeffs()]
    else:
        coeffs = list(poly)
    top = len(coeffs) - 1
    terms = []
    for power, coef in ((top - i, c) for i, c in enumerate(coeffs)):
        if coef == 0:
            continue
        if latex:
            c = sp.latex(coef)
            if isinstance(coef, sp.Add) and power:
                c = rf"\left({c}\right)"
            sv = "" if power == 0 else ("s" if power == 1 else f"s^{{{power}}}")
            if coef == 1 and power:
                c = ""
            elif coef == -1 and power:
                c = "-"
            terms.append(f"{c} {sv}".strip() if sv else c)
            continue
        c = str(coef)
        if isinstance(coef, sp.Add) and power:
            c = f"({c})"
        sv = "" if power == 0 else ("s" if power == 1 else f"s**{power}")
        if not sv:
            terms.append(c)
        elif coef == 1:
            terms.append(sv)
        elif coef == -1:
            terms.append(f"-{sv}")
        else:
            terms.append(f"{c}*{sv}")
    if not terms:
        return "0"
    out = terms[0]
    for term in terms[1:]:
        out += f" - {term[1:]}" if term.startswith("-") else f" + {term}"
    return out


def _matrix_text(name: str, mat: sp.Matrix, rows: tuple[str, ...] | None = None) -> str:
    if mat.shape[0] == 0 or mat.shape[1] == 0:
        return f"{name} = [] ({mat.shape[0]}x{mat.shape[1]})"
    cells = [[str(x) for x in mat.row(i)] for i in range(mat.shape[0])]
    widths = [max(len(cells[i][j]) for i in range(len(cells))) for j in range(mat.shape[1])]
    lines = [f"{name} ="]
    for i, row in enumerate(cells):
        label = f"   {rows[i]}" if rows else ""
        lines.append("  [ " + "  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True))
                     + " ]" + label)
    return "\n".join(lines)


def state_space_text(ss: StateSpace) -> str:
    """A readable block: states with meaning, inputs, outputs, A B C D."""
    lines = [f"order {ss.order}: " + (", ".join(ss.states) or "no states")]
    for name, meaning in zip(ss.states, ss.state_definitions, strict=True):
        lines.append(f"  {name}: {meaning}")
    lines.append("inputs: " + (", ".join(ss.inputs) or "none"))
    lines.append("outputs: " + ", ".join(ss.outputs))
    lines.append(_matrix_text("A", sp.Matrix(ss.A), ss.states))
    lines.append(_matrix_text("B", sp.Matrix(ss.B), ss.states))
    lines.append(_matrix_text("C", sp.Matrix(ss.C), ss.outputs))
    lines.append(_matrix_text("D", sp.Matrix(ss.D), ss.outputs))
    for k, Dk in enumerate(ss.D_derivatives, start=1):
        what = "u'" if k == 1 else f"u^({k})"
        lines.append(_matrix_text(f"D{k} (coefficient of {what}: improper D(s))", sp.Matrix(Dk),
                                  ss.outputs))
    return "\n".join(lines)


def state_space_latex(ss: StateSpace) -> str:
    return "\n".join([
        r"\dot{\mathbf{x}} = \mathbf{A}\mathbf{x} + \mathbf{B}\mathbf{u},\quad "
        r"\mathbf{y} = \mathbf{C}\mathbf{x} + \mathbf{D}\mathbf{u}",
        rf"\mathbf{{A}} = {sp.latex(sp.Matrix(ss.A))}",
        rf"\mathbf{{B}} = {sp.latex(sp.Matrix(ss.B))}",
        rf"\mathbf{{C}} = {sp.latex(sp.Matrix(ss.C))}",
        rf"\mathbf{{D}} = {sp.latex(sp.Matrix(ss.D))}",
    ])


def state_space_json(ss: StateSpace) -> dict:
    """The ``--json`` object: names and matrices as lists of sympy-parsable strings."""

    def rows(mat: sp.ImmutableMatrix) -> list[list[str]]:
        return [[sp.sstr(x) for x in mat.row(i)] for i in range(mat.shape[0])]

    out = {
        "states": list(ss.states),
        "state_definitions": list(ss.state_definitions),
        "inputs": list(ss.inputs),
        "outputs": list(ss.outputs),
        "A": rows(ss.A),
        "B": rows(ss.B),
        "C": rows(ss.C),
        "D": rows(ss.D),
        "proper": ss.is_proper,
    }
    if ss.D_derivatives:
        out["D_derivatives"] = [rows(d) for d in ss.D_derivatives]
    return out


def tf_text(tf: TransferFunction) -> str:
    return f"{tf.output}/{tf.input} = ({poly_str(tf.num_coeffs)}) / ({poly_str(tf.den_coeffs)})"


def tf_latex(tf: TransferFunction) -> str:
    num = poly_str(tf.num_coeffs, latex=True)
    den = poly_str(tf.den_coeffs, latex=True)
    return rf"\frac{{{tf.output}}}{{{tf.input}}}(s) = \frac{{{num}}}{{{den}}}"


def tf_json(tf: TransferFunction) -> dict:
    return {"from": tf.input, "to": tf.output, "num": poly_str(tf.num_coeffs),
            "den": poly_str(tf.den_coeffs), "parameters": [str(p) for p in tf.parameters],
            "proper": tf.is_proper}
