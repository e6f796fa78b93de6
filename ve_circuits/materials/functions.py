"""Material functions of any two-terminal network: operator, G(t), J(t), E*(w), spectra.

A displacement ``eps`` imposed between the port nodes ``a`` and ``b`` and the
force ``sigma`` it takes are related by the network's operator (the
stress-strain relation of rheology)::

    P(s) sigma(s) = Q(s) eps(s),        E(s) = Q(s) / P(s)

``E(s)`` is computed exactly by the Laplace nodal solve of
:func:`ve_circuits.analysis.laplace.transfer_function`, with a displacement
source on the port.  From it, with ``^`` the Laplace transform:

* relaxation modulus ``G(t)``: the force after a unit displacement step,
  ``G^(s) = E(s)/s``;
* creep compliance ``J(t)``: the displacement after a unit force step,
  ``J^(s) = 1/(s E(s))``; so ``G^(s) J^(s) = 1/s^2`` and
  ``int_0^t G(t-u) J(u) du = t``;
* complex modulus ``E*(w) = E(i w) = E'(w) + i E''(w)``, loss tangent
  ``tan delta = E''/E'``;
* relaxation spectrum ``G(t) = E_e + sum E_i exp(-t/tau_i) [+ eta delta(t) + m delta'(t)]``
  and retardation spectrum ``J(t) = J_g + t/eta_f + sum J_j (1 - exp(-t/lambda_j))``;
* glassy (``w -> oo``) and rubbery (``w -> 0``) moduli.

Units.  A network's "modulus" is force per displacement, N/m (and its
viscosities N s/m).  Given a geometry (cross-section area A [m^2] and length
L [m] of a specimen), moduli are multiplied by ``L/A`` and reported in Pa
(compliances in 1/Pa).  The library models' parameters are moduli in Pa
exactly when ``A/L = 1 m``.

Symbolic or numeric: the results are exact sympy expressions in the
network's parameter symbols; with ``numeric=True`` (or ``values=``) the
``.param`` numbers go in first.  The time functions need the roots of a
polynomial: when a factor of degree > 2 has symbolic coefficients they have
no closed form, and the time-domain results say so (give numbers).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import cached_property

import numpy as np
import sympy as sp

from ve_circuits.analysis.laplace import transfer_function
from ve_circuits.analysis.statespace import s
from ve_circuits.errors import AnalysisError
from ve_circuits.materials.roots import interlaced_roots
from ve_circuits.netlist.elements import Domain, kind_for
from ve_circuits.netlist.parser import FRAME, Element, Location, Netlist, SourceSpec

__all__ = [
    "Geometry",
    "MaterialFunctions",
    "Spectrum",
    "check_material_size",
    "material_functions",
    "t",
    "w",
]

#: The budget of ``material`` / ``equivalent``: springs, dashpots and masses in the network
#: (a 50-arm chain is 101 and takes ~7 s; the exact Laplace solve grows fast beyond).
MAX_MATERIAL_ELEMENTS = 120

t = sp.Symbol("t", positive=True)
w = sp.Symbol("omega", positive=True)
_PROBE = "S_PORT"


@dataclass(frozen=True)
class Geometry:
    """A specimen's cross-section ``area`` [m^2] and ``length`` [m]: modulus [Pa] = k L/A."""

    area: float
    length: float

    def __post_init__(self) -> None:
        for name in ("area", "length"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, numbers.Real)
                                               and math.isfinite(value) and value > 0):
                raise AnalysisError(f"geometry {name} must be a positive number, got {value!r}")

        ratio = self.length / self.area  # both finite and positive: the ratio may overflow
        if not (GEOMETRY_RANGE[0] <= self.area <= GEOMETRY_RANGE[1]
                and GEOMETRY_RANGE[0] <= self.length <= GEOMETRY_RANGE[1]
                and GEOMETRY_RANGE[0] <= ratio <= GEOMETRY_RANGE[1]):
            raise AnalysisError(
                f"geometry area {self.area:g} m^2, length {self.length:g} m: the moduli in Pa "
                f"are k x length/area = k x {self.length:g}/{self.area:g} 1/m, beyond floating "
                "point (area, length and their ratio must lie in 1e-300..1e300)")

    @property
    def factor(self) -> sp.Expr:
        """``L/A`` [1/m], exact for the numbers given.

        >>> Geometry(area=1e-60, length=1.0).factor
        1000000000000000000000000000000000000000000000000000000000000
        """
        return _exact(self.length) / _exact(self.area)


