"""The downhole card of a deviated well (issue 21): finite differences with Coulomb drag.

Checked against hand algebra: in a straight slant hole (constant inclination I, no
dogleg) the soft-string side force per length is ``w sin I`` whatever the tension, so
the drag's work per stroke of a slow harmonic stroke, every depth following the
polished rod, is ``mu w sin I L * 2 S``; the axial weight is ``w L cos I``.  In a
vertical hole without friction the card is the plain finite-difference card.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.wells.downhole import deviated_card, downhole_card, downhole_report
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodstring import WATER, G, rod_string
from ve_circuits.wells.survey import Survey

FT = 0.3048


def _card(period: float, stroke: float, load: float, n: int = 256):
    t = np.arange(n + 1) * period / n
    position = 0.5 * stroke * (1 - np.cos(2 * np.pi * t / period))
    return SimpleNamespace(t=t, position=position, load=np.full(n + 1, load), period=period)


def _two_tapers():
    """A 7/8-3/4 in string and a smooth 10 s card on it."""
    rods = rod_string([("7/8", 2000), ("3/4", 2000)], units="oilfield", fluid_sg=0.9)
    th = 2 * np.pi * np.arange(257) / 256
    card = SimpleNamespace(t=np.arange(257) * 10 / 256, period=10.0,
                           position=1.2 * (1 - np.cos(th)),
                           load=rods.buoyant_weight * (1.3 + 0.25 * np.sin(th + 0.4)))
    return rods, card


def test_a_vertical_hole_without_friction_is_the_finite_difference_card():
    rods, card = _two_tapers()
    hole = Survey(np.array([0.0, 5000 * FT]), np.zeros(2), np.zeros(2))
    damping = Damping("viscous", c=0.3)
    plain = downhole_card(card, rods, damping=damping, harmonics=10, method="fd")
    dev = deviated_card(card, rods, damping=damping, survey=hole, friction=0.0, harmonics=10)
    for a, b in ((dev.pump_load, plain.pump_load), (dev.pump_position, plain.pump_position)):
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))
    assert dev.drag_work == 0.0
    assert "Coulomb drag" in downhole_report(dev)


def test_drag_work_in_a_straight_slant_hole_by_hand():
    length, inc, mu, stroke = 3000 * FT, math.radians(30.0), 0.25, 2.0
    rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    sec = rods.sections[0]
    w = sec.density * sec.area * G * (1 - WATER / sec.bar_density)
    hole = Survey(np.array([0.0, 4000 * FT]), np.full(2, inc), np.zeros(2))
    axial = w * length * math.cos(inc)
    card = _card(60.0, stroke, axial + 5000.0)  # 1 SPM: quasi-static
    dev = deviated_card(card, rods, damping=Damping("viscous", c=0.05), survey=hole,
                        friction=mu, harmonics=8)
    assert dev.buoyant_weight == pytest.approx(axial, rel=1e-9)
    hand = mu * w * math.sin(inc) * length * 2 * stroke
    assert dev.drag_work == pytest.approx(hand, rel=0.03)
    # the damping's work on the march, by hand as the drag's: c (rho A L) int u_t^2 dt
    # with every depth following the polished rod, 0.5 S (1 - cos w t)
    hand_damping = 0.05 * sec.density * sec.area * length * math.pi ** 2 * stroke ** 2 / 120
    assert dev.damping_work == pytest.approx(hand_damping, rel=0.01)
    # the balance (surface = pump + damping + drag), each term computed on its own: the
    # explicit drag's discretization (it was zero by construction when the damping was
    # taken as the remainder, which then held the drag's 27 J error: 23 J, not 50)
    assert 0 < abs(dev.energy_residual) < 3e-3


def test_the_march_damping_is_gibbs_closed_form_damping():
    # a vertical well: the finite differences' damping work on the march against Gibbs'
    # method's, in closed form per harmonic (two independent computations)
    rods, card = _two_tapers()
    damping = Damping("viscous", c=0.3)
    fd = downhole_card(card, rods, damping=damping, harmonics=10, method="fd")
    gibbs = downhole_card(card, rods, damping=damping, harmonics=10, method="exact")
    assert fd.damping_work == pytest.approx(gibbs.damping_work, rel=2e-3)
    assert abs(gibbs.energy_residual) < 1e-12
    assert 0 < abs(fd.energy_residual) < 2e-3  # a check of the march, not zero by design


@pytest.mark.parametrize("mu", [-0.1, 1.5, float("nan")])
def test_a_friction_coefficient_outside_0_to_1_is_refused(mu):
    rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    hole = Survey(np.array([0.0, 4000 * FT]), np.zeros(2), np.zeros(2))
    with pytest.raises(AnalysisError, match=r"0\.\.1"):
        deviated_card(_card(10.0, 2.0, 3e4), rods, damping=Damping("viscous", c=0.2),
                      survey=hole, friction=mu, harmonics=5)


def test_a_survey_short_of_the_pump_is_refused():
    rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    hole = Survey(np.array([0.0, 1000 * FT]), np.zeros(2), np.zeros(2))
    with pytest.raises(AnalysisError, match="surface to the pump"):
        deviated_card(_card(10.0, 2.0, 3e4), rods, damping=Damping("viscous", c=0.2),
                      survey=hole, friction=0.2, harmonics=5)


def test_the_plot_of_a_deviated_downhole_card_names_its_survey_and_drag():
    # the figure was titled with the card and the damping only, as a vertical well's
    from ve_circuits.wells.downhole import plot_downhole

    inc = math.radians(30.0)
    rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    hole = Survey(np.array([0.0, 4000 * FT]), np.full(2, inc), np.zeros(2), source="slant.csv")
    dev = deviated_card(_card(60.0, 2.0, 2e4), rods, damping=Damping("viscous", c=0.05),
                        survey=hole, friction=0.25, harmonics=8)
    title = plot_downhole(dev).get_title()
    assert "deviated: slant.csv" in title and "mu 0.25" in title
    assert f"pump TVD {3000 * math.cos(inc):,.0f} ft" in title  # 2,598 ft
    assert f"drag {dev.drag_work:,.0f} J" in title
    plain = downhole_card(_card(60.0, 2.0, 2e4), rods, damping=Damping("viscous", c=0.05),
                          harmonics=8)
    assert "deviated" not in plot_downhole(plain).get_title()


def test_the_event_engines_card_of_a_slant_hole_is_marched_back_corners_and_all():
    """An independent model's card: the event engine's (predict --survey: a lumped ladder
    with a Coulomb friction at every node) in a straight 30 deg hole, mu 0.2.  Marched back
    from its surface card, the pump card is the engine's to 1 % of its range at the median
    sample (0.28 %), and its corners, where the card's 30 harmonics ring, stay within 20 %
    (17 and 18 %): the drag's step at each reversal is taken off as the card holds it, to
    its harmonics (the full step left spikes of 49 % of the range below and 51 % above,
    which the classifier read as a pump tagging down)."""
    from ve_circuits.pump.deviated import predict_deviated
    from ve_circuits.pump.predict import STEEL_DENSITY, STEEL_E, example_well

    well = example_well()
    hole = Survey(np.array([0.0, 5000 * FT]), np.full(2, math.radians(30.0)), np.zeros(2))
    d = predict_deviated(well, hole, friction=0.2, steps=400)
    rods = rod_string([{"diameter": 0.875 * 0.0254, "length": 4000 * FT, "modulus": STEEL_E,
                        "density": STEEL_DENSITY, "material": "steel"}], units="si",
                      fluid_sg=well.fluid_density / WATER)
    card = SimpleNamespace(t=d.card.t, position=d.card.surface_position,
                           load=d.card.surface_load, period=well.period)
    dev = deviated_card(card, rods, damping=Damping("viscous", c=well.damping), survey=hole,
                        friction=0.2, harmonics=30)
    span = np.ptp(d.card.pump_load)
    gap = np.abs(dev.pump_load[:-1] - d.card.pump_load[:-1])
    assert np.median(gap) < 0.01 * span and np.max(gap) < 0.2 * span
    assert dev.drag_work == pytest.approx(d.drag_energy, rel=0.01)


def test_a_balance_the_drags_harmonics_leave_open_is_said_and_more_harmonics_close_it():
    """The shipped field card on three tapers (taper_86) in a build from 1,000 ft to 30
    deg, mu 0.2: the drag flips at each reversal, and 30 harmonics of it leave the energy
    balance (surface = pump + damping + drag, each term on its own) open by 2.2 % (0.24 %
    at 60, 0.08 % at 100), silently before. The report now says so and names
    --harmonics; the balance closes as the harmonics grow, the law the advice rests on."""
    from pathlib import Path

    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.downhole import DRAG_BALANCE
    from ve_circuits.wells.rodstring import read_rods

    data = Path(__file__).resolve().parents[2] / "netlists" / "data"
    card = read_card(data / "cards" / "field" / "well_12a.json")
    rods = read_rods(data / "rods" / "taper_86.toml")
    md = np.arange(0.0, 5001.0, 100.0) * FT
    inc = np.radians(np.clip((md / FT - 1000.0) * 0.03, 0.0, 30.0))
    hole = Survey(md, inc, np.full(md.size, np.pi / 4))
    got = {k: deviated_card(card, rods, damping=Damping("viscous", c=0.4), survey=hole,
                            friction=0.2, harmonics=k) for k in (30, 60, 100)}
    residuals = [abs(got[k].energy_residual) for k in (30, 60, 100)]
    assert residuals[0] > 10 * DRAG_BALANCE and residuals[2] < DRAG_BALANCE
    assert residuals[0] > residuals[1] > residuals[2]
    assert "give --harmonics 60 (or more)" in downhole_report(got[30])
    assert "give --harmonics" not in downhole_report(got[100])
