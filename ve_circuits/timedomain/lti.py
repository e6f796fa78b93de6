"""Numeric time-response kernel for continuous-time LTI systems.

The system is ``x' = A x + B u``, ``y = C x + D u + D1 u'`` with real
arrays ``A (n, n)``, ``B (n, m)``, ``C (p, n)``, ``D (p, m)`` and
``D1 (p, m)`` (``n`` may be 0).  Inputs are samples on a strictly
increasing time grid ``t`` and are treated as piecewise linear between
samples (first-order hold, FOH), so piecewise-linear and sampled inputs
are integrated exactly; the only approximation is floating point.

Conventions
-----------
* Arrays are time-major: ``u`` has shape ``(len(t), m)``, the response
  ``x`` has shape ``(len(t), n)`` and ``y`` has shape ``(len(t), p)``
  (as in :func:`scipy.signal.lsim`).  A 1-D ``u`` is accepted when
  ``m == 1``.
* ``u'`` of a piecewise-linear input is piecewise constant.  The value
  used at a grid time ``t[k]`` is the *right-sided* slope, i.e. the slope
  of the interval ``[t[k], t[k+1]]``; at the last sample (no interval to
  its right) the slope of the last interval is used.
  :func:`periodic_steady_state` instead uses the first interval's slope at
  the last sample, which is the right-sided slope of the periodic input.
* A jump of the input cannot be represented on a strictly increasing grid;
  a step applied at ``t[0]`` from rest is represented by ``x0 = 0`` and
  ``u[0] = value`` (the grid starts at ``t = 0+``).  States are continuous
  across such a jump; the Dirac impulse ``D1 * jump * delta(t)`` in ``y``
  is not represented.

Algorithms
----------
The grid steps are grouped into classes of equal length (equal up to the
rounding noise of the time values), and every class is discretised
exactly.  Two engines run the recurrence
``x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1]``:

``"modal"``
    ``A = V diag(lam) V^-1``.  Each mode obeys a scalar recurrence, run at
    C speed with :func:`scipy.signal.lfilter` on uniform grids or a
    bidiagonal LAPACK solve (``?tbtrs``) on non-uniform grids, and the
    step coefficients come from closed forms (``phi`` functions), so
    non-uniform grids cost no more than uniform ones.  It is used only when
    the eigenvector matrix is well conditioned (``cond_1(V) <= 1e5``), which
    bounds the error amplification of the change of basis.  Conjugate
    pairs are run once and the state is rebuilt with one real matrix
    product.
``"dense"``
    Van Loan discretisation (one matrix exponential per step class; the
    eigen form instead when a step is stiff and ``V`` is well conditioned,
    see :func:`discretize_foh`) and a blocked recurrence: the run is cut
    into chunks of ``L`` steps; the zero-state response at every chunk end
    is one product of the chunk inputs with the Krylov blocks ``Ad^i B``;
    the chunk start states are chained with ``Ad^L``; one batched pass of
    ``L`` matrix-matrix products then fills in all states.  This turns
    ``N`` memory-bound matrix-vector products into BLAS-3 work.  It is
    exact for defective ``A`` (e.g. a free mass: a Jordan block at 0).
    Values below ``1e-150`` (states) or ``1e-120`` of the largest entry
    (matrices) are flushed to zero: subnormal floats, common in ``e^{A h}``
    of a long chain, make BLAS ~100x slower.

``"classical"``
    Classically damped second-order networks (rod-string ladders with
    dashpots to the frame in proportion to the masses, or across the springs
    in proportion to the stiffness; any damping the undamped modes
    decouple): ``A = [[A11, A12], [A21, 0]]`` after a permutation, modes from
    the symmetric banded eigenproblem of ``-A12 A21`` (``eigh_tridiagonal``
    for chains), see :mod:`ve_circuits.numerics.banded`.  The outputs are
    computed without the states: on a uniform grid as the free response plus
    the convolution of the input with the exact FOH impulse response (Markov
    parameters as sums of mode powers ``a^(bL + j) = a^j a^(bL)``: one real
    GEMM of the ``L`` heads with the weights scaled by the tails per chunk of
    modes, no ``N x modes`` array; direct summation up to 20,000 samples),
    else mode by mode; memory is ``N * block``.  The states are formed only
    if :attr:`LtiResponse.x` is read.  ``O(n^2 + N n p)`` instead of ``O(n^3 + N n^2)``.  Accepts a
    ``scipy.sparse`` ``A``.

``method="auto"`` tries ``"classical"`` from 32 states (and for a sparse
``A``), then uses ``"modal"`` for small systems (``n <= 256``) or grids with
many step classes, falls back to ``"dense"`` when ``V`` is ill conditioned,
and uses ``"dense"`` otherwise (for large ``n`` a dense eigendecomposition
costs more than a few matrix exponentials).  :attr:`LtiResponse.engine` says
which engine ran and :attr:`LtiResponse.cond` its error amplification.

Cost: the modal engine is ``O(n^3 + n N (m + n))`` for any grid.  The
dense engine and :func:`quadratic_integral` need one matrix exponential
per distinct step length, so they are meant for uniform grids or grids
that are uniform between a few breakpoints (see
:func:`ve_circuits.timedomain.waveforms.time_grid`); an arbitrary grid with ``N``
distinct steps costs ``N`` exponentials (batched for ``n + 2m <= 32``:
~10-20 us each, e.g. 1e5 random steps of a 3-state system take ~1 s in the
dense engine and ~2 s in :func:`quadratic_integral`; the modal engine
takes ~0.07 s).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ve_circuits._lazy import issparse, lazy_module
from ve_circuits.budget import check_memory
from ve_circuits.numerics.banded import ClassicalModes, classical_modes
from ve_circuits.numerics.kernels import (
    BLOCK_ELEMENTS,
    LFILTER_MIN,
    MODAL_MAX_STATES,
    PADE13_THETA,
    FohMatrices,
    eigen_form,
    foh_step,
    modal_factors,
    modal_recurrence,
    periodic_modal_start,
    phi12,
    step_classes,
)

__all__ = [
    "FohMatrices",
    "LtiResponse",
    "bilinear_weight",
    "discretize_foh",
    "input_slopes",
    "periodic_steady_state",
    "quadratic_integral",
    "simulate_lti",
]

sla = lazy_module("scipy.linalg")  # loaded when used (start-up: tests/cli/test_startup.py)
sps = lazy_module("scipy.sparse")

FloatArray = NDArray[np.float64]
Method = Literal["auto", "modal", "dense", "classical"]

# Eigenvector matrices worse conditioned than this use the dense engine:
# the modal change of basis amplifies rounding errors by about cond(V).
MODAL_COND_LIMIT = 1e5
# Elements per block of modes, and the uniform-run size from which lfilter is worth
# importing scipy.signal: the kernels' own (monkeypatch _LFILTER_MIN to steer lti's runs).
_BLOCK_ELEMENTS = BLOCK_ELEMENTS
_LFILTER_MIN = LFILTER_MIN
# Flush-to-zero in the dense engine.  expm of a sparse (e.g. chain) A has
# entries decaying super-exponentially away from the diagonal; products of
# such entries with small states are subnormal floats, which make BLAS
# ~100x slower.  Matrix entries below 1e-120 * max|entry| and state values
# below 1e-150 (far below any physical quantity in any unit system) are set
# to zero, so all products stay above ~1e-270 and never go subnormal.
_MATRIX_FLUSH = 1e-120
_STATE_FLUSH = 1e-150


def _flush(a: FloatArray, threshold: float = _STATE_FLUSH) -> FloatArray:
    """Set entries with ``|a| < threshold`` to zero, in place; return ``a``."""
    a[np.abs(a) < threshold] = 0.0
    return a


def _flush_matrix(a: FloatArray) -> FloatArray:
    """Flush entries below ``_MATRIX_FLUSH`` times the largest magnitude."""
    return _flush(a, _MATRIX_FLUSH * float(np.max(np.abs(a), initial=0.0)))


@dataclass(frozen=True, eq=False)
class LtiResponse:
    """Sampled response of an LTI system.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time grid.
    x : ndarray, shape (N, n)
        State at the grid times.  The ``"classical"`` engine computes the
        outputs without the states; it forms ``x`` on first access (``N n``
        memory, ``N n^2`` work), so read :attr:`x_final` or ``y`` when they
        are enough.
    y : ndarray, shape (N, p)
        Output at the grid times (``u'`` taken as documented in the module).
    engine : str
        The engine that ran: ``"modal"``, ``"dense"``, ``"classical"`` or
        ``"none"`` (no states).
    cond : float
        Error amplification of the engine's change of basis (1 for the dense
        engine): results are accurate to about ``cond * n * eps`` relative.
    """

    t: FloatArray
    _x: FloatArray | Callable[[], FloatArray]
    y: FloatArray
    engine: str = "dense"
    cond: float = 1.0
    _final: Callable[[], FloatArray] | None = None

    @property
    def x(self) -> FloatArray:
        """The states at the grid times, shape (N, n) (formed on first access)."""
        if callable(self._x):
            object.__setattr__(self, "_x", self._x())
        return self._x  # type: ignore[return-value]

    @property
    def x_final(self) -> FloatArray:
        """The state at ``t[-1]``, shape (n,), without forming :attr:`x`."""
        if self._final is not None and callable(self._x):
            return self._final()
        return self.x[-1]

    def states_thunk(self) -> FloatArray | Callable[[], FloatArray]:
        """``x`` if already formed, else a zero-argument callable that forms it."""
        return self._x if not callable(self._x) else (lambda: self.x)


# ---------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------


def _matrix(name: str, value: ArrayLike, shape: tuple[int | None, int | None]) -> FloatArray:
    """Return ``value`` as a finite 2-D float array with the given shape."""
    if issparse(value):  # B, C, D of a sparse model: states x inputs, outputs x states
        value = value.toarray()
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real numeric array, got {type(value).__name__}") from exc
    if arr.ndim != 2:
        raise ValueError(
            f"{name} must be 2-D with shape {_fmt_shape(shape)}, got shape {arr.shape}"
        )
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise ValueError(f"{name} must have shape {_fmt_shape(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _fmt_shape(shape: tuple[int | None, int | None]) -> str:
    return "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"


def _system(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike | None = None,
    D: ArrayLike | None = None,
    D1: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate the system matrices; missing C/D/D1 become empty/zero.

    ``A`` may be a scipy.sparse matrix (kept sparse, as CSR).
    """
    if issparse(A):
        A_ = sps.csr_matrix(A, dtype=float)
        if A_.ndim != 2 or not np.all(np.isfinite(A_.data)):
            raise ValueError("A contains NaN or inf")
    else:
        A_ = _matrix("A", A, (None, None))
    n = A_.shape[0]
    if A_.shape[1] != n:
        raise ValueError(f"A must be square, got shape {A_.shape}")
    B_ = _matrix("B", B, (n, None))
    m = B_.shape[1]
    C_ = np.zeros((0, n)) if C is None else _matrix("C", C, (None, n))
    p = C_.shape[0]
    D_ = np.zeros((p, m)) if D is None else _matrix("D", D, (p, m))
    D1_ = np.zeros((p, m)) if D1 is None else _matrix("D1", D1, (p, m))
    return A_, B_, C_, D_, D1_


