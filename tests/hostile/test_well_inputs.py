"""Hostile well and pump options of ``downhole``, ``fit-rods``, ``leakage`` and ``predict``
(audit round 9): a plunger, pump depth, fluid gravity, tubing pressure, production,
clearance, plunger length, viscosity, gas fraction or leak resistance no well has is exit 2
naming the option and echoing the value, before anything is printed; a slippage option
the command would not read is refused, not taken silently."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[2] / "netlists" / "data"
ROOT_RODS = str(DATA / "rods" / "rodstring_20seg.toml")
CARD = str(DATA / "cards" / "rodstring_20seg.csv")
D = ["downhole", CARD, "--rods", ROOT_RODS, "--damping", "viscous:c=0.4", "--harmonics", "5"]
FIT = ["fit-rods", CARD, "--rods", ROOT_RODS, "--model", "viscous", "--harmonics", "5"]
LEAK = ["leakage", "--plunger", "1.75in", "--clearance", "0.003in", "--length", "48in",
        "--dp", "2500psi", "--viscosity", "1cP"]

# (base, option=value, the words the refusal must hold besides the option and the value)
CASES = [
    (D, "--plunger=1e300", "0.1 to 8 in"),
    (D, "--plunger=1e-300", "0.1 to 8 in"),
    (FIT, "--plunger=1e300", "0.1 to 8 in"),
    (D, "--pump-depth=1e300", "10 to 49,212.6 ft"),  # 15,000 m / 0.3048, the survey's MAX_MD
    (D, "--pump-depth=1e-300", "10 to 49,212.6 ft"),
    (FIT, "--pump-depth=1e300", "10 to 49,212.6 ft"),
    (D, "--fluid-sg=1e300", "0.3 to 2.5"),
    (D, "--fluid-sg=0.1", "0.3 to 2.5"),
    (D, "--tubing-pressure=1e300", "10,000 psi"),
    (D, "--tubing-pressure=-20", "-14.7 to"),  # below vacuum: 101325 Pa / 6894.76 = 14.7
    (FIT, "--tubing-pressure=1e300", "10,000 psi"),
    (FIT, "--production=1e-300", "0.1 to 10,000 bbl/d"),
    (D, "--clearance=1e300", "clearance"),
    (D, "--viscosity=1e-300", "viscosity"),
    (D, "--plunger-length=1e-300", "6 to 240 in"),
    (LEAK, "--plunger=1e300in", "0.1 to 8 in"),
    (LEAK, "--length=1e-300in", "6 to 240 in"),
    (LEAK, "--length=1e300in", "6 to 240 in"),
    (["predict"], "--gas=1e-300", "give 0"),
    (["predict"], "--gas=1e-6", "give 0"),
    (["predict"], "--gas=nan", "[0, 1)"),
    (["predict"], "--gas=1e300", "[0, 1)"),
    (["predict"], "--tv-leak=1e-300", "open valve"),
    (["predict"], "--depth=1e300in", "ft"),
    (["predict"], "--plunger=1e300in", "0.1 to 8 in"),
    (["predict"], "--clearance=1e-300in", "clearance"),  # was an overflow and exit 1
    (["predict"], "--stroke=1e300in", "1 to 1,200 in"),
]


def test_values_no_well_has_are_refused_naming_the_option(cli_batch, h):
    runs = cli_batch([[*base, arg] for base, arg, _ in CASES])
    for (_, arg, words), done in zip(CASES, runs, strict=True):
        option, value = arg.split("=")
        h.refused(done, f"argument {option}", words, repr(value))
        assert done.out == "", (arg, done.out[:300])  # refused before any report line


@pytest.mark.parametrize(("base", "extra"), [
    (D, ["--clearance=0.003"]),
    (D, ["--viscosity=1", "--plunger-length=48"]),
    (D, ["--production-uncertainty=1e-300"]),
    (FIT, ["--production=100", "--clearance=0.003"]),  # no --viscosity: no iteration
    (FIT, ["--viscosity=1"]),
])
def test_slippage_options_the_command_does_not_read_are_refused(base, extra, cli, h):
    done = cli(*base, *extra)
    h.refused(done, "not used here", *(e.split("=")[0] for e in extra))
    assert done.out == ""


def test_a_turbulent_gap_is_not_a_result(cli):
    # the touching plunger's widest channel h = the diametral clearance, 0.03 in: the mean
    # velocity h^2 dp / (12 mu L) and Re = rho v 2 h / mu by hand, water at 1 cP
    h_gap = 0.03 * 0.0254
    mean = h_gap**2 * 2500 * 6894.757 / (12 * 1e-3 * 48 * 0.0254)
    reynolds = 1000 * mean * 2 * h_gap / 1e-3
    assert reynolds > 2000  # far past laminar
    done = cli(*LEAK[:4], "0.03in", *LEAK[5:])
    assert done.status == 1, done.err
    assert "NOT A RESULT" in done.out and f"Re {reynolds:.3g}" in done.out
    assert "Traceback" not in done.err and "internal error" not in done.err


def test_leakage_within_the_bounds_still_runs(cli):
    done = cli(*LEAK)
    assert done.status == 0, done.err
    assert "NOT A RESULT" not in done.out


@pytest.mark.parametrize("base", [D, FIT, ["predict"]], ids=["downhole", "fit-rods", "predict"])
def test_an_empty_unit_file_is_named_as_the_option(base, cli, h):
    done = cli(*base, "--unit=")
    h.refused(done, "--unit", "well file")
    assert "is a folder" not in done.err
