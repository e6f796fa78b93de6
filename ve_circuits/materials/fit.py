"""Fits to material data: Prony series and any network, with honest uncertainty.

Models
------
* ``prony`` with ``n`` arms -- for relaxation data and DMA sweeps the
  generalized Maxwell (Wiechert) model, parameters ``Einf, E1, tau1, ...``::

      G(t)   = Einf + sum E_i exp(-t/tau_i)
      E'(w)  = Einf + sum E_i (w tau_i)^2 / (1 + (w tau_i)^2)
      E''(w) =        sum E_i  w tau_i    / (1 + (w tau_i)^2)

  for creep data the generalized Kelvin model (spring ``E0`` and ``n``
  Kelvin units ``E_j || eta_j``), parameters ``E0, E1, lambda1, ...``::

      J(t) = 1/E0 + sum (1 - exp(-t/lambda_j)) / E_j

  The dashpots follow as ``eta_i = E_i tau_i`` (``E_j lambda_j``).
* any network (a netlist or a library model name such as ``ZENER``): its
  free parameters, through its exact operator ``E(s) = Q(s)/P(s)``
  (:mod:`ve_circuits.materials.functions`), G and J by partial fractions.

Units: data are in Pa (and s); the fitted springs are moduli in Pa and the
dashpots viscosities in Pa s -- the network with unit geometry (area/length
= 1 m).  For a specimen of area A and length L the network's springs in N/m
are the moduli times A/L.

Method
------
Residuals are ``log(model) - log(data)`` (relative errors, fair over decades;
for DMA E' and E'' together), least squares in the logarithms of the
parameters by the shared machinery of :mod:`ve_circuits.fitting`
(multi-start, bounds, covariance, Student t intervals, identifiability from
the Jacobian's singular vectors, AIC/AICc/BIC).  The arms are reported in
increasing relaxation time.

How many arms
-------------
Two relaxation times closer than about a decade cannot be told apart by
data, and an arm outside the data's span is not seen at all: a span of ``D``
decades supports at most ``floor(D) + 1`` arms (:func:`max_arms`); more is
refused with that reason.  With ``arms="auto"`` every count from 1 to that
limit (and the arm budget :data:`MAX_ARMS`) is fitted and the smallest BIC
wins; the table of all counts is kept, and when the winner is the largest
count tried the verdict says the choice was capped.  Each count starts from
times spread evenly in log over the span with moduli from a non-negative
linear least-squares fit (``scipy.optimize.lsq_linear``), then all moduli
and times are refined together.  The grid fit keeps the equilibrium modulus
at or below the data's rubbery end (:func:`rubbery_end`); the refinement may
take it up to :data:`RUBBERY_SLACK` times that (noise), and the report warns
whenever it ends above.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from numpy.typing import NDArray
from scipy.optimize import least_squares, lsq_linear

from ve_circuits.analysis.statespace import s
from ve_circuits.fitting import (
    Coordinate,
    FitError,
    LogFit,
    assess,
    fit_log_parameters,
    information_criteria,
)
from ve_circuits.materials.data import MaterialData
from ve_circuits.materials.functions import material_functions
from ve_circuits.netlist.parser import Netlist

__all__ = ["MAX_ARMS", "ArmCount", "MaterialFit", "fit_network", "fit_prony",
           "max_arms"]

FloatArray = NDArray[np.float64]
#: Up to this many counts every one is refined; beyond, the :data:`REFINED` best by the
#: BIC of the grid fit (each count's grid fit costs milliseconds, a refinement ~0.1-1 s).
ALL_REFINED = 8
REFINED = 2
#: The refinement's bound on E_inf, as a multiple of the data's rubbery end.
RUBBERY_SLACK = 1.5
#: The default arm budget (a 2n+1-parameter fit per count; ``--max-arms`` raises it).
MAX_ARMS = 200
_TINY = 1e-300


def max_arms(decades: float) -> int:
    """Arms a span of ``decades`` supports: about one per decade, ``floor(D) + 1``.

    >>> max_arms(2.0), max_arms(6.0), max_arms(0.5)
    (3, 7, 1)
    """
    return math.floor(decades + 1e-9) + 1


@dataclass(frozen=True)
class ArmCount:
    """One row of the arm-count table: ``n`` arms, its fit's BIC, AICc and verdict.

    ``refined=False``: the figures are the log-grid fit's (times fixed), and
    ``identifiable`` is not assessed (``None``).
    """

    n: int
    bic: float
    aicc: float
    rms_log: float
    identifiable: bool | None
    refined: bool = True


@dataclass(frozen=True)
class MaterialFit:
    """A fit to material data.

    ``names``/``values``/``units`` are the fitted parameters; ``fit`` the
    shared :class:`~ve_circuits.fitting.LogFit` (estimates, intervals,
    verdict); ``rms_log`` the rms of ``log(model/data)`` (0.01 = 1 %).
    """

    model: str
    data: MaterialData = field(repr=False)
    names: tuple[str, ...]
    units: tuple[str, ...]
    fit: LogFit = field(repr=False)
    rms_log: float
    arms: int | None = None
    table: tuple[ArmCount, ...] = ()
    _predict: object = field(default=None, repr=False, compare=False)
    notes: tuple[str, ...] = ()

    @property
    def values(self) -> dict[str, float]:
        return dict(zip(self.names, self.fit.values, strict=True))

    @property
    def identifiable(self) -> bool:
        return bool(self.fit.assessment.identifiable)

    @property
    def verdict(self) -> str:
        a = self.fit.assessment
        if a.identifiable:
            text = (f"All {len(self.names)} parameters are identifiable from these data "
                    f"(smallest relative singular value {a.singular_values[-1]:.2g}).")
        else:
            text = "Not identifiable:\n- " + "\n- ".join(a.problems)
        return "\n".join([text, *a.notes, *self.notes])

    def predict(self, x: FloatArray) -> tuple[FloatArray, ...]:
        """Model values at ``x`` (times [s] or rad/s): ``(G,)``, ``(J,)`` or ``(E', E'')``."""
        return self._predict(np.log(np.array(self.fit.values)), np.asarray(x, dtype=float))

    def report(self) -> str:
        d = self.data
        what = {"relaxation": "relaxation modulus G(t)", "creep": "creep compliance J(t)",
                "dma": "storage and loss moduli E'(w), E''(w)"}[d.kind]
        lines = [f"fit of {self.model} to the {what} of {d.source} ({len(d)} points, "
                 f"{d.decades:.2g} decades; file units {', '.join(d.units) or 'SI'})",
                 f"rms misfit {100 * self.rms_log:.3g} % (log residuals)"]
        if self.table:
            lines.append("arms  BIC         AICc        rms %    identifiable")
            for row in self.table:
                mark = " <" if row.n == self.arms else ""
                verdict = ("yes" if row.identifiable else "no") if row.refined else \
                    "(grid fit)"
                lines.append(f"{row.n:4d}  {row.bic:10.2f}  {row.aicc:10.2f}  "
                             f"{100 * row.rms_log:7.3g}  {verdict}{mark}")
        conf = 100 * self.fit.assessment.confidence
        lines.append(f"parameter      value         {conf:g}% interval              unit"
                     "      in the file's units")
        for e in self.fit.assessment.estimates:
            lines.append(f"{e.name:10s} {e.value:12.5g}   [{e.ci_low:10.4g}, {e.ci_high:10.4g}]"
                         f"   {e.unit:8s}  {_file_units(d, e.value, e.unit)}")
        for name, value, unit in self.derived():
            lines.append(f"{name:10s} {value:12.5g}   (derived)                   {unit:8s}  "
                         f"{_file_units(d, value, unit)}")
        lines.append("moduli in Pa, viscosities in Pa*s: the network with area/length = 1 m")
        lines.append(self.verdict)
        lines += self.plausibility()
        return "\n".join(lines)

    def plausibility(self) -> list[str]:
        """Warnings about fitted times the data do not reach (Prony fits)."""
        d, out = self.data, []
        lo, hi = (d.x.min(), d.x.max()) if d.kind != "dma" else (1 / d.x.max(), 1 / d.x.min())
        for name, value in self.values.items():
            if name.startswith(("tau", "lambda")) and not lo <= value <= hi:
                out.append(f"Warning: {name} = {value:.3g} s is outside the times the data "
                           f"reach ({lo:.3g} to {hi:.3g} s): extrapolated, not measured.")
        const = self.values.get("Einf")
        if const is not None and const > rubbery_end(d):
            out.append(f"Warning: Einf = {const:.4g} Pa is above the data's rubbery end "
                       f"({rubbery_end(d):.4g} Pa, the lowest modulus measured) by "
                       f"{100 * (const / rubbery_end(d) - 1):.2g} %: within the noise, or the "
                       "data do not reach equilibrium.")
        return out

    def derived(self) -> list[tuple[str, float, str]]:
        """The dashpots of a Prony fit, ``eta_i = E_i tau_i``."""
        v = self.values
        out = []
        for name in self.names:
            if name.startswith(("tau", "lambda")):
                i = name.removeprefix("tau").removeprefix("lambda")
                out.append((f"eta{i}", v[f"E{i}"] * v[name], "Pa*s"))
        return out

    def netlist(self) -> str:
        """The fitted Prony series as a netlist (``GMAXWELLn``; ``GKELVINn`` for creep) between
        node ``a`` and the frame, values to 17 digits; moduli in Pa (area/length = 1 m).

        The subcircuit is written out (any ``n``); a fluid fit is a ``GMAXWELLFn``.
        """
        from ve_circuits.materials.library import (
            generalized_kelvin,
            generalized_maxwell,
            generalized_maxwell_fluid,
        )

        if self.arms is None:
            raise FitError("netlist() is for Prony fits (a network fit is its own netlist)")
        v, n = self.values, self.arms
        creep, fluid = self.data.kind == "creep", "Einf" not in v and "E0" not in v
        kind = "GKELVIN" if creep else "GMAXWELLF" if fluid else "GMAXWELL"
        key = "lambda" if creep else "tau"
        args = [] if fluid else [f"E0={v['E0']!r}" if creep else f"Einf={v['Einf']!r}"]
        for i in range(1, n + 1):
            args.append(f"E{i}={v[f'E{i}']!r} eta{i}={v[f'E{i}'] * v[f'{key}{i}']!r}")
        body = generalized_kelvin(n) if creep else generalized_maxwell_fluid(n) if fluid \
            else generalized_maxwell(n)
        return (f".title {self.model} fitted to {self.data.source}\n{body}\n"
                f"X1 a 0 {kind}{n} {' '.join(args)}\n")

    def to_json(self) -> dict[str, object]:
        a = self.fit.assessment
        return {
            "model": self.model, "data": self.data.source, "kind": self.data.kind,
            "points": len(self.data), "decades": self.data.decades, "arms": self.arms,
            "rms_log": self.rms_log, "identifiable": a.identifiable,
            "problems": list(a.problems), "notes": list(a.notes),
            "parameters": [{"name": e.name, "value": e.value, "unit": e.unit,
                            "ci_low": _finite(e.ci_low), "ci_high": _finite(e.ci_high),
                            "at_bound": e.at_bound} for e in a.estimates],
            "derived": [{"name": n, "value": v, "unit": u} for n, v, u in self.derived()],
            "aic": a.aic, "aicc": a.aicc, "bic": a.bic,
            "table": [{"arms": r.n, "bic": r.bic, "aicc": r.aicc, "rms_log": r.rms_log,
                       "identifiable": r.identifiable, "refined": r.refined}
                      for r in self.table],
            "units_note": "moduli in Pa, viscosities in Pa*s (network with area/length = 1 m)",
            "warnings": self.plausibility(),
        }


def _file_units(data: MaterialData, value: float, unit: str) -> str:
    shown, label = data.in_file_units(value, unit)
    return f"{shown:.5g} {label}"


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# -- Prony series ----------------------------------------------------------------


def _prony_model(kind: str, n: int):
    def model(theta: FloatArray, x: FloatArray) -> tuple[FloatArray, ...]:
        p = np.exp(theta)
        const, mod, times = p[0], p[1:n + 1], p[n + 1:]
        if kind == "relaxation":
            return (const + (mod * np.exp(-x[:, None] / times)).sum(axis=1),)
        if kind == "creep":
            return (1 / const + ((1 - np.exp(-x[:, None] / times)) / mod).sum(axis=1),)
        wt = x[:, None] * times
        return (const + (mod * wt**2 / (1 + wt**2)).sum(axis=1),
                (mod * wt / (1 + wt**2)).sum(axis=1))

    return model


def _prony_jacobian(kind: str, n: int, data: MaterialData):
    """d log(model) / d theta, exactly (the residuals are log(model) - log(data))."""
    model = _prony_model(kind, n)
    x = data.x
    keep = _keep(data)

    def jac(theta: FloatArray) -> FloatArray:
        p = np.exp(theta)
        const, mod, times = p[0], p[1:n + 1], p[n + 1:]
        values = model(theta, x)
        if kind == "relaxation":
            e = mod * np.exp(-x[:, None] / times)
            d = np.column_stack([np.full_like(x, const), e, e * x[:, None] / times])
            blocks = [d / np.maximum(values[0], _TINY)[:, None]]
        elif kind == "creep":
            e = np.exp(-x[:, None] / times)
            d = np.column_stack([np.full_like(x, -1 / const), -(1 - e) / mod,
                                 -e * x[:, None] / times / mod])
            blocks = [d / values[0][:, None]]
        else:
            u = x[:, None] * times
            den = 1 + u**2
            d1 = np.column_stack([np.full_like(x, const), mod * u**2 / den,
                                  mod * 2 * u**2 / den**2])
            d2 = np.column_stack([np.zeros_like(x), mod * u / den, mod * u * (1 - u**2) / den**2])
            blocks = [d1 / np.maximum(values[0], _TINY)[:, None],
                      d2 / np.maximum(values[1], _TINY)[:, None]]
        return np.vstack(blocks)[keep]

    return jac


def _keep(data: MaterialData) -> NDArray[np.bool_]:
    return np.concatenate([data.y] if data.y2 is None else [data.y, data.y2]) > 0


def _targets(data: MaterialData) -> FloatArray:
    ys = [data.y] if data.y2 is None else [data.y, data.y2]
    return np.concatenate([np.log(np.maximum(y, _TINY)) for y in ys])


def _residual(model, data: MaterialData):
    target = _targets(data)
    keep = _keep(data)

    def residual(theta: FloatArray) -> FloatArray:
        out = np.concatenate([np.log(np.maximum(np.real(v), _TINY))
                              for v in model(theta, data.x)])
        return (out - target)[keep]

    return residual


def _span(data: MaterialData) -> tuple[float, float]:
    x = data.x
    return (float(x.min()), float(x.max())) if data.kind != "dma" else \
        (float(1 / x.max()), float(1 / x.min()))


def rubbery_end(data: MaterialData) -> float:
    """The data's lowest modulus (relaxation: G at the longest time; DMA: E' at the lowest
    frequency; creep: 1/J at the longest time): the bound on the equilibrium modulus."""
    return float(data.y.min()) if data.kind != "creep" else float(1 / data.y.max())


def _grid_columns(data: MaterialData, times: FloatArray, fluid: bool) -> FloatArray:
    """The linear model on fixed times: columns for the constant (unless fluid) and each arm,
    rows divided by the data (relative errors)."""
    x = data.x[:, None]
    if data.kind == "relaxation":
        blocks = [np.exp(-x / times)]
        const = [np.ones((x.size, 1))]
    elif data.kind == "creep":
        blocks = [-np.expm1(-x / times)]
        const = [np.ones((x.size, 1))]
    else:
        u = x * times
        blocks = [np.vstack([u**2 / (1 + u**2), u / (1 + u**2)])]
        const = [np.vstack([np.ones((x.size, 1)), np.zeros((x.size, 1))])]
    cols = blocks[0] if fluid else np.hstack([const[0], blocks[0]])
    ys = data.y if data.y2 is None else np.concatenate([data.y, data.y2])
    keep = ys > 0
    return cols[keep] / ys[keep, None]


def _prony_starts(data: MaterialData, n: int, fluid: bool = False
                  ) -> tuple[list[float], dict[str, tuple[float, float]]]:
    """Start values from a non-negative linear least-squares fit on ``n`` times spread evenly
    in log over the data's span (scipy ``lsq_linear``), and the bounds of the refinement.

    The constant (E_inf; the glassy compliance for creep) is bounded by the data's rubbery
    (glassy) end.
    """
    lo, hi = _span(data)
    times = np.geomspace(lo, hi, n) if n > 1 else np.array([math.sqrt(lo * hi)])
    a = _grid_columns(data, times, fluid)
    rubbery = rubbery_end(data)
    cap = float(data.y.min()) if data.kind == "creep" else rubbery  # J_g <= J(t_min)
    upper = np.full(a.shape[1], np.inf)
    if not fluid:
        upper[0] = cap
    sol = lsq_linear(a, np.ones(a.shape[0]), bounds=(np.zeros(a.shape[1]), upper),
                     method="bvls" if a.shape[1] < 400 else "trf")
    coef = np.asarray(sol.x, dtype=float)
    arms = coef[0 if fluid else 1:]
    floor = max(float(arms.max()) if arms.size and arms.max() > 0 else cap, _TINY) * 1e-4
    arms = np.maximum(arms, floor)  # an arm the linear fit left out starts small, not zero
    scale = float(data.y.max()) if data.kind != "creep" else 1 / float(data.y.min())
    if data.kind == "creep":  # the parameters are moduli E0 = 1/J_g, E_j = 1/J_j
        const = 1 / min(max(coef[0], cap * 1e-3), cap) if not fluid else None
        mods = list(1 / arms)
        const_bounds = (1 / float(data.y.max()), scale * 1e12)
    else:
        const = min(max(coef[0], cap * 1e-6), cap) if not fluid else None
        mods = list(arms)
        # the refinement may take E_inf a little past the rubbery end (noise); the report
        # warns whenever it is above (MaterialFit.plausibility)
        const_bounds = (cap * 1e-9, cap * RUBBERY_SLACK)
    names, _ = _prony_names(data.kind, n)
    names = names[1:] if fluid else names
    start = ([] if fluid else [const]) + mods + list(times)
    bounds = {name: (scale * 1e-12, scale * 1e12) for name in names}
    for name in names[len(names) - n:]:
        bounds[name] = (lo / 1e3, hi * 1e3)
    if not fluid:
        bounds[names[0]] = const_bounds
    start = [min(max(v, bounds[nm][0] * 1.000001), bounds[nm][1] / 1.000001)
             for v, nm in zip(start, names, strict=True)]
    return start, bounds


def _prony_names(kind: str, n: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    first, time = ("E0", "lambda") if kind == "creep" else ("Einf", "tau")
    names = (first, *(f"E{i}" for i in range(1, n + 1)), *(f"{time}{i}" for i in range(1, n + 1)))
    units = ("Pa",) * (n + 1) + ("s",) * n
    return names, units


def _prony_functions(data: MaterialData, n: int, fluid: bool):
    """Model, Jacobian, names and units; a fluid has no equilibrium modulus (Einf = 0)."""
    names, units = _prony_names(data.kind, n)
    model, jac = _prony_model(data.kind, n), _prony_jacobian(data.kind, n, data)
    if not fluid:
        return model, jac, names, units

    def full(theta: FloatArray) -> FloatArray:
        return np.concatenate([[-np.inf], theta])  # exp(-inf) = 0: no Einf

    return (lambda theta, x: model(full(theta), x), lambda theta: jac(full(theta))[:, 1:],
            names[1:], units[1:])


def _shifted(start: list[float], n: int, c: int, factor: float) -> list[float]:
    """``start`` with every time multiplied by ``factor`` (another start for a few arms)."""
    return [*start[:c + n], *(t * factor for t in start[c + n:])]


def _grid_criteria(data: MaterialData, n: int, fluid: bool) -> tuple[float, float, float]:
    """BIC, AICc and rms log misfit of the ``n``-arm log-grid fit (times fixed)."""
    start, _ = _prony_starts(data, n, fluid)
    model, _, names, _ = _prony_functions(data, n, fluid)
    r = _residual(model, data)(np.log(start))
    _, aicc, bic = information_criteria(float(r @ r), r.size, len(names))
    return bic, aicc, float(np.sqrt(np.mean(r**2)))


def _fit_prony_n(data: MaterialData, n: int, *, seed: int, confidence: float,
                 fluid: bool = False) -> tuple[LogFit, float]:
    """``n`` arms: times on a log grid, moduli by non-negative linear least squares, then all
    refined together (log residuals, exact Jacobian), the arms sorted by time."""
    model, jac, names, units = _prony_functions(data, n, fluid)
    c = 0 if fluid else 1  # the arms' moduli start at index c, their times at c + n
    start, bounds = _prony_starts(data, n, fluid)
    residual = _residual(model, data)
    lo = np.log([bounds[nm][0] for nm in names])
    hi = np.log([bounds[nm][1] for nm in names])
    if n > ALL_REFINED:  # many arms: one converged pass from the grid, then the assessment
        fit = _refine_once(residual, jac, np.log(start), lo, hi, names, units, n, c,
                           confidence)
        return fit, float(np.sqrt(np.mean(fit.residuals**2)))
    # a loose first pass from the grid (the shared fit's tolerances are tight: it then
    # only polishes), the arms sorted by time so that the names follow the order
    rough = least_squares(residual, np.log(start), jac=jac, bounds=(lo, hi), method="trf",
                          ftol=1e-6, xtol=1e-8, max_nfev=100).x
    ordered = np.exp(_sorted_arms(rough, n, c))
    ordered = [min(max(x, bounds[nm][0] * 1.000001), bounds[nm][1] / 1.000001)
               for x, nm in zip(ordered, names, strict=True)]
    # a few arms: random starts too (local minima are cheap to escape)
    fit = fit_log_parameters(residual, names=names, units=units,
                             starts=[ordered, *(_shifted(start, n, c, f) for f in (0.3, 3.0))],
                             bounds=bounds, jacobian=jac, n_starts=4, seed=seed,
                             screen=True, subject="data set", confidence=confidence)
    # a random start may have won with its arms out of order: sort and polish
    v = np.array(fit.values)
    order = np.argsort(v[c + n:])
    if np.any(order != np.arange(n)):
        again = [*v[:c], *v[c:c + n][order], *v[c + n:][order]]
        again = [min(max(x, bounds[nm][0] * 1.000001), bounds[nm][1] / 1.000001)
                 for x, nm in zip(again, names, strict=True)]
        fit = fit_log_parameters(residual, names=names, units=units, starts=[again],
                                 bounds=bounds, jacobian=jac, subject="data set",
                                 confidence=confidence)
    r = residual(fit.theta)
    return fit, float(np.sqrt(np.mean(r**2)))


def _sorted_arms(theta: FloatArray, n: int, c: int) -> FloatArray:
    """``theta`` with the arms (moduli at ``c..c+n``, times after) in increasing time."""
    order = np.argsort(theta[c + n:])
    return np.concatenate([theta[:c], theta[c:c + n][order], theta[c + n:][order]])


#: The many-arm refinement's tolerances: it stops when a step changes the cost by less than
#: REFINE_FTOL of it, i.e. the BIC (``N ln(cost)``, N points) by less than ``N * 1e-6`` --
#: well below the differences it decides (measured on pyvisco's master curves: the rms log
#: misfit agrees with a 1e-12 polish to 6 digits, at half the iterations).
REFINE_FTOL = 1e-6
REFINE_NFEV = 400


def _refine_once(residual, jac, theta0: FloatArray, lo: FloatArray, hi: FloatArray,
                 names, units, n: int, c: int, confidence: float) -> LogFit:
    """One trust-region pass from the grid fit (exact Jacobian), the arms sorted by time (a
    permutation: the cost is unchanged), and the shared assessment at the optimum."""
    sol = least_squares(residual, theta0, jac=jac, bounds=(lo, hi), method="trf",
                        ftol=REFINE_FTOL, xtol=1e-10, gtol=1e-10, max_nfev=REFINE_NFEV)
    theta = _sorted_arms(np.asarray(sol.x), n, c)
    r = residual(theta)
    coords = [Coordinate(nm, u) for nm, u in zip(names, units, strict=True)]
    at = [bool(theta[i] <= lo[i] + 1e-6 or theta[i] >= hi[i] - 1e-6) for i in range(n * 2 + c)]
    a = assess(jac(theta), r, coords, np.exp(theta), at_bound=at, confidence=confidence,
               subject="data set")
    message = str(sol.message) if sol.status > 0 else \
        f"{sol.message} (the refinement's budget of {REFINE_NFEV} evaluations)"
    return LogFit(tuple(names), tuple(units), theta, r, float(r @ r) / 2, int(sol.njev or 0),
                  int(sol.nfev), message, (float(sol.cost),), 0, a)


def fit_prony(data: MaterialData, *, arms: int | str = "auto", seed: int = 0,
              confidence: float = 0.95, fluid: bool = False,
              max_count: int = MAX_ARMS) -> MaterialFit:
    """Fit a Prony series (generalized Maxwell; generalized Kelvin for creep) to ``data``.

    Parameters
    ----------
    data : relaxation, creep or DMA data (:func:`~ve_circuits.materials.data.read_material_data`).
    arms : the number of arms, or ``"auto"``: every count up to :func:`max_arms` of the span
        (one per decade), the smallest BIC chosen; the verdict says when the choice is the
        largest count tried.
    seed : for the random starts.
    confidence : of the reported intervals (each parameter's own).
    fluid : no equilibrium modulus (``Einf = 0``: a Maxwell fluid's arms only); relaxation
        and DMA data.
    max_count : the arm budget (default :data:`MAX_ARMS`): more arms are refused, and an
        automatic choice it stops is said to be capped.

    Raises
    ------
    FitError
        More arms than the span supports or than the budget, with the reason.

    Examples
    --------
    >>> t = np.logspace(-2, 2, 40)
    >>> fit = fit_prony(MaterialData("relaxation", t, 1.0 + 2.0 * np.exp(-t), None), arms=1)
    >>> [round(v, 6) for v in fit.fit.values]
    [1.0, 2.0, 1.0]
    """
    if fluid and data.kind == "creep":
        raise FitError("fluid=True is for relaxation and DMA data; a creeping fluid needs a "
                       "flow term: fit a network with a dashpot in series (e.g. BURGERS)")
    limit = max_arms(data.decades)
    what = "frequency" if data.kind == "dma" else "time"
    notes = []
    if arms == "auto":
        top = min(limit, max_count)
        counts = range(1, top + 1)
    else:
        if not isinstance(arms, numbers.Integral) or isinstance(arms, bool) or arms < 1:
            raise FitError(f"arms must be a positive integer or 'auto', got {arms!r}")
        if arms > max_count:
            raise FitError(f"{arms} arms refused: the arm budget is {max_count} "
                           "(raise it with --max-arms N)")
        if arms > limit:
            raise FitError(
                f"{arms} arms refused: the data span {data.decades:.2g} decades of {what}, "
                f"which supports at most {limit} arm(s) (about one per decade: relaxation "
                "times closer than a decade apart cannot be told apart, and an arm outside "
                "the span is not seen). Use fewer arms or data over a wider span.")
        counts = range(arms, arms + 1)
    grid = {n: _grid_criteria(data, n, fluid) for n in counts}
    chosen = sorted(counts, key=lambda n: grid[n][0])
    refine = set(counts) if len(counts) <= ALL_REFINED else set(chosen[:REFINED])
    results = []
    for n in sorted(refine):
        fit, rms = _fit_prony_n(data, n, seed=seed, confidence=confidence, fluid=fluid)
        results.append((n, fit, rms))
    rows = {n: ArmCount(n, f.assessment.bic, f.assessment.aicc, rms,
                        f.assessment.identifiable) for n, f, rms in results}
    table = tuple(rows.get(n, ArmCount(n, *grid[n], None, refined=False)) for n in counts)
    n, fit, rms = min(results, key=lambda r: r[1].assessment.bic)
    if len(refine) < len(counts):
        notes.append(f"Arm counts: all {len(counts)} fitted on the log grid (linear, "
                     f"non-negative); the {len(refine)} with the best grid BIC refined "
                     "(marked in the table).")
    if arms == "auto" and n == counts[-1] and len(counts) > 1:
        why = (f"the arm budget {max_count} (--max-arms)" if counts[-1] < limit else
               f"the span's limit of {limit} (one arm per decade over {data.decades:.3g} "
               "decades)")
        notes.append(f"Capped: the BIC chose {n} arms, the most tried ({why}); more arms "
                     "might fit better.")
    model, _, names, units = _prony_functions(data, n, fluid)
    label = ("generalized Kelvin" if data.kind == "creep" else "generalized Maxwell") + \
        f" ({n} arm{'s' if n > 1 else ''}{', fluid' if fluid else ''})"
    return MaterialFit(label, data, names, units, fit, rms, n,
                       table if arms == "auto" else (), model, tuple(notes))


# -- any network -----------------------------------------------------------------


def _time_function(pc: FloatArray, qc: FloatArray, x: FloatArray, *, creep: bool) -> FloatArray:
    """G(t) = L^-1[Q/(sP)] or J(t) = L^-1[P/(sQ)] at t > 0, by residues at simple roots.

    ``N/(s D)`` with ``D = s^k D1`` (k = 0, or 1 for a fluid's compliance).
    """
    num, den = (pc, qc) if creep else (qc, pc)
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    k = 0
    while den.size > 1 and den[-1] == 0:
        den, k = den[:-1], k + 1
    if k > 1 or den.size == 0:
        return np.full_like(x, np.nan)
    roots = np.roots(den)
    dprime = np.polyder(den) if den.size > 1 else np.zeros(1)
    out = np.zeros(x.shape, dtype=complex)
    for r in roots:
        out += np.polyval(num, r) / (r ** (k + 1) * np.polyval(dprime, r)) * np.exp(r * x)
    n0, d0 = np.polyval(num, 0.0), np.polyval(den, 0.0)
    if k == 0:
        out += n0 / d0
    else:  # double pole at 0: t N(0)/D1(0) + d/ds (N/D1) at 0
        n1 = np.polyval(np.polyder(num), 0.0) if num.size > 1 else 0.0
        d1 = np.polyval(dprime, 0.0) if den.size > 1 else 0.0
        out += x * n0 / d0 + (n1 * d0 - n0 * d1) / d0**2
    return out.real


def _network_model(netlist: Netlist, port: str, free: Sequence[str], kind: str):
    mat = material_functions(netlist.with_values({k: v for k, v in netlist.defaults.items()
                                                  if str(k) not in free}), port)
    symbols = [sp.Symbol(name) for name in free]
    missing = sorted(map(str, mat.symbols - set(symbols)))
    if missing:
        raise FitError(f"parameters {', '.join(missing)} have no value and are not fitted")
    pcoef = sp.lambdify(symbols, sp.Poly(mat.P, s).all_coeffs(), "numpy")
    qcoef = sp.lambdify(symbols, sp.Poly(mat.Q, s).all_coeffs(), "numpy")

    def model(theta: FloatArray, x: FloatArray) -> tuple[FloatArray, ...]:
        values = np.exp(theta)
        pc = np.array(pcoef(*values), dtype=float)
        qc = np.array(qcoef(*values), dtype=float)
        if kind == "dma":
            e = np.polyval(qc, 1j * x) / np.polyval(pc, 1j * x)
            return (e.real, e.imag)
        return (_time_function(pc, qc, x, creep=kind == "creep"),)

    return model, mat


def _network_starts(netlist: Netlist, free: Sequence[str], data: MaterialData) -> list[float]:
    """Starts from the data's scales: springs a modulus, dashpots modulus x time."""
    if data.kind == "creep":
        modulus = float(np.exp(-np.mean(np.log(data.y))))
    else:
        modulus = float(np.exp(np.mean(np.log(data.y))))
    span = (data.x.min(), data.x.max()) if data.kind != "dma" else \
        (1 / data.x.max(), 1 / data.x.min())
    kinds = []
    for name in free:
        sym = sp.Symbol(name)
        letters = {e.kind.letter for e in netlist.elements if sym in e.value.free_symbols}
        if len(letters) != 1 or next(iter(letters)) not in "KDM":
            raise FitError(f"{name} must be the value of springs, dashpots or masses only "
                           f"(it is used by {', '.join(sorted(letters)) or 'no element'})")
        kinds.append(letters.pop())
    # dashpots start at times spread over the span (alike starts would stay alike)
    n_d = kinds.count("D")
    times = iter(np.exp(np.linspace(math.log(span[0]), math.log(span[1]), n_d + 2)[1:-1]))
    t0 = math.sqrt(span[0] * span[1])
    return [modulus if k == "K" else modulus * next(times) if k == "D" else modulus * t0**2
            for k in kinds]


def fit_network(data: MaterialData, netlist: Netlist, *, free: Sequence[str] | None = None,
                port: str = "a,0", seed: int = 0, n_starts: int = 8,
                label: str | None = None, confidence: float = 0.95) -> MaterialFit:
    """Fit the named (default: all) parameters of a network to material data.

    Parameters
    ----------
    data : relaxation, creep or DMA data.
    netlist : the network, e.g. ``.include ve:models.lib`` and ``X1 a 0 ZENER E0=E0 ...``.
    free : the parameters to fit (others keep their ``.param`` values).
    port : the two port nodes.
    """
    if free is None:
        free = sorted(map(str, material_functions(netlist, port).symbols))
    free = list(free)
    if not free:
        raise FitError("nothing to fit: the network has no parameters")
    model, _ = _network_model(netlist, port, free, data.kind)
    residual = _residual(model, data)
    start = _network_starts(netlist, free, data)
    bounds = {name: (v / 1e6, v * 1e6) for name, v in zip(free, start, strict=True)}
    units = []
    for name in free:
        letters = {e.kind.letter for e in netlist.elements if sp.Symbol(name) in
                   e.value.free_symbols}
        units.append({"K": "Pa", "D": "Pa*s", "M": "Pa*s^2"}[letters.pop()])
    fit = fit_log_parameters(residual, names=free, units=units, starts=[start], bounds=bounds,
                             n_starts=n_starts, seed=seed, screen=True, subject="data set",
                             confidence=confidence)
    r = residual(fit.theta)
    return MaterialFit(label or netlist.title, data, tuple(free), tuple(units), fit,
                       float(np.sqrt(np.mean(r**2))), None, (), model)
