"""``predict`` and ``downhole`` with ``--survey``/``--friction`` (issue 21) as a subprocess:
bad surveys and bad coefficients exit 2 naming the file and line, never a traceback."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "netlists" / "data"
CARD = ["downhole", str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
        str(DATA / "rods" / "rodstring_20seg.toml"), "--damping", "viscous:c=0.4"]
ENV = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
       "OPENBLAS_NUM_THREADS": "1"}
ENV.pop("VE_CIRCUITS_DEBUG", None)
HEAD = "MD [ft],Inc [deg],Azi [deg]\n"


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, env=ENV, timeout=120, cwd=ROOT)


def _predict_along(tmp_path, stations: str, *args: str) -> subprocess.CompletedProcess:
    """``predict ARGS --survey`` a survey file of ``stations`` (rows of MD, Inc, Azi)."""
    path = tmp_path / "survey.csv"
    path.write_text(HEAD + stations)
    return _run("predict", *args, "--survey", str(path))


@pytest.mark.parametrize("body,why,line", [
    (HEAD + "0,0,0\n3000,10,0\n2000,20,0\n5000,20,0\n", "does not increase", 4),
    (HEAD + "0,0,0\n3000,190,0\n5000,20,0\n", "inclination outside", 3),
    (HEAD + "0,0,0\n3000,nan,0\n5000,20,0\n", "finite numbers under MD, Inc, Azi", 3),
    ("", "at least two stations", None),
    ("MD,Inc,Azi\n0,0,0\n5000,0,0\n", "name and unit", 1),
    (HEAD + "0,0,0\n3000,10,0\n1e308,20,0\n", "outside 0..49,213 ft", 4),
    (HEAD + "0,0,0\n3000,10,0\n3000.0001,60,0\n5000,60,0\n", "sharper than 100 deg/100 ft", 4),
    (HEAD + "0,0,0\n300,20,0\n1500,120,0\n5000,120,0\n", "above the surface", 5),
    # an export's TVD column in metres under 'ft': the stations' own geometry says otherwise
    ("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,0,0,0\n3000,0,0,914.4\n5000,0,0,1524\n",
     "TVD column says 914.4 ft", 3),
])
def test_a_bad_survey_is_refused_at_its_line(tmp_path, body, why, line):
    path = tmp_path / "survey.csv"
    path.write_text(body)
    r = _run(*CARD, "--survey", str(path), "--friction", "0.2")
    assert r.returncode == 2, r.stderr
    assert why in r.stderr and str(path) in r.stderr
    if line is not None:
        assert f"{path}:{line}:" in r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr


def test_a_binary_survey_is_refused(tmp_path):
    path = tmp_path / "survey.csv"
    path.write_bytes(b"\x00\xff\xfe\x00PK\x03\x04" * 40)
    r = _run(*CARD, "--survey", str(path), "--friction", "0.2")
    assert r.returncode == 2 and str(path) in r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr


ANALYZE = ["analyze", str(DATA / "cards" / "rodstring_20seg.csv"), "--well",
           str(DATA / "wells" / "rodstring_20seg.toml")]


@pytest.mark.parametrize("mu", ["-0.2", "nan", "2"])
def test_a_bad_friction_coefficient_exits_2(tmp_path, mu):
    path = tmp_path / "survey.csv"
    path.write_text(HEAD + "0,0,0\n5000,0,0\n")
    for args in (CARD, ["predict", "--steps", "100"], ANALYZE):
        r = _run(*args, "--survey", str(path), f"--friction={mu}")
        assert r.returncode == 2, r.stderr
        assert "friction coefficient in 0..1" in r.stderr and "Traceback" not in r.stderr


def test_survey_without_friction_is_refused(tmp_path):
    path = tmp_path / "survey.csv"
    path.write_text(HEAD + "0,0,0\n5000,0,0\n")
    r = _run(*CARD, "--survey", str(path))
    assert r.returncode == 2 and "--survey and --friction go together" in r.stderr


def test_predict_in_a_deviated_well_states_the_method_and_the_drag(tmp_path):
    rows = [f"{md},{min(max(0.0, (md - 1000) * 0.03), 30.0):.3f},45"
            for md in range(0, 5001, 250)]
    r = _predict_along(tmp_path, "\n".join(rows) + "\n", "--segments", "4", "--steps", "300",
                       "--friction", "0.2")
    assert r.returncode in (0, 1), r.stderr
    assert "Coulomb drag mu*N at every rod node" in r.stdout
    assert "drag energy per stroke" in r.stdout and "in*lbf" in r.stdout
    # the engine line names the event engine that ran, not the valve engine's default
    assert "engine: event engine: exact stick/slip" in r.stdout, r.stdout


def test_predict_in_a_slant_hole_gives_the_deviated_hand_loads_not_the_vertical_ones(tmp_path):
    # a straight hole at 30 deg from the surface: the side loads add up to the rods'
    # buoyant weight times sin I, the weight along the hole is it times cos I, the pump's
    # TVD is L cos I; Mills' rigid-rod loads with the drag of every node slipping
    import math

    from ve_circuits.pump.predict import STEEL_DENSITY, G, example_well
    from ve_circuits.units import FT, IN, LBF

    r = _predict_along(tmp_path, "0,30,0\n5000,30,0\n", "--segments", "4", "--steps", "300",
                       "--friction", "0.25")
    assert r.returncode in (0, 1), r.stderr
    w = example_well()
    length, area = 4000 * FT, math.pi * (0.875 * IN) ** 2 / 4  # the example's bare bar
    mass = STEEL_DENSITY * area * length
    buoyant = mass * G * (1 - w.fluid_density / STEEL_DENSITY)
    incl = math.radians(30)
    fo = (w.head_pressure + w.fluid_density * G * length * math.cos(incl)
          - w.intake_pressure) * math.pi * w.plunger_diameter ** 2 / 4
    inertia = mass * (w.stroke / 2) * (2 * math.pi * w.spm / 60) ** 2
    weight, drag = buoyant * math.cos(incl), 0.25 * buoyant * math.sin(incl)
    hand = [weight + fo + inertia + drag, weight, fo, inertia, drag]
    line = next(x for x in r.stdout.splitlines() if "peak polished-rod load" in x)
    shown = [float(v) for v in re.findall(r"(\d+) (?:lbf|\+|\))", line.split("Mills")[1])]
    assert len(shown) == 5, line
    assert all(abs(s - h / LBF) <= 0.5 + 1e-9 for s, h in zip(shown, hand, strict=True)), \
        (shown, hand)
    low = next(x for x in r.stdout.splitlines() if "min polished-rod load" in x)
    assert f"Mills rigid rods {(weight - inertia - drag) / LBF:.0f} lbf" in low, low
    # the vertical forms are not this well's: not printed as its hand estimates
    assert "rod-wave term" not in line and "API RP 11L groups" not in r.stdout
    assert "vertical-well forms without drag: not given" in r.stdout


def test_a_pump_too_shallow_to_lift_is_refused_by_its_tvd_not_its_md(tmp_path):
    # straight at 80 deg: the pump at 4,000 ft MD lies 4000 cos 80 = 695 ft deep, and 500
    # psi of intake exceeds the 271 psi of fluid over it. The vertical check, fed the
    # TVD's discharge, named a tubing head of -1290 psi and 4000 ft of fluid.
    import math

    from ve_circuits.pump.predict import G, example_well
    from ve_circuits.units import FT, PSI

    r = _predict_along(tmp_path, "0,80,0\n5000,80,0\n", "--segments", "4", "--steps", "200",
                       "--friction", "0.2")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    tvd = 4000 * math.cos(math.radians(80))
    discharge = example_well().fluid_density * G * tvd * FT / PSI
    assert f"discharge pressure {discharge:.0f} psi at the pump" in r.stderr, r.stderr
    assert f"tubing head 0 psi + the fluid over the pump's {tvd:,.0f} ft TVD" in r.stderr


def test_a_vertical_survey_says_it_has_no_drag_and_no_stick_slip_engine(tmp_path):
    r = _predict_along(tmp_path, "0,0,0\n5000,0,0\n", "--segments", "4", "--steps", "200",
                       "--friction", "0.3")
    assert r.returncode in (0, 1), r.stderr
    assert "deviated well without drag" in r.stdout
    assert "no side load on any of the 5 rod nodes" in r.stdout
    assert "so no stick/slip events" in r.stdout
    # the method it did not use is not claimed, nor a count of events it did not count
    assert "stick/slip event engine" not in r.stdout
    assert "stick/slip and valve events in the last stroke" not in r.stdout


@pytest.mark.parametrize("mu", ["1e-12", "1e-320"])
def test_a_friction_below_the_engines_resolution_is_refused_not_chattered(tmp_path, mu):
    # such a drag (~1e-10 N a node) is within rounding of the rod loads: the event engine
    # said "chattering (Zeno)" after a second of work; now it is refused at once
    r = _predict_along(tmp_path, "0,0,0\n5000,10,45\n", "--steps", "100", f"--friction={mu}")
    assert r.returncode == 2, r.stderr
    assert "below 1e-06" in r.stderr and "give 0 for no friction" in r.stderr
    assert "chattering" not in r.stderr and "Traceback" not in r.stderr


def test_the_prediction_budget_holds_in_a_deviated_well_too(tmp_path):
    # plain predict refused 10^8 steps before any work; with --survey it ran until it
    # could not allocate 48 GiB
    r = _predict_along(tmp_path, "0,0,0\n5000,10,45\n", "--steps", "100000000", "--friction",
                       "0.2", "--time-limit", "20")
    assert r.returncode == 2, r.stderr
    assert "100,000,000 steps x 20 segments" in r.stderr and "budget" in r.stderr
    assert "out of memory" not in r.stderr and "Traceback" not in r.stderr


def test_the_plot_of_a_deviated_card_names_its_survey_tvd_friction_and_drag(tmp_path,
                                                                           monkeypatch,
                                                                           record_returns):
    # the figure of a deviated prediction was titled as a vertical one's
    import ve_circuits.pump.predict as predict
    from ve_circuits.cli.app import main

    seen = record_returns(monkeypatch, predict, "plot_cards")
    path = tmp_path / "slant.csv"
    path.write_text(HEAD + "0,20,0\n5000,20,0\n")
    png = tmp_path / "card.png"
    assert main(["predict", "--segments", "4", "--steps", "300", "--survey", str(path),
                 "--friction", "0.25", "--plot", str(png)]) in (0, 1)
    assert png.is_file() and png.stat().st_size > 1000
    title = seen[-1].get_title()
    assert "deviated: slant.csv" in title and "mu 0.25" in title
    assert "pump TVD 3,759 ft" in title  # 4000 cos 20
    assert "in*lbf a stroke" in title


def _survey(tmp_path, stations: str = "0,0,0\n300,20,45\n5000,20,45\n") -> Path:
    path = tmp_path / "survey.csv"
    path.write_text(HEAD + stations)
    return path


def test_analyze_in_a_deviated_well_states_the_hole_the_method_and_the_tvd(tmp_path):
    r = _run(*ANALYZE, "--survey", str(_survey(tmp_path)), "--friction", "0.2")
    assert r.returncode in (0, 1), r.stderr
    out = r.stdout
    assert "deviated     : survey" in out and "mu 0.2" in out and "ft TVD" in out
    assert "drag/stroke" in out and "in*lbf" in out and "energy balance closes" in out
    assert "finite-difference march with drag" in out  # the rod loads' source
    assert "over the TVD" in out and "Traceback" not in r.stderr


def test_analyze_takes_friction_and_survey_together_and_a_given_damping(tmp_path):
    r = _run(*ANALYZE, "--friction", "0.2")
    assert r.returncode == 2 and "--survey and --friction go together" in r.stderr
    # a well file without a damping: Gibbs' criterion is not joined to the drag march
    well = tmp_path / "well.toml"
    text = (DATA / "wells" / "rodstring_20seg.toml").read_text()
    text = text.replace('damping = "viscous:c=0.4"      # the card\'s rod friction, 0.4 1/s\n',
                        "").replace('file = "../rods/', f'file = "{DATA}/rods/')
    assert "damping" not in text
    well.write_text(text)
    r = _run("analyze", str(DATA / "cards" / "rodstring_20seg.csv"), "--well", str(well),
             "--survey", str(_survey(tmp_path)), "--friction", "0.2")
    assert r.returncode == 2, r.stderr
    assert "needs a given viscous damping" in r.stderr and "Traceback" not in r.stderr
    # a damping the march does not take
    r = _run(*ANALYZE, "--survey", str(_survey(tmp_path)), "--friction", "0.2", "--damping",
             "coulomb:f=100")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr


def test_analyze_refuses_a_bad_survey_at_its_line(tmp_path):
    path = _survey(tmp_path, "0,0,0\n3000,10,0\n2000,20,0\n5000,20,0\n")
    r = _run(*ANALYZE, "--survey", str(path), "--friction", "0.2")
    assert r.returncode == 2 and f"{path}:4:" in r.stderr and "does not increase" in r.stderr
    short = _survey(tmp_path, "0,0,0\n3000,10,0\n")
    r = _run(*ANALYZE, "--survey", str(short), "--friction", "0.2")
    assert r.returncode == 2 and "survey" in r.stderr and "Traceback" not in r.stderr


def test_analyze_a_folder_along_a_survey(tmp_path):
    import shutil

    cards = tmp_path / "cards"
    cards.mkdir()
    for name in ("a.csv", "b.csv"):
        shutil.copy(DATA / "cards" / "rodstring_20seg.csv", cards / name)
    r = _run("analyze", str(cards), "--well", str(DATA / "wells" / "rodstring_20seg.toml"),
             "--survey", str(_survey(tmp_path)), "--friction", "0.2", "--jobs", "1")
    assert r.returncode in (0, 1), r.stderr
    rows = r.stdout.strip().splitlines()
    assert len(rows) == 3 and all("refused" not in row for row in rows[1:]), r.stdout
    plain = _run("analyze", str(cards), "--well", str(DATA / "wells" / "rodstring_20seg.toml"),
                 "--jobs", "1")
    assert plain.stdout.splitlines()[1] != rows[1]  # the drag and the TVD changed the row
    import csv

    head, *body = list(csv.reader(rows))
    assert head[-3:] == ["drag_j", "pump_tvd_ft", "verdict"]
    for row in body:  # the drag a stroke and the pump's TVD (20 deg from 300 ft), filled
        assert len(row) == len(head) and float(row[-3]) > 0
        assert 3700 < float(row[-2]) < 4000
    (flat,) = list(csv.reader(plain.stdout.splitlines()[1:2]))
    assert len(flat) == len(head) and flat[-3] == flat[-2] == ""  # vertical: empty


def test_a_vertical_wells_card_read_along_a_slanted_survey_is_not_plausible(tmp_path):
    """The example card is a vertical well's: along a 20 deg hole with mu 0.2 the drag and
    the weight along the hole taken off it leave its downstroke plateau far above zero."""
    r = _run(*ANALYZE, "--survey", str(_survey(tmp_path)), "--friction", "0.2")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "NOT PLAUSIBLE: the pump card's downstroke plateau sits at" in r.stdout


def test_the_analyze_plot_of_a_deviated_card_names_its_hole(tmp_path, monkeypatch,
                                                            record_returns):
    import ve_circuits.wells.cardanalysis as cardanalysis
    from ve_circuits.cli.app import main

    seen = record_returns(monkeypatch, cardanalysis, "plot_card_analysis")
    path = tmp_path / "slant.csv"
    path.write_text(HEAD + "0,0,0\n300,3,0\n5000,3,0\n")
    png = tmp_path / "analysis.png"
    assert main([*ANALYZE[:4], "--survey", str(path), "--friction", "0.1", "--plot",
                 str(png)]) in (0, 1)
    assert png.is_file() and png.stat().st_size > 1000
    title = seen[-1].get_title()
    assert "deviated: slant.csv" in title and "mu 0.1" in title and "pump TVD" in title
    assert "pump card (finite differences with drag)" in [
        t.get_text() for t in seen[-1].get_legend().get_texts()]


def test_the_shipped_build_survey_is_its_closed_form_and_predict_runs_along_it():
    """netlists/data/wells/build_survey.csv, the example a user runs ``predict --survey``
    with: vertical to 1,000 ft, 3 deg/100 ft to 30 deg at 2,000 ft, held to 5,000 ft. By
    hand: over the build the hole is a circular arc of radius R = 100 ft / (3 deg), so TVD
    = 1,000 + R sin(I); held, each foot adds cos(30 deg). A 4,000 ft pump lies at 1,000 + R
    sin(30 deg) + 2,000 cos(30 deg) = 3,686.98 ft TVD."""
    import math

    rows = (DATA / "wells" / "build_survey.csv").read_text().splitlines()
    assert rows[1] == "MD [ft],Inc [deg],Azi [deg],TVD [ft]"
    radius = 100.0 / math.radians(3.0)
    for row in rows[2:]:
        md, inc, azi, tvd = (float(x) for x in row.split(","))
        want_inc = min(max(md - 1000.0, 0.0) * 0.03, 30.0)
        want_tvd = (md if md <= 1000 else 1000 + radius * math.sin(math.radians(want_inc))
                    if md <= 2000 else 1000 + radius / 2 + (md - 2000) * math.cos(math.pi / 6))
        assert inc == pytest.approx(want_inc, abs=0.005)
        assert tvd == pytest.approx(want_tvd, abs=0.005)
        assert azi == (45.0 if want_inc else 0.0)
    pump = 1000 + radius / 2 + 2000 * math.cos(math.pi / 6)
    r = _run("predict", "--survey", str(DATA / "wells" / "build_survey.csv"), "--friction",
             "0.2")
    assert r.returncode == 0, r.stderr
    assert f"pump TVD {pump:,.0f} ft" in r.stdout and "verdict: plausible" in r.stdout
    assert "Coulomb drag at every rod node" in r.stdout
