"""``analyze`` in a deviated well (--survey, --friction): the downhole card by the march with
drag, the rod loads at the tapers' tops from the same march, the pressures from the pump's
true vertical depth.

Checked against hand algebra (a straight slant hole: no dogleg, so the soft-string side
force per length is ``w sin I`` whatever the tension; a 1 SPM stroke, every depth moving
with the polished rod), against the vertical analysis in a vertical hole, and against an
independent program: the event engine's predicted card (:func:`predict_deviated`, a lumped
ladder with a Coulomb friction at every node) analysed back from its surface card.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.units import FT, IN, PSI
from ve_circuits.wells.analyze import analyze_report, analyze_well_card
from ve_circuits.wells.cards import read_card
from ve_circuits.wells.downhole import deviated_card
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodstring import WATER, G, rod_string
from ve_circuits.wells.survey import Survey
from ve_circuits.wells.wellfile import read_well

DATA = Path(__file__).resolve().parents[2] / "netlists" / "data"


def _slant(inc_deg: float) -> Survey:
    return Survey(np.array([0.0, 5000 * FT]), np.full(2, math.radians(inc_deg)), np.zeros(2))


def _square_centre(k: int) -> float:
    """A square wave of unit height reduced to harmonics 1..k, at the middle of its half
    period: ``(4 / pi) sum_(odd j <= k) (-1)^((j - 1) / 2) / j``."""
    return 4 / math.pi * sum((-1) ** ((j - 1) // 2) / j for j in range(1, k + 1, 2))


def test_the_load_at_a_taper_top_in_a_slant_hole_by_hand():
    """7/8 in over 3/4 in rods, 2,000 ft each, in a straight 30 deg hole, mu 0.25; the
    polished rod at 1 SPM over 2 m under a constant load.  At the second taper's top the
    load is the surface load less the first taper's axial weight ``w1 L1 cos I`` and,
    on the upstroke, less its drag ``mu w1 sin I L1`` (against the motion: down), as the
    card's 8 harmonics hold a drag that flips at each reversal (the square wave's partial
    sum at mid-stroke), less its damping ``c m1 v``; over the stroke its mean is the
    surface mean less the axial weight."""
    inc, mu, c, stroke, period, k = math.radians(30.0), 0.25, 0.05, 2.0, 60.0, 8
    rods = rod_string([("7/8", 2000), ("3/4", 2000)], units="oilfield", fluid_sg=1.0)
    top = rods.sections[0]
    w1 = top.density * top.area * G * (1 - WATER / top.bar_density)  # buoyant, per length
    L1 = top.length
    n = 256
    t = np.arange(n + 1) * period / n
    load = 3e4
    card = SimpleNamespace(t=t, position=0.5 * stroke * (1 - np.cos(2 * np.pi * t / period)),
                           load=np.full(n + 1, load), period=period)
    dh = deviated_card(card, rods, damping=Damping("viscous", c=c), survey=_slant(30.0),
                       friction=mu, harmonics=k)
    assert dh.taper_loads.shape == (2, n)
    np.testing.assert_array_equal(dh.taper_loads[0], card.load[:-1])  # measured
    axial = w1 * L1 * math.cos(inc)
    second = dh.taper_loads[1]
    assert np.mean(second) == pytest.approx(load - axial, rel=1e-9)
    drag = mu * w1 * math.sin(inc) * L1
    v = 0.5 * stroke * 2 * math.pi / period  # the rods' speed at mid-upstroke
    damping = c * top.density * top.area * L1 * v
    hand_up = load - axial - drag * _square_centre(k) - damping
    hand_down = load - axial + drag * _square_centre(k) + damping
    assert second[n // 4] == pytest.approx(hand_up, abs=0.01 * drag)
    assert second[3 * n // 4] == pytest.approx(hand_down, abs=0.01 * drag)


def test_a_vertical_hole_without_friction_is_the_vertical_analysis():
    card = read_card(DATA / "cards" / "rodstring_20seg.csv")
    well = read_well(DATA / "wells" / "rodstring_20seg.toml")
    plain = analyze_well_card(card, well)
    hole = Survey(np.array([0.0, 5000 * FT]), np.zeros(2), np.zeros(2))
    dev = analyze_well_card(card, well, survey=hole, friction=0.0)
    a, b = dev.analysis, plain.analysis
    assert a.pump_tvd == pytest.approx(a.pump_depth, rel=1e-12)
    assert a.discharge_pressure == pytest.approx(b.discharge_pressure, rel=1e-12)
    # the march beside Gibbs' closed form: the same card to its discretization
    assert a.intake_pressure == pytest.approx(b.intake_pressure, abs=2 * PSI)
    assert a.fillage == pytest.approx(b.fillage, abs=0.005)
    assert dev.card_class.name == plain.card_class.name
    assert dev.loading.worst.loading == pytest.approx(plain.loading.worst.loading, rel=1e-12)
    assert dev.downhole.drag_work == 0.0 and dev.ok


@pytest.fixture(scope="module")
def predicted():
    """The example well in a straight 30 deg hole, mu 0.2: the event engine's card."""
    from ve_circuits.pump.deviated import predict_deviated
    from ve_circuits.pump.predict import STEEL_DENSITY, STEEL_E, example_well

    well = example_well()
    d = predict_deviated(well, _slant(30.0), friction=0.2, steps=400)
    rods = rod_string([{"diameter": 0.875 * IN, "length": 4000 * FT, "modulus": STEEL_E,
                        "density": STEEL_DENSITY, "material": "steel"}], units="si",
                      fluid_sg=well.fluid_density / WATER)
    c = d.card
    card = SimpleNamespace(t=c.t, position=c.surface_position, load=c.surface_load,
                           period=well.period, source="<predicted>")
    w = SimpleNamespace(pump_depth=4000 * FT, plunger_diameter=well.plunger_diameter,
                        fluid_sg=well.fluid_density / WATER, tubing_pressure=0.0,
                        casing_pressure=0.0)
    return well, d, rods, card, w


