"""Eigen forms of a stick mode's core blocks, with the products the exact propagation takes.

A core block of :mod:`ve_circuits.timedomain.reducedmodes` (a piece of rod string between
stuck nodes) is ``A = V diag(lam) W`` (``W = V^-1``); propagating it takes ``W x`` (modal
coordinates of states), ``Re(V xi)`` (states of modal coordinates) and ``G V`` (guard
rows in modal coordinates).  :class:`DenseBlock` keeps ``V`` and ``W`` as they are (a
general eigenproblem's, or a small chain's), laid out so that each product is one BLAS
call.  :class:`ChainBlock` keeps a *classically damped chain*'s in the structure they
have (:func:`chain_form`):

* position states ``p`` (``p' = v``), velocity states ``v`` (``v' = -K p - alpha v``, one
  ``alpha``) and *sinks* ``s`` (states no state reads: a friction's stretch, ``e' = v``);
* ``K = Phi diag(mu) Phi^-1`` with ``Phi = D^-1 Psi``, ``Phinv = Psi^T D`` (``D K D^-1``
  symmetric, ``Psi`` its orthonormal eigenvectors), each ``mu`` giving ``up, down = -alpha
  /2 +- sqrt(alpha^2/4 - mu)``;
* ``V = [[Phi, Phi, 0], [Phi up, Phi down, 0], [Vs, I]]`` on the rows ``(p, v, s)``
  (``Vs = A_s V / lam``), and ``W`` in closed form, ``gap = 1/(down - up)``: ``W_up =
  gap [down Phinv, -Phinv, 0]``, ``W_down = gap [-up Phinv, Phinv, 0]``, ``W_s = E_s -
  Vs [W_up; W_down]``.

So a chain's ``W x`` is two real ``k x k`` products (``Phinv x_p``, ``Phinv x_v``) and
elementwise factors where the dense form takes a ``3k x 3k`` complex one (with its
stretches; 9x the flops, 16x the memory read and kept); ``Re(V xi)`` and ``G V``
likewise two products with ``Phi``.  The structure's few numpy calls cost more than one
BLAS call below :data:`CHAIN_MIN_STATES` states: a smaller chain is kept dense.  Both
classes give the same products to rounding; :attr:`~ChainBlock.V` and
:attr:`~ChainBlock.W` assemble the dense matrices when asked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CHAIN_MIN_STATES", "NOT_CHAIN", "ChainBlock", "DenseBlock", "SinkRows",
           "balanced_cond", "chain_form"]

#: :func:`chain_form`'s answer for a block without the chain structure.
NOT_CHAIN = object()

#: A chain block smaller than this is kept dense (one BLAS call a product costs less
#: than the structure's dozen numpy calls there). Measured 2026-12-25, warm caches: the
#: chain's guard rows ``G V`` (a few to 40 rows) are even at 120 states and 1.5-3x
#: cheaper from 180; its ``W x`` and ``Re(V xi)`` ~2 us a call dearer at 120, even at
#: 180, 2x cheaper at 280 -- and 16x less to keep and read from memory throughout.
CHAIN_MIN_STATES = 120


@dataclass(frozen=True, eq=False)
class DenseBlock:
    """A block's eigen form as dense matrices, laid out so that each product is one BLAS
    call: ``lam``; ``Mw`` (``2m x m``) the real and imaginary parts of ``W``'s rows
    interleaved, so that ``Mw x`` read as complex is ``W x``; ``Nv`` (``m x 2m``) ``conj(V)``
    read as real, so that ``Nv`` times ``xi`` read as real is ``Re(V xi)``."""

    lam: np.ndarray
    Mw: np.ndarray
    Nv: np.ndarray

    @classmethod
    def of(cls, lam: np.ndarray, V: np.ndarray, W: np.ndarray) -> DenseBlock:
        """The form of eigenvalues ``lam``, eigenvectors ``V`` and their inverse ``W``."""
        Mw = np.empty((2 * W.shape[0], W.shape[1]))
        Mw[0::2], Mw[1::2] = W.real, W.imag
        return cls(lam, Mw, np.ascontiguousarray(np.conj(V)).view(float))

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays."""
        return self.lam.nbytes + self.Mw.nbytes + self.Nv.nbytes

    @property
    def V(self) -> np.ndarray:
        """The eigenvectors (complex)."""
        return np.conj(self.Nv.view(complex))

    @property
    def W(self) -> np.ndarray:
        """The inverse of :attr:`V`."""
        return self.Mw[0::2] + 1j * self.Mw[1::2]

    def modal(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``W x`` (complex) of a real vector, or matrix of columns, ``x`` (``out``: a
        contiguous complex vector to write it to)."""
        if x.ndim == 1:
            if out is None:
                return (self.Mw @ x).view(complex)
            np.matmul(self.Mw, x, out=out.view(float))
            return out
        y = (self.Mw @ x).reshape(x.shape[0], 2, x.shape[1])
        got = y[:, 0] + 1j * y[:, 1]
        if out is None:
            return got
        out[...] = got
        return out

    def states(self, xi: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``Re(V xi)`` of a complex vector, or matrix of columns, ``xi`` (``out``: a
        contiguous real vector to write it to)."""
        if xi.ndim == 1:
            xf = (xi if xi.flags.c_contiguous else np.ascontiguousarray(xi)).view(float)
            return self.Nv @ xf if out is None else np.matmul(self.Nv, xf, out=out)
        got = (np.ascontiguousarray(xi.T).view(float) @ self.Nv.T).T
        if out is None:
            return got
        out[...] = got
        return out

    def rows(self, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The real and imaginary parts of ``G V`` (``G`` real rows)."""
        y = G @ self.Nv  # conj(G V) as real
        return y[:, 0::2], -y[:, 1::2]


def _index(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a run of consecutive indices (a view, no gather)."""
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


class SinkRows:
    """The sinks' rows ``M`` on the chain's positions or velocities, for ``M x`` and ``G
    M``: each row's one entry when no row has two and no column is read twice (a
    friction's stretch reads one velocity), else the dense rows.

    >>> r = SinkRows(np.array([[0.0, 2.0, 0.0], [0.0, 0.0, 0.0]]))
    >>> r.apply(np.array([1.0, 3.0, 5.0])).tolist(), r.left(np.ones((1, 2))).tolist()
    ([6.0, 0.0], [[0.0, 2.0, 0.0]])
    """

    def __init__(self, M: np.ndarray) -> None:
        nonzero = M != 0
        self.shape = M.shape
        self.rows = np.flatnonzero(nonzero.any(axis=1))
        self.cols = np.argmax(nonzero[self.rows], axis=1)
        single = np.all(nonzero.sum(axis=1) <= 1) and np.unique(self.cols).size == \
            self.cols.size
        self.vals = M[self.rows, self.cols]
        self.dense = None if single else M
        # every row one entry: M x is a gather (times the entries, unless all are 1)
        self.direct = bool(single and self.rows.size == M.shape[0])
        self.take = _index(self.cols) if self.direct else None
        self.unit = self.direct and bool(np.all(self.vals == 1.0))

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays."""
        return self.rows.nbytes + self.cols.nbytes + self.vals.nbytes + (
            0 if self.dense is None else self.dense.nbytes)

    def matrix(self) -> np.ndarray:
        """``M`` (dense)."""
        if self.dense is not None:
            return self.dense
        M = np.zeros(self.shape)
        M[self.rows, self.cols] = self.vals
        return M

    def apply(self, x: np.ndarray) -> np.ndarray:
        """``M x`` of a vector, or matrix of columns, ``x``."""
        if self.dense is not None:
            return self.dense @ x
        if self.direct:
            got = x[self.take]
            return got if self.unit else (self.vals if x.ndim == 1 else self.vals[:, None]) * got
        out = np.zeros((self.shape[0], *x.shape[1:]))
        out[self.rows] = (self.vals if x.ndim == 1 else self.vals[:, None]) * x[self.cols]
        return out

    def left(self, G: np.ndarray) -> np.ndarray:
        """``G M`` of rows ``G``."""
        if self.dense is not None:
            return G @ self.dense
        out = np.zeros((G.shape[0], self.shape[1]))
        out[:, self.cols] = G[:, self.rows] * self.vals[None, :]
        return out


@dataclass(frozen=True, eq=False)
class ChainBlock:
    """A classically damped chain's eigen form in its structure (module notes): ``lam =
    [up, down, 0 (one a sink)]``; ``Phi``, ``Phinv`` (``k x k``); ``cp = [gap down, -gap
    up]`` and ``cv = [-gap, gap]`` (``2 x k``: ``xi_chain = cp Phinv x_p + cv Phinv x_v``);
    the block's position, velocity and sink states ``p``, ``v``, ``s`` (slices when
    consecutive); the sinks' rows ``A_sv`` (:class:`SinkRows`) and ``Fp = A_sp Phi`` (None
    when the sinks read no position); ``alpha``, ``1/mu``; ``size`` the block's states.

    With ``A_rest^-1 = [[-alpha K^-1, -K^-1], [I, 0]]`` (the chain's own, ``K^-1 = Phi
    diag(1/mu) Phinv``) a sink's modal coordinate is ``x_s - A_s A_rest^-1 x`` and its
    state ``xr_s + A_sv z_p + Fp Re(xi/lam)``: no dense sink rows of ``V`` or ``W``."""

    lam: np.ndarray
    Phi: np.ndarray
    Phinv: np.ndarray
    cp: np.ndarray
    cv: np.ndarray
    p: slice | np.ndarray
    v: slice | np.ndarray
    s: slice | np.ndarray
    Asv: SinkRows
    Fp: np.ndarray | None
    alpha: float
    inv_mu: np.ndarray
    size: int

    def __post_init__(self) -> None:
        k = self.Phi.shape[0]
        # a vector's products in few numpy calls: cp, cv as real (2, k, 2) views, the
        # chain eigenvalues' parts as (2, k), and whether the sinks are a gather of x_p
        fast = {"_k": k, "_cpf": self.cp.view(float).reshape(2, k, 2),
                "_cvf": self.cv.view(float).reshape(2, k, 2),
                "_lr": np.ascontiguousarray(self.lam[:2 * k].real.reshape(2, k)),
                "_li": np.ascontiguousarray(self.lam[:2 * k].imag.reshape(2, k)),
                "_gather": self.lam.size == 2 * k or (self.Fp is None and self.Asv.direct)}
        for name, value in fast.items():
            object.__setattr__(self, name, value)

    @property
    def k(self) -> int:
        """The chain's masses (its modes are ``2k``, its sinks' the rest)."""
        return self._k

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays (the index arrays and sink rows too)."""
        arrays = (self.lam, self.Phi, self.Phinv, self.cp, self.cv, self.inv_mu, self._lr,
                  self._li,
                  *(x for x in (self.p, self.v, self.s, self.Fp) if isinstance(x, np.ndarray)))
        return sum(x.nbytes for x in arrays) + self.Asv.nbytes

    def modal(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``W x`` (complex) of a real vector, or matrix of columns, ``x``: ``a = Phinv
        x_p``, ``b = Phinv x_v``, ``xi_chain = cp a + cv b``, ``xi_s = x_s - A_sv x_p + Fp
        ((alpha a + b) / mu)`` (``out``: a contiguous complex array to write it to)."""
        if x.ndim != 1 or not self._gather:
            got = self._modal(x)
            if out is None:
                return got
            out[...] = got
            return out
        k = self._k
        xp = x[self.p]
        a, b = self.Phinv @ xp, self.Phinv @ x[self.v]
        if out is None:
            out = np.empty(self.lam.size, complex)
        chain = out[:2 * k].view(float).reshape(2, k, 2)
        np.multiply(self._cpf, a[:, None], out=chain)
        chain += self._cvf * b[:, None]
        if self.lam.size > 2 * k:
            out[2 * k:] = x[self.s] - self.Asv.apply(xp)
        return out

    def _modal(self, x: np.ndarray) -> np.ndarray:
        k = self.k
        xp = x[self.p]
        a, b = self.Phinv @ xp, self.Phinv @ x[self.v]
        out = np.empty((self.lam.size, *x.shape[1:]), complex)
        if x.ndim == 1:
            np.add(self.cp * a, self.cv * b, out=out[:2 * k].reshape(2, k))
        else:
            np.add(self.cp[:, :, None] * a, self.cv[:, :, None] * b,
                   out=out[:2 * k].reshape(2, k, x.shape[1]))
        if self.lam.size > 2 * k:
            sink = x[self.s] - self.Asv.apply(xp)
            if self.Fp is not None:
                mu = self.inv_mu if x.ndim == 1 else self.inv_mu[:, None]
                sink += self.Fp @ ((self.alpha * a + b) * mu)
            out[2 * k:] = sink
        return out

    def states(self, xi: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``Re(V xi)`` of a complex vector, or matrix of columns, ``xi``: ``z_p = Phi
        (xr_up + xr_down)``, ``z_v = Phi Re(up xi_up + down xi_down)``, ``z_s = xr_s + A_sv
        z_p + Fp Re(xi_up / up + xi_down / down)`` (``out``: a real array to write it
        to)."""
        xr, xim = xi.real, xi.imag
        if xi.ndim != 1 or not self._gather:
            got = self._states(xr, xim)
            if out is None:
                return got
            out[...] = got
            return out
        k = self._k
        cr, ci = xr[:2 * k].reshape(2, k), xim[:2 * k].reshape(2, k)
        if out is None:
            out = np.empty(self.size)
        zp = self.Phi @ (cr[0] + cr[1])
        out[self.p] = zp
        t = self._lr * cr
        t -= self._li * ci
        out[self.v] = self.Phi @ (t[0] + t[1])
        if self.lam.size > 2 * k:
            out[self.s] = xr[2 * k:] + self.Asv.apply(zp)
        return out

    def _states(self, xr: np.ndarray, xi: np.ndarray) -> np.ndarray:
        k = self.k
        shape = (2, k) if xr.ndim == 1 else (2, k, xr.shape[1])
        lam = self.lam[:2 * k].reshape(2, k) if xr.ndim == 1 else \
            self.lam[:2 * k].reshape(2, k, 1)
        cr, ci = xr[:2 * k].reshape(shape), xi[:2 * k].reshape(shape)
        out = np.empty((self.size, *xr.shape[1:]))
        zp = self.Phi @ (cr[0] + cr[1])
        out[self.p] = zp
        out[self.v] = self.Phi @ (lam.real * cr - lam.imag * ci).sum(axis=0)
        if self.lam.size > 2 * k:
            sink = xr[2 * k:] + self.Asv.apply(zp)
            if self.Fp is not None:
                inv = 1.0 / lam
                sink += self.Fp @ (inv.real * cr - inv.imag * ci).sum(axis=0)
            out[self.s] = sink
        return out

    def rows(self, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The real and imaginary parts of ``G V`` (``G`` real rows): ``P + Q lam`` (``P =
        (G_p + G_s A_sv) Phi``, ``Q = G_v Phi``) plus ``G_s Fp / lam`` on the chain modes,
        ``G_s`` on the sinks'."""
        k, n = self.k, self.lam.size
        Gp, Gs = G[:, self.p], G[:, self.s]
        if n > 2 * k:
            Gp = Gp + self.Asv.left(Gs)
        P, Q = Gp @ self.Phi, G[:, self.v] @ self.Phi
        cr, ci = np.empty((G.shape[0], n)), np.empty((G.shape[0], n))
        lam = self.lam[:2 * k].reshape(2, k)
        cr[:, :2 * k].reshape(-1, 2, k)[...] = P[:, None, :] + Q[:, None, :] * lam.real
        ci[:, :2 * k].reshape(-1, 2, k)[...] = Q[:, None, :] * lam.imag
        if n > 2 * k:
            if self.Fp is not None:
                R, inv = Gs @ self.Fp, 1.0 / lam
                cr[:, :2 * k] += (R[:, None, :] * inv.real).reshape(-1, 2 * k)
                ci[:, :2 * k] += (R[:, None, :] * inv.imag).reshape(-1, 2 * k)
            cr[:, 2 * k:], ci[:, 2 * k:] = Gs, 0.0
        return cr, ci

    def sink_rows(self) -> np.ndarray:
        """The sinks' rows of ``V`` on the chain modes, ``A_s V / lam`` (dense, complex)."""
        Fv = self.Asv.apply(self.Phi)
        Fp = np.zeros_like(Fv) if self.Fp is None else self.Fp
        lam = self.lam[:2 * self.k]
        return np.hstack([Fv, Fv]) + np.hstack([Fp, Fp]) / lam[None, :]

    @property
    def V(self) -> np.ndarray:
        """The eigenvectors (complex, dense, the block's rows)."""
        k, ns = self.k, self.lam.size - 2 * self.k
        up, down = self.lam[:k], self.lam[k:2 * k]
        V = np.zeros((self.size, self.lam.size), complex)
        V[self.p, :k], V[self.v, :k] = self.Phi, self.Phi * up[None, :]
        V[self.p, k:2 * k], V[self.v, k:2 * k] = self.Phi, self.Phi * down[None, :]
        if ns:
            sink = np.arange(self.size)[self.s]
            V[sink, :2 * k] = self.sink_rows()
            V[sink, 2 * k + np.arange(ns)] = 1.0
        return V

    @property
    def W(self) -> np.ndarray:
        """The inverse of :attr:`V` (complex, dense)."""
        k, ns = self.k, self.lam.size - 2 * self.k
        W = np.zeros((self.lam.size, self.size), complex)
        for j in range(2):
            W[j * k:(j + 1) * k, self.p] = self.cp[j][:, None] * self.Phinv
            W[j * k:(j + 1) * k, self.v] = self.cv[j][:, None] * self.Phinv
        if ns:
            W[2 * k:] = -(self.sink_rows() @ W[:2 * k])
            W[2 * k + np.arange(ns), np.arange(self.size)[self.s]] += 1.0
        return W

    def dense(self) -> DenseBlock:
        """The same form as a :class:`DenseBlock`."""
        return DenseBlock.of(self.lam, self.V, self.W)


def chain_form(A: np.ndarray, limit: float) -> ChainBlock | DenseBlock | object | None:
    """The eigen form of a block that is a classically damped chain, from a symmetric
    eigenproblem of half its size, or :data:`NOT_CHAIN` (not that structure: the general
    eigenproblem decides; None: its eigenvectors worse conditioned than ``limit``, as
    :func:`balanced_cond` measures them).

    The structure (module notes): *position* states whose row is one 1 on a *velocity*
    state, one for each velocity, the velocities' rows ``v' = -K p - alpha v`` with one
    ``alpha`` (dashpots to the frame in proportion to the masses: a rod string's frame
    damping), ``K = M^-1 K_s`` symmetrised by a diagonal similarity ``D`` found from its
    entries (``d_j^2 = d_i^2 K_ij / K_ji``), and any *sinks*.  LAPACK's symmetric
    eigenproblem (``eigh``) on half the states instead of
    its general one and an inverse on all of them; a mode near critical damping, a
    rigid-body mode with sinks, or a chain that is not symmetrisable to 1e-12 is left to
    the general form.  A chain of fewer than :data:`CHAIN_MIN_STATES` states comes back
    as a :class:`DenseBlock`.

    >>> A = np.array([[0.0, 1.0], [-4.0, -1.0]])  # one mass: too small for the structure
    >>> chain_form(A, 1e6) is NOT_CHAIN
    True
    """
    import scipy.linalg as sla

    parts = _chain_parts(A)
    if parts is None:
        return NOT_CHAIN
    p, v, sinks, alpha, K = parts
    d = _symmetriser(K)
    if d is None:
        return NOT_CHAIN
    Ks = d[:, None] * K / d[None, :]
    if np.max(np.abs(Ks - Ks.T)) > 1e-12 * np.abs(Ks).max():
        return NOT_CHAIN
    mu, Psi = sla.eigh(0.5 * (Ks + Ks.T))
    root = np.sqrt((alpha * alpha / 4 - mu).astype(complex))
    up, down = -alpha / 2 + root, -alpha / 2 - root
    if np.any(np.abs(up - down) <= 1e-8 * np.maximum(np.abs(up), abs(alpha))):
        return NOT_CHAIN  # near critical damping: the 2x2 eigenvectors degenerate
    lam = np.concatenate([up, down])
    if sinks.size and np.any(np.abs(lam) <= 1e-9 * np.abs(lam).max()):
        return NOT_CHAIN  # a rigid-body mode with sinks to feed
    Phi, Phinv = Psi / d[:, None], Psi.T * d[None, :]
    gap = 1.0 / (down - up)
    Asp = A[np.ix_(sinks, p)]
    form = ChainBlock(np.concatenate([lam, np.zeros(sinks.size, complex)]), Phi, Phinv,
                      np.array([gap * down, -gap * up]), np.array([-gap, gap]), _index(p),
                      _index(v), _index(sinks), SinkRows(A[np.ix_(sinks, v)]),
                      Asp @ Phi if Asp.any() else None, alpha, 1.0 / mu, A.shape[0])
    if balanced_cond(A, form) > limit:
        return None
    return form if A.shape[0] >= CHAIN_MIN_STATES else form.dense()


def _chain_parts(A: np.ndarray):
    """``(p, v, sinks, alpha, K)`` of a block with the chain structure, else None."""
    nonzero = A != 0
    sink = ~np.any(nonzero, axis=0)
    rest = np.flatnonzero(~sink)
    if rest.size < 4 or rest.size % 2:
        return None
    counts = nonzero[rest].sum(axis=1)
    ones = (counts == 1) & (A[rest].max(axis=1) == 1.0) & (A[rest].min(axis=1) == 0.0)
    p = rest[ones]
    v = np.argmax(nonzero[p], axis=1)  # the velocity each position follows
    if 2 * p.size != rest.size or np.unique(v).size != p.size or np.any(sink[v]) or \
            np.intersect1d(v, p).size:
        return None
    Avv = A[np.ix_(v, v)]
    alpha = -float(np.mean(np.diag(Avv)))
    if np.any(Avv - np.diag(np.diag(Avv)) != 0) or np.any(
            np.abs(np.diag(Avv) + alpha) > 1e-12 * max(abs(alpha), 1e-300)):
        return None
    sinks = np.flatnonzero(sink)
    if np.any(A[np.ix_(v, sinks)] != 0):
        return None
    return p, v, sinks, alpha, -A[np.ix_(v, p)]


def _symmetriser(K: np.ndarray) -> np.ndarray | None:
    """``d > 0`` with ``d_i^2 K_ij = d_j^2 K_ji`` (from the pattern's spanning tree, the
    first state 1), or None (an entry whose mirror is zero or of the other sign)."""
    n = K.shape[0]
    path = _path_symmetriser(K)
    if path is not False:
        return path
    d2 = np.zeros(n)
    link = (K != 0) | (K.T != 0)
    np.fill_diagonal(link, False)
    for start in range(n):
        if d2[start]:
            continue
        d2[start], todo = 1.0, [start]
        while todo:
            i = todo.pop()
            for j in np.flatnonzero(link[i] & (d2 == 0)).tolist():
                if K[i, j] == 0 or K[j, i] == 0 or (K[i, j] > 0) != (K[j, i] > 0):
                    return None
                d2[j] = d2[i] * K[i, j] / K[j, i]
                todo.append(j)
    return np.sqrt(d2)


def _path_symmetriser(K: np.ndarray):
    """:func:`_symmetriser` of a ``K`` whose pattern is a path in node order (a chain:
    tridiagonal, no zero off the diagonal's neighbours), by the same float operations in
    the same order (``d2[i + 1] = d2[i] * K[i, i + 1] / K[i + 1, i]``, as the tree search
    from state 0 goes); False when ``K`` is not such a path."""
    n = K.shape[0]
    if n < 2:
        return False
    upper, lower = np.diag(K, 1), np.diag(K, -1)
    if not (upper.all() and lower.all()) or np.count_nonzero(K) != 2 * (n - 1) + \
            np.count_nonzero(np.diag(K)):
        return False
    if np.any((upper > 0) != (lower > 0)):
        return None
    d2 = [1.0]
    for a, b in zip(upper.tolist(), lower.tolist(), strict=True):
        d2.append(d2[-1] * a / b)
    return np.sqrt(np.array(d2))


def balanced_cond(A: np.ndarray, form: ChainBlock) -> float:
    """``cond_1`` of a chain's eigenvectors ``V`` (inverse ``W``) as the general form
    measures them: in ``A``'s balanced coordinates (``V / scale``), each column of unit
    length (``n``), ``|V / (scale n)|_1 |W n scale|_1``, from the structure (column sums
    of ``|Phi|``, ``|Phinv|`` and the sinks' rows, ``W_s = [alpha A_sp K^-1 - A_sv,
    A_sp K^-1]``; no dense ``V``, ``W`` made)."""
    from scipy.linalg.lapack import dgebal

    _, lo, hi, ps, _ = dgebal(A, scale=1, permute=0)  # scipy's matrix_balance's scaling
    scale = np.ones(A.shape[0])
    scale[lo:hi + 1] = ps[lo:hi + 1]
    k, ns = form.k, form.lam.size - 2 * form.k
    up, down = np.abs(form.lam[:k]), np.abs(form.lam[k:2 * k])
    sp, sv, ss = 1.0 / scale[form.p], 1.0 / scale[form.v], 1.0 / scale[form.s]
    aPhi = np.abs(form.Phi)
    aVs = np.abs(form.sink_rows()) if ns else np.zeros((0, 2 * k))
    P1, V1, S1 = sp @ aPhi, sv @ aPhi, ss @ aVs
    P2, V2, S2 = (sp * sp) @ (aPhi * aPhi), (sv * sv) @ (aPhi * aPhi), (ss * ss) @ (aVs * aVs)
    norms = np.sqrt(np.concatenate([P2 + up * up * V2, P2 + down * down * V2]) + S2)
    v_norm = float(np.max((np.concatenate([P1 + up * V1, P1 + down * V1]) + S1) / norms))
    # W's columns: the chain rows' |cp|, |cv| times |Phinv|, the sinks' rows W_s
    aPhinv = np.abs(form.Phinv)
    col_p = (norms.reshape(2, k) * np.abs(form.cp)).sum(axis=0) @ aPhinv
    col_v = (norms.reshape(2, k) * np.abs(form.cv)).sum(axis=0) @ aPhinv
    if ns:
        Ws_p, Ws_v = -form.Asv.matrix(), np.zeros((ns, k))
        if form.Fp is not None:
            Ws_v = (form.Fp * form.inv_mu[None, :]) @ form.Phinv
            Ws_p = Ws_p + form.alpha * Ws_v
        col_p += ss @ np.abs(Ws_p)  # a sink's column of V has norm 1/scale: its row of W
        col_v += ss @ np.abs(Ws_v)  # that weight
        v_norm = max(v_norm, 1.0)  # a sink's own column (and row of W): 1 each
    w_norm = float(max(np.max(col_p / sp), np.max(col_v / sv), 1.0 if ns else 0.0))
    return v_norm * w_norm
