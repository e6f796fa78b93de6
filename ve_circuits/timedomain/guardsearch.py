"""Guards along a piece of a large mode in closed form, bounded, and their first root.

Along a piece of a mode of :mod:`ve_circuits.timedomain.friction` every guard is
``g_r(tau) = Re(sum_k c[r, k] d[k] e^(lam_k tau)) + P_r(tau)`` (the modal form of
:mod:`ve_circuits.timedomain.reducedmodes`: its fast modes' exponentials and a
polynomial of the slow ones and of the held and ramp states).  :class:`GuardPiece`
holds that form with bounds on ``|g'|`` and ``|g''|`` over the whole piece, so a
guard that dips below zero and back inside one grid step is found or ruled out
(:func:`earliest_dip`, row by row; :func:`first_root`, all candidate rows at once, at
the same sample points), and the instant is located by Newton's method on the closed
form, kept inside the bracket.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PROBES", "GuardPiece", "columns_dot", "derivative_bounds", "dip_flags",
           "earliest_dip", "entered", "first_root", "padded_dot", "poly_weights"]

#: Where a guard that is zero at the start of a piece is probed for turning positive
#: (:func:`entered`: fractions 2^-k of the piece, smallest first).
PROBES = (48, 36, 26, 18, 12, 8, 5, 3, 2, 1)


def entered(value, lo: float, hi: float, tol: float) -> tuple[float, float] | None:
    """Where a guard that is zero at ``lo`` (just entered: its phase begins there) is
    searched from: the first of the :data:`PROBES` ``lo + (hi - lo) 2^-k`` where
    ``value(tau)`` is positive, with its value there; else, when every probe is within
    ``tol`` of zero, the first probe and its value; else None (below zero at once: a
    transition at ``lo``).

    A guard that stays within its rounding of zero at every probe leaves zero at so high
    an order in ``tau`` that rounding hides its sign (the far end of a chain of
    frictions that all start to slip at one instant: the motion reaches the n-th node at
    order ``tau^2n``).  It is not taken as violated: in both phases it would be, and the
    two would hand the instant back and forth without end.  The search from the first
    probe finds its transition where it leaves the band, if it does.

    >>> entered(lambda t: t - 0.25, 0.0, 1.0, 1e-12)  # positive from 1/2 on
    (0.5, 0.25)
    >>> entered(lambda t: -t, 0.0, 1.0, 1e-12) is None  # below zero at once
    True
    >>> entered(lambda t: -1e-20 * t, 0.0, 1.0, 1e-15)  # within the band: searched on
    (3.552713678800501e-15, -3.552713678800501e-35)
    """
    seen = []
    for k in PROBES:
        tau = lo + (hi - lo) * 0.5 ** k
        got = value(tau)
        if got > 0:
            return tau, got
        seen.append((tau, got))
    return seen[0] if all(got >= -tol for _, got in seen) else None


def padded_dot(idx: np.ndarray, val: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``G @ x`` of a matrix ``G`` given by padded rows: row ``r`` has the entries
    ``val[:, r]`` in the columns ``idx[:, r]`` (``(K, rows)``, a padding entry a zero on
    any column), ``x`` a vector or a matrix of columns.  Each row's terms are added in
    their order, one after the other, for a vector and for every column alike (guard rows
    have a few entries: ``K rows`` products, not ``rows n``, and no dense gather of them).

    >>> idx, val = np.array([[1, 0], [3, 0]]), np.array([[2.0, 3.0], [-1.0, 0.0]])
    >>> padded_dot(idx, val, np.arange(4.0)).tolist()
    [-1.0, 0.0]
    >>> padded_dot(idx, val, np.ones((4, 1))).tolist()
    [[1.0], [3.0]]
    """
    terms = val * x[idx] if x.ndim == 1 else val[:, :, None] * x[idx]
    return np.add.reduce(terms, axis=0)