#: Area, length and their ratio L/A: the magnitudes floating point carries (netlist.expr).
GEOMETRY_RANGE = (1e-300, 1e300)


def _exact(value: float) -> sp.Rational:
    """The simplest rational sympy finds for ``value`` when it is that number to 1e-15,
    else the float's decimal exactly (``nsimplify`` gives 0 for 1e-50: an area of 1e-50
    m^2 once made L/A = zoo and Q(s) = zoo*s)."""
    near = sp.nsimplify(value)
    if near != 0 and abs(float(near) - value) <= 1e-15 * abs(value):
        return sp.Rational(near)
    return sp.Rational(repr(float(value)))


@dataclass(frozen=True)
class Spectrum:
    """A discrete relaxation (or retardation) spectrum.

    ``times`` are the relaxation times tau_i (retardation times lambda_j) [s],
    ``weights`` the moduli E_i (compliances J_j) of each, ``constant`` the
    equilibrium modulus E_e (the glassy compliance J_g), ``linear`` the
    impulsive viscosity eta of ``eta delta(t)`` in G (the fluidity 1/eta_f of
    ``t/eta_f`` in J), ``inertia`` the mass of ``m delta'(t)`` in G (0 for J).
    """

    kind: str
    times: tuple[sp.Expr, ...]
    weights: tuple[sp.Expr, ...]
    constant: sp.Expr
    linear: sp.Expr
    inertia: sp.Expr = sp.S.Zero


@dataclass(frozen=True)
class _Term:
    """``coef * t**power / power! * exp(root*t)`` (``root`` may be 0)."""

    root: sp.Expr
    power: int
    coef: sp.Expr


@dataclass(frozen=True)
class _Inverse:
    """Inverse Laplace transform of a rational function: impulses plus exponential terms."""

    impulses: tuple[sp.Expr, ...]  # coefficient of delta^(k)(t), k = 0, 1, ...
    terms: tuple[_Term, ...]

    def expr(self) -> sp.Expr:
        out = sum((c * sp.DiracDelta(t, k) if k else c * sp.DiracDelta(t)
                   for k, c in enumerate(self.impulses) if c != 0), sp.Integer(0))
        seen: set[int] = set()
        for i, term in enumerate(self.terms):
            if i in seen:
                continue
            base = t**term.power / sp.factorial(term.power)
            coef = None
            root = complex(term.root) if term.root.is_number else 0j
            if abs(root.imag) > 0 and term.root.has(sp.Float):
                # a numeric complex pair: 2 Re(c exp(r t)), written with cos and sin
                mate = next((j for j, o in enumerate(self.terms) if j > i and j not in seen
                             and o.power == term.power and o.root.is_number
                             and abs(complex(o.root) - root.conjugate()) < 1e-20 * abs(root)),
                            None)
                if mate is not None:
                    seen.add(mate)
                    c = complex(term.coef)
                    a, b = sp.Float(root.real, 30), sp.Float(abs(root.imag), 30)
                    sign = 1 if root.imag > 0 else -1
                    coef = sp.exp(a * t) * (2 * sp.Float(c.real, 30) * sp.cos(b * t)
                                            - 2 * sign * sp.Float(c.imag, 30) * sp.sin(b * t))
            out += base * (coef if coef is not None else term.coef * sp.exp(term.root * t))
        return out


