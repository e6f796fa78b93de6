"""``simulate --units``: the netlist's numbers, the series and the outputs in one coherent
unit system (issue 23: the documented polished-rod example gave 20 km displacements
because only ``loop`` had the paper's klbf/inch reading).

Expected values are hand calculations: a spring of k force-units per length-unit pushed by
F force-units stretches F/k length-units, and a series in another unit is converted by the
legal definitions 1 lbf = 4.4482216152605 N, 1 in = 0.0254 m written here.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.cli import app as cli

ROOT = Path(__file__).resolve().parents[2]
NETS = ROOT / "netlists"
LOAD = NETS / "data" / "polished_rod_load.csv"
LBF, INCH = 4.4482216152605, 0.0254  # N, m: the definitions


def _spring(tmp_path: Path, k: float = 4.0) -> Path:
    path = tmp_path / "spring.net"
    path.write_text(f"* a spring to the frame, pushed by F1\nK1 top 0 {k}\nF1 top 0 0\n")
    return path


def _series(tmp_path: Path, header: str, rows: list[tuple[float, float]]) -> Path:
    path = tmp_path / "f.csv"
    body = "".join(f"{t},{f}\n" for t, f in rows)
    path.write_text((header + "\n" if header else "") + body)
    return path


def _run(args: list[str], capsys) -> tuple[int, list[str], str]:
    code = cli.main(["simulate", *args])
    captured = capsys.readouterr()
    return code, captured.out.splitlines(), captured.err


ROWS = [(0.0, 0.0), (1.0, 2.0), (2.0, 6.0)]


@pytest.mark.parametrize(("units", "header", "scale"), [
    ("paper", "t [s],F [klbf]", 1.0),          # klbf on a klbf/in spring: x = F/k in
    ("paper", "t [s],F [lbf]", 1e-3),          # 2 lbf = 0.002 klbf
    ("paper", "", 1.0),                        # a bare column is in the system's klbf
    ("field", "t [s],F [klbf]", 1e3),          # 2 klbf = 2000 lbf on a 4 lbf/in spring
    ("kN/mm", "t [s],F [lbf]", LBF / 1e3),     # lbf -> kN by the definition
])
def test_a_spring_stretches_f_over_k_in_the_systems_length_unit(tmp_path, capsys, units,
                                                                 header, scale):
    csv = _series(tmp_path, header, ROWS)
    code, out, _ = _run([str(_spring(tmp_path)), "--to", "x(top)", "--to", "f(K1)",
                         "--input-csv", f"F1={csv}", "--t-end", "2", "--dt", "0.5",
                         "--units", units], capsys)
    assert code == 0
    force, length = {"paper": ("klbf", "in"), "field": ("lbf", "in"),
                     "kN/mm": ("kN", "mm")}[units]
    assert out[0] == f"t [s],x(top) [{length}],f(K1) [{force}]"
    data = np.array([[float(c) for c in row.split(",")] for row in out[1:]])
    applied = np.interp(data[:, 0], [r[0] for r in ROWS], [r[1] for r in ROWS]) * scale
    assert data[:, 1] == pytest.approx(applied / 4.0, rel=1e-9, abs=1e-12)  # x = F/k
    assert data[:, 2] == pytest.approx(applied, rel=1e-9, abs=1e-12)


def test_si_is_the_reading_of_the_same_numbers_in_newtons_and_metres(tmp_path, capsys):
    """The same spring (4 N/m) under the same klbf series, read in SI: x = F [N] / 4 in
    metres, which is 4448.2... times the paper reading's inches as numbers."""
    csv = _series(tmp_path, "t [s],F [klbf]", ROWS)
    code, out, _ = _run([str(_spring(tmp_path)), "--to", "x(top)", "--input-csv", f"F1={csv}",
                         "--t-end", "2", "--dt", "1", "--units", "si"], capsys)
    assert code == 0 and out[0] == "t [s],x(top) [m]"
    assert float(out[-1].split(",")[1]) == pytest.approx(6 * 1e3 * LBF / 4, rel=1e-12)


def test_inputs_and_initial_conditions_are_read_in_the_system(tmp_path, capsys):
    """--input 8 is 8 klbf on a 4 klbf/in spring with a 1 klbf*s/in dashpot: from x(0) =
    1 in (--ic) the stretch relaxes to 2 in as 2 - exp(-4 t) (tau = c/k = 0.25 s)."""
    net = tmp_path / "kelvin.net"
    net.write_text("K1 top 0 4\nD1 top 0 1\nF1 top 0 0\n")
    code, out, _ = _run([str(net), "--to", "x(top)", "--input", "F1=8", "--ic", "x(top)=1",
                         "--t-end", "1", "--dt", "0.25", "--units", "paper"], capsys)
    assert code == 0
    data = np.array([[float(c) for c in row.split(",")] for row in out[1:]])
    assert data[:, 1] == pytest.approx(2 - np.exp(-4 * data[:, 0]), rel=1e-9)


