"""predict's gas chamber (p V^n = const, a dead volume) against hand algebra and Radau.

The hand calculation is quasi-static: the plunger moves slowly enough that the chamber's
pressure is the gas law's, the valves open when that pressure crosses the intake (less
the opening pressure) or the discharge (plus it), and what the travelling valve lets
out is the chamber's homogeneous mixture.  It is a fixed point between the bottom and
the top of the stroke, solved here by iteration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.pump.predict import example_well, polished_rod_position, predict_card
from ve_circuits.units import IN, PSI, G

ATM = 101325.0


def _static_plunger(well) -> float:
    """The plunger's displacement hanging at the bottom of the stroke, by hand: the
    lumped string (half cells at its ends) stretches as the bar, ``w' L^2 / (2 E A)`` under
    its buoyant weight; the travelling valve held open by its opening pressure pushes the
    plunger up by ``A_p c``, against the string's ``E A / L``."""
    rods = well.rods
    buoyant = rods.density * G * (1 - well.fluid_density / rods.density) * rods.area
    stiffness = rods.modulus * rods.area / rods.length
    return -buoyant * rods.length**2 / (2 * rods.modulus * rods.area) \
        + well.plunger_area * well.valve_opening / stiffness


def quasi_static(well, *, lowest: float, stroke: float) -> tuple[float, float]:
    """Pick-up (standing valve opens, from the bottom) and unloading (travelling valve
    opens, from the bottom) of a gas chamber, quasi-static, polytropic ``P G^n``.

    ``lowest``: the plunger's lowest displacement; ``stroke``: its travel.  The chamber
    volume at the bottom is the dead volume plus ``A_p (lowest - static)``."""
    n, ap, c, phi = well.gas_exponent, well.plunger_area, well.valve_opening, well.gas_fraction
    p_in, p_d = well.intake_pressure + ATM, well.discharge_pressure + ATM
    p_sv, p_tv = p_in - c, p_d + c  # the chamber pressures at which the valves open
    v_low = well.chamber_volume - ap * well.stroke + ap * (lowest - _static_plunger(well))
    v_top = v_low + ap * stroke
    gas_b, liq_b = 0.1 * v_low, 0.9 * v_low  # at the bottom, at p_tv
    for _ in range(300):
        # upstroke, both valves shut: the gas expands from p_tv to p_sv
        pick_up = gas_b * ((p_tv / p_sv) ** (1 / n) - 1) / ap
        # filling at p_sv: Q of mixture (a fraction phi of gas by volume at p_in)
        expanded = gas_b * (p_tv / p_sv) ** (1 / n)
        in_gas = phi * (p_in / p_sv) ** (1 / n)
        q = (v_top - liq_b - expanded) / ((1 - phi) + in_gas)
        liq_t, gas_t = liq_b + (1 - phi) * q, expanded + in_gas * q
        # downstroke, both shut: compressed from p_sv to p_tv
        gas_o = gas_t * (p_sv / p_tv) ** (1 / n)
        unload = stroke - (gas_t - gas_o) / ap
        # expelled at p_tv as the homogeneous mixture: the fractions hold to the bottom
        alpha = gas_o / (gas_o + liq_t)
        gas_b, liq_b = alpha * v_low, (1 - alpha) * v_low
    return pick_up, unload


def _valve_positions(card):
    at = {}
    for e in card.response.events:
        at.setdefault((e.name, e.on), float(np.interp(e.time, card.t, card.pump_position)))
    return at[("standing valve", True)], at[("travelling valve", True)]


@pytest.mark.parametrize("change", [
    {},  # the gas card of docs/figures/pump_cards.png: 20 % gas, 6.4 SPM
    {"gas_fraction": 0.4, "spm": 4.0},
    {"gas_fraction": 0.2, "gas_exponent": 1.4},  # adiabatic
])
def test_gas_card_valve_points_within_5_percent_of_quasi_static(change):
    """The pick-up and the unloading points of the predicted gas card are those of the
    quasi-static gas law (within 5 %; the model's rods ring, its valves have flow
    resistances and its plunger gap leaks, none of which the hand calculation has)."""
    well = example_well(**{"gas_fraction": 0.2, **change})
    card = predict_card(well, steps=1000)
    n = well.rods.segments
    plunger = card.response.x[:, n - 1]
    pick_up, unload = quasi_static(well, lowest=float(plunger.min()),
                                   stroke=float(card.pump_position.max()))
    got_pick_up, got_unload = _valve_positions(card)
    assert got_pick_up == pytest.approx(pick_up, rel=0.05)
    assert got_unload == pytest.approx(unload, rel=0.05)
    # the true shape: a short pick-up and a long unloading, not a parallelogram
    stroke = card.pump_position.max()
    assert got_pick_up < 0.6 * (stroke - got_unload)
    assert "gas chamber" in card.engine and "error estimate" in card.engine


