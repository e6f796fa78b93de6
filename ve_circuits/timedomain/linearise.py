"""Linearising smooth nonlinear elements about an operating point (``ss``/``tf --at``).

Each smooth element becomes the linear element of its letter with its tangent value at
the operating point: a spring ``k = f'(e0)``, a dashpot ``c = f'(w0)``, an orifice
``R = d(dp)/dQ = lam + 2 k |Q0|``, a gas chamber ``C = dw/dp = (V - w0) / (n P(w0))``
(absolute ``P``).  The result is the small-signal network: deviations from the operating
point, the operating point's own constant forces, flows and pressures left out.

The operating point is given (``x(K1)=0.01``: a spring's stretch; ``v(D1)=...``: a
dashpot's velocity; ``q(R1)=...`` or ``p(R1)=...``: an orifice's flow or pressure drop;
``w(C1)=...`` or ``p(C1)=...``: a chamber's volume taken in or gauge pressure), or it is
the **equilibrium** of the netlist with every source at its DC value (a ``SIN``'s offset,
a ``PULSE``'s or ``PWL``'s value at ``t = 0``), found by Newton's method on
``f(x, u0) = 0`` from rest (:func:`scipy.optimize.root`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np
import sympy as sp

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import kind_for
from ve_circuits.netlist.parser import Element, Netlist
from ve_circuits.units import STANDARD_ATMOSPHERE as ATMOSPHERE

__all__ = ["linearised"]

_VARIABLE = {"spring": ("x",), "dashpot": ("v",), "orifice": ("q", "p"), "gas": ("w", "p")}
_UNIT = {"x": "m", "v": "m/s", "q": "m^3/s", "p": "Pa", "w": "m^3"}
_TANGENT_UNIT = {"spring": "N/m", "dashpot": "N*s/m", "orifice": "Pa*s/m^3", "gas": "m^3/Pa"}


def _dc(e: Element) -> float:
    spec = e.source
    if spec is None or spec.kind == "DC":
        return float(sp.sympify(e.value))
    if spec.kind == "SIN":
        return float(sp.sympify(spec.args[0]))
    if spec.kind in ("PULSE", "PWL"):
        return float(sp.sympify(spec.args[0] if spec.kind == "PULSE" else spec.args[1]))
    raise AnalysisError(f"source {e.name} ({spec.kind}) has no DC value for the equilibrium: "
                        "give the operating point with --at NAME=VALUE")


def _equilibrium(net, numeric: Netlist) -> tuple[np.ndarray, np.ndarray]:
    from scipy.optimize import root

    sys_ = net.system
    u0 = np.array([_dc(numeric.element(name)) for name in net.inputs])
    nz = sys_.A.shape[0] + len(sys_.stateful)

    def fun(z):
        v, _ = sys_.sources(z, u0)
        return sys_.rhs(z, u0, v)

    def jac(z):
        v, slopes = sys_.sources(z, u0)
        return sys_.jacobian(z, u0, v, slopes)

    rest = fun(np.zeros(nz))
    if not np.any(rest):  # at rest already (the sources' DC values hold it there)
        return np.zeros(nz), u0
    sol = root(fun, np.zeros(nz), jac=jac, method="hybr", options={"xtol": 1e-13})
    scale = max(1.0, float(np.abs(rest).max()))
    if not sol.success or float(np.abs(fun(sol.x)).max()) > 1e-9 * scale:
        left = float(np.abs(fun(sol.x)).max())
        flat = [law.name for law in sys_.laws if law.kind == "orifice" and law.params[1] == 0]
        why = (f"; orifice {', '.join(flat)} has no laminar part, so at zero flow (where an "
               "equilibrium without a flow source has it) its law dp = k Q|Q| is flat and its "
               "small-signal resistance 0: give lam=, or an operating flow --at q(...)="
               if flat else "")
        raise AnalysisError(f"no equilibrium found from rest (the root finder, Powell's "
                            f"hybrid method, stalled with a residual of {left:.3g} against "
                            f"{scale:.3g} at rest){why}; give the operating point with --at "
                            "NAME=VALUE")
    return sol.x, u0


def _given(net, at: Mapping[str, float]) -> dict[int, tuple[str, float]]:
    index = {law.name: j for j, law in enumerate(net.system.laws)}
    out: dict[int, tuple[str, float]] = {}
    for key, value in at.items():
        head, _, rest = key.replace(" ", "").partition("(")
        name = rest[:-1].upper()
        if name not in index or not rest.endswith(")"):
            raise AnalysisError(f"--at {key}: not a smooth element's operating variable (the "
                                f"smooth elements: {', '.join(index)})")
        law = net.system.laws[index[name]]
        if head.lower() not in _VARIABLE[law.kind]:
            raise AnalysisError(f"--at {key}: a {law.kind} takes "
                                f"{' or '.join(v + '(' + name + ')' for v in _VARIABLE[law.kind])}")
        if not np.isfinite(value):
            raise AnalysisError(f"--at {key}: expected a finite number")
        out[index[name]] = (head.lower(), float(value))
    missing = [law.name for j, law in enumerate(net.system.laws) if j not in out]
    if missing:
        raise AnalysisError(f"--at gives no operating point for {', '.join(missing)} (give "
                            "every smooth element's, or none for the equilibrium)")
    return out


def _point(law, what: str, value: float) -> float:
    """The law's own variable (stretch, velocity, pressure drop, volume) at the point."""
    if law.kind == "orifice" and what == "q":
        k, lam = law.params
        return lam * value + k * value * abs(value)
    if law.kind == "gas" and what == "p":
        volume, p0, n = law.params
        if not value > -ATMOSPHERE:
            raise AnalysisError(f"--at p({law.name}): below vacuum")
        return volume * (1 - ((p0 + ATMOSPHERE) / (value + ATMOSPHERE)) ** (1 / n))
    return value


