"""Exact parameter sensitivities of the periodic response the card fit uses.

The paper-model fit (:mod:`ve_circuits.wells.fit`) compares the periodic
steady state of ``x' = A x + B u``, ``y = C x + D u + D1 u'`` under the card's
piecewise-linear load with the measured position.  With ``A = V diag(lam) W``
the output is ``y = Re sum_k c_k beta_k zeta_k(lam_k) + D u + D1 u'`` with
``c = C V``, ``beta = W B`` and ``zeta_k`` the periodic solution of the exact
first-order-hold recurrence of the scalar mode ``z' = lam_k z + u``::

    zeta[i+1] = e^{lam h_i} zeta[i] + h_i (phi1 - phi2)(lam h_i) u[i] + h_i phi2(lam h_i) u[i+1]

Its derivative ``sigma = d zeta / d lam`` obeys the same recurrence, forced by
the derivative of the coefficients (:func:`periodic_lambda_derivative`), and is
periodic too, so it is the same kind of solve once per mode, whatever the number
of parameters.  A parameter moves the eigenvalues and eigenvectors by first-order
perturbation theory (distinct eigenvalues): with ``At = W dA V``,
``d lam_k = At_kk``, ``dV = V P``, ``P_jk = At_jk / (lam_k - lam_j)`` (``P_kk = 0``:
the product ``c_k beta_k`` does not depend on the eigenvectors' scaling), so
``dc = dC V + c P`` and ``d beta = W dB - P beta`` (:func:`modal_sensitivities`).
The derivatives of the matrices themselves come from the compiled model by a
complex step (``Im M(p + i h p_j) / h``, exact for the analytic expressions a
netlist may hold: rational functions, ``sqrt exp log sin cos`` and powers).

This is the recurrence the response itself solves, differentiated, so the
derivative is that of the computed response (not of a finer model): the tests
hold it to central differences at 1e-6.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ve_circuits.numerics.kernels import periodic_modal  # noqa: F401 (doctest)

__all__ = ["COMPLEX_STEP", "MIN_EIGEN_GAP", "modal_sensitivities",
           "periodic_lambda_derivative", "phi12_derivatives", "projection_derivative"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Relative imaginary step of the complex-step derivative of the matrices.
COMPLEX_STEP = 1e-20
#: Below this relative gap between two eigenvalues the perturbation formula is
#: not used (the caller falls back to finite differences).
MIN_EIGEN_GAP = 1e-7


def phi12_derivatives(x: ComplexArray) -> tuple[ComplexArray, ComplexArray]:
    """``phi1'(x) = (e^x - phi1) / x`` and ``phi2'(x) = (phi1 - 2 phi2) / x``.

    Series ``sum_m (m+1) x^m / (m+2)!`` and ``sum_m (m+1) x^m / (m+3)!`` for
    ``|x| < 0.5`` (no cancellation), the closed forms elsewhere.

    >>> d1, d2 = phi12_derivatives(np.array([0.0 + 0j, 1.0 + 0j]))
    >>> bool(np.allclose(d1, [0.5, 1.0])), bool(np.allclose(d2, [1 / 6, 3 - np.e]))
    (True, True)
    """
    x = np.asarray(x, dtype=complex)
    d1 = np.empty_like(x)
    d2 = np.empty_like(x)
    small = np.abs(x) < 0.5
    if not small.all():
        xl = x[~small]
        em1 = np.expm1(xl)
        p1 = em1 / xl
        p2 = (em1 - xl) / (xl * xl)
        d1[~small] = (em1 + 1.0 - p1) / xl
        d2[~small] = (p1 - 2.0 * p2) / xl
    if small.any():
        xs = x[small]
        s1 = np.zeros_like(xs)
        s2 = np.zeros_like(xs)
        term1 = np.full_like(xs, 0.5)  # (m + 1) x^m / (m + 2)! at m = 0
        term2 = np.full_like(xs, 1.0 / 6.0)
        for m in range(24):  # 0.5^24 / 26! ~ 1e-34; stop once below rounding
            s1 = s1 + term1
            s2 = s2 + term2
            if float(np.max(np.abs(term1))) < 1e-18:
                break
            term1 = term1 * xs * (m + 2) / ((m + 1) * (m + 3))
            term2 = term2 * xs * (m + 2) / ((m + 1) * (m + 4))
        d1[small] = s1
        d2[small] = s2
    return d1, d2


def _periodic_recurrence(lam: ComplexArray, t: FloatArray, f: ComplexArray,
                         a: ComplexArray) -> ComplexArray:
    """The periodic solution of ``z[i+1] = a[i] z[i] + f[i]``, ``a[i] = e^{lam h_i}``.

    Modes with ``|Re lam| T <= 200``: ``z[k] = E_k sum_{i<k} f_i / E_{i+1}`` (``E_k =
    e^{lam (t_k - t_0)}``), plus the periodic start ``z_N E / (1 - E_N)``.  Faster
    modes forget their past within a few steps: ``z[k+1] = f[k] + a[k] f[k-1] + ...``
    (cyclically) is summed until the products of ``a`` fall below 1e-17 of one.
    """
    full = np.exp(np.outer(t - t[0], lam))
    z = np.zeros((t.size, lam.size), dtype=complex)
    mild = np.abs(lam.real) * (t[-1] - t[0]) <= 200.0
    if mild.any():
        fm = full[1:, mild]
        z[1:, mild] = fm * np.cumsum(f[:, mild] / fm, axis=0)
        z[:, mild] += (z[-1, mild] / (1.0 - full[-1, mild]))[None, :] * full[:, mild]
    for j in np.flatnonzero(~mild):
        aj, fj = a[:, j], f[:, j]
        worst = float(np.max(np.abs(aj)))
        terms = int(np.ceil(-39.2 / np.log(worst))) if 0 < worst < 0.4 else 1 if worst == 0 else 0
        if not 0 < terms <= min(43, aj.size):  # slow decay: the recurrence step by step
            zk, out = 0j, [0j]
            for ak, fk in zip(aj.tolist(), fj.tolist(), strict=True):
                zk = ak * zk + fk
                out.append(zk)
            z[:, j] = out
            z[:, j] += z[-1, j] / (1.0 - full[-1, j]) * full[:, j]
            continue
        acc, prod = fj.copy(), np.ones_like(aj)
        for m in range(1, terms):  # acc[k] = sum_m (a[k] ... a[k-m+1]) f[k-m]
            prod = prod * np.roll(aj, m - 1)
            acc = acc + prod * np.roll(fj, m)
        z[1:, j] = acc
        z[0, j] = acc[-1]
    return z


def periodic_lambda_derivative(lam: ComplexArray, zeta: ComplexArray, t: FloatArray,
                               u: FloatArray) -> ComplexArray:
    """``d zeta / d lam`` of the periodic unit-input modal responses ``zeta``.

    ``zeta`` is :func:`ve_circuits.numerics.kernels.periodic_modal` with ``beta = 1``
    (shape ``(t.size, lam.size)``); every ``Re lam < 0``.

    >>> t = np.linspace(0.0, 2.0, 41); u = np.sin(np.pi * t)
    >>> lam = np.array([-1.0 + 2.0j])
    >>> z = lambda l: periodic_modal(l, np.ones(1, complex), t, u)
    >>> fd = (z(lam + 1e-6) - z(lam - 1e-6)) / 2e-6
    >>> bool(np.allclose(periodic_lambda_derivative(lam, z(lam), t, u), fd, atol=1e-8))
    True
    """
    # a card's steps take few distinct values: the coefficients once per distinct step
    hs, which = np.unique(np.diff(t), return_inverse=True)
    x = lam[None, :] * hs[:, None]
    d1, d2 = phi12_derivatives(x)
    h = hs[:, None]
    a = np.exp(x)
    dc0, dc1, da = (h * h * (d1 - d2))[which], (h * h * d2)[which], (h * a)[which]
    force = da * zeta[:-1] + dc0 * u[:-1, None] + dc1 * u[1:, None]
    return _periodic_recurrence(lam, t, force, a[which])


def modal_sensitivities(mats: tuple[FloatArray, ...], dmats: list[tuple[FloatArray, ...]],
                        lam: ComplexArray, V: ComplexArray, W: ComplexArray,
                        zeta: ComplexArray, t: FloatArray, u: FloatArray,
                        slopes: FloatArray | None) -> FloatArray | None:
    """``dy``: the derivative of the periodic output along each parameter.

    ``mats = (A, B, C, D, D1)`` (single input, single output), ``dmats[j]`` their
    derivatives along parameter ``j``; ``lam, V, W`` the eigen form of ``A``
    (``W = V^-1``, every ``Re lam < 0``) and ``zeta`` the unit-input periodic modal
    responses (:func:`ve_circuits.numerics.kernels.periodic_modal` with ``beta =
    1``); ``slopes`` the load's slopes ``u'`` (for ``D1``).  Shape ``(t.size,
    len(dmats))``.  ``None`` when two eigenvalues are closer than
    :data:`MIN_EIGEN_GAP` (relative): the perturbation formula does not hold there
    and the caller uses finite differences.
    """
    _, B, C, _, _ = mats
    gap = lam[None, :] - lam[:, None]
    np.fill_diagonal(gap, 1.0)
    if lam.size > 1 and np.min(np.abs(gap)) < MIN_EIGEN_GAP * float(np.max(np.abs(lam))):
        return None
    beta = W @ B[:, 0]
    c = (C @ V)[0]
    sigma = periodic_lambda_derivative(lam, zeta, t, u)
    dy = np.empty((t.size, len(dmats)))
    for j, (dA, dB, dC, dD, dD1) in enumerate(dmats):
        At = W @ dA @ V
        P = At / gap
        np.fill_diagonal(P, 0.0)
        dc = (dC @ V)[0] + c @ P
        dbeta = W @ dB[:, 0] - P @ beta
        col = (zeta @ (dc * beta + c * dbeta) + sigma @ (c * beta * np.diag(At))).real
        col = col + dD[0, 0] * u
        if dD1[0, 0] != 0 and slopes is not None:
            col = col + dD1[0, 0] * slopes
        dy[:, j] = col
    return dy


def projection_derivative(M: FloatArray, r: FloatArray, dM: FloatArray, q: FloatArray
                          ) -> FloatArray:
    """Derivative of a variable-projection residual ``r = M alpha + f - y``.

    ``alpha`` solves the linear least squares for the columns ``M`` (shape
    ``(n, m)``, possibly ``m = 0``), ``r`` is the residual there; ``dM`` (shape
    ``(p, n, m)``) are the columns' derivatives along each of ``p`` parameters
    and ``q`` (shape ``(n, p)``) the direct effect ``dM alpha + df``.  Returns
    ``dr`` (shape ``(n, p)``)::

        dr = (I - M M^+) q - M (M^T M)^-1 dM^T r

    (Golub and Pereyra's derivative, not Kaufman's approximation: it is the
    derivative of the residual the optimiser sees).

    >>> M = np.ones((3, 1)); r = np.zeros(3); q = np.array([[1.0], [2.0], [3.0]])
    >>> projection_derivative(M, r, np.zeros((1, 3, 1)), q)[:, 0].tolist()
    [-1.0, 0.0, 1.0]
    """
    if M.shape[1] == 0:
        return q
    G = np.linalg.inv(M.T @ M)
    proj = M @ (G @ (M.T @ q))
    second = M @ (G @ np.einsum("pnm,n->mp", dM, r))
    return q - proj - second
