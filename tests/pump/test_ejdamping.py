"""The Everitt-Jennings damping iteration against ``predict`` cards of known damping and slippage.

The truth is the predict input: the rods' viscous damping ``nu`` [1/s] of
:class:`ve_circuits.pump.predict.PumpWell`, and its concentric laminar gap.  The
measured production is the volume the simulated standing valve lets in per stroke
(``response.y[:, 4]``, the simulation's own flow), the net lift ``(p_d - p_in) / (rho
g)`` from the well's pressures.  The well's other pump losses (inflow path, valve
resistance and cracking pressure) are made small so that slippage is the one loss
besides the rods' damping and the lift.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ve_circuits.pump.ejdamping import Slippage, ej_agreement, ej_damping
from ve_circuits.pump.predict import TaperedRods, example_well, predict_card
from ve_circuits.wells.cards import Card
from ve_circuits.wells.downhole import BBL, G
from ve_circuits.wells.rodstring import WATER, rod_string

IN, PSI = 0.0254, 6894.757293168361
STRING = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=900 / WATER)


def predicted(clearance_in: float, nu: float):
    base = example_well()
    well = example_well(rods=TaperedRods(STRING, segments=20), clearance=clearance_in * IN,
                        viscosity=1e-3, damping=nu,
                        inflow_resistance=base.inflow_resistance / 20,
                        valve_resistance=base.valve_resistance / 20, valve_opening=0.5 * PSI)
    pc = predict_card(well, steps=1000)
    production = float(np.trapezoid(pc.response.y[:, 4], pc.t)) / well.period * 86400 / BBL
    lift = (well.discharge_pressure - well.intake_pressure) / (well.fluid_density * G)
    card = Card(t=pc.t, position=pc.surface_position, load=pc.surface_load, period=well.period)
    slip = Slippage(well.plunger_diameter, well.clearance, well.plunger_length, well.viscosity,
                    well.fluid_density, place="concentric")
    return well, card, production, lift, slip


@pytest.fixture(scope="module")
def leaky():
    well, card, q, lift, slip = predicted(0.010, 0.4)
    return well, card, q, lift, slip, ej_damping(
        card, STRING, production_bbl_d=q, net_lift=lift, fluid_sg=well.fluid_density / WATER,
        slippage=slip, method="lumped", segments=20)


def test_the_iteration_recovers_the_damping_the_criterion_misses(leaky):
    well, _, q, _, _, r = leaky
    truth = well.damping
    # a 0.010 in clearance at ~1,060 psi leaks ~40 bbl/d of ~185: the criterion reads that
    # share of the pump's work as rod damping
    assert 20 < r.slippage_bbl_d < 0.4 * q
    assert abs(r.c - truth) < 0.1 * truth
    assert abs(r.c_gibbs - truth) > 3 * abs(r.c - truth)
    assert r.c_gibbs > truth  # slippage read as damping: too much
    assert r.disagree and "DISAGREE" in ej_agreement(r)
    # the pump card at the iteration's c does the work of production plus slippage
    _, pump_work, target = r.history[-1]
    assert abs(pump_work - target) < 1e-4 * r.card.surface_work


def test_the_pressure_across_the_plunger_is_the_wells(leaky):
    well, *_, r = leaky
    # the fluid load on the plunger area against p_d - p_in of the simulated well
    dp = well.discharge_pressure - well.intake_pressure
    assert r.dp == pytest.approx(dp, rel=0.05)


def test_a_tight_pump_gives_criterion_and_iteration_together():
    well, card, q, lift, slip = predicted(0.003, 0.4)
    r = ej_damping(card, STRING, production_bbl_d=q, net_lift=lift,
                   fluid_sg=well.fluid_density / WATER, slippage=slip, method="lumped",
                   segments=20)
    assert r.slippage_bbl_d < 2 and abs(r.c - r.c_gibbs) < 0.03 * r.c
    assert not r.disagree and "agree within" in ej_agreement(r)
    assert abs(r.c - 0.4) < 0.1 * 0.4


def test_a_fit_outside_both_is_named(leaky):
    *_, r = leaky
    text = ej_agreement(r, (2.0, 1.8, 2.2), used="the fit")
    assert "fit" in text and "DISAGREE" in text and "the fit's c is used" in text


def test_a_slippage_beyond_what_the_card_allows_is_refused(leaky):
    # the touching plunger leaks 2.5x the concentric Poiseuille rate: on this (concentric)
    # well that is more pump work than the polished rod does -- refused, not a result
    from ve_circuits.errors import AnalysisError

    well, card, q, lift, slip, _ = leaky
    with pytest.raises(AnalysisError, match="no damping to set"):
        ej_damping(card, STRING, production_bbl_d=q, net_lift=lift,
                   fluid_sg=well.fluid_density / WATER, method="lumped", segments=20,
                   slippage=Slippage(slip.diameter, slip.clearance, slip.length,
                                     slip.viscosity, slip.density, place="touching"))


def _write(path, card) -> str:
    rows = ["# units: time=s, position=m, load=N", "t,position,load"]
    rows += [f"{t:.9g},{x:.9g},{f:.9g}" for t, x, f in zip(card.t[:-1], card.position[:-1],
                                                          card.load[:-1], strict=True)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return str(path)


@pytest.mark.slow
def test_downhole_damping_ej_on_the_command_line(tmp_path, leaky):
    _, card, q, lift, *_ = leaky
    rods = tmp_path / "rods.toml"
    rods.write_text(f'units = "oilfield"\nfluid_sg = {900 / WATER:.6f}\n[[section]]\n'
                    'size = "7/8"\nlength = 4000\n', encoding="utf-8")
    path = _write(tmp_path / "card.csv", card)
    base = [sys.executable, "-m", "ve_circuits", "downhole", path, "--rods", str(rods),
            "--damping", "ej", "--production", f"{q:.4f}", "--pump-depth", f"{lift / 0.3048:.3f}",
            "--plunger", "1.75", "--viscosity", "1", "--plunger-length", "48",
            "--plunger-place", "concentric", "--tubing-pressure", "0"]
    done = subprocess.run([*base, "--clearance", "0.010"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Everitt-Jennings iteration" in done.stdout and "EJ damping : c = " in done.stdout
    assert "criterion and iteration DISAGREE" in done.stdout
    c = float(done.stdout.split("EJ damping : c = ")[1].split()[0])
    assert abs(c - 0.4) < 0.1 * 0.4
    for extra, words in ((["--clearance", "-1"], "--clearance"),
                         (["--clearance", "nan"], "--clearance"),
                         (["--clearance", "0.01", "--production-uncertainty", "1.5"],
                          "--production-uncertainty"),
                         ([], "needs --clearance IN")):
        bad = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=120)
        assert bad.returncode == 2 and words in bad.stderr, bad.stderr
        assert "Traceback" not in bad.stderr


def test_fit_rods_compares_criterion_iteration_and_fit(tmp_path, leaky):
    import contextlib
    import io

    from ve_circuits.cli.app import main

    _, card, q, lift, *_ = leaky
    rods = tmp_path / "rods.toml"
    rods.write_text(f'units = "oilfield"\nfluid_sg = {900 / WATER:.6f}\n[[section]]\n'
                    'size = "7/8"\nlength = 4000\n', encoding="utf-8")
    path = _write(tmp_path / "card.csv", card)
    base = ["fit-rods", path, "--rods", str(rods), "--model", "viscous", "--production",
            f"{q:.4f}", "--pump-depth", f"{lift / 0.3048:.3f}", "--plunger", "1.75",
            "--clearance", "0.010", "--viscosity", "1", "--plunger-length", "48"]

    def run(*extra):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            code = main([*base, *extra])
        return code, out.getvalue()

    code, out = run("--plunger-place", "concentric")
    assert code != 2 and "fit        : fit-rods viscous c = " in out
    assert "criterion DISAGREES with iteration and fit" in out and "the fit's c is used" in out
    # the touching plunger's slippage is more than this card allows: said, the fit stands
    code, out = run("--plunger-place", "touching")
    assert code != 2 and "no Everitt-Jennings damping: " in out
