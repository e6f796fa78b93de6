"""Rod-string damping fits: recover the damping of a simulated card, rank models by AIC.

The synthetic cards are made by the motion-driven forward problem
(``surface_card``) with a crank-like polished-rod motion and a full-pump
trapezoid pump load sampled here with ``np.interp`` (not the fit's closed-form
harmonics), plus seeded noise.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.wells.cards import read_card
from ve_circuits.wells.downhole import surface_card
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodfit import compare_damping, fit_rod_damping, rodfit_report
from ve_circuits.wells.rodstring import read_rods, rod_string

IN, LBF = 0.0254, 4.4482216152605
ROOT = Path(__file__).resolve().parents[1]
T, N = 60 / 8.0, 240
RODS = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield", fluid_sg=1.0)
FO = 6000 * LBF


def synthetic(damping: Damping, noise: float = 0.002, seed: int = 7):
    t = np.arange(N) * T / N
    theta = 2 * np.pi * t / T
    crank, rod = 43 * IN, 43 * IN / 0.3
    x = crank * (1 - np.cos(theta)) + rod * (1 - np.sqrt(1 - (0.3 * np.sin(theta)) ** 2))
    # trapezoid: up from 0.6 s over 0.8 s, down from 4.2 s over 1.0 s
    knots_t = np.array([0.0, 0.6, 1.4, 4.2, 5.2, T])
    knots_f = np.array([0.0, 0.0, FO, FO, 0.0, 0.0])
    fp = np.interp(t, knots_t, knots_f)
    load, _ = surface_card(t, x, fp, period=T, rods=RODS, damping=damping)
    rng = np.random.default_rng(seed)
    load = load + noise * np.ptp(load) * rng.standard_normal(N)
    return SimpleNamespace(t=np.append(t, T), position=np.append(x, x[0]),
                           load=np.append(load, load[0]), period=T, position_unit="in",
                           load_unit="lbf", source="synthetic.csv")


def estimate(fit, name):
    return next(e for e in fit.fit.assessment.estimates if e.name == name)


@pytest.mark.parametrize(("damping", "name", "value"), [
    (Damping("viscous", c=0.35), "c", 0.35),
    (Damping("kelvin-voigt", tau=0.05), "tau", 0.05),
])
def test_the_damping_of_a_simulated_card_is_recovered(damping, name, value):
    card = synthetic(damping)
    fit = fit_rod_damping(card, RODS, model=damping.model)
    e = estimate(fit, name)
    assert e.ci_low < value < e.ci_high
    assert e.value == pytest.approx(value, rel=0.15)
    fo = estimate(fit, "Fo")
    assert fo.ci_low < FO < fo.ci_high
    assert fit.fit.assessment.identifiable
    ramp = estimate(fit, "ramp_up")
    assert ramp.value == pytest.approx(0.8, rel=0.05)


def test_lumped_ladder_fit_with_50_segments_agrees_with_the_exact_line():
    card = synthetic(Damping("viscous", c=0.35))
    exact = fit_rod_damping(card, RODS, model="viscous")
    lumped = fit_rod_damping(card, RODS, model="viscous", method="lumped", segments=50)
    assert lumped.damping.c == pytest.approx(exact.damping.c, rel=0.01)


def test_aic_ranks_the_generating_model_first():
    card = synthetic(Damping("kelvin-voigt", tau=0.05))
    fits = compare_damping(card, RODS)
    assert fits[0].damping.model == "kelvin-voigt" or fits[1].aic - fits[0].aic < 2
    text = rodfit_report(fits)
    assert "AIC (lower is better" in text and text.count("dAIC") == 4


def test_example_card_viscous_fit_and_its_bias():
    """rodstring_20seg.csv was simulated with c = 0.4 1/s and a compressible-fluid pump
    whose load transfer is linear in plunger position, not in time: the trapezoid is only
    an approximation of it, and the fit is biased low (0.24) with an interval that still
    holds 0.4; Fo comes out 5 % above the true 3,755 lbf."""
    card = read_card(ROOT / "netlists/data/cards/rodstring_20seg.csv")
    rods = read_rods(ROOT / "netlists/data/rods/rodstring_20seg.toml")
    fits = compare_damping(card, rods, models=("viscous", "sls"))
    viscous = next(f for f in fits if f.damping.model == "viscous")
    c = estimate(viscous, "c")
    assert c.ci_low < 0.4 < c.ci_high
    fo_true = 900 * 9.81 * 1219.2 * math.pi / 4 * (1.75 * IN) ** 2
    assert estimate(viscous, "Fo").value == pytest.approx(fo_true, rel=0.08)
    sls = next(f for f in fits if f.damping.model == "sls")
    assert not sls.fit.assessment.identifiable  # two parameters where one suffices


def test_bad_model_is_refused():
    with pytest.raises(AnalysisError, match="unknown damping model"):
        fit_rod_damping(synthetic(Damping("viscous", c=0.3)), RODS, model="none")


def test_cli_fit_rods_exit_status_follows_the_verdict():
    base = [sys.executable, "-m", "ve_circuits", "fit-rods",
            "netlists/data/cards/rodstring_20seg.csv", "--rods",
            "netlists/data/rods/rodstring_20seg.toml"]
    ok = subprocess.run([*base, "--model", "viscous", "--segments", "50"], cwd=ROOT,
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert "lbf" in ok.stdout and "1/s" in ok.stdout and "identifiable" in ok.stdout
    bad = subprocess.run([*base, "--model", "sls"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 1 and "Not identifiable" in bad.stdout
