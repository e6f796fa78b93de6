"""Exact propagation of a stick mode of a large network: held states split off, the rest modal.

A mode of :mod:`ve_circuits.timedomain.friction` in which frictions stick holds
their relative velocities at zero: those states have zero rows in ``Am`` and
``Bm`` (*held*: constant over the piece), and the states they alone drive (a
stuck node's position, a friction's stretch) have rows on the held states only
(*ramps*: ``z(tau) = z0 + tau r``, ``r`` their constant derivative).  That makes
``Am`` defective (a held velocity feeding an integrator is a Jordan block), so it
has no eigen form, and every partial step fell back to a block exponential of the
whole mode (a 300-state rod string: ~0.1-0.5 s each, dozens per event).

Here the other states (the *core*) see the held and ramp states as an affine
input, ``z_C' = A_CC z_C + b0 + tau b1``, and ``A_CC`` is block diagonal: a stuck
node cuts a rod string into independent pieces.  Each connected block gets its
own balanced eigen form, cached by its matrix (the same piece of string stuck at
the same nodes recurs stroke after stroke), and the core is propagated exactly in
modal coordinates, ``xi(tau) = e^(lam tau) xi0 + tau phi1 b0 + tau^2 phi2 b1``.
A block whose eigenvectors are worse conditioned than ``limit`` makes the whole
form None (the caller uses the block exponential).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from ve_circuits.numerics.kernels import eigen_form, phi12

__all__ = ["GuardPiece", "ReducedForm", "first_root", "reduced_form"]

_TINY = 1e-14  # a row below this times max |Am| is rounding left by the stick constraint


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
        # |e^(lam tau)| <= grow on [0, h] for every mode (one bound for all: its fastest
        # growth, none in a stable system)
        grow = float(np.exp(max(float(lam.real.max(initial=0.0)), 0.0) * h))
        alam = np.abs(lam)
        amp = np.abs(d) * alam * grow
        # |g'| and |g''| bounds of every row at once: the modes' (|c| times the amplitudes
        # of the first and second derivatives) and the polynomial's (|p_k| times
        # k h^(k-1) and k (k-1) h^(k-2))
        # (matrix-vector products: a two-column product is ~2x slower in OpenBLAS here)
        ap, (w1, w2) = np.abs(poly), _poly_weights(h)
        self.slope, self.curve = ap @ w1, ap @ w2
        if lam.size:
            self.slope += absc @ amp
            self.curve += absc @ (amp * alam)
        self._at: dict[float, np.ndarray] = {}  # the exponentials by tau
        self._rows: dict[int, tuple] = {}  # a row's polynomial and bounds as floats
        self.pending = None  # a lazy piece's constant terms, by rows (complete)

    def complete(self, rows: np.ndarray) -> None:
        """Add the constant terms of ``rows`` a lazy piece left out
        (:meth:`ReducedForm.guard_piece`); only those rows are then evaluated."""
        if self.pending is not None:
            self.poly[rows, 0] += self.pending(rows)
            self.pending = None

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
        both = np.empty((2, 2 * v.size))
        both[0], both[1] = v.view(np.float64), (self.lam * v).view(np.float64)
        g, dg = both @ c
        return float(g) + acc, float(dg) + der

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

    def sampled(self, rows: np.ndarray, start: float, shift: tuple | None, w: float,
                steps: tuple) -> np.ndarray:
        """Guards ``rows`` at ``tau = start + j w``, ``j = 1..count``, ``(rows.size,
        count)``: ``shift`` the real and imaginary parts of ``e^(lam start)`` (None: 1),
        ``steps`` those of ``e^(lam j w)`` by row (:func:`_steps`)."""
        sr, si = steps
        taus = start + w * np.arange(1.0, sr.shape[0] + 1)
        p = self.poly[rows]
        out = p[:, 6:7] * taus  # the polynomial by Horner, every instant at once
        for k in range(5, 0, -1):
            out += p[:, k:k + 1]
            out *= taus
        out += p[:, :1]
        if self.lam.size:
            dr, di = self.d.real, self.d.imag
            if shift is not None:
                dr, di = dr * shift[0] - di * shift[1], dr * shift[1] + di * shift[0]
            cr, ci = self.cr[rows], self.ci[rows]
            # c d e^(lam start) by row, times the steps (real arithmetic: a complex product
            # broadcast over rows is ~20x slower in numpy)
            out += (cr * dr - ci * di) @ sr.T
            out -= (cr * di + ci * dr) @ si.T
        return out

    def safe(self, r: int, a: float, b: float, ga: float, gb: float, tol: float) -> bool:
        """Guard ``r`` is proved to stay above ``-tol`` on ``[a, b]`` by the bounds."""
        _, slope, curve, _ = self._row(r)
        w = b - a
        low = max(0.5 * (ga + gb - slope * w), min(ga, gb) - curve * w * w / 8)
        return low >= -tol


_WEIGHTS: dict[float, tuple[np.ndarray, np.ndarray]] = {}


def _poly_weights(h: float) -> tuple[np.ndarray, np.ndarray]:
    """``k h^(k-1)`` and ``k (k-1) h^(k-2)``, k = 0..6 (a degree-6 polynomial's bounds on
    ``[0, h]`` of its first and second derivatives, by ``|p_k|``), kept by ``h``."""
    got = _WEIGHTS.get(h)
    if got is None:
        if len(_WEIGHTS) >= 64:
            _WEIGHTS.clear()
        k = np.arange(7.0)
        w1, w2 = np.zeros(7), np.zeros(7)
        w1[1:] = k[1:] * h ** (k[1:] - 1)
        w2[2:] = k[2:] * (k[2:] - 1) * h ** (k[2:] - 2)
        got = _WEIGHTS[h] = (w1, w2)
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


def _steps(lam: np.ndarray, w: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """``e^(lam j w)``, ``j = 1..count``, as rows (one exponential, then products): its
    real and imaginary parts, each contiguous."""
    out = np.empty((count, lam.size), complex)
    out[0] = np.exp(lam * w)
    for j in range(1, count):
        np.multiply(out[j - 1], out[0], out=out[j])
    return out.real.copy(), out.imag.copy()


_EIGHTHS: dict[float, np.ndarray] = {}


def _eighths(h: float) -> np.ndarray:
    """``[0, h]``'s eighths as :func:`earliest_dip` on it computes them (midpoints
    ``(a + b) / 2``, three levels), kept by ``h``."""
    got = _EIGHTHS.get(h)
    if got is None:
        points = np.array([0.0, h])
        for _ in range(3):
            both = np.empty(2 * points.size - 1)
            both[0::2], both[1::2] = points, 0.5 * (points[:-1] + points[1:])
            points = both
        if len(_EIGHTHS) >= 64:
            _EIGHTHS.clear()
        got = _EIGHTHS[h] = points
    return got


def _safe_parts(piece: GuardPiece, rows: np.ndarray, G: np.ndarray, T: np.ndarray,
                tol: np.ndarray) -> np.ndarray:
    """``(rows, parts)``: the bounds prove guard ``rows[i]`` above ``-tol[i]`` between the
    samples ``G[i, j]``, ``G[i, j + 1]`` (at ``T[j]``, ``T[j + 1]``)."""
    span = np.diff(T)[None, :]
    lo, hi = G[:, :-1], G[:, 1:]
    low = np.maximum(0.5 * (lo + hi - piece.slope[rows, None] * span),
                     np.minimum(lo, hi) - piece.curve[rows, None] * span * span / 8)
    return low >= -tol[:, None]


class _Samples:
    """The rows from ``a = 0`` of :func:`first_root` at the eighths of ``[0, h]`` (all at
    once: points where :func:`earliest_dip` on ``[0, h]`` samples, as it computes them,
    :func:`_eighths`), and which eighths the bounds clear between their two
    samples."""

    def __init__(self, piece: GuardPiece, rows: np.ndarray, ga: np.ndarray,
                 g_end: np.ndarray, tol: np.ndarray, h: float, samples: int) -> None:
        self.piece, self.rows, self.tol, self.h = piece, rows, tol, h
        self.width = h / samples
        self.Tc = _eighths(h)
        G = np.empty((rows.size, 9))
        G[:, 0], G[:, -1] = ga, g_end
        G[:, 1:-1] = piece.sampled(rows, 0.0, None, h / 8, _steps(piece.lam, h / 8, 7))
        self.G = G
        self.clear = _safe_parts(piece, rows, G, self.Tc, tol)
        self.whole = self.clear.all(axis=1).tolist()  # cleared on all of [0, h]
        self.upto: tuple[float, list] | None = None  # ... on [0, end]

    def cleared(self, i: int, end: float) -> bool:
        """Row ``i``'s eighths up to ``end`` are all cleared (all rows at once, for each
        ``end``)."""
        if end >= self.h:
            return self.whole[i]
        if self.upto is None or self.upto[0] != end:
            last = int(np.searchsorted(self.Tc, end)) - 1
            self.upto = (end, self.clear[:, :last + 1].all(axis=1).tolist())
        return self.upto[1][i]

    def search(self, i: int, end: float):
        """Row ``i`` on ``[0, end]``: the bisection's bracket or None (``end = h``: the
        bisection of each eighth it would reach, in order), or :data:`_BISECT` (``end < h``:
        the bisection of ``[0, end]`` has points of its own)."""
        piece, r, G, Tc = self.piece, int(self.rows[i]), self.G[i], self.Tc
        if end < self.h:  # the eighths up to the end proved clear, or the bisection
            for q in np.flatnonzero(~self.clear[i]).tolist():
                if Tc[q] >= end:
                    break
                b, gb = (float(Tc[q + 1]), float(G[q + 1])) if Tc[q + 1] <= end else (
                    end, piece.value(end, r))
                if not _proved(piece, r, float(Tc[q]), b, float(G[q]), gb,
                               float(self.tol[i]), self.width):
                    return _BISECT
            return None
        for q in np.flatnonzero(~self.clear[i]).tolist():
            dip = earliest_dip(lambda tau: piece.value(tau, r), piece, r, float(Tc[q]),
                               float(Tc[q + 1]), float(G[q]), float(G[q + 1]),
                               float(self.tol[i]), self.width)
            if dip is not None:
                return dip
        return None


_BISECT = object()


def _proved(piece: GuardPiece, r: int, a: float, b: float, ga: float, gb: float, tol: float,
            width: float) -> bool:
    """Guard ``r`` is proved to stay above ``-tol`` on ``[a, b]``: by the bounds, on parts
    halved down to ``width`` (False as soon as a sample is below ``-tol`` or a part that
    small is not cleared)."""
    stack = [(a, b, ga, gb)]
    while stack:
        a, b, ga, gb = stack.pop()
        if gb < -tol:
            return False
        if piece.safe(r, a, b, ga, gb, tol):
            continue
        if b - a <= width:
            return False
        m = 0.5 * (a + b)
        gm = piece.value(m, r)
        stack += [(m, b, gm, gb), (a, m, ga, gm)]
    return True


def first_root(piece: GuardPiece, rows: np.ndarray, a: np.ndarray, ga: np.ndarray,
               g_end: np.ndarray, tol: np.ndarray, h: float, xtol: float,
               samples: int = 64) -> tuple[float, int] | None:
    """The earliest root in ``(a, h]`` of the guards ``rows`` of ``piece`` that go below
    ``-tol`` (time, row), or None: row after row, each from its ``a`` (value ``ga``) to
    ``h`` (``g_end``) or to the earliest root found so far, the bracket as
    :func:`earliest_dip` finds it with ``width = h / samples`` (a power of 2, at least
    8), the root then by :meth:`GuardPiece.root` (or the bracket's start when it is
    already at or below zero).  The rows from ``a = 0`` are sampled where the bisection
    samples (:class:`_Samples`): what it finds is the earliest of its points below
    ``-tol`` (it passes over only what the bounds prove to stay above), so an eighth of
    the piece, or a part of it, that the bounds clear between its two samples is passed
    over, the others sampled.  A row after a root is cleared the same way up to it, and
    bisected only where that fails; a row from ``a > 0`` is bisected.

    >>> p = GuardPiece(np.zeros((2, 0), complex), np.zeros(0, complex), np.zeros(0, complex),
    ...                np.array([[1.0, -3.0, 0, 0, 0, 0, 0], [1.0, -4.0, 0, 0, 0, 0, 0]]), 1.0)
    >>> rows, zero = np.arange(2), np.zeros(2)
    >>> root, r = first_root(p, rows, zero, p(0.0), p(1.0), zero + 1e-12, 1.0, 1e-14)
    >>> round(root, 12), r
    (0.25, 1)
    """
    width = h / samples
    fresh = np.flatnonzero(a == 0)
    where = np.full(rows.size, -1)
    where[fresh] = np.arange(fresh.size)
    grid = _Samples(piece, rows[fresh], ga[fresh], g_end[fresh], tol[fresh], h, samples) \
        if fresh.size else None
    # the earliest dip so far: its root (None until it is needed: a bracket's end is a
    # bound on it that clears most later rows as well), row and bracket
    best: list | None = None
    starts, at = a.tolist(), where.tolist()
    for i in range(rows.size):
        end = h if best is None else best[3] if best[0] is None else best[0]
        f = at[i]
        if starts[i] >= end or (f >= 0 and grid.cleared(f, end)):
            continue
        if best is not None and best[0] is None:  # searched up to the root itself
            end = _resolve(piece, best, xtol)
            if starts[i] >= end or (f >= 0 and grid.cleared(f, end)):
                continue
        r = int(rows[i])
        dip = _BISECT if f < 0 else grid.search(f, end)
        if dip is _BISECT:
            gb = float(g_end[i]) if end == h else piece.value(end, r)
            dip = earliest_dip(lambda tau, r=r: piece.value(tau, r), piece, r, float(a[i]),
                               end, float(ga[i]), gb, float(tol[i]), width)
        if dip is None:
            continue
        lo, hi, glo, ghi = (float(x) for x in dip)
        new = [lo if glo <= 0 else None, r, lo, hi, glo, ghi]
        # (its root is at most hi: before the last one when hi is)
        if best is None or hi < end or _resolve(piece, new, xtol) < end:
            best = new
    if best is None:
        return None
    return _resolve(piece, best, xtol), best[1]


def _resolve(piece: GuardPiece, best: list, xtol: float) -> float:
    """The root of ``best = [root or None, row, lo, hi, g(lo), g(hi)]`` (found once)."""
    if best[0] is None:
        best[0] = float(piece.root(best[1], best[2], best[3], best[4], best[5], xtol))
    return best[0]


@dataclass(frozen=True)
class ReducedForm:
    """``held``, ``ramp``, ``core`` index arrays (the core ordered block by block, so each
    block of ``A_CC`` is one contiguous slice of it); the core's ``lam``; its eigen form
    block by block, ``blocks`` = ``((slice, (lam, W.real, W.imag, V.real, V.imag)), ...)``
    (the arrays are the block cache's own, shared by every mode with that block: nothing
    of size core x core is made per mode); and the pieces of ``Am``/``Bm`` the
    propagation needs."""

    held: np.ndarray
    ramp: np.ndarray
    core: np.ndarray
    lam: np.ndarray
    A_rh: np.ndarray  # ramp rows on the held states
    B_r: np.ndarray  # ramp rows of Bm
    A_ch: np.ndarray  # core rows on the held states
    A_cr: np.ndarray  # core rows on the ramp states
    B_c: np.ndarray
    blocks: tuple = ()
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def nbytes(self) -> int:
        """Bytes of this form's own arrays (the shared block forms not counted: the
        block cache bounds them) and of its kept modal guard rows."""
        own = sum(a.nbytes for a in (self.held, self.ramp, self.core, self.lam, self.A_rh,
                                     self.B_r, self.A_ch, self.A_cr, self.B_c))
        return own + sum(a.nbytes for got in self.memo.values() for a in got)

    def _modal(self, vectors) -> list[np.ndarray]:
        """``W @ v`` (complex) of each core vector ``v``, block by block."""
        out = [np.empty(self.core.size, complex) for _ in vectors]
        for sl, (_, Wr, Wi, _, _) in self.blocks:
            for o, v in zip(out, vectors, strict=True):
                vb = v[sl]
                o[sl] = Wr @ vb + 1j * (Wi @ vb)
        return out

    def modal_inputs(self, *, columns: int = 8) -> tuple[np.ndarray, np.ndarray, bool]:
        """The core's affine input in modal coordinates as matrices, for :meth:`start`:
        ``W [A_ch, A_cr, B_c]`` (real and imaginary parts) when there are at most
        ``columns`` held and ramp states (a few stuck nodes: then no product with ``W``
        is left a piece but the core's own), else ``W B_c`` only; and which of the two."""
        full = self.held.size + self.ramp.size <= columns
        X = np.hstack([self.A_ch, self.A_cr, self.B_c]) if full else self.B_c
        Mr, Mi = np.empty(X.shape), np.empty(X.shape)
        for sl, (_, Wr, Wi, _, _) in self.blocks:
            Mr[sl], Mi[sl] = Wr @ X[sl], Wi @ X[sl]
        return Mr, Mi, full

    def start(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, *,
              inputs: tuple | None = None) -> tuple:
        """What a piece from ``z`` needs, once for its propagation and its guards:
        ``(zh, zr, rate, xi0, b0, b1)`` -- the held and ramp states, the ramps' constant
        derivative, and the core in modal coordinates with its affine input ``b0 + tau
        b1`` (``xi' = lam xi + b0 + tau b1``).  ``inputs``: :meth:`modal_inputs`, when the
        caller keeps them (then only the held and ramp states' part is taken into modal
        coordinates)."""
        zh, zr, zc = z[self.held], z[self.ramp], z[self.core]
        rate = self.A_rh @ zh + self.B_r @ nu0  # the ramps' constant derivative
        if not self.core.size:
            none = np.zeros(0, complex)
            return zh, zr, rate, none, none, none
        if inputs is not None:
            Mr, Mi, full = inputs
            if full:  # W [A_ch, A_cr, B_c] kept: only the core's own W z_c
                x0, x1 = np.concatenate([zh, zr, nu0]), np.concatenate([rate, dnu])
                k = zh.size
                xi0, = self._modal((zc,))
                return (zh, zr, rate, xi0, Mr @ x0 + 1j * (Mi @ x0),
                        Mr[:, k:] @ x1 + 1j * (Mi[:, k:] @ x1))
            fh = self.A_ch @ zh + self.A_cr @ zr  # W B_c kept: W times the rest
            f1 = self.A_cr @ rate
            if f1.any():
                xi0, b0, b1 = self._modal((zc, fh, f1))
            else:  # no ramp feeds the core
                (xi0, b0), b1 = self._modal((zc, fh)), np.zeros(zc.size, complex)
            b0 += Mr @ nu0 + 1j * (Mi @ nu0)
            b1 += Mr @ dnu + 1j * (Mi @ dnu)
            return zh, zr, rate, xi0, b0, b1
        f0 = self.A_ch @ zh + self.A_cr @ zr + self.B_c @ nu0
        f1 = self.A_cr @ rate + self.B_c @ dnu
        # complex products as real ones: a complex matrix-vector product through a
        # threaded BLAS on a shared machine costs ~100x its real parts (measured); and
        # three matrix-vector products, not one with three columns (numpy: 1.7x faster)
        xi0, b0, b1 = self._modal((zc, f0, f1))
        return zh, zr, rate, xi0, b0, b1

    def propagate(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, tau: float,
                  phis: dict | None = None, start: tuple | None = None) -> np.ndarray:
        """``z(tau)`` (``phis``: a cache of ``(e^(lam tau), tau phi1, tau^2 phi2)`` by tau;
        ``start``: :meth:`start` of this piece, when the caller has it)."""
        zh, zr, rate, xi0, b0, b1 = self.start(z, nu0, dnu) if start is None else start
        out = np.empty_like(z)
        out[self.held] = zh
        out[self.ramp] = zr + tau * rate
        if not self.core.size:
            return out
        got = phis.get(tau) if phis is not None else None
        if got is None:
            x = self.lam * tau
            p1, p2 = phi12(x)
            got = (np.exp(x), tau * p1, tau * tau * p2)
            if phis is not None:
                if len(phis) >= 16:
                    phis.clear()
                phis[tau] = got
        e, q1, q2 = got
        xi = e * xi0 + q1 * b0 + q2 * b1
        xr, xim = xi.real, xi.imag
        zc = np.empty(self.core.size)
        for sl, (_, _, _, Vr, Vi) in self.blocks:
            zc[sl] = Vr @ xr[sl] - Vi @ xim[sl]
        out[self.core] = zc
        return out

    def guard(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, gz: np.ndarray,
              gnu: np.ndarray, h: float):
        """The guard ``gz z(tau) + gnu nu(tau)`` along the piece from ``z`` as a function
        of ``tau`` in ``[0, h]`` (one row of :meth:`guard_piece`)."""
        piece = self.guard_piece(z, nu0, dnu, gz[None, :], gnu[None, :], h)
        return lambda tau: float(piece(tau)[0])

    def guard_piece(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, Gz: np.ndarray,
                    Gnu: np.ndarray, h: float, *, memo: bool = False,
                    start: tuple | None = None, columns: tuple | None = None,
                    lazy: bool = False) -> GuardPiece:
        """The guards ``Gz z(tau) + Gnu nu(tau)`` (one per row) along the piece from ``z``
        over ``tau`` in ``[0, h]``: ``Re(sum_k C_k e^(lam_k tau)) + P(tau)``, set up once (a
        root search then costs one exponential of the fast modes an evaluation, not a
        propagation).  A mode with ``|lam| h >= 1e-3`` is ``(xi0 - alpha) e^(lam tau) +
        alpha + beta tau`` (``beta = -b1/lam``, ``alpha = (beta - b0)/lam``); a slower one
        its Taylor series to ``tau^6``.  ``memo``: ``Gz`` is the mode's own guards (their
        modal rows ``Gz V`` are kept, step after step); ``start``: as :meth:`propagate`;
        ``columns``: ``Gz``'s held and ramp columns, when the caller keeps them; ``lazy``:
        the constant terms (which no bound needs) left to :meth:`GuardPiece.complete` of
        the rows the caller then looks at."""
        zh, zr, rate, xi0, b0, b1 = self.start(z, nu0, dnu) if start is None else start
        poly = np.zeros((Gz.shape[0], 7))
        at = None
        if columns is not None:  # the held and ramp states' part from their columns
            Gh, Gr = columns
            if not lazy:
                poly[:, 0] = Gh @ zh + Gr @ zr + Gnu @ nu0
            poly[:, 1] = Gr @ rate + Gnu @ dnu
        else:  # ... as products of the whole rows (no column copies)
            at, slope = np.zeros(z.size), np.zeros(z.size)
            at[self.held], at[self.ramp], slope[self.ramp] = zh, zr, rate
            if not lazy:
                poly[:, 0] = Gz @ at + Gnu @ nu0
            poly[:, 1] = Gz @ slope + Gnu @ dnu

        def constant(rows, alpha=None, cr=None, ci=None):  # the rows' deferred constant terms
            part = (columns[0][rows] @ zh + columns[1][rows] @ zr if at is None else
                    Gz[rows] @ at) + Gnu[rows] @ nu0
            return part if alpha is None else part + cr[rows] @ alpha.real - ci[rows] @ \
                alpha.imag
        lam = self.lam
        fast = np.abs(lam) * h >= 1e-3
        if not self.core.size:
            none = np.zeros(0, complex)
            piece = GuardPiece(np.zeros((Gz.shape[0], 0), complex), none, none, poly, h)
            if lazy:
                piece.pending = constant
            return piece
        absc, cr, ci, sr, si = self._modal_rows(Gz, fast, memo)
        lf = lam[fast]
        beta = -b1[fast] / lf
        alpha = (beta - b0[fast]) / lf
        if not lazy:
            poly[:, 0] += cr @ alpha.real - ci @ alpha.imag
        poly[:, 1] += cr @ beta.real - ci @ beta.imag
        if sr.shape[1]:
            ls = lam[~fast]
            term = xi0[~fast]
            series = [term, ls * term + b0[~fast]]
            series.append((ls * series[1] + b1[~fast]) / 2)
            for k in range(3, 7):
                series.append(ls * series[-1] / k)
            S = np.array(series).T
            poly += sr @ S.real - si @ S.imag
        piece = GuardPiece(None, xi0[fast] - alpha, lf, poly, h, absc, (cr, ci))
        if lazy:
            piece.pending = lambda rows: constant(rows, alpha, cr, ci)
        return piece

    def _modal_rows(self, Gz: np.ndarray, fast: np.ndarray, memo: bool):
        """``Gz[:, core] @ V`` split at ``fast``: the fast columns' moduli, real and
        imaginary parts, and the slow columns' real and imaginary parts; kept by the split
        when ``memo`` (the mode's own guards: a few splits, the grid step's and the pieces' after
        events).  The guard rows have a few entries each (a velocity, a spring force):
        each block is multiplied by the rows that read it only."""
        key = fast.tobytes()
        got = self.memo.get(key) if memo else None
        if got is None:
            G = Gz[:, self.core]
            cr, ci = np.zeros(G.shape), np.zeros(G.shape)
            reads = G != 0
            for sl, (_, _, _, Vr, Vi) in self.blocks:
                rows = np.flatnonzero(reads[:, sl].any(axis=1))
                if rows.size:
                    Gb = G[rows, sl]
                    cr[rows, sl], ci[rows, sl] = Gb @ Vr, Gb @ Vi
            fr, fi = np.ascontiguousarray(cr[:, fast]), np.ascontiguousarray(ci[:, fast])
            got = (np.hypot(fr, fi), fr, fi, np.ascontiguousarray(cr[:, ~fast]),
                   np.ascontiguousarray(ci[:, ~fast]))
            if memo:
                if len(self.memo) >= 3:  # bounded: a few splits
                    self.memo.clear()
                self.memo[key] = got
        return got

    @property
    def V(self) -> np.ndarray:
        """The core's eigenvectors (complex, block diagonal), assembled from its blocks."""
        return self._dense(3)

    @property
    def W(self) -> np.ndarray:
        """The inverse of :attr:`V`, assembled from its blocks."""
        return self._dense(1)

    def _dense(self, at: int) -> np.ndarray:
        out = np.zeros((self.core.size, self.core.size), complex)
        for sl, form in self.blocks:
            out[sl, sl] = form[at] + 1j * form[at + 1]
        return out


def _blocks(A: np.ndarray) -> list[np.ndarray]:
    """Index sets of the connected blocks of ``A``'s pattern (undirected)."""
    rows, cols = np.nonzero(A)  # a few entries a row: the pattern from its indices
    return _components(A.shape[0], rows, cols)


def _components(n: int, rows: np.ndarray, cols: np.ndarray, *,
                symmetric: bool = False) -> list[np.ndarray]:
    """Index sets of the connected blocks of the pattern ``(rows, cols)`` (sorted by row)
    on ``n`` nodes, in the order of their first node (``symmetric``: each entry's mirror
    is in the pattern too)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    indptr = np.zeros(n + 1, dtype=np.int32)  # sorted by row: CSR directly, no COO
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    pattern = csr_matrix((np.ones(rows.size), cols.astype(np.int32), indptr), shape=(n, n))
    if symmetric:  # a symmetric pattern's strong components are its blocks (no transpose)
        _, label = connected_components(pattern, directed=True, connection="strong")
    else:
        _, label = connected_components(pattern, directed=False)
    order = np.argsort(label, kind="stable")  # each block's nodes ascending
    cuts = [0, *(np.flatnonzero(np.diff(label[order])) + 1).tolist(), n]
    blocks = [order[a:b] for a, b in pairwise(cuts)]
    if symmetric:  # in the order of their first node, as the undirected search numbers them
        blocks.sort(key=lambda block: int(block[0]))
    return blocks


#: The eigen forms of core blocks kept at most (bytes, their five arrays); past it the
#: cache is emptied (forms are made again on demand: the same results, more time).
BLOCK_CACHE_BYTES = 256 * 2**20


def _block_form(A: np.ndarray, cache: dict, limit: float):
    """``(lam, W.real, W.imag, V.real, V.imag)`` of a core block (balanced, contiguous
    parts), or None when its eigenvectors are worse conditioned than ``limit``; cached by
    the block's matrix, bounded by :data:`BLOCK_CACHE_BYTES`."""
    import scipy.linalg as sla

    key = (A.shape[0], A.tobytes())
    if key not in cache:
        Ab, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
        form = eigen_form(Ab)
        if form is None or form[3] > limit or not np.all(np.isfinite(form[0])):
            got = None
        else:
            lam, Vb, Wb, _ = form
            V, W = scale[:, None] * Vb, Wb / scale[None, :]
            got = (lam, *(np.ascontiguousarray(x) for x in (W.real, W.imag, V.real, V.imag)))
        _keep(cache, key, got, (0 if got is None else sum(x.nbytes for x in got))
              + len(key[1]))
    return cache[key]


def _keep(cache: dict, key, value, nbytes: int) -> None:
    """``cache[key] = value`` counted in ``cache["bytes"]``; past
    :data:`BLOCK_CACHE_BYTES` the cache is emptied first."""
    used = cache.get("bytes", 0) + nbytes
    if used > BLOCK_CACHE_BYTES:
        cache.clear()
        used = nbytes
    cache["bytes"] = used
    cache[key] = value


def _split(nonzero: np.ndarray, B: np.ndarray, m: int):
    """The held, ramp and core masks of a mode from its pattern ``nonzero`` and its
    (thresholded) ``B``."""
    held_mask = ~np.any(nonzero, axis=1) & ~np.any(B != 0, axis=1)
    off_held = np.any(nonzero[:, ~held_mask], axis=1)
    ramp_mask = ~held_mask & ~off_held & ~np.any(B[:, :m] != 0, axis=1)
    return held_mask, ramp_mask, ~(held_mask | ramp_mask)


def _form(A: np.ndarray, B: np.ndarray, held, ramp, core, blocks, block_form
          ) -> ReducedForm | None:
    """The form from the split (``A``, ``B``: the mode's matrices on the ramp and core
    rows) and the core's blocks (index sets into ``core``), each block's eigen form by
    ``block_form(block)`` (None: the whole form is None)."""
    out, order, at = [], [], 0
    for block in blocks:
        form = block_form(block)
        if form is None:
            return None
        out.append((slice(at, at + block.size), form))
        order.append(block)
        at += block.size
    if order:  # the core block by block: each block one slice
        core = core[np.concatenate(order)]
    lam = np.concatenate([form[0] for _, form in out]) if out else np.zeros(0, complex)
    def part(rows, cols):  # A[np.ix_(rows, cols)], in two gathers (half the time)
        return A.take(rows, axis=0).take(cols, axis=1)

    return ReducedForm(held, ramp, core, lam, part(ramp, held), B[ramp], part(core, held),
                       part(core, ramp), B[core], tuple(out))


def reduced_form(Am: np.ndarray, Bm: np.ndarray, m: int, *, cache: dict,
                 limit: float = 1e6) -> ReducedForm | None:
    """The held/ramp/core split of a mode ``z' = Am z + Bm nu`` (``nu = [u, du/dt, 1]``,
    ``m`` inputs), or None when a core block has no trusted eigen form.

    Examples
    --------
    A mass held still (row 0 zero) whose position (row 1) ramps from its velocity,
    beside a free oscillator (rows 2, 3):

    >>> A = np.array([[0.0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, -4, 0]])
    >>> r = reduced_form(A, np.zeros((4, 1)), 0, cache={})
    >>> r.held.tolist(), r.ramp.tolist(), r.core.tolist()
    ([0], [1], [2, 3])
    >>> z = r.propagate(np.array([0.0, 1.0, 1.0, 0.0]), np.ones(1), np.zeros(1), np.pi / 4)
    >>> [round(float(v), 12) + 0.0 for v in z]
    [0.0, 1.0, 0.0, -2.0]
    """
    size = np.abs(Am)
    scale = float(size.max(initial=0.0)) or 1.0
    nonzero = size > _TINY * scale  # (an exact zero is not above it)
    A = np.where(nonzero, Am, 0.0)
    B = np.where(np.abs(Bm) <= _TINY * max(float(np.abs(Bm).max(initial=0.0)), 1e-300), 0.0,
                 Bm)
    held, ramp, core = (np.flatnonzero(k) for k in _split(nonzero, B, m))
    Acc = A[np.ix_(core, core)]
    blocks = _blocks(Acc) if core.size else []
    return _form(A, B, held, ramp, core, blocks,
                 lambda block: _block_form(Acc[np.ix_(block, block)], cache, limit))


@dataclass(frozen=True)
class ModePattern:
    """What every mode of one linear part ``z' = Z0 z + N0 nu`` shares when a mode
    differs from it only in *cleared* rows (a stuck mass: the stick constraint leaves
    rounding of them) and *lit* ones (a slipping friction's force in ``N0``'s last
    column), and :func:`reduced_form`'s rounding threshold sees nothing else there
    (:func:`mode_pattern` checks it): the split and the core's blocks then follow from
    the rows alone (:func:`reduced_form_of`), no matrix of the mode read."""

    key: tuple
    Z0: np.ndarray  # its zeros +0: the block matrices byte for byte reduced_form's
    rows: np.ndarray  # Z0's pattern, entry by entry (sorted by row)
    cols: np.ndarray
    indptr: np.ndarray
    links: tuple  # (rows, cols) of Z0's pattern and its mirror, sorted by row
    any_a: np.ndarray  # a row with an entry of Z0
    any_b: np.ndarray  # of N0
    any_bu: np.ndarray  # of N0's input columns


def mode_pattern(key: tuple, Z0: np.ndarray, N0: np.ndarray, m: int, *, varying: np.ndarray,
                 residue_z: np.ndarray, residue_nu: np.ndarray, lit: np.ndarray
                 ) -> ModePattern | None:
    """The :class:`ModePattern` of a linear part, or None when the threshold could tell.

    ``varying``: the rows a mode may clear or light; ``residue_z``, ``residue_nu``: what
    a cleared row of them is left with; ``lit``: what a lit one gets in the last column
    (a row each).  None unless every entry of ``Z0`` and ``N0`` (and every lit value)
    is above the threshold of any mode, and every residue below it.

    >>> Z0 = np.array([[0.0, -2.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> pat = mode_pattern(("demo",), Z0, np.zeros((3, 1)), 0, varying=np.array([0]),
    ...                    residue_z=np.zeros((1, 3)), residue_nu=np.zeros((1, 1)),
    ...                    lit=np.array([-1.0]))
    >>> pat.rows.tolist(), pat.cols.tolist()
    ([0, 1, 2], [1, 0, 0])
    """
    never = np.ones(Z0.shape[0], dtype=bool)
    never[varying] = False
    az, an = np.abs(Z0), np.abs(N0)
    rz = float(np.abs(residue_z).max(initial=0.0))
    rn = float(np.abs(residue_nu).max(initial=0.0))
    alit = np.abs(lit)
    values = az[az > 0]
    if not values.size or np.any(N0[varying, -1] != 0):
        return None
    if values.min() <= _TINY * max(float(az.max()), rz):
        return None  # an entry of Z0 some mode's threshold would drop
    if rz > _TINY * float(az[never].max(initial=0.0)):
        return None  # a residue some mode's threshold would keep
    b_values = np.concatenate([an[an > 0], alit[alit > 0]])
    b_top = max(float(b_values.max(initial=0.0)), rn, 1e-300)
    if b_values.size and b_values.min() <= _TINY * b_top:
        return None
    if rn > _TINY * max(float(an[never].max(initial=0.0)), 1e-300):
        return None
    rows, cols = np.nonzero(Z0)
    indptr = np.zeros(Z0.shape[0] + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=Z0.shape[0]), out=indptr[1:])
    links = np.nonzero((Z0 != 0) | (Z0 != 0).T)
    return ModePattern(key, np.where(Z0 != 0, Z0, 0.0), rows, cols, indptr, links,
                       np.any(Z0 != 0, axis=1), np.any(N0 != 0, axis=1),
                       np.any(N0[:, :m] != 0, axis=1))