def _linear_factors(den: sp.Poly) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """``den = lead * prod (s - r)**m``: the lead and the (root, multiplicity) list."""
    lead, factors = sp.factor_list(den)
    roots: list[tuple[sp.Expr, int]] = []
    for f, mult in factors:
        f = sp.Poly(f, s)
        lead *= f.LC()
        if f.degree() <= 2:
            found = sp.roots(f.monic(), s)
            if sum(found.values()) != f.degree():
                raise AnalysisError(f"cannot find the roots of {f.as_expr()}")
            roots += [(sp.simplify(r), m * mult) for r, m in found.items()]
        elif f.free_symbols - {s}:
            raise AnalysisError(
                f"the time functions need the roots of {sp.factor(f.as_expr())}, a polynomial of "
                f"degree {f.degree()} in s with symbolic coefficients, which have no closed form:"
                " give the parameters numbers (numeric=True or values=...)")
        else:  # irreducible over the rationals, so its roots are simple
            try:
                found = sp.Poly(f, s).nroots(n=30, maxsteps=200)
            except sp.polys.polyerrors.PolynomialError as err:
                raise AnalysisError(f"cannot find the roots of a degree-{f.degree()} "
                                    f"polynomial ({err})") from None
            except Exception as err:  # mpmath.NoConvergence is not exported by sympy
                if type(err).__name__ != "NoConvergence":
                    raise
                raise AnalysisError(
                    f"the roots of a degree-{f.degree()} factor of the operator did not "
                    "converge: a network with masses or complex modes (a spring-dashpot "
                    "network's roots are bracketed, never this)") from None
            roots += [(sp.Float(r, 30) if abs(sp.im(r)) < 1e-28 else r, mult) for r in found]
    return lead, roots


def _fractions(poly: sp.Poly) -> list[Fraction]:
    """The coefficients of a numeric polynomial from ``s^0`` up, exactly."""
    out = []
    for c in reversed(poly.all_coeffs()):
        r = sp.Rational(c)
        out.append(Fraction(int(r.p), int(r.q)))
    return out


def _value(coeffs: list[Fraction], x: Fraction) -> Fraction:
    acc = Fraction(0)
    for c in reversed(coeffs):
        acc = acc * x + c
    return acc


def _terms_at(rest: sp.Poly, den: sp.Poly, rates: list[Fraction]) -> tuple[_Term, ...] | None:
    """The exponential terms of ``rest/den`` when its nonzero roots are ``s = -rates``
    (simple; :func:`~ve_circuits.materials.roots.interlaced_roots`), residues in exact
    rational arithmetic at those roots; ``None`` when they do not fit ``den``."""
    d, r = _fractions(den), _fractions(rest)
    k = next(i for i, c in enumerate(d) if c != 0)  # den = s^k D1
    d1 = d[k:]
    if k > 2 or len(d1) - 1 != len(rates):
        return None
    dprime = [i * c for i, c in enumerate(d)][1:]
    terms = []
    for u in rates:
        x = -u
        coef = _value(r, x) / _value(dprime, x)
        terms.append(_Term(sp.Float(sp.Rational(x.numerator, x.denominator), 30), 0,
                           sp.Float(sp.Rational(coef.numerator, coef.denominator), 30)))
    r0, r1 = r[0], (r[1] if len(r) > 1 else Fraction(0))
    e0, e1 = d1[0], (d1[1] if len(d1) > 1 else Fraction(0))
    if k == 1:
        terms.append(_Term(sp.Integer(0), 0, sp.Rational((r0 / e0).numerator,
                                                       (r0 / e0).denominator)))
    elif k == 2:  # t r(0)/D1(0) + d/ds (r/D1) at 0
        slope = (r1 * e0 - r0 * e1) / e0**2
        terms += [_Term(sp.Integer(0), 1, sp.Rational((r0 / e0).numerator,
                                                       (r0 / e0).denominator)),
                  _Term(sp.Integer(0), 0, sp.Rational(slope.numerator, slope.denominator))]
    return tuple(terms)


