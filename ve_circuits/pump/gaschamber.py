"""The pump chamber as a gas chamber: free gas obeying ``p V^n = const``, with a dead volume.

:func:`ve_circuits.pump.predict.predict_card` runs this model when the well has free gas
(``gas_fraction > 0``); with none it keeps its exact piecewise-linear chamber.

The chamber (SI, pressures gauge, ``P = p + 1 atm`` absolute):

* its volume is ``V = V_dead + A_p (u - u_0)``: ``u`` the plunger position, ``u_0`` its
  position hanging at the bottom of the polished rod's stroke, ``V_dead`` what is left
  there (the well's ``chamber_volume`` less the swept volume ``A_p S``);
* it holds liquid of volume ``L`` (incompressible: the gas's compressibility ``1/P``
  is three orders of magnitude above the liquid's ``1/K``) and an amount of free gas
  ``M``, counted as the volume it fills at the intake pressure.  The gas is a
  barotropic fluid of specific volume ``(P_in / P)^(1/n)``; it fills ``V - L``, so
  ``P = P_in (M / (V - L))^n`` (isothermal ``n = 1`` to adiabatic ``n = 1.4``; 1.67
  for a monatomic gas);
* the standing valve lets in the well's mixture, a fraction ``phi`` of free gas by
  volume at the intake pressure: ``L' += (1 - phi) q_sv``, ``M' += phi q_sv``;
* what leaves (the travelling valve, the plunger gap while ``p > p_d``) leaves as the
  chamber's homogeneous mixture: ``L' -= L q / V``, ``M' -= M q / V``; what the gap
  lets back in from the tubing is liquid.

The valves are the ideal check valves of the linear model: ``q_sv = g_sv max(0, p_in -
p - c)``, ``q_tv = g_tv (p - p_d - c)`` while ``p - p_d > c`` and the leak ``g_leak (p -
p_d)`` otherwise.

The engine (:func:`periodic_gas_chamber`): the rods, plunger and gap are linear, so they
are propagated exactly over each internal step (the switching engine's first-order hold,
:func:`ve_circuits.numerics.kernels.foh_step`, with the chamber pressure as an input);
the chamber's contents go by BDF2 and the step's end pressure is solved together with
the rods (implicit: the stiff gas spring and valves set no step limit).  The step is
controlled by step halving (``ERROR_TOL`` of the load range).  Checked against
:func:`scipy.integrate.solve_ivp` (Radau, rtol 1e-8) on the example gas card: the valve
instants agree to 4e-4 s; Radau takes about 30 times as long (docs/pump.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.timedomain.switching import SwitchedResponse, SwitchEvent
from ve_circuits.units import STANDARD_ATMOSPHERE

__all__ = ["ATMOSPHERE", "GasChamber", "LinearRods", "gas_pressure", "periodic_gas_chamber"]

ATMOSPHERE = STANDARD_ATMOSPHERE  #: [Pa]: gauge + this = absolute (units.py)
RTOL = 1e-8  #: the integrator's relative tolerance
ATOL = 1e-10  #: its absolute tolerance, on states scaled to order one


@dataclass(frozen=True)
class GasChamber:
    """The chamber, its valves and its gas (SI; pressures gauge).

    ``area`` is the plunger's; ``coupling``, ``drag`` and ``gap_conductance`` are the
    plunger gap's (:class:`ve_circuits.pump.gap.AnnularGap`); ``crack`` is both valves'
    opening pressure.
    """

    area: float
    dead_volume: float
    gas_fraction: float
    exponent: float
    intake_pressure: float
    discharge_pressure: float
    inflow_conductance: float
    valve_conductance: float
    leak_conductance: float
    gap_conductance: float
    coupling: float
    crack: float

    def __post_init__(self) -> None:
        if not 0 < self.gas_fraction < 1:
            raise AnalysisError(f"the gas chamber's free-gas fraction must be in (0, 1), got "
                                f"{self.gas_fraction!r}")
        if not 1.0 <= self.exponent <= 5 / 3:
            raise AnalysisError(f"the polytropic exponent n must be in [1, 1.67] (1 "
                                f"isothermal, 1.4 adiabatic air), got {self.exponent!r}")
        if not self.dead_volume > 0:
            raise AnalysisError(
                f"the gas chamber needs a dead volume > 0 (the chamber volume less the swept "
                f"volume), got {self.dead_volume!r} m^3: give a larger chamber_volume")
        if not self.intake_pressure > -ATMOSPHERE:
            raise AnalysisError("the intake pressure is below vacuum")


def gas_pressure(gas: float, gas_volume: float, *, intake: float, exponent: float) -> float:
    """Gauge pressure [Pa] of ``gas`` (its volume at the gauge ``intake`` pressure) in
    ``gas_volume`` [m^3]: ``P = P_in (gas / gas_volume)^n`` absolute.

    >>> round(gas_pressure(2.0, 1.0, intake=0.0, exponent=1.0) / ATMOSPHERE, 12)  # Boyle
    1.0
    """
    if not gas_volume > 0:
        raise AnalysisError(f"the gas chamber's gas volume is {gas_volume:.3g} m^3: the "
                            "plunger has squeezed out all its gas (liquid-locked)")
    return (intake + ATMOSPHERE) * (gas / gas_volume) ** exponent - ATMOSPHERE


@dataclass(frozen=True)
class LinearRods:
    """The linear rest of the pump: the rods, plunger and gap with the chamber held at
    ``p_ref`` (``x' = A x + B [x_pr, 1]``, outputs ``C x + D [x_pr, 1]``)."""

    A: np.ndarray  # (N, N) rods with the chamber at the reference pressure p_ref
    B: np.ndarray  # (N, 2) inputs: polished-rod position, 1
    C: np.ndarray  # (6, N) the outputs of predict.OUTPUTS with p = p_ref
    D: np.ndarray
    bottom: int  # index of the plunger's position state (its velocity is bottom + N/2)
    mass: float  # the plunger node's mass
    p_ref: float
    u0: float  # plunger position at the bottom of the stroke, hanging


class _Chamber:
    """One step of the chamber: given the plunger's free motion over the step, the end
    pressure that the rods, the valves and the gas agree on."""

    def __init__(self, rods: LinearRods, ch: GasChamber, h: float):
        from ve_circuits.numerics.kernels import foh_step

        n = rods.A.shape[0]
        self.iu, self.iv = rods.bottom, rods.bottom + n // 2
        Bb = np.zeros((n, 3))
        Bb[:, :2] = rods.B
        Bb[self.iv, 2] = (ch.area + ch.coupling) / rods.mass  # input 3: p - p_ref
        self.Ad, self.B0, self.B1 = foh_step(rods.A, Bb, h)
        self.g = self.B1[:, 2].copy()
        self.gu, self.gv = float(self.g[self.iu]), float(self.g[self.iv])
        self.slope = 1.0  # d residual / dp of the last step (1 for a stiff chamber)
        self.h, self.r, self.ch = h, rods, ch
        self.p_in_abs = ch.intake_pressure + ATMOSPHERE

    def volume(self, u: float) -> float:
        V = self.ch.dead_volume + self.ch.area * (u - self.r.u0)
        if not V > 0:
            raise AnalysisError(
                f"the plunger reaches the bottom of the pump (its chamber volume is {V:.3g} "
                "m^3): it would tag; give a larger dead volume (chamber_volume)")
        return V

    def flows(self, p: float, v: float) -> tuple[float, float, float]:
        """Standing-valve flow in, travelling-valve flow out, gap flow out [m^3/s]."""
        ch = self.ch
        s_sv = ch.intake_pressure - p - ch.crack
        s_tv = p - ch.discharge_pressure - ch.crack
        q_sv = ch.inflow_conductance * s_sv if s_sv > 0 else 0.0
        q_tv = (ch.valve_conductance * s_tv if s_tv > 0
                else ch.leak_conductance * (p - ch.discharge_pressure))
        q_gap = ch.gap_conductance * (p - ch.discharge_pressure) + ch.coupling * v
        return q_sv, q_tv, q_gap

    def contents(self, p: float, u: float, v: float, a_liq: float, a_gas: float,
                 beta: float) -> tuple[float, float, float]:
        """``(L, M, V)`` at the step's end by the implicit (BDF) formula, given ``p``."""
        ch = self.ch
        V = ch.dead_volume + ch.area * (u - self.r.u0)
        if not V > 0:
            self.volume(u)  # refuses
        q_sv, q_tv, q_gap = self.flows(p, v)
        out = (q_tv if q_tv > 0 else 0.0) + (q_gap if q_gap > 0 else 0.0)  # the mixture
        back = -(q_tv if q_tv < 0 else 0.0) - (q_gap if q_gap < 0 else 0.0)  # liquid
        bh = beta * self.h
        keep = 1.0 + bh * out / V
        return ((a_liq + bh * ((1 - ch.gas_fraction) * q_sv + back)) / keep,
                (a_gas + bh * ch.gas_fraction * q_sv) / keep, V)

    def solve(self, xf: np.ndarray, p0: float, a_liq: float, a_gas: float, beta: float
              ) -> tuple[float, float, float]:
        """The end pressure ``p`` (and ``L``, ``M``) of a step whose rods would end at
        ``xf + g (p - p_ref)``: the root of ``p - P(L, M, V)``.  Newton's method from
        ``p0`` (difference quotients), to 1e-12 of the absolute discharge pressure; when it
        does not settle in 8 iterations, the root is bracketed and found by Brent's method."""
        ch, r = self.ch, self.r
        uf, vf, gu, gv = float(xf[self.iu]), float(xf[self.iv]), self.gu, self.gv
        n_exp, p_in_abs, p_ref, contents = ch.exponent, self.p_in_abs, r.p_ref, self.contents

        def residual(p: float) -> float:
            dp = p - p_ref
            liq, gas, V = contents(p, uf + gu * dp, vf + gv * dp, a_liq, a_gas, beta)
            if V - liq <= 0:
                return -math.inf  # the gas would be squeezed to nothing: p is too low
            return p - (p_in_abs * (gas / (V - liq)) ** n_exp - ATMOSPHERE)

        scale = ch.discharge_pressure + ATMOSPHERE
        p, tol = p0, 1e-12 * scale
        f = residual(p)
        slope = self.slope
        for _ in range(12):  # Newton with the last step's slope, then secant updates
            if not (math.isfinite(f) and slope > 0):
                break
            step = f / slope
            p_new = p - step
            if abs(step) < tol:
                dp = p_new - p_ref
                liq, gas, _ = contents(p_new, uf + gu * dp, vf + gv * dp, a_liq, a_gas, beta)
                self.slope = slope
                return p_new, liq, gas
            f_new = residual(p_new)
            if math.isfinite(f_new) and f_new != f:
                slope = (f_new - f) / (p_new - p)
            p, f = p_new, f_new
        self.slope = 1.0
        return self._bracketed(residual, p0, (uf, vf, gu, gv), a_liq, a_gas, beta)

    def _bracketed(self, residual, p0: float, free, a_liq: float, a_gas: float,
                   beta: float) -> tuple[float, float, float]:
        from scipy.optimize import brentq

        ch = self.ch
        scale = ch.discharge_pressure + ATMOSPHERE
        lo = hi = p0
        step = 1e-3 * scale
        while residual(hi) < 0:
            hi += step
            step *= 2
            if step > 1e12:
                raise AnalysisError("the gas chamber's pressure has no root below 1e12 Pa")
        step, floor = 1e-3 * scale, -ATMOSPHERE * (1 - 1e-12)
        while lo > floor and residual(lo) > 0:
            lo = max(lo - step, floor)
            step *= 2
        p = brentq(residual, lo, hi, xtol=1e-12 * scale, rtol=1e-14)
        uf, vf, gu, gv = free
        dp = p - self.r.p_ref
        liq, gas, _ = self.contents(p, uf + gu * dp, vf + gv * dp, a_liq, a_gas, beta)
        return p, liq, gas


def _stroke(cham: _Chamber, drive: np.ndarray, x0: np.ndarray, c0: np.ndarray, p0: float,
            c_prev: np.ndarray | None):
    """One stroke of internal steps: the rods exactly (first-order hold in the drive and
    in the chamber's pressure), the chamber's contents by BDF2 (backward Euler on the
    first step of a run).  Returns the states and pressures at every internal step."""
    steps = drive.size - 1
    N = x0.size
    xs, cs, ps = np.empty((steps + 1, N)), np.empty((steps + 1, 2)), np.empty(steps + 1)
    xs[0], cs[0], ps[0] = x0, c0, p0
    p_ref = cham.r.p_ref
    # the drive's part of every step at once: B0 [x_k, 1] + B1 [x_k+1, 1]
    known = (np.outer(drive[:-1], cham.B0[:, 0]) + np.outer(drive[1:], cham.B1[:, 0])
             + cham.B0[:, 1] + cham.B1[:, 1])
    b0p, Ad, g = cham.B0[:, 2], cham.Ad, cham.g
    for k in range(steps):
        xf = Ad @ xs[k] + known[k] + b0p * (ps[k] - p_ref)
        prev = c_prev if k == 0 else cs[k - 1]
        if prev is None:
            a_liq, a_gas, beta = cs[k, 0], cs[k, 1], 1.0
        else:
            a_liq, a_gas = (4 * cs[k] - prev) / 3
            beta = 2.0 / 3.0
        p, liq, gas = cham.solve(xf, ps[k], a_liq, a_gas, beta)
        xs[k + 1] = xf + g * (p - p_ref)
        cs[k + 1], ps[k + 1] = (liq, gas), p
    return xs, cs, ps


def _events(cham: _Chamber, t: np.ndarray, ps: np.ndarray) -> tuple[SwitchEvent, ...]:
    """The valve instants: where ``p_in - p - c`` and ``p - p_d - c`` change sign
    (linear interpolation between internal steps)."""
    ch = cham.ch
    events = []
    for k, (name, s) in enumerate((
            ("standing valve", ch.intake_pressure - ps - ch.crack),
            ("travelling valve", ps - ch.discharge_pressure - ch.crack))):
        on = s > 0
        for i in np.flatnonzero(on[1:] != on[:-1]):
            when = t[i] + (t[i + 1] - t[i]) * s[i] / (s[i] - s[i + 1])
            events.append(SwitchEvent(float(when), k, name, bool(on[i + 1])))
    return tuple(sorted(events, key=lambda e: e.time))


def _outputs(cham: _Chamber, xs: np.ndarray, ps: np.ndarray, drive: np.ndarray) -> np.ndarray:
    ch, r = cham.ch, cham.r
    y = xs @ r.C.T + np.outer(drive, r.D[:, 0]) + r.D[:, 1]
    y[:, 2] -= (ch.area + ch.coupling) * (ps - r.p_ref)
    y[:, 3] = ps
    for i, (p, v) in enumerate(zip(ps, xs[:, cham.iv], strict=True)):
        y[i, 4], y[i, 5], _ = cham.flows(float(p), float(v))
    return y


def _start(ch: GasChamber) -> tuple[np.ndarray, float]:
    """The chamber at the discharge pressure, its dead volume holding the inflow's gas
    fraction at the intake pressure: ``(L, M)`` and ``p``."""
    gas = ch.gas_fraction * ch.dead_volume
    vol = gas * ((ch.intake_pressure + ATMOSPHERE)
                 / (ch.discharge_pressure + ATMOSPHERE)) ** (1 / ch.exponent)
    return np.array([ch.dead_volume - vol, gas]), ch.discharge_pressure


def _halved_error(rods: LinearRods, chamber: GasChamber, fine_t: np.ndarray, drive,
                  start, cham: _Chamber, xs: np.ndarray, ps: np.ndarray) -> float:
    """The converged stroke again on half the internal step, from the same start: the
    larger change of the pump load and the chamber pressure over their ranges."""
    half_t = np.linspace(fine_t[0], fine_t[-1], 2 * (fine_t.size - 1) + 1)
    half = _Chamber(rods, chamber, float(half_t[1] - half_t[0]))
    xd = np.asarray(drive(half_t), dtype=float)
    xh, _, ph = _stroke(half, xd, start[0], start[1], start[2], None)
    load = (chamber.area + chamber.coupling) * ps
    load_h = (chamber.area + chamber.coupling) * ph[::2]
    dv = np.abs(xh[::2, cham.iv] - xs[:, cham.iv]).max() / (np.ptp(xs[:, cham.iv]) + 1e-300)
    # the plunger speed too: the pressure alone misses an error in the rods' ringing
    dl = np.abs(load_h - load).max() / (np.ptp(load) + 1e-300)
    return float(max(dl, dv))


#: The step-halving error estimate a gas-chamber stroke must meet (of the load range).
ERROR_TOL = 1e-3
#: The internal step the first try aims at [s]; refined by halving until ERROR_TOL holds.
FIRST_STEP = 5e-3
#: At most this many internal steps per stroke (a bound before the work is spent).
MAX_STEPS = 64_000


def periodic_gas_chamber(rods: LinearRods, chamber: GasChamber, t: np.ndarray,
                         drive: Callable[[np.ndarray], np.ndarray], *, x0: np.ndarray,
                         tol: float = 1e-7, max_periods: int = 200
                         ) -> tuple[SwitchedResponse, int, str]:
    """One stroke of the gas-chamber pump in periodic steady state.

    Each interval of the grid ``t`` is cut into internal steps.  The rods are
    propagated exactly (a first-order hold in the polished-rod position and in the
    chamber pressure); the chamber's liquid and gas by BDF2, the end pressure of each
    step solved with the rods (an implicit step: no stability limit from the stiff gas
    or valves).  Converged when a stroke's end state is its start to ``tol`` of each
    state's range.  **Error control**: the converged stroke is run again on half the
    internal step; the larger difference of the pump load and the plunger speed, over
    their ranges, is the error estimate.  Past :data:`ERROR_TOL` the internal step is
    halved and the stroke run again, up to :data:`MAX_STEPS` internal steps a stroke.

    ``x0`` is the rods' starting state.  Returns the response (states: the rods', then
    the chamber's liquid ``L`` and gas ``M``; outputs as
    :data:`ve_circuits.pump.predict.OUTPUTS`), the strokes run and a line that names the
    engine, its step and its error estimate.

    Raises
    ------
    AnalysisError
        If the plunger reaches the bottom of the pump, no steady state comes within
        ``max_periods`` strokes, or the error estimate is above :data:`ERROR_TOL` at
        :data:`MAX_STEPS`.
    """
    if t.size < 2:
        raise AnalysisError("the gas chamber needs a grid of at least two times")
    substeps = max(1, math.ceil((t[1] - t[0]) / FIRST_STEP))
    x, start = np.asarray(x0, dtype=float), None
    while True:
        fine_t = np.linspace(t[0], t[-1], (t.size - 1) * substeps + 1)
        cham = _Chamber(rods, chamber, float(fine_t[1] - fine_t[0]))
        (xs, cs, ps), period, start = _periodic(cham, drive(fine_t), x, start, tol,
                                                max_periods)
        error = _halved_error(rods, chamber, fine_t, drive, start, cham, xs, ps)
        if error <= ERROR_TOL:
            break
        if 2 * (fine_t.size - 1) > MAX_STEPS:
            raise AnalysisError(
                f"the gas chamber's step-halving error estimate is {error:.2g} of the load "
                f"range (more than {ERROR_TOL:g}) at {fine_t.size - 1:,} internal steps a "
                f"stroke, the most allowed ({MAX_STEPS:,})")
        substeps *= 2
        x = start[0]
    events = _events(cham, fine_t, ps)
    every = slice(None, None, substeps)
    xs, cs, ps = xs[every], cs[every], ps[every]
    y = _outputs(cham, xs, ps, drive(t))
    on = np.column_stack((y[:, 4] > 0, y[:, 3] - chamber.discharge_pressure > chamber.crack,
                          np.zeros(t.size, bool)))
    engine = (f"gas chamber p V^{chamber.exponent:g} = const: rods exact (first-order hold), "
              f"chamber BDF2 with an implicit pressure, internal step {cham.h * 1e3:.3g} ms "
              f"({substeps} per grid step); step-halving error estimate {error:.1e} of the "
              f"load range (tolerance {ERROR_TOL:g}); periodic to {tol:g} after {period} "
              "strokes")
    return SwitchedResponse(t, np.column_stack((xs, cs)), y, on, events), period, engine


def _periodic(cham: _Chamber, xd: np.ndarray, x: np.ndarray, start, tol: float,
              max_periods: int):
    """Strokes from ``x`` (and the chamber's ``start``, or its first state) until one
    repeats; the last stroke, the strokes run and the last stroke's start."""
    c0, p0 = _start(cham.ch) if start is None else (start[1], start[2])
    prev = None
    for period in range(1, max_periods + 1):
        xs, cs, ps = _stroke(cham, xd, x, c0, p0, prev)
        zs = np.column_stack((xs, cs))
        span = np.ptp(zs, axis=0) + 1e-300
        change = np.max(np.abs(zs[-1] - zs[0]) / np.maximum(span, np.abs(zs).max(axis=0)
                                                             * 1e-12))
        first = (xs[0], cs[0], ps[0])
        x, c0, p0, prev = xs[-1], cs[-1], ps[-1], cs[-2]
        if change < tol:
            return (xs, cs, ps), period, first
    raise AnalysisError(f"the gas chamber reached no periodic steady state after "
                        f"{max_periods} strokes (last change {change:.3g} of the state's "
                        "range)")