def test_gas_card_unloading_is_concave():
    """While both valves are shut on the downstroke, the chamber pressure rises as
    ``(V0 / (V0 - A_p s))^n``: faster and faster (a concave unloading curve on the pump
    card, load falling), not the straight line of a linear compliance."""
    card = predict_card(example_well(gas_fraction=0.2), steps=1000)
    top = int(np.argmax(card.pump_position))
    tv_open = next(e.time for e in card.response.events
                   if e.name == "travelling valve" and e.on and e.time > card.t[top])
    shut = (card.t > card.t[top] + 0.2) & (card.t < tv_open - 0.1)
    x, p = card.pump_position[shut], card.chamber_pressure[shut]
    slope = np.diff(p) / np.diff(x)  # dp/dx < 0 (x falls, p rises) and steepening
    assert np.all(slope < 0)
    assert abs(slope[-1]) > 2 * abs(slope[0])


@pytest.mark.slow
def test_gas_card_against_an_independent_radau_integration():
    """A 4-segment well: the periodic card, restarted from its first state, is followed
    for one stroke by scipy's Radau on equations written out here (rods by Newton's law
    node by node; the chamber's liquid and gas balance), to 2e-3 of the load range."""
    from scipy.integrate import solve_ivp

    from ve_circuits.pump.predict import bar_rods, rod_ladder

    rods = bar_rods(length=4000 * 0.3048, diameter=0.875 * IN, segments=4)
    well = example_well(rods=rods, gas_fraction=0.2)
    card = predict_card(well, steps=800)
    lad = rod_ladder(well.rods, damping=well.damping)
    m, k, c = lad.masses, lad.springs, lad.damping
    n = m.size
    gap, ap = well.gap, well.plunger_area
    gprime = G * (1 - well.fluid_density / well.rods.density)
    pin, pd, cr, phi = (well.intake_pressure, well.discharge_pressure, well.valve_opening,
                        well.gas_fraction)
    u0 = _static_plunger(well)

    def rhs(t, z):
        u, v, liq, gas = z[:n], z[n:2 * n], z[-2], z[-1]
        top = 0.5 * well.stroke * (1 - math.cos(2 * math.pi * t / well.period))  # harmonic
        up = np.concatenate(([top], u[:-1]))
        tension = k * (up - u)  # spring i pulls node i up toward node i-1
        f = tension - np.append(tension[1:], 0.0) - c * v - m * gprime
        V = well.chamber_volume - ap * well.stroke + ap * (u[-1] - u0)
        p = (pin + ATM) * (gas / (V - liq)) - ATM
        f[-1] += (ap + gap.coupling) * (p - pd) - gap.drag * v[-1]
        q_sv = max(pin - p - cr, 0.0) / well.inflow_resistance
        q_tv = max(p - pd - cr, 0.0) / well.valve_resistance
        q_gap = gap.conductance * (p - pd) + gap.coupling * v[-1]
        out = q_tv + max(q_gap, 0.0)
        return np.concatenate((v, f / m, [(1 - phi) * q_sv - liq * out / V - min(q_gap, 0.0),
                                          phi * q_sv - gas * out / V]))

    # the static plunger of the hand formula is the engine's reference (a check of both)
    z0 = card.response.x[0]
    sol = solve_ivp(rhs, (0.0, well.period), z0, method="Radau", t_eval=card.t, rtol=1e-8,
                    atol=1e-11)
    assert sol.success
    tension = k[0] * (polished_rod_position(well, card.t) - sol.y[0])
    engine_tension = card.response.y[:, 0]
    span = np.ptp(engine_tension)
    assert np.abs(tension - engine_tension).max() < 2e-3 * span
    pressure_span = np.ptp(card.chamber_pressure)
    V = well.chamber_volume - ap * well.stroke + ap * (sol.y[n - 1] - u0)
    p = (pin + ATM) * sol.y[-1] / (V - sol.y[-2]) - ATM
    assert np.abs(p - card.chamber_pressure).max() < 5e-3 * pressure_span


@pytest.mark.parametrize(("change", "match"), [
    ({"gas_exponent": 0.9}, "gas_exponent"),
    ({"gas_exponent": 1.8}, "gas_exponent"),
    ({"gas_exponent": math.nan}, "gas_exponent"),
    ({"gas_fraction": 0.2, "chamber_volume": 0.5 * math.pi * (1.75 * IN) ** 2 / 4 * 100 * IN},
     "dead volume"),
])
def test_gas_chamber_refusals(change, match):
    with pytest.raises(AnalysisError, match=match):
        predict_card(example_well(**change), steps=200)


def test_no_gas_keeps_the_exact_switching_engine():
    card = predict_card(example_well(intake_pressure=400 * PSI), steps=400)
    assert card.engine.startswith("switching engine")
