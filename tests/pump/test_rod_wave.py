"""The predicted card against an independent program: the rod wave equation by finite differences.

The program below is written here, not taken from the package: the rod string as
the continuum ``rho A u_tt = E A u_xx - nu rho A u_t - rho_b A g`` (viscous Gibbs
damping, buoyant weight), discretised on a fine uniform grid (100 cells where the
package's model has 20 segments) and stepped explicitly (symplectic Euler,
Courant number 0.4), with the polished rod imposed at the top and at the bottom
the same pump as the package's model: plunger area, barrel gap (Poiseuille,
Couette, shear drag), chamber compliance that can hold a void, standing and
travelling valves with open resistances and opening pressures.  The chamber is
stepped by backward Euler (its time constant is ~1 ms), solved exactly on the
piecewise-linear valve laws.  No part of ``ve_circuits.pump.predict`` runs in it
except the well's input numbers (the record ``example_well`` and its properties).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.pump.predict import example_well, predict_card, well_hand_estimate
from ve_circuits.units import IN, LBF

G = 9.80665


def _chamber(w, v, dt, well):
    """Backward-Euler step of the chamber volume ``w``; returns (w_new, p_new)."""
    gap = well.gap
    comp, pv, pd, pin = well.compliance, well.void_pressure, well.discharge_pressure, \
        well.intake_pressure
    crack, rsv, rtv, rleak = well.valve_opening, well.inflow_resistance, \
        well.valve_resistance, well.tv_leak_resistance
    area = well.plunger_area + gap.coupling

    def rhs(p):  # dw/dt at chamber pressure p
        q_sv = max(pin - p - crack, 0.0) / rsv
        q_tv = (p - pd - crack) / rtv if p - pd - crack > 0 else (p - pd) / rleak
        return q_sv - q_tv - gap.conductance * (p - pd) - area * v

    def f(p):  # residual of (p - pv) C = w + dt rhs(p): increasing in p
        return (p - pv) * comp - w - dt * rhs(p)

    if f(pv) >= 0:  # the chamber cannot hold positive volume: a void at pv
        return w + dt * rhs(pv), pv
    # f is piecewise linear with kinks at the valve openings: bracket, then solve the piece
    knots = sorted({pin - crack, pd + crack, pd})
    lo = pv
    for knot in [*knots, math.inf]:
        hi = knot if math.isfinite(knot) else max(lo, pd) + 1e9
        if knot <= lo:
            continue
        if f(hi) >= 0:
            f_lo, f_hi = f(lo), f(hi)
            p = lo - f_lo * (hi - lo) / (f_hi - f_lo)
            return (p - pv) * comp, p
        lo = hi
    raise AssertionError("chamber pressure not bracketed")


def _motion(well, t):
    """Polished-rod position, velocity, acceleration: harmonic, or a slider crank
    (crank radius S/2, connecting rod S/(2 r)), differentiated numerically here."""
    omega = 2 * math.pi / well.period
    half = well.stroke / 2

    def x(tt):
        theta = omega * tt
        out = half * (1 - np.cos(theta))
        if well.motion == "crank":
            r = well.crank_ratio
            out = out + half / r * (1 - np.sqrt(1 - (r * np.sin(theta)) ** 2))
        return out

    h = 1e-4 * well.period
    return x(t), (x(t + h) - x(t - h)) / (2 * h), (x(t + h) - 2 * x(t) + x(t - h)) / h**2


def _fd_card(well, *, cells=100, courant=0.4, max_strokes=20):
    """Steady-state stroke of the finite-difference rod + pump: t, x_pr, load, plunger."""
    rods = well.rods
    dx = rods.length / cells
    speed = math.sqrt(rods.modulus / rods.density)
    dt0 = courant * dx / speed
    steps = math.ceil(well.period / dt0)
    dt = well.period / steps
    mass = rods.density * rods.area * dx
    k = rods.modulus * rods.area / dx
    nu, gb = well.damping, G * (1 - well.fluid_density / rods.density)
    m = np.full(cells, mass)
    m[-1] = mass / 2  # node `cells` is the pump end: half a cell; the top half cell is imposed
    tgrid = np.arange(steps + 1) * dt
    x_pr, v_pr, a_pr = _motion(well, tgrid)
    # static start: rods hanging, travelling valve open (chamber at discharge pressure)
    below = gb * np.cumsum(m[::-1])[::-1]  # weight below each spring
    u = x_pr[0] - np.cumsum(below / k)
    v = np.zeros(cells)
    pd = well.discharge_pressure
    w, p = (pd - well.void_pressure) * well.compliance, pd
    area, drag = well.plunger_area + well.gap.coupling, well.gap.drag
    peaks = []
    for _ in range(max_strokes):
        load = np.empty(steps + 1)
        plunger = np.empty(steps + 1)
        for n in range(steps + 1):
            tension = np.empty(cells)
            tension[0] = k * (x_pr[n] - u[0])
            tension[1:] = k * (u[:-1] - u[1:])
            load[n] = tension[0] + mass / 2 * (gb + a_pr[n]) + nu * mass / 2 * v_pr[n]
            plunger[n] = u[-1]
            if n == steps:
                break
            force = tension.copy()
            force[:-1] -= tension[1:]
            force[-1] += area * (p - pd) - drag * v[-1]
            v += dt * (force / m - nu * v - gb)
            u += dt * v
            w, p = _chamber(w, v[-1], dt, well)
        peaks.append((load.max(), load.min()))
        if len(peaks) > 1 and np.allclose(peaks[-1], peaks[-2], rtol=2e-5):
            return tgrid, x_pr, load, plunger - plunger.min()
    raise AssertionError(f"no steady state in {max_strokes} strokes: {peaks[-3:]}")


@pytest.fixture(scope="module")
def both():
    well = example_well()
    return well, predict_card(well, steps=2000), _fd_card(well)


@pytest.mark.slow
def test_lumped_card_matches_the_wave_equation_solved_independently(both):
    """20 lumped segments against the 100-cell continuum: loads within 0.5 %, shape within
    1 % of the load range everywhere, plunger stroke within 0.2 in."""
    well, card, (t, _, load, plunger) = both
    assert card.surface_load.max() == pytest.approx(load.max(), rel=0.005)
    assert card.surface_load.min() == pytest.approx(load.min(), rel=0.005)
    assert card.pump_position.max() == pytest.approx(plunger.max(), abs=0.2 * IN)
    lumped = np.interp(t, card.t, card.surface_load)
    assert np.max(np.abs(lumped - load)) < 0.01 * np.ptp(load)
    # the independent program obeys the steady-state law too: mean polished-rod load is the
    # buoyant rod weight plus the mean pump load; here simply >= the buoyant weight
    wrf = well.rods.weight * (1 - well.fluid_density / well.rods.density)
    assert np.mean(load) > wrf


def test_typical_well_against_the_classical_hand_estimates(both):
    """The Done-when point: 4,000 ft of 7/8 in rods, 1.75 in plunger, 6.4 SPM, 100 in stroke.

    * Plunger stroke, elastic hand method (stroke - fluid-load rod stretch + inertial
      overtravel): model and the continuum within 0.3 % of it.
    * Peak and minimum polished-rod loads, Mills' rigid-rod estimate
      (W_rf + F_o + W_r alpha, W_rf - W_r alpha): the model is +14.5 % / -21.6 % off, and
      this independent wave-equation program agrees with the model, not with Mills: the
      difference is the rods' elastic response to the fluid-load transfer, which a
      rigid-rod formula leaves out.
    * The same loads with the rod-wave term (handcalc, docs/pump.md: the rods' impedance
      times the polished-rod speed when the plunger is let go): the continuum is within
      1 % of it (measured +0.15 % / +0.66 %), which checks the hand formula against a
      program that does not share its assumptions (test_predict checks the model against
      the same formula worked by hand in field units).
    """
    well, card, (_, _, load, plunger) = both
    h = well_hand_estimate(well)
    assert h.plunger_stroke / IN == pytest.approx(94.57, abs=0.01)
    assert card.pump_position.max() == pytest.approx(h.plunger_stroke, rel=0.003)
    assert plunger.max() == pytest.approx(h.plunger_stroke, rel=0.003)
    # the continuum reproduces the disagreement with Mills (it is physics, not lumping)
    for peak in (card.surface_load.max(), load.max()):
        assert peak / h.pprl - 1 == pytest.approx(0.145, abs=0.01)
    for low in (card.surface_load.min(), load.min()):
        assert low / h.mprl - 1 == pytest.approx(-0.216, abs=0.01)
    assert h.pprl / LBF == pytest.approx(10274, abs=2) and not h.rigid
    assert load.max() == pytest.approx(h.wave_pprl, rel=0.01)
    assert load.min() == pytest.approx(h.wave_mprl, rel=0.01)


@pytest.mark.slow
def test_the_data_card_well_engine_is_closer_to_the_continuum_than_the_old_rk4_ladder():
    """netlists/data/cards: the crank-driven well whose CSV the old RK4 loop made with a
    bottom-lumped ladder.  The engine's card (the rod-string generator's lumping, 20
    segments) is compared with the continuum solved here; the CSV is further from it: the
    6 % pointwise difference between engine and CSV (test_predict) is the old lumping's
    error, not the engine's."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location(
        "make_cards", root / "netlists" / "data" / "cards" / "make_cards.py")
    make_cards = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_cards)
    well = make_cards._well()
    card = predict_card(well, steps=2000)
    t, _, load, _ = _fd_card(well)
    old = np.loadtxt(root / "netlists" / "data" / "cards" / "rodstring_20seg.csv",
                     delimiter=",", comments="#", skiprows=8)
    fd_at_csv = np.interp(old[:, 0], t, load) / LBF
    engine_at_csv = np.interp(old[:, 0], card.t, card.surface_load) / LBF
    span = np.ptp(fd_at_csv)
    engine_err = np.max(np.abs(engine_at_csv - fd_at_csv)) / span
    csv_err = np.max(np.abs(old[:, 2] - fd_at_csv)) / span
    # measured: engine 1.6 %, CSV 5.9 % of the load range, at worst, from the continuum
    assert engine_err < 0.025 and csv_err > 2 * engine_err
    import re

    text = " ".join((root / "docs" / "pump.md").read_text(encoding="utf-8").split())
    said = re.search(r"the engine's card is within ([\d.]+) % of the load range of a "
                     r"finite-difference continuum solution everywhere; the committed CSV, "
                     r"made by the old RK4 loop on the old ladder, is ([\d.]+) % off", text)
    assert said, "docs/pump.md: the data-card sentence changed: update this test"
    assert (round(100 * engine_err, 1), round(100 * csv_err, 1)) == tuple(
        float(v) for v in said.groups())


