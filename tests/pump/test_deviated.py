"""Predicted cards in a deviated well (issue 21): drag at every rod node against hand algebra.

The side loads of a uniform 2-D build are worked out here from the soft-string law
(per segment ``|w dL sin I_mean - T dI|``) with the tensions summed by hand; the drag
energy of a slow (quasi-static) stroke is ``mu N_i`` times twice each node's stroke,
the node strokes from the polished rod's less the change of the rods' stretch between
the up- and downstroke (the fluid load and the drag of the nodes below, ``h / (E A)``
a segment); the vertical, frictionless limit is today's card.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.pump.deviated import deviated_hand_estimate, predict_deviated
from ve_circuits.pump.predict import (
    STEEL_DENSITY,
    STEEL_E,
    G,
    bar_rods,
    card_energy,
    example_well,
    predict_card,
)
from ve_circuits.units import FT, IN
from ve_circuits.wells.survey import Survey

SEG = 5
H = 800 * FT  # segment length: 4000 ft in 5
BUILD = math.radians(3.0) / (100 * FT)  # 3 deg / 100 ft from the kick-off at 800 ft
MU = 0.2


def _well(**changes):
    return example_well(rods=bar_rods(length=4000 * FT, diameter=0.875 * IN, segments=SEG),
                        **changes)


def _build_survey() -> Survey:
    md = np.append(np.arange(SEG + 1) * H, 4500 * FT)
    return Survey(md, np.where(md > H, BUILD * (md - H), 0.0), np.zeros(md.size))


def _hand_side_loads(well):
    """Node side loads [N] of the build by hand, and the fluid load F_o."""
    area = math.pi * (0.875 * IN) ** 2 / 4
    m = STEEL_DENSITY * area * H
    masses = np.array([m / 2] + [m] * (SEG - 1) + [m / 2])
    inc = np.maximum(BUILD * (np.arange(SEG + 1) * H - H), 0.0)
    gb = G * (1 - well.fluid_density / STEEL_DENSITY)
    tvd = H + math.sin(inc[-1]) / BUILD  # vertical to the kick-off, then the arc
    fo = (well.head_pressure + well.fluid_density * G * tvd - well.intake_pressure) * (
        math.pi * well.plunger_diameter ** 2 / 4)
    node = np.zeros(SEG + 1)
    for k in range(SEG):  # segment k joins nodes k and k + 1
        tension = sum(masses[i] * gb * math.cos(inc[i]) for i in range(k + 1, SEG + 1)) \
            + fo / 2
        load = abs(STEEL_DENSITY * area * gb * H * math.sin((inc[k] + inc[k + 1]) / 2)
                   - tension * (inc[k + 1] - inc[k]))
        node[k] += load / 2
        node[k + 1] += load / 2
    return node, fo, area


@pytest.fixture(scope="module")
def slow():
    well = _well(spm=1.0)
    return well, predict_deviated(well, _build_survey(), friction=MU, steps=600)


def test_side_loads_of_a_uniform_build_by_hand(slow):
    well, d = slow
    node, _, _ = _hand_side_loads(well)
    assert np.all(node[2:] > 0) and node[0] == 0.0  # the build is felt below the kick-off
    assert np.allclose(d.side_load, node, rtol=1e-9, atol=1e-9)
    assert d.tvd == pytest.approx(H + math.sin(BUILD * 4 * H) / BUILD, rel=1e-12)


def test_drag_energy_of_a_slow_stroke_is_mu_n_times_twice_the_node_strokes(slow):
    well, d = slow
    node, fo, area = _hand_side_loads(well)
    ea = STEEL_E * area
    drag = MU * node
    # quasi-static: segment k's tension changes by F_o plus twice the drag of the nodes
    # below it between the upstroke and the downstroke
    change = np.array([fo + 2 * drag[k + 1:].sum() for k in range(SEG)])
    strokes = well.stroke - np.concatenate([[0.0], np.cumsum(change * H / ea)])
    hand = float(np.sum(drag * 2 * strokes))
    assert d.events > 2 * SEG  # every node sticks and slips at both reversals
    assert d.drag_energy == pytest.approx(hand, rel=0.02)
    # the engine's per-node energy is Fk times the distance slid: twice its stroke
    x = d.card.response.x[:, :SEG]
    assert np.allclose(d.node_drag[1:], drag[1:] * 2 * np.ptp(x, axis=0), rtol=1e-6)
    # and the polished rod's work goes to the pump, the damping and the drag
    e = card_energy(d.card)
    assert e.surface_work - e.pump_work - e.rod_dissipation == pytest.approx(d.drag_energy,
                                                                             rel=2e-3)


def test_mills_loads_of_a_straight_slant_hole_by_hand():
    # straight at 25 deg from the surface: the side loads add up to the buoyant weight
    # times sin I, the weight along the hole is it times cos I, the pump's TVD L cos I
    well, incl = _well(), math.radians(25)
    survey = Survey(np.array([0.0, 4500 * FT]), np.full(2, incl), np.zeros(2))
    h = deviated_hand_estimate(well, survey, friction=MU)
    area = math.pi * (0.875 * IN) ** 2 / 4
    mass = STEEL_DENSITY * area * 4000 * FT
    wb = mass * G * (1 - well.fluid_density / STEEL_DENSITY)
    fo = (well.head_pressure + well.fluid_density * G * 4000 * FT * math.cos(incl)
          - well.intake_pressure) * math.pi * well.plunger_diameter ** 2 / 4
    inertia = mass * (well.stroke / 2) * (2 * math.pi * well.spm / 60) ** 2
    assert h.rod_weight == pytest.approx(wb * math.cos(incl), rel=1e-12)
    assert h.drag == pytest.approx(MU * wb * math.sin(incl), rel=1e-12)
    assert h.fluid_load == pytest.approx(fo, rel=1e-12)
    assert h.inertia == pytest.approx(inertia, rel=1e-12)
    assert h.pprl == pytest.approx(wb * math.cos(incl) + fo + inertia + MU * wb * math.sin(incl),
                                   rel=1e-12)
    assert h.mprl == pytest.approx(wb * math.cos(incl) - inertia - MU * wb * math.sin(incl),
                                   rel=1e-12)


def test_a_slow_stroke_peaks_just_above_and_bottoms_just_below_the_mills_loads(slow):
    # at 1 SPM the rods are nearly rigid: the card's extremes lie a few percent outside
    # Mills' rigid-rod loads along the hole with every node's drag (the rods' damping and
    # their ringing after the load pick-up); without the drag (9 % of the peak) they would not
    well, d = slow
    node, fo, area = _hand_side_loads(well)
    m = STEEL_DENSITY * area * H
    masses = np.array([m / 2] + [m] * (SEG - 1) + [m / 2])
    inc = np.maximum(BUILD * (np.arange(SEG + 1) * H - H), 0.0)
    weight = float(masses @ np.cos(inc)) * G * (1 - well.fluid_density / STEEL_DENSITY)
    inertia = masses.sum() * (well.stroke / 2) * (2 * math.pi * well.spm / 60) ** 2
    drag = MU * node.sum()
    pprl, mprl = weight + fo + inertia + drag, weight - inertia - drag
    peak, low = d.card.surface_load.max(), d.card.surface_load.min()
    assert 0 < peak / pprl - 1 < 0.04 and 0 < 1 - low / mprl < 0.06, (peak, pprl, low, mprl)
    h = deviated_hand_estimate(well, _build_survey(), friction=MU)
    assert (h.pprl, h.mprl) == pytest.approx((pprl, mprl), rel=1e-9)


def test_a_pump_above_the_level_the_intake_holds_is_refused_by_its_tvd():
    # at 80 deg the 4,000 ft of rods reach 695 ft down: 271 psi of fluid over the pump
    # against 500 psi of intake, the well would flow; both the card and the hand loads refuse
    survey = Survey(np.array([0.0, 5000 * FT]), np.full(2, math.radians(80)), np.zeros(2))
    for run in (lambda: predict_deviated(_well(), survey, friction=MU, steps=100),
                lambda: deviated_hand_estimate(_well(), survey, friction=MU)):
        with pytest.raises(AnalysisError, match=r"pump's 695 ft TVD"):
            run()


def test_vertical_survey_without_friction_is_todays_card():
    well = _well()
    md = np.array([0.0, 2000 * FT, 4100 * FT])
    vertical = Survey(md, np.zeros(3), np.zeros(3))
    today = predict_card(well, steps=400)
    for mu in (0.0, 0.3):  # a vertical hole bears no side load: no drag either way
        d = predict_deviated(well, vertical, friction=mu, steps=400)
        assert d.drag_energy == 0.0 and d.events == 0
        for a, b in ((d.card.surface_load, today.surface_load),
                     (d.card.pump_load, today.pump_load),
                     (d.card.pump_position, today.pump_position)):
            assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))


@pytest.mark.parametrize("mu,why", [(-0.1, r"0\.\.1"), (float("nan"), r"0\.\.1"), (1.5, r"0\.\.1")])
def test_a_friction_coefficient_outside_0_to_1_is_refused(mu, why):
    with pytest.raises(AnalysisError, match=why):
        predict_deviated(_well(), _build_survey(), friction=mu, steps=100)


def test_a_survey_that_does_not_reach_the_pump_is_refused():
    short = Survey(np.array([0.0, 1000 * FT]), np.zeros(2), np.zeros(2))
    with pytest.raises(AnalysisError, match="above the pump"):
        predict_deviated(_well(), short, friction=0.2, steps=100)


def test_free_gas_with_drag_is_refused_not_linearised():
    with pytest.raises(AnalysisError, match="free gas"):
        predict_deviated(_well(gas_fraction=0.2), _build_survey(), friction=0.2, steps=100)


def test_the_verdict_of_a_deviated_card_takes_the_weight_along_the_hole(slow):
    # the polished rod at rest carries the rods' buoyant weight along the hole, the
    # integral of w_b cos I over MD = w_b TVD for a uniform bar (lumped: to O(h^2))
    from ve_circuits.pump.predict import check_predicted

    well, d = slow
    area = math.pi * (0.875 * IN) ** 2 / 4
    inc_end = BUILD * (4000 * FT - H)
    tvd = H + math.sin(inc_end) / BUILD
    w_b = STEEL_DENSITY * area * G * (1 - well.fluid_density / STEEL_DENSITY)
    v = check_predicted(d.card, deviated=d)
    peak = next(f for f in v.findings if f.rule == "peak-load")
    # the lumped masses (half segments at the ends) make it the trapezoid rule on the nodes
    inc = np.maximum(BUILD * (np.arange(SEG + 1) * H - H), 0.0)
    trapezoid = w_b * H * (np.cos(inc).sum() - (np.cos(inc[0]) + np.cos(inc[-1])) / 2)
    assert peak.bound == pytest.approx(trapezoid, rel=1e-12)
    # ... within its error bound (beta h)^2 / 12 of the integral w_b TVD
    assert peak.bound == pytest.approx(w_b * tvd, rel=(BUILD * H) ** 2 / 12)
    assert peak.bound < w_b * 4000 * FT * 0.99  # less than the vertical string's weight
    fluid = next(f for f in v.findings if f.rule == "fluid-load")
    assert f"{tvd / FT:,.0f} ft TVD" in fluid.words
    assert d.tvd == pytest.approx(tvd, rel=1e-12)


def test_a_combination_string_in_a_slant_hole_buoys_each_material_by_hand():
    """3,500 ft of 1 in fiberglass over 500 ft of 1 1/2 in steel sinker bars, straight at
    25 deg from the surface: the weight along the hole is each taper's weight in the
    fluid, buoyed by its own material, times cos I, and the drag mu times it times sin I,
    by hand; the predicted card's mean polished-rod load less its mean pump load is the
    weight along the hole (the drag's up and down halves cancel over the stroke of a
    straight hole, the side loads not depending on the tension there) to 1 %."""
    from dataclasses import replace

    from ve_circuits.pump.predict import TaperedRods
    from ve_circuits.wells.rodstring import rod_string

    string = rod_string([{"diameter": 1.0, "length": 3500, "material": "fiberglass"},
                         {"size": "1 1/2", "sinker": True, "length": 500}], units="oilfield",
                        fluid_sg=0.9)
    well = replace(_well(), rods=TaperedRods(string, segments=6))
    incl = math.radians(25)
    survey = Survey(np.array([0.0, 4500 * FT]), np.full(2, incl), np.zeros(2))
    a1, a2 = math.pi * (1.0 * IN) ** 2 / 4, math.pi * (1.5 * IN) ** 2 / 4
    rho_f = well.fluid_density
    wb = G * (2500 * a1 * 3500 * FT * (1 - rho_f / 2500)
              + STEEL_DENSITY * a2 * 500 * FT * (1 - rho_f / STEEL_DENSITY))
    h = deviated_hand_estimate(well, survey, friction=MU)
    assert h.rod_weight == pytest.approx(wb * math.cos(incl), rel=1e-12)
    assert h.drag == pytest.approx(MU * wb * math.sin(incl), rel=1e-12)
    d = predict_deviated(well, survey, friction=MU, steps=400)
    assert d.rod_weight == pytest.approx(wb * math.cos(incl), rel=1e-12)
    c = d.card
    mean = np.trapezoid(c.surface_load - c.pump_load, c.t) / well.period
    assert mean == pytest.approx(wb * math.cos(incl), rel=0.01)