def _time_grid(t: ArrayLike, *, min_len: int = 1) -> FloatArray:
    """Validate a strictly increasing, finite 1-D time grid."""
    t_ = np.asarray(t, dtype=float)
    if t_.ndim != 1:
        raise ValueError(f"t must be 1-D, got shape {t_.shape}")
    if t_.size < min_len:
        raise ValueError(f"t must have at least {min_len} samples, got {t_.size}")
    if not np.all(np.isfinite(t_)):
        k = int(np.flatnonzero(~np.isfinite(t_))[0])
        raise ValueError(f"t contains NaN or inf at index {k}")
    dt = np.diff(t_)
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0])
        raise ValueError(
            f"t must be strictly increasing; t[{k}] = {float(t_[k])!r} >= "
            f"t[{k + 1}] = {float(t_[k + 1])!r}"
        )
    return t_


def _input(u: ArrayLike, n_samples: int, m: int) -> FloatArray:
    """Validate input samples; return shape (n_samples, m)."""
    u_ = np.asarray(u, dtype=float)
    if u_.ndim == 1 and m == 1:
        u_ = u_[:, None]
    if u_.ndim == 0 and m == 0:
        u_ = np.zeros((n_samples, 0))
    if u_.shape != (n_samples, m):
        raise ValueError(f"u must have shape (len(t), m) = ({n_samples}, {m}), got {u_.shape}")
    bad = ~np.isfinite(u_)
    if np.any(bad):
        k, j = np.argwhere(bad)[0]
        raise ValueError(
            f"u contains NaN or inf at sample {k}, input {j} (value {float(u_[k, j])!r})"
        )
    return u_


def _initial_state(x0: ArrayLike | None, n: int) -> FloatArray:
    if x0 is None:
        return np.zeros(n)
    x0_ = np.asarray(x0, dtype=float)
    if x0_.shape != (n,):
        raise ValueError(f"x0 must have shape ({n},), got {x0_.shape}")
    if not np.all(np.isfinite(x0_)):
        raise ValueError("x0 contains NaN or inf")
    return x0_


# ---------------------------------------------------------------------------
# discretisation
# ---------------------------------------------------------------------------


def discretize_foh(A: ArrayLike, B: ArrayLike, dt: float) -> FohMatrices:
    """Exact first-order-hold discretisation (Van Loan block exponential).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    dt : float
        Step length, > 0.

    Returns
    -------
    FohMatrices
        ``(Ad, B0, B1)`` with ``x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1]``.

    Notes
    -----
    ``expm(dt * [[A, B, 0], [0, 0, I/dt], [0, 0, 0]])`` (written in
    normalised time) gives ``[[Ad, G1, G2], ...]`` with
    ``G1 = int_0^dt e^{A s} ds B`` and ``G2`` the ramp integral; then
    ``B0 = G1 - G2`` and ``B1 = G2``.  For stiff steps (``|A dt|_1 >> 1``)
    scipy's ``expm`` needs ``s`` squarings and loses about ``2^s`` ulps;
    then, if ``A`` is diagonalisable with ``cond(V) < 2^s`` (and
    ``n <= 256``), the same matrices are formed from the eigen
    decomposition, ``V diag(e^{lam dt}, dt phi_1, dt phi_2) V^-1``, which is
    accurate to ``cond(V)`` ulps.

    Examples
    --------
    >>> Ad, B0, B1 = discretize_foh([[-1.0]], [[1.0]], 0.5)
    >>> bool(np.isclose(Ad[0, 0], np.exp(-0.5)))
    True
    >>> bool(np.isclose(B0[0, 0] + B1[0, 0], 1 - np.exp(-0.5)))
    True
    """
    A_, B_, *_ = _system(A, B)
    h = float(dt)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"dt must be a finite positive number, got {dt!r}")
    return foh_step(A_, B_, h, modal_factors(A_, h))


# Pade coefficients and 1-norm bounds of Higham (2005), "The scaling and
# squaring method for the matrix exponential revisited", for the batch.
_PADE = {
    3: (1.495585217958292e-2, (120.0, 60.0, 12.0, 1.0)),
    5: (2.539398330063230e-1, (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0)),
    7: (
        9.504178996162932e-1,
        (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0),
    ),
    9: (
        2.097847961257068,
        (
            17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
            2162160.0, 110880.0, 3960.0, 90.0, 1.0,
        ),
    ),
    13: (
        PADE13_THETA,
        (
            64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
            1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
            33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0,
        ),
    ),
}  # fmt: skip
# Below this size, exponentials of many matrices are done as one vectorised
# batch (scipy's expm costs ~0.1 ms of overhead per call for tiny matrices).
_BATCH_EXPM_MAX = 32


