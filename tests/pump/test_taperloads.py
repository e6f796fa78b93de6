"""The loads at each taper's top of a predicted card (pump/taperloads.py) and their rod
loading: the statics by hand (over a periodic stroke the mean load at a depth is the mean
polished-rod load less the buoyant weight above), Gibbs' continuous solution of the same
surface card (an independent model), and a fiberglass taper pushed into compression."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.pump.predict import TaperedRods, example_well, predict_card
from ve_circuits.pump.taperloads import predicted_rod_loading, predicted_taper_loads
from ve_circuits.units import FT, LBF
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodloading import loads_at_depths
from ve_circuits.wells.rodstring import WATER, rod_string

STEEL = 490 * 0.45359237 / FT**3  # kg/m^3


def _api86(fluid_sg: float = 0.9):
    return rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield",
                      fluid_sg=fluid_sg)


def _combo(fiberglass: float, sinkers: float, fluid_sg: float = 0.9):
    return rod_string([{"diameter": 1.0, "length": fiberglass, "material": "fiberglass"},
                       {"size": "1 1/2", "sinker": True, "length": sinkers}],
                      units="oilfield", fluid_sg=fluid_sg)


def test_the_mean_load_at_each_taper_top_is_the_statics_by_hand():
    """API 86 (1 in 1,200 ft, 7/8 in 1,400 ft, 3/4 in 1,900 ft; API weights with couplings
    2.904, 2.224, 1.634 lb/ft, buoyed as steel in 900 kg/m^3): the mean load at the second
    taper's top is the polished rod's less the first taper's weight in the fluid, at the
    third's less the first two's."""
    w = example_well(rods=TaperedRods(_api86(), segments=8))
    card = predict_card(w, steps=1000)
    loads = predicted_taper_loads(card)
    keep = 1 - 900 / STEEL
    w1, w2 = 2.904 * 1200 * LBF * keep, 2.224 * 1400 * LBF * keep
    mean = np.mean(card.surface_load[:-1])
    assert np.mean(loads[1]) == pytest.approx(mean - w1, rel=1e-9)
    assert np.mean(loads[2]) == pytest.approx(mean - w1 - w2, rel=1e-9)


def test_the_mean_load_where_fiberglass_meets_steel_is_the_fiberglass_weight_off():
    """3,500 ft of 1 in fiberglass (2,500 kg/m^3) over 500 ft of sinker bars in 900 kg/m^3:
    the mean load at the sinkers' top is the polished rod's less the fiberglass's weight in
    the fluid, ``g rho A L (1 - 900 / 2500)``, by hand (the node there holds a half cell of
    each material: only the fiberglass's half is above the top)."""
    w = example_well(rods=TaperedRods(_combo(3500, 500), segments=10))
    card = predict_card(w, steps=1000)
    loads = predicted_taper_loads(card)
    area = math.pi * (1.0 * 0.0254) ** 2 / 4
    fiberglass = 9.80665 * 2500 * area * 3500 * FT * (1 - 900 / 2500)
    # (to the periodic state's tolerance; a node's weight split by mass was 1 % off here)
    assert np.mean(loads[1]) == pytest.approx(np.mean(card.surface_load[:-1]) - fiberglass,
                                              rel=1e-8)


@pytest.mark.parametrize("string", ["api86", "combo"])
def test_the_taper_tops_follow_gibbs_solution_of_the_same_surface_card(string):
    """Gibbs' wave equation, section by section, from the predicted surface card: the load
    at each taper's top over the stroke is the ladder's to 0.5 % of its range at the
    median sample and 3 % at the worst (0.2-0.34 % and 1.5-2.0 % here: the corners ring
    in its 30 harmonics, and the ladder's 20 cells a taper are not the continuum)."""
    rods = _api86() if string == "api86" else _combo(3500, 500)
    w = example_well(rods=TaperedRods(rods, segments=20))
    card = predict_card(w, steps=1000)
    mine = predicted_taper_loads(card)
    surface = SimpleNamespace(surface_position=card.surface_position,
                              surface_load=card.surface_load, period=w.period, harmonics=30,
                              damping=Damping("viscous", c=w.damping))
    theirs_rods = _api86(w.fluid_density / WATER) if string == "api86" else \
        _combo(3500, 500, w.fluid_density / WATER)
    tops = np.cumsum([0.0] + [s.length for s in theirs_rods.sections[:-1]])
    theirs = loads_at_depths(surface, theirs_rods, tops)
    for j in range(1, len(tops)):
        span = np.ptp(theirs[j])
        gap = np.abs(mine[j] - theirs[j])
        assert np.median(gap) < 0.005 * span and np.max(gap) < 0.03 * span


def test_a_fiberglass_taper_pushed_into_compression_is_a_negative_verdict():
    """3,900 ft of fiberglass over only 100 ft of sinker bars at 10 SPM: on the downstroke
    the fiberglass's bottom (the sinkers' top) goes below zero; with 500 ft of sinkers at
    6.4 SPM it stays in tension.  The bottom's least load is the next taper's top's."""
    short = predict_card(example_well(rods=TaperedRods(_combo(3900, 100), segments=10),
                                      spm=10.0), steps=1000)
    loading = predicted_rod_loading(short)
    top = predicted_taper_loads(short)[1]
    assert loading.tapers[0].bottom_min == pytest.approx(float(top.min()), rel=1e-12)
    assert loading.tapers[0].bottom_min < 0
    (problem,) = loading.problems()
    assert "taper 1 (1 in fiberglass, 3900 ft) goes into compression at its bottom" in problem
    fine = predicted_rod_loading(predict_card(
        example_well(rods=TaperedRods(_combo(3500, 500), segments=10)), steps=1000))
    assert fine.tapers[0].bottom_min > 0 and not fine.problems()
    # the steel taper's bottom is the pump's load
    assert fine.tapers[1].bottom is not None


def test_a_deviated_wells_taper_tops_take_the_weight_along_the_hole():
    """API 86 straight at 25 deg from the surface: the mean load at the second taper's top
    is the polished rod's less the first taper's weight along the hole, ``w1 cos I``,
    (the drag's up and down halves cancel in a straight hole) to 1 %."""
    from ve_circuits.pump.deviated import predict_deviated
    from ve_circuits.wells.survey import Survey

    w = example_well(rods=TaperedRods(_api86(), segments=6))
    incl = math.radians(25)
    hole = Survey(np.array([0.0, 5000 * FT]), np.full(2, incl), np.zeros(2))
    d = predict_deviated(w, hole, friction=0.2, steps=400)
    loads = predicted_taper_loads(d.card, inclination=d.inclination)
    w1 = 2.904 * 1200 * LBF * (1 - 900 / STEEL)
    mean = np.mean(d.card.surface_load[:-1])
    assert np.mean(loads[1]) == pytest.approx(mean - w1 * math.cos(incl), rel=0.01)


def test_cli_predict_reports_the_taper_loads_and_refuses_a_fiberglass_in_compression(cli,
                                                                                      tmp_path):
    rods = tmp_path / "short_sinkers.toml"
    rods.write_text('units = "oilfield"\nfluid_sg = 0.9\n\n[[section]]\ndiameter = 1.0\n'
                    'length = 3900\nmaterial = "fiberglass"\n\n[[section]]\nsize = "1 1/2"\n'
                    'sinker = true\nlength = 100\n')
    bad = cli("predict", "--rods", str(rods), "--spm", "10", "--stroke", "100in",
              "--steps", "1000")
    assert bad.returncode == 1, bad.stderr
    assert "least at its bottom" in bad.stdout and "IN COMPRESSION" in bad.stdout
    assert "NOT WITHIN THE RODS' LIMITS: taper 1 (1 in fiberglass, 3900 ft) goes into " \
        "compression at its bottom" in bad.stdout
    ok = cli("predict", "--steps", "400", "--grade", "k", "--service-factor", "0.9")
    assert ok.returncode == 0, ok.stderr
    assert "rod loading  : modified Goodman, SF 0.9" in ok.stdout and "grade K:" in ok.stdout


@pytest.mark.parametrize("args,why", [(["--grade", "ZZ"], "unknown rod grade 'ZZ'"),
                                      (["--service-factor", "3"], "in (0, 1.5]"),
                                      (["--service-factor", "nan"], "positive number")])
def test_cli_predict_refuses_a_bad_grade_or_service_factor_before_simulating(cli, args, why):
    r = cli("predict", "--steps", "400", *args)
    assert r.returncode == 2 and why in r.stderr
    assert r.stdout == "" and "Traceback" not in r.stderr


def test_cli_predict_grade_is_what_both_the_goodman_loading_and_the_strength_rule_read(cli):
    r = cli("predict", "--steps", "300", "--grade", "hs")
    assert r.returncode == 0, r.stderr
    assert "grade HS: 11." in r.stdout  # the Goodman loading's
    assert "tensile strength 140 ksi of grade HS\n" in r.stdout  # given: not "the strongest"


def test_the_gas_chambers_card_has_its_taper_tops_too_and_a_stateless_one_is_refused():
    """The gas chamber's engine keeps the rods' states as the others do: the mean-load law
    at the second taper's top holds by hand; a response without them is refused."""
    from dataclasses import replace

    from ve_circuits.errors import AnalysisError

    w = example_well(rods=TaperedRods(_api86(), segments=6), gas_fraction=0.3)
    card = predict_card(w, steps=600)
    loads = predicted_taper_loads(card)
    w1 = 2.904 * 1200 * LBF * (1 - 900 / STEEL)
    assert np.mean(loads[1]) == pytest.approx(np.mean(card.surface_load[:-1]) - w1, rel=1e-9)
    bare = replace(card, response=replace(card.response, x=np.zeros((3, 2))))
    with pytest.raises(AnalysisError, match="no loads below the polished rod"):
        predicted_taper_loads(bare)
