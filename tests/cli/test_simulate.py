"""The ``simulate`` subcommand, run through ``cli.main``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ve_circuits.cli import app as cli

NETS = Path(__file__).resolve().parents[2] / "netlists"
KELVIN = str(NETS / "kelvin.net")
MAXWELL = str(NETS / "maxwell.net")
LOAD = str(NETS / "data" / "polished_rod_load.csv")


def test_csv_and_plot(tmp_path, capsys):
    csv = tmp_path / "out.csv"
    png = tmp_path / "out.png"
    rc = cli.main(["simulate", KELVIN, "--to", "x(mid)", "--t-end", "30", "--dt", "0.01",
                   "--csv", str(csv), "--plot", str(png)])
    assert rc == 0
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,x(mid)"
    assert len(lines) == 3002
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data[-1, 0] == 30.0 and data[0, 1] == 0.0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "wrote" in capsys.readouterr().err
    # no overwrite without --force
    assert cli.main(["simulate", KELVIN, "--to", "x(mid)", "--t-end", "1", "--csv",
                     str(csv)]) == 2
    assert "exists" in capsys.readouterr().err
    assert cli.main(["simulate", KELVIN, "--to", "x(mid)", "--t-end", "1", "--csv", str(csv),
                     "--force"]) == 0


def test_stdout_order_and_input(capsys):
    rc = cli.main(["simulate", MAXWELL, "--to", "f(F1)", "--to", "v(top,arm)", "--t-end", "2",
                   "--dt", "0.5", "--input", "F1=PWL(0 0 2 {W0})"])
    assert rc == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == 't,f(F1),"v(top,arm)"'
    assert [float(line.split(",")[1]) for line in out[1:]] == [0, 2.5, 5, 7.5, 10]


def test_periodic_with_csv_load(capsys):
    rc = cli.main(["simulate", KELVIN, "--to", "x(top)", "--input-csv", f"F1={LOAD}",
                   "--periodic", "--dt", "0.05", "--energy"])
    assert rc == 0
    captured = capsys.readouterr()
    rows = captured.out.splitlines()
    assert rows[0] == "t,x(top)"
    first, last = rows[1].split(","), rows[-1].split(",")
    assert float(last[0]) == pytest.approx(281 / 30, abs=1e-5)
    assert float(first[1]) == pytest.approx(float(last[1]), rel=1e-9)
    assert "balance residual" in captured.err


@pytest.mark.parametrize("argv, message", [
    (["--input", "F1=SIN(0 1"], "--input F1: error: bad waveform"),
    (["--input", "F1"], "expected SRC=VALUE"),
    (["--input", "K1=1"], "K1 is not a source"),
    (["--input-csv", "F1=/nonexistent.csv"], "/nonexistent.csv: error: no such file"),
    (["--to", "x(nowhere)"], "no node 'nowhere'"),
    (["--periodic", "--input", "F1=PWL(0 0 1 5)"], "not periodic"),
])
def test_bad_input_exit_2(argv, message, capsys):
    rc = cli.main(["simulate", KELVIN, "--to", "x(mid)", "--t-end", "1", *argv])
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_missing_t_end(capsys):
    assert cli.main(["simulate", KELVIN, "--to", "x(mid)"]) == 2
    assert "--t-end is needed" in capsys.readouterr().err


def test_an_unquoted_waveform_gets_a_hint_to_quote_it():
    """The shell splits F1=SIN(0 1 1) into three words; argparse only says 'unrecognized
    arguments: 1 1)'.  The hint shows the quoted form (run as a user runs it)."""
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", "netlists/kelvin.net",
                          "--input", "F1=SIN(0", "1", "1)"], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[2], timeout=60)
    assert run.returncode == 2
    assert "quote a waveform with spaces: --input 'F1=SIN(0 1 1)'" in run.stderr
    assert "Traceback" not in run.stderr