def _inverse_laplace(expr: sp.Expr, rates: list[Fraction] | None = None) -> _Inverse:
    """Exact inverse Laplace transform of a rational function of ``s``.

    ``rates``: the nonzero roots of the denominator are ``s = -rates`` (found by
    bracketing; then no factorisation is needed).
    """
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    num, den = sp.Poly(num, s), sp.Poly(den, s)
    quotient, rest = sp.div(num, den)
    impulses = tuple(sp.factor(c) for c in reversed(quotient.all_coeffs())) \
        if not quotient.is_zero else ()
    if rest.is_zero:
        return _Inverse(impulses, ())
    if rates is not None:
        known = _terms_at(rest, den, rates)
        if known is not None:
            return _Inverse(impulses, known)
    lead, roots = _linear_factors(den)
    terms = []
    for i, (r, m) in enumerate(roots):
        others = sp.Integer(1) * lead
        for j, (rj, mj) in enumerate(roots):
            if j != i:
                others *= (s - rj) ** mj
        part = rest.as_expr() / others
        for k in range(m, 0, -1):  # coefficient of t**(k-1)/(k-1)! exp(r t)
            d = sp.diff(part, s, m - k) if m > k else part
            coef = d.subs(s, r) / sp.factorial(m - k)
            if r.is_Float or r.has(sp.Float):
                coef = sp.N(coef, 30)
            elif not r.has(sp.Pow) or all(p.exp.is_integer for p in r.atoms(sp.Pow)):
                coef = sp.factor(sp.cancel(coef))  # a rational root: tidy exactly
            # (a root with a square root stays as it is: simplifying it costs minutes)
            terms.append(_Term(r, k - 1, coef))
    return _Inverse(impulses, tuple(terms))


def _probe_netlist(netlist: Netlist, a: str, b: str) -> Netlist:
    """The passive part of ``netlist`` with a unit displacement source across the port."""
    if netlist.domain is not Domain.MECHANICAL:
        raise AnalysisError(f"{netlist.source}: material functions need a mechanical netlist "
                            "(make the mechanical analogue first: ve-circuits analog)")
    passive = [e for e in netlist.elements if not e.kind.is_source]
    if not passive:
        raise AnalysisError(f"{netlist.source}: no springs, dashpots or masses")
    nodes = {n for e in passive for n in (e.a, e.b)}  # a mass's b is the frame
    for node in (a, b):
        if node not in nodes:
            raise AnalysisError(f"{netlist.source}: port node {node!r} is not a node of the "
                                f"network (nodes: {', '.join(sorted(nodes))})")
    if a == b:
        raise AnalysisError("the two port nodes are the same node")
    if FRAME not in nodes:  # a floating network: hold its b end
        passive = [replace(e, nodes=tuple(FRAME if n == b else n for n in e.nodes))
                   for e in passive]
        b = FRAME
    kind = kind_for(Domain.MECHANICAL, "S")
    probe = Element(_PROBE, kind, (a, b), sp.Integer(1),
                    Location("<port probe>", 0, f"{_PROBE} {a} {b} 1"), SourceSpec("DC", (1,)))
    return replace(netlist, elements=(*passive, probe))


def check_material_size(netlist: Netlist, *, limit: int = MAX_MATERIAL_ELEMENTS) -> int:
    """The number of springs, dashpots and masses; :class:`AnalysisError` over ``limit``
    (before any work), naming the figure and the option that raises it.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> check_material_size(parse_netlist(".include ve:models.lib\\nX1 a 0 ZENER"))
    3
    """
    count = sum(1 for e in netlist.elements if not e.kind.is_source)
    if count > limit:
        raise AnalysisError(
            f"{netlist.source}: {count} springs, dashpots and masses: over the budget of "
            f"{limit} for exact material functions (a 50-arm chain has 101 and takes ~7 s; "
            "raise it with --max-elements N)")
    return count


