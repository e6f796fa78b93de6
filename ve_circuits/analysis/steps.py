"""The derivation of the state space, step by step, as a teacher writes it out.

:func:`derive` goes the way the normal-tree method does by hand:

1. the graph: every element is a branch between two nodes (a mass between its
   node and the frame, because its inertia is referred to the frame);
2. the normal tree (across sources, masses, dashpots, springs in that order)
   and, for each energy store, why it is a state or not: a mass in the tree
   has a free velocity (state), a spring in a link a free force (state); a mass
   in a link or a spring in the tree is fixed by the others (dependent);
3. the element laws, ``f = m v'``, ``f' = k v``, ``f = c v``, the sources;
4. the node force balances (KCL): at every node the forces the elements take
   from it sum to zero;
5. the loop compatibilities (KVL): the velocity across every link is the sum
   of the tree velocities round its loop;
6. the elimination: all branch variables but the states solved from 3-5;
7. for each chosen output, the input-output differential equation (the paper's
   third-order forms, divided so the input stands alone) and the
   transformation ``(y, y', y'') = T x + G u`` to the paper's state variables;
8. the result ``x' = A x + B u``, ``y = C x + D u``: what ``ss`` prints, last.

Signs: a branch ``a -> b`` has across ``v = v(a) - v(b)`` and carries ``f``; at
node ``a`` it takes ``f``, at node ``b`` it gives it back.  A spring's ``f`` is
``k (x(a) - x(b))``, positive in compression; a force source ``F1 a 0 W``
pushes node ``a`` by ``+W`` (its branch variable is ``-W``).  These are the
conventions of :mod:`ve_circuits.analysis.statespace`.

Step 6 is done here, independently of the assembly, by sympy's linear solver;
the test suite substitutes the solution back into every equation and compares
the result with :func:`~ve_circuits.analysis.statespace.state_space`.  Networks
with dependent stores or displacement sources (where the assembly shifts the
states by input derivatives) get steps 1-5 and the assembly's matrices, with a
note saying so.

>>> from ve_circuits.netlist.parser import parse_netlist
>>> d = derive(parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 1"),
...            outputs=["x(a)"])
>>> d.A
Matrix([
[0, -1/m],
[k,    0]])
>>> d.independent
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from ve_circuits.analysis.laplace import transfer_function
from ve_circuits.analysis.statespace import StateSpace, state_space
from ve_circuits.analysis.tex import tex_derivative, tex_document, tex_expr, tex_rows, tex_text
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.expr import expr_text
from ve_circuits.netlist.parser import FRAME, Element, Netlist
from ve_circuits.netlist.topology import normal_tree

__all__ = ["Derivation", "IOEquation", "Step", "derive", "io_equation"]

t = sp.Symbol("t", real=True)


def _eq(lhs: sp.Expr, rhs: sp.Expr) -> sp.Eq:
    """An equation kept as written (``v = v`` stays an equation, not ``True``)."""
    return sp.Eq(lhs, rhs, evaluate=False)


@dataclass(frozen=True)
class Step:
    """One step: a heading, lines of explanation and the equations it states."""

    title: str
    lines: tuple[str, ...]
    equations: tuple[sp.Eq, ...] = ()
    #: how the equations read in plain text, when sympy's own printing would not
    #: do (derivatives as primes, highest order first); empty: printed by sympy.
    plain: tuple[str, ...] = ()
    #: the prose in LaTeX and notebooks when it differs from ``lines`` (``None``: the same)
    tex_lines: tuple[str, ...] | None = None
    #: LaTeX rows ``(lhs, rhs)`` shown after the equations (matrices, written-out equations)
    tex: tuple[tuple[str, str], ...] = ()

    def tex_rows(self) -> list[tuple[str, str]]:
        """Every equation of the step as a LaTeX ``(lhs, rhs)`` row."""
        return [(_tex(eq.lhs), _tex(eq.rhs)) for eq in self.equations] + list(self.tex)


@dataclass(frozen=True)
class IOEquation:
    """``sum a_i y^(i) = sum b_j u^(j)``: ``a`` and ``b`` lowest order first."""

    output: str
    input: str
    a: tuple[sp.Expr, ...]
    b: tuple[sp.Expr, ...]

    def equation(self) -> sp.Eq:
        y, u = sp.Function(_fname(self.output))(t), sp.Function(self.input)(t)
        lhs = sum((c * y.diff(t, i) if i else c * y) for i, c in enumerate(self.a))
        rhs = sum((c * u.diff(t, j) if j else c * u) for j, c in enumerate(self.b))
        return _eq(lhs, rhs)

    def text(self) -> str:
        """Plain text, highest derivative first: ``m*x(a)'' + k*x(a) = F1``."""
        def side(coeffs: tuple[sp.Expr, ...], name: str) -> str:
            terms = []
            for i in reversed(range(len(coeffs))):
                c = coeffs[i]
                if c == 0:
                    continue
                var = name + "'" * i
                terms.append(var if c == 1 else f"{expr_text(c)}*{var}"
                             if c.is_Atom or (c.is_Mul and c.could_extract_minus_sign()
                                              and (-c).is_Atom)
                             else f"({expr_text(c)})*{var}")
            return " + ".join(terms).replace("+ -", "- ") or "0"

        return f"{side(self.a, self.output)} = {side(self.b, self.input)}"

    def latex(self) -> tuple[str, str]:
        """Both sides in LaTeX, highest derivative first, as ``(lhs, rhs)``.

        >>> m, k = sp.symbols("m k")
        >>> print(*IOEquation("x(a)", "F1", (k, 0, m), (1,)).latex(), sep="  =  ")
        m \\ddot{x}_{\\mathrm{a}} + k x_{\\mathrm{a}}  =  F_{1}
        """
        def side(coeffs: tuple[sp.Expr, ...], name: str) -> str:
            out = ""
            for i in reversed(range(len(coeffs))):
                c = sp.sympify(coeffs[i])
                if c == 0:
                    continue
                negative = c.could_extract_minus_sign()
                size = -c if negative else c
                shown = "" if size == 1 else (rf"\left({tex_expr(size)}\right)" if size.is_Add
                                              else tex_expr(size))
                term = f"{shown} {tex_derivative(name, i)}".strip()
                out += (" - " if negative else " + ") + term if out else ("-" if negative
                                                                          else "") + term
            return out or "0"

        return side(self.a, self.output), side(self.b, self.input)

    def normalised(self) -> IOEquation:
        """Divided by the lowest-order input coefficient, so that ``u`` stands alone
        (the paper's Kelvin form, and ``m u'' + c u' + k u = F``)."""
        lowest = next((c for c in self.b if c != 0), sp.Integer(1))
        return self.scaled(lowest)

    def scaled(self, factor: sp.Expr) -> IOEquation:
        """Both sides divided by ``factor`` (e.g. ``k`` for the paper's Kelvin form)."""
        return IOEquation(self.output, self.input,
                          tuple(sp.factor(sp.cancel(c / factor)) for c in self.a),
                          tuple(sp.factor(sp.cancel(c / factor)) for c in self.b))


@dataclass(frozen=True, repr=False)
class Derivation:
    """What :func:`derive` found: the steps and the equations of each kind.

    ``solution`` maps every eliminated branch variable and every state
    derivative (as plain symbols, see :attr:`symbols`) to states and inputs;
    ``A``, ``B`` are the matrices it gives (``None`` when the network has
    dependent stores); ``state_space`` is the assembly's result.
    """

    netlist: Netlist
    steps: tuple[Step, ...]
    laws: tuple[sp.Eq, ...]
    kcl: tuple[sp.Eq, ...]
    kvl: tuple[sp.Eq, ...]
    states: tuple[sp.Symbol, ...]
    inputs: tuple[sp.Symbol, ...]
    solution: dict[sp.Symbol, sp.Expr]
    A: sp.Matrix | None
    B: sp.Matrix | None
    state_space: StateSpace
    independent: bool
    io: tuple[IOEquation, ...] = ()
    #: the notes of a linearisation (:func:`~ve_circuits.timedomain.linearise.linearised`):
    #: the network derived is the small-signal one, and every form of it says so first
    linearised: tuple[str, ...] = ()

    def __repr__(self) -> str:
        return (f"<Derivation of {self.netlist.title!r}: {len(self.steps)} steps, states "
                f"{', '.join(self.state_space.states)}>")

    def text(self) -> str:
        """The derivation as plain text."""
        out = [*self.linearised,
               *([""] if self.linearised else [])]
        for number, step in enumerate(self.steps, start=1):
            out.append(f"{number}. {step.title}")
            out += [f"   {line}".rstrip() for line in step.lines]
            out += [f"   {line}" for line in (step.plain or map(_plain, step.equations)) if line]
            out.append("")
        return "\n".join(out).rstrip() + "\n"

    def latex(self, *, document: bool = False) -> str:
        """The derivation as LaTeX: a ``\\subsection*`` per step, its prose as
        paragraphs, its equations in ``align*``; with ``document``, a complete pdflatex
        document (what ``ss --steps --latex`` prints)."""
        out = [*(f"\\paragraph{{The small-signal network.}} {tex_text(note)}"
                 for note in self.linearised),
               *([""] if self.linearised else [])]
        for number, step in enumerate(self.steps, start=1):
            out.append(f"\\subsection*{{{number}. {tex_text(step.title)}}}")
            for line in (step.lines if step.tex_lines is None else step.tex_lines):
                if line.strip():
                    indent = r"\quad " if line.startswith(" ") else ""
                    out += [indent + tex_text(line.strip()), ""]
            if step.tex_rows():
                out += [tex_rows(step.tex_rows()), ""]
        body = "\n".join(out)
        what = "small-signal state space" if self.linearised else "state space"
        return tex_document(body, title=f"The {what} of {self.netlist.title}") \
            if document else body

    def markdown(self) -> str:
        """The derivation for a notebook: headings, prose, and each step's equations in
        one ``$$\\begin{aligned} ... \\end{aligned}$$`` block (MathJax, KaTeX, pdflatex)."""
        out = [f"*The small-signal network:* {_md_text(note)}\n" for note in self.linearised]
        for number, step in enumerate(self.steps, start=1):
            out.append(f"**{number}. {_md_text(step.title)}**\n")
            for line in (step.lines if step.tex_lines is None else step.tex_lines):
                if line.strip():
                    out.append(("- " if line.startswith(" ") else "") + _md_text(line.strip())
                               + "\n")
            rows = step.tex_rows()
            if rows:
                body = " \\\\\n".join(f"{lhs} &= {rhs}" for lhs, rhs in rows)
                out.append(f"$$\\begin{{aligned}}\n{body}\n\\end{{aligned}}$$\n")
        return "\n".join(out)

    def _repr_markdown_(self) -> str:  # notebooks: prose as prose, equations as math
        return self.markdown()


# -- names and printing --------------------------------------------------------


def _fname(name: str) -> str:
    return name.replace("(", "_").replace(")", "").replace(",", "_").replace(".", "_")


def _var(kind: str, e: Element) -> sp.Symbol:
    return sp.Symbol(f"{kind}_{e.name}")


def _dot(symbol: sp.Symbol) -> sp.Symbol:
    return sp.Symbol(f"{symbol.name}'")


def _plain(eq: sp.Eq) -> str:
    return f"{expr_text(eq.lhs)} = {expr_text(eq.rhs)}"


def _tex(expr: sp.Expr) -> str:
    return tex_expr(expr)


_MD_SPECIALS = set("\\`*_[]<>#|$")


def _md_text(text: str) -> str:
    """Prose for Markdown: every character Markdown or MathJax would read escaped."""
    return "".join("\\" + ch if ch in _MD_SPECIALS else ch for ch in text)


# -- the equations -------------------------------------------------------------


def _law(e: Element, value: sp.Expr) -> sp.Eq:
    v, f = _var("v", e), _var("f", e)
    if e.role is Role.A_STORE:
        return _eq(f, value * _dot(v))
    if e.role is Role.T_STORE:
        return _eq(_dot(f), value * v)
    if e.role is Role.DISSIPATOR:
        return _eq(f, value * v)
    if e.role is Role.T_SOURCE:
        return _eq(f, e.kind.through_sign * sp.Symbol(e.name))
    return _eq(v, sp.Symbol(e.name))  # velocity source (across)


def _coefficient(e: Element) -> sp.Expr:
    return sp.sympify(e.kind.coefficient(sp.sympify(e.value)))


def _side(e: Element, port: int) -> tuple[sp.Symbol, sp.Symbol]:
    """A plunger winding's across and through variables (port 0 mechanical, 1 hydraulic)."""
    tag = ("mech", "hyd")[port]
    return sp.Symbol(f"v_{e.name}_{tag}"), sp.Symbol(f"f_{e.name}_{tag}")


def _plunger_laws(e: Element) -> list[sp.Eq]:
    """F = A dp on the mechanical pair; Q = A v delivered into the hydraulic node a."""
    area = sp.sympify(e.value)
    (vm, fm), (vh, fh) = _side(e, 0), _side(e, 1)
    return [_eq(fm, area * vh), _eq(fh, -area * vm)]


def _plunger_step(e: Element) -> Step:
    ma, mb, ha, hb = e.nodes
    (vm, fm), (vh, fh) = _side(e, 0), _side(e, 1)
    return Step(f"The plunger {e.name}: a transformer between the domains", (
        f"{e.name} couples the mechanical pair {ma} -> {mb} (velocity {vm}, force {fm}) to the "
        f"hydraulic pair {ha} -> {hb} (pressure {vh}, flow {fh}), piston area A = {e.value}:",
        f"  F = A dp: the force through its mechanical pair is A times the pressure across its "
        f"hydraulic pair, {fm} = A {vh} (it resists the motion, like a dashpot);",
        f"  Q = A v: it delivers the flow A {vm} into node {ha} (out of {hb}), so the flow "
        f"through its hydraulic pair is {fh} = -A {vm};",
        f"  power: {fm} {vm} + {fh} {vh} = A {vh} {vm} - A {vm} {vh} = 0 (lossless).",
        "With (velocity, pressure) across and (force, flow) through it is a gyrator: each "
        "side's through variable is set by the other side's across variable, so both pairs "
        "are links of the normal tree (no new states), their across variables given by KVL.",
    ), tuple(_plunger_laws(e)))


def _winding_kvl(tree, by_name: dict[str, Element], plungers: list[Element]) -> list[sp.Eq]:
    from ve_circuits.netlist.topology import winding_key

    loops = []
    for e in plungers:
        for port in (0, 1):
            loop = tree.windings[winding_key(e.name, port)]
            rhs = sp.Add(*(sign * _var("v", by_name[b]) for b, sign in loop.items()))
            loops.append(_eq(_side(e, port)[0], rhs))
    return loops


def _mixed(netlist: Netlist) -> bool:
    return netlist.domain is Domain.MECHANICAL and any(
        e.kind.domain is Domain.HYDRAULIC or e.role is Role.GYRATOR for e in netlist.elements)


def _terminals(e: Element) -> list[tuple[str, str, sp.Symbol]]:
    """(a, b, through variable) of each two-terminal branch of an element."""
    if e.role is Role.GYRATOR:
        return [(*e.nodes[2 * p:2 * p + 2], _side(e, p)[1]) for p in (0, 1)]
    return [(e.a, e.b, _var("f", e))]


def _kcl(netlist: Netlist) -> list[sp.Eq]:
    balances = []
    branches = [t for e in netlist.elements for t in _terminals(e)]
    for node in netlist.nodes:
        if node == FRAME:
            continue
        terms = [(f if a == node else -f) for a, b, f in branches if node in (a, b) and a != b]
        if terms:
            balances.append(_eq(sp.Add(*terms), 0))
    return balances


def _kvl(tree, by_name: dict[str, Element]) -> list[sp.Eq]:
    loops = []
    for link in tree.links:
        rhs = sp.Add(*(sign * _var("v", by_name[b]) for b, sign in tree.loops[link.name].items()))
        loops.append(_eq(_var("v", link), rhs))
    return loops


def _store_reasons(tree, domain: Domain, ss: StateSpace) -> list[str]:
    lines = []
    tied = {meaning.split("; it fixes ", 1)[1] for meaning in ss.state_definitions
            if "; it fixes " in meaning}
    for e in [*tree.tree, *tree.links]:
        through, across = _WORDS[Domain.HYDRAULIC if e.kind.domain is Domain.HYDRAULIC
                                 else domain]
        if e in tree.links and e.role is Role.T_STORE \
                and not any(name.endswith(f"({e.name})") for name in ss.states):
            lines.append(_not_a_state(e, tree, through, tied))
            continue
        lines += _store_reason(e, e in tree.tree, through, across)
    return lines


def _not_a_state(e: Element, tree, through: str, tied: set[str]) -> str:
    """A link spring the assembly does not keep: tied to another store, or algebraic."""
    if any(f"({e.name})" in what for what in tied):
        return (f"{e.name} ({e.kind.noun}) is a link, but its {through} is tied to another "
                "store's (below): NOT a state")
    loop = ", ".join(tree.loops[e.name]) or "none"
    return (f"{e.name} ({e.kind.noun}) is a link, but its loop ({loop}) has no mass or "
            f"dashpot: its {through} follows from the stretches round that loop at every "
            "instant, ALGEBRAIC (not a state)")


def _store_reason(e: Element, in_tree: bool, through: str, across: str) -> list[str]:
    if in_tree and e.role is Role.A_STORE:
        return [f"{e.name} ({e.kind.noun}) is in the tree: its {across} v_{e.name} is free, a "
                "STATE"]
    if in_tree and e.role is Role.T_STORE:
        return [f"{e.name} ({e.kind.noun}) is in the tree: its {through} is fixed by the links "
                "of its cut set, DEPENDENT (adds compliance, not order)"]
    if not in_tree and e.role is Role.T_STORE:
        return [f"{e.name} ({e.kind.noun}) is a link: its {through} f_{e.name} is free, a "
                "STATE"]
    if not in_tree and e.role is Role.A_STORE:
        return [f"{e.name} ({e.kind.noun}) is a link: its {across} is fixed by the tree round "
                "its loop, DEPENDENT (adds inertia, not order)"]
    return []


_LAWS = {
    Domain.MECHANICAL: "mass f = m v', spring f' = k v, dashpot f = c v (v: velocity, f: force); "
    "a force source's branch variable is minus its push on node a",
    Domain.ELECTRICAL: "capacitor f = C v', inductor f' = v/L, resistor f = v/R (v: voltage, f: "
    "current); a current source's f is its current, a voltage source fixes v",
    Domain.HYDRAULIC: "compliance f = C v', inertance f' = v/I, resistance f = v/R (v: pressure, "
    "f: flow); a flow source's branch variable is minus its flow into node a",
}
_ORDER = {Domain.MECHANICAL: "masses, dashpots, springs",
          Domain.ELECTRICAL: "capacitors, resistors, inductors",
          Domain.HYDRAULIC: "compliances, resistances, inertances"}
_WORDS = {Domain.MECHANICAL: ("force", "velocity"), Domain.ELECTRICAL: ("current", "voltage"),
          Domain.HYDRAULIC: ("flow", "pressure")}


def _graph_lines(netlist: Netlist, *, small_signal: bool = False) -> list[str]:
    frame = {Domain.MECHANICAL: "the fixed frame", Domain.ELECTRICAL: "ground",
             Domain.HYDRAULIC: "the reservoir"}[netlist.domain]
    lines = [f"nodes: {', '.join(netlist.nodes)} (0 is {frame})"]
    for e in netlist.elements:
        if e.role is Role.GYRATOR:
            ma, mb, ha, hb = e.nodes
            lines.append(f"{e.name}: plunger, mechanical {ma} -> {mb}, hydraulic {ha} -> {hb}, "
                         f"area {e.value} [{e.kind.unit}]")
            continue
        referred = (" (fluid volume referred to the reservoir)"
                    if e.kind.domain is Domain.HYDRAULIC else " (inertia referred to the frame)")
        ends = f"{e.a} -> {e.b}" + (referred
                                     if e.role is Role.A_STORE and len(e.nodes) == 1 else "")
        value = f"value {expr_text(e.value)} [{e.kind.unit}]"
        if small_signal and e.kind.is_source:  # the input is the deviation from it
            value = (f"the small-signal input: its deviation from its value at the operating "
                     f"point, {expr_text(e.value)} [{e.kind.unit}]")
        lines.append(f"{e.name}: {e.kind.noun}, {ends}, {value}")
    return lines


# -- elimination -----------------------------------------------------------------


def _eliminate(equations, states, inputs, unknowns):
    solved = sp.solve(equations, unknowns, dict=True)
    if len(solved) != 1:
        raise AnalysisError("the network equations do not have one solution "
                            f"({len(solved)} found); is the network checked?")
    return {k: sp.cancel(v) for k, v in solved[0].items()}


def _matrices(solution, states, inputs):
    rows = [sp.expand(solution[_dot(x)]) for x in states]
    n, p = len(states), len(inputs)
    A = sp.Matrix(n, n, [sp.cancel(r.coeff(x)) for r in rows for x in states])
    B = sp.Matrix(n, p, [sp.cancel(r.coeff(u)) for r in rows for u in inputs])
    return A, B


def io_equation(netlist: Netlist, source: str, output: str) -> IOEquation:
    """The input-output differential equation of ``output`` driven by ``source``.

    From the exact transfer function ``num(s)/den(s)``: ``den(d/dt) y = num(d/dt) u``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param m=1 c=2 k=4\\nM1 a m\\nD1 a 0 c\\nK1 a 0 k\\nF1 a 0 1")
    >>> io_equation(net, "F1", "x(a)").equation()
    Eq(c*Derivative(x_a(t), t) + k*x_a(t) + m*Derivative(x_a(t), (t, 2)), F1(t))
    """
    tf = transfer_function(netlist, source, output)
    num = tuple(reversed(tf.num_coeffs))
    den = tuple(reversed(tf.den_coeffs))
    return IOEquation(output, tf.input, den, num)


def _transformation(ss: StateSpace, index: int, order: int) -> tuple[sp.Matrix, sp.Matrix]:
    """``(y, y', ...) = T x + G (u, u', ...)`` for output ``index`` (proper models)."""
    A, B, C, D = (sp.Matrix(m) for m in (ss.A, ss.B, ss.C, ss.D))
    rows_t, rows_g = [], []
    c = C[index, :]
    for k in range(order):
        rows_t.append(c)
        g = [sp.zeros(1, B.shape[1]) for _ in range(order)]
        if k == 0:
            g[0] = D[index, :]
        for j in range(k):  # y^(k) = C A^k x + sum_j C A^(k-1-j) B u^(j) (+ D u^(k))
            g[j] = (C[index, :] * A ** (k - 1 - j) * B).applyfunc(sp.cancel)
        if k:
            g[k] = D[index, :]
        rows_g.append(sp.Matrix.hstack(*g))
        c = (c * A).applyfunc(sp.cancel)
    return sp.Matrix.vstack(*rows_t), sp.Matrix.vstack(*rows_g)


def derive(netlist: Netlist, *, outputs: Sequence[str] | None = None,
           scale: dict[str, sp.Expr] | None = None,
           linearised: Sequence[str] = ()) -> Derivation:
    """The derivation of ``netlist``'s state space, step by step (see the module notes).

    ``outputs`` are the outputs of step 7 and the ones that get an
    input-output equation (step 8); ``scale`` divides an output's equation by a
    factor (``{"x(mid)": k}`` gives the paper's Kelvin form); ``linearised``: the notes
    of :func:`~ve_circuits.timedomain.linearise.linearised` when ``netlist`` is its
    small-signal network (each form of the derivation states them first, and the graph
    gives each source as the deviation from its operating value).
    """
    ss = state_space(netlist, outputs=outputs)
    tree = normal_tree(netlist)
    by_name = {e.name: e for e in netlist.elements}
    plungers = [e for e in netlist.elements if e.role is Role.GYRATOR]
    laws = [_law(e, _coefficient(e)) for e in netlist.elements if e.role is not Role.GYRATOR]
    laws += [law for e in plungers for law in _plunger_laws(e)]
    kcl, kvl = _kcl(netlist), _kvl(tree, by_name) + _winding_kvl(tree, by_name, plungers)
    states = tuple([_var("v", e) for e in tree.tree if e.role is Role.A_STORE]
                   + [_var("f", e) for e in tree.links if e.role is Role.T_STORE])
    inputs = tuple(sp.Symbol(e.name) for e in netlist.elements if e.kind.is_source)
    independent = (all(e.role is not Role.A_STORE for e in tree.links)
                   and all(e.role is not Role.T_STORE for e in tree.tree)
                   and not any(e.kind.integrated for e in netlist.elements))
    steps = [
        Step("The graph", tuple(_graph_lines(netlist, small_signal=bool(linearised)))),
        Step("The normal tree and the states",
             (f"tree (across sources, then {_ORDER[netlist.domain]} first): "
              f"{', '.join(e.name for e in tree.tree) or 'none'}",
              f"links: {', '.join(e.name for e in tree.links) or 'none'}"
              + "".join(f"; plunger {e.name}: both its pairs" for e in plungers),
              *_store_reasons(tree, netlist.domain, ss),
              *_conserved_lines(ss),
              f"states: {', '.join(ss.states) or 'none'} (order {ss.order})")),
        Step("Element laws (v across, f through; x' is the derivative)",
             (_LAWS[netlist.domain],
              *((_LAWS[Domain.HYDRAULIC],) if _mixed(netlist) else ())), tuple(laws)),
        *(_plunger_step(e) for e in plungers),
        Step(f"Node {_WORDS[netlist.domain][0]} balances (KCL): the {_WORDS[netlist.domain][0]}s "
             "the elements take from a node sum to 0", (), tuple(kcl)),
        Step(f"Loop compatibilities (KVL): {_WORDS[netlist.domain][1]} across each link = sum "
             "round its loop", (), tuple(kvl)),
    ]
    solution: dict[sp.Symbol, sp.Expr] = {}
    A = B = None
    if independent:
        unknowns = [s for eq in (*laws, *kcl, *kvl) for s in eq.free_symbols
                    if s.name.startswith(("v_", "f_")) and s not in states]
        unknowns = sorted(set(unknowns), key=lambda s: s.name)
        solution = _eliminate([*laws, *kcl, *kvl], states, inputs, unknowns)
        A, B = _matrices(solution, states, inputs)
        steps.append(Step(
            "Elimination: every other branch variable in terms of the states and inputs",
            ("solve the laws, KCL and KVL together (a linear system); what the state "
             "derivatives come to is the state equation",),
            tuple(_eq(k, solution[k]) for k in sorted(solution, key=lambda s: s.name))))
    else:
        steps.append(Step("Elimination", (
            "this network has dependent stores or a displacement source: the assembly "
            "eliminates them with shifted states (docs/netlist.md); its result follows",)))
    io = tuple(io_equation(netlist, inp, out).normalised()
               for inp in ss.inputs[:1] for out in ss.outputs)
    if scale:
        io = tuple(eq.scaled(sp.sympify(scale[eq.output])) if eq.output in scale else eq
                   for eq in io)
    for eq in io:
        steps.append(_io_step(ss, eq))
    steps.append(_result_step(ss))
    return Derivation(netlist, tuple(steps), tuple(laws), tuple(kcl), tuple(kvl), states, inputs,
                      solution, A, B, ss, independent, io, tuple(linearised))


def _conserved_lines(ss: StateSpace) -> list[str]:
    """Why fewer states than free stores: the combinations conserved from rest."""
    fixed = [(name, meaning.split("; it fixes ", 1)[1])
             for name, meaning in zip(ss.states, ss.state_definitions, strict=True)
             if "; it fixes " in meaning]
    if not fixed:
        return []
    lines = ["but these stores are not all independent: a cut-set of capacitors (or of "
             "masses), or a loop of springs, keeps a combination of their variables at its "
             "value from rest, so one store per combination is not a state "
             "(docs/minimality.md):"]
    lines += [f"  {name} is kept; {what.split(' (a combination', 1)[0]}" for name, what in fixed]
    return lines


def _result_step(ss: StateSpace) -> Step:
    from ve_circuits.analysis.report import state_space_rows, state_space_text

    x = sp.Matrix(ss.order, 1, [sp.Symbol(n) for n in ss.states])
    u = sp.Matrix(len(ss.inputs), 1, [sp.Symbol(n) for n in ss.inputs])
    xd = sp.Matrix(ss.order, 1, [sp.Symbol(n + "'") for n in ss.states])
    eqs = [_eq(xd[i], (sp.Matrix(ss.A) * x + sp.Matrix(ss.B) * u)[i]) for i in range(ss.order)]
    if ss.outputs:
        y = sp.Matrix(ss.C) * x + sp.Matrix(ss.D) * u
        eqs += [_eq(sp.Symbol(o), y[i]) for i, o in enumerate(ss.outputs)]
    head = "x' = A x + B u,  y = C x + D u: what 've-circuits ss' prints"
    lines = (head, "", *state_space_text(ss).splitlines())
    return Step("The result", lines, tuple(eqs), plain=("",), tex_lines=(head,),
                tex=tuple(state_space_rows(ss)[1:]))


def _io_step(ss: StateSpace, eq: IOEquation) -> Step:
    lines = [f"from the transfer function {eq.output}/{eq.input} = num(s)/den(s): "
             "den(d/dt) y = num(d/dt) u, divided so that the input stands alone:",
             eq.text()]
    order = len(eq.a) - 1
    tex_lines = [lines[0]]
    tex = [eq.latex()]
    if ss.is_proper and order == ss.order >= 1:
        T, G = _transformation(ss, ss.outputs.index(eq.output), order)
        y = eq.output
        names = [y] + [y + "'" * k for k in range(1, order)]
        lines.append(f"the paper's state ({', '.join(names)}) = T x + G (u, u', ...), x = "
                     f"({', '.join(ss.states)}):")
        tex_lines.append(lines[-1])
        lines.append(f"T = {expr_text(T.tolist())}")
        tex.append(("T", tex_expr(T)))
        if any(g != 0 for g in G):
            lines.append(f"G = {expr_text(G.tolist())} (the input enters the higher derivatives)")
            tex.append(("G", tex_expr(G)))
            tex_lines.append("G: the input enters the higher derivatives")
        lines.append("T is invertible: the two state forms have the same dynamics"
                     if sp.simplify(T.det()) != 0 else
                     "T is singular: the output does not see every state")
        tex_lines.append(lines[-1])
    return Step(f"Input-output equation of {eq.output}", tuple(lines), (), plain=("",),
                tex_lines=tuple(tex_lines), tex=tuple(tex))
