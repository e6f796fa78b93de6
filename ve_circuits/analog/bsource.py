"""The laws of the smooth kinds and of smoothed friction as ngspice B-source expressions.

Each function returns the text of one expression in ngspice's B-source syntax (``abs``,
``sgn``, ``sqrt``, ``pow``, ``tanh``, the ternary ``c ? a : b``) of a variable given as
text (``V(x_k1)``, ``V(n_a,n_b)``).  What is exact and what is not:

* a polynomial (:func:`poly_expression`): exact, written as products;
* a table (:func:`table_expression`): exact -- the same monotone cubic (PCHIP) the engine
  reads, one cubic per interval in Horner form, chosen by a balanced tree of ternaries
  (depth ``log2`` of the points), straight with the end slopes beyond the ends;
* a quadratic orifice (:func:`orifice_expression`): ``Q = 2 dp / (lam + sqrt(lam^2 + 4 k
  |dp|))``, exact for ``lam > 0``; with no laminar part the slope at ``dp = 0`` is
  infinite (ngspice's Newton steps need a finite one), so a laminar part ``lam_eps`` is
  added and must be stated by the caller;
* a gas chamber (:func:`gas_expression`): exact, ``p = (P0 + atm) (V0 / (V0 - w))^n - atm``;
* Coulomb friction (:func:`friction_expression`): **smoothed**, ``Fk tanh(w / v_eps) + c
  w`` -- no stick; the caller states it;
* a stop (:func:`stop_expression`): the engine's law exactly (it pushes only), but its
  contact instants are where ngspice's step control puts them, not located events.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ve_circuits.netlist.smooth import MAX_TABLE_POINTS
from ve_circuits.units import STANDARD_ATMOSPHERE

__all__ = ["DP_EPS", "MAX_DECK_TABLE_POINTS", "V_EPS", "friction_expression", "gas_expression",
           "orifice_expression", "orifice_regularisation", "poly_expression", "stop_expression",
           "table_expression", "wrap"]

#: [m/s] the default smoothing velocity of friction (``tanh(w / v_eps)``).  At 1e-4 the
#: shipped Coulomb oscillator's deck was 5e-2 off the exact force after it stuck (its
#: creep, ``v_eps atanh(F / Fk)``, and its slow settling); at 1e-6 it agrees to 1.2e-5,
#: the MSL brake's and the pressed ramp's to 1e-6, at the same ngspice run time.
V_EPS = 1e-6
DP_EPS = 1e-6  #: [Pa] the default ``dp_eps`` of an orifice with no laminar part
#: What a smoothing velocity may be [m/s]: above 1 m/s friction is smoothed away, below
#: 1e-9 m/s the tanh is a step ngspice cannot integrate.
V_EPS_RANGE = (1e-9, 1.0)
#: What ``dp_eps`` may be [Pa]: from a rounding-level laminar part to 1 bar.
DP_EPS_RANGE = (1e-12, 1e5)

#: A table with more points than this is not written into a deck: the netlist's own bound.
#: Its expression is about 220 characters a point (2.2 MB at 10,000 points; ngspice-39 then
#: took about 1 ms a time step on this project's machine).
MAX_DECK_TABLE_POINTS = MAX_TABLE_POINTS


def _shift(x: str, x0: float) -> str:
    """``x - x0`` with the sign of ``x0`` folded (no ``- -``)."""
    if x0 == 0:
        return f"({x})"
    return f"({x}-{x0!r})" if x0 > 0 else f"({x}+{-x0!r})"


def poly_expression(coeffs: Sequence[float], x: str, *, odd: bool) -> str:
    """``sum c_i x^i`` (``odd``: ``sgn(x) sum c_i |x|^i``), ``i`` from 1, as products.

    >>> poly_expression([2.0, 0.0, 3.0], "V(x)", odd=False)
    '(2.0*(V(x)) + 3.0*(V(x))*(V(x))*(V(x)))'
    >>> poly_expression([0.0, 0.5], "V(a)", odd=True)
    'sgn(V(a))*(0.5*abs(V(a))*abs(V(a)))'
    """
    base = f"abs({x})" if odd else f"({x})"
    terms = [f"{c!r}" + "".join(f"*{base}" for _ in range(i))
             for i, c in enumerate(coeffs, start=1) if c]
    body = " + ".join(terms) or "0"
    return f"sgn({x})*({body})" if odd else f"({body})"


def _cubic(c: Sequence[float], s: str) -> str:
    """``c0 s^3 + c1 s^2 + c2 s + c3`` (scipy's PPoly order) in Horner form."""
    c3, c2, c1, c0 = (float(v) for v in c)
    return f"({c0!r} + {s}*({c1!r} + {s}*({c2!r} + {s}*{c3!r})))"


def table_expression(points: Sequence[tuple[float, float]], x: str) -> str:
    """The engine's monotone cubic (PCHIP) through ``points`` as a tree of ternaries.

    Beyond the ends it is straight with the end slopes, as the engine extends it.

    Raises
    ------
    ValueError
        Fewer than two points, or more than :data:`MAX_DECK_TABLE_POINTS`.

    Examples
    --------
    Two points: one (straight) cubic, and the two straight ends.

    >>> table_expression([(0.0, 0.0), (1.0, 2.0)], "V(x)")
    '((V(x)) < 0.0 ? (0.0 + 2.0*(V(x))) : ((V(x)) < 1.0 ? (0.0 + (V(x))*(2.0 + \
(V(x))*(0.0 + (V(x))*0.0))) : (2.0 + 2.0*(V(x)-1.0))))'
    """
    import numpy as np

    from ve_circuits.timedomain.smooth import table_curve

    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not 2 <= len(pts) <= MAX_DECK_TABLE_POINTS:
        raise ValueError(f"a table of {len(pts)} points (2 to {MAX_DECK_TABLE_POINTS:,} are "
                         "written into a deck)")
    xs, ys = pts[:, 0], pts[:, 1]
    pchip = table_curve(pts)
    ends = [float(pchip(xs[0], 1)), float(pchip(xs[-1], 1))]
    pieces = [f"({float(ys[0])!r} + {ends[0]!r}*{_shift(x, float(xs[0]))})"]
    pieces += [_cubic(pchip.c[:, i], _shift(x, float(xs[i]))) for i in range(len(xs) - 1)]
    pieces.append(f"({float(ys[-1])!r} + {ends[1]!r}*{_shift(x, float(xs[-1]))})")
    breaks = [float(v) for v in xs]  # piece i holds for breaks[i-1] <= x < breaks[i]

    def tree(lo: int, hi: int) -> str:
        if lo == hi:
            return pieces[lo]
        mid = (lo + hi + 1) // 2
        return f"(({x}) < {breaks[mid - 1]!r} ? {tree(lo, mid - 1)} : {tree(mid, hi)})"

    return tree(0, len(pieces) - 1)


def orifice_regularisation(k: float, lam: float, *, dp_eps: float) -> float:
    """The laminar part written for an orifice: ``lam`` itself when it is > 0, else
    ``2 sqrt(k dp_eps)`` -- the law is then within ``sqrt(dp_eps / |dp|)`` of the pure
    quadratic's flow at a pressure drop ``dp`` (see the module docstring).

    >>> orifice_regularisation(1e10, 0.0, dp_eps=1e-6)
    200.0
    >>> orifice_regularisation(1e10, 5.0, dp_eps=1e-6)
    5.0
    """
    return lam if lam > 0 else 2.0 * math.sqrt(k * dp_eps)


def orifice_expression(k: float, lam: float, dp: str) -> str:
    """The flow ``Q`` (a to b) of ``dp = lam Q + k Q|Q|``, solved without cancellation.

    ``lam`` must be > 0 (see :func:`orifice_regularisation`).

    >>> orifice_expression(4.0, 1.0, "V(a,b)")
    '(2*(V(a,b))/(1.0 + sqrt(1.0 + 16.0*abs(V(a,b)))))'
    """
    if not lam > 0:
        raise ValueError("an orifice's B-source needs a laminar part > 0")
    return f"(2*({dp})/({lam!r} + sqrt({lam * lam!r} + {4 * k!r}*abs({dp}))))"


def gas_expression(volume: float, p0: float, n: float, w: str) -> str:
    """The gauge pressure of a chamber of gas ``volume`` at ``p0`` (gauge) that has taken in
    the volume ``w``: ``(p0 + atm) (V0 / (V0 - w))^n - atm`` [Pa].

    >>> gas_expression(1e-3, 0.0, 1.0, "V(w)")
    '(101325.0*(0.001/(0.001-V(w))) - 101325.0)'
    """
    ratio = f"({volume!r}/({volume!r}-{w}))"
    power = ratio if n == 1 else f"pow({ratio}, {n!r})"
    return f"({p0 + STANDARD_ATMOSPHERE!r}*{power} - {STANDARD_ATMOSPHERE!r})"


def friction_expression(fk: float, c: float, w: str, *, v_eps: float,
                        normal: str | None = None) -> str:
    """Coulomb friction smoothed: ``Fk tanh(w / v_eps) + c w`` [N] (resisting ``w``);
    ``normal``: the expression of a normal force that presses it, ``Fk`` then its
    coefficient (``mu max(N, 0) tanh(w / v_eps) + c w``).

    >>> friction_expression(2.0, 0.5, "V(a,b)", v_eps=1e-4)
    '(2.0*tanh((V(a,b))/0.0001) + 0.5*(V(a,b)))'
    >>> friction_expression(0.4, 0.0, "V(a,b)", v_eps=1e-4, normal="i(LK2)")
    '(0.4*max(i(LK2),0)*tanh((V(a,b))/0.0001))'
    """
    viscous = f" + {c!r}*({w})" if c else ""
    pressed = f"*max({normal},0)" if normal is not None else ""
    return f"({fk!r}{pressed}*tanh(({w})/{v_eps!r}){viscous})"


def wrap(line: str, width: int = 200) -> list[str]:
    """A long card cut at spaces into ngspice continuation lines (``+ ...``).

    >>> wrap("B1 a b I={1 + 2 + 3}", width=12)
    ['B1 a b I={1', '+ + 2 + 3}']
    """
    out: list[str] = []
    current = ""
    for word in line.split(" "):
        if current and len(current) + 1 + len(word) > width:
            out.append(current)
            current = "+ " + word
        else:
            current = f"{current} {word}" if current else word
    out.append(current)
    return out


def stop_expression(k: float, d: float, gap: float, sides: int, e: str, w: str) -> str:
    """A stop's force with a dashpot's sign (``f = -`` the force on node a): in contact
    past ``e < -gap`` (and ``e > gap`` when two-sided), ``k`` times the penetration plus
    ``d`` times its rate, never pulling (``max(0, ...)``), else 0.

    >>> stop_expression(1e4, 20.0, 0.05, 1, "V(x)", "V(a,0)")
    '((V(x)) < -0.05 ? -max(0, 10000.0*(-0.05-(V(x))) - 20.0*(V(a,0))) : 0)'
    """
    closing = f"-max(0, {k!r}*({-gap!r}-({e})) - {d!r}*({w}))"
    opening = f"max(0, {k!r}*(({e})-{gap!r}) + {d!r}*({w}))" if sides == 2 else "0"
    if sides == 2:
        opening = f"(({e}) > {gap!r} ? {opening} : 0)"
    return f"(({e}) < {-gap!r} ? {closing} : {opening})"