def material_functions(netlist: Netlist, port: tuple[str, str] | str = ("a", "b"), *,
                       numeric: bool = False, values: Mapping[str, object] | None = None,
                       geometry: Geometry | None = None) -> MaterialFunctions:
    """The material functions of the network between the two port nodes.

    Parameters
    ----------
    netlist : a mechanical netlist (its sources are ignored).
    port : the two nodes ``(a, b)`` or ``"a,b"``; ``b`` may be the frame ``0``.
    numeric : put in the ``.param`` numbers first.
    values : parameters to replace by numbers first (the others stay symbols).
    geometry : area and length to report Pa; without it moduli are N/m.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".include ve:models.lib\\nX1 a 0 MAXWELL E=E eta=eta")
    >>> mat = material_functions(net, ("a", "0"))
    >>> mat.operator
    (1 + eta*s/E, eta*s)
    >>> mat.relaxation()
    E*exp(-E*t/eta)
    >>> mat.creep()
    t/eta + 1/E
    """
    if isinstance(port, str):
        parts = [p.strip().lower() for p in port.split(",")]
        if len(parts) != 2 or not all(parts):
            raise AnalysisError(f"bad port {port!r}: expected two nodes 'a,b'")
        port = (parts[0], parts[1])
    a, b = (FRAME if p.lower() in ("0", "gnd") else p.lower() for p in port)
    if values:
        netlist = netlist.with_values(values)
    if numeric:
        netlist = netlist.numeric()
    probe = _probe_netlist(netlist, a, b)
    modulus = transfer_function(probe, _PROBE, f"f({_PROBE})").expr
    scale = geometry.factor if geometry is not None else sp.Integer(1)
    num, den = sp.fraction(sp.cancel(sp.together(modulus * scale)))
    if num == 0:
        raise AnalysisError(
            f"{netlist.source}: the network between {a} and {b} carries no force (its modulus "
            "is 0: every path between the ports is open, e.g. a dashpot of zero damping); "
            "there is no material to describe")
    return MaterialFunctions(source=netlist.source, port=(a, b), P=sp.expand(den),
                             Q=sp.expand(num), unit="Pa" if geometry is not None else "N/m")