def _pade_uv(X: FloatArray, degree: int) -> tuple[FloatArray, FloatArray]:
    """Odd and even parts ``U``, ``V`` of the diagonal Pade approximant."""
    b = _PADE[degree][1]
    eye = np.eye(X.shape[-1])
    X2 = X @ X
    if degree == 13:
        X4 = X2 @ X2
        X6 = X4 @ X2
        U = X @ (X6 @ (b[13] * X6 + b[11] * X4 + b[9] * X2) + b[7] * X6 + b[5] * X4
                 + b[3] * X2 + b[1] * eye)  # fmt: skip
        V = (X6 @ (b[12] * X6 + b[10] * X4 + b[8] * X2) + b[6] * X6 + b[4] * X4
             + b[2] * X2 + b[0] * eye)  # fmt: skip
        return U, V
    powers = [eye, X2]
    for _ in range(2, degree // 2 + 1):
        powers.append(powers[-1] @ X2)
    U = X @ sum(b[2 * i + 1] * P for i, P in enumerate(powers))
    V = sum(b[2 * i] * P for i, P in enumerate(powers))
    return U, V


def _expm_batch(Z: FloatArray) -> FloatArray:
    """``expm`` of a stack ``(k, r, r)`` by scaling and squaring (Higham 2005).

    The Pade degree (3..13) and the number of squarings are chosen per
    matrix from its 1-norm; matrices sharing both are processed together
    with stacked matmul/solve, so the cost per small matrix is microseconds.
    """
    out = np.empty_like(Z)
    if Z.shape[0] == 0:
        return out
    norms = np.abs(Z).sum(axis=1).max(axis=1)
    degree = np.full(norms.shape, 13)
    for d in (9, 7, 5, 3):
        degree[norms <= _PADE[d][0]] = d
    with np.errstate(divide="ignore"):
        sq = np.ceil(np.log2(norms / PADE13_THETA))
    sq = np.where(np.isfinite(sq) & (degree == 13), np.maximum(sq, 0), 0).astype(int)
    for d, j in set(zip(degree.tolist(), sq.tolist(), strict=True)):
        idx = np.flatnonzero((degree == d) & (sq == j))
        U, V = _pade_uv(Z[idx] / 2.0**j, d)
        R = np.linalg.solve(V - U, V + U)
        for _ in range(j):
            R = R @ R
        out[idx] = R
    return out


def _foh_many(
    A: FloatArray,
    B: FloatArray,
    hs: FloatArray,
    modal: tuple[NDArray, NDArray, NDArray] | None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`~ve_circuits.numerics.kernels.foh_step` for several steps; stacks ``(Ad, B0, B1)``.

    Small systems are batched; stiff steps use the eigen form if ``modal``.
    """
    n, m = B.shape
    r = n + 2 * m
    Ads = np.empty((hs.size, n, n))
    B0s = np.empty((hs.size, n, m))
    B1s = np.empty((hs.size, n, m))
    stiff = np.linalg.norm(A, 1) * hs > PADE13_THETA
    use_modal = stiff if modal is not None else np.zeros(hs.size, dtype=bool)
    batch = r <= _BATCH_EXPM_MAX and hs.size > 1
    for i in np.flatnonzero(use_modal | (not batch)):
        Ads[i], B0s[i], B1s[i] = foh_step(A, B, float(hs[i]), modal)
    rest = np.flatnonzero(~use_modal) if batch else np.zeros(0, dtype=np.intp)
    if rest.size:
        M = np.zeros((rest.size, r, r))
        M[:, :n, :n] = A[None] * hs[rest, None, None]
        M[:, :n, n : n + m] = B[None] * hs[rest, None, None]
        M[:, n : n + m, n + m :] = np.eye(m)
        E = _expm_batch(M)
        Ads[rest] = E[:, :n, :n]
        B1s[rest] = E[:, :n, n + m :]
        B0s[rest] = E[:, :n, n : n + m] - B1s[rest]
    return Ads, B0s, B1s


def input_slopes(t: ArrayLike, u: ArrayLike, *, periodic: bool = False) -> FloatArray:
    """Right-sided slopes ``u'`` of the piecewise-linear input at grid times.

    Parameters
    ----------
    t : array_like, shape (N,)
    u : array_like, shape (N, m) or (N,)
    periodic : bool, keyword-only
        If True the slope at the last sample is the first interval's slope
        (the input repeats); otherwise it is the last interval's slope.

    Returns
    -------
    ndarray, same shape as ``u``
        ``du[k] = (u[k+1] - u[k]) / (t[k+1] - t[k])``; zeros when ``N == 1``.  A short
        interval's difference quotient carries the samples' rounding over its length
        (``~eps |u| / h``: at ``h = 1e-9`` s the eighth digit): where a neighbouring
        interval's slope agrees with it within that rounding and is known more
        precisely, the neighbour's is taken (the input is one line there, as far as
        the samples can tell; :func:`_sharper_slopes`).

    Examples
    --------
    >>> input_slopes([0.0, 1.0, 3.0], [0.0, 2.0, 2.0]).tolist()
    [2.0, 0.0, 0.0]

    A line sampled 1e-9 s after its start: the first interval's quotient alone is
    ``-7.692307684e+00``; the line's slope is ``-1 / 0.13``:

    >>> t = [0.0, 1e-9, 0.13]
    >>> print(f"{input_slopes(t, [1.0, 1.0 - 1e-9 / 0.13, 0.0])[0]:.15f}")
    -7.692307692307693
    """
    t_ = _time_grid(t)
    u_ = np.asarray(u, dtype=float)
    squeeze = u_.ndim == 1
    u2 = _input(u_[:, None] if squeeze else u_, t_.size, 1 if squeeze else u_.shape[-1])
    du = np.zeros_like(u2)
    if t_.size > 1:
        du[:-1] = _sharper_slopes(t_, u2)
        du[-1] = du[0] if periodic else du[-2]
    return du[:, 0] if squeeze else du


def _sharper_slopes(t: FloatArray, u: FloatArray) -> FloatArray:
    """Each interval's slope, an imprecise one replaced by a consistent, sharper neighbour's.

    ``r_k = 4 eps (|u_k| + |u_(k+1)|) / h_k`` bounds interval ``k``'s rounding; a
    neighbour ``j`` whose slope is within ``r_k + r_j`` of it and whose ``r_j`` is
    under a hundredth of ``r_k`` gives its slope instead (the sharper of the two
    neighbours when both qualify).  The neighbours' own slopes are never changed, so
    a kink between two well-resolved intervals is kept whatever lies between them.
    """
    h = np.diff(t)[:, None]
    q = np.diff(u, axis=0) / h
    if q.shape[0] < 2:
        return q
    r = 4 * np.finfo(float).eps * (np.abs(u[:-1]) + np.abs(u[1:])) / h
    out = q.copy()
    best = np.full(q.shape, np.inf)
    for step in (1, -1):  # the right neighbour, then the left
        me = slice(0, -1) if step == 1 else slice(1, None)
        other = slice(1, None) if step == 1 else slice(0, -1)
        ok = (np.abs(q[me] - q[other]) <= r[me] + r[other]) & (r[other] < 0.01 * r[me]) \
            & (r[other] < best[me])
        out[me] = np.where(ok, q[other], out[me])
        best[me] = np.where(ok, r[other], best[me])
    return out


# ---------------------------------------------------------------------------
# simulation
# ---------------------------------------------------------------------------


def simulate_lti(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike,
    t: ArrayLike,
    u: ArrayLike,
    *,
    x0: ArrayLike | None = None,
    D1: ArrayLike | None = None,
    method: Method = "auto",
) -> LtiResponse:
    """Exact response of ``x' = Ax + Bu, y = Cx + Du + D1 u'`` to a PWL input.

    Parameters
    ----------
    A, B, C, D : array_like
        Shapes (n, n), (n, m), (p, n), (p, m); ``n`` may be 0.
    t : array_like, shape (N,)
        Strictly increasing sample times, uniform or not.
    u : array_like, shape (N, m)
        Input samples, linear between samples.  1-D allowed if ``m == 1``.
    x0 : array_like, shape (n,), optional, keyword-only
        State at ``t[0]`` (default zero: at rest).
    D1 : array_like, shape (p, m), optional, keyword-only
        Coefficient of ``u'`` (right-sided slope, see module notes).
    method : {"auto", "modal", "dense", "classical"}, keyword-only
        Engine (see module notes).  ``"modal"`` raises ValueError if the
        eigenvector matrix is ill conditioned, ``"classical"`` if ``A`` lacks
        the classically damped structure.

    Returns
    -------
    LtiResponse

    Examples
    --------
    First-order lag ``x' = -x + u`` with a unit step from rest:

    >>> t = np.linspace(0.0, 2.0, 5)
    >>> r = simulate_lti([[-1.0]], [[1.0]], [[1.0]], [[0.0]], t, np.ones(5))
    >>> bool(np.allclose(r.y[:, 0], 1 - np.exp(-t), rtol=1e-12, atol=0))
    True
    """
    A_, B_, C_, D_, D1_ = _system(A, B, C, D, D1)
    t_ = _time_grid(t)
    u_ = _input(u, t_.size, B_.shape[1])
    x0_ = _initial_state(x0, A_.shape[0])
    return _exact_start(_respond(A_, B_, C_, D_, D1_, t_, u_, x0_, method, periodic=False),
                        C_, D_, D1_, u_, x0_)


def _exact_start(r: LtiResponse, C: FloatArray, D: FloatArray, D1: FloatArray, u: FloatArray,
                 x0: FloatArray) -> LtiResponse:
    """The first sample as given, not as the engine's change of basis returns it.

    A modal engine gives ``x(t0) = V (V^-1 x0)``, within ``cond * eps`` of ``x0``: an
    output that starts at rest would read 1e-18 instead of 0.  At ``t0`` the state is
    ``x0`` by definition, so ``x[0] = x0`` and ``y[0] = C x0 + D u0 + D1 u0'`` exactly.
    """
    if r.t.size < 2 or r.engine in ("none", "dense"):
        return r
    y = r.y.copy()
    y[0] = C @ x0 + D @ u[0]
    if np.any(D1):  # u0' as every other sample's (input_slopes: the sharper neighbour)
        y[0] += D1 @ _sharper_slopes(r.t[:3], u[:3])[0]
    states = r.states_thunk()

    def exact_states(states=states) -> FloatArray:
        x = states() if callable(states) else states.copy()
        x[0] = x0
        return x

    return LtiResponse(r.t, exact_states if callable(states) else exact_states(), y, r.engine,
                       r.cond, r._final)


def _respond(
    A: FloatArray | sps.spmatrix,
    B: FloatArray,
    C: FloatArray,
    D: FloatArray,
    D1: FloatArray,
    t: FloatArray,
    u: FloatArray,
    x0: FloatArray,
    method: Method,
    *,
    periodic: bool,
) -> LtiResponse:
    """Choose the engine, run it, return the response (``periodic``: steady state)."""
    if method not in _METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, _METHODS))}, got {method!r}")
    n = A.shape[0]
    if n > 0 and t.size > 1 and (method == "classical" or (
            method == "auto" and (n >= _CLASSICAL_MIN_STATES or issparse(A)))):
        modes = classical_modes(A, B, C, x0)
        if modes is not None and modes.cond <= MODAL_COND_LIMIT:
            return classical_response(modes, A, B, C, D, D1, t, u, x0, periodic=periodic)
        exo = None if periodic else _exo_response(A, B, C, D, D1, t, u, x0)
        if exo is not None:
            return exo
        if method == "classical":
            raise ValueError(
                "classical method needs a classically damped second-order structure "
                "(A = [[A11, A12], [A21, 0]] with symmetrisable -A12 A21 and damping "
                "decoupled by its modes, no mode near critical damping)"
            )
    A = _dense(A, t.size)
    if periodic:
        x, (engine, cond) = _periodic_states(A, B, t, u, method)
    else:
        x, (engine, cond) = _states_engine(A, B, t, u, x0, method)
    y = _outputs(C, D, D1, x, t, u, periodic=periodic)
    return LtiResponse(t, x, y, engine, cond)


_METHODS = ("auto", "modal", "dense", "classical")
# From this many states "auto" tries the classical engine first (its structure
# check costs ~1 ms; a dense eigendecomposition of 32 states about as much).
_CLASSICAL_MIN_STATES = 32
# The dense and modal engines' peak memory, in n x n matrices of doubles at one step length,
# measured with tracemalloc on free chains of 399 to 799 states (10.1): the state matrix,
# Van Loan's block and expm's Pade terms and squarings, the step matrices and the flush
# temporaries (the eigenvectors and their inverse, complex, for the modal engine).  Each
# further step length adds its step matrix; the N x n states and outputs come on top.
_DENSE_PEAK = 11


def dense_engine_bytes(n: int, samples: int, step_lengths: int = 1) -> float:
    """Bytes the dense (or modal) engine holds at its peak on ``n`` states.

    >>> round(dense_engine_bytes(6001, 11) / 2**30, 2)  # a 6,001-state free chain: > 2 GiB
    2.95
    """
    return 8.0 * ((_DENSE_PEAK + step_lengths - 1) * n * n + 2.0 * samples * n)


def check_dense_memory(n: int, samples: int, step_lengths: int = 1) -> None:
    """Refuse the dense engine before it allocates when :func:`dense_engine_bytes` is over
    the memory budget (:func:`~ve_circuits.budget.check_memory`)."""
    check_memory(dense_engine_bytes(n, samples, step_lengths), what=(
        f"the dense time engine on {n} states (the state matrix lacks the classically damped "
        f"structure of the sparse engine; {_DENSE_PEAK + step_lengths - 1} dense {n} x {n} "
        f"matrices: A, its exponential and Pade terms, the step matrices; and the states at "
        f"{samples} times)"),
        advice="use a smaller model, or classical damping (dashpots to the frame in "
        "proportion to the masses, or across the springs in proportion to them)")


def _dense(A: FloatArray | sps.spmatrix, samples: int) -> FloatArray:
    """``A`` as a dense array, priced first for the whole dense engine (one step length)."""
    check_dense_memory(A.shape[0], samples)
    if not issparse(A):
        return A  # type: ignore[return-value]
    return A.toarray()


def classical_response(
    modes: ClassicalModes,
    A: FloatArray | sps.spmatrix,
    B: FloatArray,
    C: FloatArray,
    D: FloatArray,
    D1: FloatArray,
    t: FloatArray,
    u: FloatArray,
    x0: FloatArray,
    *,
    periodic: bool,
) -> LtiResponse:
    """Outputs from the modes of :func:`~ve_circuits.numerics.banded.classical_modes`.

    The modal trajectories are run in blocks of modes and projected on the
    outputs at once (``N * block`` memory); the states are formed only if
    :attr:`LtiResponse.x` is read (by re-running the modes on the state basis).
    """
    reps, key = step_classes(t)
    weight = np.where(modes.pair, 2.0, 1.0)
    CV = modes.CV * weight[None, :]
    z0 = modes.Wx0
    if periodic:
        z0 = periodic_modal_start(modes.lam, modes.WB, t, u)
    yx, z_end = _modal_project(modes.lam, modes.WB, z0, CV, u, reps, key)  # z_end: a thunk
    y = yx + u @ D.T
    if np.any(D1):
        y += input_slopes(t, u, periodic=periodic) @ D1.T

    n, r = A.shape[0], modes.lam.size

    def states() -> FloatArray:
        check_memory(16.0 * n * r + 8.0 * n * t.size, what=f"the {n} states at {t.size} "
                     "times (and the modal basis)", advice="ask for outputs instead of states")
        V = modes.state_basis() * weight[None, :]
        return _modal_project(modes.lam, modes.WB, z0, V, u, reps, key)[0]

    def final() -> FloatArray:
        return modes.state_of(z_end())  # no n x r basis: products with the eigenvectors

    return LtiResponse(t, states, y, "classical", modes.cond, final)


# Largest autonomous trailing block (a source's own generator, e.g. the 2 states
# of a sine) split off before the classical engine.
_EXO_MAX = 16


def _exo_response(A, B, C, D, D1, t, u, x0) -> LtiResponse | None:
    """Classical engine for a plant driven by its sources' own linear generators.

    ``A = [[Ap, Apw], [0, Aw]]`` with ``B = [Bp; 0]``: the trailing ``w``
    states (at most 16) evolve on their own, ``w(t) = e^{Aw (t - t0)} w0``
    (e.g. the exosystem of a sine source).  With ``Aw = Q diag(mu) Q^-1`` the
    plant's modes get the exact particular solution
    ``z_i = sum_j gamma_ij e^{mu_j t} / (mu_j - lam_i)`` and a shifted free
    response; None when the plant lacks the classical structure, ``Aw`` is
    not safely diagonalisable, or a mode resonates with a generator.
    """
    n = A.shape[0]
    sparse = issparse(A)
    if sparse:
        A = sps.csr_matrix(A)

    def zero(block) -> bool:
        return block.count_nonzero() == 0 if sparse else not np.any(block)

    n_p = next((k for k in range(n - 1, max(n - _EXO_MAX, 1) - 1, -1)
                if zero(A[k:, :k]) and not np.any(B[k:])), None)
    if n_p is None or n_p < 2:
        return None
    Aw, Apw, w0 = A[n_p:, n_p:], A[:n_p, n_p:], x0[n_p:]
    if sparse:  # the generators' blocks are small (at most 16 columns)
        Aw, Apw = Aw.toarray(), Apw.toarray()
    eigen = eigen_form(Aw)
    if eigen is None or eigen[3] > MODAL_COND_LIMIT:
        return None
    mu, Q, Qi, _ = eigen
    m = B.shape[1]
    modes = classical_modes(A[:n_p, :n_p], np.hstack((B[:n_p], Apw)), C[:, :n_p], x0[:n_p])
    if modes is None or modes.cond > MODAL_COND_LIMIT:
        return None
    lam = modes.lam
    gap = mu[None, :] - lam[:, None]
    if np.any(np.abs(gap) <= 1e-8 * np.maximum(np.abs(lam), 1.0)[:, None]):
        return None  # resonance: the particular solution is secular
    Pm = (modes.WB[:, m:] @ Q) * (Qi @ w0)[None, :] / gap  # (modes, generators)
    reps, key = step_classes(t)
    weight = np.where(modes.pair, 2.0, 1.0)
    z0 = modes.Wx0 - Pm.sum(axis=1)
    E = np.exp(np.outer(t - t[0], mu))  # (N, generators)
    w = (E * (Qi @ w0)[None, :]) @ Q.T  # w(t), (N, n - n_p)
    yp, z_end = _modal_project(lam, modes.WB[:, :m], z0, modes.CV * weight[None, :], u, reps,
                               key)
    y = yp + (E @ (Pm.T @ (modes.CV * weight[None, :]).T)).real + w.real @ C[:, n_p:].T
    y += u @ D.T
    if np.any(D1):
        y += input_slopes(t, u, periodic=False) @ D1.T

    def states() -> FloatArray:
        check_memory(16.0 * n * lam.size + 8.0 * n * t.size, what=f"the {n} states at "
                     f"{t.size} times (and the modal basis)",
                     advice="ask for outputs instead of states")
        V = modes.state_basis() * weight[None, :]
        xp, _ = _modal_project(lam, modes.WB[:, :m], z0, V, u, reps, key)
        xp += (E @ (Pm.T @ V.T)).real
        return np.hstack((xp, w.real))

    def final() -> FloatArray:  # the plant's modes at t[-1] with their particular part
        return np.concatenate((modes.state_of(z_end() + Pm @ E[-1]), w[-1].real))

    return LtiResponse(t, states, y, "classical", modes.cond * eigen[3], final)


def _modal_project(
    lam: NDArray,
    WB: NDArray,
    z0: NDArray,
    CV: NDArray,
    u: FloatArray,
    reps: FloatArray,
    key: NDArray[np.intp] | None,
) -> tuple[FloatArray, Callable[[], NDArray]]:
    """``Re(CV z(t))`` for the complex scalar modes ``z``, and a function giving the final
    modes ``z[-1]`` (formed when called: a run of one segment never needs them).

    On a uniform grid with few outputs the response is the free response
    plus the convolution of the input with the exact discrete impulse
    response (the FOH Markov parameters ``sum_i CV_i a_i^l c_i b_i``), formed
    from blocks of mode powers by matrix products; otherwise the modes are
    run one by one (:func:`~ve_circuits.numerics.kernels.modal_recurrence`).  Memory is
    ``N * block`` either way.
    """
    N, m = u.shape
    p = CV.shape[0]
    if key is None and N > 2 and p * m <= _CONV_MAX_CHANNELS and lam.size > 64:
        return _modal_convolve(lam, WB, z0, CV, u, float(reps[0]))
    out = np.zeros((N, p))
    z_end = np.empty(lam.size, dtype=complex)
    nb = max(1, _BLOCK_ELEMENTS // (2 * N))
    for s in range(0, lam.size, nb):
        sl = slice(s, s + nb)
        z = modal_recurrence(lam[sl], WB[sl], z0[sl], u, reps, key,
                             lfilter_min=_LFILTER_MIN)
        z_end[sl] = z[-1]
        _flush(z.real)
        out += (z @ CV[:, sl].T).real
    return out, lambda: z_end


# The convolution form is used up to this many output-input channels p * m.
_CONV_MAX_CHANNELS = 8
# Direct (exactly summed) convolution up to this many samples, FFT beyond.
_DIRECT_CONV_MAX = 20_000
# Each factor of a blocked mode power below this is zero, so their products never go
# subnormal (which slows BLAS ~100x); a term dropped is below 1e-75 of its mode's weight.
_POWER_FLUSH = 1e-75


def _power_blocks(lam: NDArray, h: float, N: int, L: int) -> tuple[FloatArray, NDArray]:
    """Factors of the mode powers ``a_i^l = a_i^j A_i^b`` (``a = e^{lam h}``, ``l = b L + j``):
    ``head[j] = a^j`` for ``j < L`` (by products) and
    ``tail[b] = e^{lam h b L}`` (exact) for ``b < ceil(N / L)``, each factor below
    :data:`_POWER_FLUSH` set to zero.  Returns ``([Re head, Im head], tail)``, shapes
    (L, 2 modes), real and contiguous for BLAS, and (blocks, modes)."""
    a = np.exp(lam * h)
    head = np.empty((L, lam.size), dtype=complex)
    head[0] = 1.0
    for j in range(1, L):
        np.multiply(head[j - 1], a, out=head[j])
    tail = np.exp(np.outer(h * L * np.arange(-(-N // L)), lam))
    for f in (head, tail):
        f[np.abs(f) < _POWER_FLUSH] = 0.0
    return np.concatenate((head.real, head.imag), axis=1), tail


# Side of the tiles of :func:`_tiled_matmul`: OpenBLAS runs a product of at most
# 64^3 multiply-adds on one thread, larger ones on every core -- which on a loaded
# machine spent 2-6x the CPU time (and more wall time) waiting for the other threads.
_TILE = 64


def _tiled_matmul(A: FloatArray, B: FloatArray) -> FloatArray:
    """``A @ B`` as products of ``_TILE x _TILE`` tiles (a stack of them per BLAS call).

    >>> A, B = np.arange(12.0).reshape(3, 4), np.arange(8.0).reshape(4, 2)
    >>> bool(np.array_equal(_tiled_matmul(A, B), A @ B))
    True
    """
    (M, K), N, T = A.shape, B.shape[1], _TILE
    m, k, n = -(-M // T), -(-K // T), -(-N // T)
    Ap = np.zeros((m * T, k * T))
    Ap[:M, :K] = A
    Bp = np.zeros((k * T, n * T))
    Bp[:K, :N] = B
    At = Ap.reshape(m, T, k, T)[:, None]  # At[i, 0, :, t]: tile (i, t) of A
    Bt = Bp.reshape(k, T, n, T).transpose(0, 2, 1, 3)  # Bt[t, j]: tile (t, j) of B
    out = np.zeros((m, n, T, T))
    part = np.empty_like(out)
    for t in range(k):
        np.matmul(At[:, :, :, t], Bt[t][None], out=part)
        out += part
    return out.transpose(0, 2, 1, 3).reshape(m * T, n * T)[:M, :N]


def _power_sums(head: FloatArray, tail: NDArray, G: NDArray, N: int) -> FloatArray:
    """``Re sum_i a_i^l G[i, c]`` for ``l < N`` from :func:`_power_blocks`, shape (N, c).

    The tails scale the weights (``W[i, b, c] = tail[b, i] G[i, c]``) and one real matrix
    product ``[Re head, Im head] @ [Re W; -Im W]`` gives every block of ``L`` samples at
    once: ``N * modes * c`` products without an ``N x modes`` array of powers.

    >>> lam, G = np.array([-0.1 + 2j, -1.0 + 0j]), np.array([[1.0 + 0.5j], [2.0 + 0j]])
    >>> direct = (np.exp(np.outer(np.arange(7) * 0.1, lam)) @ G).real
    >>> sums = _power_sums(*_power_blocks(lam, 0.1, 7, 3), G, 7)
    >>> bool(np.allclose(sums, direct, rtol=0, atol=1e-14))
    True
    """
    L, (nb, k), c = head.shape[0], tail.shape, G.shape[1]
    W = (tail.T[:, :, None] * G[:, None, :]).reshape(k, nb * c)
    Wc = np.empty((2 * k, nb * c))
    Wc[:k] = W.real
    np.negative(W.imag, out=Wc[k:])
    del W
    R = _tiled_matmul(head, Wc)  # (L, blocks * c)
    return R.reshape(L, nb, c).transpose(1, 0, 2).reshape(nb * L, c)[:N]


def _power_contract(head: FloatArray, tail: NDArray, X: FloatArray) -> NDArray:
    """``sum_l a_i^l X[l, c]`` over the rows of the real ``X`` (powers from
    :func:`_power_blocks` for at least ``X.shape[0]`` samples), shape (modes, c).

    >>> lam, X = np.array([-0.1 + 2j, -1.0 + 0j]), np.arange(12.0).reshape(6, 2)
    >>> direct = np.exp(np.outer(lam, np.arange(6) * 0.1)) @ X
    >>> got = _power_contract(*_power_blocks(lam, 0.1, 6, 4), X)
    >>> bool(np.allclose(got, direct, rtol=0, atol=1e-13))
    True
    """
    (N, c), L, (nb, k) = X.shape, head.shape[0], tail.shape
    Xp = np.zeros((nb * L, c))
    Xp[:N] = X
    Xp = Xp.reshape(nb, L, c).transpose(1, 0, 2).reshape(L, nb * c)
    S = _tiled_matmul(head.T, Xp)  # (2 modes, blocks * c): real and imaginary parts
    S = (S[:k] + 1j * S[k:]).reshape(k, nb, c)
    return np.einsum("bi,ibc->ic", tail, S)


def _modal_convolve(
    lam: NDArray, WB: NDArray, z0: NDArray, CV: NDArray, u: FloatArray, h: float
) -> tuple[FloatArray, Callable[[], NDArray]]:
    """:func:`_modal_project` on a uniform grid by impulse-response convolution.

    ``y[k] = free[k] + sum_j Hs[k-j] u[j] - H1[k] u[0]`` (``k >= 1``) with the FOH Markov
    parameters ``H0[l] = Re sum_i a^l c0_i g_i`` and ``H1[l] = Re sum_i a^l c1_i g_i``
    (``g_i = CV_i b_i``), ``Hs[l] = H0[l-1] + H1[l] = Re sum_i a^(l-1) (c0 + a c1) g_i``:
    the free response less ``H1 u[0]`` and ``Hs`` are ``p + p m`` sums of mode powers
    (:func:`_power_sums`), formed in blocks of modes.
    """
    N, m = u.shape
    p = CV.shape[0]
    a = np.exp(lam * h)
    p1, p2 = phi12(lam * h)
    c0, c1 = h * (p1 - p2), h * p2
    g = CV.T[:, :, None] * WB[:, None, :]  # (modes, p, m)
    g1 = g * c1[:, None, None]
    free = CV.T * z0[:, None] - g1 @ u[0]  # (modes, p)
    gs = ((c0 + a * c1)[:, None, None] * g).reshape(lam.size, p * m)
    out = np.zeros((N, p))
    Hs = np.zeros((N, p * m))
    h1_0 = g1.real.sum(axis=0)  # H1[0], (p, m)
    Hs[0] = h1_0.reshape(p * m)
    # blocks of L ~ sqrt(N c) samples (a multiple of the products' tiles): the powers'
    # heads (L x modes) and the weights scaled by their tails (N / L x c per mode) are of
    # a size; modes in chunks of about _BLOCK_ELEMENTS floats (the weights complex, real
    # and padded to the tiles: 6 floats a column and block)
    L = max(1, int(np.sqrt(N * (p + p * m))))
    L = L if L < _TILE else _TILE * round(L / _TILE)
    per_mode = 2 * L + (N // L + 1) * (2 + 6 * (p + p * m) + 8 * m)
    nb = max(1, _BLOCK_ELEMENTS // per_mode)
    for s in range(0, lam.size, nb):
        sl = slice(s, s + nb)
        head, tail = _power_blocks(lam[sl], h, N, L)
        R = _power_sums(head, tail, np.hstack((free[sl], gs[sl])), N)
        out += R[:, :p]
        Hs[1:] += R[: N - 1, p:]
    out[0] += h1_0 @ u[0]
    conv = np.convolve if N <= _DIRECT_CONV_MAX else _fft_convolve
    for i in range(p):
        for j in range(m):
            out[1:, i] += conv(Hs[:, i * m + j], u[:, j])[1:N]

    ur = np.hstack((u[N - 2 :: -1], u[N - 1 : 0 : -1]))  # rows l: u[N-2-l], u[N-1-l]

    def z_end() -> NDArray:
        """``z[N-1] = a^(N-1) z0 + sum_j a^(N-2-j) (c0 b.u[j] + c1 b.u[j+1])``."""
        q = np.empty((lam.size, 2 * m), dtype=complex)
        for s in range(0, lam.size, nb):
            sl = slice(s, s + nb)
            q[sl] = _power_contract(*_power_blocks(lam[sl], h, N, L), ur)
        return (np.exp(lam * h * (N - 1)) * z0 + c0 * np.sum(q[:, :m] * WB, axis=1)
                + c1 * np.sum(q[:, m:] * WB, axis=1))

    return out, z_end


def _fft_convolve(a: FloatArray, b: FloatArray) -> FloatArray:
    from scipy.signal import oaconvolve

    return oaconvolve(a, b)


def _outputs(
    C: FloatArray,
    D: FloatArray,
    D1: FloatArray,
    x: FloatArray,
    t: FloatArray,
    u: FloatArray,
    *,
    periodic: bool,
) -> FloatArray:
    y = x @ C.T + u @ D.T
    if np.any(D1):
        y += input_slopes(t, u, periodic=periodic) @ D1.T
    return y


def _states(
    A: FloatArray, B: FloatArray, t: FloatArray, u: FloatArray, x0: FloatArray, method: Method
) -> FloatArray:
    return _states_engine(A, B, t, u, x0, method)[0]


def _states_engine(
    A: FloatArray, B: FloatArray, t: FloatArray, u: FloatArray, x0: FloatArray, method: Method
) -> tuple[FloatArray, tuple[str, float]]:
    """States by the modal or dense engine, and the name of the one that ran."""
    n = A.shape[0]
    N = t.size
    if n == 0:
        return np.zeros((N, 0)), ("none", 1.0)
    if N == 1:
        return x0[None, :].copy(), ("none", 1.0)
    if method not in _METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, _METHODS))}, got {method!r}")
    reps, key = step_classes(t)
    if reps.size > 1:  # each further step length holds its step matrices
        check_dense_memory(n, N, reps.size)
    if method == "modal" or (method == "auto" and (n <= MODAL_MAX_STATES or reps.size > 8)):
        modal = _simulate_modal(A, B, u, x0, reps, key)
        if modal is not None:
            return modal[0], ("modal", modal[1])
        if method == "modal":
            raise ValueError(
                f"modal method needs a well-conditioned eigenvector matrix "
                f"(cond_1(V) <= {MODAL_COND_LIMIT:g}); A is defective or nearly so: use 'dense'"
            )
    return _simulate_dense(A, B, u, x0, reps, key), ("dense", 1.0)


def _simulate_modal(
    A: FloatArray,
    B: FloatArray,
    u: FloatArray,
    x0: FloatArray,
    reps: FloatArray,
    key: NDArray[np.intp] | None,
) -> tuple[FloatArray, float] | None:
    """Modal engine: states and cond_1(V); None when A is not safely diagonalisable."""
    n = A.shape[0]
    N = u.shape[0]
    eigen = eigen_form(A)
    if eigen is None or eigen[3] > MODAL_COND_LIMIT:
        return None
    lam, V, W, kappa = eigen
    # LAPACK returns real eigenvalues with imag == 0 exactly and conjugate
    # pairs with exactly conjugate vectors: run one member of each pair.
    real_idx = np.flatnonzero(lam.imag == 0)
    cplx_idx = np.flatnonzero(lam.imag > 0)
    nr, nc = real_idx.size, cplx_idx.size
    if nr + 2 * nc != n:
        return None
    # x = T @ Z with Z = [z_real; Re z_pair; Im z_pair] and the real matrix
    # T = [V_real, 2 Re V_pair, -2 Im V_pair]: one real GEMM at the end.
    T = np.hstack((V[:, real_idx].real, 2 * V[:, cplx_idx].real, -2 * V[:, cplx_idx].imag))
    Z = np.empty((N, n))
    Wr = W[real_idx].real
    Wc = W[cplx_idx]
    Z[:, :nr] = modal_recurrence(lam[real_idx].real, Wr @ B, Wr @ x0, u, reps, key,
                                 lfilter_min=_LFILTER_MIN)
    zc = modal_recurrence(lam[cplx_idx], Wc @ B, Wc @ x0, u, reps, key,
                          lfilter_min=_LFILTER_MIN)
    Z[:, nr : nr + nc] = zc.real
    Z[:, nr + nc :] = zc.imag
    # Decayed modes can be subnormal, which would slow the product ~100x.
    return _flush(Z) @ T.T, kappa


# Runs of at least this many equal steps use the blocked recurrence; shorter
# runs (non-uniform stretches) use a plain loop with per-step matrices.
_LONG_RUN = 32


def _flush_stack(M: FloatArray) -> FloatArray:
    """:func:`_flush_matrix` applied to every matrix of a stack, in place."""
    thr = _MATRIX_FLUSH * np.abs(M).max(axis=(1, 2), initial=0.0)
    M[np.abs(M) < thr[:, None, None]] = 0.0
    return M


def _simulate_dense(
    A: FloatArray,
    B: FloatArray,
    u: FloatArray,
    x0: FloatArray,
    reps: FloatArray,
    key: NDArray[np.intp] | None,
) -> FloatArray:
    """Dense engine: Van Loan per step class and blocked recurrences."""
    n = A.shape[0]
    N = u.shape[0]
    x = np.empty((N, n))
    x[0] = x0
    modal = modal_factors(A, float(np.max(reps)))
    Ads, B0s, B1s = (_flush_stack(M) for M in _foh_many(A, B, reps, modal))
    if key is None:
        key = np.zeros(N - 1, dtype=np.intp)
    # Maximal runs of consecutive steps of one class.
    change = np.flatnonzero(np.diff(key)) + 1
    bounds = np.concatenate(([0], change, [N - 1]))
    starts, ends = bounds[:-1], bounds[1:]
    is_long = ends - starts >= _LONG_RUN
    short = np.ones(N - 1, dtype=bool)
    for s, e in zip(starts[is_long], ends[is_long], strict=True):
        short[s:e] = False
    idx = np.flatnonzero(short)
    w = np.empty((N - 1, n))
    if idx.size:
        # forcing of the short-run steps, each with its own class matrices
        ks = key[idx]
        w[idx] = np.einsum("kij,kj->ki", B0s[ks], u[idx])
        w[idx] += np.einsum("kij,kj->ki", B1s[ks], u[idx + 1])
    AdTs = np.swapaxes(Ads, 1, 2)
    for s, e, long_run in zip(starts, ends, is_long, strict=True):
        if long_run:
            c = key[s]
            _recur_dense(Ads[c], B0s[c], B1s[c], u[s : e + 1], x[s : e + 1])
            continue
        xk = x[s]
        for k in range(s, e):
            xk = xk @ AdTs[key[k]] + w[k]
            x[k + 1] = xk
    return x


def _chunk_length(n: int, m: int, K: int) -> int:
    """Chunk length (a power of 2) minimising a cost model of the recurrence.

    Rough costs on a 2-core AVX machine (seconds): a Python-level BLAS call
    3e-6; a squaring of ``Ad`` ``2 n^3 / 1.1e11``; a sequential matvec
    ``8 n^2 / 5e10`` (memory bound); the batched pass ``2 K n^2 / R`` where
    GEMM throughput ``R`` grows with the batch (chunk count ``c``) as
    ``1.2e11 c / (c + 100)``; the Krylov blocks ``L`` products of
    ``2 n^2 m`` flops.  ``L = 1`` is the plain loop of matvecs.
    """
    best, best_cost = 1, K * (3e-6 + 8.0 * n * n / 5e10)
    L = 2
    while L <= K:
        c = -(-K // L)
        cost = (
            np.log2(L) * (3e-6 + 2.0 * n**3 / 1.1e11)
            + c * (3e-6 + 8.0 * n * n / 5e10)
            + L * (3e-6 + 2.0 * c * n * n / (1.2e11 * c / (c + 100)))
            + 2 * L * (3e-6 + max(8.0 * n * n / 5e10, 2.0 * n * n * m / 1.2e11))
        )
        if cost < best_cost:
            best, best_cost = L, cost
        L *= 2
    return best


def _recur_dense(
    Ad: FloatArray, B0: FloatArray, B1: FloatArray, u: FloatArray, out: FloatArray
) -> None:
    """Fill ``out[1:]`` from ``out[0]`` with ``x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1]``.

    ``u`` and ``out`` have K+1 rows.  Chunked in time (see module notes):

    1. zero-state response at the end of every chunk of ``L`` steps, for all
       chunks at once: ``s_c = sum_j Ad^(L-1-j) (B0 u[cL+j] + B1 u[cL+j+1])``
       is one product of the chunk inputs with the Krylov blocks
       ``Ad^i B0``, ``Ad^i B1`` (cost ``O(n^2 m L + n m K)``, not ``n^2 K``);
    2. chunk start states chained with ``Ad^L`` (``log2 L`` squarings);
    3. a batched pass over the ``L`` steps of all chunks from their true
       start states (``L`` matrix-matrix products).

    This replaces ``K`` memory-bound matvecs by BLAS-3 work.  Row-vector
    form (``x @ Ad.T``) keeps time contiguous; the forcing is formed per
    batch instead of stored.
    """
    K = u.shape[0] - 1
    n = Ad.shape[0]
    m = u.shape[1]
    AdT, B0T, B1T = Ad.T, B0.T, B1.T
    L = _chunk_length(n, m, K)
    nc = K // L if L > 1 else 0
    if nc > 0:
        ua = u[: nc * L].reshape(nc, L, m)
        ub = u[1 : nc * L + 1].reshape(nc, L, m)
        # Krylov blocks, row form: K0[j] = (Ad^(L-1-j) B0)^T, likewise K1.
        K0 = np.empty((L, m, n))
        K1 = np.empty((L, m, n))
        K0[L - 1], K1[L - 1] = B0T, B1T
        for j in range(L - 2, -1, -1):
            K0[j] = _flush(K0[j + 1] @ AdT, _MATRIX_FLUSH * float(np.max(np.abs(B0), initial=0)))
            K1[j] = _flush(K1[j + 1] @ AdT, _MATRIX_FLUSH * float(np.max(np.abs(B1), initial=0)))
        s = ua.reshape(nc, L * m) @ K0.reshape(L * m, n)
        s += ub.reshape(nc, L * m) @ K1.reshape(L * m, n)
        _flush(s)
        P = Ad
        for _ in range(int(np.log2(L))):
            P = _flush_matrix(P @ P)
        PT = P.T
        starts = np.empty((nc, n))
        starts[0] = out[0]
        for c in range(1, nc):
            starts[c] = starts[c - 1] @ PT + s[c - 1]
        _flush(starts)
        f3 = out[: nc * L].reshape(nc, L, n)
        xc = starts
        for j in range(L):
            f3[:, j] = xc
            xc = xc @ AdT
            xc += ua[:, j] @ B0T
            xc += ub[:, j] @ B1T
            _flush(xc)
        out[nc * L] = xc[-1]
    # Plain matvec loop for short runs and the remainder (< L steps).
    xk = out[nc * L]
    for k in range(nc * L, K):
        xk = xk @ AdT + u[k] @ B0T + u[k + 1] @ B1T
        out[k + 1] = xk


# ---------------------------------------------------------------------------
# periodic steady state
# ---------------------------------------------------------------------------


def periodic_steady_state(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike,
    t: ArrayLike,
    u: ArrayLike,
    *,
    D1: ArrayLike | None = None,
    require_stable: bool = True,
    method: Method = "auto",
) -> LtiResponse:
    """Periodic steady-state response to a periodic PWL input (no transient).

    Parameters
    ----------
    A, B, C, D : array_like
        System matrices (see :func:`simulate_lti`).
    t : array_like, shape (N,), N >= 2
        Grid over exactly one closed period ``[t0, t0 + T]``, ``T = t[-1] - t[0]``.
    u : array_like, shape (N, m)
        One period of input samples with ``u[-1] == u[0]`` (checked to
        ``1e-9 * max|u|``); the last sample is the first of the next period.
    D1 : array_like, shape (p, m), optional, keyword-only
    require_stable : bool, keyword-only
        If True (default) every eigenvalue of ``A`` must have a negative real
        part, so that the periodic solution is the attracting steady state.
        If False only poles on the imaginary axis are rejected (an unstable
        system still has a unique, non-attracting periodic solution).
    method : {"auto", "modal", "dense", "classical"}, keyword-only
        ``"classical"`` (tried first by ``"auto"`` from 32 states) solves the
        periodic problem per mode in closed form, ``z0 = z_zs(T) / (1 - e^{lam T})``:
        no matrix exponential of the whole system.

    Returns
    -------
    LtiResponse
        Over the one period; ``x[-1] == x[0]`` up to rounding.  At the last
        sample ``u'`` is the first interval's slope (periodic continuation).

    Raises
    ------
    ValueError
        If the input is not closed over the period, or (an
        :class:`~ve_circuits.errors.AnalysisError`) ``A`` has a pole at 0
        or on the imaginary axis: then ``I - e^{AT}`` is singular and the
        periodic solution is not unique or does not exist.  Example: a mass
        on a dashpot under a periodic force has a periodic velocity, but its
        position is defined only up to a constant, and drifts if the force
        has a non-zero mean; use velocity states only.

    Notes
    -----
    Solves ``(I - Phi) x0 = x_zs(t0 + T)`` with ``Phi = expm(A T)`` and
    ``x_zs`` the zero-state response over one period, then simulates one
    period from ``x0`` (dense and modal engines); the classical engine does
    the same per mode.
    """
    A_, B_, C_, D_, D1_ = _system(A, B, C, D, D1)
    t_ = _time_grid(t, min_len=2)
    u_ = _input(u, t_.size, B_.shape[1])
    gap = np.abs(u_[-1] - u_[0])
    scale = np.max(np.abs(u_), initial=0.0)
    if np.any(gap > 1e-9 * scale):
        j = int(np.argmax(gap))
        raise ValueError(
            "u must cover exactly one closed period with u[-1] == u[0]; "
            f"input {j}: u[0] = {float(u_[0, j])!r}, u[-1] = {float(u_[-1, j])!r}"
        )
    u_ = u_.copy()
    u_[-1] = u_[0]
    n = A_.shape[0]
    if n > 0 and (method == "classical" or (method == "auto" and (
            n >= _CLASSICAL_MIN_STATES or issparse(A_)))):
        modes = classical_modes(A_, B_, C_, np.zeros(n))
        if modes is not None and modes.cond <= MODAL_COND_LIMIT:
            T = float(t_[-1] - t_[0])
            check_periodic_poles(modes.lam, T, float(np.max(np.abs(modes.lam), initial=0.0)),
                                  require_stable=require_stable)
            return classical_response(modes, A_, B_, C_, D_, D1_, t_, u_, np.zeros(n),
                                       periodic=True)
    A_ = _dense(A_, t_.size)
    if n > 0:
        check_periodic_poles(np.linalg.eigvals(A_), float(t_[-1] - t_[0]),
                              float(np.linalg.norm(A_, 1)), require_stable=require_stable)
    return _respond(A_, B_, C_, D_, D1_, t_, u_, np.zeros(n), method, periodic=True)


def marginal_poles(lam: NDArray, T: float, normA: float) -> NDArray:
    """Which poles ``lam`` are on the imaginary axis for a period ``T`` (``|Re| T`` at
    most 1e-9 of ``max(1, |A| T)``): ``I - e^{AT}`` is singular to rounding along them.

    >>> marginal_poles(np.array([-1.0, 2j, 0.0]), 1.0, 2.0).tolist()
    [False, True, True]
    """
    return np.abs(lam.real) * T <= 1e-9 * max(1.0, normA * T)


def check_periodic_poles(lam: NDArray, T: float, normA: float, *, require_stable: bool) -> None:
    """Refuse poles on the imaginary axis (and unstable ones if ``require_stable``): an
    :class:`~ve_circuits.errors.AnalysisError` (a ``ValueError``), which the command line
    reports as bad input, never as an internal error.

    >>> check_periodic_poles(np.array([-1.0, -2.0]), 1.0, 2.0, require_stable=True)
    >>> try:
    ...     check_periodic_poles(np.array([2j, -2j]), 1.0, 2.0, require_stable=True)
    ... except ValueError as err:
    ...     print(type(err).__name__, str(err)[:35])
    AnalysisError A has pole(s) on the imaginary axis
    """
    from ve_circuits.errors import AnalysisError

    marginal = marginal_poles(lam, T, normA)
    scale = float(np.max(np.abs(lam), initial=0.0))
    if (np.any(marginal) and normA * T < 1.0
            and np.all(np.abs(lam[marginal].real) > 1e-9 * scale)):
        # damped poles read as marginal only because T is short (|Re| T <= 1e-9): a longer
        # period passes; past normA T = 1 the rule does not depend on T, so not said there
        decay = float(np.min(np.abs(lam[marginal].real)))
        raise AnalysisError(
            f"the period T = {T:.4g} s is too short for the poles' decay: |Re pole| T = "
            f"{decay * T:.3g} (poles {', '.join(f'{v:.3g}' for v in lam[marginal][:4])}), "
            "so I - expm(A T) is singular to rounding; expected a period of at least "
            f"{1e-9 / decay:.3g} s")
    if np.any(marginal):
        on_axis = lam[marginal]
        undamped = np.abs(on_axis.imag) * T > 1e-9 * max(1.0, normA * T)
        advice = (
            "an undamped oscillation (poles +-j w) never settles to one periodic response and "
            "resonates at an input period it shares; add damping (a dashpot), or simulate the "
            "transient without --periodic" if np.any(undamped) else
            "e.g. a mass on a dashpot: its position is defined only up to a constant and "
            "drifts under a force with non-zero mean; remove rigid-body/integrating states")
        raise AnalysisError(
            "A has pole(s) on the imaginary axis "
            f"({', '.join(f'{v:.3g}' for v in on_axis[:10])}): I - expm(A T) is "
            f"singular, so the periodic solution is not unique or does not exist ({advice})"
        )
    if require_stable and np.any(lam.real > 0):
        raise AnalysisError(
            "A is not asymptotically stable (max Re(pole) = "
            f"{lam.real.max():.3g} > 0): no attracting periodic steady state; "
            "pass require_stable=False for the non-attracting periodic solution"
        )


def _periodic_states(A: FloatArray, B: FloatArray, t: FloatArray, u: FloatArray,
                     method: Method) -> tuple[FloatArray, tuple[str, float]]:
    """States of the periodic solution: ``(I - e^{AT}) x0 = x_zs(T)``, then one period."""
    n = A.shape[0]
    zs, engine = _states_engine(A, B, t, u, np.zeros(n), method)
    if n == 0:
        return zs, engine
    Phi = sla.expm(A * float(t[-1] - t[0]))
    x0 = np.linalg.solve(np.eye(n) - Phi, zs[-1])
    return _states_engine(A, B, t, u, x0, method)


# ---------------------------------------------------------------------------
# quadratic integrals
# ---------------------------------------------------------------------------


def bilinear_weight(left: ArrayLike, right: ArrayLike, M: ArrayLike | None = None) -> FloatArray:
    """Symmetric weight ``W`` with ``z^T W z = (left z)^T M (right z)``.

    Use with :func:`quadratic_integral` and ``z = [x; u; u']``: e.g. the
    power of a force input ``u_j`` on a velocity output ``y_i`` is
    ``bilinear_weight(L_y[i:i+1], L_u[j:j+1])`` with ``L_y = [C, D, D1]``
    and ``L_u = [0, I, 0]``.

    Parameters
    ----------
    left : array_like, shape (q, r)
    right : array_like, shape (s, r)
    M : array_like, shape (q, s), optional
        Default identity (requires ``q == s``).

    Returns
    -------
    ndarray, shape (r, r)

    Examples
    --------
    >>> bilinear_weight([[1.0, 0.0]], [[0.0, 1.0]]).tolist()
    [[0.0, 0.5], [0.5, 0.0]]
    """
    Lf = _matrix("left", left, (None, None))
    Rt = _matrix("right", right, (None, Lf.shape[1]))
    if M is None:
        if Lf.shape[0] != Rt.shape[0]:
            raise ValueError(
                "left and right need the same row count without M, "
                f"got {Lf.shape[0]} and {Rt.shape[0]}"
            )
        M_ = np.eye(Lf.shape[0])
    else:
        M_ = _matrix("M", M, (Lf.shape[0], Rt.shape[0]))
    G = Lf.T @ M_ @ Rt
    return 0.5 * (G + G.T)


def quadratic_integral(
    A: ArrayLike,
    B: ArrayLike,
    t: ArrayLike,
    u: ArrayLike,
    *,
    Q: ArrayLike | None = None,
    S: ArrayLike | None = None,
    R: ArrayLike | None = None,
    weight: ArrayLike | None = None,
    x0: ArrayLike | None = None,
    x: ArrayLike | None = None,
    method: Method = "auto",
) -> FloatArray:
    """Exact cumulative integral of a quadratic form of state and PWL input.

    Either ``J(t) = int_{t0}^{t} (x^T Q x + 2 x^T S u + u^T R u) dt``
    (``Q``, ``S``, ``R``; omitted ones are zero), or, with ``weight``,
    ``J(t) = int z^T W z dt`` with ``z = [x; u; u']`` (size ``n + 2m``; see
    :func:`bilinear_weight`), which also covers ``D1`` terms because ``u'``
    is constant on each step.

    Parameters
    ----------
    A, B : array_like
        Shapes (n, n), (n, m).
    t : array_like, shape (N,)
        Strictly increasing grid.
    u : array_like, shape (N, m)
        Input samples, linear between samples.
    Q, S, R : array_like, optional, keyword-only
        Shapes (n, n), (n, m), (m, m).  Q and R are symmetrised.
    weight : array_like, shape (n + 2m, n + 2m), optional, keyword-only
        Full weight on ``[x; u; u']``; exclusive with Q, S, R.
    x0 : array_like, shape (n,), optional, keyword-only
        Initial state (default 0) used when ``x`` is not given.
    x : array_like, shape (N, n), optional, keyword-only
        States at the grid times (e.g. ``simulate_lti(...).x``); computed
        with :func:`simulate_lti` if omitted.
    method : {"auto", "modal", "dense"}, keyword-only
        Engine for the state computation when ``x`` is omitted.

    Returns
    -------
    ndarray, shape (N,)
        ``J[0] = 0`` and ``J[k]`` the integral up to ``t[k]``.

    Notes
    -----
    With ``xi = [x; u; u']``, ``xi' = F xi`` on each step, and the step
    integral is ``xi_k^T M(h) xi_k`` with ``M(h) = int_0^h e^{F^T s} W e^{F s} ds``
    from Van Loan's exponential of ``[[-F^T, W], [0, F]]``.  Its
    ``e^{-F^T h}`` block would overflow for stiff modes, so ``M`` is
    computed on ``h / 2^j`` with ``|F| h / 2^j <= 1`` and doubled ``j``
    times with ``M(2d) = M(d) + e^{F^T d} M(d) e^{F d}``.  One matrix
    exponential per distinct step length (batched for small systems).

    Examples
    --------
    ``int_0^1 (e^{-s})^2 ds = (1 - e^{-2}) / 2`` for ``x' = -x``, ``x(0) = 1``:

    >>> J = quadratic_integral([[-1.0]], [[0.0]], [0.0, 1.0], [0.0, 0.0],
    ...                        Q=[[1.0]], x0=[1.0])
    >>> bool(np.isclose(J[-1], (1 - np.exp(-2)) / 2, rtol=1e-14))
    True
    """
    A_, B_, *_ = _system(A, B)
    n, m = B_.shape
    t_ = _time_grid(t)
    u_ = _input(u, t_.size, m)
    r = n + 2 * m
    if weight is not None:
        if Q is not None or S is not None or R is not None:
            raise TypeError("pass either weight or Q/S/R, not both")
        Wz = _matrix("weight", weight, (r, r))
        Wz = 0.5 * (Wz + Wz.T)
    else:
        Wz = np.zeros((r, r))
        if Q is not None:
            Q_ = _matrix("Q", Q, (n, n))
            Wz[:n, :n] = 0.5 * (Q_ + Q_.T)
        if S is not None:
            S_ = _matrix("S", S, (n, m))
            Wz[:n, n : n + m] = S_
            Wz[n : n + m, :n] = S_.T
        if R is not None:
            R_ = _matrix("R", R, (m, m))
            Wz[n : n + m, n : n + m] = 0.5 * (R_ + R_.T)
    if x is None:
        xs = _states(_dense(A_, t_.size), B_, t_, u_, _initial_state(x0, n), method)
    else:
        if x0 is not None:
            raise TypeError("pass either x or x0, not both")
        xs = _matrix("x", x, (t_.size, n))
    N = t_.size
    J = np.zeros(N)
    if N == 1:
        return J
    du = np.diff(u_, axis=0) / np.diff(t_)[:, None]
    xi = np.hstack((xs[:-1], u_[:-1], du))  # (N-1, r)
    F = np.zeros((r, r))
    F[:n, :n] = A_
    F[:n, n : n + m] = B_
    F[n : n + m, n + m :] = np.eye(m)
    reps, key = step_classes(t_)
    Ms = _gramians(F, Wz, reps)
    if key is None:
        step = np.einsum("ki,ki->k", xi @ Ms[0], xi)
    else:
        # xi_k^T M(h_k) xi_k with each step's class matrix, in chunks that
        # bound the gathered (chunk, r, r) temporary.
        step = np.empty(N - 1)
        chunk = max(1, _BLOCK_ELEMENTS // (r * r))
        for s in range(0, N - 1, chunk):
            sl = slice(s, s + chunk)
            step[sl] = np.einsum("ki,kij,kj->k", xi[sl], Ms[key[sl]], xi[sl])
    J[1:] = np.cumsum(step)
    return J


def _gramians(F: FloatArray, W: FloatArray, hs: FloatArray) -> FloatArray:
    """``int_0^h e^{F^T s} W e^{F s} ds`` for every ``h`` in ``hs``; (k, r, r).

    Van Loan on ``d = h / 2^j`` with ``|F| d <= 1`` (no overflow of the
    ``e^{-F^T d}`` block), then ``j`` doublings
    ``M(2d) = M(d) + e^{F^T d} M(d) e^{F d}``.  Batched for small ``r``.
    """
    r = F.shape[0]
    normF = np.linalg.norm(F, 1) * hs
    with np.errstate(divide="ignore"):
        jj = np.ceil(np.log2(normF))
    jj = np.where(np.isfinite(jj), np.maximum(jj, 0), 0).astype(int)
    d = hs / 2.0**jj
    Z = np.zeros((hs.size, 2 * r, 2 * r))
    Z[:, :r, :r] = -F.T[None] * d[:, None, None]
    Z[:, :r, r:] = W[None] * d[:, None, None]
    Z[:, r:, r:] = F[None] * d[:, None, None]
    small = 2 * r <= _BATCH_EXPM_MAX
    E = _expm_batch(Z) if small else np.stack([sla.expm(Zi) for Zi in Z])
    Ed = E[:, r:, r:]
    M = np.swapaxes(Ed, 1, 2) @ E[:, :r, r:]
    for j in range(1, int(jj.max(initial=0)) + 1):
        sel = jj >= j
        Es = Ed[sel]
        M[sel] = M[sel] + np.swapaxes(Es, 1, 2) @ M[sel] @ Es
        Ed[sel] = Es @ Es
    return 0.5 * (M + np.swapaxes(M, 1, 2))
