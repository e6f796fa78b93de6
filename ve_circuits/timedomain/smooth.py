"""The smooth nonlinear laws and their engine: ``x' = f(x, u)`` on an implicit integrator.

A network with smooth nonlinear elements (netlist/smooth.py) is, element by element:

* a linear rest ``x' = A x + Bu u + Bv v``, ``y = C x + Du u + Dv v``, where ``v`` are the
  values of the sources that stand in for the nonlinear elements (a force or flow source
  for a spring, dashpot or orifice, a pressure source for a gas chamber) and ``y`` the
  variable each element's law reads (a relative velocity, a pressure drop, a flow);
* the laws: a spring's stretch ``e`` (``e' = w``) gives its force ``f(e)``; a gas
  chamber's stored volume ``q`` (``q' = Q``) its pressure ``p(q)``; a dashpot's force is
  ``f(w)`` and an orifice's flow ``Q(dp)`` -- algebraic, solved by Newton's method when
  ``y`` depends on ``v`` itself (``Dv`` not zero).

:func:`simulate_smooth_system` integrates the whole with :func:`scipy.integrate.solve_ivp`
(Radau: implicit Runge-Kutta of order 5 with error control) and the Jacobian of
``f`` from the laws' derivatives (:meth:`SmoothSystem.jacobian`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ve_circuits.errors import AnalysisError, NumericalError
from ve_circuits.units import STANDARD_ATMOSPHERE

__all__ = ["ATMOSPHERE", "ATOL", "RTOL", "SmoothLaw", "SmoothResult", "SmoothSystem",
           "simulate_smooth_system", "table_curve"]

ATMOSPHERE = STANDARD_ATMOSPHERE  #: [Pa]: gauge + this = absolute (units.py)
RTOL = 1e-9  #: the integrator's default relative tolerance
ATOL = 1e-12  #: its default absolute tolerance (SI units of each state)
_NEWTON_ITERATIONS = 50


def table_curve(params) -> object:
    """The curve a ``table=`` law follows between its first and last points: the monotone
    cubic (PCHIP, :class:`scipy.interpolate.PchipInterpolator`) through the flat
    ``(x0, y0, x1, y1, ...)`` numbers; beyond the ends the law goes on straight with the
    end slopes (the engine's value and slope, the deck's B-source, the stored energy).

    >>> f = table_curve((0.0, 0.0, 1.0, 1.0, 2.0, 4.0))
    >>> float(f(1.0)), bool(f(0.5, 1) > 0)
    (1.0, True)
    """
    from scipy.interpolate import PchipInterpolator

    pts = np.asarray(params, dtype=float).reshape(-1, 2)
    return PchipInterpolator(pts[:, 0], pts[:, 1])


@dataclass(frozen=True)
class SmoothLaw:
    """One element's law.

    ``kind``: ``"spring"`` (force of stretch), ``"dashpot"`` (force of velocity),
    ``"orifice"`` (flow of pressure drop, ``dp = lam Q + k Q|Q|``) or ``"gas"``
    (pressure of stored volume, ``P (V - q)^n = P0 V^n`` absolute).  ``form`` is
    ``"POLY"``, ``"TABLE"``, ``"ORIFICE"`` or ``"GAS"``; ``params`` its numbers.

    >>> law = SmoothLaw("E1", "spring", "POLY", (2.0, 0.0, 1.0))
    >>> law.value(0.5), law.slope(0.5)
    (1.125, 2.75)
    """

    name: str
    kind: str
    form: str
    params: tuple[float, ...]
    _pchip: object = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.form == "TABLE":
            object.__setattr__(self, "_pchip", table_curve(self.params))

    @property
    def stateful(self) -> bool:
        """Its law reads a state of its own (a spring's stretch, a chamber's volume)."""
        return self.kind in ("spring", "gas")

    def _table(self, x: float, derivative: bool) -> float:
        pts = self.params
        lo, hi = pts[0], pts[-2]
        f = self._pchip
        if lo <= x <= hi:
            return float(f(x, 1) if derivative else f(x))
        end = lo if x < lo else hi
        slope = float(f(end, 1))
        return slope if derivative else float(f(end)) + slope * (x - end)

    def value(self, x: float) -> float:
        """Force [N] (spring, dashpot), flow [m^3/s] (orifice) or gauge pressure [Pa] (gas)."""
        p = self.params
        if self.form == "TABLE":
            return self._table(x, False)
        if self.kind == "spring":
            return sum(c * x ** (i + 1) for i, c in enumerate(p))
        if self.kind == "dashpot":
            return math.copysign(sum(c * abs(x) ** (i + 1) for i, c in enumerate(p)), x)
        if self.kind == "orifice":
            k, lam = p
            a = abs(x)  # Q = 2|dp| / (lam + sqrt(lam^2 + 4 k |dp|)): no cancellation
            if a == 0:
                return 0.0
            return math.copysign(2 * a / (lam + math.sqrt(lam * lam + 4 * k * a)), x)
        volume, p0, n = p
        if not x < volume:
            raise AnalysisError(f"gas chamber {self.name}: the liquid has filled its gas volume "
                                f"({x:.6g} of {volume:.6g} m^3): the pressure is infinite")
        return (p0 + ATMOSPHERE) * (volume / (volume - x)) ** n - ATMOSPHERE

    def slope(self, x: float) -> float:
        """The law's derivative; an orifice without a laminar part has an infinite slope at
        zero flow, so there it is taken at ``|dp| = 1 Pa`` (only the Jacobian sees it)."""
        p = self.params
        if self.form == "TABLE":
            return self._table(x, True)
        if self.kind == "spring":
            return sum((i + 1) * c * x ** i for i, c in enumerate(p))
        if self.kind == "dashpot":
            return sum((i + 1) * c * abs(x) ** i for i, c in enumerate(p))
        if self.kind == "orifice":
            k, lam = p
            q = abs(self.value(max(abs(x), 0.0 if lam > 0 else 1.0)))
            return 1.0 / (lam + 2 * k * q)
        volume, _, n = p
        return n * (self.value(x) + ATMOSPHERE) / (volume - x)


@dataclass(frozen=True)
class SmoothSystem:
    """The linear rest and the laws (see the module docstring).

    ``Cy``, ``Duy``, ``Dvy``: the rows of ``y`` the laws read (one per law);
    ``Co``, ``Duo``, ``Dvo``: the outputs; ``signs``: each law's value enters its
    source times this (a spring's force pushes its node a by ``-f``).
    """

    A: np.ndarray
    Bu: np.ndarray
    Bv: np.ndarray
    Cy: np.ndarray
    Duy: np.ndarray
    Dvy: np.ndarray
    Co: np.ndarray
    Duo: np.ndarray
    Dvo: np.ndarray
    laws: tuple[SmoothLaw, ...]
    signs: np.ndarray
    state_signs: np.ndarray  # s' = state_sign * y for the stateful laws

    def __post_init__(self) -> None:
        stateful = [j for j, law in enumerate(self.laws) if law.stateful]
        alg = [j for j, law in enumerate(self.laws) if not law.stateful]
        object.__setattr__(self, "_stateful", stateful)
        object.__setattr__(self, "_alg", alg)
        object.__setattr__(self, "_loop", bool(alg) and bool(self.Dvy[np.ix_(alg, alg)].any()))

    @property
    def stateful(self) -> list[int]:
        """The laws with a state of their own (springs, gas chambers), in state order."""
        return self._stateful

    def sources(self, z: np.ndarray, u: np.ndarray, guess: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """The sources' values ``v`` and the laws' slopes at state ``z`` and input ``u``."""
        n = self.A.shape[0]
        x, s = z[:n], z[n:]
        laws = self.laws
        v = np.zeros(len(laws)) if guess is None else guess.copy()
        slopes = np.zeros(len(laws))
        stateful = self.stateful
        for k, j in enumerate(stateful):
            v[j] = self.signs[j] * laws[j].value(s[k])
            slopes[j] = self.signs[j] * laws[j].slope(s[k])
        alg = self._alg
        if not alg:
            return v, slopes
        base = self.Cy @ x + self.Duy @ u
        for _ in range(_NEWTON_ITERATIONS):
            y = base + self.Dvy @ v
            target = np.array([self.signs[j] * laws[j].value(y[j]) for j in alg])
            slope = np.array([self.signs[j] * laws[j].slope(y[j]) for j in alg])
            slopes[alg] = slope
            residual = v[alg] - target
            if not self._loop or np.all(np.abs(residual) <= 1e-13 * (np.abs(target) + 1e-300)):
                v[alg] = target
                return v, slopes
            J = np.eye(len(alg)) - slope[:, None] * self.Dvy[np.ix_(alg, alg)]
            v[alg] -= np.linalg.solve(J, residual)
        raise AnalysisError("the smooth elements' algebraic loop (a dashpot or orifice whose "
                            "own force or flow sets its velocity or pressure drop) did not "
                            f"converge in {_NEWTON_ITERATIONS} Newton iterations")

    def rhs(self, z: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        n = self.A.shape[0]
        dx = self.A @ z[:n] + self.Bu @ u + self.Bv @ v
        y = self.Cy @ z[:n] + self.Duy @ u + self.Dvy @ v
        ds = self.state_signs * y[self.stateful]
        return np.concatenate((dx, ds))

    def jacobian(self, z: np.ndarray, u: np.ndarray, v: np.ndarray, slopes: np.ndarray
                 ) -> np.ndarray:
        """``df/dz`` from the laws' slopes: ``dv/dz`` through the algebraic laws."""
        n, m = self.A.shape[0], len(self.laws)
        nz = z.size
        stateful, alg = self._stateful, self._alg
        dv = np.zeros((m, nz))
        for k, j in enumerate(stateful):
            dv[j, n + k] = slopes[j]
        if alg:
            rhs = self.Cy[alg] @ np.eye(n, nz) + self.Dvy[np.ix_(alg, stateful)] @ dv[stateful]
            J = np.eye(len(alg)) - slopes[alg][:, None] * self.Dvy[np.ix_(alg, alg)]
            dv[alg] = np.linalg.solve(J, slopes[alg][:, None] * rhs)
        top = np.hstack((self.A, np.zeros((n, nz - n)))) + self.Bv @ dv
        dy = np.hstack((self.Cy, np.zeros((m, nz - n)))) + self.Dvy @ dv
        return np.vstack((top, self.state_signs[:, None] * dy[stateful]))


@dataclass(frozen=True)
class SmoothResult:
    """States ``z`` (N, n + stateful laws), outputs ``y``, sources ``v`` and the laws'
    reads on the grid ``t``; ``engine`` names the method and tolerances; ``calls`` the
    right-hand sides the integrator asked for."""

    t: np.ndarray
    z: np.ndarray
    y: np.ndarray
    v: np.ndarray
    reads: np.ndarray
    engine: str
    calls: int


def _finite(x: np.ndarray, time: float, what: str) -> np.ndarray:
    """``x``, refused when a term left floating point's range (the integrator would go on
    with it, or fail inside with no reason a user can act on).

    >>> _finite(np.ones(2), 0.0, "its right-hand side").tolist()
    [1.0, 1.0]
    """
    if not np.all(np.isfinite(x)):
        raise NumericalError(f"the smooth engine's {what[4:]} left floating point's range (inf "
                             f"or nan) at t = {time:.6g} s: a source, start or law too large "
                             "for it (check the waveforms' amplitudes and the units)")
    return x


def simulate_smooth_system(system: SmoothSystem, t: np.ndarray,
                           u: Callable[[float], np.ndarray], *, z0: np.ndarray,
                           rtol: float = RTOL, atol: float = ATOL,
                           max_steps: int = 2_000_000) -> SmoothResult:
    """Integrate ``system`` over the grid ``t`` from ``z0`` with inputs ``u(t)``.

    Radau (:func:`scipy.integrate.solve_ivp`) with the analytic Jacobian, ``rtol`` and
    ``atol`` (on every state, in its SI unit).

    Raises
    ------
    AnalysisError
        Tolerances out of range, the integration failed (a gas chamber filled, a step
        too small), or more than ``max_steps`` right-hand sides were asked for.

    Examples
    --------
    A 1 kg mass on a hardening spring ``f = e + e^3``, released from rest at 0.5 m:
    its energy ``v^2/2 + e^2/2 + e^4/4`` stays at its start.

    >>> law = SmoothLaw("K1", "spring", "POLY", (1.0, 0.0, 1.0))
    >>> z = np.zeros((1, 1))
    >>> sys_ = SmoothSystem(np.zeros((1, 1)), np.zeros((1, 0)), np.array([[-1.0]]),
    ...                     np.array([[1.0]]), np.zeros((1, 0)), np.zeros((1, 1)),
    ...                     np.zeros((0, 1)), np.zeros((0, 0)), np.zeros((0, 1)),
    ...                     (law,), np.array([1.0]), np.array([1.0]))
    >>> r = simulate_smooth_system(sys_, np.linspace(0, 3, 4), lambda t: np.zeros(0),
    ...                            z0=np.array([0.0, 0.5]))
    >>> e, v = r.z[:, 1], r.z[:, 0]
    >>> bool(np.allclose(v**2 / 2 + e**2 / 2 + e**4 / 4, 0.5**2 / 2 + 0.5**4 / 4, rtol=1e-8))
    True
    """
    from scipy.integrate import solve_ivp

    if not (1e-14 <= rtol <= 1e-2 and 0 < atol <= 1.0):
        raise AnalysisError(f"tolerances rtol {rtol:g} (1e-14 to 1e-2) and atol {atol:g} "
                            "(> 0, <= 1) are out of range")
    calls = [0]
    last = [None]

    memo: list = [None, None]

    def inputs(time: float) -> np.ndarray:
        if memo[0] != time:  # the Jacobian and the right-hand side ask at the same times
            memo[0], memo[1] = time, u(time)
        return memo[1]

    def fun(time, z):
        calls[0] += 1
        if calls[0] > max_steps:
            raise AnalysisError(f"the smooth engine asked for more than {max_steps:,} "
                                "right-hand sides: a stiffer or longer run than its budget")
        uu = inputs(time)
        v, _ = system.sources(z, uu, last[0])
        last[0] = v
        return _finite(system.rhs(z, uu, v), time, "its right-hand side")

    def jac(time, z):
        uu = inputs(time)
        v, slopes = system.sources(z, uu, last[0])
        return _finite(system.jacobian(z, uu, v, slopes), time, "its Jacobian")

    with np.errstate(over="ignore", invalid="ignore"):  # a term past range: refused here
        try:
            sol = solve_ivp(fun, (float(t[0]), float(t[-1])), np.asarray(z0, dtype=float),
                            method="Radau", t_eval=t, jac=jac, rtol=rtol, atol=atol)
        except ValueError as err:  # its own step sizes overflowed (a derivative ~1e300)
            if "inf" not in str(err):
                raise
            raise NumericalError(
                "the smooth engine's steps left floating point's range (inf or nan inside "
                "the integrator): a source, start or law too large for it (check the "
                "waveforms' amplitudes and the units)") from None
    if not sol.success:
        raise AnalysisError(f"the smooth engine stopped at t = {sol.t[-1]:.6g} s: "
                            f"{sol.message}")
    z = sol.y.T
    m = len(system.laws)
    vs, reads = np.zeros((t.size, m)), np.zeros((t.size, m))
    ys = np.zeros((t.size, system.Co.shape[0]))
    n = system.A.shape[0]
    for i, (time, zi) in enumerate(zip(t, z, strict=True)):
        uu = u(time)
        vs[i], _ = system.sources(zi, uu)
        ys[i] = system.Co @ zi[:n] + system.Duo @ uu + system.Dvo @ vs[i]
        reads[i] = system.Cy @ zi[:n] + system.Duy @ uu + system.Dvy @ vs[i]
    engine = (f"smooth engine: scipy Radau (implicit Runge-Kutta, order 5, error control), "
              f"rtol {rtol:g}, atol {atol:g}; analytic Jacobian; {sol.nfev} right-hand sides, "
              f"{sol.njev} Jacobians")
    return SmoothResult(t, z, ys, vs, reads, engine, int(sol.nfev))