@dataclass(frozen=True)
class MaterialFunctions:
    """The operator ``P(s) sigma = Q(s) eps`` of a two-terminal network and what follows from it.

    ``unit`` is the modulus unit (``"N/m"``: force per displacement, or
    ``"Pa"`` with a geometry); compliances are in its inverse, viscosities in
    ``unit*s``, times in s.
    """

    source: str
    port: tuple[str, str]
    P: sp.Expr
    Q: sp.Expr
    unit: str = "N/m"

    @property
    def operator(self) -> tuple[sp.Expr, sp.Expr]:
        """``(P, Q)`` as polynomials in ``s``, normalised so that P's lowest coefficient is 1."""
        p, q = sp.Poly(self.P, s), sp.Poly(self.Q, s)
        low = next(c for c in reversed(p.all_coeffs()) if c != 0)

        def norm(poly: sp.Poly) -> sp.Expr:
            return sum((sp.factor(sp.cancel(c / low)) * s**k
                        for k, c in enumerate(reversed(poly.all_coeffs()))), sp.Integer(0))

        return norm(p), norm(q)

    @property
    def order(self) -> tuple[int, int]:
        """Degrees of ``(P, Q)`` in ``s``."""
        return sp.Poly(self.P, s).degree(), sp.Poly(self.Q, s).degree()

    @property
    def modulus(self) -> sp.Expr:
        """The operational modulus ``E(s) = Q(s)/P(s)``."""
        return sp.cancel(self.Q / self.P)

    @property
    def symbols(self) -> frozenset[sp.Symbol]:
        return frozenset((self.P.free_symbols | self.Q.free_symbols) - {s})

    # -- time domain -----------------------------------------------------------

    @cached_property
    def _rates(self) -> tuple[list[Fraction], list[Fraction]] | tuple[None, None]:
        """The moduli of P's and Q's nonzero roots, bracketed (a numeric spring-dashpot
        network: real, negative, interlaced), or ``(None, None)``."""
        if self.symbols or sp.expand(self.Q) == 0:
            return None, None
        p, q = _fractions(sp.Poly(self.P, s)), _fractions(sp.Poly(self.Q, s))
        scale_p = math.lcm(*(c.denominator for c in p))
        scale_q = math.lcm(*(c.denominator for c in q))
        found = interlaced_roots([int(c * scale_p) for c in p], [int(c * scale_q) for c in q])
        return found if found is not None else (None, None)

    @cached_property
    def _relaxation(self) -> _Inverse:
        return _inverse_laplace(self.Q / (s * self.P), self._rates[0])

    @cached_property
    def _creep(self) -> _Inverse:
        if sp.expand(self.Q) == 0:
            raise AnalysisError("the network has zero modulus: no creep compliance")
        return _inverse_laplace(self.P / (s * self.Q), self._rates[1])

    def relaxation(self) -> sp.Expr:
        """``G(t)``: the force after a unit displacement step at ``t = 0`` (``DiracDelta`` terms
        for a dashpot or a mass at the port)."""
        return self._relaxation.expr()

    def creep(self) -> sp.Expr:
        """``J(t)``: the displacement after a unit force step at ``t = 0``."""
        return self._creep.expr()

    # -- frequency domain ------------------------------------------------------

    def complex_modulus(self) -> tuple[sp.Expr, sp.Expr]:
        """``(E'(omega), E''(omega))``, storage and loss moduli, for real parameters."""
        if not self.symbols:  # numbers: polynomial products (factoring takes minutes)
            (qr, qi), (pr, pi) = _parts(self.Q), _parts(self.P)
            den = (pr * pr + pi * pi).as_expr()
            return (qr * pr + qi * pi).as_expr() / den, (qi * pr - qr * pi).as_expr() / den
        num = sp.expand(self.Q.subs(s, sp.I * w) * self.P.subs(s, -sp.I * w))
        den = sp.expand(self.P.subs(s, sp.I * w) * self.P.subs(s, -sp.I * w))
        if den.has(sp.I):
            raise AnalysisError("complex coefficients in the operator")
        return sp.factor(num.coeff(sp.I, 0) / den), sp.factor(num.coeff(sp.I, 1) / den)

    def loss_tangent(self) -> sp.Expr:
        """``tan delta = E''/E'``."""
        if not self.symbols:
            (qr, qi), (pr, pi) = _parts(self.Q), _parts(self.P)
            return (qi * pr - qr * pi).as_expr() / (qr * pr + qi * pi).as_expr()
        e1, e2 = self.complex_modulus()
        return sp.factor(sp.cancel(e2 / e1))

    # -- limits and spectra ----------------------------------------------------

    @property
    def glassy_modulus(self) -> sp.Expr:
        """``E(s -> oo)``: the instantaneous modulus (``oo`` with a dashpot or mass that acts
        at once)."""
        p, q = sp.Poly(self.P, s), sp.Poly(self.Q, s)
        if q.degree() > p.degree():
            return sp.oo
        if q.degree() < p.degree():
            return sp.Integer(0)
        return sp.factor(sp.cancel(q.LC() / p.LC()))

    @property
    def rubbery_modulus(self) -> sp.Expr:
        """``E(0)``: the equilibrium modulus (0 for a fluid)."""
        return sp.factor(sp.cancel(self.modulus.subs(s, 0)))

    def relaxation_spectrum(self) -> Spectrum:
        """Relaxation times and moduli: ``G(t) = E_e + sum E_i exp(-t/tau_i) + ...``."""
        inv = self._relaxation
        if len(inv.impulses) > 2:
            raise AnalysisError("the relaxation modulus has impulses beyond delta'(t)")
        viscosity, inertia = (*inv.impulses, sp.Integer(0), sp.Integer(0))[:2]
        times, weights, constant = _spectrum_terms(inv.terms, "relaxation")
        return Spectrum("relaxation", times, weights, constant, viscosity, inertia)

    def retardation_spectrum(self) -> Spectrum:
        """Retardation times and compliances.

        ``J(t) = J_g + t/eta_f + sum J_j (1 - exp(-t/lambda_j))``.
        """
        inv = self._creep
        if any(c != 0 for c in inv.impulses):
            raise AnalysisError("the creep compliance has impulses (zero glassy modulus)")
        fluidity = sum((term.coef for term in inv.terms if term.root == 0 and term.power == 1),
                       sp.Integer(0))
        if any(term.power > 1 for term in inv.terms):
            raise AnalysisError("the creep compliance grows faster than t")
        plain = [term for term in inv.terms if term.power == 0]
        times, weights, constant = _spectrum_terms(plain, "retardation")
        glassy = sp.factor(constant + sum(weights, sp.Integer(0)))
        return Spectrum("retardation", times, tuple(sp.factor(-x) for x in weights), glassy,
                        sp.factor(fluidity))

    # -- numbers ---------------------------------------------------------------

    def numeric_functions(self) -> tuple[object, object, object]:
        """``(G, J, Estar)`` as numpy functions of ``t`` [s] and ``omega`` [rad/s].

        Impulses (``delta`` terms) are left out: they are zero for ``t > 0``.
        """
        if self.symbols:
            raise AnalysisError("give the parameters numbers first: "
                                + ", ".join(sorted(map(str, self.symbols))))
        return (_numeric_time(self._relaxation), _numeric_time(self._creep),
                _numeric_modulus(self.P, self.Q))


