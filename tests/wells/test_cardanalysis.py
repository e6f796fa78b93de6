"""Card analysis: the fillage construction, displacement, pump pressures, fluid level, PRHP.

Expected values come from geometry and hand algebra written here, and the
fillage of an intake-limited predicted card from the simulation's own
travelling-valve switch (the plunger position where it opens on the downstroke),
not from the card's shape.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.units import FT, IN, LBF, PSI
from ve_circuits.wells.cardanalysis import (
    analyze_card,
    displacement_bbl_d,
    fillage_construction,
    loop_area,
)
from ve_circuits.wells.rodstring import rod_string

RODS = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)


def trapezoid_card(stroke: float, fo: float, drop_at: float, drop_len: float, n: int = 400):
    """Plunger position and load of a pump card whose downstroke load falls linearly from
    ``fo`` to 0 between ``drop_at + drop_len / 2`` and ``drop_at - drop_len / 2`` (m from
    the bottom); the upstroke carries ``fo``."""
    up = np.linspace(0.0, stroke, n // 2, endpoint=False)
    down = np.linspace(stroke, 0.0, n // 2, endpoint=False)
    hi, lo = drop_at + drop_len / 2, drop_at - drop_len / 2
    f_down = fo * np.clip((down - lo) / (hi - lo), 0.0, 1.0)
    return np.r_[up, down], np.r_[np.full(up.size, fo), f_down]


@settings(max_examples=40, deadline=None)
@given(st.floats(0.15, 0.95), st.floats(0.01, 0.1))
def test_fillage_is_the_mid_load_crossing_of_a_linear_drop(fill, drop):
    # the mid-load of a straight drop is crossed half-way along it: at drop_at exactly
    stroke = 2.5
    x, f = trapezoid_card(stroke, 8000.0, fill * stroke, drop * stroke)
    c = fillage_construction(x, f)
    assert c.fillage == pytest.approx(fill, abs=2 * stroke / 200 / stroke)
    assert c.gross_stroke == pytest.approx(stroke, rel=1e-9)


def test_full_card_has_fillage_one_and_a_flat_card_none():
    x, f = trapezoid_card(2.0, 5000.0, 1.99, 0.002)
    assert fillage_construction(x, f).fillage == pytest.approx(1.0, abs=0.01)
    c = fillage_construction(x, np.full(x.size, 1.0), reference_load=RODS.buoyant_weight)
    assert not c.defined and math.isnan(c.fillage)


def test_a_downstroke_that_never_unloads_has_fillage_zero():
    x = np.r_[np.linspace(0, 2, 50), np.linspace(2, 0, 50)]
    f = np.r_[np.zeros(5), np.full(95, 6000.0)]  # picks up at once, never lets go
    assert fillage_construction(x, f).fillage == pytest.approx(0.0, abs=0.03)


def test_displacement_constant_from_barrels_and_inches():
    # 1 bbl = 42 US gal x 231 in^3 = 9702 in^3; one stroke sweeps pi/4 D^2 S in^3
    d, s, n = 1.75, 100.0, 8.0
    hand = math.pi / 4 * d**2 * s * n * 60 * 24 / (42 * 231)
    assert displacement_bbl_d(d, s, n) == pytest.approx(hand, rel=1e-12)
    assert displacement_bbl_d(d, s, n) == pytest.approx(0.1166 * d**2 * s * n, rel=5e-4)


def test_loop_area_of_a_rectangle_and_its_sign():
    x, f = np.array([0, 0, 2.0, 2.0]), np.array([0, 3.0, 3.0, 0])
    assert loop_area(x, f) == pytest.approx(6.0)
    assert loop_area(x[::-1], f[::-1]) == pytest.approx(-6.0)


def _dh(stroke: float, fo: float, fill: float, *, spm: float = 8.0, offset: float = 3e4):
    x, f = trapezoid_card(stroke, fo, fill * stroke, 0.01 * stroke)
    xs = x + 0.1
    return SimpleNamespace(pump_position=np.r_[x, x[0]], pump_load=np.r_[f, f[0]],
                           surface_position=np.r_[xs, xs[0]],
                           surface_load=np.r_[f, f[0]] + offset, period=60 / spm,
                           buoyant_weight=RODS.buoyant_weight)


def test_pressures_fluid_level_and_displacement_by_hand():
    plunger, depth, sg = 1.5 * IN, 4000 * FT, 1.0
    tubing, casing = 100 * PSI, 40 * PSI
    fo = 1500 * LBF
    well = SimpleNamespace(pump_depth=depth, plunger_diameter=plunger, fluid_sg=sg,
                           tubing_pressure=tubing, casing_pressure=casing,
                           measured_production=150 * 0.158987294928 / 86400)
    a = analyze_card(_dh(100 * IN, fo, 0.7), well, rods=RODS)
    # hand: gradient 999 kg/m^3 x g; Pd = 100 psi + gradient x 4000 ft; Pi = Pd - Fo / Ap
    gradient = 999.0 * 9.80665
    pd = tubing + gradient * depth
    pi = pd - fo / (math.pi / 4 * plunger**2)
    assert a.discharge_pressure == pytest.approx(pd, rel=1e-9)
    assert a.intake_pressure == pytest.approx(pi, rel=1e-3)
    assert a.fluid_level == pytest.approx((pi - casing) / gradient, rel=1e-3)
    assert a.fluid_level_depth == pytest.approx(depth - (pi - casing) / gradient, rel=1e-3)
    gross = math.pi / 4 * 1.5**2 * 100 * 8 * 1440 / 9702  # bbl/d
    assert a.displacement_gross / (0.158987294928 / 86400) == pytest.approx(gross, rel=1e-6)
    assert a.fillage == pytest.approx(0.7, abs=0.01)
    assert a.volumetric_efficiency == pytest.approx(150 / (0.7 * gross), rel=0.02)
    assert a.problems == ()


def test_prhp_is_card_area_times_spm():
    a = analyze_card(_dh(100 * IN, 1500 * LBF, 1.0, spm=6.0),
                     SimpleNamespace(pump_depth=4000 * FT, plunger_diameter=1.5 * IN,
                                     fluid_sg=1.0, tubing_pressure=0.0, casing_pressure=0.0),
                     rods=RODS)
    # a rectangle 100 in x 1500 lbf less the 1 %-of-stroke drop's half triangle
    area = 100 * IN * 1500 * LBF * (1 - 0.005)
    assert a.prhp == pytest.approx(area * 6 / 60, rel=0.01)


def test_defaults_are_said_and_impossible_results_named():
    a = analyze_card(_dh(100 * IN, 4000 * LBF, 1.0), SimpleNamespace(plunger_diameter=0.5 * IN),
                     rods=RODS)
    text = " ".join(a.assumptions)
    for said in ("pump depth", "tubing-head pressure 0 psi", "casing-head pressure 0 psi",
                 "fluid specific gravity"):
        assert said in text
    # 4000 lbf over a 0.5 in plunger is 20,372 psi: more than 4000 ft of water makes
    assert any("below vacuum" in p for p in a.problems)
    assert any("above the surface" not in p for p in a.problems)


def test_without_a_plunger_no_pressures_and_said():
    a = analyze_card(_dh(100 * IN, 1500 * LBF, 0.8), SimpleNamespace(), rods=RODS)
    assert a.intake_pressure is None and a.displacement_gross is None
    assert any("no plunger diameter" in n for n in a.assumptions)


def valve_opening_fillage(pc) -> float:
    """The construction's truth from the simulation itself: where the plunger is when the
    simulated travelling valve opens on the downstroke (its located switch event, the
    first after the top), from the bottom, over the plunger's stroke."""
    t, x = pc.t, pc.pump_position
    top = t[int(np.argmax(x))]
    opens = sorted(e.time for e in pc.response.events
                   if e.index == 1 and e.on and top <= e.time <= t[-1])
    assert opens, "the travelling valve must open on the downstroke"
    return float((np.interp(opens[0], t, x) - x.min()) / np.ptp(x))


