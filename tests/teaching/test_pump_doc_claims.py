"""docs/pump.md's hand columns and its lumping sentences, read from the page and recomputed
(docs/claims.md; the model columns and the percentages are read by test_doc_claims.py).

Mills' loads and ``N/N_o`` are worked by hand here (oilfield closed forms, steel 490 lb/ft^3
and 30.5e6 psi); the rod-wave loads against both the package's ``well_hand_estimate`` and
the hand derivation written in tests/pump/test_predict.py; the lumping list by the package's
own runs (no other route), at the 1,000 steps a stroke of ``ve-circuits predict``.
"""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LBF, IN, FT, PSI = 4.4482216152605, 0.0254, 0.3048, 6894.757293168361
G = 9.80665


def _page() -> str:
    return (ROOT / "docs" / "pump.md").read_text(encoding="utf-8")


def _number(text: str) -> float:
    return float(text.replace(",", "").replace("−", "-"))


def _rows() -> list[tuple[float, float | None, float, list[list[float]]]]:
    """spm, c (None: the default 0.4), N/N_o and the numbers of each later cell (percentages
    left out) of the typical-well table."""
    block = _page().split("| SPM | N/N_o | PPRL model / Mills / rod-wave [lbf]", 1)
    assert len(block) == 2, "docs/pump.md: the typical-well table is gone: update this test"
    lines = [ln for ln in block[1].split("\n\n", 1)[0].splitlines()[2:] if ln.startswith("| ")]
    out = []
    for line in lines:
        cells = [c.strip() for c in line.replace("*", "").strip().strip("|").split("|")]
        head = re.fullmatch(r"([\d.]+)(?:, c = ([\d.]+))?", cells[0])
        assert head, line
        values = [[_number(v) for v in re.findall(r"([\d,.]+)(?![\d,.]* %)", re.sub(
            r"\([+−-][\d.]+ %\)", "", cell))] for cell in cells[2:]]
        out.append((float(head.group(1)), float(head.group(2)) if head.group(2) else None,
                    float(cells[1]), values))
    assert len(out) == 7, out
    return out


def _mills(spm: float) -> tuple[float, float]:
    """Mills' PPRL = W_rf + F_o + W_r alpha, MPRL = W_rf - W_r alpha [lbf], by hand: 4,000 ft
    of 7/8 in bare steel bar (490 lb/ft^3) in 900 kg/m^3 fluid, 1.75 in plunger, 500 psi
    intake, 100 in harmonic stroke, alpha = (S/2) omega^2 / g."""
    area_ft2 = math.pi * (0.875 / 12) ** 2 / 4
    wr = 490 * area_ft2 * 4000
    wrf = wr * (1 - 900 / (490 * 0.45359237 / FT**3))
    fo = (900 * G * 4000 * FT - 500 * PSI) * math.pi * (1.75 * IN) ** 2 / 4 / LBF
    alpha = (50 * IN) * (2 * math.pi * spm / 60) ** 2 / G
    return wrf + fo + wr * alpha, wrf - wr * alpha


