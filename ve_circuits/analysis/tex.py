"""LaTeX spelling shared by every ``--latex`` output: names, prose, derivatives, documents.

What is written here is valid for pdflatex (with ``amsmath``) and for MathJax/KaTeX:
only ``amsmath`` environments that both know (``align*``, ``aligned``, ``matrix``,
``array``), derivatives as ``\\dot{v}_{\\mathrm{top}}`` (the dot over the symbol, not
over its subscript), node and element names upright in a subscript, and prose in text
mode with every special character escaped.  ``tests/analysis/test_latex.py`` compiles every output
with pdflatex.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import sympy as sp

__all__ = ["tex_derivative", "tex_document", "tex_expr", "tex_name", "tex_rows", "tex_text"]

_DOTS = {1: r"\dot", 2: r"\ddot", 3: r"\dddot"}
_CALL = re.compile(r"^([A-Za-z]+)\((.+)\)$")
_TEXT_SPECIALS = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "_": r"\_", "&": r"\&",
                  "#": r"\#", "%": r"\%", "$": r"\$", "^": r"\^{}", "~": r"\~{}",
                  "<": r"\textless{}", ">": r"\textgreater{}", "|": r"\textbar{}",
                  "*": r"$\ast$"}
_TEXT_WORDS = {"->": r"$\to$", "‖": r"$\parallel$", "·": r"$\cdot$", "–": "--", "—": "---",
               "±": r"$\pm$", "×": r"$\times$", "≤": r"$\le$", "≥": r"$\ge$", "Δ": r"$\Delta$",
               "→": r"$\to$", "∞": r"$\infty$", "′": "'"}


def _head(text: str) -> str:
    """The symbol part of a name: one letter as is, a word upright, Greek as Greek."""
    if len(text) == 1:
        return text
    greek = sp.latex(sp.Symbol(text))
    return greek if greek.startswith("\\") else rf"\mathrm{{{text}}}"


def _split(name: str) -> tuple[str, str]:
    """``v(top)`` -> (v, top); ``f_K1`` -> (f, K1); ``c0`` -> (c, 0); ``m`` -> (m, '')."""
    call = _CALL.match(name)
    if call:
        return call.group(1), call.group(2)
    if "_" in name:
        head, tail = name.split("_", 1)
        return head, tail
    letters = re.match(r"^([A-Za-z]+?)(\d+)$", name)
    if letters and len(letters.group(1)) == 1:
        return letters.group(1), letters.group(2)
    return name, ""


def tex_name(name: str, *, derivative: int = 0) -> str:
    """A variable's name in LaTeX, with ``derivative`` time derivatives (or trailing primes).

    >>> tex_name("v(top)'")
    '\\\\dot{v}_{\\\\mathrm{top}}'
    >>> tex_name("f_K1")
    'f_{\\\\mathrm{K1}}'
    >>> tex_name("x(mid)", derivative=3)
    '\\\\dddot{x}_{\\\\mathrm{mid}}'
    >>> tex_name("k0")
    'k_{0}'
    """
    base = name.rstrip("'")
    order = derivative + len(name) - len(base)
    head, tail = _split(base)
    symbol = _head(head)
    sub = "" if not tail else (f"_{{{tail}}}" if tail.isdigit()
                               else f"_{{\\mathrm{{{tail.replace('_', ',')}}}}}")
    if order == 0:
        return symbol + sub
    if order in _DOTS:
        return f"{_DOTS[order]}{{{symbol}}}{sub}"
    return f"{symbol}^{{({order})}}{sub}"


def tex_derivative(name: str, order: int) -> str:
    """``order`` time derivatives of the signal ``name`` (dots up to three, then ``^{(n)}``).

    >>> tex_derivative("F1", 1)
    '\\\\dot{F}_{1}'
    """
    return tex_name(name, derivative=order)


def tex_expr(expr: object) -> str:
    """A sympy expression in LaTeX with every symbol named by :func:`tex_name`.

    >>> k, v = sp.symbols("k0 v(top)'")
    >>> tex_expr(k * v)
    'k_{0} \\\\dot{v}_{\\\\mathrm{top}}'
    """
    expr = sp.sympify(expr)
    names = {sym: tex_name(sym.name) for sym in expr.free_symbols if isinstance(sym, sp.Symbol)}
    return sp.latex(expr, symbol_names=names)


def tex_text(text: str) -> str:
    """Prose for LaTeX text mode, every special character escaped.

    >>> tex_text("f_K1 -> 50% & more")
    'f\\\\_K1 $\\\\to$ 50\\\\% \\\\& more'
    """
    out = []
    i = 0
    while i < len(text):
        pair = text[i:i + 2]
        if pair in _TEXT_WORDS:
            out.append(_TEXT_WORDS[pair])
            i += 2
            continue
        ch = text[i]
        if ch == "'":  # primes (derivatives) as math primes, a run of them together
            run = len(text[i:]) - len(text[i:].lstrip("'"))
            out.append("$" + "'" * run + "$")
            i += run
            continue
        out.append(_TEXT_SPECIALS.get(ch, _TEXT_WORDS.get(ch, ch)))
        i += 1
    return "".join(out)


def tex_document(body: str, *, title: str = "") -> str:
    """A complete pdflatex document around ``body`` (``amsmath``, UTF-8 input).

    >>> tex_document("x").splitlines()[0]
    '\\\\documentclass{article}'
    """
    head = [r"\documentclass{article}", r"\usepackage[utf8]{inputenc}",
            r"\usepackage{amsmath}",
            r"\setlength{\parindent}{0pt}", r"\begin{document}"]
    if title:
        head.append(rf"\section*{{{tex_text(title)}}}")
    return "\n".join([*head, body.rstrip(), r"\end{document}", ""])


def tex_rows(rows: Sequence[tuple[str, str]]) -> str:
    """``lhs = rhs`` rows as one ``align*`` block (valid in pdflatex, MathJax and KaTeX).

    >>> print(tex_rows([("a", "1"), ("b", "2")]))
    \\begin{align*}
    a &= 1 \\\\
    b &= 2
    \\end{align*}
    """
    body = " \\\\\n".join(f"{lhs} &= {rhs}" for lhs, rhs in rows)
    return "\\begin{align*}\n" + body + "\n\\end{align*}"