def linearised(netlist: Netlist, *, at: Mapping[str, float] | None = None,
               values: Mapping[str, object] | None = None) -> tuple[Netlist, list[str]]:
    """The small-signal linear netlist of ``netlist`` at an operating point, and notes.

    Raises
    ------
    AnalysisError
        No smooth element; an operating point not given for every element (when given);
        no equilibrium found; an orifice without a laminar part at zero flow (its
        small-signal resistance is 0).

    Examples
    --------
    A Duffing spring ``f = 100 e + 1e4 e^3`` at ``e = 0.1`` m: ``k = 100 + 3e4 * 0.01 = 400``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> lin, notes = linearised(parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e4"),
    ...                         at={"x(K1)": 0.1})
    >>> round(float(lin.element("K1").value), 9)
    400.0
    """
    from ve_circuits.timedomain.netsmooth import smooth_system

    numeric = netlist.numeric(values)
    net = smooth_system(numeric, outputs=[])
    sys_ = net.system
    if at:
        given = _given(net, at)
        points = {j: _point(sys_.laws[j], *given[j]) for j in given}
        where = "the given operating point"
    else:
        z0, u0 = _equilibrium(net, numeric)
        v, _ = sys_.sources(z0, u0)
        reads = sys_.Cy @ z0[:sys_.A.shape[0]] + sys_.Duy @ u0 + sys_.Dvy @ v
        n = sys_.A.shape[0]
        points = {j: (z0[n + sys_.stateful.index(j)] if law.stateful else reads[j])
                  for j, law in enumerate(sys_.laws)}
        shown = ", ".join(f"{name} = {value:.6g}" for name, value in zip(net.inputs, u0,
                                                                           strict=True))
        where = f"the equilibrium with the sources at their DC values ({shown or 'none'})"
    replaced, said = {}, []
    for j, law in enumerate(sys_.laws):
        e = numeric.element(law.name)
        x = float(points[j])
        if law.kind == "orifice" and law.params[1] == 0 and x == 0:
            raise AnalysisError(f"orifice {law.name} at zero flow with no laminar part: its "
                                "small-signal resistance is 0 (dp = k Q|Q| is flat there); "
                                "give lam= or an operating flow --at q(...)=")
        what = {"spring": "x", "dashpot": "v", "orifice": "p", "gas": "w"}[law.kind]
        value, noun = _finite_tangent(law, x, what)
        replaced[law.name] = replace(e, kind=kind_for(e.kind.domain, e.kind.letter),
                                     value=sp.Float(value, 17), source=None)
        said.append(f"{law.name} at {what}({law.name}) = {x:.6g} {_UNIT[what]}: {noun} "
                    f"{value:.6g} {_TANGENT_UNIT[law.kind]}")
    elements = tuple(replaced.get(e.name, e) for e in numeric.elements)
    linear = replace(numeric, elements=elements)
    return linear, [f"linearised about {where}: " + "; ".join(said) +
                    " (the small-signal network: deviations from that point)"]


def _finite_tangent(law, x: float, what: str) -> tuple[float, str]:
    """:func:`_tangent` of ``law`` at its variable ``x``, refused when it is no finite
    number (a polynomial's terms past floating point's range, a gas chamber's whole
    volume taken in)."""
    try:
        value, noun = _tangent(law, law.slope(x))
    except (OverflowError, ZeroDivisionError):
        value, noun = float("inf"), ""
    if not np.isfinite(value):
        raise AnalysisError(f"{law.name} at {what}({law.name}) = {x:.6g} {_UNIT[what]}: its "
                            "tangent is not a finite number there (its law leaves floating "
                            "point's range, or the chamber's whole volume is taken in); give an "
                            "operating point within the element's working range (--at)")
    return value, noun


def _tangent(law, slope: float) -> tuple[float, str]:
    if law.kind == "spring":
        return slope, "tangent stiffness"
    if law.kind == "dashpot":
        return slope, "tangent damping"
    if law.kind == "orifice":
        return 1.0 / slope, "small-signal resistance"
    return 1.0 / slope, "small-signal compliance"