def test_the_netlists_own_csv_source_is_read_in_the_system(tmp_path, capsys):
    csv = _series(tmp_path, "t [s],F [lbf]", [(0.0, 4000.0), (1.0, 4000.0)])
    net = tmp_path / "own.net"
    net.write_text(f"K1 top 0 4\nF1 top 0 CSV({csv})\n")
    code, out, _ = _run([str(net), "--to", "x(top)", "--t-end", "1", "--dt", "0.5",
                         "--units", "paper"], capsys)
    assert code == 0 and float(out[-1].split(",")[1]) == pytest.approx(1.0, rel=1e-12)


def test_the_documented_polished_rod_example_gives_inches_not_kilometres(capsys):
    """docs/simulation.md's Kelvin loop under the shipped load: with --units paper the
    stroke, 85 x the peak-to-peak of x(top), is the loop command's (and the paper's)
    331 in, recomputed here by harmonic balance on the hand-written transfer function
    x/F = 1/(m s^2 + k (k0 + c0 s)/(k + k0 + c0 s)), m = 1, k = k0 = 4, c0 = 0.2."""
    from ve_circuits.timedomain.timeresponse import load_series

    code, out, _ = _run([str(NETS / "kelvin.net"), "--to", "x(top)", "--input-csv",
                         f"F1={LOAD}", "--periodic", "--dt", "0.01", "--units", "paper"],
                        capsys)
    assert code == 0 and out[0] == "t [s],x(top) [in]"
    x = np.array([float(r.split(",")[1]) for r in out[1:]])
    load = load_series(LOAD, periodic=True)
    n = 4096
    t = np.arange(n) * load.period / n
    force = np.asarray(load.evaluate(t)) / (1e3 * LBF)  # klbf
    s = 2j * np.pi * np.fft.rfftfreq(n, load.period / n)
    hand = np.fft.irfft(np.fft.rfft(force) / (s**2 + 4 * (4 + 0.2 * s) / (8 + 0.2 * s)), n)
    assert 85 * np.ptp(x) == pytest.approx(85 * np.ptp(hand), rel=2e-3)
    assert 300 < 85 * np.ptp(x) < 360  # inches of a long stroke, not 1.5e6 m
    assert x.mean() == pytest.approx(hand.mean(), rel=1e-3)


def test_the_plot_axes_say_the_systems_units(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits import plots
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.timeresponse import simulate

    r = simulate(parse_netlist("M1 top 1\nK1 top 0 4\nD1 top 0 1\nF1 top 0 1"),
                 outputs=["x(top)", "f(K1)"], t_end=1.0, dt=0.1)
    axes = plots.plot_response_by_unit(r, units={"x(top)": "in", "f(K1)": "klbf"})
    assert [a.get_ylabel() for a in axes] == ["displacement [in]", "force [klbf]"]
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["x(top) [in]"]
    matplotlib.pyplot.close("all")


def test_a_plot_file_is_written_with_units_in_its_title(tmp_path, capsys):
    csv = _series(tmp_path, "t [s],F [klbf]", ROWS)
    png = tmp_path / "x.png"
    code, _, err = _run([str(_spring(tmp_path)), "--to", "x(top)", "--input-csv", f"F1={csv}",
                         "--t-end", "2", "--units", "paper", "--plot", str(png)], capsys)
    assert code == 0 and png.read_bytes()[:4] == b"\x89PNG" and "wrote" in err


@pytest.mark.parametrize("bad", ["furlong", "klbf/furlong", ""])
def test_a_bad_unit_system_exits_2_naming_what_is_accepted(tmp_path, bad):
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate",
                           str(_spring(tmp_path)), "--to", "x(top)", "--t-end", "1",
                           "--units", bad], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "si, paper, field or FORCE/LENGTH" in proc.stderr and "klbf" in proc.stderr


def test_units_other_than_si_refuse_a_hydraulic_network_and_the_energy_report(tmp_path, capsys):
    hyd = tmp_path / "hyd.net"
    hyd.write_text(".domain hydraulic\nC1 a 1e-9\nR1 a 0 1e8\nQ1 a 0 1e-4\n")
    code, _, err = _run([str(hyd), "--to", "p(a)", "--t-end", "1", "--units", "paper"], capsys)
    assert code == 2 and "only for a mechanical network" in err
    code, _, err = _run([str(_spring(tmp_path)), "--to", "x(top)", "--t-end", "1", "--units",
                         "field", "--energy"], capsys)
    assert code == 2 and "energy report is in joules" in err
    code, _, _ = _run([str(hyd), "--to", "p(a)", "--t-end", "1", "--units", "si"], capsys)
    assert code == 0


def test_without_units_the_header_is_unchanged(tmp_path, capsys):
    code, out, _ = _run([str(_spring(tmp_path)), "--to", "x(top)", "--input", "F1=8",
                         "--t-end", "1", "--dt", "1"], capsys)
    assert code == 0 and out[0] == "t,x(top)" and float(out[-1].split(",")[1]) == 2.0
