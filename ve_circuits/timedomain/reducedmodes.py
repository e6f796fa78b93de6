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
from functools import partial

import numpy as np

from ve_circuits.numerics.graphs import components
from ve_circuits.numerics.kernels import eigen_form, phi12
from ve_circuits.timedomain.blockforms import NOT_CHAIN, DenseBlock, chain_form
from ve_circuits.timedomain.guardsearch import GuardPiece, padded_dot

__all__ = ["ReducedForm", "reduced_form", "slow_rows", "slow_series"]

_TINY = 1e-14  # a row below this times max |Am| is rounding left by the stick constraint


@dataclass(frozen=True)
class ReducedForm:
    """``held``, ``ramp``, ``core`` index arrays (the core ordered block by block, so each
    block of ``A_CC`` is one contiguous slice of it); the core's ``lam``; its eigen form
    block by block, ``blocks`` = ``((slice, form), ...)`` (each form a
    :class:`~ve_circuits.timedomain.blockforms.DenseBlock` or
    :class:`~ve_circuits.timedomain.blockforms.ChainBlock`, whose methods give the
    products; the block cache's own, shared by every mode with that block: nothing of
    size core x core is made per mode); and the pieces of ``Am``/``Bm`` the propagation
    needs."""

    held: np.ndarray
    ramp: np.ndarray
    core: np.ndarray
    lam: np.ndarray
    A_rh: np.ndarray  # ramp rows on the held states
    B_r: np.ndarray  # ramp rows of Bm
    A_ch: np.ndarray  # core rows on the held states ``hc`` (the held states they read)
    A_cr: np.ndarray  # core rows on the ramp states ``rc`` (the ramp states they read)
    B_c: np.ndarray
    hc: np.ndarray  # (a core reads a few held and ramp states: those next to its blocks)
    rc: np.ndarray
    blocks: tuple = ()
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def nbytes(self) -> int:
        """Bytes of this form's own arrays (the shared block forms not counted: the
        block cache bounds them) and of its kept modal guard rows."""
        own = sum(a.nbytes for a in (self.held, self.ramp, self.core, self.lam, self.A_rh,
                                     self.B_r, self.A_ch, self.A_cr, self.B_c, self.hc,
                                     self.rc))
        return own + sum(a.nbytes for got in self.memo.values() for a in got)

    def _modal(self, vectors) -> list[np.ndarray]:
        """``W @ v`` (complex) of each core vector ``v`` (or matrix of such columns), block
        by block."""
        out = [np.empty(v.shape, complex) for v in vectors]
        for sl, form in self.blocks:
            for o, v in zip(out, vectors, strict=True):
                form.modal(v[sl], out=o[sl])
        return out

    def modal_inputs(self, *, columns: int = 8) -> tuple[np.ndarray, np.ndarray, bool]:
        """The core's affine input in modal coordinates as matrices, for :meth:`start`:
        ``W [A_ch, A_cr, B_c]`` (real and imaginary parts) when there are at most
        ``columns`` held and ramp states (a few stuck nodes: then no product with ``W``
        is left a piece but the core's own), else ``W B_c`` only; and which of the two."""
        full = self.held.size + self.ramp.size <= columns
        X = np.hstack([*self.wide(), self.B_c]) if full else self.B_c
        Mr, Mi = np.empty(X.shape), np.empty(X.shape)
        for sl, form in self.blocks:
            got = form.modal(X[sl])
            Mr[sl], Mi[sl] = got.real, got.imag
        return Mr, Mi, full

    def wide(self) -> tuple[np.ndarray, np.ndarray]:
        """The core's rows on every held and every ramp state (``A_ch``, ``A_cr`` with
        the columns they do not read put back as zeros)."""
        Ah = np.zeros((self.core.size, self.held.size))
        Ar = np.zeros((self.core.size, self.ramp.size))
        Ah[:, self.hc], Ar[:, self.rc] = self.A_ch, self.A_cr
        return Ah, Ar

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
            fh = self.A_ch @ zh[self.hc] + self.A_cr @ zr[self.rc]  # W B_c kept: W times
            f1 = self.A_cr @ rate[self.rc]  # the rest
            if f1.any():
                xi0, b0, b1 = self._modal((zc, fh, f1))
            else:  # no ramp feeds the core
                (xi0, b0), b1 = self._modal((zc, fh)), np.zeros(zc.size, complex)
            b0 += Mr @ nu0 + 1j * (Mi @ nu0)
            b1 += Mr @ dnu + 1j * (Mi @ dnu)
            return zh, zr, rate, xi0, b0, b1
        f0 = self.A_ch @ zh[self.hc] + self.A_cr @ zr[self.rc] + self.B_c @ nu0
        f1 = self.A_cr @ rate[self.rc] + self.B_c @ dnu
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
        e, q1, q2 = self.kernels(tau, phis)
        out[self.core] = self.core_of(e * xi0 + q1 * b0 + q2 * b1)
        return out

    def kernels(self, tau: float, phis: dict | None = None) -> tuple[np.ndarray, ...]:
        """``(e^(lam tau), tau phi1(lam tau), tau^2 phi2(lam tau))`` of the core, the exact
        step of ``xi' = lam xi + b0 + t b1``; ``phis``: a cache of them by ``tau`` (kept
        at 16)."""
        got = phis.get(tau) if phis is not None else None
        if got is None:
            x = self.lam * tau
            p1, p2 = phi12(x)
            got = (np.exp(x), tau * p1, tau * tau * p2)
            if phis is not None:
                if len(phis) >= 16:
                    phis.clear()
                phis[tau] = got
        return got

    def core_of(self, xi: np.ndarray) -> np.ndarray:
        """The core's states ``Re(V xi)`` of modal coordinates ``xi`` (a vector, or a
        matrix of columns), block by block."""
        zc = np.empty(xi.shape)
        for sl, form in self.blocks:
            form.states(xi[sl], out=zc[sl])
        return zc

    def guard(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, gz: np.ndarray,
              gnu: np.ndarray, h: float):
        """The guard ``gz z(tau) + gnu nu(tau)`` along the piece from ``z`` as a function
        of ``tau`` in ``[0, h]`` (one row of :meth:`guard_piece`)."""
        piece = self.guard_piece(z, nu0, dnu, gz[None, :], gnu[None, :], h)
        return lambda tau: float(piece(tau)[0])

    def guard_piece(self, z: np.ndarray, nu0: np.ndarray, dnu: np.ndarray, Gz: np.ndarray,
                    Gnu: np.ndarray, h: float, *, memo: bool = False,
                    start: tuple | None = None, columns: tuple | None = None,
                    padded: tuple | None = None) -> GuardPiece:
        """The guards ``Gz z(tau) + Gnu nu(tau)`` (one per row) along the piece from ``z``
        over ``tau`` in ``[0, h]``: ``Re(sum_k C_k e^(lam_k tau)) + P(tau)``, set up once (a
        root search then costs one exponential of the fast modes an evaluation, not a
        propagation).  A mode with ``|lam| h >= 1e-3`` is ``(xi0 - alpha) e^(lam tau) +
        alpha + beta tau`` (``beta = -b1/lam``, ``alpha = (beta - b0)/lam``); a slower one
        its Taylor series to ``tau^6``.  ``memo``: ``Gz`` is the mode's own guards (their
        modal rows ``Gz V`` are kept, step after step); ``start``: as :meth:`propagate`;
        ``columns``: ``Gz``'s held and ramp columns, when the caller keeps them;
        ``padded``: ``Gz`` as padded rows ``(idx, val)``
        (:func:`~ve_circuits.timedomain.guardsearch.padded_dot`), for its products (``Gz``
        itself then read only for its modal rows when they are not kept)."""
        zh, zr, rate, xi0, b0, b1 = self.start(z, nu0, dnu) if start is None else start
        poly = np.zeros((Gz.shape[0], 7))
        if columns is not None:  # the held and ramp states' part from their columns
            Gh, Gr = columns
            poly[:, 0] = Gh @ zh + Gr @ zr + Gnu @ nu0
            poly[:, 1] = Gr @ rate + Gnu @ dnu
        else:  # ... as products of the whole rows (no column copies)
            at, slope = np.zeros(z.size), np.zeros(z.size)
            at[self.held], at[self.ramp], slope[self.ramp] = zh, zr, rate
            dot = Gz.__matmul__ if padded is None else partial(padded_dot, *padded)
            poly[:, 0] = dot(at) + Gnu @ nu0
            poly[:, 1] = dot(slope) + Gnu @ dnu
        lam = self.lam
        fast = np.abs(lam) * h >= 1e-3
        if not self.core.size:
            none = np.zeros(0, complex)
            return GuardPiece(np.zeros((Gz.shape[0], 0), complex), none, none, poly, h)
        absc, cr, ci, slow, sr, si = self._modal_rows(Gz, fast, memo)
        lf = lam[fast]
        beta = -b1[fast] / lf
        alpha = (beta - b0[fast]) / lf
        poly[:, 0] += cr @ alpha.real - ci @ alpha.imag
        poly[:, 1] += cr @ beta.real - ci @ beta.imag
        if slow.size:  # the slow modes a guard reads (a friction's stretch: none)
            S = np.array(slow_series(lam[slow], xi0[slow], b0[slow], b1[slow])).T
            poly += sr @ S.real - si @ S.imag
        return GuardPiece(None, xi0[fast] - alpha, lf, poly, h, absc, (cr, ci))

    def _modal_rows(self, Gz: np.ndarray, fast: np.ndarray, memo: bool):
        """``Gz[:, core] @ V`` split at ``fast``: the fast columns' moduli, real and
        imaginary parts, and the slow modes some row reads with those columns' real and
        imaginary parts (:func:`slow_rows`); kept by the split
        when ``memo`` (the mode's own guards: a few splits, the grid step's and the pieces' after
        events).  The guard rows have a few entries each (a velocity, a spring force):
        each block is multiplied by the rows that read it only."""
        key = fast.tobytes()
        got = self.memo.get(key) if memo else None
        if got is None:
            G = Gz[:, self.core]
            cr, ci = np.zeros(G.shape), np.zeros(G.shape)
            reads = G != 0
            for sl, form in self.blocks:
                rows = reads[:, sl].any(axis=1).nonzero()[0]
                if rows.size:
                    cr[rows, sl], ci[rows, sl] = form.rows(G[rows, sl])
            fr, fi = np.ascontiguousarray(cr[:, fast]), np.ascontiguousarray(ci[:, fast])
            got = (np.hypot(fr, fi), fr, fi, *slow_rows(fast, cr[:, ~fast], ci[:, ~fast]))
            if memo:
                if len(self.memo) >= 3:  # bounded: a few splits
                    self.memo.clear()
                self.memo[key] = got
        return got

    @property
    def V(self) -> np.ndarray:
        """The core's eigenvectors (complex, block diagonal), assembled from its blocks."""
        return self._dense("V")

    @property
    def W(self) -> np.ndarray:
        """The inverse of :attr:`V`, assembled from its blocks."""
        return self._dense("W")

    def _dense(self, which: str) -> np.ndarray:
        out = np.zeros((self.core.size, self.core.size), complex)
        for sl, form in self.blocks:
            out[sl, sl] = getattr(form, which)
        return out