def columns_dot(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M @ x`` for a few columns of ``M`` (the guards' input part), each column's
    products added one after the other, for a vector ``x`` and for every column of a
    matrix alike: the same bits either way (BLAS's matrix-vector and matrix-matrix
    products may add in other orders, and quiet steps take states many at once).

    >>> M = np.array([[1.0, 2.0], [3.0, 4.0]])
    >>> columns_dot(M, np.array([1.0, 1.0])).tolist(), columns_dot(M, np.ones((2, 1))).tolist()
    ([3.0, 7.0], [[3.0], [7.0]])
    """
    if not M.shape[1]:
        return np.zeros((M.shape[0], *x.shape[1:]))
    out = M[:, 0] * x[0] if x.ndim == 1 else np.multiply.outer(M[:, 0], x[0])
    for c in range(1, M.shape[1]):
        out += M[:, c] * x[c] if x.ndim == 1 else np.multiply.outer(M[:, c], x[c])
    return out


class GuardPiece:
    """Guards along a piece, ``g_r(tau) = Re(sum_k c[r, k] d[k] e^(lam_k tau)) + P_r(tau)``
    on ``[0, h]`` (``P_r`` of degree 6, ascending coefficients ``poly[r]``), with bounds on
    ``|g_r'|`` (``slope``) and ``|g_r''|`` (``curve``) over the whole piece: a guard that
    is not below ``-tol`` at two instants ``a < b`` stays above ``-tol`` between them
    when ``(g(a) + g(b) - slope (b - a)) / 2`` or ``min(g(a), g(b)) - curve (b - a)^2 / 8``
    is (a dip inside a grid step is ruled out, or found: :func:`earliest_dip`).
    ``absc``, ``parts``: ``|c|`` and ``(c.real, c.imag)`` when the caller keeps them (then
    ``c`` may be None).

    >>> p = GuardPiece(np.array([[1.0 + 0j]]), np.ones(1, complex), np.array([-1.0 + 0j]),
    ...                np.zeros((1, 7)), 1.0)
    >>> bool(p(0.5)[0] == np.exp(-0.5)), float(p.slope[0]), float(p.curve[0])
    (True, 1.0, 1.0)
    """

    def __init__(self, c: np.ndarray | None, d: np.ndarray, lam: np.ndarray, poly: np.ndarray,
                 h: float, absc: np.ndarray | None = None,
                 parts: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        self.d, self.lam, self.poly, self.h = d, lam, poly, h
        # complex products as real ones (threaded BLAS on a shared machine: ~100x slower)
        self.cr, self.ci = (np.ascontiguousarray(c.real), np.ascontiguousarray(c.imag)) \
            if parts is None else parts
        absc = np.abs(c) if absc is None else absc
        self.slope, self.curve = derivative_bounds(poly, absc, d, lam, h)
        self._at: dict[float, np.ndarray] = {}  # the exponentials by tau
        self._rows: dict[int, tuple] = {}  # a row's polynomial and bounds as floats

    def _exps(self, tau: float) -> np.ndarray:
        # the guards of one piece are sampled at the same instants (the probes, the
        # bisection's dyadic points): each instant's exponentials made once, as floats
        # (real and imaginary parts interleaved: a view of the complex numbers)
        got = self._at.get(tau)
        if got is None:
            if len(self._at) >= 256:
                self._at.clear()
            got = self._at[tau] = (self.d * np.exp(self.lam * tau)).view(np.float64)
        return got

    def __call__(self, tau: float, rows=slice(None)) -> np.ndarray:
        """The guards of ``rows`` at ``tau``."""
        if self.lam.size:
            v = self._exps(tau)
            out = self.cr[rows] @ v[0::2] - self.ci[rows] @ v[1::2]
        else:
            out = 0.0
        p = self.poly[rows]
        acc = p[..., 6]
        for k in range(5, -1, -1):
            acc = acc * tau + p[..., k]
        return out + acc

    def _row(self, r: int) -> tuple:
        """Row ``r``'s polynomial and bounds as floats, and its ``c`` as ``(Re, -Im)``
        interleaved (one dot product with :meth:`_exps` is its modes' part)."""
        got = self._rows.get(r)
        if got is None:
            c = np.empty(2 * self.lam.size)
            c[0::2], c[1::2] = self.cr[r], -self.ci[r]
            got = self._rows[r] = (self.poly[r].tolist(), float(self.slope[r]),
                                   float(self.curve[r]), c)
        return got

    def value(self, tau: float, r: int) -> float:
        """Guard ``r`` at ``tau``, as a float (``float(self(tau, r))`` to rounding)."""
        p, _, _, c = self._row(r)
        acc = p[6]
        for k in range(5, -1, -1):
            acc = acc * tau + p[k]
        if not self.lam.size:
            return acc
        return float(c @ self._exps(tau)) + acc

    def value_slope(self, tau: float, r: int) -> tuple[float, float]:
        """Guard ``r`` and its derivative at ``tau`` (exact: ``Re(sum c d lam e^(lam tau))
        + P'(tau)``)."""
        p, _, _, c = self._row(r)
        acc, der = p[6], 0.0
        for k in range(5, -1, -1):
            der = der * tau + acc
            acc = acc * tau + p[k]
        if not self.lam.size:
            return acc, der
        v = self.d * np.exp(self.lam * tau)
        return float(c @ v.view(np.float64)) + acc, float(
            c @ (self.lam * v).view(np.float64)) + der

    def root(self, r: int, lo: float, hi: float, glo: float, ghi: float,
             xtol: float) -> float:
        """The root of guard ``r`` in ``[lo, hi]`` (``glo > 0 > ghi``) to ``xtol``: Newton's
        method on the closed form and its exact derivative, kept inside the bracket (a
        step that leaves it, or does not halve the last but one, is a bisection).

        >>> p = GuardPiece(np.zeros((1, 0), complex), np.zeros(0, complex),
        ...                np.zeros(0, complex), np.array([[2.0, 0, -1, 0, 0, 0, 0]]), 2.0)
        >>> bool(abs(p.root(0, 1.0, 2.0, 1.0, -2.0, 1e-14) - 2 ** 0.5) < 1e-14)  # 2 - tau^2
        True
        """
        x = lo + (hi - lo) * glo / (glo - ghi)  # false position: near a straight crossing
        last = older = hi - lo
        for _ in range(200):
            g, dg = self.value_slope(x, r)
            if g > 0:
                lo = x
            elif g < 0:
                hi = x
            else:
                return x
            step = g / dg if dg != 0 else np.inf
            new = x - step
            if not lo < new < hi or abs(step) > 0.5 * older:
                new = 0.5 * (lo + hi)
                step = x - new
            older, last = last, abs(step)
            if abs(step) <= 0.25 * xtol or hi - lo <= xtol:
                return new
            x = new
        return 0.5 * (lo + hi)

    def sampled(self, rows: np.ndarray, start: float, shift: complex | np.ndarray | None,
                w: float, steps: np.ndarray) -> np.ndarray:
        """Guards ``rows`` at ``tau = start + j w``, ``j = 1..count``, ``(rows.size,
        count)``: ``shift`` ``e^(lam start)`` (None: 1), ``steps`` ``e^(lam j w)``, a row
        an instant (:func:`_powers`)."""
        taus = start + w * np.arange(1.0, steps.shape[0] + 1)
        p = self.poly[rows]
        out = p[:, 6:7] * taus  # the polynomial by Horner, every instant at once
        for k in range(5, 0, -1):
            out += p[:, k:k + 1]
            out *= taus
        out += p[:, :1]
        if self.lam.size:
            d = self.d if shift is None else self.d * shift
            # conj(c d) by row, as floats [Re(c d), -Im(c d)] interleaved, times the
            # exponentials as floats [Re, Im] interleaved: Re(c d e^(lam tau)) in one real
            # product (a complex product broadcast over rows is ~20x slower in numpy)
            cd = (self.cr[rows] - 1j * self.ci[rows]) * d.conj()
            out += cd.view(np.float64) @ steps.view(np.float64).T
        return out

    def safe(self, r: int, a: float, b: float, ga: float, gb: float, tol: float) -> bool:
        """Guard ``r`` is proved to stay above ``-tol`` on ``[a, b]`` by the bounds."""
        _, slope, curve, _ = self._row(r)
        w = b - a
        low = max(0.5 * (ga + gb - slope * w), min(ga, gb) - curve * w * w / 8)
        return low >= -tol


_WEIGHTS: dict[float, tuple[np.ndarray, np.ndarray]] = {}


def dip_flags(g0: np.ndarray, g_end: np.ndarray, slope: np.ndarray, curve: np.ndarray,
              h: float, tol: np.ndarray, tol_end: np.ndarray) -> np.ndarray:
    """The guards the bounds cannot clear over ``[0, h]``: below ``-tol_end`` at the end,
    or possibly below ``-tol`` inside, where neither ``(g0 + g_end - slope h) / 2`` nor
    ``min(g0, g_end) - curve h^2 / 8`` stays above it (every row, or every row of every
    column when the arguments are matrices of pieces).

    >>> dip_flags(np.ones(2), np.array([1.0, -1.0]), np.zeros(2), np.zeros(2), 1.0,
    ...           np.zeros(2), np.zeros(2)).tolist()
    [False, True]
    """
    low = np.minimum(g0, g_end)
    w = np.maximum(0.5 * (g0 + g_end - slope * h), low - curve * h * h / 8)
    return (w < -tol) | (g_end < -tol_end)


def derivative_bounds(poly: np.ndarray, absc: np.ndarray, d: np.ndarray, lam: np.ndarray,
                      h: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on ``|g'|`` and ``|g''|`` over ``[0, h]`` of the guards ``Re(sum_k c[r, k]
    d[k] e^(lam_k tau)) + P_r(tau)`` (:class:`GuardPiece`), every row at once: the modes'
    ``|c|`` (``absc``) times the amplitudes of their first and second derivatives, and the
    polynomial's ``|p_k|`` times ``k h^(k-1)`` and ``k (k-1) h^(k-2)``.  ``poly`` has the
    ascending coefficients on its last axis; ``d`` is a vector, or a matrix of columns
    (many pieces of one mode at once: then ``poly`` is ``(rows, pieces, 7)``).

    >>> slope, curve = derivative_bounds(np.zeros((1, 7)), np.ones((1, 1)), np.ones(1),
    ...                                  np.array([-2.0 + 0j]), 1.0)
    >>> float(slope[0]), float(curve[0])
    (2.0, 4.0)
    """
    # |e^(lam tau)| <= grow on [0, h] for every mode (one bound for all: its fastest
    # growth, none in a stable system)
    growth = float(lam.real.max(initial=0.0))
    alam = np.abs(lam).reshape((-1,) + (1,) * (np.ndim(d) - 1))
    amp = np.abs(d) * alam
    if growth > 0:  # (else the bound is 1)
        amp *= float(np.exp(growth * h))
    # (matrix-vector products: a two-column product is ~2x slower in OpenBLAS here)
    ap, (w1, w2) = np.abs(poly), poly_weights(h)
    slope, curve = ap @ w1, ap @ w2
    if lam.size:
        slope += absc @ amp
        curve += absc @ (amp * alam)
    return slope, curve


def poly_weights(h: float) -> tuple[np.ndarray, np.ndarray]:
    """``k h^(k-1)`` and ``k (k-1) h^(k-2)``, k = 0..6 (a degree-6 polynomial's bounds on
    ``[0, h]`` of its first and second derivatives, by ``|p_k|``), kept by ``h``."""
    got = _WEIGHTS.get(h)
    if got is None:
        if len(_WEIGHTS) >= 64:
            _WEIGHTS.clear()
        powers = [h ** float(k) for k in range(6)]  # (a step's h is new after an event)
        got = _WEIGHTS[h] = (
            np.array([0.0] + [k * powers[k - 1] for k in range(1, 7)]),
            np.array([0.0, 0.0] + [k * (k - 1) * powers[k - 2] for k in range(2, 7)]))
    return got


def earliest_dip(g, piece: GuardPiece, r: int, a: float, b: float, ga: float, gb: float,
                 tol: float, width: float) -> tuple[float, float, float, float] | None:
    """The first bracket ``(a', b', g(a'), g(b'))`` inside ``[a, b]`` where guard ``r``
    (the function ``g``) goes below ``-tol`` (``g(a') >= -tol > g(b')``, ``b' - a' <=
    width``), or None when the bounds of ``piece`` rule it out on every part, or it is
    not below ``-tol`` at any sample ``width`` apart (a graze shallower than the bound).

    >>> p = GuardPiece(np.zeros((1, 0), complex), np.zeros(0, complex), np.zeros(0, complex),
    ...                np.array([[1.0, -4.0, 4.0, 0, 0, 0, 0]]), 1.0)  # (1 - 2 tau)^2 - tiny
    >>> g = lambda tau: float(p(tau)[0]) - 1e-6
    >>> earliest_dip(g, p, 0, 0.0, 1.0, g(0.0), g(1.0), 1e-9, 1e-3)[:2]
    (0.4990234375, 0.5)
    """
    stack = [(a, b, ga, gb)]
    while stack:
        a, b, ga, gb = stack.pop()
        if gb < -tol and b - a <= width:
            return a, b, ga, gb
        if gb >= -tol and (b - a <= width or piece.safe(r, a, b, ga, gb, tol)):
            continue
        m = 0.5 * (a + b)
        gm = g(m)
        stack.append((m, b, gm, gb))  # the right half after the left (a stack: left first)
        if gm < -tol:
            stack = [(a, m, ga, gm)]  # a dip in the left half: nothing right of it counts
        else:
            stack.append((a, m, ga, gm))
    return None


def first_root(piece: GuardPiece, rows: np.ndarray, a: np.ndarray, ga: np.ndarray,
               g_end: np.ndarray, tol: np.ndarray, h: float, xtol: float,
               samples: int = 64) -> tuple[float, int] | None:
    """The earliest root in ``(a, h]`` of the guards ``rows`` of ``piece`` that go below
    ``-tol`` (time, row), or None.  The rows from ``a = 0`` are sampled all at once at
    ``j h / samples``, ``j = 1..samples`` (a power of 2, at least 8; one product for
    every row and instant): each row's first sample below ``-tol`` brackets its earliest
    dip at that resolution (a graze between two samples that does not reach below
    ``-tol`` at either is not an event), and the rows whose bracket comes first are
    resolved by :meth:`GuardPiece.root` (the bracket's start when it is already at or
    below zero), the earliest root, the first such row on a tie, taken.  A row from
    ``a > 0`` (a guard that just entered) is bisected from ``a`` as :func:`earliest_dip`
    does, to the earliest root so far.

    >>> p = GuardPiece(np.zeros((2, 0), complex), np.zeros(0, complex), np.zeros(0, complex),
    ...                np.array([[1.0, -3.0, 0, 0, 0, 0, 0], [1.0, -4.0, 0, 0, 0, 0, 0]]), 1.0)
    >>> rows, zero = np.arange(2), np.zeros(2)
    >>> root, r = first_root(p, rows, zero, p(0.0), p(1.0), zero + 1e-12, 1.0, 1e-14)
    >>> round(root, 12), r
    (0.25, 1)
    """
    width = h / samples
    later = (a != 0).nonzero()[0]  # (1-D: flatnonzero's ravel and dispatch left out)
    if not later.size:  # (most pieces: every row from 0)
        return _first_sampled(piece, rows, ga, g_end, tol, h, samples, xtol)
    fresh = (a == 0).nonzero()[0]
    best = _first_sampled(piece, rows[fresh], ga[fresh], g_end[fresh], tol[fresh], h,
                          samples, xtol) if fresh.size else None
    for i in later.tolist():
        end = h if best is None else best[0]
        if a[i] >= end:
            continue
        r = int(rows[i])
        gb = float(g_end[i]) if end == h else piece.value(end, r)
        dip = earliest_dip(lambda tau, r=r: piece.value(tau, r), piece, r, float(a[i]), end,
                           float(ga[i]), gb, float(tol[i]), width)
        if dip is None:
            continue
        lo, hi, glo, ghi = (float(x) for x in dip)
        root = lo if glo <= 0 else float(piece.root(r, lo, hi, glo, ghi, xtol))
        if best is None or root < best[0]:
            best = (root, r)
    return best


def _first_sampled(piece: GuardPiece, rows: np.ndarray, ga: np.ndarray, g_end: np.ndarray,
                   tol: np.ndarray, h: float, samples: int,
                   xtol: float) -> tuple[float, int] | None:
    """:func:`first_root` of rows from 0: every row at every sample at once, the first
    quarter of the samples first (the earliest sample below is all that counts: when one
    is there, the later ones are not made; an event after another in a stick wave comes
    early in the rest of the step)."""
    w = h / samples
    G = np.empty((rows.size, samples + 1))
    G[:, 0], G[:, -1] = ga, g_end
    early = max(samples // 4, 1)
    steps = _powers(piece.lam, w, early)
    G[:, 1:early + 1] = piece.sampled(rows, 0.0, None, w, steps)
    below = G[:, 1:early + 1] < -tol[:, None]
    if not below.any() and samples - 1 > early:  # the rest, from e^(lam early w) on
        G[:, early + 1:-1] = piece.sampled(rows, early * w, steps[-1], w,
                                           _powers(piece.lam, w, samples - 1 - early))
        below = G[:, 1:] < -tol[:, None]
    hit = below.any(axis=1).nonzero()[0]
    if not hit.size:
        return None
    first = below[hit].argmax(axis=1)
    jmin = int(first.min())
    best = None
    for i in hit[first == jmin].tolist():  # the rows whose first sample below comes first
        r, lo, hi = int(rows[i]), jmin * w, (jmin + 1) * w
        glo, ghi = float(G[i, jmin]), float(G[i, jmin + 1])
        root = lo if glo <= 0 else float(piece.root(r, lo, min(hi, h), glo, ghi, xtol))
        if best is None or root < best[0]:
            best = (root, r)
    return best


def _powers(lam: np.ndarray, w: float, count: int) -> np.ndarray:
    """``e^(lam j w)``, ``j = 1..count``, a row each (complex, contiguous: one exponential,
    then products by doubling: a few products, not ``count``)."""
    out = np.empty((count, lam.size), complex)
    out[0] = np.exp(lam * w)
    done = 1
    while done < count:
        k = min(done, count - done)
        np.multiply(out[:k], out[done - 1], out=out[done:done + k])
        done += k
    return out
