"""SPICE decks and the ngspice cross-validation (issue #4, part 2).

ngspice is the independent reference here: a circuit simulator nobody in this
project wrote.  Tests that need it are skipped when it is missing, unless
``REQUIRE_NGSPICE=1`` (set by ``.ci/run``), which makes a missing ngspice a
failure.

Tolerance
---------
Each deck sets ``reltol=1e-6`` (ngspice's default is 1e-3), ``vntol=1e-9``,
``abstol=1e-12`` and a maximum step ``dt``.  ngspice integrates with the
trapezoidal rule, whose global error grows like ``t_end * dt^2 * w^3 / 12``
times the amplitude for a mode of angular frequency ``w``: for the paper's
models (``w`` about 2.8 rad/s, ``t_end`` = 30 s, ``dt`` = 1 ms) that is a
few 1e-6 of the peak, which is what ngspice achieves (measured: 1e-6 to 4e-6).
``wrdata`` prints 9 significant digits.  The tests accept a deviation of
``1e-4`` of each output's peak: 25x above the measured error, far below
any modelling mistake (a wrong sign, value or topology is an O(1) error).
The comparison starts after the deck's ramp of ``1e-9 t_end`` that stands
for the ideal step.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ve_circuits as vc
from ve_circuits.analog.analogy import electrical_analogue
from ve_circuits.analog.spice import (
    DEFAULT_TOLERANCE,
    cross_check,
    find_ngspice,
    run_ngspice,
    spice_deck,
)
from ve_circuits.cli import app as cli
from ve_circuits.errors import AnalysisError

ROOT = Path(__file__).resolve().parents[2]
BOTH = ["force-voltage", "force-current"]
TOL = 1e-4  # of each output's peak; see the module docstring


def _doc_measured() -> tuple[float, float, float]:
    """docs/analogies.md's measured ngspice errors: the paper models' range and the rod
    string's figure (the tests below assert them, so the sentence cannot drift)."""
    import re

    text = " ".join((ROOT / "docs" / "analogies.md").read_text(encoding="utf-8").split())
    found = re.search(r"\(measured (\de-\d) to (\de-\d) of the peak; the five-segment rod "
                      r"string, .*?, (\de-\d)\)", text)
    assert found, "docs/analogies.md: the measured-tolerance sentence changed: update this test"
    return tuple(float(v) for v in found.groups())