def test_the_excess_over_mills_is_the_fluid_load_transfer():
    """Why the typical well misses Mills: take the fluid load away (intake pressure raised
    to within 50 lbf of the discharge) and the model's loads come to within 3 % of Mills'
    rigid-rod estimate at the same 6.4 SPM; the excess grows with the fluid load
    (measured +227, +447, +1141, +1495 lbf for F_o = 50, 387, 1349, 2551 lbf)."""
    from ve_circuits.units import PSI

    excess = []
    for intake in (1540, 500):
        well = example_well(intake_pressure=intake * PSI)
        card = predict_card(well, steps=1000)
        h = well_hand_estimate(well)
        excess.append((card.surface_load.max() - h.pprl, h.mprl - card.surface_load.min()))
        if intake == 1540:
            assert h.fluid_load / LBF == pytest.approx(50, abs=2)
            assert card.surface_load.max() == pytest.approx(h.pprl, rel=0.03)
            assert card.surface_load.min() == pytest.approx(h.mprl, rel=0.035)
    (small_up, small_down), (full_up, full_down) = excess
    assert small_up < 0.2 * full_up and small_down < 0.2 * full_down


def test_docs_quote_this_continuum_solution(both):
    """docs/pump.md's sentences about this finite-difference solution, read from the page:
    its loads and plunger stroke, their distance from the rod-wave estimate, and the
    20-segment model's distance from it (the 200-cell figure is not rerun here)."""
    import re
    from pathlib import Path

    from ve_circuits.pump.predict import well_hand_estimate

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "pump.md")
                    .read_text(encoding="utf-8").split())
    found = re.search(
        r"gives, at 6\.4 SPM: - PPRL ([\d,]+) lbf and MPRL ([\d,]+) lbf, \+([\d.]+) % and "
        r"\+([\d.]+) % from the rod-wave estimate; - a plunger stroke of ([\d.]+) in; .*? The "
        r"20-segment model is −([\d.]+) % / \+([\d.]+) % / ([\d.]+) in from it, and its whole "
        r"surface card is within ([\d.]+) % of the load range", text)
    assert found, "docs/pump.md: the finite-difference sentences changed: update this test"
    pprl, mprl, up, down, stroke, m_up, m_down, m_stroke, shape = (
        float(v.replace(",", "")) for v in found.groups())
    well, card, (t, _, load, plunger) = both
    h = well_hand_estimate(well)
    assert (pprl, mprl) == (pytest.approx(load.max() / LBF, abs=0.5),
                            pytest.approx(load.min() / LBF, abs=0.5))
    assert up == pytest.approx(100 * (load.max() / h.wave_pprl - 1), abs=0.006)
    assert down == pytest.approx(100 * (load.min() / h.wave_mprl - 1), abs=0.006)
    assert stroke == pytest.approx(plunger.max() / IN, abs=0.005)
    assert -m_up == pytest.approx(100 * (card.surface_load.max() / load.max() - 1), abs=0.006)
    assert m_down == pytest.approx(100 * (card.surface_load.min() / load.min() - 1), abs=0.051)
    assert m_stroke == pytest.approx(abs(card.pump_position.max() - plunger.max()) / IN,
                                     abs=0.005)
    lumped = np.interp(t, card.t, card.surface_load)
    worst = np.max(np.abs(lumped - load)) / np.ptp(load)
    assert worst <= shape / 100 and worst > (shape - 0.1) / 100
