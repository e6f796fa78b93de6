"""The exact first-order-hold (FOH) kernels every time-domain engine shares.

An input linear over a step ``h`` drives ``x' = A x + B u`` exactly to
``x+ = e^{A h} x + h (phi1 - phi2)(A h) B u0 + h phi2(A h) B u1`` with
``phi1(z) = (e^z - 1)/z`` and ``phi2(z) = (e^z - 1 - z)/z^2``:

* :func:`phi12` -- the two functions, accurate to rounding at every ``z`` (a
  Taylor series near 0, where the closed forms cancel);
* :func:`foh_step` -- the step's matrices ``(Ad, B0, B1)``, from the eigen
  form when it beats ``expm``'s squarings (:func:`modal_factors`,
  :func:`eigen_form`), else from Van Loan's block exponential;
* :func:`periodic_modal` -- the periodic steady state of diagonal (modal)
  coordinates under a periodic piecewise-linear input, in closed form;
* :func:`modal_recurrence` -- the scalar FOH recurrences of modal coordinates on a
  grid grouped into :func:`step_classes`, and :func:`periodic_modal_start`, the
  periodic start they run from (the classical engine's periodic steady state).

Numbers in, numbers out: nothing here knows a netlist (the layer above,
:mod:`ve_circuits.timedomain`, does).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ve_circuits._lazy import lazy_module

__all__ = ["BLOCK_ELEMENTS", "LFILTER_MIN", "LOOP_MAX_SAMPLES", "MODAL_MAX_STATES",
           "PADE13_THETA", "FohMatrices", "eigen_form", "foh_step", "modal_factors",
           "modal_recurrence", "periodic_modal", "periodic_modal_start", "phi12", "step_classes"]

sla = lazy_module("scipy.linalg")  # loaded when used (start-up: tests/cli/test_startup.py)

FloatArray = NDArray[np.float64]

# Above this state dimension a dense eigendecomposition (~25 n^3 flops, not
# BLAS-3 friendly) costs more than the dense engine on few step classes.
MODAL_MAX_STATES = 256

# Target number of elements per block of modes (limits temporary memory).
BLOCK_ELEMENTS = 4_000_000
#: Samples times modes of a uniform run above which lfilter is worth importing scipy.signal
#: for (about 0.3 s of CPU on a quiet machine, against a few ns an element saved).
LFILTER_MIN = 20_000_000
#: Samples up to which the mode recurrence is a loop over the samples (all modes at once)
#: rather than LAPACK's banded solve: a few microseconds a sample, against scipy.linalg's
#: import (0.2-0.4 s) for a short run.
LOOP_MAX_SAMPLES = 5_000


class FohMatrices(NamedTuple):
    """Exact first-order-hold discretisation of ``x' = A x + B u``.

    ``x[k+1] = Ad @ x[k] + B0 @ u[k] + B1 @ u[k+1]`` for an input that is
    linear between ``u[k]`` and ``u[k+1]`` over one step.  A named tuple so
    that ``Ad, B0, B1 = discretize_foh(...)`` unpacks.
    """

    Ad: FloatArray
    B0: FloatArray
    B1: FloatArray


# scipy's expm uses Pade-13 with 2^s squarings, s ~ log2(|A h|_1 / 5.37); its
# relative error grows like 2^s eps, which accumulates over many steps of a
# stiff system.  The eigen form e^{A h} = V e^{Lambda h} V^-1 has error
# ~cond(V) eps instead, so it is preferred when cond(V) < |A h|_1 / 5.37.
PADE13_THETA = 5.37


def modal_factors(A: FloatArray, h_max: float, *,
                  eigen: tuple[NDArray, NDArray, NDArray, float] | None = None,
                  ) -> tuple[NDArray, NDArray, NDArray] | None:
    """``(lam, V, V^-1)`` if the eigen form beats expm's squarings at ``h_max``.

    ``eigen``: a decomposition ``(lam, V, V^-1, cond)`` already computed for ``A``
    (the switching engine keeps one per mode), else it is computed here.
    ``None`` when ``expm`` is as good: a small step, a large or empty ``A``, or
    eigenvectors worse conditioned than the squarings ``expm`` would need.

    >>> modal_factors(np.array([[-100.0]]), 1.0)[0]
    array([-100.+0.j])
    >>> modal_factors(np.array([[-100.0]]), 0.01) is None
    True
    """
    n = A.shape[0]
    ratio = np.linalg.norm(A, 1) * h_max / PADE13_THETA
    if n == 0 or n > MODAL_MAX_STATES or ratio <= 1.0:
        return None
    if eigen is None:
        eigen = eigen_form(A)
    if eigen is None:
        return None
    lam, V, W, kappa = eigen
    return (lam, V, W) if kappa < ratio else None


def eigen_form(A: FloatArray) -> tuple[NDArray, NDArray, NDArray, float] | None:
    """``(lam, V, V^-1, cond_1(V))``, or None when V is singular or not finite.

    >>> lam, V, W, cond = eigen_form(np.diag([-1.0, -2.0]))
    >>> lam.real.tolist(), cond
    ([-1.0, -2.0], 1.0)
    """
    lam, V = np.linalg.eig(A)  # LAPACK geev, as scipy.linalg.eig (no scipy import);
    lam, V = lam.astype(complex), V.astype(complex)  # complex always, as scipy returns
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return None
    with np.errstate(over="ignore", invalid="ignore"):  # a near-singular V: None, no warning
        kappa = float(np.linalg.norm(V, 1) * np.linalg.norm(W, 1))
    return (lam, V, W, kappa) if np.isfinite(kappa) else None


def foh_step(
    A: FloatArray,
    B: FloatArray,
    h: float,
    modal: tuple[NDArray, NDArray, NDArray] | None = None,
) -> FohMatrices:
    """The exact FOH matrices of one step ``h`` (checked inputs: see
    :func:`ve_circuits.timedomain.lti.discretize_foh`, which validates and calls this).

    ``modal``: ``(lam, V, V^-1)`` from :func:`modal_factors`, used when the step is
    stiff (``|A h|_1 > PADE13_THETA``); otherwise Van Loan's block exponential.

    >>> Ad, B0, B1 = foh_step(np.array([[-1.0]]), np.array([[1.0]]), 0.5)
    >>> bool(np.isclose(Ad[0, 0], np.exp(-0.5))), bool(np.isclose(B0 + B1, 1 - np.exp(-0.5)))
    (True, True)
    """
    n, m = B.shape
    if modal is not None and np.linalg.norm(A, 1) * h > PADE13_THETA:
        lam, V, W = modal
        z = lam * h
        p1, p2 = phi12(z)
        WB = W @ B
        Ad = ((V * np.exp(z)) @ W).real
        G1 = ((V * (h * p1)) @ WB).real
        G2 = ((V * (h * p2)) @ WB).real
        return FohMatrices(Ad, G1 - G2, G2)
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * h
    M[:n, n : n + m] = B * h
    M[n : n + m, n + m :] = np.eye(m)
    E = sla.expm(M)
    Ad = E[:n, :n].copy()
    G1 = E[:n, n : n + m]
    G2 = E[:n, n + m :]
    return FohMatrices(Ad, G1 - G2, G2.copy())


def _phi_coeffs(terms: int) -> np.ndarray:
    """``[1/(k+1)!, 1/(k+2)!]`` for ``k = terms .. 0`` (highest power first), ``(2, terms+1)``."""
    k = np.arange(terms, -1, -1)
    return np.array([[1.0 / math.factorial(j + 1) for j in k],
                     [1.0 / math.factorial(j + 2) for j in k]])


_PHI_COEFFS = [_phi_coeffs(k) for k in range(21)]


def phi12(z: NDArray) -> tuple[NDArray, NDArray]:
    """``phi1(z) = (e^z - 1)/z`` and ``phi2(z) = (e^z - 1 - z)/z^2``.

    Taylor series near 0 (``|z| < 0.5``) avoid the cancellation of the closed
    forms; elsewhere ``expm1``.  Accurate to a few ulps at every ``z``, real or
    complex (tests/numerics/test_kernels.py checks it against 50-digit arithmetic).

    >>> p1, p2 = phi12(np.array([0.0, 1.0]))
    >>> bool(np.allclose(p1, [1.0, np.e - 1])), bool(np.allclose(p2, [0.5, np.e - 2]))
    (True, True)
    """
    z = np.asarray(z)
    size = np.abs(z)
    small = size < 0.5
    if z.ndim == 1 and np.issubdtype(z.dtype, np.inexact):
        # every z on one side (a short piece: all small; a long one of fast modes: all
        # large): the same arithmetic on z itself, without the gathers and scatters
        count = int(np.count_nonzero(small))
        if count == z.size:
            return _phi12_series(z, float(size.max(initial=0.0)))
        if count == 0:
            em1 = np.expm1(z)
            return em1 / z, (em1 - z) / (z * z)
    p1 = np.empty_like(z)
    p2 = np.empty_like(z)
    zl = z[~small]
    em1 = np.expm1(zl)
    p1[~small] = em1 / zl
    p2[~small] = (em1 - zl) / (zl * zl)
    zs = z[small]
    if zs.size:
        p1[small], p2[small] = _phi12_series(zs, float(size[small].max(initial=0.0)))
    return p1, p2


def _phi12_series(zs: NDArray, r: float) -> tuple[NDArray, NDArray]:
    """:func:`phi12` of a vector ``zs`` with every ``|z| < 0.5`` (``r``: the largest) by
    its Taylor series."""
    # sum_k z^k/(k+1)! and sum_k z^k/(k+2)!, to the first term K with
    # r^(K+1)/(K+2)! < 1e-18 (r = max |z| here: 0.5 needs 15, 1e-3 needs 4): the
    # truncation is below rounding at every z of the call.
    terms, size, fact = 0, r, 2.0
    while size / fact >= 1e-18 and terms < 20:
        terms += 1
        size *= r
        fact *= terms + 2
    # the powers z^k by doubling (z^(k+j) = z^k z^j: four products for fifteen powers; a
    # cumulative product along the powers is ~2x slower in numpy) and both sums as one
    # product with the coefficients 1/(k+1)! and 1/(k+2)!, smallest terms first: the same
    # truncation, a few numpy calls instead of four per term (a 200-mode core: ~6x faster)
    coef = _PHI_COEFFS[terms]
    powers = np.empty((terms + 1, zs.size), dtype=zs.dtype)
    powers[0] = 1.0
    if terms:
        powers[1] = zs
    done = 2
    while done <= terms:  # z^0 .. z^(done - 1) made: z^(done - 1) z^j, j = 1 .. done - 1
        k = min(done - 1, terms + 1 - done)
        np.multiply(powers[1:1 + k], powers[done - 1], out=powers[done:done + k])
        done += k
    sums = coef @ powers[::-1]
    return sums[0], sums[1]


def periodic_modal(lam: NDArray[np.complex128], beta: NDArray[np.complex128], t: FloatArray,
                   u: FloatArray) -> NDArray[np.complex128]:
    """Periodic modal coordinates ``z[k, j]`` under the PWL input ``u`` on the closed grid.

    The zero-state recurrence ``z[k+1] = e^{lam h_k} z[k] + b_k`` is solved in
    closed form, ``z[k] = E_k sum_{i<k} b_i / E_{i+1}`` with ``E_k = e^{lam
    (t_k - t_0)}``, for the modes with ``|Re lam| T <= 200`` (no overflow; every
    term is a product, so the rounding is relative to the largest term), and by
    the recurrence itself for the faster modes.  Then the periodic start
    ``z0 = z_zs(T) / (1 - e^{lam T})`` is added: every ``lam`` must have
    ``Re lam < 0`` (the caller checks; :func:`ve_circuits.wells.fit` falls back
    to :func:`ve_circuits.timedomain.lti.periodic_steady_state` otherwise).
    ``beta`` is the modal input vector ``W B`` of a single-input system.

    A first-order mode ``z' = -z + u`` under a constant ``u = 1`` sits at 1:

    >>> t = np.linspace(0.0, 1.0, 11)
    >>> z = periodic_modal(np.array([-1.0 + 0j]), np.array([1.0 + 0j]), t, np.ones(11))
    >>> bool(np.allclose(z, 1.0))
    True
    """
    steps = np.diff(t)
    # a card's steps take few distinct values (uniform sampling, rounded times):
    # the step coefficients are computed once per distinct step
    hs, which = np.unique(steps, return_inverse=True)
    x = lam[None, :] * hs[:, None]
    p1, p2 = phi12(x)
    c0, c1 = (hs[:, None] * (p1 - p2))[which], (hs[:, None] * p2)[which]
    x = x[which]
    b = beta[None, :] * (c0 * u[:-1, None] + c1 * u[1:, None])
    full = np.exp(np.outer(t - t[0], lam))
    z = np.zeros((t.size, lam.size), dtype=complex)
    mild = np.abs(lam.real) * (t[-1] - t[0]) <= 200.0
    if mild.any():
        fm = full[1:, mild]
        z[1:, mild] = fm * np.cumsum(b[:, mild] / fm, axis=0)
    for j in np.flatnonzero(~mild):
        a = np.exp(x[:, j]).tolist()
        bj = b[:, j].tolist()
        zk, out = 0j, [0j]
        for ak, bk in zip(a, bj, strict=True):
            zk = ak * zk + bk
            out.append(zk)
        z[:, j] = out
    free = z[-1] / (1.0 - full[-1])
    return z + free[None, :] * full


def step_classes(t: FloatArray) -> tuple[FloatArray, NDArray[np.intp] | None]:
    """Group grid steps of equal length.

    Returns the representative step of every class and the class index of
    every step (None when the grid is uniform: a single class).  Steps
    equal up to the rounding noise of ``t`` (16 ulp of
    ``max|t|``) share a class; the representative is the class mean, so a
    linspace grid is one class and positions do not drift.
    """
    h = np.diff(t)
    if h.size == 0:
        return np.zeros(0), None
    tol = 16 * np.finfo(float).eps * max(abs(t[0]), abs(t[-1]))
    if h.max() - h.min() <= tol:
        return np.array([(t[-1] - t[0]) / h.size]), None
    order = np.argsort(h, kind="stable")
    hs = h[order]
    starts = np.concatenate(([True], np.diff(hs) > tol))
    cls_sorted = np.cumsum(starts) - 1
    # Chained near-equal values could make a class wide; split such classes.
    spread = np.maximum.reduceat(hs, np.flatnonzero(starts)) - hs[starts]
    if np.any(spread > 4 * tol):
        cls_sorted = np.unique(hs, return_inverse=True)[1]
    key = np.empty_like(cls_sorted)
    key[order] = cls_sorted
    counts = np.bincount(key)
    reps = np.bincount(key, weights=h) / counts
    return reps, key.astype(np.intp)


def modal_recurrence(
    lam: NDArray,
    Bm: NDArray,
    z0: NDArray,
    u: FloatArray,
    reps: FloatArray,
    key: NDArray[np.intp] | None,
    *,
    lfilter_min: int = LFILTER_MIN,
) -> NDArray:
    """Scalar FOH recurrences ``z[k+1] = a z[k] + c0 b.u[k] + c1 b.u[k+1]``.

    Returns shape (N, modes).  ``reps, key`` are the grid's step classes
    (:func:`step_classes`; ``key is None`` means a uniform grid).  A uniform run of
    more than ``lfilter_min`` samples x modes uses :func:`scipy.signal.lfilter`,
    others a unit lower-bidiagonal solve (the same recurrence).

    >>> t = np.linspace(0.0, 1.0, 11)
    >>> z = modal_recurrence(np.array([-1.0]), np.array([[1.0]]), np.zeros(1),
    ...                      np.ones((11, 1)), *step_classes(t))
    >>> bool(np.isclose(z[-1, 0], 1 - np.exp(-1.0)))
    True
    """
    N, m = u.shape
    z = np.empty((N, lam.size), dtype=lam.dtype)
    if lam.size == 0:
        return z
    arg = reps[:, None] * lam[None, :]  # (classes, modes)
    decay = np.exp(arg)
    p1, p2 = phi12(arg)
    c0 = reps[:, None] * (p1 - p2)
    c1 = reps[:, None] * p2
    if key is None and N * lam.size <= lfilter_min:
        # A small uniform run: the bidiagonal solve below (one step class) costs less than
        # importing scipy.signal for lfilter (it pulls in scipy.stats: about 1 s of start-up).
        key = np.zeros(N - 1, dtype=np.intp)
    if key is None:
        # lfilter: z[k] = a z[k-1] + c1 v[k] + c0 v[k-1] with v = b.u; the
        # initial condition zi makes z[0] = z0.  Imported here: scipy.signal pulls in
        # scipy.stats (about 1 s of start-up) and only large uniform runs need it.
        from scipy.signal import lfilter

        for j in range(lam.size):
            if m == 1:
                v = u[:, 0]
                b = np.array([c1[0, j], c0[0, j]]) * Bm[j, 0]
            else:
                v = u @ Bm[j]
                b = np.array([c1[0, j], c0[0, j]])
            zi = np.array([z0[j] - b[0] * v[0]])
            z[:, j] = lfilter(b, np.array([1.0, -decay[0, j]]), v, zi=zi)[0]
        return z
    # Non-uniform: z[k+1] - a_k z[k] = g_k is a unit lower-bidiagonal solve
    # (LAPACK ?tbtrs), done per block of modes to bound temporaries.
    nb = max(1, BLOCK_ELEMENTS // N)
    ab = np.zeros((2, N), dtype=lam.dtype)
    ab[0] = 1.0
    rhs = np.empty((N, 1), dtype=lam.dtype)
    # A short run steps all modes of a block at once (a loop over the samples): the same
    # recurrence as ?tbtrs, without importing scipy.linalg for it (start-up).
    tbtrs = sla.get_lapack_funcs("tbtrs", (rhs,)) if N > LOOP_MAX_SAMPLES else None
    for s in range(0, lam.size, nb):
        sl_ = slice(s, s + nb)
        ub = u @ Bm[sl_].T  # (N, nb)
        g = c0[key, sl_] * ub[:-1] + c1[key, sl_] * ub[1:]
        if tbtrs is None:
            zb, dk = z[:, sl_], decay[key, sl_]
            zb[0] = z0[sl_]
            for k in range(N - 1):
                zb[k + 1] = dk[k] * zb[k] + g[k]
            continue
        for jj, j in enumerate(range(s, min(s + nb, lam.size))):
            ab[1, :-1] = -decay[key, j]
            rhs[0, 0] = z0[j]
            rhs[1:, 0] = g[:, jj]
            sol, info = tbtrs(ab, rhs, uplo="L", trans="N", diag="U")
            if info != 0:  # pragma: no cover - a unit diagonal is never singular
                raise RuntimeError(f"LAPACK tbtrs failed with info={info}")
            z[:, j] = sol[:, 0]
    return z


def periodic_modal_start(lam: NDArray, WB: NDArray, t: FloatArray, u: FloatArray
                         ) -> NDArray:
    """Modal initial state of the periodic solution: ``z0 = z_zs(T) / (1 - e^{lam T})``.

    ``z_zs(T)`` is the zero-state end of :func:`modal_recurrence` (run in blocks of
    modes: memory ``N`` x a block), ``WB`` the modal input matrix (modes x inputs)
    and ``u`` the input on the closed grid ``t`` (``N`` x inputs).  Every mode must
    be off the imaginary axis (the caller refuses the others).  The classical
    engine's periodic steady state
    (:func:`ve_circuits.timedomain.lti.periodic_steady_state`) starts here;
    :func:`periodic_modal` is the same start for a whole trajectory in closed form.

    >>> t = np.linspace(0.0, 2.0, 201)
    >>> z0 = periodic_modal_start(np.array([-1.0 + 0j]), np.array([[1.0 + 0j]]), t,
    ...                           np.ones((201, 1)))
    >>> bool(np.allclose(z0, 1.0))
    True
    """
    reps, key = step_classes(t)
    N = u.shape[0]
    T = float(t[-1] - t[0])
    z_end = np.empty(lam.size, dtype=complex)
    nb = max(1, BLOCK_ELEMENTS // (2 * N))
    for s in range(0, lam.size, nb):
        sl = slice(s, s + nb)
        z_end[sl] = modal_recurrence(lam[sl], WB[sl], np.zeros(lam[sl].size, complex), u, reps,
                                     key)[-1]
    return z_end / (1.0 - np.exp(lam * T))
