"""Fit the rod-string damping in the causal direction: polished-rod position in, load out.

The rod data are known (:mod:`ve_circuits.wells.rodstring`).  The polished
rod's measured position drives the string (a displacement source at ``top``);
the model's polished-rod load is compared with the measured one.  The pump
end needs a load, and a surface card alone cannot tell the damping from an
arbitrary pump card, so the pump is modelled as a **full pump**: the
effective plunger load is a trapezoid in time, ``Fo`` on the upstroke and 0 on
the downstroke, rising from ``t_up`` over ``ramp_up`` seconds and falling
from ``t_down`` over ``ramp_down`` seconds (the load transfers of the valves).
The fitted parameters are the damping model's, ``Fo`` and the four times.

Per harmonic ``k`` of the stroke (periodic steady state, exact in the
frequency domain; no time stepping), with the chain matrix ``M = [[A, B],
[C, D]]`` (exact line or the lumped ladder)::

    F_top,k = (C / A) U_top,k + (1 / A) Fo H_k ,   F_top,0 = W_buoyant + Fo H_0

where ``H_k`` are the trapezoid's Fourier coefficients in closed form (so the
fit is smooth in the times).  The residual is the difference of the complex
harmonics ``0..K`` (real and imaginary parts, scaled by the load range): the
``2 K + 1`` numbers the model can explain.  Least squares in log space with
uncertainty and identifiability from :mod:`ve_circuits.fitting`; models
compared by AIC on the same residual.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError
from ve_circuits.fitting import LogFit, fit_log_parameters
from ve_circuits.units import FT, LBF, PSI
from ve_circuits.wells.downhole import damping_factor, downhole_card, rod_chain, uniform_card
from ve_circuits.wells.line import DAMPING_MODELS, Damping
from ve_circuits.wells.rodstring import RodString

__all__ = [
    "RodFit",
    "compare_damping",
    "damping_agreement",
    "fit_rod_damping",
    "plot_rodfit",
    "pump_sensitivity",
    "rank_fits",
    "rodfit_report",
]

FloatArray = NDArray[np.float64]
#: Start values of the damping parameters (SI).
_STARTS = {"c": 0.5, "tau": 0.05, "ratio": 0.5}
_TAU_STARTS = {"kelvin-voigt": 0.05, "maxwell": 3.0, "sls": 0.5}
PUMP = ("Fo", "t_up", "ramp_up", "t_down", "ramp_down")


@dataclass(frozen=True)
class RodFit:
    """A damping fit: the model, the fitted values, the assessment, the fit itself.

    ``fit.names`` are the damping parameters then ``Fo`` [N] and the times
    [s] (``t_up``, ``t_down`` counted from ``t_ref``).  For the figure
    (:func:`plot_rodfit`), on the card's uniform grid over one stroke, closed
    (``N + 1`` samples, SI): the measured ``position`` and ``load``, the fitted
    polished-rod load ``model_load`` (harmonics 0..K), the fitted pump load
    ``pump_model`` (the trapezoid), and ``downhole``, the Gibbs downhole card
    with the fitted damping (its ``pump_position`` is where both pump loads are
    drawn).
    """

    damping: Damping
    fluid_load: float
    t_ref: float
    fit: LogFit
    harmonics: int
    method: str
    segments: int | None
    n_values: int
    nrmse: float
    source: str
    position_unit: str
    load_unit: str
    rods: RodString
    period: float
    pump: str = "quadratic"
    position: FloatArray | None = None
    load: FloatArray | None = None
    model_load: FloatArray | None = None
    pump_model: FloatArray | None = None
    downhole: object | None = None
    #: The plausibility verdict on what the fit implies (:func:`rank_fits`), or None.
    verdict: object | None = None

    @property
    def plausible(self) -> bool:
        """True unless a verdict was reached and it is negative."""
        return self.verdict is None or self.verdict.plausible

    @property
    def aic(self) -> float:
        return float(self.fit.assessment.aic) if self.fit.assessment else math.nan


def _trapezoid_harmonics(k: NDArray[np.int_], period: float, t_up: float, ramp_up: float,
                         t_down: float, ramp_down: float, *,
                         shape: str = "linear") -> NDArray[np.complex128]:
    """Fourier coefficients ``(1/T) int H exp(-i w_k t) dt`` of the unit pump load.

    ``shape="linear"``: straight ramps.  ``"quadratic"``: the load grows as the
    square of the time since the plunger's reversal (a compressible fluid: load
    proportional to plunger travel, the plunger starting from rest), ``u**2`` up
    and ``1 - u**2`` down.  By parts, for a continuous periodic piecewise
    polynomial: ``T c_k = sum_j e^(-i w t_j) (dH'_j / (i w)^2 + dH''_j / (i w)^3)``
    with ``dH'``, ``dH''`` the jumps of the first and second derivatives.
    """
    w = 2 * math.pi * k / period
    if shape == "linear":
        kinks = ((t_up, 1 / ramp_up, 0.0), (t_up + ramp_up, -1 / ramp_up, 0.0),
                 (t_down, -1 / ramp_down, 0.0), (t_down + ramp_down, 1 / ramp_down, 0.0))
        area = 0.5
    elif shape == "quadratic":
        kinks = ((t_up, 0.0, 2 / ramp_up**2), (t_up + ramp_up, -2 / ramp_up, -2 / ramp_up**2),
                 (t_down, 0.0, -2 / ramp_down**2),
                 (t_down + ramp_down, 2 / ramp_down, 2 / ramp_down**2))
        area = 1 / 3
    else:
        raise AnalysisError(f"unknown pump ramp shape {shape!r} (expected linear or quadratic)")
    out = np.zeros(k.shape, dtype=complex)
    nz = k != 0
    iw = 1j * w[nz]
    for tj, d1, d2 in kinks:
        out[nz] += np.exp(-iw * tj) * (d1 / iw**2 + d2 / iw**3)
    out[nz] /= period
    # mean: the time at 1 plus the ramps' areas
    high = (t_down - (t_up + ramp_up)) % period
    out[~nz] = (high + area * ramp_up + (1 - area) * ramp_down) / period
    return out


def _kinks(t_up: float, ramp_up: float, t_down: float, ramp_down: float, shape: str
           ) -> list[tuple[float, float, float, NDArray, NDArray, NDArray]]:
    """The trapezoid's kinks ``(time, dH', dH'')`` with their derivatives along
    ``(t_up, ramp_up, t_down, ramp_down)``."""
    e = np.eye(4)
    z = np.zeros(4)
    ru, rd = ramp_up, ramp_down
    if shape == "linear":
        return [(t_up, 1 / ru, 0.0, e[0], -e[1] / ru**2, z),
                (t_up + ru, -1 / ru, 0.0, e[0] + e[1], e[1] / ru**2, z),
                (t_down, -1 / rd, 0.0, e[2], e[3] / rd**2, z),
                (t_down + rd, 1 / rd, 0.0, e[2] + e[3], -e[3] / rd**2, z)]
    return [(t_up, 0.0, 2 / ru**2, e[0], z, -4 * e[1] / ru**3),
            (t_up + ru, -2 / ru, -2 / ru**2, e[0] + e[1], 2 * e[1] / ru**2, 4 * e[1] / ru**3),
            (t_down, 0.0, -2 / rd**2, e[2], z, 4 * e[3] / rd**3),
            (t_down + rd, 2 / rd, 2 / rd**2, e[2] + e[3], -2 * e[3] / rd**2,
             -4 * e[3] / rd**3)]


def _trapezoid_derivatives(k: NDArray[np.int_], period: float, t_up: float, ramp_up: float,
                           t_down: float, ramp_down: float, *, shape: str = "linear"
                           ) -> NDArray[np.complex128]:
    """``d c_k / d (t_up, ramp_up, t_down, ramp_down)`` of :func:`_trapezoid_harmonics`
    (shape ``(4, k.size)``): each kink term differentiated in its time and jumps."""
    area = 0.5 if shape == "linear" else 1 / 3
    out = np.zeros((4, k.size), dtype=complex)
    nz = k != 0
    iw = 1j * (2 * math.pi * k[nz] / period)
    for tj, d1, d2, dt, dd1, dd2 in _kinks(t_up, ramp_up, t_down, ramp_down, shape):
        phase = np.exp(-iw * tj)
        term = phase * (d1 / iw**2 + d2 / iw**3)
        out[:, nz] += (np.outer(dt, -iw * term) + np.outer(dd1, phase / iw**2)
                       + np.outer(dd2, phase / iw**3))
    out[:, nz] /= period
    out[:, ~nz] = (np.array([-1.0, area - 1.0, 1.0, 1.0 - area]) / period)[:, None]
    return out


def _starts_from_gibbs(card: object, rods: RodString, harmonics: int) -> tuple[float, ...]:
    """Fo and the load-transfer times from a Gibbs downhole card at c = 0.5 1/s."""
    dh = downhole_card(card, rods, damping=Damping("viscous", c=0.5), harmonics=harmonics)
    f, t = dh.pump_load[:-1], dh.t[:-1]
    lower, upper = dh.load_levels()
    level = (f - lower) / max(upper - lower, 1e-12)
    n, period = f.size, dh.period

    def crossing(value: float, rising: bool) -> float:
        for j in range(n):
            a, b = level[j - 1], level[j]
            if (a < value <= b) if rising else (a > value >= b):
                return float(t[j])
        raise AnalysisError(f"{dh.source}: the Gibbs pump card does not look like a pump "
                            "card (no load rise and fall); the full-pump model cannot start")

    r10, r90 = crossing(0.1, True), crossing(0.9, True)
    f90, f10 = crossing(0.9, False), crossing(0.1, False)
    ramp_up = max(((r90 - r10) % period) / 0.8, 0.01 * period)
    ramp_down = max(((f10 - f90) % period) / 0.8, 0.01 * period)
    return (max(upper - lower, 1.0), (r10 - 0.1 * ramp_up) % period, ramp_up,
            (f90 - 0.1 * ramp_down) % period, ramp_down)


def fit_rod_damping(card: object, rods: RodString, *, model: str, harmonics: int = 30,
                    method: str = "exact", segments: int | None = None,
                    pump: str = "quadratic", starts: int = 1, seed: int = 0) -> RodFit:
    """Fit the damping ``model`` (and the full-pump load) to a surface card.

    Parameters
    ----------
    card : a card (``t``, ``position``, ``load``, ``period``, SI).
    rods : the known rod string.
    model : ``viscous``, ``kelvin-voigt``, ``maxwell`` or ``sls``.
    harmonics : harmonics of the stroke compared (default 30).
    method : ``"exact"`` line or ``"lumped"`` ladder of ``segments`` per section.
    pump : the load transfers' shape: ``"quadratic"`` (load proportional to plunger
        travel from its reversal: a compressible fluid) or ``"linear"`` in time.
    starts : number of starts (multi-start, :mod:`ve_circuits.fitting`).

    Examples
    --------
    A card simulated with viscous c = 0.35 1/s and a trapezoid pump load:

    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.downhole import surface_card
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 2000), ("3/4", 2500)], units="oilfield", fluid_sg=1.0)
    >>> t = np.arange(240) * 7.5 / 240
    >>> x = 1.1 * (1 - np.cos(2 * np.pi * t / 7.5))
    >>> fp = np.interp(t, [0, 0.6, 1.4, 4.2, 5.2, 7.5], [0, 0, 2e4, 2e4, 0, 0])
    >>> load, _ = surface_card(t, x, fp, period=7.5, rods=rods,
    ...                        damping=Damping("viscous", c=0.35))
    >>> card = SimpleNamespace(t=np.append(t, 7.5), position=np.append(x, x[0]),
    ...                        load=np.append(load, load[0]), period=7.5)
    >>> fit = fit_rod_damping(card, rods, model="viscous", pump="linear")
    >>> round(fit.damping.c, 2), round(fit.fluid_load / 1e4, 2)
    (0.35, 2.0)
    """
    if model not in DAMPING_MODELS or model == "none":
        raise AnalysisError(f"unknown damping model {model!r} to fit (expected one of "
                            f"{', '.join(m for m in DAMPING_MODELS if m != 'none')})")
    from ve_circuits.budget import check_count
    from ve_circuits.wells.downhole import check_wells_call

    check_wells_call("fit_rod_damping", card, rods)
    check_count("starts", starts, detail="fit-rods")
    check_count("harmonics", harmonics, detail="fit-rods")
    x, f, period = uniform_card(card)
    check_count("harmonic_work", min(harmonics, x.size) * x.size,
                detail=f"{harmonics:,} harmonics x {x.size:,} samples")
    k_max = min(harmonics, (x.size - 1) // 2)
    k = np.arange(0, k_max + 1)
    X, Fm = np.fft.rfft(x)[: k_max + 1] / x.size, np.fft.rfft(f)[: k_max + 1] / x.size
    s = 2j * math.pi * k[1:] / period
    scale = float(np.ptp(f)) or 1.0
    fo0, t_up0, r_up0, t_down0, r_down0 = _starts_from_gibbs(card, rods, k_max)
    t_ref = t_up0 - 0.25 * period  # t_up starts at T/4 after t_ref: away from 0 and T
    pump0 = (fo0, 0.25 * period, r_up0, (t_down0 - t_ref) % period, r_down0)
    names, units = (tuple(column) for column in zip(*DAMPING_MODELS[model], strict=True))
    damp0 = tuple(_TAU_STARTS.get(model, 0.05) if nm == "tau" else _STARTS[nm]
                  for nm in names)

    def split(theta: FloatArray) -> tuple[Damping, FloatArray]:
        v = np.exp(theta)
        return Damping(model, **{k: float(x) for k, x in zip(names, v, strict=False)}), \
            v[len(names):]

    def predict(theta: FloatArray) -> NDArray[np.complex128]:
        damping, (fo, t_up, r_up, t_down, r_down) = split(theta)
        m = rod_chain(s, rods, damping, method, segments)
        h = _trapezoid_harmonics(k, period, t_ref + t_up, r_up, t_ref + t_down, r_down,
                                 shape=pump)
        out = np.empty(k.shape, dtype=complex)
        out[0] = rods.buoyant_weight + fo * h[0]
        a = m[:, 0, 0]
        out[1:] = (m[:, 1, 0] * X[1:] + fo * h[1:]) / a
        return out

    def residual(theta: FloatArray) -> FloatArray:
        return _stacked((predict(theta) - Fm) / scale)

    def jacobian(theta: FloatArray) -> FloatArray:
        """Exact in the pump's five parameters (the chain computed once), central
        differences in the damping's (one or two chain pairs)."""
        damping, (fo, t_up, r_up, t_down, r_down) = split(theta)
        a = rod_chain(s, rods, damping, method, segments)[:, 0, 0]
        h = _trapezoid_harmonics(k, period, t_ref + t_up, r_up, t_ref + t_down, r_down,
                                 shape=pump)
        dh = _trapezoid_derivatives(k, period, t_ref + t_up, r_up, t_ref + t_down, r_down,
                                    shape=pump)
        cols = []
        for j in range(len(names)):
            d = np.zeros_like(theta)
            d[j] = 1e-6
            cols.append((predict(theta + d) - predict(theta - d)) / 2e-6)
        for row, value in zip([h / fo, *dh], (fo, t_up, r_up, t_down, r_down), strict=True):
            col = fo * value * row  # d out / d log p = p d out / d p: fo h, or fo p dh/dp
            col[1:] /= a
            cols.append(col)
        return np.column_stack([_stacked(c / scale) for c in cols])

    fit = fit_log_parameters(residual, names=(*names, *PUMP), jacobian=jacobian,
                             units=(*units, "N", "s", "s", "s", "s"),
                             starts=[(*damp0, *pump0)], bounds=_bounds(names, fo0, period),
                             n_starts=starts, seed=seed, subject="card", optimiser="box")
    damping, pump_values = split(fit.theta)
    return _rod_fit(card, rods, fit, damping, pump_values, predict(fit.theta), x, f,
                    t_ref=t_ref, period=period, pump=pump, method=method, segments=segments,
                    n_values=residual(fit.theta).size)