NGSPICE = find_ngspice()
needs_ngspice = pytest.mark.skipif(
    NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")


@pytest.fixture
def ngspice() -> str:
    if NGSPICE is None:  # only reached with REQUIRE_NGSPICE=1
        pytest.fail("REQUIRE_NGSPICE=1 but ngspice is not on PATH")
    return NGSPICE


def kelvin() -> vc.Netlist:
    return vc.read_netlist(ROOT / "netlists" / "kelvin.net")


def maxwell() -> vc.Netlist:
    return vc.read_netlist(ROOT / "netlists" / "maxwell.net")


ROD = """\
* Sucker-rod string: five Kelvin-Voigt segments, each with its mass at the lower end
.title rod string
.param m=0.5 k=40 c=0.3 W0=5
.subckt SEG top bot
M1 bot {m}
K1 top bot {k}
D1 top bot {c}
.ends
X1 0 r1 SEG
X2 r1 r2 SEG
X3 r2 r3 SEG
X4 r3 r4 SEG
X5 r4 r5 SEG
F1 r5 0 PULSE(0 {W0} 0.5 0.1 0.1 2 6)
"""


# -- the deck (no ngspice needed) ----------------------------------------------------


def test_deck_structure():
    deck = spice_deck(maxwell(), analogy="force-voltage", t_end=30, dt=1e-3,
                      outputs=["x(top)", "f(K1)"])
    lines = deck.text.splitlines()
    assert lines[0].startswith("* Maxwell model")  # SPICE's title line is a comment here
    assert ".tran 0.001 30 0 0.001 uic" in lines
    assert any(line.startswith(".ic v(") for line in lines)
    assert any(line.startswith(".options reltol=1e-6") for line in lines)
    # The constant load is a ramp from 0 (a step from rest), not a DC value.
    assert "VF1 n3 n1 PWL(0 0 3e-08 10)" in lines
    assert lines[-1] == ".end" and ".control" in lines and "quit 0" in lines
    assert str(deck.readings[0]) == "x(top) = q(CK1)"
    assert "let x_top = (1)*0.25*(-v(n2))" in lines  # q(CK1) = C v(0, n2), CK1 0 n2
    # ve_circuits reads the deck as an electrical netlist: analysis cards are ignored.
    circuit = vc.parse_netlist(deck.text, domain="electrical")
    assert [e.name for e in circuit.elements] == ["LM1", "CK1", "CK0", "RD0", "VF1"]


def test_deck_csv_source_becomes_pwl(tmp_path):
    (tmp_path / "load.csv").write_text("time,force\n0,0\n1,2\n3,2.5\n")
    path = tmp_path / "load.net"
    path.write_text("M1 a 1\nK1 a 0 4\nD1 a 0 0.5\nF1 a 0 CSV(load.csv)\n")
    deck = spice_deck(vc.read_netlist(path), analogy="force-current", t_end=4, dt=1e-3)
    assert "IF1 0 a PWL(0 0 1 2 3 2.5)" in deck.text


def test_deck_needs_numbers():
    net = vc.parse_netlist("M1 a m\nK1 a 0 4\nF1 a 0 1")
    with pytest.raises(vc.NetlistError, match="no value"):
        spice_deck(net, analogy="force-voltage", t_end=1, dt=1e-3)


def test_deck_bad_times():
    with pytest.raises(AnalysisError, match="dt"):
        spice_deck(kelvin(), analogy="force-voltage", t_end=1, dt=2)


def test_missing_ngspice_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("NGSPICE", "/nonexistent/ngspice-not-here")
    assert find_ngspice() is None
    deck = spice_deck(kelvin(), analogy="force-voltage", t_end=1, dt=1e-2)
    with pytest.raises(AnalysisError, match="ngspice is not installed"):
        run_ngspice(deck)


def run(argv, monkeypatch, capsys):
    """The real entry point, ve_circuits.cli.app.main (monkeypatch kept for the callers)."""
    code = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_spice_writes_deck_and_refuses_overwrite(tmp_path, monkeypatch, capsys):
    deck = tmp_path / "m.cir"
    args = ["spice", ROOT / "netlists" / "maxwell.net", "--analogy", "force-voltage",
            "--t-end", "30", "--dt", "1e-3", "-o", deck]
    code, _, _ = run(args, monkeypatch, capsys)
    assert code == 0 and "wrdata m.data" in deck.read_text()
    code, _, err = run(args, monkeypatch, capsys)
    assert code == 2 and "exists" in err
    code, _, err = run([*args[:-2], "--dt", "0", "-o", deck], monkeypatch, capsys)
    assert code == 2


def test_cli_spice_run_without_ngspice(monkeypatch, capsys):
    monkeypatch.setenv("NGSPICE", "/nonexistent/ngspice-not-here")
    code, _, err = run(["spice", ROOT / "netlists" / "kelvin.net", "--analogy",
                        "force-current", "--t-end", "1", "--dt", "1e-2", "--run"],
                       monkeypatch, capsys)
    assert code == 2 and "ngspice" in err and "not installed" in err


# -- cross-validation with ngspice -------------------------------------------------


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_kelvin_step_response(analogy, ngspice):
    outs = ["x(top)", "x(mid)", "v(top)", "a(top)", "f(K1)", "f(K0)", "f(D0)"]
    check = cross_check(kelvin(), analogy=analogy, t_end=30, dt=1e-3, outputs=outs,
                        tolerance=TOL, ngspice=ngspice)
    assert check.agrees, check.report()
    low, high, _ = _doc_measured()
    assert low <= max(check.relative) <= high, check.report()
    # The step is from rest: the mass starts still and accelerates at W0/m = 10 at 0+.
    t, y = check.result.t, check.result.y
    assert abs(y[0, 0]) < 1e-6 and abs(y[0, 3] - 10) < 1e-3 and t[0] < 1e-6


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_maxwell_step_response(analogy, ngspice):
    check = cross_check(maxwell(), analogy=analogy, t_end=30, dt=1e-3,
                        outputs=["x(top)", "x(arm)", "v(top)", "f(K0)", "f(M1)"],
                        tolerance=TOL, ngspice=ngspice)
    assert check.agrees, check.report()
    low, high, _ = _doc_measured()
    assert low <= max(check.relative) <= high, check.report()


@needs_ngspice
def test_mass_spring_closed_form(ngspice):
    # Independent of ve_circuits' simulator: x(t) = W/k (1 - cos(w t)), w = sqrt(k/m).
    net = vc.parse_netlist("M1 a 2\nK1 a 0 8\nF1 a 0 3")
    for analogy in BOTH:
        deck = spice_deck(net, analogy=analogy, t_end=10, dt=1e-3, outputs=["x(a)", "v(a)"])
        result = run_ngspice(deck, ngspice=ngspice)
        t = result.t
        x = 3 / 8 * (1 - np.cos(2 * t))
        v = 3 / 8 * 2 * np.sin(2 * t)
        assert np.max(np.abs(result.y[:, 0] - x)) < TOL * 3 / 4, analogy
        assert np.max(np.abs(result.y[:, 1] - v)) < TOL * 3 / 4, analogy


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_measured_load(tmp_path, analogy, ngspice):
    # A measured load (CSV) on the Kelvin model: a ramp-up and a wobble, sampled at 0.25 s.
    t = np.arange(0, 12.01, 0.25)
    load = 10 * (1 - np.exp(-t / 2)) + np.sin(1.3 * t) * (t > 4)
    rows = "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), load.tolist(), strict=True))
    (tmp_path / "load.csv").write_text("time,load\n" + rows)
    text = (ROOT / "netlists" / "kelvin.net").read_text().replace("{W0}", "CSV(load.csv)")
    path = tmp_path / "kelvin_measured.net"
    path.write_text(text)
    check = cross_check(vc.read_netlist(path), analogy=analogy, t_end=12, dt=1e-3,
                        outputs=["x(top)", "x(mid)", "f(D0)"], tolerance=TOL, ngspice=ngspice)
    assert check.agrees, check.report()


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_rod_string(tmp_path, analogy, ngspice):
    path = tmp_path / "rod.net"
    path.write_text(ROD)
    net = vc.read_netlist(path)
    check = cross_check(net, analogy=analogy, t_end=12, dt=5e-4,
                        outputs=["x(r1)", "x(r3)", "x(r5)", "f(X1.K1)", "v(r5)"],
                        tolerance=TOL, ngspice=ngspice)
    assert check.agrees, check.report()
    assert max(check.relative) == pytest.approx(_doc_measured()[2], rel=0.15), check.report()


@needs_ngspice
@pytest.mark.parametrize("analogy", BOTH)
def test_analog_output_runs_in_ngspice_with_only_an_analysis_card(tmp_path, analogy, ngspice):
    text = electrical_analogue(kelvin(), analogy=analogy).text
    deck = tmp_path / "analog.cir"
    deck.write_text(text.replace("\n.end\n", "\n.tran 1m 5 uic\n.end\n"))
    done = subprocess.run([ngspice, "-b", "-r", "out.raw", deck.name], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, check=False)
    log = done.stdout + done.stderr
    assert done.returncode == 0, log
    assert "error" not in log.lower(), log
    assert (tmp_path / "out.raw").stat().st_size > 1000


@needs_ngspice
def test_cli_spice_run_maxwell(tmp_path, monkeypatch, capsys, ngspice):
    deck = tmp_path / "m.cir"
    code, out, _ = run(["spice", ROOT / "netlists" / "maxwell.net", "--analogy",
                        "force-voltage", "--t-end", "30", "--dt", "1e-3", "-o", deck, "--run"],
                       monkeypatch, capsys)
    assert code == 0, out
    assert "agreement: yes" in out and "x(top)" in out
    assert DEFAULT_TOLERANCE == TOL


@needs_ngspice
def test_data_file_holds_the_mechanical_outputs(tmp_path, ngspice):
    # Run by hand, the deck's data file ends with the mechanical outputs, computed by
    # ngspice itself ('let', 'integ' for a running integral): they match the readback.
    (tmp_path / "rod.net").write_text(ROD)
    net = vc.read_netlist(tmp_path / "rod.net")
    outs = ["x(r5)", "v(r2)", "f(X3.D1)"]  # x(r5) is the integrated current of LX5_M1
    deck = spice_deck(net, analogy="force-voltage", t_end=6, dt=1e-3, outputs=outs,
                      data_file="rod.data")
    assert "integ(" in deck.text
    (tmp_path / "rod.cir").write_text(deck.text)
    done = subprocess.run([ngspice, "-b", "rod.cir"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    header = (tmp_path / "rod.data").read_text().splitlines()[0].split()
    assert header[-3:] == ["x_r5", "v_r2", "f_x3_d1"]
    table = np.loadtxt(tmp_path / "rod.data", skiprows=1)
    table = table[np.concatenate((np.diff(table[:, 0]) > 0, [True]))]
    back = run_ngspice(deck, ngspice=ngspice)
    peak = np.max(np.abs(back.y), axis=0)
    assert np.all(np.max(np.abs(table[:, -3:] - back.y), axis=0) <= 1e-6 * peak)
