"""Exact transfer functions by a direct Laplace-domain nodal solve.

Independent of the state-space assembly: modified nodal analysis in ``s``
(node across variables plus one through variable per across source), every
row multiplied by ``s`` so the matrix is polynomial, and Cramer's rule with
fraction-free determinants over a polynomial ring.  One output is a bordered
determinant: ``w^T M^-1 b = -det([[M, b], [w^T, 0]]) / det(M)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from .elements import Role
from .errors import AnalysisError
from .netlist import FRAME, Netlist
from .outputs import Output, parse_output
from .statespace import s
from .topology import check_network

__all__ = ["TransferFunction", "transfer_function"]


@dataclass(frozen=True)
class TransferFunction:
    """An exact transfer function ``num(s)/den(s)`` from one input to one output.

    ``num`` and ``den`` are sympy polynomials in ``s`` (as expressions) with no
    common factor; each coefficient is collected and factored in the parameters.
    """

    input: str
    output: str
    num: sp.Expr
    den: sp.Expr

    @property
    def expr(self) -> sp.Expr:
        return self.num / self.den

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        free = (self.num.free_symbols | self.den.free_symbols) - {s}
        return tuple(sorted(free, key=str))

    def subs(self, values: Mapping[str | sp.Symbol, object]) -> TransferFunction:
        """Replace parameters by numbers (exactly) and cancel again."""
        table = {sp.Symbol(k) if isinstance(k, str) else k: sp.nsimplify(v, rational=True)
                 if isinstance(v, float) else sp.sympify(v) for k, v in values.items()}
        return _make(self.input, self.output, self.num.subs(table, simultaneous=True),
                     self.den.subs(table, simultaneous=True))

    def _numeric_polys(self) -> tuple[np.ndarray, np.ndarray]:
        if self.parameters:
            names = ", ".join(str(p) for p in self.parameters)
            raise AnalysisError(f"parameters {names} have no value; numbers are needed here "
                                "(give .param values or --param NAME=VALUE)")
        num = [float(c) for c in sp.Poly(self.num, s).all_coeffs()]
        den = [float(c) for c in sp.Poly(self.den, s).all_coeffs()]
        return np.array(num), np.array(den)

    def poles(self) -> np.ndarray:
        """Roots of the denominator (numeric parameters needed)."""
        return np.roots(self._numeric_polys()[1])

    def zeros(self) -> np.ndarray:
        """Roots of the numerator (numeric parameters needed)."""
        return np.roots(self._numeric_polys()[0])

    def dc_gain(self) -> sp.Expr:
        """Value at ``s = 0`` (``zoo`` for a pole at the origin)."""
        den0 = self.den.subs(s, 0)
        if den0 == 0:
            return sp.zoo
        return sp.cancel(self.num.subs(s, 0) / den0)

    @property
    def is_proper(self) -> bool:
        return bool(sp.degree(self.num, s) <= sp.degree(self.den, s))

    def to_sympy(self):
        """A ``sympy.physics.control.TransferFunction``."""
        from sympy.physics.control import TransferFunction as SympyTF

        return SympyTF(self.num, self.den, s)

    def to_scipy(self):
        """A ``scipy.signal.TransferFunction`` (numeric parameters needed)."""
        from scipy import signal

        num, den = self._numeric_polys()
        if len(num) > len(den):
            raise AnalysisError(f"{self.output}/{self.input} is improper (numerator degree "
                                f"{len(num) - 1} > denominator degree {len(den) - 1}); "
                                "scipy.signal cannot represent it")
        return signal.TransferFunction(num, den)


def _collect(poly: sp.Expr) -> sp.Expr:
    p = sp.Poly(poly, s)
    return sp.Add(*(sp.factor(c) * s**k for (k,), c in zip(p.monoms(), p.coeffs(), strict=True)))


def _make(input: str, output: str, num: sp.Expr, den: sp.Expr) -> TransferFunction:
    ratio = sp.cancel(sp.together(num / den))
    n, d = sp.fraction(ratio)
    if d == 0:
        raise AnalysisError(f"{output}/{input}: the network equations are singular")
    # Normalise the sign so the highest power of s in the denominator has a positive
    # (leading-term) coefficient, then collect coefficients in the parameters.
    lead = sp.Poly(d, s).LC()
    if sp.Poly(lead, *sorted(lead.free_symbols, key=str) or [s]).LC() < 0:
        n, d = -n, -d
    return TransferFunction(input, output, _collect(sp.expand(n)), _collect(sp.expand(d)))


class _Nodal:
    def __init__(self, netlist: Netlist) -> None:
        self.netlist = netlist
        self.nodes = [n for n in netlist.nodes if n != FRAME]
        self.sources = [e for e in netlist.elements if e.role is Role.A_SOURCE]
        self.size = len(self.nodes) + len(self.sources)
        self.node_index = {n: i for i, n in enumerate(self.nodes)}
        self.source_index = {e.name: len(self.nodes) + i for i, e in enumerate(self.sources)}
        M = sp.zeros(self.size, self.size)
        for element in netlist.elements:
            coef = element.kind.coefficient(sp.sympify(element.value))
            role = element.role
            if role in (Role.A_STORE, Role.DISSIPATOR, Role.T_STORE):
                # s * (through/across): mass C s^2, dashpot G s, spring k
                y = {Role.A_STORE: coef * s**2, Role.DISSIPATOR: coef * s,
                     Role.T_STORE: coef}[role]
                self._stamp(M, element.a, element.b, y)
            elif role is Role.A_SOURCE:
                k = self.source_index[element.name]
                for node, sign in ((element.a, 1), (element.b, -1)):
                    if node != FRAME:
                        M[self.node_index[node], k] += sign  # unknown is s * through
                        M[k, self.node_index[node]] += sign
        self.M = M

    def _stamp(self, M: sp.Matrix, a: str, b: str, y: sp.Expr) -> None:
        ia = self.node_index.get(a)
        ib = self.node_index.get(b)
        if ia is not None:
            M[ia, ia] += y
        if ib is not None:
            M[ib, ib] += y
        if ia is not None and ib is not None:
            M[ia, ib] -= y
            M[ib, ia] -= y

    def rhs(self, source: str) -> sp.Matrix:
        element = self.netlist.element(source)
        b = sp.zeros(self.size, 1)
        if element.role is Role.A_SOURCE:
            b[self.source_index[element.name], 0] = s if element.kind.integrated else 1
        else:  # KCL rows carry s * (injected through variable)
            inj = -element.kind.through_sign * s
            if element.a != FRAME:
                b[self.node_index[element.a], 0] += inj
            if element.b != FRAME:
                b[self.node_index[element.b], 0] -= inj
        return b

    def functional(self, out: Output, source: str) -> tuple[sp.Matrix, sp.Expr]:
        """Row w and constant c with output = w . unknowns + c * input."""
        w = sp.zeros(1, self.size)
        const = sp.Integer(0)

        def across(a: str, b: str, scale: sp.Expr) -> None:
            if a != FRAME:
                w[0, self.node_index[a]] += scale
            if b != FRAME:
                w[0, self.node_index[b]] -= scale

        if out.variable == "across":
            across(out.a, out.b, s**out.order)
            return w, const
        element = self.netlist.element(out.element)
        sign = element.kind.output_sign * s**out.order
        coef = element.kind.coefficient(sp.sympify(element.value))
        role = element.role
        if role is Role.A_STORE:
            across(element.a, element.b, sign * coef * s)
        elif role is Role.DISSIPATOR:
            across(element.a, element.b, sign * coef)
        elif role is Role.T_STORE:
            across(element.a, element.b, sign * coef / s)
        elif role is Role.A_SOURCE:
            w[0, self.source_index[element.name]] += sign / s
        elif element.name == self.netlist.element(source).name:
            const = sign * element.kind.through_sign
        return w, const


def _domain_det(M: sp.Matrix) -> sp.Expr:
    if M.shape == (0, 0):
        return sp.Integer(1)
    dm = DomainMatrix.from_Matrix(M)
    return dm.domain.to_sympy(dm.det())


def transfer_function(netlist: Netlist, input: str, output: str, *,
                      values: Mapping[str, object] | None = None) -> TransferFunction:
    """Exact transfer function from a source to an output by a Laplace nodal solve.

    Parameters
    ----------
    netlist : a parsed netlist.
    input : the source element (``"F1"``).
    output : an output name (``"x(mid)"``).
    values : parameters to replace by numbers first; the others stay symbols.

    Examples
    --------
    >>> from ve_circuits.netlist import parse_netlist
    >>> net = parse_netlist(".param m=1 c=2 k=4\\nM1 a m\\nD1 a 0 c\\nK1 a 0 k\\nF1 a 0 1")
    >>> tf = transfer_function(net, "F1", "x(a)")
    >>> tf.num, tf.den
    (1, c*s + k + m*s**2)
    >>> transfer_function(net, "F1", "x(a)", values={"m": 1, "c": 2, "k": 4}).poles()
    array([-1.+1.73205081j, -1.-1.73205081j])
    """
    if values:
        netlist = netlist.with_values(values)
    check_network(netlist)
    if not netlist.has_element(input) or not netlist.element(input).kind.is_source:
        names = ", ".join(e.name for e in netlist.sources) or "none"
        raise AnalysisError(f"unknown input {input!r}: expected a source element of "
                            f"{netlist.source} ({names})")
    source = netlist.element(input).name
    out = parse_output(output, netlist)
    nodal = _Nodal(netlist)
    b = nodal.rhs(source)
    w, const = nodal.functional(out, source)
    # Scale w so it is polynomial; divide the result by the same power of s.
    shift = 2
    wp = (w * s**shift).applyfunc(sp.cancel)
    bordered = nodal.M.row_join(b).col_join(wp.row_join(sp.zeros(1, 1)))
    den = _domain_det(nodal.M)
    if den == 0:
        raise AnalysisError("the network equations are singular (no unique solution)")
    num = -_domain_det(bordered)
    ratio_num = num + const * den * s**shift
    return _make(source, out.name, ratio_num, den * s**shift)