def _bounds(names: tuple[str, ...], fo0: float, period: float) -> dict[str, tuple]:
    """Bounds of the damping parameters, Fo [N] and the times [s]."""
    return {**{nm: (1e-5, 1e3) for nm in names if nm != "ratio"},
            **({"ratio": (1e-4, 1e2)} if "ratio" in names else {}),
            "Fo": (1e-3 * fo0, 1e3 * fo0), "t_up": (0.01 * period, period),
            "t_down": (0.01 * period, 1.5 * period), "ramp_up": (1e-3 * period, period),
            "ramp_down": (1e-3 * period, period)}


def _rod_fit(card: object, rods: RodString, fit: LogFit, damping: Damping,
             pump_values: FloatArray, surface: NDArray[np.complex128], x: FloatArray,
             f: FloatArray, *, t_ref: float, period: float, pump: str, method: str,
             segments: int | None, n_values: int) -> RodFit:
    """The record, with the curves of the figure (fitted surface and pump loads on the
    card's grid, the Gibbs downhole card with the fitted damping)."""
    n, k = x.size, np.arange(surface.size)
    fo, t_up, r_up, t_down, r_down = pump_values
    h = _trapezoid_harmonics(k, period, t_ref + t_up, r_up, t_ref + t_down, r_down, shape=pump)
    dh = downhole_card(card, rods, damping=damping, harmonics=k.size - 1, method=method,
                       segments=segments)
    model_load = _series(surface, n)
    # the RMS over the stroke of the fitted less the measured load (what the figure shows;
    # the harmonics above K count as misfit), not the RMS of the 2K + 1 residual values,
    # which is sqrt(2K + 1) times smaller
    nrmse = float(np.sqrt(np.mean((model_load - f) ** 2)) / (float(np.ptp(f)) or 1.0))
    return RodFit(damping, float(fo), t_ref, fit, k.size - 1, method,
                  segments if method == "lumped" else None, n_values, nrmse,
                  getattr(card, "source", "<card>"), getattr(card, "position_unit", "m"),
                  getattr(card, "load_unit", "N"), rods, period, pump,
                  position=_closed(x), load=_closed(f), model_load=_closed(model_load),
                  pump_model=_closed(_series(fo * h, n)), downhole=dh)