@pytest.mark.parametrize("fill", [0.6, 0.8])
def test_fillage_of_an_intake_limited_predicted_card_within_2_percent(fill):
    from ve_circuits.pump.predict import example_well, predict_card
    from ve_circuits.wells.downhole import downhole_card
    from ve_circuits.wells.line import Damping

    base = example_well(intake_pressure=150 * PSI)
    area, stroke = base.plunger_area, base.stroke
    head = base.intake_pressure + 101325.0 - base.valve_opening
    # inflow resistance that lets in `fill` swept volumes per upstroke at the void's head
    well = example_well(intake_pressure=150 * PSI,
                        inflow_resistance=head * base.period / 2 / (fill * area * stroke))
    pc = predict_card(well, steps=500)
    truth = valve_opening_fillage(pc)
    rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=900 / 999)
    card = SimpleNamespace(t=pc.t, position=pc.surface_position, load=pc.surface_load,
                           period=well.period)
    dh = downhole_card(card, rods, damping=Damping("viscous", c=well.damping))
    a = analyze_card(dh, SimpleNamespace(plunger_diameter=well.plunger_diameter,
                                         fluid_sg=0.9, pump_depth=4000 * FT), rods=rods)
    assert 0.3 < truth < 0.97
    assert abs(a.fillage - truth) < 0.02
    # the chamber holds a void on the upstroke: the card sees vacuum, not the intake, and
    # says so -- without calling it impossible
    assert any("at vacuum and the pump not full" in n for n in a.assumptions)
    assert a.problems == ()