def _hand_rod_wave():
    spec = importlib.util.spec_from_file_location("predict_tests",
                                                  ROOT / "tests" / "pump" / "test_predict.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod._rod_wave_loads_field_units


def test_pump_table_hand_columns_are_the_hand_estimates():
    from ve_circuits.pump.predict import example_well, well_hand_estimate

    by_hand = _hand_rod_wave()
    checked = 0
    for spm, c, ratio, (pprl, mprl, *stroke) in _rows():
        well = example_well(spm=spm, **({"damping": c} if c is not None else {}))
        h = well_hand_estimate(well)
        # N_o = 60 a / (4 L) [SPM]: the quarter-wave rate at a = 16,300 ft/s (RP 11L)
        assert ratio == pytest.approx(spm / (60 * 16_300 / (4 * 4000)), abs=5.1e-4), spm
        assert ratio == pytest.approx(h.n_over_no, abs=6e-4), spm
        if len(pprl) == 3:  # model / Mills / rod-wave
            peak, low = _mills(spm)
            assert (pprl[1], mprl[1]) == (pytest.approx(peak, abs=1), pytest.approx(low, abs=1))
            assert (pprl[1], mprl[1]) == (pytest.approx(h.pprl / LBF, abs=1),
                                          pytest.approx(h.mprl / LBF, abs=1))
            checked += 1
        wave = (pprl[-1], mprl[-1])
        assert wave == (pytest.approx(h.wave_pprl / LBF, abs=1),
                        pytest.approx(h.wave_mprl / LBF, abs=1)), spm
        fo = (well.discharge_pressure - well.intake_pressure) * well.plunger_area / LBF
        hand = by_hand(depth_ft=4000, rod_in=0.875, stroke_in=100, spm=spm, fo_lbf=fo,
                       c=well.damping, sg=0.9)
        assert wave == (pytest.approx(hand[0], rel=3e-3), pytest.approx(hand[1], rel=3e-3))
        if stroke and len(stroke[0]) == 2:  # model / hand plunger stroke [in]
            assert stroke[0][1] == pytest.approx(h.plunger_stroke / IN, abs=0.006), spm
            checked += 1
        checked += 1
    assert checked >= 17


@pytest.mark.slow  # five predict runs, the 160-segment one ~12 CPU-s
def test_pump_peak_converges_with_the_lumping_as_listed():
    from ve_circuits.pump.predict import bar_rods, example_well, predict_card

    flat = " ".join(_page().split())
    found = re.search(r"10, 20, 40 and 80 segments give ([\d,]+) / ([\d,]+) / ([\d,]+) / "
                      r"([\d,]+) lbf, so 20 segments are within ([\d.]+) % of converged", flat)
    assert found, "docs/pump.md: the lumping sentence is gone or changed: update this test"
    *listed, within = (_number(v) for v in found.groups())
    later = re.search(r"the peak converges with the lumping to ([\d,]+), ([\d,]+), ([\d,]+), "
                      r"([\d,]+) lbf \(rod-wave estimate ([\d,]+)\)", flat)
    assert later, "docs/pump.md: the predict-speed sentence is gone or changed: update this test"
    *at_20_to_160, wave = (_number(v) for v in later.groups())
    peaks = {}
    for n in (10, 20, 40, 80, 160):
        well = example_well(rods=bar_rods(length=4000 * FT, diameter=0.875 * IN, segments=n))
        peaks[n] = predict_card(well, steps=1000).surface_load.max() / LBF
    assert listed == [pytest.approx(peaks[n], abs=1) for n in (10, 20, 40, 80)]
    assert at_20_to_160 == [pytest.approx(peaks[n], abs=1) for n in (20, 40, 80, 160)]
    assert 100 * (peaks[80] / peaks[20] - 1) == pytest.approx(within, abs=0.01)
    from ve_circuits.pump.predict import well_hand_estimate

    assert wave == pytest.approx(well_hand_estimate(example_well()).wave_pprl / LBF, abs=1)


def test_pump_deviated_example_is_the_run_it_quotes():
    """docs/pump.md's deviated example, read from the page: the shipped survey's pump TVD
    by hand (the arc's closed form: 1,000 + R sin 30 deg + 2,000 cos 30 deg, R = 100 ft /
    3 deg), and the side load, drag and loads of ``predict_deviated`` along it (the
    command's defaults: the example well, 20 segments, 2,000 steps)."""
    from ve_circuits.pump.deviated import predict_deviated
    from ve_circuits.pump.predict import example_well
    from ve_circuits.wells.survey import read_survey

    text = " ".join(_page().split())
    tvd = re.search(r"4,000 ft pump lies at ([\d,]+) ft TVD", text)
    said = re.search(r"side loads \(([\d,]+) lbf at most, at ([\d,]+) ft MD in the build\), "
                     r"([\d,]+) J of drag a stroke and a peak load of ([\d,]+) lbf against "
                     r"([\d,]+) lbf by hand", text)
    assert tvd and said, "docs/pump.md: the deviated example's sentence changed: update this test"
    radius = 100.0 / math.radians(3.0)
    assert _number(tvd.group(1)) == round(1000 + radius / 2 + 2000 * math.cos(math.pi / 6))
    survey = read_survey(ROOT / "netlists" / "data" / "wells" / "build_survey.csv")
    dev = predict_deviated(example_well(), survey, friction=0.2)
    at = int(dev.side_load.argmax())
    assert _number(said.group(1)) == round(dev.side_load[at] / LBF)
    assert _number(said.group(2)) == round(dev.depths[at] / FT)
    assert _number(said.group(3)) == round(dev.drag_energy)
    assert _number(said.group(4)) == round(dev.card.surface_load.max() / LBF)
    assert _number(said.group(5)) == round(dev.hand.pprl / LBF)
    assert round(dev.tvd / FT) == _number(tvd.group(1))
