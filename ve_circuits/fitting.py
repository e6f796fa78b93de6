"""Model-agnostic least squares in log space, with honest uncertainty.

The shared machinery of every fit in ve_circuits (cards, rod-string damping,
material data): give it a residual function of the *logarithms* of positive
parameters, their names, units, bounds and starts; it returns a frozen
:class:`LogFit` with the optimum, standard errors, confidence intervals,
correlations, an identifiability verdict and AIC/AICc/BIC.

Pieces, usable on their own:

* :func:`log_bounds` -- bounds (``0 < low < high``) to log space, checked.
* :func:`start_points` -- the multi-start set: the given start, screened
  points that beat it, log-uniform random starts.
* :func:`minimise` -- trust-region least squares from every start, with an
  early exit of hopeless starts (a short first stage; starts whose cost is
  far above the best are dropped before they are run to convergence).
* :func:`assess` -- from a Jacobian in the reporting coordinates and the
  residuals: covariance ``s^2 (J^T J)^+`` (AR(1)-widened by default), Student
  t intervals (``value * exp(+-t se)`` for log coordinates), correlations,
  singular values of the column-scaled Jacobian (a relative singular value
  below :data:`NULL_TOL` is a direction the data cannot see; its right
  singular vector names the combination), parameters at a bound,
  practically undetermined or 'poorly determined' parameters, and the
  information criteria.
* :func:`fit_log_parameters` -- all of the above for a residual whose
  coordinates are exactly the fitted log-parameters.

Examples
--------
Fit ``y = a exp(-b t)`` (both positive):

>>> t = np.linspace(0, 3, 40)
>>> y = 2.0 * np.exp(-1.5 * t) + 1e-3 * np.cos(7 * t)
>>> fit = fit_log_parameters(lambda th: np.exp(th[0]) * np.exp(-np.exp(th[1]) * t) - y,
...                          names=("a", "b"), units=("m", "1/s"), starts=[(1.0, 1.0)],
...                          bounds={"a": (1e-3, 1e3), "b": (1e-3, 1e3)})
>>> [round(v, 2) for v in fit.values], fit.assessment.identifiable
([2.0, 1.5], True)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError

__all__ = [
    "MAX_CORRELATION",
    "MAX_LOG_STDERR",
    "NULL_TOL",
    "Assessment",
    "Coordinate",
    "Estimate",
    "FitError",
    "LogFit",
    "Solution",
    "assess",
    "box_least_squares",
    "fit_log_parameters",
    "information_criteria",
    "log_bounds",
    "minimise",
    "start_points",
    "student_t_quantile",
]

FloatArray = NDArray[np.float64]
Residual = Callable[[FloatArray], FloatArray]
Errors = Literal["ar1", "white"]
#: ``"box"``: :func:`box_least_squares` (this module's trust region, SciPy trf's steps
#: without SciPy's import, which costs a command ~0.3-0.6 s of start-up); ``"trf"``:
#: :func:`scipy.optimize.least_squares`.
Optimiser = Literal["box", "trf"]

#: Relative singular value below which a direction is called not identifiable.
NULL_TOL = 1e-6
#: Relative standard error (in log space) above which a parameter is "not determined".
MAX_LOG_STDERR = 1.0
#: Correlation beyond which two parameters are "not separately identifiable".
MAX_CORRELATION = 0.999
#: Step of the central differences, in log-parameter space.
FD_STEP = 1e-6
#: Default bounds, as factors below and above the start value.
DEFAULT_BOUND_FACTOR = 1e4
#: Screening points per free parameter, and their spread (log, a factor 30).
SCREEN_PER_PARAMETER = 20
SCREEN_SPAN = math.log(30.0)
#: Screened points that become extra starts (when they beat the start).
SCREEN_STARTS = 2
#: Early exit: residual evaluations of the first stage of every start, and the
#: factor above the best first-stage cost beyond which a start is dropped.
FIRST_STAGE_NFEV = 8
HOPELESS_FACTOR = 4.0


class FitError(AnalysisError):
    """A fit that cannot be set up (unknown parameter, bad bounds, unusable model)."""


# ---------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Coordinate:
    """One reporting coordinate of a fit.

    ``log=True``: the parameter is estimated through its logarithm (positive,
    or of fixed sign); ``label`` is how it appears in a null direction
    (default ``"log NAME"`` or ``"NAME [unit]"``).
    """

    name: str
    unit: str = ""
    log: bool = True
    label: str = ""
    kind: str = "parameter"

    @property
    def text(self) -> str:
        if self.label:
            return self.label
        if self.log:
            return f"log {self.name}"
        return f"{self.name} [{self.unit}]" if self.unit else self.name


@dataclass(frozen=True)
class Estimate:
    """One estimated coordinate: value, standard error and interval (``inf`` if unseen)."""

    name: str
    value: float
    stderr: float
    ci_low: float
    ci_high: float
    unit: str = ""
    at_bound: bool = False
    log_stderr: float | None = None


@dataclass(frozen=True)
class Assessment:
    """Uncertainty and identifiability of a fit at its optimum (see :func:`assess`)."""

    coordinates: tuple[Coordinate, ...]
    estimates: tuple[Estimate, ...]
    correlation: FloatArray = field(repr=False)
    singular_values: FloatArray = field(repr=False)
    rank: int
    n_samples: int
    dof: float
    rss: float
    residual_autocorrelation: float
    variance_inflation: float
    confidence: float
    errors: str
    identifiable: bool
    problems: tuple[str, ...]
    notes: tuple[str, ...]
    poorly_determined: tuple[str, ...]
    aic: float
    aicc: float
    bic: float

    @property
    def verdict(self) -> str:
        """One paragraph: identifiable or not (with the problems), then the notes."""
        p = len(self.coordinates)
        if self.identifiable:
            smallest = self.singular_values[-1] if self.singular_values.size else 1.0
            text = (f"All {p} free parameters are identifiable from this card (smallest "
                    f"relative singular value {smallest:.2g})." if p else "Nothing is free.")
        else:
            text = "Not identifiable:\n- " + "\n- ".join(self.problems)
        return "\n".join([text, *self.notes])


@dataclass(frozen=True)
class LogFit:
    """The result of :func:`fit_log_parameters` (or of :func:`minimise` plus :func:`assess`)."""

    names: tuple[str, ...]
    units: tuple[str, ...]
    theta: FloatArray  # log-parameters at the optimum
    residuals: FloatArray = field(repr=False)
    cost: float
    iterations: int
    evaluations: int
    message: str
    start_costs: tuple[float, ...]  # final cost of each start (inf: dropped early)
    dropped: int  # starts given up after the first stage
    assessment: Assessment | None = None

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(float(v) for v in np.exp(self.theta))


# ---------------------------------------------------------------------------
# set-up
# ---------------------------------------------------------------------------


def log_bounds(names: Sequence[str], starts: Mapping[str, float],
               bounds: Mapping[str, tuple[float, float]], *,
               factor: float = DEFAULT_BOUND_FACTOR) -> tuple[FloatArray, FloatArray]:
    """Bounds on the logarithms; a missing bound is ``start / factor .. start * factor``.

    >>> lo, hi = log_bounds(["m"], {"m": 1.0}, {"m": (0.5, 2.0)})
    >>> round(float(np.exp(lo[0])), 12), round(float(np.exp(hi[0])), 12)
    (0.5, 2.0)
    """
    for name in bounds:
        if name not in names:
            raise FitError(f"bounds for {name!r}, which is not free (free: {', '.join(names)})")
    lo, hi = [], []
    for name in names:
        start = starts[name]
        a, b = bounds.get(name, (start / factor, start * factor))
        if not (0 < a < b) or not math.isfinite(a) or not (math.isfinite(b) or b == math.inf):
            raise FitError(f"bounds of {name!r} must satisfy 0 < low < high, got ({a}, {b})")
        if not a <= start <= b:
            raise FitError(f"the start value {start:g} of {name!r} is outside its bounds "
                           f"({a:g}, {b:g})")
        lo.append(math.log(a))
        hi.append(math.log(b) if math.isfinite(b) else np.inf)
    return np.array(lo), np.array(hi)


def start_points(residual: Residual, theta0: FloatArray, lo: FloatArray, hi: FloatArray, *,
                 n_starts: int = 1, seed: int = 0, screen: bool = True,
                 extra: Sequence[FloatArray] = ()) -> list[FloatArray]:
    """The multi-start set, first ``theta0``, then ``extra``.

    With ``screen``, the cost at ``20 p`` points log-uniform within a factor 30
    of ``theta0``; the best two that beat ``theta0`` become starts.  Then
    ``n_starts - 1`` log-uniform draws within a factor 10 (seeded).
    """
    out = [np.asarray(theta0, dtype=float),
           *(np.clip(np.asarray(x, dtype=float), lo + 1e-9, hi - 1e-9) for x in extra)]
    p = theta0.size
    if p == 0:
        return out[:1]
    if not screen and n_starts <= 1:
        return out  # no draws: numpy.random (~20-40 ms of start-up) stays unimported
    rng = np.random.default_rng(seed)
    if screen:
        trials = theta0 + rng.uniform(-SCREEN_SPAN, SCREEN_SPAN,
                                      size=(SCREEN_PER_PARAMETER * p, p))
        trials = np.clip(trials, lo + 1e-9, hi - 1e-9)
        start_cost = _cost(residual, theta0)
        costs = np.array([_cost(residual, x) for x in trials])
        out.extend(trials[j] for j in np.argsort(costs)[:SCREEN_STARTS]
                   if costs[j] < start_cost)
    for _ in range(n_starts - 1):
        trial = theta0 + rng.uniform(-math.log(10), math.log(10), size=p)
        out.append(np.clip(trial, lo + 1e-9, hi - 1e-9))
    return out


def forward_jacobian(residual: Residual, step: float = 1e-7) -> Callable[[FloatArray],
                                                                         FloatArray]:
    """Forward differences in log space (``p`` residual calls a Jacobian, not ``2 p``).

    It remembers the last residual it was asked for, which the trust-region
    step has always just computed at the same point, so the base costs
    nothing.  Used while optimising; the assessment uses central differences.
    """
    last: dict[str, FloatArray] = {}

    def remembered(theta: FloatArray) -> FloatArray:
        r = residual(theta)
        last["x"], last["r"] = theta.copy(), r
        return r

    def jac(theta: FloatArray) -> FloatArray:
        seen = "x" in last and np.array_equal(last["x"], theta)
        r0 = last["r"] if seen else residual(theta)
        cols = []
        for i in range(theta.size):
            d = np.zeros_like(theta)
            d[i] = step
            cols.append((residual(theta + d) - r0) / step)
        return np.column_stack(cols)

    jac.residual = remembered  # type: ignore[attr-defined]
    return jac


def _cost(residual: Residual, theta: FloatArray) -> float:
    r = residual(theta)
    return float(r @ r)


def central_jacobian(residual: Residual, step: float = FD_STEP) -> Callable[[FloatArray],
                                                                             FloatArray]:
    """Central differences of ``residual`` in log space (step ``1e-6``)."""
    def jac(theta: FloatArray) -> FloatArray:
        cols = []
        for i in range(theta.size):
            d = np.zeros_like(theta)
            d[i] = step
            cols.append((residual(theta + d) - residual(theta - d)) / (2 * step))
        return np.column_stack(cols)
    return jac


# ---------------------------------------------------------------------------
# a box-constrained trust-region solver (small dense problems)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Solution:
    """The end of one local least-squares run.

    ``status``: 1 gradient, 2 cost change, 3 step below tolerance, 0 evaluation
    budget reached, -2 stopped by the callback (the numbering of
    :func:`scipy.optimize.least_squares`).
    """

    x: FloatArray
    cost: float  # half the sum of squares
    fun: FloatArray = field(repr=False)
    status: int
    nfev: int
    njev: int
    message: str


_MESSAGES = {0: "the evaluation budget is used up", 1: "the projected gradient is below gtol",
             2: "the relative reduction of the cost is below ftol",
             3: "the step is below xtol", -2: "stopped: an optimum already reached",
             -3: "stopped: at its rate of descent it cannot reach the best cost within its "
                 "evaluation budget"}
#: Accepted steps over which the rate of descent is measured for ``target``.
RATE_STEPS = 5


def _tr_step(J: FloatArray, r: FloatArray, free: NDArray[np.bool_], radius: float
             ) -> FloatArray:
    """The step minimising ``|J d + r|`` over ``|d| <= radius`` on the free coordinates.

    From the SVD of the free columns: the Gauss-Newton step if it is inside the
    radius, else ``d(mu) = -V diag(s / (s^2 + mu)) U^T r`` with ``|d(mu)| = radius``
    (Newton's method on ``1/|d| - 1/radius``, Moré's form of the secular equation).
    """
    d = np.zeros(J.shape[1])
    if not free.any():
        return d
    U, s, Vt = np.linalg.svd(J[:, free], full_matrices=False)
    uf = U.T @ r
    keep = s > s[0] * 1e-15 if s.size and s[0] > 0 else np.zeros(s.size, dtype=bool)
    if not keep.any():
        return d
    s, uf, Vt = s[keep], uf[keep], Vt[keep]
    gn = -(Vt.T @ (uf / s))
    if float(np.linalg.norm(gn)) <= radius:
        d[free] = gn
        return d
    mu = 0.0
    for _ in range(50):
        w = s * uf / (s * s + mu)
        norm = float(np.linalg.norm(w))
        if abs(norm - radius) <= 1e-3 * radius:
            break
        dnorm = -float(np.sum(w * w / (s * s + mu))) / norm  # d|w|/d mu
        mu = max(mu - (norm - radius) / radius * norm / dnorm, 0.0 if mu == 0 else mu / 10)
    d[free] = -(Vt.T @ (s * uf / (s * s + mu)))
    return d


def _coleman_li(x: FloatArray, g: FloatArray, lo: FloatArray, hi: FloatArray
                ) -> tuple[FloatArray, FloatArray]:
    """Coleman and Li's scaling ``sqrt(v)`` (``v`` the distance to the bound the
    gradient points at, 1 for an infinite bound: steps shrink near a bound) and
    their diagonal term ``|g|`` where such a bound is finite (long steps are
    damped while the gradient is large)."""
    v = np.ones_like(x)
    dv = np.zeros_like(x)
    down = (g > 0) & np.isfinite(lo)
    up = (g < 0) & np.isfinite(hi)
    v[down] = x[down] - lo[down]
    v[up] = hi[up] - x[up]
    dv[down], dv[up] = 1.0, -1.0
    return np.sqrt(np.maximum(v, 1e-300)), g * dv


def box_least_squares(residual: Residual, jac: Callable[[FloatArray], FloatArray],
                      x0: FloatArray, lo: FloatArray, hi: FloatArray, *,
                      max_nfev: int = 200, callback: Callable | None = None,
                      ftol: float = 1e-12, xtol: float = 1e-10, gtol: float = 1e-10,
                      target: float | None = None) -> Solution:
    """Minimise ``|residual(x)|^2 / 2`` on the box ``lo <= x <= hi`` (a trust region).

    Each step minimises the linear model ``|J d + r|`` plus Coleman and Li's
    diagonal term, in their scaled variables, within a trust radius (first
    ``|x0|`` scaled, as SciPy's ``trf`` with ``x_scale=1``) on the coordinates
    not held by an active bound (at a bound with the gradient pointing out),
    solved exactly from the SVD of the free columns, and projects ``x + d`` on
    the box (SciPy reflects instead).  A step that lowers the cost is kept; the radius is
    quartered when the cost fell by less than a quarter of the predicted
    reduction (or rose) and doubled when by more than three quarters at the
    radius.  It stops on the projected gradient (``gtol``, absolute), the cost
    change (``ftol``, relative), the step (``xtol``, relative) or after
    ``max_nfev`` residual calls; ``callback(x)`` after each kept step may raise
    :class:`StopIteration` (status -2).  With ``target`` (the best cost another
    start reached), a run above it whose cost fell, over its last
    :data:`RATE_STEPS` kept steps, too slowly to reach it in the evaluations it
    has left (a start creeping along a flat valley above the best optimum) stops
    (status -3).  No SciPy: this module is on the start-up
    path of ``fit`` and ``fit-rods``.

    Raises
    ------
    FitError
        The residual is not finite at the start.

    Examples
    --------
    >>> t = np.linspace(0, 1, 20)
    >>> sol = box_least_squares(lambda x: x[0] * np.exp(-x[1] * t) - 2 * np.exp(-3 * t),
    ...                         lambda x: np.column_stack([np.exp(-x[1] * t),
    ...                                                    -x[0] * t * np.exp(-x[1] * t)]),
    ...                         np.array([1.0, 1.0]), np.array([0.0, 0.0]), np.array([10.0, 2.5]))
    >>> [round(float(v), 3) for v in sol.x], sol.status > 0  # b held at its bound 2.5
    ([1.845, 2.5], True)

    (with ``b = 2.5`` the best ``a`` is ``2 sum e^{-5.5 t} / sum e^{-5 t} = 1.8451``.)
    """
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    r = residual(x)
    nfev, njev = 1, 1
    cost = 0.5 * float(r @ r)
    if not math.isfinite(cost):
        raise FitError("the residuals are not finite at the start point")
    J = jac(x)
    g = J.T @ r
    radius, status = float(np.linalg.norm(x / _coleman_li(x, g, lo, hi)[0])) or 1.0, 0
    history: list[tuple[int, float]] = [(nfev, cost)]
    while True:
        free = ~(((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0)))
        if not free.any() or float(np.max(np.abs(g[free]))) < gtol:
            status = 1
            break
        if nfev >= max_nfev:
            status = 0
            break
        scaling, extra = _coleman_li(x, g, lo, hi)
        Jh = np.vstack([J * scaling, np.diag(np.sqrt(extra))])
        h = _tr_step(Jh, np.concatenate([r, np.zeros(x.size)]), free, radius)
        step = np.clip(x + scaling * h, lo, hi) - x
        h = step / scaling
        size = float(np.linalg.norm(h))
        if size < xtol * (xtol + float(np.linalg.norm(x))):
            status = 3
            break
        r_new = residual(x + step)
        nfev += 1
        new = 0.5 * float(r_new @ r_new)
        Jsh = Jh @ h
        predicted = -(float(g @ step) + 0.5 * float(Jsh @ Jsh))
        actual = cost - new if math.isfinite(new) else -math.inf
        rho = actual / predicted if predicted > 0 else -math.inf
        if rho < 0.25:
            radius = 0.25 * size
        elif rho > 0.75 and size > 0.95 * radius:
            radius = 2.0 * radius
        if not actual > 0:
            continue
        x, r, old, cost = x + step, r_new, cost, new
        J = jac(x)
        njev += 1
        g = J.T @ r
        if callback is not None:
            try:
                callback(x)
            except StopIteration:
                status = -2
                break
        if actual < ftol * old and rho > 0.25:
            status = 2
            break
        history.append((nfev, cost))
        if target is not None and cost > target and len(history) > RATE_STEPS:
            n0, c0 = history[-1 - RATE_STEPS]
            if cost - target > (max_nfev - nfev) * (c0 - cost) / (nfev - n0):
                status = -3
                break
    return Solution(x, cost, r, status, nfev, njev, _MESSAGES[status])


# ---------------------------------------------------------------------------
# Student's t quantile (no scipy.special on the start-up path)
# ---------------------------------------------------------------------------


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 10_000):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= c * d
        if abs(c * d - 1.0) < 1e-16:
            break
    return h


def _regularised_beta(a: float, b: float, x: float, y: float) -> float:
    """``I_x(a, b)``, the regularised incomplete beta function (``y = 1 - x``, given
    separately so that neither loses digits)."""
    if x <= 0.0:
        return 0.0
    if y <= 0.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x)
                 + b * math.log(y))
    if x < (a + 1) / (a + b + 2):
        return math.exp(log_front) * _beta_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _beta_fraction(b, a, y) / b


def _t_tail(dof: float, t: float) -> float:
    """``P(T > t)`` for ``t >= 0``."""
    return 0.5 * _regularised_beta(dof / 2, 0.5, dof / (dof + t * t), t * t / (dof + t * t))


def student_t_quantile(dof: float, p: float) -> float:
    """The ``p`` quantile of Student's t distribution with ``dof`` degrees of freedom.

    The tail ``1/2 I_{dof/(dof+t^2)}(dof/2, 1/2)`` by its continued fraction,
    inverted by Newton's method on the log of the tail inside a bracket
    (bisection when Newton leaves it).  Relative accuracy about 1e-13 up to
    ``dof`` ~ 1e3, 1e-12 at 1e4, 1e-10 at 1e6 (the ``lgamma`` differences of
    the beta function's prefactor lose digits as ``dof`` grows).

    Raises
    ------
    FitError
        ``dof`` not positive or ``p`` not strictly between 0 and 1.

    Examples
    --------
    >>> round(student_t_quantile(1.0, 0.975), 10)  # Cauchy: tan(0.475 pi)
    12.7062047362
    >>> round(student_t_quantile(2.0, 0.975), 10)  # closed form 0.95 / sqrt(2 * 0.975 * 0.025)
    4.3026527297
    """
    if not (dof > 0 and math.isfinite(dof)) or not 0 < p < 1:
        raise FitError(f"Student's t quantile needs dof > 0 and 0 < p < 1, got {dof}, {p}")
    if p < 0.5:
        return -student_t_quantile(dof, 1.0 - p)
    q = 1.0 - p
    if q == 0.5:
        return 0.0
    low, high = 0.0, 1.0
    while _t_tail(dof, high) > q:
        low, high = high, 2.0 * high
    t = 0.5 * (low + high)
    log_norm = (math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2)
                - 0.5 * math.log(dof * math.pi))
    for _ in range(200):
        tail = _t_tail(dof, t)
        if tail > q:
            low = t
        else:
            high = t
        pdf = math.exp(log_norm - (dof + 1) / 2 * math.log1p(t * t / dof))
        step = (math.log(tail) - math.log(q)) * tail / pdf if tail > 0 and pdf > 0 else 0.0
        new = t + step
        if not low < new < high:
            new = 0.5 * (low + high)
        if abs(new - t) <= 1e-15 * max(t, 1e-300) or high - low <= 1e-15 * high:
            return new
        t = new
    return t


# ---------------------------------------------------------------------------
# optimisation
# ---------------------------------------------------------------------------


def _solve(residual: Residual, jac: Callable, x0: FloatArray, lo: FloatArray,
           hi: FloatArray, max_nfev: int, callback: Callable | None = None,
           optimiser: Optimiser = "trf", target: float | None = None) -> Solution:
    if optimiser == "box":
        return box_least_squares(residual, jac, x0, lo, hi, max_nfev=max_nfev,
                                 callback=callback, ftol=1e-12, xtol=1e-10, gtol=1e-10,
                                 target=target)
    if optimiser != "trf":
        raise FitError(f"unknown optimiser {optimiser!r} (expected 'box' or 'trf')")
    import inspect

    import scipy.optimize as so  # here: its import costs ~0.3-0.6 s of start-up

    opts = ({"callback": callback} if callback is not None
            and "callback" in inspect.signature(so.least_squares).parameters else {})
    sol = so.least_squares(residual, x0, jac=jac, bounds=(lo, hi), method="trf",
                           x_scale=1.0, ftol=1e-12, xtol=1e-10, gtol=1e-10,
                           max_nfev=max_nfev, **opts)
    return Solution(np.asarray(sol.x, dtype=float), float(sol.cost), sol.fun, int(sol.status),
                    int(sol.nfev), int(sol.njev or 0), str(sol.message))


#: A start that comes within this distance (every log coordinate) of an optimum
#: another start has reached is stopped there: it would only walk the same path.
MEET_RADIUS = 1e-2


def _meets(optima: list[FloatArray]) -> Callable:
    def callback(x: FloatArray) -> None:
        for opt in optima:
            if np.max(np.abs(np.asarray(x) - opt)) < MEET_RADIUS:
                raise StopIteration
    return callback


def minimise(residual: Residual, starts: Sequence[FloatArray], lo: FloatArray,
             hi: FloatArray, *, jacobian: Callable | None = None, max_nfev: int = 200,
             early_exit: bool = True, optimiser: Optimiser = "trf"
             ) -> tuple[Solution, int, tuple[float, ...], int]:
    """Least squares from every start; the best solution wins.

    With several starts and ``early_exit``, every start first runs
    :data:`FIRST_STAGE_NFEV` iterations; a start whose cost is then more than
    :data:`HOPELESS_FACTOR` times the best one's is dropped; the others run on
    from where they stopped, best first, and one that comes within
    :data:`MEET_RADIUS` (every log coordinate) of an optimum an earlier start
    reached is stopped there: it would only walk the same path (with ``"trf"``,
    SciPy >= 1.16; older SciPy runs it to the end); with ``"box"`` a start that
    cannot reach the best cost so far at its rate of descent stops too (its
    cost, a worse local optimum's, is kept).  ``optimiser``: ``"box"``
    (:func:`box_least_squares`) or ``"trf"`` (SciPy's trust-region reflective).

    Returns ``(best, iterations, final cost per start, dropped)``.
    """
    if jacobian is None:
        jac = forward_jacobian(residual)
        residual = jac.residual  # type: ignore[attr-defined]
    else:
        jac = jacobian
    iterations = 0
    if len(starts) > 1 and early_exit:
        first = [_solve(residual, jac, x, lo, hi, FIRST_STAGE_NFEV, optimiser=optimiser)
                 for x in starts]
        iterations += sum(s.njev for s in first)
        best_cost = min(s.cost for s in first)
        keep = [s.cost <= HOPELESS_FACTOR * best_cost + 1e-300 for s in first]
    else:
        first = [None] * len(starts)
        keep = [True] * len(starts)
    finals: list[float] = []
    best = None
    optima: list[FloatArray] = []
    order = sorted(range(len(starts)), key=lambda i: first[i].cost if first[i] else 0.0)
    by_index: dict[int, float] = {}
    for i in order:
        pre, go = first[i], keep[i]
        if not go:
            by_index[i] = math.inf
            continue
        if pre is not None and pre.status != 0:  # converged in the first stage
            sol = pre
        else:
            sol = _solve(residual, jac, pre.x if pre is not None else starts[i], lo, hi,
                         max_nfev, callback=_meets(optima) if early_exit else None,
                         optimiser=optimiser,
                         target=best.cost if early_exit and best is not None else None)
            iterations += sol.njev
        if sol.status == -2:  # met an optimum already reached: the same basin
            by_index[i] = math.inf
            continue
        optima.append(np.asarray(sol.x))
        by_index[i] = float(sol.cost)
        if best is None or sol.cost < best.cost:
            best = sol
    finals = [by_index[i] for i in range(len(starts))]
    assert best is not None
    return best, iterations, tuple(finals), sum(math.isinf(c) for c in finals)


# ---------------------------------------------------------------------------
# uncertainty and identifiability
# ---------------------------------------------------------------------------


def information_criteria(rss: float, n: int, k: int) -> tuple[float, float, float]:
    """``(AIC, AICc, BIC)`` of a Gaussian least-squares fit with ``k`` parameters.

    >>> [round(v, 3) for v in information_criteria(2.0, 100, 3)]  # 100 ln 0.02 + 2k ...
    [-385.202, -384.952, -377.387]
    """
    loglik = n * math.log(max(rss, 1e-300) / n)
    aic = loglik + 2 * k
    aicc = aic + (2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf)
    return aic, aicc, loglik + k * math.log(n)


def _default_null(v: FloatArray, big: NDArray[np.bool_], coords: Sequence[Coordinate]) -> str:
    names = [c.name for c, b in zip(coords, big, strict=True) if b]
    lead = max((i for i in range(len(coords)) if big[i]), key=lambda i: abs(v[i]))
    terms = " ".join(f"{v[i] / v[lead]:+.3g} {coords[i].text}" for i in range(len(coords))
                     if big[i])
    return (f"{', '.join(names)} are not identifiable: moving along ({terms}) leaves the "
            "fit unchanged")


def _null_directions(J: FloatArray, coords: Sequence[Coordinate], describe_null: Callable
                     ) -> tuple[FloatArray, FloatArray, FloatArray, list[int],
                                NDArray[np.bool_], list[str]]:
    p = J.shape[1]
    norms = np.linalg.norm(J, axis=0)
    safe = np.where(norms <= 1e-300, 1.0, norms)
    if p:
        _, sv, Vt = np.linalg.svd(J / safe, full_matrices=False)
    else:
        sv, Vt = np.zeros(0), np.zeros((0, 0))
    smax = float(sv[0]) if sv.size else 0.0
    null = [i for i in range(sv.size) if smax == 0 or sv[i] < NULL_TOL * smax]
    unseen = np.zeros(p, dtype=bool)
    problems = []
    for i in null:
        w = Vt[i]  # unit vector in the column-scaled coordinates
        # any component on a null direction: no finite variance (1e-4 is far
        # above the rounding noise of the SVD)
        big = np.abs(w) > 1e-4
        unseen |= big
        problems.append(describe_null(w / safe, big, coords))
    return sv, Vt, safe, null, unseen, problems


def _estimate(c: Coordinate, value: float, se: float, tq: float, at_bound: bool) -> Estimate:
    if not c.log:
        return Estimate(c.name, value, se, value - tq * se, value + tq * se, c.unit, at_bound)
    if not math.isfinite(se):
        return Estimate(c.name, value, math.inf, -math.inf if value < 0 else 0.0,
                        math.inf if value > 0 else 0.0, c.unit, at_bound, math.inf)
    with np.errstate(over="ignore"):
        a, b = value * float(np.exp(-tq * se)), value * float(np.exp(tq * se))
    return Estimate(c.name, value, abs(value) * se, min(a, b), max(a, b), c.unit, at_bound,
                    float(se))


def assess(jacobian: FloatArray, residuals: FloatArray, coordinates: Sequence[Coordinate],
           values: Sequence[float], *, at_bound: Sequence[bool] | None = None,
           confidence: float = 0.95, errors: Errors = "ar1",
           describe_null: Callable | None = None, subject: str = "card") -> Assessment:
    """Standard errors, intervals, correlations and the identifiability verdict.

    Parameters
    ----------
    jacobian : ndarray, shape (n, p)
        Derivative of the model (or residual) in the reporting coordinates
        (log of each ``log`` coordinate, the value of the others).
    residuals : ndarray, shape (n,)
    coordinates : sequence of Coordinate
    values : sequence of float
        Values of the coordinates (not their logarithms).
    at_bound : sequence of bool, optional
        Coordinates that ended on a bound (a problem in the verdict).
    errors : {"ar1", "white"}
        ``ar1``: variance widened by ``(1 + r1) / (1 - r1)``, ``r1`` the lag-1
        (circular) autocorrelation of the residuals.
    describe_null : callable, optional
        ``(direction, involved, coordinates) -> str`` for a null direction.
    """
    J = np.asarray(jacobian, dtype=float)
    resid = np.asarray(residuals, dtype=float)
    coords = tuple(coordinates)
    n, p = resid.size, len(coords)
    at_bound = list(at_bound) if at_bound is not None else [False] * p
    rss = float(resid @ resid)
    sv, Vt, safe, null, unseen, problems = _null_directions(J.reshape(n, p), coords,
                                                            describe_null or _default_null)
    rank = p - len(null)
    r1 = float(np.dot(resid, np.roll(resid, 1)) / max(rss, 1e-300)) if n > 2 else 0.0
    inflation = (1 + r1) / (1 - r1) if errors == "ar1" and 0 < r1 < 1 else 1.0
    inflation = min(inflation, float(n))
    dof = max(1.0, float(n - rank))
    # Student's t quantile (scipy.stats costs ~0.5 s to import, scipy.special ~0.3 s)
    tq = student_t_quantile(dof, 0.5 + confidence / 2)
    if p:
        keep = [i for i in range(sv.size) if i not in null]
        cov = ((Vt[keep].T / sv[keep] ** 2) @ Vt[keep]) / np.outer(safe, safe)
        cov *= rss / dof * inflation
    else:
        cov = np.zeros((0, 0))
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    se[unseen] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr[unseen, :] = np.nan
    corr[:, unseen] = np.nan
    corr[np.diag_indices(p)] = np.where(unseen, np.nan, 1.0)
    estimates = tuple(_estimate(c, float(v), float(s), tq, bool(b))
                      for c, v, s, b in zip(coords, values, se, at_bound, strict=True))
    se_white = se / math.sqrt(inflation)
    problems += _parameter_problems(estimates, se_white, unseen, corr, confidence)
    notes, loose = _notes(estimates, r1, inflation, tq, confidence, subject)
    aic, aicc, bic = information_criteria(rss, n, rank + 1)
    smax = float(sv[0]) if sv.size else 0.0
    return Assessment(coords, estimates, corr, sv / smax if smax else sv, rank, n, dof, rss,
                      r1, inflation, confidence, errors, not problems, tuple(problems),
                      tuple(notes), tuple(loose), aic, aicc, bic)


def _parameter_problems(estimates: Sequence[Estimate], se_white: FloatArray,
                        unseen: NDArray[np.bool_], corr: FloatArray, confidence: float
                        ) -> list[str]:
    problems = []
    for i, e in enumerate(estimates):
        if unseen[i]:
            continue
        if e.at_bound:
            problems.append(f"{e.name} ended on its bound ({e.value:.4g}): the data do not "
                            "determine it within the bounds")
        elif e.log_stderr is not None and se_white[i] > MAX_LOG_STDERR:
            problems.append(f"{e.name} is practically not determined: relative standard "
                            f"error {se_white[i]:.3g} even for white residuals (its "
                            f"{100 * confidence:g}% CI spans {e.ci_low:.3g} to "
                            f"{e.ci_high:.3g})")
    p = len(estimates)
    for i in range(p):
        for j in range(i + 1, p):
            if abs(corr[i, j]) > MAX_CORRELATION:
                problems.append(f"{estimates[i].name} and {estimates[j].name} are not "
                                f"separately identifiable (correlation {corr[i, j]:+.4f}): "
                                "only a combination is determined")
    return problems


def _notes(estimates: Sequence[Estimate], r1: float, inflation: float, tq: float,
           confidence: float, subject: str) -> tuple[list[str], list[str]]:
    notes = []
    if inflation > 4:
        notes.append(f"The residuals are strongly correlated in time (lag-1 autocorrelation "
                     f"{r1:.3f}): they are model mismatch rather than measurement noise; the "
                     f"standard errors are inflated by {math.sqrt(inflation):.3g} for it, and "
                     "even so they describe how well the data pin this model down, not how "
                     "right the model is.")
    loose = [e.name for e in estimates if e.log_stderr is not None
             and math.isfinite(e.log_stderr) and 2 * tq * e.log_stderr > math.log(100)]
    if loose:
        notes.append(f"Poorly determined: {', '.join(loose)} (the {100 * confidence:g}% "
                     "interval spans more than a factor of 100); read their values as one "
                     f"description of this {subject}, not as measurements.")
    return notes, loose


# ---------------------------------------------------------------------------
# all in one
# ---------------------------------------------------------------------------


def fit_log_parameters(
    residual: Residual,
    *,
    names: Sequence[str],
    starts: Sequence[Sequence[float]],
    units: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    jacobian: Callable | None = None,
    n_starts: int = 1,
    seed: int = 0,
    screen: bool = False,
    early_exit: bool = True,
    optimiser: Optimiser = "trf",
    confidence: float = 0.95,
    errors: Errors = "ar1",
    subject: str = "data set",
) -> LogFit:
    """Fit positive parameters ``exp(theta)`` minimising ``sum(residual(theta)**2)``.

    Parameters
    ----------
    residual : callable
        ``theta -> residuals`` (``theta`` the logarithms of the parameters).
    names : sequence of str
    starts : sequence of sequences of float
        Start values (not logarithms), the first being the main start.
    units : sequence of str, optional
    bounds : mapping name -> (low, high), optional
        Default: each main start / 1e4 to * 1e4.
    jacobian : callable, optional
        ``theta -> d residual / d theta``; default forward differences while
        optimising, central differences for the assessment.
    n_starts, seed, screen :
        Random starts and screening (see :func:`start_points`).
    early_exit : bool
        Drop hopeless starts after a short first stage (see :func:`minimise`).
    optimiser : {"trf", "box"}
        SciPy's trust-region reflective (imported when used) or
        :func:`box_least_squares`.
    confidence, errors :
        See :func:`assess`.

    Returns
    -------
    LogFit
        With its :class:`Assessment` (coordinates: the log-parameters).
    """
    names = tuple(names)
    units = tuple(units) if units is not None else ("",) * len(names)
    if not starts:
        raise FitError("no start values")
    main = dict(zip(names, (float(v) for v in starts[0]), strict=True))
    for name, value in main.items():
        if not (value > 0 and math.isfinite(value)):
            raise FitError(f"{name!r} starts at {value:g}; fitting in log space needs a "
                           "positive start")
    lo, hi = log_bounds(names, main, bounds or {})
    counter = [0]

    def counted(theta: FloatArray) -> FloatArray:
        counter[0] += 1
        return residual(theta)

    extra = [np.log(np.asarray(s, dtype=float)) for s in starts[1:]]
    theta0 = np.log(np.array([main[n] for n in names]))
    pts = start_points(counted, theta0, lo, hi, n_starts=n_starts, seed=seed, screen=screen,
                       extra=extra)
    best, iterations, finals, dropped = minimise(counted, pts, lo, hi, jacobian=jacobian,
                                                 early_exit=early_exit, optimiser=optimiser)
    theta = best.x
    r = counted(theta)
    J = (jacobian or central_jacobian(counted))(theta)
    coords = [Coordinate(n, u) for n, u in zip(names, units, strict=True)]
    at = [bool(theta[i] <= lo[i] + 1e-6 or theta[i] >= hi[i] - 1e-6) for i in range(theta.size)]
    a = assess(J, r, coords, np.exp(theta), at_bound=at, confidence=confidence, errors=errors,
               subject=subject)
    return LogFit(names, units, theta, r, float(r @ r) / 2, iterations, counter[0],
                  str(best.message), finals, dropped, a)
