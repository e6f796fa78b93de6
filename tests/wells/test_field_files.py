"""Field files as a new user runs them: JSON exports with extra keys and nested metadata,
MAT cards with digitiser jitter and repeated positions, cards with no SPM, folders.
And the rod data they name: API weights with couplings, grades, sinker bars."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.wells.cards import CardError, parse_json_card, read_card
from ve_circuits.wells.rodstring import RodsError, rod_string

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "netlists" / "data"
FIELD = DATA / "cards" / "field"
IN, FT, LBF, G = 0.0254, 0.3048, 4.4482216152605, 9.80665
LB_FT = LBF / FT


def main(*args: str):
    from ve_circuits.cli.app import main as cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli(list(args))
    return code, out.getvalue(), err.getvalue()


# -- rod data ---------------------------------------------------------------------


@pytest.mark.parametrize(("size", "inches", "lb_ft"), [
    ("5/8", 0.625, 1.135), ("3/4", 0.75, 1.634), ("7/8", 0.875, 2.224), ("1", 1.0, 2.904),
    ("1 1/8", 1.125, 3.676), ("1 1/4", 1.25, 4.538)])
def test_api_sizes_weigh_the_api_figure_with_couplings(size, inches, lb_ft):
    rods = rod_string([(size, 1000)], units="oilfield", fluid_sg=0.0)
    sec = rods.sections[0]
    assert rods.weight_in_air == pytest.approx(1000 * lb_ft * LBF, rel=1e-12)
    # the wave speed: sqrt(E A / m'), m' = w / g; E = 30.5e6 psi
    area = math.pi * (inches * IN) ** 2 / 4
    speed = math.sqrt(30.5e6 * 6894.757293168361 * area / (lb_ft * LB_FT / G))
    assert sec.wave_speed == pytest.approx(speed, rel=1e-12)
    assert 16200 * FT < sec.wave_speed < 16400 * FT  # the field's ~16,300 ft/s
    bare = rod_string([(size, 1000)], units="oilfield", fluid_sg=0.0, bare_steel=True)
    assert bare.sections[0].wave_speed / FT == pytest.approx(16982, abs=1)


def test_buoyancy_is_that_of_the_steel_and_weight_per_ft_overrides():
    # API RP 11L: W_rf = W_r (1 - 62.4 G / 490) with the weight incl. couplings
    rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    wr = 4000 * 2.224 * LBF
    rho_steel = 490 * 0.45359237 / FT**3
    assert rods.buoyant_weight == pytest.approx(wr * (1 - 999.0 / rho_steel), rel=1e-12)
    given = rod_string([{"size": "7/8", "length": 4000, "weight_per_ft": 2.3}],
                       units="oilfield", fluid_sg=0.0)
    assert given.weight_in_air == pytest.approx(4000 * 2.3 * LBF, rel=1e-12)
    assert "2.3 lb/ft given" in given.sections[0].weight_source


def test_grades_and_sinker_bars():
    rods = rod_string([{"size": "7/8", "length": 3000, "grade": "kd"},
                       {"size": "1 1/2", "length": 200, "sinker": True}],
                      units="oilfield", fluid_sg=1.0)
    assert rods.sections[0].grade == "KD"
    # a sinker bar weighs its steel: 490 lb/ft^3 x pi/4 (1.5 in)^2 = 6.013 lb/ft
    w = 490 * math.pi / 4 * 1.5**2 / 144
    assert rods.sections[1].weight_per_length / LB_FT == pytest.approx(w, rel=1e-9)
    with pytest.raises(RodsError, match="unknown rod grade"):
        rod_string([{"size": "7/8", "length": 3000, "grade": "Z"}], units="oilfield",
                   fluid_sg=1.0)


def test_the_grade_sets_the_tensile_bound():
    from ve_circuits.wells.plausibility import check_card

    rods = rod_string([{"size": "3/4", "length": 2000, "grade": "K"}], units="oilfield",
                      fluid_sg=1.0)
    t = np.arange(100) / 100 * 8.0
    x = 0.7 * (1 - np.cos(2 * np.pi * t / 8.0))
    area = math.pi * (0.75 * IN) ** 2 / 4
    peak = 90e3 * 6894.757293168361 * area  # 90 ksi: above K's 85 ksi, below HS's 140
    load = np.where(t < 4, peak, rods.buoyant_weight)
    v = check_card(surface_position=x, surface_load=load, pump_position=x,
                   pump_load=np.where(t < 4, 1000.0, 0.0), pump_work=1.0, surface_work=1.0,
                   period=8.0, rods=rods)
    f = next(f for f in v.findings if f.rule == "tensile-strength")
    assert not f.passed and "grade K" in f.words


# -- JSON exports -------------------------------------------------------------------


def test_a_field_export_is_read_with_its_metadata_and_its_extra_keys_listed():
    card = read_card(FIELD / "well_12a.json")
    meta = card.metadata
    assert card.spm == pytest.approx(6.4) and card.position_unit == "in"
    assert meta.values["pump_depth"] == pytest.approx(4000 * FT)
    assert meta.values["plunger_diameter"] == pytest.approx(1.75 * IN)
    assert meta.origin["pump_depth"] == "Pump.PumpDepth"
    assert meta.rods[0]["grade"] == "D" and meta.rods[0]["weight_per_ft"] == 2.046
    note = next(n for n in card.notes if n.startswith("keys not read"))
    for extra in ("CalculationParameters", "Buckling", "SurfaceUnit", "DownholeCard"):
        assert extra in note


def test_an_unknown_key_is_a_note_never_a_refusal():
    raw = parse_json_card(json.dumps({"position": [0, 1, 2], "load": [1, 2, 3],
                                      "Vendor": {"x": 1}}))
    assert any("Vendor" in n for n in raw.notes)


def test_si_export_gives_the_same_card_as_the_oilfield_one():
    a, b = read_card(FIELD / "well_12a.json"), read_card(FIELD / "well_12a_si.json")
    assert b.position_unit == "m" and b.load_unit == "N"
    assert np.allclose(a.position, b.position, atol=1e-5)
    assert np.allclose(a.load, b.load, rtol=1e-6, atol=0.05)
    assert b.metadata.values["pump_depth"] == pytest.approx(1219.2)


def test_downhole_takes_rods_pump_and_spm_from_the_export_and_says_so():
    code, out, err = main("downhole", str(FIELD / "well_12a.json"), "--damping",
                          "viscous:c=0.4")
    assert code == 0, err
    assert "rods from the card file (RodString): 7/8 in steel grade D" in err
    assert "6.4 SPM from the card file (SPM)" in err
    assert "plunger 1.75 in from the card file (Pump.PlungerDiameter)" in err
    assert "on a 1.75 in plunger" in out  # the fluid-load bound used it


# -- MAT jitter, no SPM ---------------------------------------------------------------


def _position_card(jitter: float, repeats: int):
    """A harmonic 54 in card sampled by position (no time): jitter as a fraction of the
    stroke turning the position back on a leg, and ``repeats`` repeated positions at the
    bottom and the top."""
    n = 200
    ph = np.arange(n) / n
    x = 27 * (1 - np.cos(2 * np.pi * ph))
    f = 8000 + 3000 * np.sin(2 * np.pi * ph) ** 2 * (ph < 0.5) + 500 * np.sin(2 * np.pi * ph)
    x[10] = x[9] - jitter * 54  # turns back on the rising leg
    x[n // 2 + 1: n // 2 + 1 + repeats] = x[n // 2]  # the top repeated
    return x, f


def test_mat_card_with_digitiser_jitter_and_repeats_is_read(tmp_path):
    import scipy.io

    x, f = _position_card(jitter=2.4e-5, repeats=3)  # 0.0013 in of 54 in
    path = tmp_path / "card.mat"
    scipy.io.savemat(path, {"X": x, "F": f, "spm": 7.0})
    card = read_card(path, position_unit="in", load_unit="lbf")
    assert card.period == pytest.approx(60 / 7.0)
    assert np.all(np.diff(card.t) > 0)
    assert any("jitter" in a for a in card.assumptions)


def test_jitter_beyond_a_tenth_of_a_percent_is_refused(tmp_path):
    import scipy.io

    x, f = _position_card(jitter=0.005, repeats=0)
    path = tmp_path / "card.mat"
    scipy.io.savemat(path, {"X": x, "F": f, "spm": 7.0})
    with pytest.raises(CardError, match="turns back"):
        read_card(path, position_unit="in", load_unit="lbf")


def test_no_time_and_no_spm_is_an_error_unless_spm_is_given(tmp_path):
    x, f = _position_card(jitter=0.0, repeats=0)
    path = tmp_path / "card.csv"
    path.write_text("# units: position=in, load=lbf\nposition,load\n"
                    + "".join(f"{a:.5f},{b:.2f}\n" for a, b in zip(x, f, strict=True)))
    with pytest.raises(CardError, match="no strokes per minute"):
        read_card(path)
    assert read_card(path, spm=5.0).period == pytest.approx(12.0)


# -- folders ---------------------------------------------------------------------------


def test_downhole_on_a_folder_one_row_per_card(tmp_path):
    folder = tmp_path / "cards"
    folder.mkdir()
    for name in ("well_12a.json", "well_12a_si.json"):
        (folder / name).write_bytes((FIELD / name).read_bytes())
    (folder / "broken.json").write_text("{not json")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "downhole", str(folder),
                           "--damping", "viscous:c=0.4", "--jobs", "2"], capture_output=True,
                          text=True, timeout=180, env=env)
    rows = proc.stdout.strip().splitlines()
    assert rows[0].startswith("card\tSPM") and len(rows) == 4
    assert rows[1].startswith("broken.json\trefused")
    assert rows[2].endswith("plausible") and rows[3].endswith("plausible")
    assert "downhole: 3 cards in " in proc.stderr and "\r" not in proc.stderr  # (a pipe)
    assert proc.returncode == 2  # the worst card: refused


def test_the_api_table_in_the_docs_is_the_package_s():
    """docs/wells.md's rod table: the API weight, the bare bar at 490 lb/ft^3 by hand, and
    the wave speed sqrt(E A g / w) by hand (g in ft/s^2)."""
    from ve_circuits.wells.roddata import API_RODS

    text = (ROOT / "docs" / "wells.md").read_text()
    rows = [line.split("|")[1:5] for line in text.splitlines()
            if line.startswith("| ") and line.split("|")[1].strip() in API_RODS]
    assert [r[0].strip() for r in rows] == list(API_RODS)
    for size, with_couplings, bare, speed in rows:
        rod = API_RODS[size.strip()]
        d = rod.diameter / IN
        assert float(with_couplings) == pytest.approx(rod.weight_per_length / LB_FT, abs=5e-4)
        assert float(bare) == pytest.approx(490 * math.pi / 4 * d**2 / 144, abs=5e-4)
        hand = math.sqrt(30.5e6 * math.pi / 4 * d**2 * (G / FT) / float(with_couplings))
        assert float(speed.replace(",", "")) == pytest.approx(hand, abs=0.5)


def test_fit_rods_on_a_folder_takes_the_rods_from_each_export(tmp_path):
    folder = tmp_path / "cards"
    folder.mkdir()
    (folder / "well_12a.json").write_bytes((FIELD / "well_12a.json").read_bytes())
    code, out, err = main("fit-rods", str(folder), "--model", "viscous", "--harmonics", "8",
                          "--jobs", "1")
    rows = out.strip().splitlines()
    assert rows[0].startswith("card\tSPM") and rows[1].startswith("well_12a.json\t6.4\t")
    assert "viscous c=" in rows[1] and rows[1].endswith("plausible")
    assert "fit-rods: 1 card in " in err and "\r" not in err and code == 0  # (a pipe)


def test_rods_that_do_not_reach_the_card_files_pump_are_said(cli):
    """The field card's pump is at 4,000 ft; taper_86.toml's rods reach 4,500 ft. The card
    is solved on the rods and the fluid column taken at the pump: the disagreement is
    said (it was not); the card's own 4,000 ft rods say nothing of it."""
    card = str(FIELD / "well_12a.json")
    r = cli("downhole", card, "--rods", str(DATA / "rods" / "taper_86.toml"),
            "--damping", "viscous:c=0.4")
    assert r.returncode == 0, r.stderr
    assert "the rods reach 4,500 ft but the pump is at 4,000 ft (the card file)" in r.stderr
    r = cli("downhole", card, "--damping", "viscous:c=0.4")
    assert r.returncode == 0 and "the rods reach" not in r.stderr, r.stderr
