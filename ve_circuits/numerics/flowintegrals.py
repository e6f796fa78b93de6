"""Exact integrals of quadratic forms along a linear flow: ``int_0^tau x(s)^T Q x(s) ds``.

With ``x' = M x`` each such integral is ``x(0)^T J x(0)`` with

    J(tau) = int_0^tau e^(M^T s) Q e^(M s) ds,

one matrix per form, whatever ``x(0)``.  The event engine
(:mod:`ve_circuits.timedomain.friction`) takes the energy into each viscous friction,
damped stop and dashpot from these over every piece: the power is a product of two
linear functions of the state and the inputs (the inputs' ramp appended as states).
A quadrature rule on the same piece needs panels shorter than the fastest mode's time
constant: a stop with ``d = 1e5`` on 1 kg (``|lam| = 1e5 /s``) wanted ~10^4 panels a
grid step, got its cap of 64, took 34 s and left the balance open by 1e-9 (at
``d = 1e7`` by all of the impact's energy).

How: ``M`` is balanced first (a diagonal similarity in powers of 2, so that a contact's
``k = 1e10`` beside a unit mass does not swamp the small entries), then ``tau`` is
halved ``k`` times until ``||M||_F tau / 2^k <= 1/2``.  There the Taylor series of ``J``
(``T_0 = h Q``, ``T_j = h / (j + 1) (M^T T_(j-1) + T_(j-1) M)``), of ``e^(M h)`` and of
``L = int_0^h e^(M s) ds`` converge factorially (22 terms: the rest below 1e-21);
then ``k`` doublings, ``J(2h) = J(h) + e^(M^T h) J(h) e^(M h)``, ``L(2h) = L(h) +
e^(M h) L(h)``, ``e^(2 M h) = (e^(M h))^2``.  Every term is bounded for a stable ``M``
(unlike Van Loan's block exponential, whose ``e^(-M^T tau)`` overflows for a stiff
mode), and the cost is ``k ~ log2(||M|| tau)`` products, not ``||M|| tau`` evaluations.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["quadratic_integrals"]

_TERMS = 22  # the series' terms (at ||M h||_F <= 1/2 the rest is below 1e-21 of the sum)
_HALVINGS = 1100  # 2^-1100 tau: more than any finite ||M|| tau needs (1e308 ~ 2^1023)


def quadratic_integrals(M: np.ndarray, Q: np.ndarray, tau: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``J[e] = int_0^tau e^(M^T s) Q[e] e^(M s) ds`` for each form ``Q[e]``,
    ``e^(M tau)`` and ``L = int_0^tau e^(M s) ds``.

    Parameters
    ----------
    M : ndarray, shape (N, N)
        The flow ``x' = M x``.
    Q : ndarray, shape (E, N, N)
        The forms (``x^T Q[e] x``; symmetric or not, only their symmetric part counts).
    tau : float
        The span, >= 0.

    Returns
    -------
    J : ndarray, shape (E, N, N)
    E : ndarray, shape (N, N)
    L : ndarray, shape (N, N)

    Raises
    ------
    ValueError
        Shapes that do not match, a negative or non-finite ``tau``, a non-finite ``M``.

    Examples
    --------
    ``x' = -a x``: ``int_0^tau x^2 ds = x0^2 (1 - e^(-2 a tau)) / (2 a)``, also for a stiff
    ``a tau = 10^4`` (a quadrature rule would need thousands of panels):

    >>> J, E, L = quadratic_integrals(np.array([[-1e7]]), np.ones((1, 1, 1)), 1e-3)
    >>> bool(abs(J[0, 0, 0] - (1 - np.exp(-2e4)) / 2e7) < 1e-22)
    True
    >>> bool(abs(L[0, 0] - 1e-7) < 1e-21)  # int_0^tau e^(-a s) ds = (1 - e^(-a tau)) / a
    True

    A ramp ``x = x0 + s v`` (states ``[x, v]``): ``int x^2 = x0^2 tau + x0 v tau^2 +
    v^2 tau^3 / 3``:

    >>> J, _, _ = quadratic_integrals(np.array([[0.0, 1.0], [0.0, 0.0]]),
    ...                               np.array([[[1.0, 0.0], [0.0, 0.0]]]), 2.0)
    >>> x = np.array([3.0, 0.5])
    >>> bool(abs(x @ J[0] @ x - (9 * 2 + 3 * 0.5 * 4 + 0.25 * 8 / 3)) < 1e-14)
    True
    """
    M, Q = np.asarray(M, dtype=float), np.asarray(Q, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or Q.ndim != 3 or Q.shape[1:] != M.shape:
        raise ValueError(f"need M (N, N) and Q (E, N, N), got {M.shape} and {Q.shape}")
    if not (math.isfinite(tau) and tau >= 0):
        raise ValueError(f"the span must be finite and >= 0, got {tau!r}")
    N = M.shape[0]
    if tau == 0 or N == 0:
        return np.zeros(Q.shape), np.eye(N), np.zeros((N, N))
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(Q))):
        raise ValueError("the flow's matrix and the forms must be finite")
    import scipy.linalg as sla  # lazily: the engine's import does not need it

    # x = T x' with B = T^-1 M T balanced: x^T Q x = x'^T (T Q T) x'
    B, (scale, _) = sla.matrix_balance(M, permute=False, separate=True)
    QB = Q * scale[None, :, None] * scale[None, None, :]
    norm = _frobenius(B) * tau
    k = 0 if norm <= 0.5 else min(_HALVINGS, math.ceil(math.log2(norm / 0.5)))
    h = tau / 2.0 ** k
    J, E, L = _series(B, QB, h)
    for _ in range(k):  # over [0, 2h]: [0, h] and [h, 2h], the second from e^(B h) on
        J = J + E.T @ J @ E
        L = L + E @ L
        E = E @ E
    inv = 1.0 / scale
    return (J * inv[None, :, None] * inv[None, None, :], E * scale[:, None] * inv[None, :],
            L * scale[:, None] * inv[None, :])


def _frobenius(M: np.ndarray) -> float:
    """``||M||_F`` without overflow (entries up to 1e308: scaled by the largest)."""
    big = float(np.abs(M).max(initial=0.0))
    return big * float(np.sqrt(np.sum((M / big) ** 2))) if big > 0 else 0.0


def _series(M: np.ndarray, Q: np.ndarray, h: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``J(h)``, ``e^(M h)`` and ``L(h)`` by their Taylor series (``||M h||_F <= 1/2``;
    ``L = h sum (M h)^j / (j + 1)!``)."""
    N = M.shape[0]
    Mh, Mt = M * h, M.T
    T = h * Q
    J = T.copy()
    term = np.eye(N)
    E, L = term.copy(), h * term
    for j in range(1, _TERMS):  # every term: ||T_j|| <= h ||Q|| / (j + 1)!, 1/22! ~ 1e-21
        T = (h / (j + 1)) * (Mt @ T + T @ M)
        term = term @ Mh / j
        J += T
        E += term
        L += (h / (j + 1)) * term
    return J, E, L
