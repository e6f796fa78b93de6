"""Plausible or refused: each rule of ve_circuits.wells.plausibility on a card that breaks it
and one that does not, the bounds worked out by hand here; then the commands' exit codes.

The rule tests use a single-section string whose numbers are given in SI (not an API size),
so the hand arithmetic below does not depend on the rod tables.
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.wells.plausibility import LARGEST_PLUNGER, check_card, free_pump_stroke
from ve_circuits.wells.rodstring import rod_string

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "netlists" / "data"
G, IN, LBF = 9.80665, 0.0254, 4.4482216152605
PSI = 6894.757293168361
KSI = 1e3 * PSI
D, L, E, RHO = 0.01905, 609.6, 2.1e11, 7850.0  # 3/4 in, 2,000 ft
AREA = math.pi * D**2 / 4
RODS = rod_string([{"diameter": D, "length": L, "modulus": E, "density": RHO}], units="si",
                  fluid_sg=1.0)
# buoyant weight, Archimedes: 2.850e-4 m^2 x 609.6 m x 6,851 kg/m^3 x g = 11,673 N (2,624 lbf)
W_B = (RHO - 999.0) * AREA * L * G
T, N, S = 8.0, 200, 1.4  # 7.5 SPM, 1.4 m (55 in) stroke
t = np.arange(N) * T / N
X = S / 2 * (1 - np.cos(2 * np.pi * t / T))
FO = 2000 * LBF


def card(**change):
    """A rectangle pump card under rigid rods; ``change`` replaces an argument."""
    fp = np.where(t < T / 2, FO, 0.0)
    base = dict(surface_position=X, surface_load=fp + W_B, pump_position=X, pump_load=fp,
                pump_work=FO * S, surface_work=FO * S, period=T, rods=RODS)
    return check_card(**{**base, **change})


def finding(verdict, rule):
    return next(f for f in verdict.findings if f.rule == rule)


def test_the_plain_card_is_plausible():
    assert abs(W_B / 11673 - 1) < 1e-4
    assert card().plausible


def test_pump_stroke_bound_is_the_undamped_free_end_amplification():
    # one section, harmonic motion: U_pump = U_top / cos(w L / a), a = sqrt(E / rho)
    free = S / math.cos(2 * math.pi / T * L / math.sqrt(E / RHO))
    assert free_pump_stroke(X, T, RODS, harmonics=30) == pytest.approx(free, rel=1e-9)
    bound = 1.05 * free
    ok = card(pump_position=X * 0.999 * bound / S)
    bad = card(pump_position=X * 1.001 * bound / S)
    assert finding(ok, "pump-stroke").passed and ok.plausible
    f = finding(bad, "pump-stroke")
    assert not f.passed and f.bound == pytest.approx(bound, rel=1e-9)
    assert [x.rule for x in bad.failures] == ["pump-stroke"]


def test_pump_stroke_is_not_bounded_at_a_resonance():
    # the speed at which w L / a = pi / 2: the first free-end mode
    period = 4 * L / math.sqrt(E / RHO)
    x = S / 2 * (1 - np.cos(2 * np.pi * t / period))
    assert free_pump_stroke(x, period, RODS, harmonics=30) == math.inf
    f = finding(card(surface_position=x, period=period, pump_position=100 * x), "pump-stroke")
    assert f.passed and "natural frequency" in f.words


def test_negative_pump_work():
    w = FO * S
    assert finding(card(pump_work=-0.019 * w), "pump-work").passed
    bad = card(pump_work=-0.021 * w)
    assert [x.rule for x in bad.failures] == ["pump-work"]
    assert finding(bad, "pump-work").bound == pytest.approx(-0.02 * w)


def test_fluid_load_above_the_hydrostatic_maximum_with_and_without_a_plunger():
    plunger = 1.5 * IN
    ap = math.pi * plunger**2 / 4
    # 1.1 x (999 kg/m^3 g 2,000 ft + 1 atm) on 1.5 in: 1.1 * (5.972e6 + 101325) * 1.140e-3
    bound = 1.1 * (999.0 * G * L + 101325.0) * ap
    assert bound == pytest.approx(7617, rel=1e-3)
    ok = card(plunger_diameter=plunger, fluid_load=0.99 * bound)
    bad = card(plunger_diameter=plunger, fluid_load=1.01 * bound)
    assert ok.plausible and [x.rule for x in bad.failures] == ["fluid-load"]
    # tubing head pressure raises the bound by 1.1 p A_p
    assert card(plunger_diameter=plunger, fluid_load=1.01 * bound,
                tubing_pressure=100 * PSI).plausible
    # no plunger: the 3.75 in one, the largest rod pump
    big = 1.1 * (999.0 * G * L + 101325.0) * math.pi * LARGEST_PLUNGER**2 / 4
    assert finding(card(fluid_load=0.99 * big), "fluid-load").passed
    f = finding(card(fluid_load=1.01 * big), "fluid-load")
    assert not f.passed and "3.75 in" in f.words


def test_downstroke_plateau_far_from_zero():
    # 15 % of 11,673 N = 1,751 N < 500 lbf = 2,224 N: the floor holds
    bound = 500 * LBF
    for lower, ok in ((0.95 * bound, True), (1.05 * bound, False), (-1.05 * bound, False)):
        fp = np.where(t < T / 2, FO + lower, lower)
        v = card(pump_load=fp)
        assert finding(v, "downstroke-plateau").passed is ok, lower
        assert v.plausible is ok


def test_tensile_strength_of_the_grade():
    # no grade given: HS, 140 ksi, the strongest
    peak = 140 * KSI * AREA  # 39,690 lbf on 0.4418 in^2
    load = lambda p: np.where(t < T / 2, p, W_B)  # noqa: E731
    assert finding(card(surface_load=load(0.99 * peak)), "tensile-strength").passed
    bad = card(surface_load=load(1.01 * peak))
    assert [x.rule for x in bad.failures] == ["tensile-strength"]


def test_peak_load_below_the_buoyant_rod_weight():
    v = card(surface_load=np.full(N, 0.9 * W_B), pump_load=np.zeros(N))
    assert "peak-load" in [x.rule for x in v.failures]
    assert finding(card(surface_load=np.full(N, 1.01 * W_B)), "peak-load").passed


def test_a_deviated_well_is_held_to_its_weight_along_the_hole_and_its_tvd():
    # rods lying along a 60 deg hole: the tubing carries W_B sin-part, the polished rod at
    # rest W_B cos 60 = W_B / 2; the fluid column is the TVD, L cos 60 = 304.8 m (1,000 ft)
    along, tvd = W_B * math.cos(math.radians(60)), L * math.cos(math.radians(60))
    low = np.where(t < T / 2, along + 0.3 * W_B, along)  # peak 0.8 W_B: below W_B
    vertical = card(surface_load=low)
    assert "peak-load" in [x.rule for x in vertical.failures]
    deviated = card(surface_load=low, rod_weight=along, tvd=tvd)
    f = finding(deviated, "peak-load")
    assert f.passed and f.bound == along and "along the hole" in f.words
    assert deviated.plausible
    assert not finding(card(surface_load=np.full(N, 0.99 * along), rod_weight=along,
                            tvd=tvd), "peak-load").passed
    # hydrostatic bound by hand over the TVD: 1.1 x (999 g 304.8 m + 1 atm) x A(3.75 in)
    big = 1.1 * (999.0 * G * tvd + 101325.0) * math.pi * LARGEST_PLUNGER**2 / 4
    g = finding(card(fluid_load=1.01 * big, rod_weight=along, tvd=tvd), "fluid-load")
    assert not g.passed and g.bound == pytest.approx(big, rel=1e-12)
    assert "1,000 ft TVD" in g.words
    assert finding(card(fluid_load=1.01 * big), "fluid-load").passed  # over 2,000 ft MD


def test_implausible_model_ranks_below_every_plausible_one():
    """The issue's case: Maxwell rods best by AIC but implying a pump stroke many times the
    surface stroke and negative pump work.  The implausible fit is made here by giving
    a Maxwell fit the issue's tau (0.01 s: 2,500 in of plunger travel on a 100 in unit)
    and a lower AIC than the viscous fit."""
    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.downhole import downhole_card
    from ve_circuits.wells.line import Damping
    from ve_circuits.wells.rodfit import fit_rod_damping, rank_fits, rodfit_report
    from ve_circuits.wells.rodstring import read_rods

    c = read_card(DATA / "cards" / "rodstring_20seg.csv")
    rods = read_rods(DATA / "rods" / "rodstring_20seg.toml")
    viscous = fit_rod_damping(c, rods, model="viscous", harmonics=8)
    maxwell = fit_rod_damping(c, rods, model="maxwell", harmonics=8)
    soft = Damping("maxwell", tau=0.01)
    lower = replace(viscous.fit.assessment, aic=viscous.aic - 50)
    wild = replace(maxwell, damping=soft, fit=replace(maxwell.fit, assessment=lower),
                   downhole=downhole_card(c, rods, damping=soft, harmonics=12))
    ranked = rank_fits([wild, viscous])
    assert [f.damping.model for f in ranked] == ["viscous", "maxwell"]
    assert ranked[0].plausible and not ranked[1].plausible
    assert {"pump-stroke", "pump-work"} <= {x.rule for x in ranked[1].verdict.failures}
    assert ranked[1].downhole.pump_stroke > 10 * np.ptp(c.position)
    text = rodfit_report(ranked)
    assert "best by AIC among the plausible models: viscous" in text
    assert "IMPLAUSIBLE: breaks pump-stroke" in text


# -- the commands: exit 1 for a negative verdict -------------------------------------


def main(*args: str):
    from ve_circuits.cli.app import main as cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli(list(args))
    return code, out.getvalue(), err.getvalue()


CARD = str(DATA / "cards" / "rodstring_20seg.csv")
ROD_FILE = str(DATA / "rods" / "rodstring_20seg.toml")


def _relabelled(tmp_path: Path, factor: float, unit: str) -> str:
    """The example card (lbf) with its loads multiplied by ``factor`` and declared ``unit``:
    a card in N read as lbf is ``factor = 4.448``, ``unit = lbf``."""
    lines = Path(CARD).read_text().splitlines()
    out = []
    for line in lines:
        if line.startswith("# units:"):
            line = f"# units: time=s, position=in, load={unit}"
        elif line[:1].isdigit():
            t_, x_, f_ = line.split(",")
            line = f"{t_},{x_},{float(f_) * factor:.8g}"
        out.append(line)
    path = tmp_path / "relabelled.csv"
    path.write_text("\n".join(out) + "\n")
    return str(path)


def test_downhole_exits_0_on_a_plausible_card_and_1_on_impossible_damping():
    code, out, _ = main("downhole", CARD, "--rods", ROD_FILE, "--damping", "viscous:c=0.4")
    assert code == 0 and "verdict: plausible" in out
    code, out, _ = main("downhole", CARD, "--rods", ROD_FILE, "--damping", "maxwell:tau=0.01")
    assert code == 1 and "NOT A RESULT" in out and "pump-stroke: IMPLAUSIBLE" in out


def test_downhole_card_in_newtons_read_as_lbf_is_refused(tmp_path):
    path = _relabelled(tmp_path, LBF, "lbf")  # the loads 4.448 x too high
    code, out, _ = main("downhole", path, "--rods", ROD_FILE, "--damping", "viscous:c=0.4")
    assert code == 1 and "downstroke-plateau: IMPLAUSIBLE" in out


def test_downhole_card_in_kgf_read_as_kn_is_refused(tmp_path):
    # loads in kgf (lbf / 2.2046) declared kN: 102 x too high; beyond any rod's strength
    path = _relabelled(tmp_path, LBF / 9.80665, "kN")
    code, out, _ = main("downhole", path, "--rods", ROD_FILE, "--damping", "viscous:c=0.4")
    assert code == 1 and "tensile-strength: IMPLAUSIBLE" in out


def test_fit_rods_exit_1_when_no_model_is_plausible(tmp_path):
    path = _relabelled(tmp_path, LBF, "lbf")
    code, out, _ = main("fit-rods", path, "--rods", ROD_FILE, "--model", "viscous",
                        "--harmonics", "12")
    assert code == 1 and "NOT A RESULT" in out


def test_predict_reports_the_verdict():
    code, out, _ = main("predict", "--steps", "400")
    assert code == 0 and "verdict: plausible" in out