def _parts(poly: sp.Expr) -> tuple[sp.Poly, sp.Poly]:
    """Real and imaginary parts of a real polynomial at ``s = i omega``, as polynomials."""
    coeffs = list(reversed(sp.Poly(poly, s).all_coeffs()))
    re = {k: c * (-1) ** (k // 2) for k, c in enumerate(coeffs) if k % 2 == 0}
    im = {k: c * (-1) ** (k // 2) for k, c in enumerate(coeffs) if k % 2 == 1}

    def poly_of(terms: dict) -> sp.Poly:
        return sp.Poly(sum((c * w**k for k, c in terms.items()), sp.Integer(0)), w)

    return poly_of(re), poly_of(im)


def _spectrum_terms(terms, kind: str) -> tuple[tuple, tuple, sp.Expr]:
    constant = sp.Integer(0)
    times, weights = [], []
    for term in terms:
        if term.root == 0 and term.power == 0:
            constant += term.coef
        elif term.power == 0 and (term.root.is_real is not False) and \
                (term.root.is_negative or not term.root.is_number):
            times.append(sp.factor(-1 / term.root) if not term.root.is_Float else -1 / term.root)
            weights.append(term.coef)
        else:
            raise AnalysisError(
                f"not a {kind} spectrum: the {'modulus' if kind == 'relaxation' else 'compliance'}"
                f" has a term t^{term.power} exp({sp.N(term.root, 6)} t) (a complex or repeated "
                "root: inertia inside the network, or equal times)")
    return tuple(times), tuple(weights), sp.factor(constant)


def _numeric_time(inv: _Inverse):
    roots = np.array([complex(term.root) for term in inv.terms])
    coefs = np.array([complex(term.coef) for term in inv.terms])
    powers = np.array([term.power for term in inv.terms])
    fact = np.array([math.factorial(int(p)) for p in powers])

    def f(times):
        tt = np.asarray(times, dtype=float)[..., None]
        val = (coefs * tt**powers / fact * np.exp(roots * tt)).sum(axis=-1)
        return val.real

    return f


def _numeric_modulus(P: sp.Expr, Q: sp.Expr):
    p = np.array([complex(c) for c in sp.Poly(P, s).all_coeffs()])
    q = np.array([complex(c) for c in sp.Poly(Q, s).all_coeffs()])

    def f(omega):
        iw = 1j * np.asarray(omega, dtype=float)
        return np.polyval(q, iw) / np.polyval(p, iw)

    return f