def _stacked(d: NDArray[np.complex128]) -> FloatArray:
    """The real residual of harmonic differences: ``Re d_0``, then ``sqrt 2`` times the
    real and imaginary parts of ``d_k`` (each ``k >= 1`` stands for ``k`` and ``-k``)."""
    d = d.copy()
    d[1:] *= math.sqrt(2.0)
    return np.concatenate([d[:1].real, d[1:].real, d[1:].imag], axis=0)


def _series(harmonics: NDArray[np.complex128], n: int) -> FloatArray:
    """``n`` uniform samples of ``c_0 + 2 Re sum_k c_k exp(i w_k t)``, ``k = 0..K``."""
    full = np.zeros(n // 2 + 1, dtype=complex)
    full[: harmonics.size] = harmonics
    return np.fft.irfft(full * n, n)


def _closed(values: FloatArray) -> FloatArray:
    return np.append(values, values[0])


def rank_fits(fits: list[RodFit], *, well: dict | None = None) -> list[RodFit]:
    """The fits with their plausibility verdicts, the plausible ones first, each group by AIC.

    ``well`` (``pump_depth``, ``plunger_diameter``, ``tubing_pressure``,
    ``fluid_density``; SI) is passed to
    :func:`~ve_circuits.wells.plausibility.check_fit`.  "Best by AIC" is the best
    among the plausible models: a model that fits but implies an impossible pump
    card (a pump stroke the rods cannot give, negative pump work, ...) ranks below
    every plausible one, whatever its AIC.
    """
    from dataclasses import replace

    from ve_circuits.wells.plausibility import check_fit

    judged = [replace(f, verdict=check_fit(f, **(well or {}))) for f in fits]
    return sorted(judged, key=lambda f: (not f.plausible, f.aic))


def compare_damping(card: object, rods: RodString, *, models: tuple[str, ...] =
                    ("viscous", "kelvin-voigt", "maxwell", "sls"), well: dict | None = None,
                    **options) -> list[RodFit]:
    """Fit each damping model to one card; ranked by :func:`rank_fits` (best first)."""
    fits = [fit_rod_damping(card, rods, model=m, **options) for m in models]
    return rank_fits(fits, well=well)


def _value_lines(fit: RodFit) -> list[str]:
    from ve_circuits.wells.cards import LOAD_UNITS

    pf = LOAD_UNITS.get(fit.load_unit.lower(), 1.0)
    lines = []
    est = fit.fit.assessment.estimates if fit.fit.assessment else ()
    sec = fit.rods.sections[0]
    for e in est:
        ci = f"[{e.ci_low:.4g}, {e.ci_high:.4g}]"
        extra = ""
        if e.name == "Fo":
            extra = (f"  = {e.value / pf:,.6g} {fit.load_unit} "
                     f"[{e.ci_low / pf:,.6g}, {e.ci_high / pf:,.6g}]")
        elif e.name == "c":
            per_len = e.value * sec.density * sec.area  # N s/m per m of the top section
            extra = (f"  = {per_len:.4g} N*s/m per m of the top section "
                     f"({per_len * FT**2 / LBF:.4g} lbf*s/ft per ft); "
                     f"damping factor D = 2 L c / (pi a) = {damping_factor(e.value, fit.rods):.4g}"
                     f" [{damping_factor(e.ci_low, fit.rods):.4g}, "
                     f"{damping_factor(e.ci_high, fit.rods):.4g}]")
        elif e.name == "tau" and fit.damping.model == "kelvin-voigt":
            eta = e.value * sec.modulus
            extra = f"  : eta = tau E = {eta:.4g} Pa*s ({eta / PSI:.4g} psi*s)"
        elif e.name in ("t_up", "t_down"):
            what = "rise" if e.name == "t_up" else "fall"
            extra = (f"  counted from {fit.t_ref % fit.period:.4g} s: the pump load starts to "
                     f"{what} at t = {(fit.t_ref + e.value) % fit.period:.4g} s of the stroke")
        flag = "  AT A BOUND" if e.at_bound else ""
        lines.append(f"    {e.name:<10} {e.value:.6g} {e.unit:<4} +- {e.stderr:.3g}  "
                     f"{ci}{extra}{flag}")
    return lines


def rodfit_report(fits: list[RodFit]) -> str:
    """Values with uncertainty, identifiability, and the AIC table when several."""
    lines = []
    best = fits[0]
    lines.append(f"rod-string damping fit of {best.source}: polished-rod position in, load "
                 f"out; {best.harmonics} harmonics ({best.n_values} values), "
                 + ("exact line" if best.method == "exact"
                    else f"lumped ladder, {best.segments} segments per section")
                 + f"; pump: full pump, {best.pump} load transfers (Fo and their times "
                 "fitted)")
    for fit in fits:
        lines.append(f"  {fit.damping.describe()}: NRMSE {fit.nrmse:.3g} of the load range "
                     f"(RMS over the stroke), AIC {fit.aic:.2f}")
        lines += _value_lines(fit)
        if fit.fit.assessment:
            lines += ["    " + v for v in fit.fit.assessment.verdict.splitlines()]
        if fit.verdict is not None:
            lines.append("    what the fit implies at the pump (Gibbs with the fitted damping):")
            lines.append(fit.verdict.report(indent="      "))
    if len(fits) > 1:
        lines += _ranking_lines(fits)
    return "\n".join(lines)


def _ranking_lines(fits: list[RodFit]) -> list[str]:
    plausible = [f for f in fits if f.plausible]
    best = plausible[0] if plausible else fits[0]
    lines = ["  AIC (lower is better; differences below 2 do not rank the models), among the "
             "plausible models; implausible ones ranked last whatever their AIC:"]
    for fit in fits:
        d = fit.aic - best.aic
        tail = ("" if d >= 2 or fit is best else "  (not distinguishable)") if fit.plausible \
            else "  IMPLAUSIBLE: breaks " + ", ".join(x.rule for x in fit.verdict.failures)
        lines.append(f"    {fit.damping.model:<13} AIC {fit.aic:10.2f}  dAIC {d:8.2f}{tail}")
    lines.append(f"  best by AIC among the plausible models: {best.damping.model}" if plausible
                 else "  NO PLAUSIBLE MODEL: every fitted model implies a pump card these rods "
                 "and this pump cannot have (not a result)")
    return lines


def plot_rodfit(fit: RodFit, *, ax=None, title: str | None = None):
    """The fit in the card's units: surface card measured and fitted, and at the pump the
    Gibbs downhole card with the fitted damping beside the fitted pump load; returns the
    axes.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.downhole import surface_card
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4500)], units="oilfield", fluid_sg=1.0)
    >>> t = np.arange(200) * 7.5 / 200
    >>> x = 1.1 * (1 - np.cos(2 * np.pi * t / 7.5))
    >>> fp = np.interp(t, [0, 0.6, 1.4, 4.2, 5.2, 7.5], [0, 0, 2e4, 2e4, 0, 0])
    >>> load, _ = surface_card(t, x, fp, period=7.5, rods=rods,
    ...                        damping=Damping("viscous", c=0.35))
    >>> card = SimpleNamespace(t=np.append(t, 7.5), position=np.append(x, x[0]),
    ...                        load=np.append(load, load[0]), period=7.5)
    >>> ax = plot_rodfit(fit_rod_damping(card, rods, model="viscous", pump="linear"))
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('position [m]', 'load [N]')
    """
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS

    if fit.model_load is None or fit.downhole is None:
        raise AnalysisError("this fit holds no curves to plot (made by fit_rod_damping?)")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.5))
    px = POSITION_UNITS.get(fit.position_unit.lower(), 1.0)
    pf = LOAD_UNITS.get(fit.load_unit.lower(), 1.0)
    pump_x = fit.downhole.pump_position / px
    ax.plot(fit.position / px, fit.load / pf, color="C0", lw=1.6, label="surface, measured")
    ax.plot(fit.position / px, fit.model_load / pf, color="k", lw=1.0, ls="--",
            label=f"surface, fitted ({fit.harmonics} harmonics)")
    ax.plot(pump_x, fit.downhole.pump_load / pf, color="C3", lw=1.6,
            label="pump, Gibbs with the fitted damping")
    ax.plot(pump_x, fit.pump_model / pf, color="C1", lw=1.0, ls="--",
            label=f"pump, fitted full-pump load ({fit.pump} transfers)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(f"position [{fit.position_unit}]")
    ax.set_ylabel(f"load [{fit.load_unit}]")
    values = ", ".join(f"{k}={v:.3g}" for k, v in fit.damping.parameters.items())
    ax.set_title(title or f"{Path(fit.source).name}: {fit.damping.model} {values} fitted "
                 f"(SI), NRMSE {fit.nrmse:.3g}", fontsize=10)
    ax.grid(True, alpha=0.3)
    low, high = ax.get_ylim()  # headroom: the legend above the cards, not on them
    ax.set_ylim(low, high + 0.28 * (high - low))
    ax.legend(loc="upper center", ncol=2, fontsize=8)
    return ax


def pump_sensitivity(fit: RodFit, other: RodFit) -> str:
    """One line: the damping under the other pump-load shape (a model error the
    intervals do not hold)."""
    parts = []
    for name, value in fit.damping.parameters.items():
        alt = other.damping.parameters[name]
        parts.append(f"{name} = {value:.4g} ({fit.pump}) vs {alt:.4g} ({other.pump})")
    return (f"  pump-shape sensitivity of {fit.damping.model}: " + ", ".join(parts)
            + "; the damping is uncertain by at least this much (the intervals assume the "
            "pump model is right): cross-check with downhole --production")


def damping_agreement(fits: list[RodFit], criterion: object) -> str:
    """Gibbs' criterion against the fit: do the two viscous dampings agree within the
    fit's interval, and which is used.

    ``criterion`` is the downhole card :func:`~ve_circuits.wells.downhole.solve_damping`
    found (its ``damping.c``).  The fit's viscous ``c`` (with its confidence interval)
    is the one used in this report: the criterion reads every loss between the polished
    rod and the production (pump slippage, gas, friction) as rod damping, so it is high
    whenever the pump leaks.

    >>> from types import SimpleNamespace as N
    >>> from ve_circuits.wells.line import Damping
    >>> est = N(name="c", value=0.3, ci_low=0.25, ci_high=0.35)
    >>> fit = N(damping=Damping("viscous", c=0.3), plausible=True,
    ...         fit=N(assessment=N(estimates=(est,))))
    >>> crit = N(damping=Damping("viscous", c=0.9), damping_factor=0.15)
    >>> damping_agreement([fit], crit).split(": ")[1]
    "criterion and fit DISAGREE beyond the fit's interval"
    """
    viscous = next((f for f in fits if f.damping.model == "viscous" and f.plausible), None)
    c_crit = criterion.damping.c
    d_crit = getattr(criterion, "damping_factor", None)
    said = f"criterion c = {c_crit:.4g} 1/s" + (f" (D = {d_crit:.3g})" if d_crit else "")
    if viscous is None or viscous.fit.assessment is None:
        return (f"  damping: Gibbs' {said}; no plausible viscous fit to compare it with "
                "(fit --model viscous): the criterion is not used here")
    est = next(e for e in viscous.fit.assessment.estimates if e.name == "c")
    inside = est.ci_low <= c_crit <= est.ci_high
    head = ("criterion and fit agree within the fit's interval" if inside else
            "criterion and fit DISAGREE beyond the fit's interval")
    return (f"  damping: {head}: Gibbs' {said} against the fitted c = {est.value:.4g} "
            f"[{est.ci_low:.4g}, {est.ci_high:.4g}] 1/s ({c_crit / est.value:.3g} x); the "
            "fit is used in this report" + _why(c_crit, est))


def _why(c_crit: float, est: object) -> str:
    if est.ci_low <= c_crit <= est.ci_high:
        return ""
    if c_crit > est.ci_high:
        return (" (the criterion reads pump slippage and every other loss between the "
                "polished rod and the production as rod damping)")
    return (" (a criterion below the fit: the production or the net lift overstated -- a "
            "fluid level above the pump lowers the lift -- or the fit's pump model wrong: "
            "see the pump-shape sensitivity)")
