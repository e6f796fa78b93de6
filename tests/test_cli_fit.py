"""The ``fit`` subcommand: report, JSON, plot, a folder of cards, bad input."""

from __future__ import annotations

import csv
import io
import json
import shutil
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from ve_circuits.cli.app import main

ROOT = Path(__file__).resolve().parent.parent
KELVIN = str(ROOT / "netlists" / "kelvin.net")
MAXWELL = str(ROOT / "netlists" / "maxwell.net")
CARDS = ROOT / "netlists" / "data" / "cards"


def run(*argv: str) -> tuple[int, str, str]:
    """Run the real entry point ``ve_circuits.cli.app.main``; returns (code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def test_json_for_the_done_when_command():
    code, out, _ = run("fit", KELVIN, "--card", str(CARDS / "rodstring_20seg.csv"),
                       "--fit", "m,c0,k0", "--scale", "--json")
    assert code == 0
    obj = json.loads(out)
    assert set(obj["parameters"]) >= {"m", "c0", "k0", "scale", "x0"}
    m = obj["parameters"]["m"]
    assert {"value", "stderr", "ci_low", "ci_high"} <= set(m)
    assert m["ci_low"] < m["value"] < m["ci_high"]
    assert obj["correlation"]["names"] == ["m", "c0", "k0", "scale", "x0"]
    assert 0 < obj["nrmse"] < 0.03 and obj["r2"] > 0.99
    assert isinstance(obj["identifiable"], bool) and obj["verdict"]
    assert obj["iterations"] > 0 and obj["seconds"] > 0


def test_text_report_and_plot(tmp_path):
    png = tmp_path / "fit.png"
    code, out, err = run("fit", KELVIN, "--card", str(CARDS / "kelvin_known.csv"),
                         "--fit", "m,c0,k0", "--scale", "--plot", str(png))
    assert code == 0, err
    assert "identifiable: yes" in out and "NRMSE" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run("fit", KELVIN, "--card", str(CARDS / "kelvin_known.csv"),
                       "--fit", "m,c0,k0", "--scale", "--plot", str(png))
    assert code == 2 and "exists" in err


def test_non_identifiable_set_is_reported():
    code, out, _ = run("fit", KELVIN, "--card", str(CARDS / "kelvin_known.csv"),
                       "--fit", "m,k,c0,k0", "--scale", "--start", "m=0.5", "--start", "c0=2",
                       "--start", "k0=3", "--json")
    assert code == 0
    obj = json.loads(out)
    assert obj["identifiable"] is False
    assert "scale" in obj["verdict"] and obj["parameters"]["k"]["stderr"] is None


def test_compare_models(tmp_path):
    code, out, _ = run("fit", KELVIN, "--card", str(CARDS / "kelvin_known.csv"),
                       "--fit", "m,c0,k0", "--scale", "--compare", MAXWELL)
    assert code == 0
    assert "AICc" in out and "fit this card equally" in out


def test_folder_of_cards_in_parallel(tmp_path):
    folder = tmp_path / "cards"
    folder.mkdir()
    for name in ("kelvin_known.csv", "rodstring_20seg.csv"):
        shutil.copy(CARDS / name, folder / name)
    (folder / "broken.csv").write_text("# units: position=in, load=lbf\nt,position,load\n"
                                       "0,1,2\n")
    table = tmp_path / "table.csv"
    code, _, err = run("fit", KELVIN, "--card", str(folder), "--fit", "m,c0,k0", "--scale",
                       "--table", str(table), "--jobs", "2")
    assert code == 2  # one card is bad; its row says why
    rows = list(csv.DictReader(io.StringIO(table.read_text())))
    assert [Path(r["card"]).name for r in rows] == ["broken.csv", "kelvin_known.csv",
                                                     "rodstring_20seg.csv"]
    assert "1 samples" in rows[0]["error"] and "broken.csv:3" in rows[0]["error"]
    assert float(rows[1]["m"]) == pytest.approx(0.5, rel=0.05)
    assert "fitted 2 of 3 cards with 2 workers" in err
    code, _, err = run("fit", KELVIN, "--card", str(folder), "--fit", "m", "--table",
                       str(table))
    assert code == 2 and "exists" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--fit", "mass"], "no parameter 'mass'"),
        (["--fit", "m", "--bounds", "m=1"], "expected NAME=LOW:HIGH"),
        (["--fit", "W0"], "only sets a source value"),
    ],
)
def test_bad_arguments_exit_2(argv, message):
    code, _, err = run("fit", KELVIN, "--card", str(CARDS / "kelvin_known.csv"), *argv)
    assert code == 2 and message in err


def test_bad_card_exit_2_naming_file_and_row(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("# units: position=in, load=lbf\nt,position,load\n" +
                   "".join(f"{k},{k % 7},{9000 + k}\n" for k in range(10)) + "3,1,2\n" +
                   "".join(f"{k},{k % 7},{9000 + k}\n" for k in range(11, 20)))
    code, _, err = run("fit", KELVIN, "--card", str(bad), "--fit", "m")
    assert code == 2
    assert f"{bad}:13: error: time 3 does not increase" in err
