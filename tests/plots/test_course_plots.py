"""``bode``, ``pzmap``, ``loop``, ``phase`` and ``--sweep``: the numbers against hand algebra,
the files written safely, bad options refused (the CLI run as a subprocess)."""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

NETS = Path(__file__).resolve().parents[2] / "netlists"
MSD = "M1 a 1\nK1 a 0 4\nD1 a 0 1\nF1 a 0 1\n"


def _subprocess(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120, check=False)


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """In this process (fast); the hostile-input tests use :func:`_subprocess`."""
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.cli import main

    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(list(args))
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def _rows(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text)))


def test_bode_low_frequency_gain_is_the_compliance_and_sweep_overlays(tmp_path):
    (tmp_path / "msd.net").write_text(MSD)
    run = _run("bode", "msd.net", "--from", "F1", "--to", "x(a)", "--sweep", "K1=2:8:4",
               cwd=tmp_path)
    assert run.returncode == 2 and "no parameter" in run.stderr  # K1 is an element, not a .param
    (tmp_path / "p.net").write_text(".param k=4\nM1 a 1\nK1 a 0 k\nD1 a 0 1\nF1 a 0 1\n")
    run = _run("bode", "p.net", "--from", "F1", "--to", "x(a)", "--sweep", "k=2:8:4",
               cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = _rows(run.stdout)
    assert rows[0] == ["curve", "w [rad/s]", "gain [dB]", "phase [deg]"]
    labels = list(dict.fromkeys(r[0] for r in rows[1:]))
    assert labels == ["k=2", "k=4", "k=6", "k=8"]
    for label, k in zip(labels, (2, 4, 6, 8), strict=True):  # |H(0)| = 1/k
        first = next(r for r in rows[1:] if r[0] == label)
        assert float(first[2]) == pytest.approx(20 * math.log10(1 / k), abs=0.01)


def test_pzmap_of_a_mass_on_a_spring_is_plus_minus_two_j(tmp_path):
    (tmp_path / "ms.net").write_text("M1 a 1\nK1 a 0 4\nF1 a 0 1\n")
    run = _run("pzmap", "ms.net", "--from", "F1", "--to", "x(a)", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    poles = sorted(float(r[3]) for r in _rows(run.stdout)[1:] if r[1] == "pole")
    assert poles == pytest.approx([-2, 2])  # m s^2 + k = 0: s = +-2j


def test_loop_of_a_kelvin_voigt_element_under_a_sine_is_its_ellipse(tmp_path):
    """F = k x + c x' with F = sin(w t): x amplitude 1/|k + j c w| (hand algebra)."""
    period, k, c = 2.0, 4.0, 1.0
    t = np.linspace(0, period, 201)
    (tmp_path / "load.csv").write_text("t [s],load [N]\n" + "\n".join(
        f"{a:.9g},{math.sin(2 * math.pi * a / period):.12g}" for a in t) + "\n")
    (tmp_path / "kv.net").write_text(f"K1 a 0 {k}\nD1 a 0 {c}\nF1 a 0 1\n")
    run = _run("loop", "kv.net", "--to", "x(a)", "--input-csv", "F1=load.csv", "--csv",
               "loop.csv", "--plot", "loop.png", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = _rows((tmp_path / "loop.csv").read_text())
    assert rows[0] == ["curve", "x(a) [m]", "f(F1) [N]"]
    x = np.array([float(r[1]) for r in rows[1:]])
    w = 2 * math.pi / period
    assert (x.max() - x.min()) / 2 == pytest.approx(1 / abs(k + 1j * c * w), rel=2e-3)
    assert (tmp_path / "loop.png").read_bytes()[:4] == b"\x89PNG"
    again = _run("loop", "kv.net", "--to", "x(a)", "--input-csv", "F1=load.csv", "--csv",
                 "loop.csv", cwd=tmp_path)
    assert again.returncode == 2 and "--force" in again.stderr  # never overwritten unasked


def test_loop_in_the_papers_units_spans_the_papers_stroke(tmp_path):
    run = _run("loop", str(NETS / "kelvin.net"), "--to", "x(top)", "--input-csv",
               f"F1={NETS / 'data' / 'polished_rod_load.csv'}", "--units", "paper",
               cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = _rows(run.stdout)
    assert rows[0] == ["curve", "x(top) [85 × in]", "f(F1) [klbf]"]
    load = [float(r[2]) for r in rows[1:]]
    assert min(load) > 7.2 and max(load) < 12.3  # the card's 7.3-12.2 klbf


def test_phase_portrait_of_a_mass_on_a_spring_is_the_circle(tmp_path):
    """m = k = 1 and a unit step from rest: x = 1 - cos t, v = sin t, (x - 1)^2 + v^2 = 1."""
    (tmp_path / "ms.net").write_text("M1 a 1\nK1 a 0 1\nF1 a 0 1\n")
    run = _run("phase", "ms.net", "--node", "a", "--t-end", "6.3", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = _rows(run.stdout)
    x = np.array([float(r[1]) for r in rows[1:]])
    v = np.array([float(r[2]) for r in rows[1:]])
    assert np.allclose((x - 1) ** 2 + v**2, 1, atol=1e-6)


@pytest.mark.parametrize("sweep", ["k", "k=1:2", "k=a:b:3", "=1:2:3", "k=1:2:0", "k=1:2:51"])
def test_bad_sweeps_are_refused_with_the_form(sweep, tmp_path):
    (tmp_path / "p.net").write_text(".param k=4\nM1 a 1\nK1 a 0 k\nF1 a 0 1\n")
    run = _subprocess("bode", "p.net", "--from", "F1", "--to", "x(a)", "--sweep", sweep,
                      cwd=tmp_path)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "--sweep" in run.stderr


@pytest.mark.parametrize(("command", "extra"), [
    ("bode", ["--from", "F1", "--to", "x(top)"]), ("pzmap", ["--from", "F1", "--to", "x(top)"]),
    ("phase", ["--node", "top", "--t-end", "20"])])
@pytest.mark.parametrize("net", ["kelvin.net", "maxwell.net", "generalized.net"])
@pytest.mark.slow
def test_every_plot_on_the_shipped_models(command, extra, net, tmp_path):
    run = _run(command, str(NETS / net), *extra, "--plot", "out.png", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "out.png").read_bytes()[:4] == b"\x89PNG"


def test_phase_of_a_circuit_is_refused_saying_why(tmp_path):
    run = _subprocess("phase", str(NETS / "msl" / "cauer_low_pass.net"), "--node", "1",
                      "--t-end", "5", cwd=tmp_path)
    assert run.returncode == 2 and "mechanical node" in run.stderr
    assert "Traceback" not in run.stderr