def test_the_predicted_card_of_a_slant_hole_is_analysed_back(predicted):
    """The surface card the event engine predicts in a slant hole, analysed with the same
    hole, friction and damping: the march's pump card is the engine's (its corners too:
    the pump is full, not tagging), the drag's work the engine's, and the intake the same
    construction reads off the engine's own pump card; the discharge pressure is the
    fluid column over the TVD, ``rho g L cos I`` (the head is 0), by hand."""
    from ve_circuits.wells.cardanalysis import analyze_card

    well, d, rods, card, w = predicted
    wa = analyze_well_card(card, w, rods=rods, damping=Damping("viscous", c=well.damping),
                           survey=_slant(30.0), friction=0.2)
    a = wa.analysis
    tvd = 4000 * FT * math.cos(math.radians(30.0))
    assert a.pump_tvd == pytest.approx(tvd, rel=1e-12)
    assert a.discharge_pressure == pytest.approx(well.fluid_density * G * tvd, rel=1e-9)
    assert a.fluid_level_depth == pytest.approx(tvd - a.fluid_level, rel=1e-12)
    assert wa.downhole.drag_work == pytest.approx(d.drag_energy, rel=0.01)
    engine = SimpleNamespace(
        pump_position=np.append(d.card.pump_position, d.card.pump_position[0]),
        pump_load=np.append(d.card.pump_load, d.card.pump_load[0]),
        surface_position=wa.downhole.surface_position, surface_load=wa.downhole.surface_load,
        period=well.period, buoyant_weight=wa.downhole.buoyant_weight)
    own = analyze_card(engine, w, rods=rods, tvd=tvd)
    assert a.intake_pressure == pytest.approx(own.intake_pressure, abs=20 * PSI)
    span = np.ptp(d.card.pump_load)
    gap = np.abs(wa.downhole.pump_load[:-1] - d.card.pump_load[:-1])
    assert np.median(gap) < 0.01 * span and np.max(gap) < 0.2 * span
    assert wa.card_class.name == "full" and wa.ok
    report = analyze_report(wa)
    assert "ft TVD" in report and "drag/stroke" in report
    assert "finite-difference march with drag" in report


