"""ngspice decks with behavioural sources (B-sources) for the smooth mechanical kinds.

Force-current analogy: a node's velocity is a node voltage, a force is a current.  A
mass is a capacitor ``C = m`` to ground, a linear spring an inductor ``L = 1/k``, a linear
dashpot a resistor ``R = 1/c``, a force source a current source into its node a.  A
nonlinear **dashpot** is ``B a b I={f(V(a,b))}``; a nonlinear **spring** is
``B a b I={f(V(xK))}`` where ``V(xK)`` is its stretch, the integral of ``V(a,b)`` on an
auxiliary node (a unit capacitor charged by ``G 0 xK a b 1``, held by a 1e15 ohm leak so
that it has a DC path: a time constant of 1e15 s).  Polynomials are written as products,
exactly.

**Approximations, stated in the deck**: ngspice integrates with its own method and
tolerances (``.options reltol`` below, trapezoidal rule), not the smooth engine's; the
1e15 ohm leak on each stretch node.  Tables, orifices, gas chambers and other kinds are
not written (refused with the reason).
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Role
from ve_circuits.netlist.parser import FRAME, Element, Netlist

__all__ = ["behavioural_cross_check", "behavioural_deck", "needs_behavioural_deck"]

_LINEAR = {"M", "K", "D", "F"}


def needs_behavioural_deck(netlist: Netlist) -> bool:
    """True when the netlist has a smooth nonlinear element (its deck is written here).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> needs_behavioural_deck(parse_netlist("M1 a 1\\nK1 a 0 poly=1,0,2"))
    True
    """
    return any(e.role is Role.SMOOTH for e in netlist.elements)


def _node(n: str) -> str:
    return "0" if n == FRAME else f"n_{n}"


def _poly(coeffs: Sequence[float], x: str, *, odd: bool) -> str:
    """``sum c_i x^i`` (or ``sgn(x) sum c_i |x|^i``) as products, exactly."""
    base = f"abs({x})" if odd else f"({x})"
    terms = []
    for i, c in enumerate(coeffs, start=1):
        if c:
            terms.append(f"{c!r}" + "".join(f"*{base}" for _ in range(i)))
    body = " + ".join(terms) or "0"
    return f"sgn({x})*({body})" if odd else f"({body})"


def _float(x) -> float:
    return float(sp.sympify(x))


def _line(e: Element, initial: dict[str, float]) -> list[str]:
    a, b = _node(e.a), _node(e.b) if len(e.nodes) > 1 else "0"
    letter = e.kind.letter
    if e.role is Role.SMOOTH:
        if e.source.kind != "POLY" or e.kind.noun not in ("nonlinear spring",
                                                          "nonlinear dashpot"):
            raise e.location.error(
                f"{e.kind.noun} {e.name}: its SPICE deck is not written (only polynomial "
                "springs and dashpots have a behavioural source here)",
                expected="poly= springs and dashpots, or simulate")
        coeffs = [_float(c) for c in e.source.args]
        if e.kind.noun == "nonlinear dashpot":
            return [f"B{e.name} {a} {b} I={{{_poly(coeffs, f'V({a},{b})', odd=True)}}}"]
        x = f"x_{e.name.lower()}"
        lines = [f"B{e.name} {a} {b} I={{{_poly(coeffs, f'V({x})', odd=False)}}}",
                 f"G{e.name} 0 {x} {a} {b} 1", f"C{e.name}x {x} 0 1",
                 f"R{e.name}x {x} 0 1e15"]
        if e.name in initial:
            lines[2] += f" IC={initial[e.name]!r}"
        return lines
    if letter not in _LINEAR or e.kind.prefix:
        raise e.location.error(f"{e.kind.noun} {e.name}: not written in a behavioural deck "
                               "(masses, springs, dashpots and force sources only)",
                               expected="M K D F and smooth poly= springs and dashpots")
    value = _float(e.value)
    if letter == "M":
        return [f"C{e.name} {a} 0 {value!r} IC=0"]
    if letter == "K":
        return [f"L{e.name} {a} {b} {1 / value!r} IC=0"]
    if letter == "D":
        return [f"R{e.name} {a} {b} {1 / value!r}"] if value else []
    spec = e.source
    if spec is None or spec.kind == "DC":
        return [f"I{e.name} {b} {a} DC {value!r}"]
    if spec.kind == "SIN":
        args = " ".join(repr(_float(x)) for x in spec.args)
        return [f"I{e.name} {b} {a} SIN({args})"]
    raise e.location.error(f"force source {e.name} ({spec.kind}): not written in a "
                           "behavioural deck", expected="DC or SIN")


def behavioural_deck(netlist: Netlist, *, t_end: float, dt: float,
                     outputs: Sequence[str] = (), data_file: str = "ve_circuits.data",
                     reltol: float = 1e-6) -> str:
    """The ngspice deck of a mechanical netlist with polynomial springs and dashpots.

    ``outputs``: ``v(node)`` (a node voltage) or ``x(K)`` (a nonlinear spring's stretch);
    they are written by ``wrdata`` to ``data_file`` (time, then each output).

    Raises
    ------
    AnalysisError
        Not mechanical, an output that is not ``v(node)`` or ``x(K)``, or a bad step.
    NetlistError
        An element the deck does not write (at its line).

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> deck = behavioural_deck(parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e4"),
    ...                         t_end=1.0, dt=0.01, outputs=["x(K1)"])
    >>> [line for line in deck.splitlines() if line.startswith("BK1")]
    ['BK1 n_a 0 I={(100.0*(V(x_k1)) + 10000.0*(V(x_k1))*(V(x_k1))*(V(x_k1)))}']
    """
    if netlist.domain.value != "mechanical":
        raise AnalysisError("behavioural decks are written for mechanical netlists only")
    if not (0 < dt <= t_end and t_end / dt <= 1e7):
        raise AnalysisError(f"--dt {dt:g} s and --t-end {t_end:g} s: need 0 < dt <= t_end")
    initial: dict[str, float] = {}
    for iv in netlist.initial:
        head, _, rest = iv.name.partition("(")
        if head.lower() != "x" or not rest.endswith(")"):
            raise AnalysisError(f".ic {iv.name}: a behavioural deck takes x(K) of a nonlinear "
                                "spring only")
        initial[rest[:-1].upper()] = float(sp.sympify(iv.value).subs(netlist.defaults))
    lines = [f"* {netlist.source}: behavioural (B-source) deck written by ve_circuits",
             "* force-current analogy: velocity = node voltage, force = current",
             f"* approximations: ngspice's own integration (trapezoidal, reltol {reltol:g}), "
             "not the smooth engine's Radau; each nonlinear spring's stretch is the integral",
             "* of its velocity on a unit capacitor with a 1e15 ohm leak (a DC path)"]
    for e in netlist.elements:
        lines += _line(e, initial)
    vectors = []
    for out in outputs:
        head, _, rest = out.replace(" ", "").partition("(")
        name = rest[:-1]
        if head.lower() == "v" and "," not in name:
            vectors.append(f"V({_node(name.lower())})")
        elif head.lower() == "x" and netlist.element(name.upper()).role is Role.SMOOTH:
            vectors.append(f"V(x_{name.lower()})")
        else:
            raise AnalysisError(f"output {out}: a behavioural deck writes v(node) or x(K) "
                                "of a nonlinear spring")
    lines += [f".options reltol={reltol:g} abstol=1e-15 vntol=1e-12 method=trap",
              ".control", f"tran {dt!r} {t_end!r} 0 {dt / 10!r} uic",
              f"wrdata {data_file} {' '.join(vectors) or 'V(0)'}", "quit", ".endc", ".end"]
    return "\n".join(lines) + "\n"


def behavioural_cross_check(netlist: Netlist, *, t_end: float, dt: float,
                            outputs: Sequence[str], tolerance: float) -> tuple[bool, str]:
    """Run the behavioural deck in ngspice and compare with the smooth engine.

    Each output's largest difference over its range, from ``t = dt`` on (ngspice's first
    sample is after 0), must be within ``tolerance``.  Returns ``(agrees, report)``.

    Raises
    ------
    AnalysisError
        ngspice is missing, fails, or writes no table.
    """
    import subprocess
    import tempfile
    from pathlib import Path

    import numpy as np

    from ve_circuits.analog.spice import find_ngspice
    from ve_circuits.timedomain.netsmooth import simulate_smooth

    exe = find_ngspice()
    if exe is None:
        raise AnalysisError("--run needs ngspice, which is not installed")
    mine = simulate_smooth(netlist, outputs=list(outputs), t_end=t_end, dt=dt)
    with tempfile.TemporaryDirectory() as folder:
        deck = behavioural_deck(netlist, t_end=t_end, dt=dt, outputs=outputs,
                                data_file="out.data")
        (Path(folder) / "deck.cir").write_text(deck)
        try:
            done = subprocess.run([exe, "-b", "deck.cir"], cwd=folder, capture_output=True,
                                  text=True, timeout=600, check=False)
        except subprocess.TimeoutExpired:
            raise AnalysisError("ngspice ran longer than 600 s on the deck") from None
        table = Path(folder) / "out.data"
        if done.returncode != 0 or not table.exists():
            raise AnalysisError(f"ngspice failed on the behavioural deck: "
                                f"{done.stderr.strip()[-300:]}")
        data = np.loadtxt(table, ndmin=2)
    keep = mine.t >= dt
    lines, agrees = [f"ngspice (behavioural deck) against {mine.engine}:"], True
    for k, name in enumerate(mine.names):
        theirs = np.interp(mine.t[keep], data[:, 2 * k], data[:, 2 * k + 1])
        ours = mine.y[keep, k]
        rel = float(np.abs(theirs - ours).max() / max(np.ptp(ours), 1e-300))
        agrees &= rel <= tolerance
        lines.append(f"  {name}: largest difference {rel:.2e} of its range "
                     f"({'within' if rel <= tolerance else 'OUTSIDE'} {tolerance:g})")
    return agrees, "\n".join(lines)
