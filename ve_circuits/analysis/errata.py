"""The seed paper's printed equations, one row each: as printed, as they should read.

Every equation the paper prints for its Kelvin and Maxwell models is a row of
:data:`ERRATA`, with the printed and the corrected form as sympy equations in
the time functions ``u(t)``, ``u1(t)``, ``u2(t)``, ``F0(t)``, ``F(t)`` (state
forms as matrices).  Rows whose printed form is right say so (``ok``).  The
test suite checks every row against the models' own relations, solved by hand
in the test, and against the netlists (``tests/analysis/test_errata.py``).

>>> [r.key for r in ERRATA if not r.ok]
['kelvin-third-order', 'maxwell-force-balance', 'maxwell-third-order', 'maxwell-state-form']
>>> print(next(r for r in ERRATA if r.key == "kelvin-third-order").corrected_text)
(m*c0/k)*u2''' + (m/k)*(k + k0)*u2'' + c0*u2' + k0*u2 = F
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["ERRATA", "Erratum", "as_text", "errata_table"]

t = sp.Symbol("t", real=True)
m, k, c0, k0 = sp.symbols("m k c0 k0", positive=True)
u, u1, u2, F0, F = (sp.Function(n)(t) for n in ("u", "u1", "u2", "F0", "F"))


def _d(f, n: int = 1):
    return f.diff(t, n)


@dataclass(frozen=True)
class Erratum:
    """One printed equation of the paper.

    ``printed``/``corrected`` are ``sympy.Eq`` (or, for a state form, a tuple
    ``(state names, A, f)`` with ``f`` in ``F`` and ``F'``); ``limit`` is the
    special case the row is about, ``(symbol, value)``, or ``None``.
    """

    key: str
    model: str
    where: str
    printed: object
    corrected: object
    ok: bool
    note: str
    limit: tuple[sp.Symbol, object] | None = None
    #: the equations as written out (plain text, primes for derivatives, the
    #: paper's term order); the test suite parses them back and compares with
    #: ``printed``/``corrected``.  Empty: written from the sympy form.
    printed_as: str = ""
    corrected_as: str = ""

    @property
    def printed_text(self) -> str:
        return self.printed_as or as_text(self.printed)

    @property
    def corrected_text(self) -> str:
        return self.corrected_as or self.printed_as or as_text(self.corrected)


def _term(coeff, name: str, order: int) -> str:
    var = name + "'" * order
    if coeff == 1:
        return var
    text = sp.sstr(coeff)
    return (
        f"({text})*{var}"
        if any(ch in text for ch in "+-/* ") and not text.isalnum()
        else f"{text}*{var}"
    )


def _side(expr) -> str:
    """A linear combination of functions and derivatives, highest order first."""
    expr = sp.expand(expr)
    pieces = []
    atoms = sorted(
        expr.atoms(sp.Derivative) | {a for a in expr.atoms(sp.Function) if a.args == (t,)},
        key=lambda a: (-(a.derivative_count if isinstance(a, sp.Derivative) else 0), str(a)),
    )
    seen = set()
    for atom in atoms:
        base = atom.expr if isinstance(atom, sp.Derivative) else atom
        order = atom.derivative_count if isinstance(atom, sp.Derivative) else 0
        coeff = sp.factor(expr.coeff(atom))
        if coeff == 0 or (base, order) in seen:
            continue
        seen.add((base, order))
        pieces.append(_term(coeff, base.func.__name__, order))
    return " + ".join(pieces).replace("+ -", "- ") or "0"


def as_text(item) -> str:
    """A row's equation in plain text with primes for derivatives."""
    if isinstance(item, tuple):
        names, A, f = item
        rows = "; ".join(", ".join(sp.sstr(x) for x in A.row(i)) for i in range(A.rows))
        forcing = ", ".join(_side(x) for x in f)
        return f"y = ({', '.join(names)}), y' = A y + f, A = [{rows}], f = ({forcing})"
    return f"{_side(item.lhs)} = {_side(item.rhs)}"


_KELVIN_A = sp.Matrix([[0, 1, 0], [0, 0, 1], [-k * k0 / (m * c0), -k / m, -(k + k0) / c0]])
_MAXWELL_A = sp.Matrix([[0, 1, 0], [0, 0, 1], [-k * k0 / (m * c0), -(k + k0) / m, -k0 / c0]])

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        "kelvin-unit",
        "Kelvin",
        "force in the Kelvin unit",
        sp.Eq(k * u1, k0 * u2 + c0 * _d(u2)),
        sp.Eq(k * u1, k0 * u2 + c0 * _d(u2)),
        True,
        "spring k carries the force of the Kelvin unit (series)",
        printed_as="k*u1 = k0*u2 + c0*u2'",
    ),
    Erratum(
        "kelvin-mass",
        "Kelvin",
        "force balance of the mass",
        sp.Eq(k * u1, F - m * _d(u, 2)),
        sp.Eq(k * u1, F - m * _d(u, 2)),
        True,
        "",
        printed_as="k*u1 = F - m*u''",
    ),
    Erratum(
        "kelvin-third-order",
        "Kelvin",
        "third-order equation for u2",
        sp.Eq(m * c0 / k * _d(u2, 2) + m / k * (k + k0) * _d(u2) + c0 * _d(u2) + k0 * u2, F),
        sp.Eq(m * c0 / k * _d(u2, 3) + m / k * (k + k0) * _d(u2, 2) + c0 * _d(u2) + k0 * u2, F),
        False,
        "printed u2-double-dot for u2''' and u2-dot for u2''",
        printed_as="(m*c0/k)*u2'' + (m/k)*(k + k0)*u2' + c0*u2' + k0*u2 = F",
        corrected_as="(m*c0/k)*u2''' + (m/k)*(k + k0)*u2'' + c0*u2' + k0*u2 = F",
    ),
    Erratum(
        "kelvin-c0-zero",
        "Kelvin",
        "c0 = 0: two springs in series",
        sp.Eq(m * _d(u, 2) + k * k0 / (k + k0) * u, F),
        sp.Eq(m * _d(u, 2) + k * k0 / (k + k0) * u, F),
        True,
        "",
        (c0, 0),
        printed_as="m*u'' + k*k0/(k + k0)*u = F",
    ),
    Erratum(
        "kelvin-c0-zero-u",
        "Kelvin",
        "c0 = 0: u in terms of u2",
        sp.Eq(u, (k + k0) / k * u2),
        sp.Eq(u, (k + k0) / k * u2),
        True,
        "",
        (c0, 0),
        printed_as="u = (k + k0)/k*u2",
    ),
    Erratum(
        "kelvin-k-infinite",
        "Kelvin",
        "k -> oo: mass-spring-dashpot",
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k0 * u, F),
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k0 * u, F),
        True,
        "",
        (k, sp.oo),
        printed_as="m*u'' + c0*u' + k0*u = F",
    ),
    Erratum(
        "kelvin-state-form",
        "Kelvin",
        "state form, y = (u2, u2', u2'')",
        (("u2", "u2'", "u2''"), _KELVIN_A, (0, 0, k * F / (m * c0))),
        (("u2", "u2'", "u2''"), _KELVIN_A, (0, 0, k * F / (m * c0))),
        True,
        "although the third-order equation above it is misprinted",
    ),
    Erratum(
        "maxwell-force-balance",
        "Maxwell",
        "force balance of the mass",
        sp.Eq(F - m * u, k * _d(u, 2) + F0),
        sp.Eq(F - m * _d(u, 2), k * u + F0),
        False,
        "printed F - m u = k u'' + F0: the derivative on the wrong side",
        printed_as="F - m*u = k*u'' + F0",
        corrected_as="F - m*u'' = k*u + F0",
    ),
    Erratum(
        "maxwell-arm",
        "Maxwell",
        "the Maxwell arm (k0 in series with c0)",
        sp.Eq(_d(u), _d(F0) / k0 + F0 / c0),
        sp.Eq(_d(u), _d(F0) / k0 + F0 / c0),
        True,
        "",
        printed_as="u' = F0'/k0 + F0/c0",
    ),
    Erratum(
        "maxwell-third-order",
        "Maxwell",
        "third-order equation",
        sp.Eq(
            m / k0 * _d(u2, 2) + m / c0 * _d(u2) + (k + k0) / k0 * u2 + k / c0 * u,
            _d(F) / k0 + F / c0,
        ),
        sp.Eq(
            m / k0 * _d(u, 3) + m / c0 * _d(u, 2) + (k + k0) / k0 * _d(u) + k / c0 * u,
            _d(F) / k0 + F / c0,
        ),
        False,
        "every derivative order printed one too low, and in u2 where it is u",
        printed_as="(m/k0)*u2'' + (m/c0)*u2' + (k + k0)/k0*u2 + (k/c0)*u = F'/k0 + F/c0",
        corrected_as="(m/k0)*u''' + (m/c0)*u'' + (k + k0)/k0*u' + (k/c0)*u = F'/k0 + F/c0",
    ),
    Erratum(
        "maxwell-c0-zero",
        "Maxwell",
        "c0 = 0: no dashpot force, F0 = 0",
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k * u, F),
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k * u, F),
        True,
        "holds, but only because its c0 u' term is zero here: it reads m u'' + k u = F; the "
        "paper prints the k0 -> oo equation for this case too",
        (c0, 0),
        printed_as="m*u'' + c0*u' + k*u = F",
    ),
    Erratum(
        "maxwell-k0-infinite",
        "Maxwell",
        "k0 -> oo: the arm is the dashpot alone",
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k * u, F),
        sp.Eq(m * _d(u, 2) + c0 * _d(u) + k * u, F),
        True,
        "",
        (k0, sp.oo),
        printed_as="m*u'' + c0*u' + k*u = F",
    ),
    Erratum(
        "maxwell-state-form",
        "Maxwell",
        "state form",
        (("u2", "u2'", "u2''"), _MAXWELL_A, (0, 0, _d(F) / m + k0 * F / (m * c0))),
        (("u", "u'", "u''"), _MAXWELL_A, (0, 0, _d(F) / m + k0 * F / (m * c0))),
        False,
        "A and f are right, but the state is (u, u', u''), not u2, the equation reads "
        "y' = A y + f (printed y = A y + f), and f needs F' (dropping it is another model)",
    ),
)


def errata_table() -> str:
    """The rows as a Markdown table (model, equation, printed, corrected, verdict)."""
    lines = ["| model | equation | printed | should read | |", "|---|---|---|---|---|"]
    for r in ERRATA:
        verdict = "right" if r.ok else f"**erratum**: {r.note}"
        if r.ok and r.note:
            verdict += f" ({r.note})"
        corrected = "" if r.ok else f"`{r.corrected_text}`"
        lines.append(f"| {r.model} | {r.where} | `{r.printed_text}` | {corrected} | {verdict} |")
    return "\n".join(lines)
