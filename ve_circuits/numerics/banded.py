"""Modes of classically damped second-order networks from a banded eigenproblem.

A lumped rod string (masses, springs, dashpots to the frame in proportion to
the masses, or in parallel with the springs in proportion to the stiffness)
has a state matrix of the form, after a permutation of the states,

.. math::

    A = \\begin{bmatrix} A_{11} & A_{12} \\\\ A_{21} & 0 \\end{bmatrix},
    \\qquad K_q = -A_{12} A_{21}, \\quad C_q = -A_{11},

with square, invertible ``A12`` (``v`` = mass velocities and ``f`` = spring
forces, or ``v`` = velocities and ``f`` = displacements).  With
``g = A12 f`` the system is ``v' = -C_q v + g + ...``, ``g' = -K_q v + ...``.
``K_q = M^{-1} K`` is symmetrised by a diagonal similarity ``S`` (found from
the matrix: ``(s_i / s_j)^2 = k_{ji} / k_{ij}``), and its eigenvectors ``Phi``
(orthogonal, from :func:`scipy.linalg.eigh_tridiagonal` for chains or
:func:`scipy.linalg.eig_banded` / :func:`scipy.linalg.eigh`) decouple the
damping too when it is classical: ``S C_q S^{-1} Phi = Phi diag(d)``, which is
checked.  Each mode is then a 2-state system ``[[-d, w], [-kappa / w, 0]]``
(``w = sqrt(kappa)``), diagonalised in closed form; modes near critical
damping (ill-conditioned 2x2 eigenvectors) make the structure unusable and
the caller falls back to another engine.

:func:`classical_modes` returns the eigenvalues and the modal projections of
the input, the initial state and the outputs, so that a response costs
``O(n N p)`` without ever forming the states; the state basis is built only
on request (:meth:`ClassicalModes.state_basis`).  Everything here is
``O(n^2)`` time and memory (the eigenvectors), never ``O(n^3)``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ve_circuits._lazy import lazy_module
from ve_circuits.budget import check_memory

__all__ = ["ClassicalModes", "classical_modes"]

sla = lazy_module("scipy.linalg")  # loaded when used (start-up: tests/cli/test_startup.py)
sps = lazy_module("scipy.sparse")
csgraph = lazy_module("scipy.sparse.csgraph")
spla = lazy_module("scipy.sparse.linalg")

FloatArray = NDArray[np.float64]

# Relative tolerances of the structure checks (rounding of assembled values
# is ~1e-16; a genuine departure from the structure is much larger).
_SYM_TOL = 1e-12
_DAMP_TOL = 1e-10
# Largest condition number of a mode's 2x2 eigenvector matrix.
_MODE_COND_LIMIT = 1e5
# Dense symmetric eigh is used for bandwidths above this (after RCM).
_MAX_BAND = 64
# From this many modes a chain's eigenvectors are never held at once (8 n^2 bytes: 0.8 GB
# at 10,000): the eigenvalues come from dsterf, the vectors in column blocks of
# _VECTOR_BLOCK from twisted factorisations, and only their projections are kept.
BLOCKED_FROM = 4000
_VECTOR_BLOCK = 400
# Rayleigh-Ritz windows of the blocked vectors: kept per window, and neighbours on each side.
_RITZ_WINDOW = 64
_RITZ_OVERLAP = 16
_RITZ_GAP_TOL = 1e-11  # refine where eps ||T|| / gap (the vectors' error) exceeds this


@dataclass(frozen=True)
class ClassicalModes:
    """Modal form of a classically damped second-order system.

    Attributes
    ----------
    lam : ndarray, complex, shape (r,)
        One eigenvalue per real mode and per conjugate pair (``Im > 0``).
    pair : ndarray, bool, shape (r,)
        True where ``lam`` stands for a conjugate pair.
    WB : ndarray, complex, shape (r, m)
        Modal input matrix (left eigenvectors times ``B``).
    Wx0 : ndarray, complex, shape (r,)
        Modal initial state.
    CV : ndarray, complex, shape (p, r)
        Outputs times right eigenvectors; a pair contributes
        ``2 Re(CV z)``, a real mode ``CV z``.
    cond : float
        Bound on the error amplification of the change of basis.
    solver : str
        Eigen solver used (``"eigh_tridiagonal"``, ``"eig_banded"``, ``"eigh"``).
    """

    lam: NDArray[np.complex128]
    pair: NDArray[np.bool_]
    WB: NDArray[np.complex128]
    Wx0: NDArray[np.complex128]
    CV: NDArray[np.complex128]
    cond: float
    solver: str
    _basis: tuple
    _cache: dict = field(default_factory=dict, compare=False, repr=False)  # LU, vectors

    def project_state(self, x: FloatArray, *, keep: bool = False) -> NDArray[np.complex128]:
        """Modal coordinates of a state vector ``x`` (shape (n,)); ``keep`` as in
        :meth:`state_of` (blocked eigenvectors formed once for repeated projections)."""
        basis = self._basis
        if keep and isinstance(basis[3], TridiagonalVectors):
            if "Phi" not in self._cache:
                self._cache["Phi"] = basis[3].full()
            basis = (*basis[:3], self._cache["Phi"], *basis[4:])
        return _modal_state(basis, np.asarray(x, dtype=float))

    def state_of(self, z: NDArray[np.complex128], *, keep: bool = False) -> FloatArray:
        """The real state of modal coordinates ``z`` (shape (r,)): ``x = Re(V (c z))`` with
        ``c = 2`` for a pair, 1 for a real mode, without forming ``V`` (``n r`` complex):
        products with the stiffness eigenvectors and one solve with ``A12``.  ``keep``:
        blocked eigenvectors (from 4,000 modes) formed as one matrix are kept for the
        next call (repeated products); otherwise they are let go.

        Raises
        ------
        ResourceError
            The blocked eigenvectors (from 4,000 modes) would exceed the memory budget
            when formed as one matrix.
        """
        vi, fi, s, Phi, A12, w, P, _, src = self._basis
        if isinstance(Phi, TridiagonalVectors):
            full = self._cache.get("Phi")
            if full is None:
                full = Phi.full()
                if keep:
                    self._cache["Phi"] = full
            Phi = full
        cz = np.where(self.pair, 2.0, 1.0) * np.asarray(z, dtype=complex)
        k = Phi.shape[1]
        qv = np.bincount(src, weights=(P[0] * cz).real, minlength=k)
        qf = np.bincount(src, weights=(P[1] * cz).real, minlength=k)
        x = np.empty(2 * vi.size)
        x[vi] = (Phi @ qv) / s
        if "lu" not in self._cache:
            self._cache["lu"] = spla.splu(sps.csc_matrix(A12))
        x[fi] = self._cache["lu"].solve((Phi @ (w * qf)) / s)
        return x

    def state_basis(self) -> NDArray[np.complex128]:
        """Right eigenvectors as columns, shape (n, r): ``x = 2 Re(V z)`` for pairs."""
        vi, fi, s, Phi, A12, w, P, _, src = self._basis
        if isinstance(Phi, TridiagonalVectors):
            Phi = Phi.full()
        Vv = (Phi / s[:, None])[:, src] * P[0][None, :]
        lu = spla.splu(sps.csc_matrix(A12))
        Vf = lu.solve(np.ascontiguousarray(Phi / s[:, None] * w[None, :]))[:, src]
        V = np.empty((2 * vi.size, src.size), dtype=complex)
        V[vi] = Vv
        V[fi] = Vf * P[1][None, :]
        return V


def classical_modes(A, B: FloatArray, C: FloatArray, x0: FloatArray) -> ClassicalModes | None:
    """Modes of ``A`` by the banded symmetric route, or None if it does not apply.

    Parameters
    ----------
    A : ndarray or scipy.sparse matrix, shape (n, n)
    B : ndarray, shape (n, m)
    C : ndarray, shape (p, n)
    x0 : ndarray, shape (n,)

    Returns
    -------
    ClassicalModes or None
        None when ``A`` lacks the structure (no velocity/force split, ``K_q``
        not symmetrisable, non-classical damping, a mode near critical
        damping, singular ``A12``).

    Examples
    --------
    A unit mass on a unit spring with a dashpot 0.2 (states ``v``, ``f``):

    >>> modes = classical_modes(np.array([[-0.2, -1.0], [1.0, 0.0]]), np.array([[1.0], [0.0]]),
    ...                         np.eye(2), np.zeros(2))
    >>> complex(modes.lam[0]).real, round(complex(modes.lam[0]).imag, 12)
    (-0.1, 0.994987437107)
    """
    As = sps.csr_matrix(A)
    split = _split(As)
    if split is None:
        return None
    vi, fi = split
    A11 = As[vi][:, vi]
    A12 = As[vi][:, fi].tocsc()
    A21 = As[fi][:, vi]
    Kq = (-(A12 @ A21)).tocsr()
    Cq = (-A11).tocsr()
    s = _symmetriser(Kq)
    if s is None:
        return None
    Ks = _scaled(Kq, s)
    Cs = _scaled(Cq, s)
    if not (_symmetric(Ks) and _symmetric(Cs)):
        return None
    Ks = 0.5 * (Ks + Ks.T)
    Cs = 0.5 * (Cs + Cs.T)
    try:
        lu = spla.splu(A12)
    except RuntimeError:  # exactly singular
        return None
    plan = _row_plan(s, B, C, x0, vi, fi, A12, A21)
    eig = _eigh_sparse(Ks, lazy=plan is not None and vi.size >= END_ROWS_FROM)
    if eig is None:
        return None
    kappa, Phi, solver = eig
    ends = _end_projections(Phi, plan) if plan is not None else None
    if ends is not None:  # inputs and outputs at a few nodes: those rows of the vectors only
        Phi, projections = ends
        kappa, solver = Phi.kappa, "tridiagonal end rows"
    d = _modal_damping(Cs, Ks, kappa, Phi)
    if d is None and isinstance(Phi, TridiagonalVectors):  # damping checked on the vectors
        Phi = Phi.full()
        d = _modal_damping(Cs, Ks, kappa, Phi)
    if d is None:
        return None
    modes = _mode_pairs(kappa, d)
    if modes is None:
        return None
    lam, pair, P, Pinv, cond2, src = modes
    w = np.where(kappa > 0, np.sqrt(np.abs(kappa)), 1.0)
    if ends is not None:
        a_in, b_in, cv, cf = projections
    else:
        a_in, b_in, cv, cf = _projections(Phi, s, B, C, vi, fi, A12, lu)
    b_in = b_in / w[:, None]
    cf = cf * w[None, :]
    WB = Pinv[0][:, None] * a_in[src] + Pinv[1][:, None] * b_in[src]
    CV = cv[:, src] * P[0][None, :] + cf[:, src] * P[1][None, :]
    basis = (vi, fi, s, Phi, A12, w, P, Pinv, src)
    Wx0 = _modal_state(basis, x0)
    cond = cond2 * float(s.max() / s.min())
    return ClassicalModes(lam, pair, WB, Wx0, CV, cond, solver, basis)


def _projections(Phi: FloatArray | TridiagonalVectors, s: FloatArray, B: FloatArray,
                 C: FloatArray, vi: NDArray[np.intp], fi: NDArray[np.intp],
                 A12: sps.csc_matrix, lu: object) -> tuple:
    """``Phi^T`` of the scaled inputs and the scaled outputs times ``Phi`` (all rows)."""
    Cv, Cf = C[:, vi], C[:, fi]
    Y = lu.solve(np.ascontiguousarray(Cf.T, dtype=float), trans="T") if Cf.size \
        else np.zeros((vi.size, C.shape[0]))
    if isinstance(Phi, TridiagonalVectors):  # one pass over the vector blocks for all four
        a_in, b_in, cv, cf = Phi.project([s[:, None] * B[vi], s[:, None] * (A12 @ B[fi]),
                                          (Cv / s[None, :]).T, (Y.T / s[None, :]).T])
        return a_in, b_in, cv.T, cf.T
    return (Phi.T @ (s[:, None] * B[vi]), Phi.T @ (s[:, None] * (A12 @ B[fi])),
            (Cv / s[None, :]) @ Phi, (Y.T / s[None, :]) @ Phi)


def _row_plan(s: FloatArray, B: FloatArray, C: FloatArray, x0: FloatArray,
              vi: NDArray[np.intp], fi: NDArray[np.intp], A12: sps.csc_matrix,
              A21: sps.csr_matrix) -> tuple[list[FloatArray], NDArray[np.intp]] | None:
    """The four matrices whose projections on the modes :func:`classical_modes` needs,
    and the rows where any is nonzero, when those are few (else None).

    A displacement output reads spring forces all along a path (a dense row of ``C``);
    with ``Ks Phi = Phi kappa`` and ``Y^T A12 = Cf`` its projection is
    ``Y^T S^-1 Phi = -(Cf A21) S^-1 Phi / kappa``, and ``Cf A21`` (the output's
    derivative in velocities) touches one node.  None: a nonzero initial state, or
    more than :data:`END_ROWS_MAX` rows.
    """
    if np.any(x0):
        return None
    Cv, Cf = C[:, vi], C[:, fi]
    R = np.asarray((A21.T @ np.ascontiguousarray(Cf.T, dtype=float)).T).reshape(Cv.shape)
    mats = [s[:, None] * B[vi], s[:, None] * np.asarray(A12 @ B[fi]).reshape(vi.size, -1),
            (Cv / s[None, :]).T, -(R / s[None, :]).T]
    rows = np.flatnonzero(np.any(np.hstack(mats) != 0, axis=1))
    return (mats, rows) if rows.size <= END_ROWS_MAX else None


def _end_projections(Phi: object, plan: tuple[list[FloatArray], NDArray[np.intp]]
                     ) -> tuple | None:
    """The four modal projections of :func:`classical_modes` from a few rows of a chain's
    eigenvectors (:func:`chain_rows`; the matrices and rows of :func:`_row_plan`).

    Returns ``(Phi, (a_in, b_in, cv, cf))`` (``Phi`` with the refined eigenvalues), or
    None: not a lazily formed chain, an eigenvalue not positive, a sweep that failed.
    """
    if not isinstance(Phi, TridiagonalVectors):
        return None
    mats, rows = plan
    n = Phi.kappa.size
    inv = np.arange(n) if Phi.perm is None else np.argsort(Phi.perm)
    chain = np.unique(np.concatenate(([0], inv[rows])))  # row 0 of the chain: the signs
    found = chain_rows(Phi.diagonal, Phi.offdiagonal, Phi.kappa, chain)
    if found is None or not np.all(found[1] > 0):
        return None
    Z, kappa, _ = found
    Z = Z * np.where(Z[0] < 0, -1.0, 1.0)[None, :]  # as TridiagonalVectors.block signs them
    Zr = Z[np.searchsorted(chain, inv[rows])]  # (rows, modes)
    a_in, b_in, cv, cf = (Zr.T @ M[rows] for M in mats)
    Phi = TridiagonalVectors(Phi.diagonal, Phi.offdiagonal, kappa, Phi.perm)
    return Phi, (a_in, b_in, cv.T, (cf / kappa[:, None]).T)


def _modal_damping(Cs: sps.csr_matrix, Ks: sps.csr_matrix, kappa: FloatArray,
                   Phi: FloatArray) -> FloatArray | None:
    """Modal damping ``diag(Phi^T Cs Phi)`` if ``Phi`` diagonalises ``Cs`` too, else None.

    Rayleigh damping ``Cs = alpha I + beta Ks`` (viscous to the frame in
    proportion to mass, Kelvin-Voigt in proportion to stiffness) is
    recognised on the sparse matrices; other damping is checked on ``Phi``.
    """
    if Cs.nnz == 0:
        return np.zeros(kappa.size)
    scale = float(abs(Cs).max())
    off_k = sps.triu(Ks, k=1).tocoo()
    beta = 0.0
    if off_k.nnz:
        j = int(np.argmax(np.abs(off_k.data)))
        beta = float(Cs[off_k.row[j], off_k.col[j]]) / float(off_k.data[j])
    alpha = float(np.mean(Cs.diagonal() - beta * Ks.diagonal()))
    rest = Cs - beta * Ks - alpha * sps.identity(Cs.shape[0], format="csr")
    if rest.nnz == 0 or float(abs(rest).max()) <= _DAMP_TOL * scale:
        return alpha + beta * kappa
    if isinstance(Phi, TridiagonalVectors):
        return None  # checked on the whole matrix (the caller forms it)
    CsPhi = Cs @ Phi
    d = np.einsum("ij,ij->j", Phi, CsPhi)
    if np.max(np.abs(CsPhi - Phi * d[None, :])) > _DAMP_TOL * scale:
        return None
    return d


def _modal_state(basis: tuple, x: FloatArray) -> NDArray[np.complex128]:
    vi, fi, s, Phi, A12, w, _, Pinv, src = basis
    if not np.any(x):
        return np.zeros(src.size, dtype=complex)
    if isinstance(Phi, TridiagonalVectors):
        a0, b0 = (v[:, 0] for v in Phi.project([(s * x[vi])[:, None],
                                                 (s * (A12 @ x[fi]))[:, None]]))
    else:
        a0, b0 = Phi.T @ (s * x[vi]), Phi.T @ (s * (A12 @ x[fi]))
    b0 = b0 / w
    return Pinv[0] * a0[src] + Pinv[1] * b0[src]


# ---------------------------------------------------------------------------
# structure detection
# ---------------------------------------------------------------------------


def _split(As: sps.csr_matrix) -> tuple[NDArray[np.intp], NDArray[np.intp]] | None:
    """Velocity-like and force-like state indices with ``A_ff = 0``, or None.

    Force-like states have a zero diagonal and no coupling among themselves.
    Zero-diagonal states coupled to each other (undamped parts) are split by
    a 2-colouring of their coupling graph.
    """
    n = As.shape[0]
    if n < 2 or n % 2:
        return None
    zero = As.diagonal() == 0
    pattern = (abs(As) + abs(As.T)).tocsr()
    pattern.setdiag(0)
    pattern.eliminate_zeros()
    zidx = np.flatnonzero(zero)
    sub = pattern[zidx][:, zidx].tocsr()
    colour = np.zeros(zidx.size, dtype=np.int8)  # 0: force-like, 1: velocity-like
    seen = np.zeros(zidx.size, dtype=bool)
    indptr, indices = sub.indptr, sub.indices
    for root in range(zidx.size):
        if seen[root] or indptr[root] == indptr[root + 1]:
            continue
        seen[root] = True
        queue = deque([root])
        while queue:
            i = queue.popleft()
            for j in indices[indptr[i] : indptr[i + 1]]:
                if not seen[j]:
                    seen[j] = True
                    colour[j] = 1 - colour[i]
                    queue.append(j)
                elif colour[j] == colour[i]:
                    return None  # odd cycle: not bipartite
    fmask = np.zeros(n, dtype=bool)
    fmask[zidx[colour == 0]] = True
    if fmask.sum() != n // 2:
        return None
    fi = np.flatnonzero(fmask)
    vi = np.flatnonzero(~fmask)
    if As[fi][:, fi].count_nonzero():
        return None
    return vi, fi


def _symmetriser(Kq: sps.csr_matrix) -> FloatArray | None:
    """Diagonal ``s`` with ``s_i k_ij / s_j`` symmetric (BFS on the graph), or None."""
    n = Kq.shape[0]
    coo = sps.triu(Kq, k=1).tocoo()
    if coo.nnz == 0:
        return np.ones(n)
    low = Kq.T.tocsr()
    kij = coo.data
    kji = np.asarray(low[coo.row, coo.col]).ravel()
    if np.any(kij * kji <= 0):
        return None
    # log s_j - log s_i = 0.5 log(k_ij / k_ji) along every edge i<j
    ratio = 0.5 * np.log(kij / kji)
    graph = sps.coo_matrix((np.ones_like(ratio), (coo.row, coo.col)), shape=(n, n))
    graph = (graph + graph.T).tocsr()
    weight = dict(zip(zip(coo.row.tolist(), coo.col.tolist(), strict=True), ratio.tolist(),
                      strict=True))
    logs = np.zeros(n)
    seen = np.zeros(n, dtype=bool)
    for root in range(n):
        if seen[root]:
            continue
        order, pred = csgraph.breadth_first_order(graph, root, directed=False)
        seen[order] = True
        for j in order[1:].tolist():
            i = int(pred[j])
            logs[j] = logs[i] + (weight[(i, j)] if i < j else -weight[(j, i)])
    logs -= logs.mean()
    return np.exp(logs)


def _scaled(M: sps.csr_matrix, s: FloatArray) -> sps.csr_matrix:
    """``S M S^-1`` for ``S = diag(s)``."""
    return (sps.diags(s) @ M @ sps.diags(1.0 / s)).tocsr()


def _symmetric(M: sps.csr_matrix) -> bool:
    if M.nnz == 0:
        return True
    diff = M - M.T
    return float(abs(diff).max()) <= _SYM_TOL * float(abs(M).max()) if diff.nnz else True


def _eigh_sparse(Ks: sps.csr_matrix, *, lazy: bool = False
                 ) -> tuple[FloatArray, FloatArray, str] | None:
    """Eigenvalues and orthonormal eigenvectors of a sparse symmetric matrix (a chain's
    formed lazily, :class:`TridiagonalVectors`, from ``BLOCKED_FROM`` modes or when
    ``lazy``: the caller needs a few of their rows)."""
    n = Ks.shape[0]
    coo = Ks.tocoo()
    band = int(np.max(np.abs(coo.row - coo.col), initial=0))
    perm = None
    if band > 1:
        perm = csgraph.reverse_cuthill_mckee(Ks, symmetric_mode=True)
        Kp = Ks[perm][:, perm].tocoo()
        band_p = int(np.max(np.abs(Kp.row - Kp.col), initial=0))
        if band_p < band:
            Ks, coo, band = Kp.tocsr(), Kp, band_p
        else:
            perm = None
    if band <= 1 and (n >= BLOCKED_FROM or lazy):
        dg, off = Ks.diagonal(), Ks.diagonal(1)
        kappa = sla.eigvalsh_tridiagonal(dg, off, lapack_driver="sterf", check_finite=False)
        if not np.all(np.isfinite(kappa)):
            return None
        return kappa, TridiagonalVectors(dg, off, kappa, perm), "tridiagonal blocks"
    if band <= 1:
        dg = Ks.diagonal()
        off = Ks.diagonal(1) if n > 1 else np.zeros(0)
        kappa, Phi = sla.eigh_tridiagonal(dg, off, check_finite=False)
        solver = "eigh_tridiagonal"
    elif band <= _MAX_BAND:
        ab = np.zeros((band + 1, n))
        for k in range(band + 1):
            ab[k, : n - k] = Ks.diagonal(-k)
        kappa, Phi = sla.eig_banded(ab, lower=True, check_finite=False)
        solver = "eig_banded"
    else:
        kappa, Phi = sla.eigh(Ks.toarray(), check_finite=False)
        solver = "eigh"
    if perm is not None:
        inv = np.empty_like(Phi)
        inv[perm] = Phi
        Phi = inv
    if not (np.all(np.isfinite(kappa)) and np.all(np.isfinite(Phi))):
        return None
    return kappa, Phi, solver


def _mode_pairs(kappa: FloatArray, d: FloatArray):
    """Closed-form eigen decomposition of every 2x2 mode ``[[-d, w], [-kappa/w, 0]]``.

    Returns ``(lam, pair, P, Pinv, cond, src)``, one entry per complex pair
    and two per real (overdamped) mode: ``P[0], P[1]`` are the two components
    of each entry's right eigenvector, ``Pinv[0], Pinv[1]`` those of its left
    one (a row of ``P^-1``) and ``src`` the index of the 2x2 mode it comes
    from; None when a mode is defective or nearly so.
    """
    w = np.where(kappa > 0, np.sqrt(np.abs(kappa)), 1.0)
    half = d / 2.0
    disc = half * half - kappa
    pair = disc < 0
    root = np.sqrt(np.abs(disc))
    lam = np.where(pair, -half + 1j * root, 0.0 + 0j)
    # real modes: both roots, the larger in magnitude first (no cancellation)
    big = -(half + np.copysign(root, half))
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(big != 0, kappa / big, 0.0)
    real = ~pair
    lam_r1 = big[real]
    lam_r2 = small[real]
    idx_r = np.flatnonzero(real)
    idx_c = np.flatnonzero(pair)
    # one entry per complex pair, two per real mode
    lam_all = np.concatenate((lam[idx_c], lam_r1 + 0j, lam_r2 + 0j))
    src = np.concatenate((idx_c, idx_r, idx_r))
    is_pair = np.concatenate((np.ones(idx_c.size, bool), np.zeros(2 * idx_r.size, bool)))
    # right eigenvector of [[-d, w], [-kappa/w, 0]] for lam: (w, lam + d)
    p0 = w[src] + 0j
    p1 = lam_all + d[src]
    norm = np.sqrt(np.abs(p0) ** 2 + np.abs(p1) ** 2)
    p0, p1 = p0 / norm, p1 / norm
    # the other eigenvector of the same 2x2 (conjugate, or the other real root)
    other = np.concatenate((np.conj(lam[idx_c]), lam_r2 + 0j, lam_r1 + 0j))
    q0 = w[src] + 0j
    q1 = other + d[src]
    qn = np.sqrt(np.abs(q0) ** 2 + np.abs(q1) ** 2)
    q0, q1 = q0 / qn, q1 / qn
    det = p0 * q1 - q0 * p1
    if np.any(np.abs(det) < 1.0 / _MODE_COND_LIMIT):
        return None
    # row of [[p0, q0], [p1, q1]]^-1 that picks this mode's coordinate
    i0 = q1 / det
    i1 = -q0 / det
    cond = float(np.max(2.0 / np.abs(det), initial=1.0))
    return lam_all, is_pair, np.vstack((p0, p1)), np.vstack((i0, i1)), cond, src


@dataclass(frozen=True)
class TridiagonalVectors:
    """Orthonormal eigenvectors of a symmetric tridiagonal matrix, formed in blocks.

    ``kappa`` are its eigenvalues (ascending, from ``dsterf``); the vector of
    each comes from the twisted factorisation ``T - kappa I = N_r D_r N_r^T``
    at the index ``r`` of least ``|gamma_r|`` (Dhillon's method, the core of
    LAPACK's MRRR ``dstemr``), vectorised over a block of eigenvalues: ``O(n)``
    per vector, ``n * block`` memory.  The rows are in the original order
    (``perm``: the bandwidth-reducing permutation, or None).
    """

    diagonal: FloatArray
    offdiagonal: FloatArray
    kappa: FloatArray
    perm: NDArray[np.intp] | None

    @property
    def shape(self) -> tuple[int, int]:
        return (self.kappa.size, self.kappa.size)

    def block(self, lo: int, hi: int) -> FloatArray:
        """Columns ``lo:hi`` (orthonormal, rows in the original order).

        The twisted vectors of close eigenvalues are orthogonal only to about
        ``eps ||T|| / gap`` (1e-10 at 2,000 modes of a uniform chain), so they are
        refined by Rayleigh-Ritz in overlapping windows of the spectrum: each kept
        vector is a Ritz vector of a window holding its ``_RITZ_OVERLAP`` neighbours
        on either side, which leaves the error to the gap to the window's edge."""
        n = self.kappa.size
        elo, ehi = max(0, lo - _RITZ_OVERLAP), min(n, hi + _RITZ_OVERLAP)
        Z = _twisted_vectors(self.diagonal, self.offdiagonal, self.kappa[elo:ehi])
        Z = _ritz_refined(self.diagonal, self.offdiagonal, Z, self.kappa[elo:ehi], lo - elo,
                          hi - elo)
        Z *= np.where(Z[0] < 0, -1.0, 1.0)[None, :]  # signed as chain_rows: first row >= 0
        if self.perm is None:
            return Z
        out = np.empty_like(Z)
        out[self.perm] = Z
        return out

    def project(self, Xs: list[FloatArray]) -> list[FloatArray]:
        """``[Phi.T @ X for X in Xs]`` in one pass over the blocks of columns."""
        n = self.kappa.size
        out = [np.empty((n, X.shape[1])) for X in Xs]
        for lo in range(0, n, _VECTOR_BLOCK):
            hi = min(n, lo + _VECTOR_BLOCK)
            Z = self.block(lo, hi)
            for X, res in zip(Xs, out, strict=True):
                res[lo:hi] = Z.T @ X
        return out

    def full(self) -> FloatArray:
        """Every vector at once (``8 n^2`` bytes, refused beyond the memory budget)."""
        n = self.kappa.size
        check_memory(8.0 * n * n, what=f"the {n} x {n} eigenvector matrix",
                     advice="ask for outputs, not states, of a network this large")
        return np.hstack([self.block(lo, min(n, lo + _VECTOR_BLOCK))
                          for lo in range(0, n, _VECTOR_BLOCK)])


def _ritz_refined(a: FloatArray, b: FloatArray, Z: FloatArray, kappa: FloatArray, lo: int,
                  hi: int) -> FloatArray:
    """Columns ``lo:hi`` of ``Z`` replaced by Ritz vectors of the tridiagonal ``(a, b)`` from
    windows of ``Z`` (``_RITZ_WINDOW`` kept, ``_RITZ_OVERLAP`` more on each side), where
    the eigenvalues ``kappa`` of the columns are close enough to need it."""
    out = np.array(Z[:, lo:hi])
    norm = float(np.max(np.abs(kappa), initial=0.0)) or 1.0
    gaps = np.diff(kappa)
    for slo in range(lo, hi, _RITZ_WINDOW):
        shi = min(hi, slo + _RITZ_WINDOW)
        wlo, whi = max(0, slo - _RITZ_OVERLAP), min(Z.shape[1], shi + _RITZ_OVERLAP)
        gap = float(np.min(gaps[max(slo - 1, 0):shi], initial=np.inf))
        if np.finfo(float).eps * norm <= _RITZ_GAP_TOL * gap:
            continue  # the twisted vectors are orthogonal to ~1e-11 already
        Q = Z[:, wlo:whi]
        L = np.linalg.cholesky(Q.T @ Q)  # the window orthonormalised (Cholesky QR)
        Q = sla.solve_triangular(L, Q.T, lower=True, check_finite=False).T
        TQ = a[:, None] * Q
        TQ[:-1] += b[:, None] * Q[1:]
        TQ[1:] += b[:, None] * Q[:-1]
        H = Q.T @ TQ
        _, U = np.linalg.eigh(0.5 * (H + H.T))
        out[:, slo - lo:shi - lo] = Q @ U[:, slo - wlo:shi - wlo]
    return out


def _twisted_vectors(a: FloatArray, b: FloatArray, lam: FloatArray) -> FloatArray:
    """Eigenvectors (columns, unit norm) of the tridiagonal ``(a, b)`` for eigenvalues ``lam``.

    Stationary and progressive qd sweeps give the pivots ``D+`` (top down) and
    ``D-`` (bottom up) of ``T - lam I``; ``gamma = D+ + D- - (a - lam)`` is the
    twist pivot, least at the vector's largest component ``r``, from which the
    vector follows by the two one-sided recurrences (no division by a tiny
    pivot: ``D+`` and ``D-`` are those away from ``r``)."""
    n, q = a.size, lam.size
    floor = np.finfo(float).tiny / np.finfo(float).eps
    b2 = b * b
    Dp = np.empty((n, q))
    Dm = np.empty((n, q))
    Dp[0] = a[0] - lam
    for i in range(n - 1):
        d = Dp[i]
        d[np.abs(d) < floor] = floor
        Dp[i + 1] = (a[i + 1] - lam) - b2[i] / d
    Dm[n - 1] = a[n - 1] - lam
    for i in range(n - 2, -1, -1):
        d = Dm[i + 1]
        d[np.abs(d) < floor] = floor
        Dm[i] = (a[i] - lam) - b2[i] / d
    gamma = Dp + Dm
    gamma -= a[:, None] - lam[None, :]
    r = np.argmin(np.abs(gamma), axis=0)
    del gamma
    z = np.zeros((n, q))
    z[r, np.arange(q)] = 1.0
    for i in range(n - 2, -1, -1):  # above r: z_i = -(b_i / D+_i) z_(i+1)
        z[i] = np.where(i < r, (-b[i] / Dp[i]) * z[i + 1], z[i])
    for i in range(n - 1):  # below r: z_(i+1) = -(b_i / D-_(i+1)) z_i
        z[i + 1] = np.where(i >= r, (-b[i] / Dm[i + 1]) * z[i], z[i + 1])
    z /= np.linalg.norm(z, axis=0)[None, :]
    return z


# ---------------------------------------------------------------------------
# a few rows of every eigenvector of a chain, by recurrences (O(n) memory)
# ---------------------------------------------------------------------------

#: Most rows of the eigenvectors asked for by recurrence (inputs and outputs at few nodes).
END_ROWS_MAX = 32
#: From this many modes a chain read at few rows takes them by recurrence (below, its
#: dense eigenvectors cost no more).
END_ROWS_FROM = 256
#: Eigenvalues per sweep of the recurrences (working arrays of this width).
_SWEEP_WIDTH = 16_384
#: Eigenvalues below this fraction of the largest are refined by one Newton step.
_NEWTON_BELOW = 1e-2
_RESCALE_EVERY = 16
#: A unit vector whose far-end residual is below this (times ||T||) is not swept again.
_GOOD_RESIDUAL = 1e-13


def _sweep(a: FloatArray, b: FloatArray, lam: FloatArray, rows: NDArray[np.intp], *,
           derivative: bool = False) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Rows ``rows`` of the unit eigenvectors of the tridiagonal ``(a, b)`` for eigenvalues
    ``lam``, by the recurrence from row 0 down, with the residual of the last row.

    The recurrence runs on the spring forces ``f_i = -b_i (z_(i+1) - z_i)`` and the row
    sums ``g_i = a_i + b_(i-1) + b_i`` (the form of a spring chain: ``f_i = f_(i-1) +
    (g_i - lam) z_i``, then ``z_(i+1) = z_i - f_i / b_i``), which keeps a low mode's small
    eigenvalue in every step instead of losing it in ``2 z_i - z_(i-1)`` (that lost ~1e-8
    of the component at 10,000 modes); the vectors are rescaled as they grow (every
    :data:`_RESCALE_EVERY` rows, where the squares of those rows join the norms in one
    product), normalised at the end.  Returns ``(Z, residual, newton)``: ``Z`` shape
    (len(rows), q), the last row's residual of each unit vector, and with ``derivative``
    the Newton step ``f / f'`` of that residual as a function of ``lam`` (else None).
    """
    n, q = a.size, lam.size
    g = a + np.concatenate(([0.0], b)) + np.concatenate((b, [0.0]))  # row sums
    inv, gl = (-1.0 / b).tolist(), g.tolist()
    where = {int(r): k for k, r in enumerate(rows)}
    R = _RESCALE_EVERY
    buf = np.empty((R, q))  # the last rows of z, for their squares
    buf[0] = 1.0
    f, tmp = np.zeros(q), np.empty(q)
    dz, df = (np.zeros(q), np.zeros(q)) if derivative else (None, None)
    ss, logf = np.zeros(q), np.zeros(q)
    Z, Zlog = np.zeros((rows.size, q)), np.zeros((rows.size, q))
    if 0 in where:
        Z[where[0]] = 1.0
    for i in range(n - 1):
        x = buf[i % R]
        if derivative:  # d/dlam of the recurrence, before z and f move on
            np.subtract(gl[i], lam, out=tmp)
            tmp *= dz
            tmp -= x
            df += tmp
            np.multiply(df, inv[i], out=tmp)
            dz += tmp
        np.subtract(gl[i], lam, out=tmp)
        tmp *= x
        f += tmp
        np.multiply(f, inv[i], out=tmp)
        if i % R == R - 1:
            ss += np.einsum("ij,ij->j", buf, buf)
            x = buf[0]
        np.add(buf[i % R], tmp, out=x if i % R == R - 1 else buf[i % R + 1])
        if i % R == R - 1:
            big = np.maximum(np.abs(x), np.abs(f))
            if np.any(big > 1e100):
                s = np.where(big > 1e100, 1.0 / big, 1.0)
                x *= s
                f *= s
                ss *= s * s
                logf += np.log(s)
                if derivative:
                    dz *= s
                    df *= s
        k = where.get(i + 1)
        if k is not None:
            Z[k], Zlog[k] = buf[(i + 1) % R], logf
    last = (n - 1) % R
    ss += np.einsum("ij,ij->j", buf[: last + 1], buf[: last + 1])
    x = buf[last]
    norm = np.sqrt(ss)
    res = f + (g[n - 1] - lam) * x  # row n-1: f_(n-2) + (g - lam) z = 0
    newton = None
    if derivative:
        slope = df + (g[n - 1] - lam) * dz - x
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = np.where(slope != 0, res / slope, 0.0)
    with np.errstate(under="ignore"):
        Z *= np.exp(logf[None, :] - Zlog) / norm[None, :]
    return Z, np.abs(res) / norm, newton


def _refined(a: FloatArray, b: FloatArray, kappa: FloatArray) -> FloatArray:
    """``kappa`` with its low eigenvalues refined by one Newton step on the recurrence.

    ``dsterf`` is accurate to about ``eps ||T||``: 1e-8 relative for the lowest mode of a
    10,000-mass chain.  A Newton step on the last row's residual of the difference
    recurrence (whose value keeps the relative accuracy of a small eigenvalue) makes
    it accurate to rounding; a step larger than a tenth of the gap to a neighbour is
    not taken (the eigenvalue keeps its first value).
    """
    top = float(np.max(np.abs(kappa), initial=0.0))
    gaps = np.minimum(np.diff(kappa, prepend=-np.inf), np.diff(kappa, append=np.inf))
    low = np.flatnonzero(kappa < _NEWTON_BELOW * top)
    if low.size == 0:
        return kappa
    out = kappa.copy()
    for lo in range(0, low.size, _SWEEP_WIDTH):
        idx = low[lo:lo + _SWEEP_WIDTH]
        _, _, step = _sweep(a, b, kappa[idx], np.zeros(0, dtype=np.intp), derivative=True)
        ok = np.isfinite(step) & (np.abs(step) < 0.1 * gaps[idx])
        out[idx[ok]] = kappa[idx[ok]] - step[ok]
    return out if np.all(np.diff(out) > 0) else kappa


def chain_rows(a: FloatArray, b: FloatArray, kappa: FloatArray, rows: NDArray[np.intp]
               ) -> tuple[FloatArray, FloatArray, float] | None:
    """Rows of the unit eigenvectors of a symmetric tridiagonal matrix, in O(n) memory.

    Parameters
    ----------
    a, b : the diagonal (n) and the off-diagonal (n - 1, no zero).
    kappa : its eigenvalues, ascending (``dsterf``).
    rows : the rows wanted (indices into ``0..n-1``).

    Returns
    -------
    (Z, kappa, residual) or None
        ``Z[k, j]`` is row ``rows[k]`` of the eigenvector of ``kappa[j]`` (signs
        arbitrary per column), ``kappa`` refined (low modes, :func:`_refined`) and the
        largest relative residual; None when a recurrence failed (the residual of
        both sweeps above ``1e-8 ||T||``).

    Each vector comes from whichever of the sweeps (from row 0 down, from row n-1 up)
    leaves the smaller residual at its far end: a mode that decays towards one end is
    followed from that end.  Cost ``O(n)`` per eigenvalue, no ``n x n`` matrix.

    Examples
    --------
    The free-fixed chain of three unit springs and masses (modes known in closed form):

    >>> a, b = np.array([1.0, 2.0, 2.0]), np.array([-1.0, -1.0])
    >>> kappa = np.linalg.eigvalsh(np.diag(a) + np.diag(b, 1) + np.diag(b, -1))
    >>> Z, k2, res = chain_rows(a, b, kappa, np.array([0, 2]))
    >>> j = np.arange(1, 4)
    >>> bool(np.allclose(np.abs(Z[0]), np.cos((2 * j - 1) * np.pi / 14) * np.sqrt(2 / 3.5)))
    True
    """
    if a.size < 2 or not np.all(b != 0) or not np.all(np.isfinite(kappa)):
        return None
    kappa = _refined(a, b, kappa)
    rows = np.asarray(rows, dtype=np.intp)
    scale = float(np.max(np.abs(a)) + 2 * np.max(np.abs(b)))
    Z = np.empty((rows.size, kappa.size))
    res = np.empty(kappa.size)
    for lo in range(0, kappa.size, _SWEEP_WIDTH):
        hi = min(kappa.size, lo + _SWEEP_WIDTH)
        Z[:, lo:hi], res[lo:hi], _ = _sweep(a, b, kappa[lo:hi], rows)
    redo = np.flatnonzero(res > _GOOD_RESIDUAL * scale)  # followed badly from row 0
    for lo in range(0, redo.size, _SWEEP_WIDTH):  # those from row n-1 up, in one sweep
        idx = redo[lo:lo + _SWEEP_WIDTH]
        Zu, ru, _ = _sweep(a[::-1].copy(), b[::-1].copy(), kappa[idx], a.size - 1 - rows)
        up = ru < res[idx]
        Z[:, idx[up]], res[idx[up]] = Zu[:, up], ru[up]
    worst = float(np.max(res, initial=0.0))
    if not worst <= 1e-8 * scale:
        return None
    return Z, kappa, worst / scale
