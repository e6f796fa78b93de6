"""Exact transfer functions by a direct Laplace-domain nodal solve.

Independent of the state-space assembly: modified nodal analysis in ``s``
(node across variables plus one through variable per across source), every
row multiplied by ``s`` so the matrix is polynomial, and Cramer's rule with
fraction-free determinants over a polynomial ring.  One output is a bordered
determinant: ``w^T M^-1 b = -det([[M, b], [w^T, 0]]) / det(M)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix

from ve_circuits.analysis.health import check_numerical_health
from ve_circuits.analysis.ladder import LadderForm, Tridiagonal, path_order
from ve_circuits.analysis.statespace import s
from ve_circuits.checks import check_mapping, check_netlist, check_text
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Role, refuse_switches
from ve_circuits.netlist.outputs import Output, parse_output
from ve_circuits.netlist.parser import FRAME, Netlist
from ve_circuits.netlist.topology import check_network

__all__ = ["LadderForm", "NumericFactors", "TransferFunction", "check_scales", "ladder_form",
           "numeric_factors", "numeric_factors_all", "transfer_function"]


@dataclass(frozen=True)
class TransferFunction:
    """An exact transfer function ``num(s)/den(s)`` from one input to one output.

    ``num_coeffs`` and ``den_coeffs`` are the polynomial coefficients, highest
    power of ``s`` first; num and den have no common factor, the denominator's
    leading coefficient has a positive leading term, and each coefficient is
    collected (and, when small, factored) in the parameters.

    ``realisation``: the netlist it was computed from, kept by
    :func:`transfer_function` (and :meth:`subs`) so that :meth:`poles` and
    :meth:`zeros` of a numeric transfer function come from eigenvalues of its
    minimal realisation (:func:`numeric_factors`), never from roots of the
    expanded coefficients (which lose all accuracy from about 15 masses).
    """

    input: str
    output: str
    num_coeffs: tuple[sp.Expr, ...]
    den_coeffs: tuple[sp.Expr, ...]
    realisation: Netlist | None = field(default=None, compare=False, repr=False)

    @property
    def num(self) -> sp.Expr:
        return _poly_expr(self.num_coeffs)

    @property
    def den(self) -> sp.Expr:
        return _poly_expr(self.den_coeffs)

    @property
    def expr(self) -> sp.Expr:
        return self.num / self.den

    @property
    def parameters(self) -> tuple[sp.Symbol, ...]:
        free: set[sp.Symbol] = set()
        for c in (*self.num_coeffs, *self.den_coeffs):
            free |= c.free_symbols
        return tuple(sorted(free, key=str))

    def subs(self, values: Mapping[str | sp.Symbol, object]) -> TransferFunction:
        """Replace parameters by numbers (exactly) and cancel again."""
        table = {sp.Symbol(k) if isinstance(k, str) else k: sp.nsimplify(v, rational=True)
                 if isinstance(v, float) else sp.sympify(v) for k, v in values.items()}
        out = transfer_of(self.input, self.output, self.num.subs(table, simultaneous=True),
                    self.den.subs(table, simultaneous=True))
        net = self.realisation
        if net is not None:
            try:
                net = net.with_values({str(k): v for k, v in table.items()})
            except (KeyError, ValueError):  # a name or value the netlist does not take
                net = None
        return replace(out, realisation=net)

    def _factors(self) -> NumericFactors | None:
        """Poles and zeros from the realisation, or None when there is none (a transfer
        function built by hand, or whose netlist keeps parameters with no number)."""
        net = self.realisation
        if net is None or net.free_symbols:
            return None
        degrees = (len(self.num_coeffs) - 1, len(self.den_coeffs) - 1)
        return numeric_factors(net.numeric(), self.input, self.output, degrees=degrees)

    def _numeric_polys(self) -> tuple[np.ndarray, np.ndarray]:
        if self.parameters:
            names = ", ".join(str(p) for p in self.parameters)
            raise AnalysisError(f"parameters {names} have no value; numbers are needed here "
                                "(give .param values or --param NAME=VALUE)")
        return (np.array([float(c) for c in self.num_coeffs]),
                np.array([float(c) for c in self.den_coeffs]))

    def poles(self) -> np.ndarray:
        """The poles (numeric parameters needed), sorted by real part, then by
        decreasing imaginary part.

        From eigenvalues of the minimal realisation of the netlist (as
        ``tf --numeric`` prints them: :func:`numeric_factors`, exactly
        ``len(den_coeffs) - 1`` of them); only a transfer function with no
        netlist behind it (built by hand) falls back to ``np.roots`` of the
        denominator, which is accurate for low orders only.

        Raises
        ------
        AnalysisError
            A parameter has no number.
        """
        self._numeric_polys()  # every parameter a number, or AnalysisError
        factors = self._factors()
        if factors is None:
            return np.roots(self._numeric_polys()[1])
        return factors.poles

    def zeros(self) -> np.ndarray:
        """The finite zeros (numeric parameters needed), sorted like :meth:`poles`.

        Generalised eigenvalues of the minimal realisation's system pencil
        (:func:`numeric_factors`); ``np.roots`` of the numerator only without a
        netlist behind it, or above :data:`ZEROS_MAX_ORDER` states where the
        pencil is not formed.

        Raises
        ------
        AnalysisError
            A parameter has no number.
        """
        self._numeric_polys()
        factors = self._factors()
        if factors is None or factors.zeros is None:
            return np.roots(self._numeric_polys()[0])
        return factors.zeros

    def dc_gain(self) -> sp.Expr:
        """Value at ``s = 0`` (``zoo`` for a pole at the origin)."""
        den0 = self.den_coeffs[-1]
        if den0 == 0:
            return sp.zoo
        return sp.cancel(self.num_coeffs[-1] / den0)

    @property
    def is_proper(self) -> bool:
        return len(self.num_coeffs) <= len(self.den_coeffs)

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

    def to_control(self):
        """A python-control ``TransferFunction`` (numeric parameters needed; the
        optional extra ``pip install 've_circuits[control]'``)."""
        from ve_circuits.analysis.statespace import python_control

        control = python_control()
        num, den = self._numeric_polys()
        return control.tf(num, den, inputs=[self.input], outputs=[self.output])


def _poly_expr(coeffs: tuple[sp.Expr, ...]) -> sp.Expr:
    top = len(coeffs) - 1
    return sp.Add(*(c * s ** (top - i) for i, c in enumerate(coeffs)))


# Coefficients with more terms than this are left expanded: factoring (even
# factor_terms) on large multivariate polynomials costs far more than the solve.
_FACTOR_TERMS = 8


def _tidy(coef: sp.Expr) -> sp.Expr:
    terms = len(sp.Add.make_args(coef))
    # one term is its own factored form (factor() returns it unchanged, slowly: 0.14 s
    # for a product of 8 symbols among 24 generators)
    return sp.factor(coef) if 1 < terms <= _FACTOR_TERMS else coef


def transfer_of(input: str, output: str, num: sp.Expr, den: sp.Expr) -> TransferFunction:
    """A transfer function from sympy expressions num/den (cancelled here)."""
    n, d = sp.fraction(sp.cancel(sp.together(num / den)))
    if d == 0:
        raise AnalysisError(f"{output}/{input}: the network equations are singular")
    nc = [sp.expand(c) for c in sp.Poly(n, s).all_coeffs()]
    dc = [sp.expand(c) for c in sp.Poly(d, s).all_coeffs()]
    return _finish(input, output, nc, dc)


def _finish(input: str, output: str, nc: list[sp.Expr], dc: list[sp.Expr]) -> TransferFunction:
    # Sign: the denominator's leading coefficient gets a positive leading term.
    lead = dc[0]
    gens = sorted(lead.free_symbols, key=str)
    if (sp.Poly(lead, *gens).LC() if gens else lead) < 0:
        nc, dc = [-c for c in nc], [-c for c in dc]
    return TransferFunction(input, output, tuple(_tidy(c) for c in nc),
                            tuple(_tidy(c) for c in dc))


def _coefficients(poly, ring, s_index: int | None, low: int = 0) -> list[sp.Expr]:
    """Coefficients in s (highest first) of a ring element divided by ``s**low``, as
    sympy expressions."""
    if s_index is None:
        return [poly.as_expr()]
    groups: dict[int, dict[tuple[int, ...], object]] = {}
    for monom, coef in poly.items():
        rest = (*monom[:s_index], 0, *monom[s_index + 1:])
        groups.setdefault(monom[s_index], {})[rest] = coef
    top = max(groups, default=low)
    return [_fast_expr(groups[k], ring) if k in groups else sp.Integer(0)
            for k in range(top, low - 1, -1)]


def _fast_expr(terms: dict[tuple[int, ...], object], ring) -> sp.Expr:
    """The canonical sympy expression of a polynomial given as ``{monomial: coefficient}``.

    Builds each ``Mul`` and the ``Add`` from their arguments already in
    sympy's canonical order (``_from_args``) instead of letting sympy flatten
    and sort every product again: the same expression as ``as_expr()``
    (checked by the tests) in a fraction of the time, which dominated the
    symbolic ladders (70 % of the 8-segment ladder's TF).
    """
    gens = ring.symbols
    domain = ring.domain
    # The factors of a canonical Mul of powers of distinct generators are ordered by
    # class (Symbol or Pow), then by generator: walk the generators in that order
    # instead of sorting every product.
    order = sorted(range(len(gens)), key=lambda i: _compare_key(gens[i]))
    symbol_first = _class_rank(sp.Symbol) < _class_rank(sp.Pow)
    pows: dict[tuple[int, int], tuple[tuple, sp.Expr]] = {}  # (sort key, factor)
    mul_rank = _class_rank(sp.Mul)
    out: list[tuple[tuple, sp.Expr]] = []
    numbers = []
    for monom, coef in terms.items():
        c = domain.to_sympy(coef)
        ones = [i for i in order if monom[i] == 1]
        more = [i for i in order if monom[i] > 1]
        if not ones and not more:
            numbers.append(c)
            continue
        factors = []
        for i in (ones + more if symbol_first else more + ones):
            f = pows.get((i, monom[i]))
            if f is None:
                e = monom[i]
                power = gens[i] if e == 1 else sp.Pow(gens[i], e)
                f = pows[(i, e)] = (_compare_key(power), power)
            factors.append(f)
        if c == 1 and len(factors) == 1:
            out.append(factors[0])
            continue
        args = [f for _, f in factors] if c == 1 else [c, *(f for _, f in factors)]
        keys = [k for k, _ in factors] if c == 1 else [_compare_key(c), *(k for k, _ in factors)]
        out.append(((mul_rank, len(args), tuple(keys)), sp.Mul._from_args(args, True)))
    out.sort(key=_key)
    rest = [term for _, term in out]
    if numbers:
        total = sum(numbers[1:], numbers[0])
        if total != 0:
            rest.insert(0, total)
    if not rest:
        return sp.Integer(0)
    return rest[0] if len(rest) == 1 else sp.Add._from_args(rest)


def _key(pair: tuple) -> tuple:
    return pair[0]


def _class_rank(cls: type) -> tuple[int, str]:
    """The class part of ``Basic.compare`` as a sort key (sympy's ``_cmp_name``)."""
    from sympy.core.basic import ordering_of_classes

    name = cls.__name__
    try:
        return ordering_of_classes.index(name), ""
    except ValueError:
        return len(ordering_of_classes) + 1, name


def _compare_key(expr: sp.Basic) -> tuple:
    """A tuple key that orders sympy objects as ``Basic.compare`` does (the order of
    the arguments of a canonical ``Add`` or ``Mul``): class, length of the hashable
    content, then its items in turn.  Tuples compare in C, so sorting the 400,000
    terms of a ladder's denominator by these keys is fast where ``compare`` is not."""
    content = expr._hashable_content()
    return (_class_rank(type(expr)), len(content),
            tuple(_compare_key(x) if isinstance(x, sp.Basic) else x for x in content))


def _sparse_det(rows: list[dict[int, object]], zero: object, one: object,
                limit: int = 200_000) -> object | None:
    """Division-free determinant by expansion along rows with memoised minors.

    The minor left after expanding the first ``i`` rows depends only on the set
    of columns still free, so each set is solved once.  For the banded matrices
    of chains and ladders few sets are reachable.  Returns ``None`` past
    ``limit`` minors (a dense matrix), so the caller can use another method.
    """
    n = len(rows)
    full = (1 << n) - 1
    # Columns that rows i.. still touch: a free column outside them makes the minor
    # zero, so that branch is cut at once instead of expanded to the end.
    reachable = [0] * (n + 1)
    for i in range(n - 1, -1, -1):
        reachable[i] = reachable[i + 1]
        for col in rows[i]:
            reachable[i] |= 1 << col

    # Iteration, not recursion (a 1000-mass chain is 1000 levels deep): a forward
    # pass collects the free-column sets reachable at every row, a backward pass
    # evaluates their minors from the last row up.
    levels: list[list[int]] = [[full]]
    count = 1
    for i in range(n):
        nxt: set[int] = set()
        for mask in levels[i]:
            for col in rows[i]:
                bit = 1 << col
                if mask & bit and not (mask & ~bit & ~reachable[i + 1]):
                    nxt.add(mask & ~bit)
        count += len(nxt)
        if count > limit:
            return None
        levels.append(list(nxt))
    below: dict[int, object] = {0: one} if 0 in set(levels[n]) else {}
    for i in range(n - 1, -1, -1):
        here: dict[int, object] = {}
        for mask in levels[i]:
            total = zero
            for col, value in rows[i].items():
                bit = 1 << col
                if not mask & bit:
                    continue
                sub = below.get(mask & ~bit)
                if sub is None or not sub:
                    continue
                term = value * sub
                total = total - term if (mask & (bit - 1)).bit_count() % 2 else total + term
            here[mask] = total
        below = here
    return below.get(full, zero)


def _band_order(pattern: list[set[int]]) -> list[int]:
    """Reverse Cuthill-McKee order of a (symmetrised) sparsity pattern."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n = len(pattern)
    rows_idx, cols_idx = [], []
    for i, cols in enumerate(pattern):
        for j in cols:
            rows_idx += [i, j]
            cols_idx += [j, i]
    mat = csr_matrix((np.ones(len(rows_idx)), (rows_idx, cols_idx)), shape=(n, n))
    return [int(i) for i in reverse_cuthill_mckee(mat, symmetric_mode=True)]


def _determinants(bordered: sp.Matrix) -> tuple[object, object, object]:
    """det of ``bordered`` and of its leading block, as elements of one domain ``K``."""
    dm = DomainMatrix.from_Matrix(bordered)
    K = dm.domain
    rep = dm.to_sparse().rep
    size = bordered.shape[0]
    dets = []
    for n in (size - 1, size):
        if n == 0:
            dets.append(K.one)
            continue
        rows = [{j: v for j, v in rep.get(i, {}).items() if j < n} for i in range(n)]
        order = _band_order([set(r) for r in rows])
        where = {old: new for new, old in enumerate(order)}
        permuted = [{where[j]: v for j, v in rows[i].items()} for i in order]
        det = None
        if not K.is_Numerical:
            det = _sparse_det(permuted, K.zero, K.one)
        if det is None:
            det = DomainMatrix.from_Matrix(bordered[:n, :n]).convert_to(K).det()
        dets.append(det)
    return dets[0], dets[1], K


def _reduce(num: object, den: object, K, specialise=None) -> tuple[object, object, int]:
    """num/den in lowest terms, avoiding a full multivariate gcd where it cannot matter.

    deg_s gcd(num, den) can only grow when the parameters are fixed at numbers
    (leading coefficients kept nonzero), so if the specialised gcd is constant
    in s the true gcd is free of s, and only a content in the parameters can be
    common: found with gcds of the (few-term) coefficients.

    ``specialise(at)``, optional, gives num and den (sympy expressions in s) from
    ``at``, a map of ring elements to their values at the point: a ladder
    recomputes them from its few matrix entries instead of evaluating every term.

    Returns ``(num, den, low)``: both are still to be divided by ``s**low``
    (:func:`_coefficients` does it while it splits them by powers of s; shifting
    the exponents of 400,000 terms here cost seconds).
    """
    ring = K.ring
    s_index = list(ring.symbols).index(s) if s in ring.symbols else None
    low = 0  # common power of s
    if s_index is not None:
        low = min(m[s_index] for m in (*num, *den))
    others = [g for g in ring.symbols if g != s]
    common = None
    if s_index is not None and others:
        rng = np.random.default_rng(20261213)
        point = {ring.symbols.index(g): int(v) for g, v in
                 zip(others, rng.integers(7, 10_007, size=len(others)), strict=True)}
        if specialise is None:
            n_s = sp.Poly(_evaluate(num, point, ring, s_index, low), s)
            d_s = sp.Poly(_evaluate(den, point, ring, s_index, low), s)
        else:
            from sympy.polys.rings import PolyRing

            univariate = PolyRing((s,), ring.domain)

            def at(e):
                return univariate(_evaluate(e, point, ring, s_index))

            n_s, d_s = (sp.Poly(e, s) for e in specialise(at))
            n_s, d_s = (sp.Poly.from_list(p.all_coeffs()[:len(p.all_coeffs()) - low] or [0], s)
                        for p in (n_s, d_s))
        if (n_s.degree() == _s_degree(num, s_index) - low
                and d_s.degree() == _s_degree(den, s_index) - low
                and n_s.gcd(d_s).degree() == 0):
            common = _content_gcd(num, den, ring, s_index)
    if common is None:  # a full gcd (it holds the power of s too)
        common, low = (ring.gcd(num, den) if hasattr(ring, "gcd") else num.gcd(den)), 0
    if common != ring.one:
        num, den = num.exquo(common), den.exquo(common)
    return num, den, low


def _s_degree(poly, s_index: int) -> int:
    return max((m[s_index] for m in poly), default=0)


def _evaluate(poly, point: dict[int, int], ring, s_index: int, low: int = 0) -> sp.Expr:
    """``poly / s**low`` with the parameters at ``point`` (exact: rationals stay rationals)."""
    from fractions import Fraction

    exact = int if ring.domain.is_ZZ else (
        lambda q: Fraction(int(ring.domain.numer(q)), int(ring.domain.denom(q))))
    out: dict[int, object] = {}
    for monom, coef in poly.items():
        value = exact(coef)
        for i, e in enumerate(monom):
            if i != s_index and e:
                value *= point[i] ** e
        k = monom[s_index] - low
        out[k] = out.get(k, 0) + value
    return sp.Add(*(sp.Rational(c.numerator, c.denominator) * s**k for k, c in out.items()))


def _content_gcd(num, den, ring, s_index: int):
    """gcd of all s-coefficients of num and den (polynomials in the parameters)."""
    groups: dict[tuple[int, int], dict[tuple[int, ...], object]] = {}
    for which, poly in enumerate((num, den)):
        for monom, coef in poly.items():
            rest = (*monom[:s_index], 0, *monom[s_index + 1:])
            groups.setdefault((which, monom[s_index]), {})[rest] = coef  # rest is unique
    ordered = sorted((ring.from_dict(g) for g in groups.values()), key=len)
    g = ordered[0]
    for c in ordered[1:]:
        if g == ring.one or len(g.terms()) == 0:
            break
        g = _monomial_gcd(g, c, ring) if len(g) == 1 else g.gcd(c)
    if g.terms() and g.LC < 0:
        g = -g
    return g if g.terms() else ring.one


def _monomial_gcd(g, c, ring):
    """gcd of a one-term polynomial ``g`` and ``c``: the smallest exponents over the terms
    of ``c`` (linear in its terms; a general gcd with a 400,000-term coefficient is not)."""
    (monom, coef), = g.terms()
    low = list(monom)
    content = coef
    domain = ring.domain
    for m, cc in c.terms():
        low = [min(a, b) for a, b in zip(low, m, strict=True)]
        content = domain.gcd(content, cc)
        if not any(low) and content == domain.one:
            break
    return ring({tuple(low): domain.one if domain.is_Field else abs(content)})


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
            elif role is Role.GYRATOR:
                self._stamp_plunger(M, element, coef)
        self.M = M

    def _stamp_plunger(self, M: sp.Matrix, element, area: sp.Expr) -> None:
        """The plunger's antisymmetric block: through(mech pair) = A p(hyd pair),
        through(hyd pair) = -A v(mech pair) (rows carry s * through, like G s)."""
        mech, hyd = element.nodes[:2], element.nodes[2:]
        for rows, cols, scale in ((mech, hyd, area * s), (hyd, mech, -area * s)):
            for row, row_sign in zip(rows, (1, -1), strict=True):
                for col, col_sign in zip(cols, (1, -1), strict=True):
                    if row != FRAME and col != FRAME:
                        M[self.node_index[row], self.node_index[col]] += row_sign * col_sign * scale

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
            b[self.source_index[element.name], 0] = (
                s if element.kind.integrated else 1 / s if element.kind.accelerating else 1)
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
        if role is Role.GYRATOR:  # f(HA1) = A dp, q(HA1) = A v: the other pair's across
            pair = element.nodes[:2] if out.port == 1 else element.nodes[2:]
            across(pair[0], pair[1], sign * coef)
        elif role is Role.A_STORE:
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


def transfer_function(netlist: Netlist, input: str, output: str, *,
                      values: Mapping[str, object] | None = None,
                      method: str = "auto") -> TransferFunction:
    """Exact transfer function from a source to an output by a Laplace nodal solve.

    Parameters
    ----------
    netlist : a parsed netlist.
    input : the source element (``"F1"``).
    output : an output name (``"x(mid)"``).
    values : parameters to replace by numbers first; the others stay symbols.
    method : how the determinants are found; the result is the same.
        ``"auto"``: the continuant recurrences when the nodal matrix is
        tridiagonal under an ordering of its unknowns found from the graph (a
        ladder or chain: :mod:`ve_circuits.analysis.ladder`), else the
        expansion by minors; ``"continuant"``: the recurrences or an error;
        ``"minors"``: always the general expansion.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist, ``input``/``output`` not str, ``values`` not a mapping.
    TopologyError
        The network cannot determine its motion.
    AnalysisError
        ``input`` is not a source, an unknown output, singular network equations,
        an unknown ``method``, or ``"continuant"`` for a network that is no ladder.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param m=1 c=2 k=4\\nM1 a m\\nD1 a 0 c\\nK1 a 0 k\\nF1 a 0 1")
    >>> tf = transfer_function(net, "F1", "x(a)")
    >>> tf.num, tf.den
    (1, c*s + k + m*s**2)
    >>> transfer_function(net, "F1", "x(a)", values={"m": 1, "c": 2, "k": 4}).poles()
    array([-1.+1.73205081j, -1.-1.73205081j])
    """
    if method not in _METHODS:
        raise AnalysisError(f"unknown method {method!r}: expected one of {', '.join(_METHODS)}")
    setup = _setup(netlist, input, output, values, "transfer_function")
    dets = None if method == "minors" else _ladder_determinants(setup.bordered)
    if dets is None and method == "continuant":
        raise AnalysisError(f"{setup.out.name}/{setup.source}: the nodal matrix of "
                            f"{setup.netlist.source} is not tridiagonal under any ordering "
                            "of its unknowns (not a ladder or chain)")
    if dets is None:
        dets = (*_determinants(setup.bordered), None)
    den, full, K, parts = dets
    if den == K.zero:
        raise AnalysisError("the network equations are singular (no unique solution)")
    # output = -det(bordered)/det(M) + const * input; the s**shift comes back in the denominator.
    shift = setup.shift
    s_power = K.convert(s**shift) if shift else K.one
    num = -full + K.convert(setup.const) * den * s_power
    if not getattr(K, "is_PolynomialRing", False):  # e.g. sqrt(k) in a value: plain sympy
        tf = transfer_of(setup.source, setup.out.name, K.to_sympy(num), K.to_sympy(den * s_power))
    else:
        n, d, low = _reduce(num, den * s_power, K, None if parts is None else
                            _specialiser(parts, s_power, K.convert(setup.const)))
        s_index = list(K.ring.symbols).index(s) if s in K.ring.symbols else None
        tf = _finish(setup.source, setup.out.name, _coefficients(n, K.ring, s_index, low),
                     _coefficients(d, K.ring, s_index, low))
    return replace(tf, realisation=setup.netlist)  # poles and zeros from its eigenvalues


_METHODS = ("auto", "continuant", "minors")


@dataclass(frozen=True)
class _Setup:
    """The bordered nodal matrix of one input-output pair: ``[[M, b], [w s**shift, 0]]``."""

    netlist: Netlist
    source: str
    out: Output
    nodal: _Nodal
    bordered: sp.Matrix
    w: sp.Matrix
    b: sp.Matrix
    const: sp.Expr
    shift: int


def _setup(netlist: Netlist, input: str, output: str, values, caller: str) -> _Setup:
    check_netlist(netlist, caller)
    check_mapping(values, caller)
    check_text(input, "input (a source name such as 'F1')", caller)
    check_text(output, "output (a name such as 'x(top)')", caller)
    if values:
        netlist = netlist.with_values(values)
    refuse_switches(netlist.elements, "a transfer function")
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
    return _Setup(netlist, source, out, nodal, bordered, w, b, const, shift)


def _tridiagonal(bordered: sp.Matrix):
    """The leading block of ``bordered`` as a :class:`Tridiagonal` in a polynomial ring,
    with its border, or None (not a polynomial ring, or no tridiagonal ordering).

    Returns ``(tri, order, b, w, K)``: ``order[k]`` is the unknown at position
    ``k``; ``b`` and ``w`` map positions to the nonzero border entries."""
    dm = DomainMatrix.from_Matrix(bordered)
    K = dm.domain
    if not getattr(K, "is_PolynomialRing", False):
        return None
    rep = dm.to_sparse().rep
    n = bordered.shape[0] - 1
    if n == 0:
        return None
    rows = [{j: v for j, v in rep.get(i, {}).items() if j < n} for i in range(n)]
    order = path_order([set(r) for r in rows])
    if order is None:
        return None
    b = {i: rep.get(old, {}).get(n) for i, old in enumerate(order)}
    w = {i: rep.get(n, {}).get(old) for i, old in enumerate(order)}
    b = {i: v for i, v in b.items() if v}
    w = {i: v for i, v in w.items() if v}
    pairs = [(i, j) for i in w for j in b]
    # Orient the path so the trailing minors needed are few (they start at the far end).
    if pairs and min(max(i, j) for i, j in pairs) < min(n - 1 - min(i, j) for i, j in pairs):
        order = order[::-1]
        b = {n - 1 - i: v for i, v in b.items()}
        w = {n - 1 - i: v for i, v in w.items()}
    zero = K.zero
    diag = tuple(rows[old].get(old, zero) for old in order)
    upper = tuple(rows[order[k]].get(order[k + 1], zero) for k in range(n - 1))
    lower = tuple(rows[order[k + 1]].get(order[k], zero) for k in range(n - 1))
    return Tridiagonal(diag, upper, lower, K.one), order, b, w, K


def _ladder_determinants(bordered: sp.Matrix):
    """:func:`_determinants` by continuants (``det [[M, b], [w, 0]] = -w adj(M) b``),
    or None when ``M`` is not tridiagonal under any ordering.

    Returns ``(det M, det bordered, K, (tri, b, w))``."""
    found = _tridiagonal(bordered)
    if found is None:
        return None
    tri, _, b, w, K = found
    den, full = _continuant_determinants(tri, b, w, K.zero)
    return den, full, K, (tri, b, w)


def _continuant_determinants(tri: Tridiagonal, b: dict, w: dict, zero) -> tuple[object, object]:
    pairs = [(i, j) for i in w for j in b]
    theta = tri.forward()
    phi = tri.backward(min((max(i, j) + 2 for i, j in pairs), default=tri.size + 1))
    full = zero
    for i, j in pairs:
        full -= w[i] * b[j] * tri.adjugate(i, j, theta, phi)
    return theta[tri.size], full


def _specialiser(parts, s_power, const):
    """For :func:`_reduce`: num and den of a ladder at a point, from its matrix entries."""
    tri, b, w = parts

    def specialise(at):
        small = Tridiagonal(tuple(map(at, tri.diagonal)), tuple(map(at, tri.upper)),
                            tuple(map(at, tri.lower)), at(tri.one))
        den, full = _continuant_determinants(small, {i: at(v) for i, v in b.items()},
                                             {i: at(v) for i, v in w.items()}, at(tri.one) * 0)
        sp_, c = at(s_power), at(const)
        return (-full + c * den * sp_).as_expr(), (den * sp_).as_expr()

    return specialise


#: :func:`ladder_form` counts the expanded terms exactly up to this bound on them.
COUNT_LIMIT = 3_000_000


def ladder_form(netlist: Netlist, input: str, output: str, *,
                values: Mapping[str, object] | None = None,
                count_limit: int = COUNT_LIMIT) -> LadderForm | None:
    """The nested (continuant) form of a ladder's or chain's transfer function, or None.

    None when the nodal matrix is not tridiagonal under any ordering of its
    unknowns (its graph is no path); :func:`transfer_function` then uses the
    general expansion.  The form costs a few operations per segment; the
    expanded form's term counts are found from the ring polynomials (no sympy
    expression built) when an upper bound on them is at most ``count_limit``.

    Parameters
    ----------
    netlist, input, output, values : as :func:`transfer_function`.
    count_limit : count the expanded terms only below this bound (0: never).

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist, ``input``/``output`` not str, ``values`` not a mapping.
    TopologyError
        The network cannot determine its motion.
    AnalysisError
        ``input`` is not a source, an unknown output, or singular network equations.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a m\\nK1 a b k\\nM2 b m\\nK2 b 0 k\\nF1 a 0 1")
    >>> form = ladder_form(net, "F1", "x(b)")
    >>> form.unknowns, form.diagonal, form.couplings
    (('a', 'b'), (k + m*s**2, 2*k + m*s**2), (k**2,))
    >>> form.numerator, form.den_terms
    (((k, 0, 3),), 3)
    """
    setup = _setup(netlist, input, output, values, "ladder_form")
    found = _tridiagonal(setup.bordered)
    if found is None:
        return None
    tri, order, b, w, K = found
    pairs = [(i, j) for i in w for j in b]
    to_sympy = K.to_sympy
    numerator = tuple((sp.factor(to_sympy(w[i] * b[j] * tri.link_product(i, j))
                                 / s**setup.shift), min(i, j), max(i, j) + 2)
                      for i, j in pairs)
    names = [*setup.nodal.nodes, *(f"i({e.name})" for e in setup.nodal.sources)]
    bound = tri.term_bound(len)
    counts = (None, None)
    if bound <= count_limit:
        den, full, _, parts = _ladder_determinants(setup.bordered)
        if den == K.zero:
            raise AnalysisError("the network equations are singular (no unique solution)")
        s_power, const = K.convert(s**setup.shift), K.convert(setup.const)
        n, d, _ = _reduce(-full + const * den * s_power, den * s_power, K,
                          _specialiser(parts, s_power, const))
        counts = (len(n), len(d))
    return LadderForm(setup.source, setup.out.name, tuple(names[k] for k in order),
                      tuple(to_sympy(a) for a in tri.diagonal),
                      tuple(to_sympy(tri.coupling(k)) for k in range(tri.size - 1)),
                      numerator, setup.const, *counts, bound)


# ---------------------------------------------------------------------------
# poles and zeros from the realisation (numbers)
# ---------------------------------------------------------------------------

#: Zeros come from a dense QZ of the minimal realisation up to this order.
ZEROS_MAX_ORDER = 800
# A mode whose normalised input or output coupling is below this is cancelled.
_COUPLING_TOL = 1e-9
# A subdiagonal entry of the staircase below this (relative to ||A||_1) ends a subspace.
_STAIRCASE_TOL = 1e-10


@dataclass(frozen=True)
class NumericFactors:
    """Poles, zeros and DC gain of one input-output pair, from its realisation.

    Attributes
    ----------
    input, output : the pair.
    poles : ndarray, complex
        Eigenvalues of the minimal realisation (modes both excited by the
        input and seen by the output), sorted by real part, then by
        decreasing imaginary part.
    zeros : ndarray, complex, or None
        Finite generalised eigenvalues of the minimal realisation's system
        pencil ``[[A - sI, b], [c, d]]``, sorted like the poles; None when not
        computed (order above
        :data:`ZEROS_MAX_ORDER` and the structure leaves finite zeros).
    dc_gain : float
        ``H(0) = d - c A^-1 b`` (inf for a pole at 0).
    order : int
        Order of the realisation before cancellation.
    solver : str
        Eigen solver used (``"classical"`` banded or ``"dense"``).
    """

    input: str
    output: str
    poles: np.ndarray
    zeros: np.ndarray | None
    dc_gain: float
    order: int
    solver: str


def numeric_factors(netlist: Netlist, input: str, output: str, *,
                    degrees: tuple[int, int] | None = None) -> NumericFactors:
    """Poles and zeros of ``output/input`` from eigenvalues of the minimal realisation.

    Never from polynomial roots: the roots of an expanded denominator lose
    all accuracy from about 15 masses on (and its exact coefficients
    overflow floats from about 150).  Lightly damped rod-string ladders use
    the banded symmetric eigenproblem (:mod:`ve_circuits.numerics.banded`).

    Parameters
    ----------
    netlist : a netlist with numbers for every parameter.
    input, output : source name and output (``"x(mid)"``).
    degrees : (numerator degree, denominator degree) of the exact transfer
        function, optional: then exactly that many poles are kept.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist.
    NetlistError
        A parameter has no number (at the element's line).
    TopologyError
        The network cannot determine its motion.
    AnalysisError
        ``input`` is not a source, or an unknown output.
    NumericalError
        The model's matrix entries, balanced, still span more than floating point
        holds (:func:`ve_circuits.analysis.health.check_numerical_health`).

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> f = numeric_factors(parse_netlist("M1 a 1\\nK1 a 0 4\\nD1 a 0 2\\nF1 a 0 1"), "F1", "x(a)")
    >>> [complex(round(p.real, 9), round(p.imag, 9)) for p in f.poles], round(f.dc_gain, 12)
    ([(-1+1.732050808j), (-1-1.732050808j)], 0.25)
    """
    return numeric_factors_all(netlist, input, [output],
                               degrees=None if degrees is None else [degrees])[0]


def numeric_factors_all(netlist: Netlist, input: str, outputs: list[str], *,
                        degrees: list[tuple[int, int]] | None = None) -> list[NumericFactors]:
    """:func:`numeric_factors` for several outputs, sharing one assembly and one eigensolve.

    Raises
    ------
    TypeError, NetlistError, TopologyError, AnalysisError, NumericalError
        As :func:`numeric_factors`.
    """
    from ve_circuits.analysis.statespace import numeric_state_space

    nss = numeric_state_space(netlist, outputs=list(outputs))
    names = [u.lower() for u in nss.inputs]
    if input.lower() not in names:
        raise AnalysisError(f"no source {input!r} (sources: {', '.join(nss.inputs) or 'none'})")
    j = names.index(input.lower())
    A, b = nss.A, nss.B[:, j]
    lossless = _lossless(netlist)
    modal = _classical(A, b, nss.C)
    exponents = (0, [0] * len(nss.outputs))  # of 2: frequency and gain scales (below)
    if modal is None:
        nss, exponents = _normalised(nss, j)
        A, b = nss.A, nss.B[:, j]
        staircase = _staircase_factors(input, nss, j, degrees)
        if staircase is not None:
            return _on_the_axis(_rescaled(staircase, *exponents), lossless)
        modal = _modes(A, b, nss.C)
    lam_all, wb_all, cv_all, solver, scores = modal
    out = []
    for i, name in enumerate(nss.outputs):
        c, d = nss.C[i], float(nss.D[i, j])
        deg = None if degrees is None else degrees[i]
        keep = _coupled(wb_all, cv_all[i], None if deg is None else deg[1],
                        None if scores is None else (scores[0], scores[1][i]))
        lam, wb, cv = lam_all[keep], wb_all[keep], cv_all[i][keep]
        order = np.lexsort((-lam.imag, lam.real))
        lam, wb, cv = lam[order], wb[order], cv[order]
        zeros = _zeros(A, b, c, d, lam, wb, cv, None if deg is None else deg[0])
        if np.any(np.abs(lam) <= 1e-12 * max(1.0, float(np.max(np.abs(lam), initial=0.0)))):
            dc = float("inf")
        else:
            dc = float((d - np.sum(cv * wb / lam)).real)
        out.append(NumericFactors(input, name, _tidy_conjugates(lam), zeros, dc, A.shape[0],
                                  solver))
    return _on_the_axis(_rescaled(out, *exponents), lossless)


def _lossless(netlist: Netlist) -> bool:
    """No dashpot or resistor (nor a valve): the network stores energy and never loses it.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> _lossless(parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 1")), _lossless(parse_netlist(
    ...     "M1 a 1\\nK1 a 0 4\\nD1 a 0 0.1\\nF1 a 0 1"))
    (True, False)
    """
    from ve_circuits.netlist.elements import Role

    return not any(e.kind.role in (Role.DISSIPATOR, Role.SWITCH) for e in netlist.elements)


def _on_the_axis(factors: list[NumericFactors], lossless: bool) -> list[NumericFactors]:
    """A lossless network's poles on the imaginary axis exactly.

    With no dissipation the stored energy is conserved, so every free motion is an
    undamped oscillation (or a rigid drift): every pole is purely imaginary.  An
    eigensolver returns them with real parts of rounding size (``6.7e-16 + 2j`` for a
    mass on a spring), which read as unstable; they are set to zero.
    """
    if not lossless:
        return factors
    return [replace(f, poles=1j * f.poles.imag + 0.0) for f in factors]  # (+0.0: no -0)


def _balance_exponents(A: np.ndarray, sweeps: int = 60) -> np.ndarray:
    """Exponents ``e`` with ``D = diag(2**e)`` balancing ``D^-1 A D`` (row and column
    off-diagonal 1-norms within a factor ~4): simultaneous half steps of Osborne's
    iteration in powers of 2 (exact; they settle a 2x2 ``[[0, a], [b, 0]]`` at once)."""
    M = np.abs(A)
    np.fill_diagonal(M, 0.0)
    e = np.zeros(A.shape[0], dtype=int)
    with np.errstate(all="ignore"):
        for _ in range(sweeps):
            r, c = M.sum(axis=1), M.sum(axis=0)
            k = np.rint(0.25 * (np.log2(r) - np.log2(c)))
            k[~np.isfinite(k)] = 0
            k = k.astype(int)
            if not k.any():
                break
            e += k
            M = np.ldexp(M, k[None, :] - k[:, None])
    return e


def _normalised(nss, j: int):
    """``nss`` as unit-sized numbers for the eigensolvers, and the exponents to undo it.

    States rescaled by powers of 2 to balance ``A`` (``D^-1 A D``, ``D^-1 B``, ``C D``),
    then ``A`` divided by ``2**p`` (its size), input ``j`` by ``2**q`` and each output by
    ``2**r_i``: poles and zeros are ``2**p`` times those of the result and the DC gain
    ``2**(q + r_i - p)`` times.  Without it a 1 kg mass on a 1e-150 N/m spring (``A``
    holds 1 and 1e-150) or m, c, k all 1e40 times their paper values gave poles 0+0j
    (at +-1e-75j and -1 +- 1.73j), and m = 1e200 kg, k = 1e-200 N/m overflowed norms.
    A model still spanning more than floats hold is refused (``NumericalError``).
    """
    A = nss.A.toarray() if hasattr(nss.A, "toarray") else np.asarray(nss.A, dtype=float)
    e = _balance_exponents(A)
    A = np.ldexp(A, e[None, :] - e[:, None])
    B = np.ldexp(np.asarray(nss.B, dtype=float), -e[:, None])
    C = np.ldexp(np.asarray(nss.C, dtype=float), e[None, :])

    def size(v: np.ndarray) -> int:
        top = float(np.max(np.abs(v), initial=0.0))
        return int(np.rint(np.log2(top))) if top > 0 and np.isfinite(top) else 0

    p, q = size(A), size(B[:, j])
    r = [size(C[i]) for i in range(C.shape[0])]
    A, B = np.ldexp(A, -p), B.copy()
    B[:, j] = np.ldexp(B[:, j], -q)
    C = np.ldexp(C, -np.array(r, dtype=int)[:, None]) if r else C
    D = np.asarray(nss.D, dtype=float).copy()
    D[:, j] = [np.ldexp(D[i, j], p - q - r[i]) for i in range(D.shape[0])]
    check_numerical_health(A, B[:, j])
    return dataclasses.replace(nss, A=A, B=B, C=C, D=D), (p, [q + ri - p for ri in r])


#: States above which :func:`check_scales` checks the unbalanced entries (linear in
#: them) instead of balancing a dense ``A``.
DENSE_SCALE_CHECK = 2000


def check_scales(netlist: Netlist) -> None:
    """Refuse a numeric model whose matrices, balanced as :func:`numeric_factors` balances
    them, still span more than floating point holds: one check for every numeric report
    (tf, pzmap, bode, ss --numeric, material, compare, analog, spice, fit).

    A model of more than :data:`DENSE_SCALE_CHECK` states is checked on its unbalanced
    entries (stricter, linear in them).

    Raises
    ------
    NumericalError
        NaN or inf in the matrices, or a balanced spread beyond
        :data:`~ve_circuits.analysis.health.MAX_SPREAD` (a 1e300 N/m spring beside a 1 kg
        mass); a 1e300 kg mass on a 1e-300 N/m spring balances to unit sizes and passes.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> check_scales(parse_netlist("M1 a 1e300\\nK1 a 0 1e-300\\nF1 a 0 1"))
    >>> try:
    ...     check_scales(parse_netlist("M1 a 1\\nK1 a b 1e300\\nK2 b 0 4\\nD1 b 0 0.2\\nF1 a 0 1"))
    ... except Exception as err:
    ...     print(type(err).__name__, str(err)[:31])
    NumericalError the model's matrix entries span
    """
    from ve_circuits.analysis.statespace import numeric_state_space

    nss = numeric_state_space(netlist, outputs=[])
    if nss.A.shape[0] > DENSE_SCALE_CHECK or nss.A.shape[0] == 0:
        check_numerical_health(nss.A, nss.B)
        return
    # as _normalised balances for each input, all inputs at once: A balanced, each column
    # of B to unit size (the stacked spread is the worst column's, within a factor 2)
    A = nss.A.toarray() if hasattr(nss.A, "toarray") else np.asarray(nss.A, dtype=float)
    e = _balance_exponents(A)
    A = np.ldexp(A, e[None, :] - e[:, None])
    B = np.ldexp(np.asarray(nss.B, dtype=float).reshape(A.shape[0], -1), -e[:, None])
    with np.errstate(all="ignore"):  # sizes as powers of 2: A's largest, each B column's
        top = np.concatenate([[np.max(np.abs(A))], np.max(np.abs(B), axis=0, initial=0.0)])
        sizes = np.where((top > 0) & np.isfinite(top), np.rint(np.log2(top)), 0).astype(int)
    check_numerical_health(np.ldexp(A, -sizes[0]), np.ldexp(B, -sizes[None, 1:]))


def _rescaled(factors: list[NumericFactors], p: int, gains: list[int]) -> list[NumericFactors]:
    """Undo :func:`_normalised`: poles and zeros times ``2**p``, DC gains times ``2**g``."""
    return [dataclasses.replace(f, poles=np.ldexp(f.poles.real, p) + 1j * np.ldexp(
        f.poles.imag, p), zeros=None if f.zeros is None else np.ldexp(
        f.zeros.real, p) + 1j * np.ldexp(f.zeros.imag, p), dc_gain=float(np.ldexp(
            f.dc_gain, g))) if p or g else f for f, g in zip(factors, gains, strict=True)]


def _classical(A, b: np.ndarray, C: np.ndarray):
    """The modes of a classically damped network of 32+ states (banded route), or None."""
    from ve_circuits.numerics.banded import classical_modes

    n = A.shape[0]
    modes = classical_modes(A, b[:, None], C, np.zeros(n)) if n >= 32 else None
    if modes is None or modes.cond >= 1e5:
        return None
    pair = modes.pair
    lam = np.concatenate((modes.lam, np.conj(modes.lam[pair])))
    wb = np.concatenate((modes.WB[:, 0], np.conj(modes.WB[pair, 0])))
    cv = np.concatenate((modes.CV, np.conj(modes.CV[:, pair])), axis=1)
    return lam, wb, cv, "classical", None


def _krylov_basis(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the Krylov (controllable) subspace of ``(A, b)``.

    Orthogonal staircase: a reflection takes ``b`` to the first axis, and the
    Hessenberg reduction (which keeps that axis) exposes the subspace as the
    leading block, ended by the first negligible subdiagonal entry.
    """
    import scipy.linalg as sla

    n = A.shape[0]
    beta = float(np.linalg.norm(b))
    if n == 0 or beta == 0.0:
        return np.zeros((n, 0))
    v = b.astype(float).copy()
    v[0] += math.copysign(beta, v[0])
    v /= np.linalg.norm(v)
    H0 = np.eye(n) - 2.0 * np.outer(v, v)
    H, Q = sla.hessenberg(H0 @ A @ H0, calc_q=True)
    scale = max(float(np.linalg.norm(A, 1)), 1e-300)
    sub = np.abs(np.diag(H, -1))
    small = np.flatnonzero(sub <= _STAIRCASE_TOL * scale)
    k = int(small[0]) + 1 if small.size else n
    return (H0 @ Q)[:, :k]


def _snap_origin(lam: np.ndarray, scale: float) -> np.ndarray:
    """Set to 0 a cluster of eigenvalues at the origin split only by rounding.

    A defective eigenvalue (a free body's double pole at 0 is a Jordan block)
    comes out of ``eig`` spread by about ``sqrt(eps)``; the mean of the cluster
    is accurate to rounding, so a cluster around 0 whose mean is 0 to rounding
    is that eigenvalue.
    """
    near = np.abs(lam) <= 1e-6 * scale
    if np.count_nonzero(near) and abs(np.mean(lam[near])) <= 1e-13 * scale * max(
            1, np.count_nonzero(near)):
        lam = lam.copy()
        lam[near] = 0.0
    return lam


def _staircase_factors(input: str, nss, j: int,
                       degrees: list[tuple[int, int]] | None) -> list[NumericFactors] | None:
    """Poles, zeros and DC gain of each output from its minimal realisation by staircases.

    The controllable part of ``(A, b)``, then the observable part of that for each
    output, both by orthogonal reductions (no eigenvectors: they fail for a
    defective eigenvalue); poles are the eigenvalues of what is left.  None when
    exact ``degrees`` are given and a reduction disagrees with them.
    """
    import scipy.linalg as sla

    A = nss.A.toarray() if hasattr(nss.A, "toarray") else np.asarray(nss.A, float)
    b = np.asarray(nss.B[:, j], float)
    Tc = _krylov_basis(A, b)
    Ac, bc = Tc.T @ A @ Tc, Tc.T @ b
    out = []
    for i, name in enumerate(nss.outputs):
        c, d = np.asarray(nss.C[i], float) @ Tc, float(nss.D[i, j])
        To = _krylov_basis(Ac.T, c)
        Am, bm, cm = To.T @ Ac @ To, To.T @ bc, c @ To
        k = Am.shape[0]
        if degrees is not None and k != degrees[i][1]:
            return None
        scale = max(1.0, float(np.linalg.norm(A, 1)))
        lam = _snap_origin(sla.eigvals(Am) if k else np.zeros(0, complex), scale)
        lam = lam[np.lexsort((-lam.imag, lam.real))]
        # finite zeros of a minimal SISO realisation: its order less the relative
        # degree, read from the structure of the original (sparse) matrices
        expected = degrees[i][0] if degrees is not None else (
            k if d != 0 else max(0, k - _structural_relative_degree(
                A, b, np.asarray(nss.C[i], float))))
        zeros = _pencil_zeros(Am, bm, cm, d, scale, expected)
        if np.any(lam == 0):
            dc = float("inf")
        else:
            dc = float(d - cm @ np.linalg.solve(Am, bm)) if k else d
        out.append(NumericFactors(input, name, _tidy_conjugates(lam), zeros, dc, A.shape[0],
                                  "dense"))
    return out


def _pencil_zeros(A, b, c, d: float, scale: float, degree: int | None) -> np.ndarray | None:
    """Finite generalised eigenvalues of ``[[A - sI, b], [c, d]]`` (None above the QZ limit)."""
    import scipy.linalg as sla

    k = A.shape[0]
    if degree == 0 or k == 0:
        return np.zeros(0, dtype=complex)
    if k > ZEROS_MAX_ORDER:
        return None
    M = np.zeros((k + 1, k + 1), dtype=np.result_type(A, b, c, float))
    M[:k, :k], M[:k, k], M[k, :k], M[k, k] = A, b, c, d
    E = np.zeros((k + 1, k + 1))
    E[np.arange(k), np.arange(k)] = 1.0
    alpha, beta = sla.eig(M, E, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) * 1e8 * scale > np.abs(alpha)
    z = alpha[finite] / beta[finite]
    if degree is not None and z.size > degree:
        z = z[np.argsort(np.abs(z))[:degree]]
    # a zero within rounding of the origin (|z| <= 1e-12 of the scale) is 0
    z = np.where(np.abs(z) <= 1e-12 * scale, 0.0, z)
    z = z[np.lexsort((-z.imag, z.real))]
    return _tidy_conjugates(z)


def _modes(A: np.ndarray, b: np.ndarray, C: np.ndarray):
    """Eigenvalues, modal input couplings and output couplings (rows of ``C``) by a dense
    eigen decomposition, with scale-free coupling scores (the fallback of the staircase)."""
    n = A.shape[0]
    if n == 0:
        z = np.zeros(0, complex)
        return z, z, np.zeros((C.shape[0], 0), complex), "none", None
    A = A.toarray() if hasattr(A, "toarray") else A
    import scipy.linalg as sla

    lam, V = sla.eig(A)
    W = np.linalg.inv(V)
    # normalise each mode: unit right eigenvector, left one scaled to match
    norms = np.linalg.norm(V, axis=0)
    wb, cv = (W @ b) * norms, (C @ V) / norms[None, :]
    # A nearly defective eigenvalue (the rigid-body double pole of a free chain is a
    # Jordan block) has huge, cancelling modal couplings: scaled by the largest, every
    # other mode would look uncoupled.  Judge each mode scale-free instead: the cosine
    # between b and its left eigenvector, and between each row of C and its right one.
    wn = np.linalg.norm(W, axis=1) * norms
    bn = max(float(np.linalg.norm(b)), 1e-300)
    cn = np.maximum(np.linalg.norm(C, axis=1), 1e-300)
    score_in = np.abs(wb) / np.maximum(wn * bn, 1e-300)
    score_out = np.abs(cv) / cn[:, None]
    return lam, wb, cv, "dense", (score_in, score_out)


def _coupled(wb: np.ndarray, cv: np.ndarray, degree: int | None,
             scores: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Indices of the modes both excited and observed (``degree`` of them if given).

    ``scores``: scale-free input and output couplings (cosines, see :func:`_modes`);
    without them each coupling is scaled by the largest of its kind.
    """
    if wb.size == 0:
        return np.zeros(0, dtype=np.intp)
    if scores is not None:
        cw, co = scores
    else:
        cw = np.abs(wb) / max(float(np.max(np.abs(wb))), 1e-300)
        co = np.abs(cv) / max(float(np.max(np.abs(cv))), 1e-300)
    score = np.minimum(cw, co)
    if degree is not None:
        return np.sort(np.argsort(-score, kind="stable")[:degree])
    return np.flatnonzero(score > _COUPLING_TOL)


def _tidy_conjugates(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=complex).copy()
    small = np.abs(z.imag) <= 1e-12 * np.abs(z)
    z[small] = z[small].real
    return z


def _zeros(A, b, c, d, lam, wb, cv, degree: int | None) -> np.ndarray | None:
    """Finite generalised eigenvalues of the modal system pencil, or None if too large."""
    k = lam.size
    if degree == 0 or (d == 0 and _structural_relative_degree(A, b, c) >= k):
        return np.zeros(0, dtype=complex)
    scale = max(1.0, float(np.max(np.abs(lam), initial=0.0)))
    return _pencil_zeros(np.diag(lam), wb, cv, d, scale, degree)


def _structural_relative_degree(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> int:
    """1 + the shortest path from an input state to an output state in the graph of A."""
    from collections import deque

    n = A.shape[0]
    dist = np.full(n, -1)
    queue = deque(int(i) for i in np.flatnonzero(b))
    for i in queue:
        dist[i] = 0
    cols = [np.flatnonzero(A[:, j]) for j in range(n)] if n <= 4000 else None
    targets = set(np.flatnonzero(c).tolist())
    while queue:
        j = queue.popleft()
        if j in targets:
            return int(dist[j]) + 1
        for i in (cols[j] if cols is not None else np.flatnonzero(A[:, j])):
            if dist[i] < 0:
                dist[i] = dist[j] + 1
                queue.append(int(i))
    return n + 1  # the output never sees the input
