"""The pump-card classifier: hand-drawn cards of each class, and predicted ones.

The hand-drawn cards are the textbook shapes written as formulas here (a
rectangle, a late load drop, a spike at one end ...); the predicted ones come
from benchmarks/card_classes.py's generator (the same construction as the
confusion matrix in docs/wells.md), a few per test to stay fast.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.wells.cardclass import CLASS_NAMES, RULES, classify, ramp

W = 30_000.0  # buoyant rod weight [N]
FO = 9_000.0  # fluid load [N]
S = 2.5  # plunger stroke [m]
N = 200


def harmonic():
    """Plunger position and velocity sign over one stroke (up first)."""
    theta = np.linspace(0, 2 * np.pi, N, endpoint=False)
    x = S / 2 * (1 - np.cos(theta))
    return x, np.sin(theta) > 0


def card(label: str):
    x, up = harmonic()
    s = x / S
    v = np.abs(np.sin(np.linspace(0, 2 * np.pi, N, endpoint=False)))
    f = np.where(up, FO * np.clip(s / 0.005, 0, 1), FO * np.clip((s - 0.995) / 0.005, 0, 1))
    if label == "pound":
        f = np.where(up, f, FO * np.clip((s - 0.55) / 0.01, 0, 1))
    elif label == "gas":  # isothermal: p V = const from the top, 40 % gas, pin/pd = 0.2
        comp = 0.2 * 0.4 / np.maximum(0.4 - (1 - s), 1e-9)
        expand = 0.1 / (0.1 + s)
        f = np.where(up, FO * np.clip((1 - expand) / 0.8, 0, 1),
                     FO * np.clip((1 - comp) / 0.8, 0, 1))
    elif label == "tv_leak":  # the load follows the plunger speed where it is slow
        f = np.where(up, FO * np.minimum(1, v / 0.8), f)
    elif label == "sv_leak":
        f = np.where(up, f, FO * np.clip(1 - v / 0.6, 0, 1))
    elif label == "tag_down":
        f = f - 0.6 * FO * np.clip((0.03 - s) / 0.03, 0, 1)
    elif label == "tag_up":
        f = f + 0.6 * FO * np.clip((s - 0.97) / 0.03, 0, 1) * up
    elif label == "unanchored":  # 5 % of the stroke of straight load transfer each way
        f = np.where(up, FO * np.clip(s / 0.05, 0, 1), FO * np.clip((s - 0.95) / 0.05, 0, 1))
    elif label == "worn_barrel":
        bump = np.where((s > 0.3) & (s < 0.7), np.sin(np.pi * (s - 0.3) / 0.4) ** 2, 0)
        f = np.where(up, f - 0.5 * FO * bump, f)
    elif label == "parted":  # no pump load, the rods below the part missing
        f = -0.3 * W + 0.02 * W * np.sin(np.linspace(0, 2 * np.pi, N, endpoint=False))
    return x, f


@pytest.mark.parametrize("label", sorted(CLASS_NAMES))
def test_hand_drawn_card_of_each_class(label):
    x, f = card(label)
    got = classify(x, f, buoyant_weight=W)
    assert got.name == label, (got.name, dict(got.features))
    assert 0.5 <= got.confidence <= 1.0
    assert got.deciding and all(name in got.features for name, _ in got.deciding)


def test_full_and_pound_fillage_features():
    full = classify(*card("full"), buoyant_weight=W)
    pound = classify(*card("pound"), buoyant_weight=W)
    assert full.features["fillage"] == pytest.approx(1.0, abs=0.01)
    assert pound.features["fillage"] == pytest.approx(0.555, abs=0.01)  # mid of 0.55..0.56


def test_ramp_and_rules_are_transparent():
    assert ramp(math.nan, 0, 1) == 0.0
    assert ramp(0.3, 0.4, 0.2) == pytest.approx(0.5)
    for name, rule in RULES.items():
        assert name in CLASS_NAMES
        assert rule.terms  # every rule says its features and ramps


def _generator():
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "card_classes.py"
    spec = importlib.util.spec_from_file_location("card_classes", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("label", sorted(CLASS_NAMES))
def test_generated_card_of_every_class_analysed(label):
    from ve_circuits.wells.analyze import analyze_report, analyze_well_card

    gen = _generator()
    c, rods, damping, figures, _ = gen.case(4500, 1.5, 8.0, label, 1)
    well = SimpleNamespace(**vars(figures), rods=rods, rod_grades=None, rod_damping=None,
                           assumptions=())
    wa = analyze_well_card(c, well, damping=damping)
    assert wa.card_class.name == label, dict(wa.card_class.features)
    text = analyze_report(wa)
    for figure in ("fillage", "displacement", "discharge", "intake", "fluid level",
                   "taper 1", "taper 2", "taper 3", "Goodman", "PRHP", CLASS_NAMES[label]):
        assert figure in text, figure


# --- predict's true gas card (the gas chamber, p V^n = const with a dead volume) against
# a fluid pound of the same fillage: the two must be told apart by the unloading's shape.

def _analysed(gen, well, string, plunger):
    """analyze (a user's view: the surface card, the rods, the damping) of a predicted well."""
    from ve_circuits.wells.analyze import analyze_well_card
    from ve_circuits.wells.line import Damping

    pc = gen._predict(well)
    card = SimpleNamespace(t=pc.t, position=pc.surface_position, load=pc.surface_load,
                           period=well.period, source="test")
    figures = SimpleNamespace(pump_depth=string.length, plunger_diameter=plunger * 0.0254,
                              fluid_sg=gen.FLUID / 999.0, tubing_pressure=well.head_pressure,
                              casing_pressure=0.0, measured_production=None, rods=string,
                              rod_grades=None, rod_damping=None, assumptions=())
    return pc, analyze_well_card(card, figures, damping=Damping("viscous", c=well.damping))


@pytest.fixture(scope="module")
def gas_card():
    from dataclasses import replace

    gen = _generator()
    well, string = gen.base_well(3000, 1.5, 8.0)
    # 30 % free gas in the inflow at the intake pressure, the 10 % dead volume
    return _analysed(gen, replace(well, gas_fraction=0.3), string, 1.5)[1]


def test_predicted_gas_card_is_gas_interference_not_a_full_pump(gas_card):
    got = gas_card.card_class
    # the pump fills only part of the barrel: liquid is displaced only after the gas is
    # compressed to the discharge pressure (fillage well below a full pump's ~1)
    assert gas_card.analysis.fillage < 0.9
    assert got.name == "gas", dict(got.features)
    deciding = dict(got.deciding)
    assert {"release_share", "steepening", "fillage"} <= set(deciding)
    # what the literature reads: a long unloading (> 10 % of the stroke, most of the
    # travel from the top to the corner), concave (the drop per travel steepens:
    # isothermal dp/dV = -p/V), not a sharp corner
    assert got.features["release"] > 0.1 and deciding["release_share"] > 0.6
    assert deciding["steepening"] > 2.0


def test_fluid_pound_of_the_same_fillage_is_told_from_gas(gas_card):
    from dataclasses import replace

    gen = _generator()
    well, string = gen.base_well(3000, 1.5, 8.0)
    target = gas_card.analysis.fillage
    # an intake-limited chamber: the inflow resistance whose upstroke inflow (head over
    # resistance for half a period) fills ``target`` of the swept volume; the chamber
    # also fills on the downstroke until the void collapses and the plunger's stroke is
    # not the polished rod's, so one secant step on the fillage the simulated travelling
    # valve gives (fill ~ 1 / resistance) brings it to the gas card's
    head = well.intake_pressure + 101325.0 - well.valve_opening
    resistance = head * well.period / 2 / (target * well.plunger_area * well.stroke)
    first = gen.valve_fillage(gen._predict(replace(well, inflow_resistance=resistance)))
    resistance *= first / target
    pc, pound = _analysed(gen, replace(well, inflow_resistance=resistance), string, 1.5)
    by_valve = gen.valve_fillage(pc)  # where the simulated travelling valve opens
    assert by_valve == pytest.approx(target, abs=0.05)  # the same fillage as the gas card
    assert pound.analysis.fillage == pytest.approx(by_valve, abs=0.02)
    assert pound.card_class.name == "pound", dict(pound.card_class.features)
    assert pound.card_class.features["release_share"] < 0.25  # a sharp corner
    assert gas_card.card_class.name == "gas"


def test_light_gas_card_near_full_is_still_gas_interference():
    """10 % free gas: the load-off corner is near the top, so the release is short in
    stroke (a few per cent, like a pound's) yet spans most of the travel from the top
    to the corner: the share, not the release, tells gas from a sharp pound."""
    from dataclasses import replace

    gen = _generator()
    well, string = gen.base_well(3000, 1.5, 8.0)
    _, light = _analysed(gen, replace(well, gas_fraction=0.1), string, 1.5)
    got = light.card_class
    assert 0.85 < light.analysis.fillage < 0.97
    assert got.name == "gas", dict(got.features)
    assert got.features["release"] < 0.1 and got.features["release_share"] > 0.6


def test_steepening_of_a_straight_and_an_isothermal_unloading_by_hand():
    """A straight unloading has steepening 1; an isothermal one (p V = const from the top,
    40 % gas at the intake pressure, p_in / p_d = 0.2) its crossings in closed form:
    l = (1 - p) / 0.8 with p = 0.08 / (s - 0.6), so s(l) = 0.6 + 0.08 / (1 - 0.8 l) and
    steepening = (s(0.9) - s(0.633)) / (s(0.367) - s(0.1)) = 4.71."""
    theta = np.linspace(0, 2 * np.pi, 20_000, endpoint=False)
    s = (1 - np.cos(theta)) / 2
    up = np.sin(theta) > 0
    def s_of(level):
        return 0.6 + 0.08 / (1 - 0.8 * level)
    by_hand = (s_of(0.9) - s_of(0.9 - 0.8 / 3)) / (s_of(0.1 + 0.8 / 3) - s_of(0.1))
    assert by_hand == pytest.approx(4.71, abs=0.01)
    comp = 0.08 / np.maximum(s - 0.6, 1e-9)
    curves = {"straight": np.clip((s - 0.6) / 0.3, 0, 1),
              "isothermal": np.clip((1 - comp) / 0.8, 0, 1)}
    for name, expected in (("straight", 1.0), ("isothermal", by_hand)):
        f = FO * np.where(up, np.clip(s / 0.005, 0, 1), curves[name])
        got = classify(S * s, f, buoyant_weight=W).features["steepening"]
        assert got == pytest.approx(expected, rel=0.01), name
