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

import csv
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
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
#: plunger travel while the load transfers (fluid compressibility 1.3e5 N/m) [in]
TRANSFER = FLUID * LBF / 1.3e5 / IN
SURFACE_STROKE = 100.0                          # 2 x the 50 in crank [in]
SPM = 6.4
TO_SI = {"in": IN, "mm": 1e-3, "m": 1.0, "lbf": LBF, "kgf": KGF, "daN": 10.0}

#: every example format, with the options its docs say it needs
CARDS = {
    "csv": ("crank_card.csv", []),
    "semicolon": ("crank_card_semicolon.csv", []),
    "whitespace": ("crank_card_whitespace.txt", []),
    "json": ("crank_card.json", []),
    "mat": ("crank_card.mat", []),
    "by-position": ("crank_by_position.csv", ["--kinematics", "crank:50,0.3"]),
    "headerless": ("crank_headerless.txt", ["--columns", "load,position",
                                            "--kinematics", "crank:50,0.3"]),
}


def run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def main(*args: str) -> subprocess.CompletedProcess:
    """The command in this process (the refusals: cheaper than a process each; the
    processes above show the same exit status and stderr)."""
    import contextlib
    import io

    from ve_circuits.cli.app import main as cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli(list(args))
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def assert_refused(proc: subprocess.CompletedProcess, *needles: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    for needle in needles:
        assert needle in proc.stderr, proc.stderr


def _two_strokes(path: Path) -> tuple[Path, int]:
    """crank_card.csv with its stroke twice, 9.375 s apart (no spm); the first row of the
    second stroke's line number."""
    lines = (FORMATS / "crank_card.csv").read_text().splitlines()
    head = [ln for ln in lines if not ln[:1].isdigit() and not ln.startswith("# spm")]
    rows = [ln for ln in lines if ln[:1].isdigit()]
    again = [f"{float(r.split(',')[0]) + 9.375:.6f},{r.split(',', 1)[1]}" for r in rows]
    path.write_text("\n".join(head + rows + again) + "\n")
    return path, len(head) + len(rows) + 1


def _jobs(out: Path) -> dict[tuple[str, str], tuple[str, ...]]:
    jobs: dict[tuple[str, str], tuple[str, ...]] = {}
    rods = ("--rods", str(RODS))
    for key, (name, options) in CARDS.items():
        card = str(FORMATS / name)
        jobs[key, "downhole"] = ("downhole", card, *rods, "--damping", "viscous:c=0.4",
                                 *options, "--csv", str(out / f"{key}.csv"),
                                 "--plot", str(out / f"{key}.png"))
        jobs[key, "fit-rods"] = ("fit-rods", card, *rods, "--model", "viscous", *options,
                                 "--plot", str(out / f"{key}-fit.png"))
    two, _ = _two_strokes(out / "two.csv")
    jobs["two strokes", "downhole"] = ("downhole", str(two), *rods, "--damping", "viscous:c=0.4")
    jobs["two strokes", "fit-rods"] = ("fit-rods", str(two), *rods, "--model", "viscous")
    return jobs


#: the fits of the cards that hold the same time samples as crank_card.csv (semicolon,
#: JSON, MAT) and the by-position card (the headerless one's samples) run in this
#: process: their reading is the downhole processes' too, and fit-rods' own process
#: behaviour is shown on the other three
INLINE = frozenset((k, "fit-rods") for k in ("semicolon", "json", "mat", "by-position"))


class _Trial:
    """The jobs of :func:`_jobs`, each run the first time a test asks for it and kept for
    the module: a run of the slow tests needs only the downhole cards, the README's test
    command only the fits, the headerless card's downhole run and the two-stroke refusals;
    a job no test asks for is not run (all 16 ran for both, on each worker that ran a test
    of the file)."""

    def __init__(self, out: Path):
        self.out = out
        self.jobs = _jobs(out)
        self.done: dict[tuple[str, str], subprocess.CompletedProcess] = {}

    def __getitem__(self, key: tuple[str, str]) -> subprocess.CompletedProcess:
        if key not in self.done:
            self.done[key] = (main if key in INLINE else run)(*self.jobs[key])
        return self.done[key]


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    """Each format through downhole (--csv, --plot) and fit-rods, and the card of two
    strokes, as processes (run when a test first asks for one)."""
    out = tmp_path_factory.mktemp("trial")
    return out, _Trial(out)


def _pump_card(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Pump position [in] and load [lbf] from a downhole --csv file, by its stated units."""
    text = path.read_text()
    units = dict(re.findall(r"(position|load)=(\w+)", text.splitlines()[1]))
    rows = list(csv.DictReader(ln for ln in text.splitlines() if not ln.startswith("#")))
    x = np.array([float(r["pump_position"]) for r in rows]) * TO_SI[units["position"]] / IN
    f = np.array([float(r["pump_load"]) for r in rows]) * TO_SI[units["load"]] / LBF
    return x, f


@pytest.mark.parametrize("key", list(CARDS))
@pytest.mark.slow
def test_every_format_gets_a_physical_downhole_card(trial, key):
    out, done = trial
    proc = done[key, "downhole"]
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    # the period is the simulation's, whether from spm, the time column or the kinematics
    assert f"({SPM:g} SPM," in proc.stdout
    # the buoyant rod weight taken off: rho_s g A L (1 - sg rho_w / rho_s), in the card's unit
    found = re.search(r"buoyant ([\d,.]+) (\w+) taken off", proc.stdout)
    weight = float(found.group(1).replace(",", "")) * TO_SI[found.group(2)] / LBF
    assert weight == pytest.approx(BUOYANT, rel=1e-3)
    assert (out / f"{key}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    x, f = _pump_card(out / f"{key}.csv")
    # a full pump: the upper plateau less the lower is plunger area x fluid gradient x depth
    upper = np.median(f[f > f.min() + 0.5 * np.ptp(f)])
    lower = np.median(f[f <= f.min() + 0.5 * np.ptp(f)])
    assert upper - lower == pytest.approx(FLUID, rel=0.02)
    assert abs(lower) < 0.03 * FLUID
    # roughly rectangular: most of the stroke sits on one plateau or the other
    on = (np.abs(f - upper) < 0.1 * FLUID) | (np.abs(f - lower) < 0.1 * FLUID)
    assert on.mean() > 0.8
    # gross pump stroke: the polished-rod stroke less the stretch under the fluid load
    # F L / (A E), give or take the overtravel of a slow (6.4 SPM) stroke
    stretch = FLUID * LBF * LENGTH / (AREA_ROD * 2.05e11) / IN
    assert SURFACE_STROKE - stretch - 2 < np.ptp(x) < SURFACE_STROKE - stretch + 5
    # its area is a parallelogram's: Fo x (gross stroke - the travel of the load transfers)
    area = 0.5 * abs(np.dot(x, np.roll(f, -1)) - np.dot(f, np.roll(x, -1)))
    assert area == pytest.approx(FLUID * (np.ptp(x) - TRANSFER), rel=0.03)


@pytest.mark.parametrize("key", list(CARDS))
def test_every_format_gets_a_physical_damping_fit(trial, key):
    out, done = trial
    proc = done[key, "fit-rods"]
    assert proc.returncode == 0, proc.stderr
    assert (out / f"{key}-fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the fitted fluid load, in the card's unit, against plunger area x gradient x depth
    found = re.search(r"Fo .*?= ([\d,.]+) (\w+) \[", proc.stdout)
    fo = float(found.group(1).replace(",", "")) * TO_SI[found.group(2)] / LBF
    assert fo == pytest.approx(FLUID, rel=0.06)
    # the damping: the simulation's 0.4 1/s within a factor 2 (the fit's pump model is not
    # the simulation's pump, and docs/wells.md says how far that moves it)
    c = float(re.search(r"viscous c=([\d.]+) 1/s", proc.stdout).group(1))
    assert 0.2 < c < 0.8
    assert "pump-shape sensitivity" in proc.stdout
    # the load transfers in the stroke's own time: near the crank's bottom (t = 0 = T) and
    # top (T/2), give or take the wave travel time down 4000 ft (0.24 s) and the stretch
    period = 60 / SPM
    rise = float(re.search(r"starts to rise at t = ([\d.]+) s", proc.stdout).group(1))
    fall = float(re.search(r"starts to fall at t = ([\d.]+) s", proc.stdout).group(1))
    assert 0 <= rise < period and 0 <= fall < period
    assert min(rise, period - rise) < 0.6
    assert abs(fall - period / 2) < 0.6


HEADERLESS = (str(FORMATS / "crank_headerless.txt"), "--columns", "load,position")
EXTRA = {"downhole": ("--damping", "viscous:c=0.4"), "fit-rods": ("--model", "viscous")}


@pytest.mark.parametrize("command", ["downhole", "fit-rods"])
def test_a_load_unit_that_puts_the_mean_load_below_the_rod_weight_is_refused(trial, command):
    # the card in lbf read as newtons: its mean load (~2,100 "lbf") is far below the
    # buoyant weight of its own rods (7,247 lbf): the pump would push the rods up
    proc = main(command, *HEADERLESS, "--load-unit", "N", "--rods", str(RODS), *EXTRA[command])
    assert_refused(proc, "crank_headerless.txt", "buoyant", RODS.name, "load unit")
    _, done = trial
    assert done["headerless", command].returncode == 0   # the same card in its own unit


def test_a_stroke_no_pumping_unit_makes_is_refused(tmp_path):
    # inches read as metres: a 100 m stroke
    proc = main("downhole", *HEADERLESS, "--position-unit", "m", "--rods", str(RODS),
                *EXTRA["downhole"])
    assert_refused(proc, "stroke", "m (3,937 in)", "position unit")
    # millimetres in a file without units, assumed inches
    mm = tmp_path / "mm.txt"
    mm.write_text("".join(
        ln + "\n" if ln.startswith("#") else
        f"{ln.split()[0]} {float(ln.split()[1]) * 25.4:.4f}\n"
        for ln in (FORMATS / "crank_headerless.txt").read_text().splitlines()))
    proc = main("fit-rods", str(mm), "--columns", "load,position", "--rods", str(RODS))
    assert_refused(proc, str(mm), "stroke is 2,540 in: not", "position unit")


def test_a_rods_file_that_is_not_toml_names_the_file_and_line():
    card = str(FORMATS / "crank_card.csv")
    assert_refused(main("downhole", card, "--rods", card, *EXTRA["downhole"]),
                   f"{card}:4: error: not a valid TOML rods file")


@pytest.mark.parametrize("command", ["downhole", "fit-rods"])
def test_a_missing_rods_file_or_a_card_of_two_strokes_is_refused(trial, tmp_path, command):
    missing = tmp_path / "none.toml"
    assert_refused(main(command, str(FORMATS / "crank_card.csv"), "--rods", str(missing),
                        *EXTRA[command]), f"{missing}: error: cannot read rods file")
    # as a process: refused at the row where the second stroke rises to the top again
    out, done = trial
    _, second = _two_strokes(tmp_path / "two.csv")
    proc = done["two strokes", command]
    assert_refused(proc, f"{out / 'two.csv'}:", "2 strokes")
    line = int(proc.stderr.split("two.csv:")[1].split(":")[0])
    assert second < line < second + 282


def test_the_fit_figure_holds_the_fitted_cards():
    """fit-rods --plot draws these: the fitted surface load follows the measured one and
    the fitted pump load is the trapezoid, 0 to Fo (against the fluid load computed here)."""
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.rodfit import fit_rod_damping, plot_rodfit
    from ve_circuits.wells.rodstring import read_rods

    card = read_card(FORMATS / "crank_card_semicolon.csv")
    fit = fit_rod_damping(card, read_rods(RODS), model="viscous")
    load = fit.load / LBF
    misfit = fit.model_load / LBF - load
    assert np.max(np.abs(misfit)) < 0.15 * np.ptp(load)
    # the NRMSE the report prints is the RMS misfit over the stroke the figure shows
    # (it was the RMS of the 61 residual values: 0.00425 for a 0.033 misfit)
    assert fit.nrmse == pytest.approx(np.sqrt(np.mean(misfit[:-1] ** 2)) / np.ptp(load),
                                      rel=1e-9)
    assert 0.01 < fit.nrmse < 0.06
    assert np.min(fit.pump_model) == pytest.approx(0.0, abs=0.02 * FLUID * LBF)  # K harmonics
    assert np.max(fit.pump_model) / LBF == pytest.approx(FLUID, rel=0.06)
    assert np.ptp(fit.downhole.pump_position) / IN == pytest.approx(92, abs=3)
    ax = plot_rodfit(fit)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("position [mm]", "load [kgf]")
    assert len(ax.lines) == 5   # four cards and the zero line
    matplotlib.pyplot.close(ax.figure)


def test_the_production_criterion_finds_the_simulations_friction():
    # the simulated plunger's displacement: area x its stroke with the standing valve open
    # (the pump stroke less the load transfer's travel) x 6.4 SPM, in bbl/d as docs/wells.md
    bbl_d = AREA_PLUNGER / IN**2 * 87.1 * IN**3 * SPM * 1440 / 0.158987294928
    assert bbl_d == pytest.approx(199, abs=0.5)
    proc = main("downhole", str(FORMATS / "crank_card.json"), "--rods", str(RODS),
                "--production", "199")
    assert proc.returncode == 0, proc.stderr
    c = float(re.search(r"viscous c=([\d.]+) 1/s \(found", proc.stdout).group(1))
    assert c == pytest.approx(0.4, rel=0.05)   # make_cards.py's FRICTION
