"""docs/unit.md's `design` sweep caption, read from the page and checked against the sweep
it describes (docs/claims.md).  The sweep is the package's own run (no other route gives
108 predicted cards), on the example well the page names, with the options of its heading;
the counts are checked by hand from the options too (9 speeds x 4 strokes x 3 plungers; the
strokes above the unit's 86 in are refused unrun)."""

from __future__ import annotations

import contextlib
import csv
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # 108 settings, 54 predicted cards: ~24 CPU-seconds
def test_design_caption_is_the_sweep(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.cli import main

    flat = " ".join((ROOT / "docs" / "unit.md").read_text(encoding="utf-8").split())
    heading = re.search(r"## `ve-circuits design WELL\.toml --spm (\d+):(\d+) --stroke ([\d,]+) "
                        r"--plunger ([\d.,]+)`", flat)
    caption = re.search(
        r"\*The example well's sweep \((\d+) settings, (\d+) run, (\d+) feasible\): .*?The "
        r"([\d.]+) in pump at (\d+) in is gearbox-bound above (\d+) SPM; the most production "
        r"within every limit is the ([\d.]+) in pump on the (\d+) in stroke at (\d+) SPM, "
        r"(\d+) bbl/d \(gearbox (\d+) %\)\.\*", flat)
    assert heading and caption, "docs/unit.md: the design heading or caption changed: update"
    lo, hi, strokes, plungers = heading.groups()
    settings, run, feasible = (int(v) for v in caption.groups()[:3])
    speeds = range(int(lo), int(hi) + 1)
    strokes = [float(s) for s in strokes.split(",")]
    plungers = [float(p) for p in plungers.split(",")]
    assert settings == len(speeds) * len(strokes) * len(plungers)
    assert run == len(speeds) * sum(s <= 86 for s in strokes) * len(plungers)

    out = tmp_path / "sweep.csv"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(["design", str(ROOT / "netlists" / "data" / "wells" / "example_unit.toml"),
                     "--spm", f"{lo}:{hi}", "--stroke", heading.group(3),
                     "--plunger", heading.group(4), "--csv", str(out)])
    assert code == 0
    rows = list(csv.DictReader(out.read_text(encoding="utf-8").splitlines()))
    assert len(rows) == settings
    ran = [r for r in rows if r["production_bbl_d"] not in ("", "-", "nan")]
    assert len(ran) == run
    ok = [r for r in rows if r["feasible"] == "yes"]
    assert len(ok) == feasible

    bound_pump, bound_stroke, above = float(caption[4]), float(caption[5]), int(caption[6])
    for r in rows:
        if float(r["plunger_in"]) == bound_pump and float(r["stroke_in"]) == bound_stroke:
            over = float(r["gearbox_pct"]) > 100
            assert over == (float(r["spm"]) > above), r
            assert r["feasible"] == ("no" if over else "yes"), r
    best = max(ok, key=lambda r: float(r["production_bbl_d"]))
    assert (float(best["plunger_in"]), float(best["stroke_in"]), float(best["spm"])) == (
        float(caption[7]), float(caption[8]), float(caption[9]))
    assert round(float(best["production_bbl_d"])) == int(caption[10])
    assert round(float(best["gearbox_pct"])) == int(caption[11])
