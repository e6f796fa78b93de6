"""Round-10 user trial: the edges a user hits, each found by running the product.

Each test reproduces what a user did (command line as a user types it, or the
file a field export or an instrument writes) and checks the outcome against a
value worked out here by hand, never one taken from the code under test.
"""

from __future__ import annotations

import errno
import tempfile
from pathlib import Path

import pytest

from ve_circuits.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
NETLISTS = ROOT / "netlists"
CARD = NETLISTS / "data" / "cards" / "rodstring_20seg.csv"
RODS = NETLISTS / "data" / "rods" / "rodstring_20seg.toml"


# ---- an output folder that cannot take the file (full disk) ------------------------------

def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("argv", [
    ["predict", "--segments", "4", "--steps", "200", "--plot", "{out}/p.png"],
    ["draw", str(NETLISTS / "kelvin.net"), "-o", "{out}/k.png"],
    ["fit-material", str(NETLISTS / "materials" / "dma_sls.csv"), "--model", "zener",
     "--plot", "{out}/d.png"],
    ["downhole", str(CARD), "--rods", str(RODS), "--damping", "viscous:c=0.4",
     "--harmonics", "5", "--plot", "{out}/dh.png"],
], ids=["predict", "draw", "fit-material", "downhole"])
def test_a_full_disk_is_cannot_write_exit_2_and_leaves_no_file(argv, tmp_path, monkeypatch,
                                                              capsys):
    # before: predict, draw, fit-material and downhole made their temporary file
    # outside their try, so the OSError was an 'internal error' (exit 1)
    monkeypatch.setattr(tempfile, "mkstemp", _full_disk)
    status = main([a.format(out=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert status == 2, err
    assert "cannot write" in err and "No space left on device" in err
    assert "internal error" not in err
    assert list(tmp_path.iterdir()) == []


def test_the_demo_figures_folder_that_cannot_be_made_is_named(tmp_path):
    from ve_circuits.errors import AnalysisError
    from ve_circuits.figures import prepare_folder

    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    with pytest.raises(AnalysisError, match=r"cannot make the folder .*afile/demo"):
        prepare_folder(blocker / "demo")


# ---- a card as a field export writes it ---------------------------------------------------

def _harmonic_rows(n: int = 40) -> list[tuple[float, float, float]]:
    """One stroke sampled in time: x = 50 (1 - cos), F = 9000 + 900 sin (in, lbf)."""
    import math

    period = 60 / 6.4
    return [(period * k / n, 50 - 50 * math.cos(2 * math.pi * k / n),
             9000 + 900 * math.sin(2 * math.pi * k / n)) for k in range(n)]


def test_a_tab_export_with_spaced_names_and_decimal_commas_is_read():
    # before: the tab file's header split on its spaces ("unknown column '(s)'"), or with
    # decimal commas on commas, and '# SPM: 6,4' was "not a number"
    from ve_circuits.wells.cards import parse_card

    rows = _harmonic_rows()
    text = ("# Well: Smith 3-12\n# SPM: 6,4\nTime (s)\tPolished Rod Position (in)\t"
            "Polished Rod Load (lbf)\n" + "".join(
                f"{t:.4f}\t{x:.4f}\t{f:.2f}\n".replace(".", ",") for t, x, f in rows))
    card = parse_card(text, source="field.txt")
    assert card.period == pytest.approx(60 / 6.4, rel=1e-12)
    assert card.n_samples == len(rows)
    # the stroke is 100 in and the load peaks at 9900 lbf, in SI inside
    assert card.stroke == pytest.approx(100 * 0.0254, abs=1e-4 * 0.0254)
    assert card.load.max() == pytest.approx(9900 * 4.4482216152605, abs=0.01 * 4.45)
    assert (card.position_unit, card.load_unit) == ("in", "lbf")


@pytest.mark.parametrize("unit", ["klb", "klbs", "kips"])
def test_thousand_pound_loads_are_klbf(unit):
    from ve_circuits.wells.cards import parse_card

    rows = _harmonic_rows()
    text = f"# spm: 6.4\nt [s],position [in],load [{unit}]\n" + "".join(
        f"{t:.6f},{x:.6f},{f / 1000:.6f}\n" for t, x, f in rows)
    card = parse_card(text, source="k.csv")
    assert card.load.max() == pytest.approx(9.9 * 4448.2216152605, rel=1e-6)


def test_a_column_name_naming_two_kinds_is_refused_not_guessed():
    from ve_circuits.wells.cards import CardError, parse_card

    text = "t,position load,load\n" + "".join(f"{t},{x},{f}\n" for t, x, f in _harmonic_rows())
    with pytest.raises(CardError, match="unknown column 'position load'"):
        parse_card(text, source="bad.csv")


def test_a_preamble_without_hash_is_refused_saying_how_to_mark_it():
    from ve_circuits.wells.cards import CardError, parse_card

    text = "Well: Smith 3-12\nt,position,load\n" + "".join(
        f"{t},{x},{f}\n" for t, x, f in _harmonic_rows())
    with pytest.raises(CardError, match="lines above the header start with '#'"):
        parse_card(text, source="pre.csv")


# ---- material data as an instrument exports it --------------------------------------------

@pytest.mark.parametrize("sep, decimal", [("\t", "."), (";", ","), (",", ".")],
                         ids=["tab", "semicolon-decimal-comma", "comma"])
def test_material_data_in_tab_or_semicolon_files_is_read(sep, decimal):
    # before: tab and semicolon files were "unknown column \"t [min]\\tG [MPa]\""
    from ve_circuits.materials.data import parse_material_data

    rows = [(0.5, 3.25), (1.0, 2.5), (2.0, 2.125), (4.0, 2.0625), (8.0, 2.03125)]
    text = "# relaxation, 23 C\n" + sep.join(["t [min]", "G [MPa]"]) + "\n" + "".join(
        sep.join(f"{v:g}".replace(".", decimal) for v in row) + "\n" for row in rows)
    data = parse_material_data(text, source="inst.txt")
    assert data.kind == "relaxation"
    assert data.x.tolist() == [60 * t for t, _ in rows]          # minutes -> seconds
    assert data.y.tolist() == pytest.approx([1e6 * g for _, g in rows], rel=1e-15)


def test_a_negative_loss_modulus_is_named_as_the_file_names_it():
    from ve_circuits.materials.data import MaterialDataError, parse_material_data

    text = "f [Hz], E' [MPa], E'' [MPa]\n1, 10, 5\n2, 11, -6\n3, 12, 7\n4, 13, 8\n"
    with pytest.raises(MaterialDataError, match="E'' value -6 is not a positive number"):
        parse_material_data(text, source="dma.csv")


# ---- predict as a field engineer types it -------------------------------------------------

@pytest.mark.parametrize("text, inches", [("7/8in", 7 / 8), ("1-1/4in", 1.25),
                                          ("1 1/4 in", 1.25), ("3/4 IN", 0.75)])
def test_rod_and_plunger_sizes_as_fractions(text, inches):
    # before: '7/8in' was "expected a length with a unit"
    from ve_circuits.units import parse_quantity

    assert parse_quantity(text, "length") == pytest.approx(inches * 0.0254, rel=1e-15)


def test_a_fraction_over_zero_is_refused():
    from ve_circuits.units import parse_quantity

    with pytest.raises(ValueError, match="expected a length with a unit"):
        parse_quantity("7/0in", "length")


def test_an_intake_above_the_column_pressure_is_refused_with_both_pressures(capsys):
    # before: "hand estimate: fluid_load must be a finite number > 0, got -4514.7"
    status = main(["predict", "--depth", "200ft", "--segments", "4", "--steps", "200"])
    err = capsys.readouterr().err
    assert status == 2
    # 900 kg/m^3 x g x 200 ft over the pump, tubing head 0: 78.04 psi; the intake 500 psi
    column_psi = 900 * 9.80665 * 200 * 0.3048 / (4.4482216152605 / 0.0254**2)
    assert f"discharge pressure {column_psi:.0f} psi" in err
    assert "intake pressure 500 psi" in err and "fluid_load" not in err


def _predict(capsys, *options: str, status: int = 0) -> str:
    assert main(["predict", "--segments", "5", "--steps", "300", *options]) == status
    return capsys.readouterr().out


def _min_load(report: str) -> float:
    import re

    return float(re.search(r"min polished-rod load\s+(-?\d+) lbf", report).group(1))


def test_a_negative_polished_rod_load_is_not_a_result(capsys):
    # 60 SPM on 4000 ft of rods: far above what the linear rods describe: exit 1
    assert main(["predict", "--segments", "5", "--steps", "300", "--spm", "60"]) == 1
    fast = capsys.readouterr().out
    assert _min_load(fast) < 0 and "NOT A RESULT: the polished-rod load goes negative" in fast
    slow = _predict(capsys)                       # the example well, 6.4 SPM
    assert _min_load(slow) > 0 and "NOT A RESULT" not in slow


def test_no_nan_in_the_predict_report(capsys):
    # 40,000 ft: the fluid load stretches the rods more than the 100 in stroke, so the
    # rod-wave estimate has no value; it printed 'nan lbf' and a -726 in hand stroke
    # (main fixed the same in parallel; its wording kept at the merge).  Such a string is
    # stressed past grade D's tensile strength (Smax 128 ksi): exit 1, said
    report = _predict(capsys, "--depth", "40000ft", status=1)
    assert "nan" not in report.lower() and "inf" not in report.lower()
    assert "none (see the notes below)" in report and "none: the stretch exceeds" in report
    assert "is at or above its modified Goodman allowable" in report


@pytest.mark.parametrize("unit, shown", [("in", "the polished-rod stroke is 2,000 in: not"),
                                         ("mm", "is 50,800 mm (2,000 in): not")])
def test_the_stroke_refusal_gives_inches_once(unit, shown):
    # before: 'the polished-rod stroke is 9.9999e+07 in (9.9999e+07 in)' for an inch card
    from types import SimpleNamespace

    import numpy as np

    from ve_circuits.wells.cards import CardError
    from ve_circuits.wells.downhole import check_card_for_rods
    from ve_circuits.wells.rodstring import rod_string

    rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    t = np.linspace(0, 10, 65)
    x = 1000 * 0.0254 * (1 - np.cos(2 * np.pi * t / 10))    # a 2000 in stroke [m]
    card = SimpleNamespace(t=t, position=x, load=np.full(65, 1.2 * rods.buoyant_weight),
                           period=10.0, source="c.csv", position_unit=unit, load_unit="lbf")
    with pytest.raises(CardError) as err:
        check_card_for_rods(card, rods)
    assert shown in str(err.value)


@pytest.mark.slow
def test_material_plot_of_a_symbolic_network_is_refused_first_saying_numeric(tmp_path, capsys):
    # before: the report was printed, then 'give the parameters numbers first: c0, k, k0,
    # m' (exit 2) without naming --numeric; kelvin.net has .param values for all four
    out = tmp_path / "k.png"
    argv = ["material", str(NETLISTS / "kelvin.net"), "--port", "top,0", "--plot", str(out)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "--plot needs numbers for c0, k, k0, m: add --numeric" in captured.err
    assert captured.out == "" and not out.exists()
    assert main([*argv, "--numeric"]) == 0 and out.stat().st_size > 0


# ---- poles at the edges of floating point ----------------------------------------------

def _factors(text: str, output: str = "x(top)"):
    from ve_circuits.analysis.laplace import numeric_factors
    from ve_circuits.netlist.parser import parse_netlist

    return numeric_factors(parse_netlist(text, source="edge.net"), "F1", output)


@pytest.mark.parametrize("m, k", [(1.0, 1e-150), (1e150, 1e-150), (1e200, 1e-200),
                                  (1e300, 1e-300), (1e-300, 1e-300), (1e300, 1e300),
                                  (1e-12, 1e12)])
def test_undamped_oscillator_poles_at_any_scale(m, k):
    # before: 0+0j (m = 1, k = 1e-150), 6.7e-139j (m = 1e200, k = 1e-200), an internal
    # error (1e-300, 1e-300) or LinAlgError (1e300, 1e300); poles are +-i sqrt(k/m)
    import math

    f = _factors(f"M1 top 0 {m:g}\nK1 top 0 {k:g}\nF1 top 0 1\n")
    w = math.sqrt(k) / math.sqrt(m)
    assert sorted(f.poles.imag) == pytest.approx([-w, w], rel=1e-12)
    assert max(abs(f.poles.real)) <= 1e-12 * w
    assert f.dc_gain == pytest.approx(1 / k, rel=1e-12)


@pytest.mark.parametrize("scale", [1e-60, 1.0, 1e40, 1e200])
def test_kelvin_poles_and_zero_do_not_change_when_every_parameter_is_scaled(scale):
    # x(top)/F1 of the paper's Kelvin model: (c0 s + k + k0) / (c0 m s^3 + m (k + k0) s^2
    # + c0 k s + k k0), m = 1, c0 = 0.2, k = k0 = 4: zero -(k + k0)/c0 = -40, poles the
    # roots of s^3 + 40 s^2 + 4 s + 80, DC gain (k + k0)/(k k0) = 1/2; every parameter
    # times the same factor keeps the roots and divides the gain.  Before: 0+0j at 1e40.
    import numpy as np

    text = (f"M1 top 0 {scale:g}\nK1 top mid {4 * scale:g}\nK0 mid 0 {4 * scale:g}\n"
            f"D0 mid 0 {0.2 * scale:g}\nF1 top 0 1\n")
    f = _factors(text)
    expected = np.roots([1.0, 40.0, 4.0, 80.0])
    assert np.sort_complex(f.poles) == pytest.approx(np.sort_complex(expected), rel=1e-9)
    assert f.zeros.tolist() == pytest.approx([-40.0], rel=1e-9)
    assert f.dc_gain == pytest.approx(0.5 / scale, rel=1e-9)


# ---- an input series in the wrong quantity -------------------------------------------

def test_an_input_csv_whose_value_is_a_length_does_not_drive_a_force(tmp_path, capsys):
    # before: a card file 'Time [s],Position [in],Load [lbf]' given to --input-csv F1=
    # drove the force source with the position converted to metres, read as newtons
    card = tmp_path / "card.csv"
    card.write_text("Time [s],Position [in],Load [lbf]\n0,0,7000\n1,50,9000\n2,100,8000\n")
    argv = ["simulate", str(NETLISTS / "kelvin.net"), "--to", "x(top)", "--t-end", "2",
            "--input-csv", f"F1={card}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{card}:1: error: the value column 'Position [in]' is in 'in'" in err
    assert "the source it drives is in N" in err


def test_an_input_csv_in_lbf_still_drives_a_force_in_newtons(tmp_path):
    from ve_circuits.timedomain.timeresponse import load_series

    path = tmp_path / "load.csv"
    path.write_text("t [s],load [lbf]\n0,1\n1,2\n")
    assert load_series(path, unit="N").values == (4.4482216152605, 2 * 4.4482216152605)


def test_a_bad_input_waveform_names_the_users_source(capsys):
    # before: "unknown waveform 'bogus' for force source FINPUT" (an internal stand-in)
    argv = ["simulate", str(NETLISTS / "kelvin.net"), "--to", "x(top)", "--t-end", "1",
            "--input", "F1=bogus(1)"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "unknown waveform 'bogus' for force source F1" in err and "INPUT" not in err


# ---- a rods file with a unit slip -------------------------------------------------------

@pytest.mark.parametrize("units, extra, said", [
    ("oilfield", "modulus = 30.5", "modulus 30.5 psi is not a sucker rod's"),
    ("oilfield", "density = 7850", "density 7850 lb/ft^3 is not a sucker rod's"),
    ("si", "modulus = 205\ndensity = 7850", "modulus 205 Pa is not a sucker rod's")])
def test_a_rod_modulus_or_density_in_the_wrong_unit_is_refused(tmp_path, units, extra, said):
    # before: 'modulus = 30.5' (meant 30.5e6 psi) gave a 17 ft/s wave speed, no word
    from ve_circuits.wells.rodstring import RodsError, read_rods

    size = 'size = "7/8"' if units == "oilfield" else "diameter = 0.0222"
    path = tmp_path / "rods.toml"
    path.write_text(f'units = "{units}"\nfluid_sg = 1.0\n[[section]]\n{size}\n'
                    f"length = 1200\n{extra}\n")
    with pytest.raises(RodsError) as err:
        read_rods(path)
    assert said in str(err.value)


def test_steel_and_fiberglass_rods_given_by_modulus_and_density_are_read(tmp_path):
    from ve_circuits.wells.rodstring import read_rods

    path = tmp_path / "rods.toml"
    path.write_text('units = "oilfield"\nfluid_sg = 1.0\n[[section]]\nsize = "1"\nlength = 2000\n'
                    "modulus = 7.2e6\ndensity = 156\n[[section]]\nsize = \"7/8\"\n"
                    "length = 2000\nmodulus = 30.5e6\ndensity = 490\n")
    rods = read_rods(path)
    # sqrt(E / rho) of steel in ft/s: 30.5e6 psi over 490 lb/ft^3
    steel = (30.5e6 * 6894.757293168361 / (490 * 16.018463373960138)) ** 0.5 / 0.3048
    assert rods.sections[1].wave_speed / 0.3048 == pytest.approx(steel, rel=1e-12)


# ---- spice --run at a coarse step ---------------------------------------------------------

def _ngspice_or_skip() -> None:
    import os

    from ve_circuits.analog.spice import find_ngspice

    if find_ngspice() is None:
        if os.environ.get("REQUIRE_NGSPICE") == "1":
            pytest.fail("REQUIRE_NGSPICE=1 but ngspice is not on PATH")
        pytest.skip("ngspice is not installed")


def test_a_coarse_spice_step_says_to_refine_it_and_refining_agrees(tmp_path, capsys):
    # before: 'agreement: NO' at --dt 0.01 with nothing saying it is ngspice's own
    # trapezoidal error; the hint's claim (the deviation falls as dt^2) is checked here
    import re

    _ngspice_or_skip()
    relative = {}
    for dt in ("0.01", "0.001"):
        status = main(["spice", str(NETLISTS / "kelvin.net"), "--analogy", "force-current",
                       "--t-end", "30", "--dt", dt, "--to", "x(top)",
                       "-o", str(tmp_path / f"k{dt}.cir"), "--run"])
        out = capsys.readouterr().out
        relative[dt] = float(re.search(r"largest deviation (\S+) of the peak", out).group(1))
        hinted = "rerun with --dt 0.001" in out
        assert (status, hinted) == ((1, True) if dt == "0.01" else (0, False)), out
    assert 50 < relative["0.01"] / relative["0.001"] < 200


# ---- reports with huge and tiny parameters ------------------------------------------------

def test_tiny_and_huge_parameters_print_as_numbers_not_300_digits(tmp_path, capsys):
    # before: ss and tf printed 1e-300 as 1/1000...000 (301 digits) in every cell
    net = tmp_path / "edge.net"
    net.write_text("M1 top 0 1e300\nK1 top 0 1e-300\nF1 top 0 1\n")
    assert main(["tf", str(net), "--from", "F1", "--to", "x(top)"]) == 0
    out = capsys.readouterr().out
    # x/F = 1/(m s^2 + k), printed monic: (1/m) / (s^2 + k/m) = 1e-300 / (s^2 + 1e-600)
    assert "x(top)/F1 = (1e-300) / (s**2 + 1e-600)" in out and "DC gain: 1e+300" in out
    assert main(["ss", str(net), "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "f(K1): force of spring K1, 1e-300*(x(top)-x(0)) [N]" in out
    assert "[      0  -1e-300 ]" in out and "000000000" not in out


@pytest.mark.parametrize("value, text", [
    ((1, 10**300), "1e-300"), ((-123456789, 10**40), "-1.23456789e-32"),
    ((10**40 + 1, 1), "1.0000000000000000000000000000000000000001e+40"),
    ((7, 2), "7/2"), ((1, 3 * 10**40), "1/3" + "0" * 40)])
def test_number_text_is_exact(value, text):
    import sympy as sp

    from ve_circuits.netlist.expr import number_text

    assert number_text(sp.Rational(*value)) == text
    if "e" in text:  # the decimal it prints is the number itself
        mantissa, exponent = text.split("e")
        assert sp.Rational(mantissa) * sp.Rational(10) ** int(exponent) == sp.Rational(*value)


def test_the_derivation_steps_print_tiny_parameters_readably(tmp_path, capsys):
    net = tmp_path / "edge.net"
    net.write_text("M1 top 0 1e300\nK1 top 0 1e-300\nF1 top 0 1\n")
    assert main(["ss", str(net), "--steps"]) == 0
    out = capsys.readouterr().out
    # the spring law f' = k v with k = 1e-300, the mass law f = m v' with m = 1e300
    assert "f_K1' = v_K1/1e+300" in out and "f_M1 = 1e+300*v_M1'" in out
    assert "value 1e-300 [N/m]" in out and "0" * 20 not in out


# ---- a spreadsheet's "Unicode text" export (UTF-16 with a byte-order mark, tabs) ---------

def test_a_utf16_tab_card_reads_as_the_same_card_in_utf8(tmp_path):
    # before: 'not UTF-8 text (byte 0): not a text card'
    from ve_circuits.wells.cards import read_card

    rows = _harmonic_rows()
    text = "# spm: 6.4\nTime (s)\tPosition (in)\tLoad (lbf)\n" + "".join(
        f"{t:.6f}\t{x:.6f}\t{f:.3f}\n" for t, x, f in rows)
    (tmp_path / "u16.txt").write_bytes(text.encode("utf-16"))
    (tmp_path / "u8.txt").write_text(text, encoding="utf-8")
    a, b = read_card(tmp_path / "u16.txt"), read_card(tmp_path / "u8.txt")
    assert a.load.tolist() == b.load.tolist() and a.position.tolist() == b.position.tolist()
    assert a.period == pytest.approx(60 / 6.4, rel=1e-12)


def test_utf16_material_data_is_read(tmp_path):
    from ve_circuits.materials.data import read_material_data

    path = tmp_path / "relax.txt"
    path.write_bytes("t [s]\tG [MPa]\n1\t3\n2\t2.5\n4\t2.25\n8\t2.125\n".encode("utf-16"))
    data = read_material_data(path)
    assert data.y.tolist() == [3e6, 2.5e6, 2.25e6, 2.125e6]