def test_the_vertical_analysis_of_a_slant_holes_card_is_far_off(predicted):
    """Without the survey the same card reads a fluid column over the MD and no drag: the
    intake is hundreds of psi off (what --survey is for)."""
    well, _, rods, card, w = predicted
    dev = analyze_well_card(card, w, rods=rods, damping=Damping("viscous", c=well.damping),
                            survey=_slant(30.0), friction=0.2)
    plain = analyze_well_card(card, w, rods=rods, damping=Damping("viscous", c=well.damping))
    assert abs(plain.analysis.intake_pressure - dev.analysis.intake_pressure) > 300 * PSI


def test_a_deviated_analysis_needs_a_given_damping_and_both_options():
    card = read_card(DATA / "cards" / "rodstring_20seg.csv")
    well = SimpleNamespace(**{**vars(read_well(DATA / "wells" / "rodstring_20seg.toml")),
                              "rod_damping": None, "measured_production": 200.0})
    with pytest.raises(AnalysisError, match="needs a given viscous damping"):
        analyze_well_card(card, well, survey=_slant(20.0), friction=0.2)
    with pytest.raises(AnalysisError, match="without a survey"):
        analyze_well_card(card, well, friction=0.2, damping=Damping("viscous", c=0.4))
    with pytest.raises(AnalysisError, match="friction coefficient"):
        analyze_well_card(card, well, survey=_slant(20.0), damping=Damping("viscous", c=0.4))
    short = Survey(np.array([0.0, 3000 * FT]), np.zeros(2), np.zeros(2))
    with pytest.raises(AnalysisError, match="the survey"):
        analyze_well_card(card, well, survey=short, friction=0.2,
                          damping=Damping("viscous", c=0.4))


def test_a_tvd_deeper_than_the_pump_is_refused():
    from ve_circuits.wells.cardanalysis import analyze_card

    card = read_card(DATA / "cards" / "rodstring_20seg.csv")
    well = read_well(DATA / "wells" / "rodstring_20seg.toml")
    dh = analyze_well_card(card, well).downhole
    for bad in (4001 * FT, -1.0, math.nan):
        with pytest.raises(AnalysisError, match="vertical depth"):
            analyze_card(dh, well, rods=well.rods, tvd=bad)


def test_a_pump_card_floating_above_zero_on_the_downstroke_is_not_plausible():
    """A square pump card whose downstroke plateau is at 0, and the same card lifted by
    8,000 N (a rod weight taken off that does not fit it): only the lifted one is refused,
    and it names the plateau; the limit is the downstroke-plateau rule's, the larger of
    500 lbf and 15 % of the buoyant rod weight (by hand: 4,000 ft of 7/8 in, 2.224 lb/ft
    with couplings, buoyed as steel in water)."""
    from ve_circuits.units import LBF
    from ve_circuits.wells.cardanalysis import analyze_card

    rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    weight = 2.224 * 4000 * LBF * (1 - WATER / (490 * 0.45359237 / 0.3048**3))
    assert rods.buoyant_weight == pytest.approx(weight, rel=1e-6)
    x = 0.05 + np.r_[np.linspace(0, 2.5, 50), np.linspace(2.5, 0, 50)]
    f = np.r_[np.full(50, 8000.0), np.zeros(50)]
    well = SimpleNamespace(pump_depth=4000 * FT, plunger_diameter=1.5 * IN, fluid_sg=1.0,
                           tubing_pressure=0.0, casing_pressure=0.0)

    def card(lift: float):
        return SimpleNamespace(pump_position=np.r_[x, x[0]], pump_load=np.r_[f, f[0]] + lift,
                               surface_position=np.r_[x, x[0]],
                               surface_load=np.r_[f, f[0]] + 3e4, period=7.5,
                               buoyant_weight=rods.buoyant_weight)

    limit = max(500 * LBF, 0.15 * weight)
    assert not analyze_card(card(0.0), well, rods=rods).problems
    assert not analyze_card(card(0.99 * limit), well, rods=rods).problems
    assert not analyze_card(card(-3 * limit), well, rods=rods).problems  # the class's
    problems = analyze_card(card(8000.0), well, rods=rods).problems
    assert len(problems) == 1 and "downstroke plateau sits at 1,798 lbf" in problems[0]
