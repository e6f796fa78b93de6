"""Text, LaTeX and JSON renderings of analysis results (no computation here)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from ve_circuits.analysis.laplace import NumericFactors, TransferFunction
from ve_circuits.analysis.statespace import StateSpace, s

__all__ = ["factored_text", "numeric_state_space_text", "poly_str", "state_space_json",
           "state_space_text", "tf_json", "tf_text"]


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


def factored_text(f: NumericFactors) -> str:
    """The factored form of a numeric transfer function, normalised by its DC gain.

    >>> import numpy as np
    >>> f = NumericFactors("F1", "x(a)", np.array([-1 - 1j, -1 + 1j]), np.zeros(0), 0.5, 2,
    ...                    "dense")
    >>> factored_text(f).split(" (")[0]
    'x(a)/F1 = 0.5 / prod(1 - s/p_i)'
    """
    nz = "?" if f.zeros is None else str(f.zeros.size)
    where = (f"factored form: {f.poles.size} poles, {nz} zeros from the {f.order}-state "
             "realisation; exact coefficients: --expand")
    if not np.isfinite(f.dc_gain):
        return f"{f.output}/{f.input} = k * prod(s - z_i) / prod(s - p_i) ({where})"
    num = "1" if f.zeros is not None and f.zeros.size == 0 else "prod(1 - s/z_i)"
    gain = f"{f.dc_gain:.12g}"
    body = f"{gain} / prod(1 - s/p_i)" if num == "1" else f"{gain} * {num} / prod(1 - s/p_i)"
    return f"{f.output}/{f.input} = {body} ({where})"


def numeric_state_space_text(ss, *, precision: int = 12) -> str:
    """A numeric state space as sparse equations, numbers printed as numbers.

    One line per state (``d v(n1)/dt = -0.5*v(n1) - f(K1) + F1``) and per
    output; only the nonzero entries, so the text grows with the number of
    couplings, not with ``n^2``.  ``ss`` is a
    :class:`~ve_circuits.analysis.statespace.NumericStateSpace`.

    >>> from ve_circuits.analysis.statespace import numeric_state_space
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> nss = numeric_state_space(parse_netlist("M1 a 2\\nK1 a 0 4\\nF1 a 0 1"), outputs=["x(a)"])
    >>> print(numeric_state_space_text(nss).splitlines()[-3:])
    ['  d v(a)/dt = -0.5*f(K1) + 0.5*F1', '  d f(K1)/dt = 4*v(a)', '  x(a) = 0.25*f(K1)']
    """
    names = (*ss.states, *ss.inputs)
    lines = [f"order {len(ss.states)}: " + (", ".join(ss.states) or "no states")]
    for name, meaning in zip(ss.states, ss.state_definitions, strict=True):
        lines.append(f"  {name}: {meaning}")
    lines.append("inputs: " + (", ".join(ss.inputs) or "none"))
    lines.append("outputs: " + ", ".join(ss.outputs))
    n_nz = int(np.count_nonzero(ss.A))
    lines.append(f"equations ({len(ss.states)} states, {n_nz} nonzero entries of A):")
    AB = np.hstack((ss.A, ss.B))
    for i, name in enumerate(ss.states):
        lines.append(f"  d {name}/dt = {_linear(AB[i], names, precision)}")
    CD = np.hstack((ss.C, ss.D))
    for i, name in enumerate(ss.outputs):
        extra = ""
        for k, Dk in enumerate(ss.D_derivatives, start=1):
            if np.any(Dk[i]):
                what = "'" if k == 1 else f"^({k})"
                extra += " + " + _linear(Dk[i], tuple(f"{u}{what}" for u in ss.inputs), precision)
        lines.append(f"  {name} = {_linear(CD[i], names, precision)}{extra}")
    return "\n".join(lines)


def _linear(row: np.ndarray, names: tuple[str, ...], precision: int) -> str:
    terms = []
    for j in np.flatnonzero(row):
        v = float(row[j])
        mag = f"{abs(v):.{precision}g}"
        body = names[j] if mag == "1" else f"{mag}*{names[j]}"
        terms.append(("- " if v < 0 else "+ ") + body)
    if not terms:
        return "0"
    first = terms[0]
    return " ".join([first[2:] if first.startswith("+") else "-" + first[2:], *terms[1:]])
