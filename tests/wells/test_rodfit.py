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
from ve_circuits.wells.rodfit import (
    compare_damping,
    fit_rod_damping,
    pump_sensitivity,
    rodfit_report,
)
from ve_circuits.wells.rodstring import read_rods, rod_string

IN, LBF = 0.0254, 4.4482216152605
ROOT = Path(__file__).resolve().parents[2]
T, N = 60 / 8.0, 240
RODS = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield", fluid_sg=1.0)
FO = 6000 * LBF


def synthetic(damping: Damping, noise: float = 0.002, seed: int = 7, shape: str = "linear"):
    t = np.arange(N) * T / N
    theta = 2 * np.pi * t / T
    crank, rod = 43 * IN, 43 * IN / 0.3
    x = crank * (1 - np.cos(theta)) + rod * (1 - np.sqrt(1 - (0.3 * np.sin(theta)) ** 2))
    # trapezoid: up from 0.6 s over 0.8 s, down from 4.2 s over 1.0 s
    knots_t = np.array([0.0, 0.6, 1.4, 4.2, 5.2, T])
    knots_f = np.array([0.0, 0.0, FO, FO, 0.0, 0.0])
    fp = np.interp(t, knots_t, knots_f)
    if shape == "quadratic":  # the same times, load growing as the square of the time
        u, d = np.clip((t - 0.6) / 0.8, 0, 1), np.clip((t - 4.2) / 1.0, 0, 1)
        fp = FO * np.where(t < 4.2, u**2, 1 - d**2)
    load, _ = surface_card(t, x, fp, period=T, rods=RODS, damping=damping)
    rng = np.random.default_rng(seed)
    load = load + noise * np.ptp(load) * rng.standard_normal(N)
    return SimpleNamespace(t=np.append(t, T), position=np.append(x, x[0]),
                           load=np.append(load, load[0]), period=T, position_unit="in",
                           load_unit="lbf", source="synthetic.csv")


def estimate(fit, name):
    return next(e for e in fit.fit.assessment.estimates if e.name == name)


@pytest.mark.parametrize(("damping", "name", "value", "shape"), [
    (Damping("viscous", c=0.35), "c", 0.35, "linear"),
    (Damping("viscous", c=0.35), "c", 0.35, "quadratic"),
    (Damping("kelvin-voigt", tau=0.05), "tau", 0.05, "linear"),
])
def test_the_damping_of_a_simulated_card_is_recovered(damping, name, value, shape):
    card = synthetic(damping, shape=shape)
    fit = fit_rod_damping(card, RODS, model=damping.model, pump=shape)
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
    exact = fit_rod_damping(card, RODS, model="viscous", pump="linear")
    lumped = fit_rod_damping(card, RODS, model="viscous", method="lumped", segments=50,
                             pump="linear")
    assert lumped.damping.c == pytest.approx(exact.damping.c, rel=0.01)


def test_aic_ranks_the_generating_model_first():
    card = synthetic(Damping("kelvin-voigt", tau=0.05))
    fits = compare_damping(card, RODS, pump="linear")
    assert fits[0].damping.model == "kelvin-voigt" or fits[1].aic - fits[0].aic < 2
    text = rodfit_report(fits)
    assert "AIC (lower is better" in text and text.count("dAIC") == 4


def test_example_card_damping_depends_on_the_pump_shape():
    """rodstring_20seg.csv was simulated with c = 0.4 1/s and a compressible-fluid pump
    (load proportional to plunger travel) on a 20-segment ladder.  Neither pump shape is
    that model: linear ramps give c = 0.24, quadratic ones (the better fit by AIC) 0.61;
    they bracket the truth, and the report says the damping is uncertain by that much."""
    card = read_card(ROOT / "netlists/data/cards/rodstring_20seg.csv")
    rods = read_rods(ROOT / "netlists/data/rods/rodstring_20seg.toml")
    linear = fit_rod_damping(card, rods, model="viscous", pump="linear")
    quadratic = fit_rod_damping(card, rods, model="viscous", pump="quadratic")
    assert linear.damping.c < 0.4 < quadratic.damping.c
    assert quadratic.aic < linear.aic - 10
    fo_true = 900 * 9.81 * 1219.2 * math.pi / 4 * (1.75 * IN) ** 2
    assert quadratic.fluid_load == pytest.approx(fo_true, rel=0.05)
    assert "0.6099 (quadratic) vs 0.2366 (linear)" in pump_sensitivity(quadratic, linear)
    sls = fit_rod_damping(card, rods, model="sls", pump="quadratic")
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
    assert "pump-shape sensitivity of viscous" in ok.stdout
    bad = subprocess.run([*base, "--model", "sls"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 1 and "Not identifiable" in bad.stdout


def test_fit_rods_says_whether_the_criterion_and_the_fit_agree():
    """With --production the Gibbs criterion's c is set beside the fitted c and its
    interval; the words follow the numbers printed (checked here from them)."""
    import contextlib
    import io
    import re

    from ve_circuits.cli.app import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        main(["fit-rods", str(ROOT / "netlists/data/cards/rodstring_20seg.csv"), "--rods",
              str(ROOT / "netlists/data/rods/rodstring_20seg.toml"), "--model", "viscous",
              "--harmonics", "12", "--production", "199"])
    line = next(x for x in out.getvalue().splitlines() if x.startswith("  damping: "))
    found = re.search(r"criterion c = ([\d.e-]+) 1/s \(D = ([\d.e-]+)\) against the fitted "
                      r"c = ([\d.e-]+) \[([\d.e-]+), ([\d.e-]+)\]", line)
    crit, d, _, low, high = (float(v) for v in found.groups())
    assert ("agree within" in line) == (float(low) <= crit <= float(high))
    assert "the fit is used" in line
    # D = 2 L c / (pi a) of the criterion's c: 4,000 ft at sqrt(2.05e11 / 7850) m/s
    assert d == pytest.approx(2 * 1219.2 * crit / (math.pi * math.sqrt(2.05e11 / 7850)),
                              rel=2e-3)
