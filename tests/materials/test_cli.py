"""The materials subcommands: the README's one command as a subprocess (as a user runs it),
the others through the real entry point in-process (quicker)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from ve_circuits.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "netlists" / "materials"
NETS = ROOT / "netlists"


def cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "ve_circuits", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def run(*argv: str, cwd: Path, monkeypatch) -> subprocess.CompletedProcess:
    """``ve_circuits.cli.app.main`` in-process, returning what a subprocess would."""
    monkeypatch.chdir(cwd)
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())


@pytest.mark.slow
def test_fit_a_standard_linear_solid_to_a_dma_csv_is_one_command(tmp_path):
    r = cli("fit-material", str(DATA / "dma_sls.csv"), "--model", "zener", "--json",
            "--plot", "fit.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)
    values = {p["name"]: p for p in obj["parameters"]}
    # the file's comments: E0 = 10 MPa, E1 = 990 MPa, eta1 = 99 MPa*s
    for name, true in (("E0", 10e6), ("E1", 990e6), ("eta1", 99e6)):
        assert values[name]["ci_low"] < true < values[name]["ci_high"], (name, values[name])
    assert obj["identifiable"] and obj["kind"] == "dma"
    assert (tmp_path / "fit.png").stat().st_size > 10_000
    again = cli("fit-material", str(DATA / "dma_sls.csv"), "--model", "zener", "--plot",
                "fit.png", cwd=tmp_path)
    assert again.returncode == 2 and "exists; not overwriting" in again.stderr


@pytest.mark.slow
def test_prony_arms_auto_and_refused(tmp_path, monkeypatch):
    r = run("fit-material", str(DATA / "relaxation_6decades.csv"), "--model", "prony",
            cwd=tmp_path, monkeypatch=monkeypatch)
    assert r.returncode == 0, r.stderr
    assert "generalized Maxwell (3 arms)" in r.stdout
    short = tmp_path / "short.csv"
    short.write_text("t [s], G [MPa]\n" + "".join(f"{10 ** (k / 10)}, {2 + 1 / (1 + k)}\n"
                                                 for k in range(21)))
    r = run("fit-material", str(short), "--model", "prony", "--arms", "4", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 2
    assert "4 arms refused" in r.stderr and "at most 3" in r.stderr
    assert "Traceback" not in r.stderr


def test_material_of_the_papers_kelvin_model(tmp_path, monkeypatch):
    r = run("material", str(NETS / "kelvin.net"), "--port", "top,0", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 0, r.stderr
    assert "E(s) = Q/P = (c0*m*s**3" in r.stdout or "E(s) = Q/P" in r.stdout
    assert "force/displacement (N/m)" in r.stdout
    r = run("material", str(NETS / "kelvin.net"), "--port", "top,nowhere", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 2 and "port node 'nowhere'" in r.stderr


def test_equivalent_pair_and_refusal(tmp_path, monkeypatch):
    r = run("equivalent", str(NETS / "kelvin.net"), str(NETS / "maxwell.net"), "--port-a",
            "top,0", "--port-b", "top,0", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 0, r.stderr
    assert "k0 = k**2/(k + k0)" in r.stdout and "c0 = 0.05" in r.stdout
    r = run("equivalent", str(NETS / "kelvin.net"), str(NETS / "generalized.net"), "--port-a",
            "top,0", "--port-b", "top,0", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 1 and "no parameter map" in r.stderr


def test_bad_data_file_names_file_and_line(tmp_path, monkeypatch):
    bad = tmp_path / "bad.csv"
    bad.write_text("# x\nf [Hz], E' [MPa], E'' [MPa]\n1, 2, 3\n2, 2, x\n")
    r = run("fit-material", str(bad), "--model", "zener", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 2 and f"{bad}:4: error: a value is not a number" in r.stderr


def test_the_material_report_prints_evaluated_roots_to_twelve_digits(tmp_path, monkeypatch):
    """kelvin.net's creep compliance has complex roots that sympy evaluates to 30 digits; the
    report shows 12.  The slow oscillation is at sqrt of the quadratic factor's constant
    term: the printed 1.41487742471 rad/s against the roots of Q(s) found here by numpy."""
    import re

    import numpy as np

    r = run("material", str(NETS / "kelvin.net"), "--port", "top,0", "--numeric",
            cwd=tmp_path, monkeypatch=monkeypatch)
    assert r.returncode == 0, r.stderr
    assert not re.search(r"\d\.0*[1-9]\d{12,}", r.stdout), r.stdout  # 13+ significant
    roots = np.roots([1 / 40, 1, 1 / 10, 2])  # Q(s) = s^3/40 + s^2 + s/10 + 2, as printed
    omega = max(abs(z.imag) for z in roots)
    assert f"sin({omega:.12g}*t)" in r.stdout


KV_NET = "K1 a 0 4\nD1 a 0 1\nF1 a 0 1\n"  # a Kelvin-Voigt pair, numeric


def test_port_b_of_a_library_chain_is_refused_as_unused(tmp_path, monkeypatch):
    # a library chain (GKELVINn) is driven at its own ports: --port-b changed nothing
    # (before: --port-b nan was taken and the equivalence printed as if it had been used)
    kv = tmp_path / "kv.net"
    kv.write_text(KV_NET)
    r = run("equivalent", str(kv), "GKELVIN1", "--port-b", "x,y", cwd=tmp_path,
            monkeypatch=monkeypatch)
    assert r.returncode == 2 and "--port-b 'x,y' not used: the library chain GKELVIN1" in \
        r.stderr and "Traceback" not in r.stderr
    r = run("equivalent", str(kv), "GKELVIN1", cwd=tmp_path, monkeypatch=monkeypatch)
    assert r.returncode == 0 and "not used" not in r.stderr, r.stderr
    # a spring k = 4 beside a dashpot c = 1 is a Kelvin-Voigt solid: the chain's series
    # spring stiff beyond measure, its Kelvin pair the spring and the dashpot themselves
    assert "E0 = inf, E1 = 4, eta1 = 1" in r.stdout

