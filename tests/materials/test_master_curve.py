"""``ve-circuits master-curve``: sweeps made here with known WLF constants give them back
through the command line (within their reported errors); a folder of files and one file give
the same shift factors; the master curve's shift function goes through ``fit-material
--export`` into every format and back to 1e-12; the figure's panels and their units."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.cli.app import main
from ve_circuits.materials.data import read_material_data
from ve_circuits.materials.export import FORMATS, read_prony, read_prony_shift
from ve_circuits.materials.tts import read_shift

ROOT = Path(__file__).resolve().parents[2]
C1, C2, TREF = 8.86, 101.6, 20.0  # the "universal" WLF constants, moved to 20 C
TEMPS = np.arange(-20.0, 61.0, 10.0)


def wlf(temp):
    return -C1 * (temp - TREF) / (C2 + temp - TREF)


def relaxation(t):
    """A broad spectrum: 25 arms a decade apart, Gaussian in log tau, plus 1 MPa."""
    taus = 10.0 ** np.arange(-12, 13)
    mods = 1e8 * np.exp(-0.5 * (np.log10(taus) / 6) ** 2)
    return 1e6 + (mods * np.exp(-np.asarray(t)[:, None] / taus)).sum(axis=1)


def sweep_rows(temp, rng):
    t = np.logspace(0, 4, 25)
    g = relaxation(t / 10.0 ** wlf(temp)) * np.exp(0.002 * rng.standard_normal(t.size))
    return t, g  # G_T(t) = G_ref(t / a_T)


def cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture
def sweeps_file(tmp_path):
    rng = np.random.default_rng(7)
    lines = ["t [s], G [kPa], temperature [C]"]
    for temp in TEMPS:
        t, g = sweep_rows(temp, rng)
        lines += [f"{a:.9g}, {b / 1e3:.9g}, {temp:g}" for a, b in zip(t, g, strict=True)]
    path = tmp_path / "sweeps.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_command_gives_the_wlf_constants_back(sweeps_file):
    code, out, err = cli("master-curve", sweeps_file, "--tref", "20", "--json")
    assert code == 0, err
    got = json.loads(out)
    assert got["reference_C"] == TREF and got["shift"]["kind"] == "WLF"
    for value, se, true in zip(got["shift"]["values"], got["shift"]["stderr"], (C1, C2),
                               strict=True):
        assert abs(value - true) <= 2 * se and se < 0.05 * true, (value, se, true)
    log_at, stderr = np.array(got["log10_aT"]), np.array(got["stderr"])
    assert np.all(np.abs(log_at - wlf(TEMPS)) <= 3 * stderr + 1e-12)


def test_a_folder_of_files_gives_the_same_shifts(sweeps_file, tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    rng = np.random.default_rng(7)  # the same numbers as the one file
    for temp in TEMPS:
        t, g = sweep_rows(temp, rng)
        (folder / f"T{temp:+04.0f}.csv").write_text(
            f"# T = {temp:g} C\nt [s], G [kPa]\n" +
            "".join(f"{a:.9g}, {b / 1e3:.9g}\n" for a, b in zip(t, g, strict=True)))
    one = json.loads(cli("master-curve", sweeps_file, "--tref", "20", "--json")[1])
    many = json.loads(cli("master-curve", folder, "--tref", "20", "--json")[1])
    assert many["log10_aT"] == pytest.approx(one["log10_aT"], abs=1e-9)


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_shift_function_goes_through_every_export_and_back(fmt, sweeps_file, tmp_path):
    master = tmp_path / "master.csv"
    code, _, err = cli("master-curve", sweeps_file, "--tref", "20", "--out", master)
    assert code == 0, err
    written = read_shift(read_material_data(master).notes)
    assert written.kind == "WLF" and written.reference == TREF
    block = tmp_path / f"m.{fmt}"
    code, out, err = cli("fit-material", master, "--model", "prony", "--arms", "8",
                         "--export", fmt, "--export-file", block)
    assert code == 0, err
    assert "shift function (from the file's comments): WLF" in out
    text = block.read_text()
    back = read_prony_shift(fmt, text)
    assert back == pytest.approx((written.reference, *written.values), rel=1e-12, abs=1e-12)
    einf, moduli, _times = read_prony(fmt, text)  # the Prony terms still read past the shift
    assert len(moduli) == 8 and einf > 0


def test_the_figure_shows_raw_shifted_and_shift_factors_with_units(sweeps_file, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.materials.plots import master_curve_figure
    from ve_circuits.materials.tts import fit_wlf, read_sweeps, shift_factors

    domain, sw = read_sweeps(sweeps_file)
    sf = shift_factors(sw, reference=TREF, domain=domain)
    fig = master_curve_figure(sw, sf, fit_wlf(sf))
    raw, shifted, factors = fig.axes[:3]  # the two colour bars come after
    assert raw.get_xlabel() == "time t [s]" and "[MPa]" in raw.get_ylabel()
    assert shifted.get_xlabel() == "reduced time t/a_T [s] at 20 C"
    assert factors.get_xlabel() == "temperature T [C]"
    assert "WLF: C1 8.8" in factors.get_legend().get_texts()[0].get_text()
    code, _, err = cli("master-curve", sweeps_file, "--tref", "20", "--plot", tmp_path / "m.png")
    assert code == 0 and (tmp_path / "m.png").stat().st_size > 10_000, err
