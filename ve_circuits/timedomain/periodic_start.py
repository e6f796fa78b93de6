"""The periodic start of a large classically damped model under any periodic input.

The periodic initial state solves ``(I - Phi) x0 = b`` with ``Phi = e^{A T}`` and
``b = x_forced(T)``, the state at ``T`` from rest under the input (the exact march of
one period, :func:`~ve_circuits.timedomain.timeresponse.periodic_response` computes it).
Here the system is solved by GMRES (:func:`scipy.sparse.linalg.gmres`) with the
march's own one-period free response as the matrix-vector product (``Phi v``: the
classical engine's exact step over ``T`` with zero input, ``z -> e^{lam T} z`` in
the banded modes) and the modal inverse ``V diag(1 / (1 - e^{lam T})) W`` as the
preconditioner.

Why GMRES with that preconditioner: without it, GMRES on ``I - Phi`` needs about
``log(tol) / log(rho)`` products, ``rho = max |e^{lam T}|`` (a lightly damped rod string
decays by a few percent per stroke: hundreds of products, each a march); a plain
fixed-point iteration ``x <- Phi x + b`` (running the model period after period) needs
as many.  The march is diagonal in the modes it uses, so the modal inverse makes the
preconditioned operator the identity up to rounding: GMRES converges in one or two
products, and its residual, measured with the march, says how well the state at ``T``
returns to the state at 0.  The number of products is bounded (:data:`MAX_PRODUCTS`);
the tolerance is tied to the march's accuracy (:func:`residual_tolerance`); a model
whose periodic start cannot be found to that accuracy (a nearly undamped mode, whose
``1 / |1 - e^{lam T}|`` amplifies the march's rounding) is refused, with the mode
named, never answered silently wrong.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ve_circuits.budget import check_memory
from ve_circuits.errors import AnalysisError
from ve_circuits.numerics.banded import ClassicalModes, TridiagonalVectors

FloatArray = NDArray[np.float64]

#: Most march products GMRES may use (with the modal preconditioner it needs 1-2).
MAX_PRODUCTS = 8
#: Largest relative error of the periodic start accepted: the march's rounding estimate
#: ``cond * n * eps`` times the largest amplification ``1 / |1 - e^{lam T}|`` of a mode.
MAX_FORWARD_ERROR = 1e-6
#: The residual may exceed the march's own rounding ``cond * n * eps`` by this factor.
_RESIDUAL_FACTOR = 100.0
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class KrylovStart:
    """The periodic start found by GMRES, and how well it holds.

    Attributes
    ----------
    x0 : the plant state at ``t = 0`` of the periodic solution.
    products : march products (``Phi v``) GMRES used.
    residual : ``||b - (I - Phi) x0|| / ||b||`` measured with the march (0 when b = 0).
    tolerance : the residual asked for (:func:`residual_tolerance`).
    amplification : ``max 1 / |1 - e^{lam T}|`` over the modes (the error growth).
    """

    x0: FloatArray
    products: int
    residual: float
    tolerance: float
    amplification: float

    def describe(self) -> str:
        """One line for ``--verbose``."""
        return (f"sparse GMRES on (I - expm(A T)) x0 = x(T), the march as the product "
                f"({self.products} products, residual {self.residual:.1e} <= "
                f"{self.tolerance:.1e}; mode amplification {self.amplification:.3g})")


def residual_tolerance(n: int, cond: float) -> float:
    """Relative residual GMRES must reach: the march's rounding ``cond * n * eps`` (the
    error estimate the engines report), times :data:`_RESIDUAL_FACTOR`, at least 1e-13.

    Examples
    --------
    >>> f"{residual_tolerance(6000, 10.0):.2e}"
    '1.33e-09'
    """
    return max(_RESIDUAL_FACTOR * cond * max(n, 1) * _EPS, 1e-13)


def _slowest(modes: ClassicalModes, T: float) -> str:
    """The mode that decays least over one period, in words."""
    decay = np.abs(np.exp(modes.lam * T))
    i = int(np.argmax(decay))
    lam = complex(modes.lam[i])
    if modes.pair[i]:
        zeta = -lam.real / abs(lam)
        what = (f"the mode at {lam.imag / (2 * np.pi):.4g} Hz (pole {lam.real:.3g}"
                f"{lam.imag:+.3g}j, damping ratio {zeta:.2g})")
    else:
        what = f"the overdamped mode with pole {lam.real:.3g} 1/s"
    return f"{what} keeps {decay[i]:.6f} of its amplitude over the period {T:g} s"


def check_cost(modes: ClassicalModes, n: int) -> None:
    """Bound the memory of the products before any is made: the stiffness eigenvectors
    as one matrix (when blocked) and a few state vectors per GMRES product.

    Raises
    ------
    ResourceError
        The eigenvectors as one matrix would exceed the memory budget.
    """
    Phi = modes._basis[3]
    k = Phi.shape[1]
    vectors = 8.0 * k * k if isinstance(Phi, TridiagonalVectors) else 0.0
    check_memory(vectors + 8.0 * n * (MAX_PRODUCTS + 8), what=f"the periodic start of {n} "
                 f"states by GMRES ({k} x {k} stiffness eigenvectors, {MAX_PRODUCTS} "
                 "Krylov vectors)", advice="use fewer segments")


def krylov_start(modes: ClassicalModes, T: float, b: FloatArray, *, cond: float
                 ) -> KrylovStart:
    """Solve ``(I - e^{A T}) x0 = b`` by preconditioned GMRES with the march's product.

    Parameters
    ----------
    modes : the classical modes of the plant ``A`` (the march's own).
    T : the period [s].
    b : the state at ``T`` from rest under the periodic input (``x_forced(T)``).
    cond : the march's error amplification (``LtiResponse.cond``).

    Returns
    -------
    KrylovStart

    Raises
    ------
    AnalysisError
        A mode decays so little over the period that the start cannot be found to
        :data:`MAX_FORWARD_ERROR` (the mode named), or GMRES does not reach the
        tolerance in :data:`MAX_PRODUCTS` products.
    ResourceError
        As :func:`check_cost`.

    Examples
    --------
    A unit mass on a unit spring with a dashpot 0.2, from ``b`` (states ``v``, ``f``):

    >>> import scipy.linalg as sla
    >>> from ve_circuits.numerics.banded import classical_modes
    >>> A = np.array([[-0.2, -1.0], [1.0, 0.0]])
    >>> modes = classical_modes(A, np.zeros((2, 1)), np.zeros((1, 2)), np.zeros(2))
    >>> start = krylov_start(modes, 2.0, np.array([0.3, -0.1]), cond=modes.cond)
    >>> want = np.linalg.solve(np.eye(2) - sla.expm(2.0 * A), [0.3, -0.1])
    >>> bool(np.allclose(start.x0, want, rtol=1e-13, atol=0))
    True
    """
    n = b.size
    check_cost(modes, n)
    decay = np.exp(modes.lam * T)
    gain = 1.0 / (1.0 - decay)
    amplification = float(np.max(np.abs(gain), initial=1.0))
    tol = residual_tolerance(n, cond)
    rounding = cond * max(n, 1) * _EPS
    if amplification * rounding > MAX_FORWARD_ERROR:
        raise AnalysisError(
            f"the periodic start cannot be found accurately: {_slowest(modes, T)}, so "
            f"(I - expm(A T)) amplifies the march's rounding ({rounding:.1e}) by "
            f"{amplification:.3g}, beyond {MAX_FORWARD_ERROR:g}: add damping to that mode "
            "(a dashpot), or simulate from rest over many periods (simulate --t-end)")
    counted = [0]

    def march(v: FloatArray) -> FloatArray:  # (I - Phi) v, Phi v the free march over T
        counted[0] += 1
        v = np.ravel(v)
        return v - modes.state_of(decay * modes.project_state(v, keep=True), keep=True)

    def inverse(r: FloatArray) -> FloatArray:
        return modes.state_of(gain * modes.project_state(np.ravel(r), keep=True), keep=True)

    scale = float(np.linalg.norm(b))
    if scale == 0.0:
        return KrylovStart(np.zeros(n), 0, 0.0, tol, amplification)
    x0 = inverse(b)
    from scipy.sparse.linalg import LinearOperator, gmres  # used here only (start-up)

    op = LinearOperator((n, n), matvec=march, dtype=float)
    pre = LinearOperator((n, n), matvec=inverse, dtype=float)
    x0, _ = gmres(op, b, x0=x0, M=pre, rtol=0.1 * tol, atol=0.0, restart=MAX_PRODUCTS,
                  maxiter=1)
    residual = float(np.linalg.norm(b - march(x0))) / scale
    products = counted[0]
    if not np.isfinite(residual) or residual > tol:
        raise AnalysisError(
            f"the periodic start did not converge: GMRES left a residual {residual:.1e} of "
            f"x(T) after {products} products (tolerance {tol:.1e}, the march's accuracy); "
            f"the least damped: {_slowest(modes, T)}; add damping, or simulate from rest "
            "over many periods (simulate --t-end)")
    return KrylovStart(x0, products, residual, tol, amplification)