def slow_rows(fast: np.ndarray, sr: np.ndarray, si: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The slow modes (not ``fast``) that some guard row reads, and the rows' columns of
    them (``sr``, ``si``: the real and imaginary parts of the rows' slow columns).  A
    friction's stretch is a sink of the core, a mode at 0 whose eigenvector is that state
    alone, which no guard reads: its columns are zero, its Taylor series no term of any
    guard (a rod string's core has one at every friction, of ~1 live slow mode).

    >>> fast = np.array([True, False, False])
    >>> slow, r, i = slow_rows(fast, np.array([[0.0, 2.0]]), np.zeros((1, 2)))
    >>> slow.tolist(), r.tolist()
    ([2], [[2.0]])
    """
    reads = np.flatnonzero(np.any(sr != 0, axis=0) | np.any(si != 0, axis=0))
    return (np.flatnonzero(~fast)[reads], np.ascontiguousarray(sr[:, reads]),
            np.ascontiguousarray(si[:, reads]))


def slow_series(lam: np.ndarray, xi0: np.ndarray, b0: np.ndarray,
                b1: np.ndarray) -> list[np.ndarray]:
    """The Taylor coefficients ``c_0 .. c_6`` of slow modal coordinates along a piece,
    ``xi' = lam xi + b0 + t b1`` from ``xi0``: ``c0 = xi0, c1 = lam c0 + b0, c2 = (lam c1 +
    b1) / 2, c_n = lam c_(n-1) / n`` (exact to rounding while ``|lam t| <= 1e-3``).  ``xi0,
    b0, b1`` vectors, or matrices of columns (``lam`` then a column).

    >>> [complex(c[0]) for c in slow_series(np.zeros(1), np.ones(1), np.ones(1), np.zeros(1))]
    [(1+0j), (1+0j), 0j, 0j, 0j, 0j, 0j]
    """
    series = [xi0, lam * xi0 + b0]
    series.append((lam * series[1] + b1) / 2)
    for k in range(3, 7):
        series.append(lam * series[-1] / k)
    return series


def _blocks(A: np.ndarray) -> list[np.ndarray]:
    """Index sets of the connected blocks of ``A``'s pattern (undirected), in the order
    of their first state, each ascending."""
    rows, cols = np.nonzero(A)  # a few entries a row: the pattern from its indices
    return components(A.shape[0], rows, cols)


#: The eigen forms of core blocks kept at most (bytes, their arrays); past it the
#: cache is emptied (forms are made again on demand: the same results, more time).
BLOCK_CACHE_BYTES = 256 * 2**20


def _block_form(A: np.ndarray, cache: dict, limit: float):
    """The eigen form of a core block (a :class:`~ve_circuits.timedomain.blockforms.
    ChainBlock` when it is a classically damped chain, else the general eigenproblem's
    balanced :class:`~ve_circuits.timedomain.blockforms.DenseBlock`), or None when its
    eigenvectors are worse conditioned than ``limit``; cached by the block's matrix,
    bounded by :data:`BLOCK_CACHE_BYTES`."""
    import scipy.linalg as sla

    key = (A.shape[0], A.tobytes())
    if key not in cache:
        got = chain_form(A, limit)
        if got is NOT_CHAIN:  # not a classically damped chain: the general eigenproblem
            Ab, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
            form = eigen_form(Ab)
            if form is None or form[3] > limit or not np.all(np.isfinite(form[0])):
                got = None
            else:
                lam, Vb, Wb, _ = form
                V, W = scale[:, None] * Vb, Wb / scale[None, :]
                got = DenseBlock.of(lam, V, W)
        _keep(cache, key, got, (0 if got is None else got.nbytes) + len(key[1]))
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


def _form(A: np.ndarray, B: np.ndarray, held, ramp, core, blocks, block_form, *,
          entries: tuple | None = None) -> ReducedForm | None:
    """The form from the split (``A``, ``B``: the mode's matrices on the ramp and core
    rows) and the core's blocks (index sets into ``core``), each block's eigen form by
    ``block_form(block)`` (None: the whole form is None); ``entries``: ``A``'s nonzero
    entries ``(rows, cols, values)``, when the caller has them (then its core, held and
    ramp parts are put together from them, no rows of ``A`` gathered)."""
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
    lam = np.concatenate([form.lam for _, form in out]) if out else np.zeros(0, complex)
    if entries is not None:
        A_rh, A_ch, A_cr, hc, rc = _parts_of(A.shape[0], entries, held, ramp, core)
    else:
        # A[np.ix_(rows, cols)] as two gathers (half the time), the core's rows gathered
        # once for both its parts, and their columns from the few held and ramp states
        rows = A.take(core, axis=0)
        A_ch, A_cr = rows.take(held, axis=1), rows.take(ramp, axis=1)
        hc, rc = (np.flatnonzero(np.any(X != 0, axis=0)) for X in (A_ch, A_cr))
        A_rh, A_ch, A_cr = (A.take(ramp, axis=0).take(held, axis=1), A_ch.take(hc, axis=1),
                            A_cr.take(rc, axis=1))
    return ReducedForm(held, ramp, core, lam, A_rh, B[ramp], A_ch, A_cr, B[core], hc, rc,
                       tuple(out))


def _parts_of(n: int, entries: tuple, held, ramp, core) -> tuple:
    """``(A_rh, A_ch[:, hc], A_cr[:, rc], hc, rc)`` of :func:`_form` from the nonzero
    entries ``(rows, cols, values)`` of an ``n x n`` matrix (the same numbers as its
    gathers: each entry put at its place, +0 elsewhere; ``hc``, ``rc`` the held and ramp
    columns the core reads, ascending)."""
    rows, cols, values = entries
    place = {}
    for name, idx in (("h", held), ("r", ramp), ("c", core)):
        at = np.full(n, -1, dtype=np.int64)
        at[idx] = np.arange(idx.size)
        place[name] = (at[rows], at[cols])

    def part(r: str, c: str, rows: int, cols: int | None = None) -> tuple:
        i, j = place[r][0], place[c][1]
        keep = (i >= 0) & (j >= 0)
        i, j = i[keep], j[keep]
        read = None
        if cols is None:  # only the columns read, ascending
            read = np.unique(j)
            j, cols = np.searchsorted(read, j), read.size
        M = np.zeros((rows, cols))
        M[i, j] = values[keep]
        return M, read

    (A_ch, hc), (A_cr, rc) = part("c", "h", core.size), part("c", "r", core.size)
    return part("r", "h", ramp.size, held.size)[0], A_ch, A_cr, hc, rc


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
        blocks = components(core.size, at[a[keep]], at[b[keep]])

    def block_form(block: np.ndarray):
        states = core[block]
        key = ("states", pattern.key, states.tobytes())
        got = cache.get(key, _ABSENT)
        if got is _ABSENT:
            got = _block_form(pattern.Z0[np.ix_(states, states)], cache, limit)
            _keep(cache, key, got, len(key[2]))
        return got

    entries = (pattern.rows, pattern.cols, pattern.Z0[pattern.rows, pattern.cols])
    return _form(pattern.Z0, Bm, held, ramp, core, blocks, block_form, entries=entries)


_ABSENT = object()