def reduced_form_of(pattern: ModePattern, Bm: np.ndarray, cleared: np.ndarray,
                    lit: np.ndarray, *, cache: dict, limit: float = 1e6
                    ) -> ReducedForm | None:
    """:func:`reduced_form` of the mode of ``pattern``'s linear part whose rows
    ``cleared`` are cleared and rows ``lit`` lit (``Bm`` its input matrix): the same
    form, from the pattern's rows (the blocks' eigen forms by their index sets first,
    then by their matrices, in ``cache``).

    >>> Z0 = np.array([[0.0, -2.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> pat = mode_pattern(("demo",), Z0, np.zeros((3, 1)), 0, varying=np.array([0]),
    ...                    residue_z=np.zeros((1, 3)), residue_nu=np.zeros((1, 1)),
    ...                    lit=np.array([-1.0]))
    >>> r = reduced_form_of(pat, np.zeros((3, 1)), np.array([0]), np.array([], int), cache={})
    >>> r.held.tolist(), r.ramp.tolist(), r.core.tolist()  # held still: all at rest
    ([0], [1, 2], [])
    """
    any_a, any_b, any_bu = pattern.any_a.copy(), pattern.any_b.copy(), pattern.any_bu.copy()
    any_b[lit] = True
    any_a[cleared] = any_b[cleared] = any_bu[cleared] = False
    held_mask = ~any_a & ~any_b
    hit = np.zeros(pattern.cols.size + 1, dtype=np.int64)
    np.cumsum(~held_mask[pattern.cols], out=hit[1:])  # entries in columns not held
    off_held = hit[pattern.indptr[1:]] > hit[pattern.indptr[:-1]]
    off_held[cleared] = False
    ramp_mask = ~held_mask & ~off_held & ~any_bu
    core_mask = ~(held_mask | ramp_mask)
    held, ramp, core = (np.flatnonzero(k) for k in (held_mask, ramp_mask, core_mask))
    blocks = []
    if core.size:
        a, b = pattern.links
        keep = core_mask[a] & core_mask[b]
        at = np.cumsum(core_mask) - 1  # a core state's place in the core
        blocks = _components(core.size, at[a[keep]], at[b[keep]], symmetric=True)

    def block_form(block: np.ndarray):
        states = core[block]
        key = ("states", pattern.key, states.tobytes())
        got = cache.get(key, _ABSENT)
        if got is _ABSENT:
            got = _block_form(pattern.Z0[np.ix_(states, states)], cache, limit)
            _keep(cache, key, got, len(key[2]))
        return got

    return _form(pattern.Z0, Bm, held, ramp, core, blocks, block_form)


_ABSENT = object()
