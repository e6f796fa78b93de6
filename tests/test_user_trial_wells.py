"""The new-user trial of the wells commands, run as a user runs them (subprocess).

Every example card format in ``netlists/data/cards/formats/`` goes through
``ve-circuits downhole`` and ``ve-circuits fit-rods`` as separate processes,
and the results are checked against facts computed here from the generator's
inputs (``netlists/data/cards/make_cards.py``: 4000 ft of 7/8 in steel,
E = 2.05e11 Pa, 7850 kg/m^3, a 1.75 in plunger under a 900 kg/m^3 fluid column,
viscous friction 0.4 1/s, a 100 in crank stroke at 6.4 SPM), not from the code
under test.  Bad input exits 2 with a message naming the file, no traceback.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORMATS = ROOT / "netlists" / "data" / "cards" / "formats"
RODS = ROOT / "netlists" / "data" / "rods" / "rodstring_20seg.toml"
IN, FT, LBF, KGF = 0.0254, 0.3048, 4.4482216152605, 9.80665

# ---- independent facts, from make_cards.py's inputs -------------------------------------
G = 9.80665
RHO_STEEL, RHO_FLUID, RHO_WATER = 7850.0, 900.0, 999.0
SG = 0.9009                                     # the rods file's fluid_sg
AREA_ROD = math.pi / 4 * (0.875 * IN) ** 2
LENGTH = 4000 * FT
AREA_PLUNGER = math.pi / 4 * (1.75 * IN) ** 2
#: buoyant rod weight rho_steel g A L (1 - SG rho_w / rho_steel) [lbf]
BUOYANT = RHO_STEEL * G * AREA_ROD * LENGTH * (1 - SG * RHO_WATER / RHO_STEEL) / LBF
#: fluid load on the plunger: fluid gradient x depth x plunger area [lbf]
FLUID = RHO_FLUID * 9.81 * LENGTH * AREA_PLUNGER / LBF   # make_cards.py uses g = 9.81


def run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def assert_refused(proc: subprocess.CompletedProcess, *needles: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    for needle in needles:
        assert needle in proc.stderr, proc.stderr


def headerless_copy(tmp_path: Path, scale_position: float = 1.0) -> Path:
    """The headerless card (load position, no units), positions scaled."""
    rows = []
    for line in (FORMATS / "crank_headerless.txt").read_text().splitlines():
        if line.startswith("#"):
            rows.append(line)
            continue
        load, pos = line.split()
        rows.append(f"{load} {float(pos) * scale_position:.6f}")
    out = tmp_path / "card.txt"
    out.write_text("\n".join(rows) + "\n")
    return out


@pytest.mark.parametrize("command", ["downhole", "fit-rods"])
def test_a_load_unit_that_puts_the_mean_load_below_the_rod_weight_is_refused(command):
    # the card in lbf read as newtons: its mean load (~2,100 "lbf") is far below the
    # buoyant weight of its own rods (7,247 lbf): the pump would push the rods up all stroke
    extra = ["--damping", "viscous:c=0.4"] if command == "downhole" else ["--model", "viscous"]
    proc = run(command, str(FORMATS / "crank_headerless.txt"), "--columns", "load,position",
               "--load-unit", "N", "--rods", str(RODS), *extra)
    assert_refused(proc, "crank_headerless.txt", "buoyant", str(RODS.name), "load unit")
    ok = run(command, str(FORMATS / "crank_headerless.txt"), "--columns", "load,position",
             "--rods", str(RODS), *extra)
    assert ok.returncode == 0, ok.stderr


@pytest.mark.parametrize(("scale", "unit", "needle"), [
    (1.0, "m", "(3,937 in)"),     # inches read as metres: a 100 m stroke
    (25.4, None, "2,540 in"),     # millimetres with no unit: assumed in
])
def test_a_stroke_no_pumping_unit_makes_is_refused(tmp_path, scale, unit, needle):
    card = headerless_copy(tmp_path, scale)
    units = ["--position-unit", unit] if unit else []
    proc = run("downhole", str(card), "--columns", "load,position", *units, "--rods",
               str(RODS), "--damping", "viscous:c=0.4")
    assert_refused(proc, str(card), "stroke", needle, "position unit")


def test_a_rods_file_that_is_not_toml_names_the_file_and_line():
    proc = run("downhole", str(FORMATS / "crank_card.csv"), "--rods",
               str(FORMATS / "crank_card.csv"), "--damping", "viscous:c=0.4")
    assert_refused(proc, f"{FORMATS / 'crank_card.csv'}:4: error: not a valid TOML rods file")


@pytest.mark.parametrize("command", ["downhole", "fit-rods"])
def test_a_missing_rods_file_or_a_card_of_two_strokes_is_refused(tmp_path, command):
    extra = ["--damping", "viscous:c=0.4"] if command == "downhole" else ["--model", "viscous"]
    card = FORMATS / "crank_card.csv"
    assert_refused(run(command, str(card), "--rods", str(tmp_path / "none.toml"), *extra),
                   f"{tmp_path / 'none.toml'}: error: cannot read rods file")
    # the same stroke twice, 9.375 s apart: refused at the row where the second one starts
    lines = card.read_text().splitlines()
    head = [ln for ln in lines if not ln[:1].isdigit() and not ln.startswith("# spm")]
    rows = [ln for ln in lines if ln[:1].isdigit()]
    again = [f"{float(r.split(',')[0]) + 9.375:.6f},{r.split(',', 1)[1]}" for r in rows]
    two = tmp_path / "two.csv"
    two.write_text("\n".join(head + rows + again) + "\n")
    proc = run(command, str(two), "--rods", str(RODS), *extra)
    assert_refused(proc, f"{two}:", "2 strokes")
    line = int(proc.stderr.split(f"{two}:")[1].split(":")[0])
    assert len(head) + len(rows) < line <= len(head) + 2 * len(rows)
