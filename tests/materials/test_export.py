"""FE export of Prony series: each format written and read back (to 1e-12), the syntax of the
programs' documented forms checked line by line, and fit-material --export from the CLI."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.materials.export import FORMATS, read_prony, write_prony

ROOT = Path(__file__).resolve().parents[2]


@settings(max_examples=40, deadline=None)
@given(fmt=st.sampled_from(FORMATS), n=st.integers(1, 40),
       einf=st.floats(1e3, 1e9), seed=st.integers(0, 10**6))
def test_each_format_round_trips_to_1e_12(fmt, n, einf, seed):
    import numpy as np

    rng = np.random.default_rng(seed)
    moduli = tuple(float(x) for x in 10.0 ** rng.uniform(4, 9, n))
    times = tuple(float(x) for x in 10.0 ** rng.uniform(-10, 10, n))
    back = read_prony(fmt, write_prony(fmt, einf, moduli, times))
    e0 = einf + math.fsum(moduli)
    assert back[0] == pytest.approx(einf, rel=1e-12, abs=1e-12 * e0)
    assert back[1] == pytest.approx(moduli, rel=1e-12)
    assert back[2] == pytest.approx(times, rel=1e-12)


def test_the_blocks_have_the_programs_syntax():
    # E_inf = 1, E_1 = 2 (tau 0.5), E_2 = 1 (tau 20): E0 = 4, g = 0.5, 0.25 (by hand)
    abq = write_prony("abaqus", 1.0, (2.0, 1.0), (0.5, 20.0), shift=(25.0, 17.4, 51.6))
    lines = [ln for ln in abq.splitlines() if not ln.startswith("**")]
    assert lines == ["*VISCOELASTIC, TIME=PRONY", "0.5, 0.5, 0.5", "0.25, 0.25, 20",
                     "*TRS, DEFINITION=WLF", "25, 17.399999999999999, 51.600000000000001"]
    ans = write_prony("ansys", 1.0, (2.0, 1.0), (0.5, 20.0), shift=(25.0, 17.4, 51.6))
    lines = [ln for ln in ans.splitlines() if not ln.startswith("!")]
    assert lines[:2] == ["TB,PRONY,1,1,2,SHEAR", "TBDATA,1,0.5,0.5,0.25,20"]
    assert lines[2].startswith("TB,SHIFT,1,1,3,WLF") and lines[3].startswith("TBDATA,1,25,")
    dyna = write_prony("lsdyna", 1.0, (2.0, 1.0), (0.5, 20.0))
    lines = [ln for ln in dyna.splitlines() if not ln.startswith("$")]
    assert lines == ["*MAT_GENERAL_VISCOELASTIC", "2, 2", "1, 0.050000000000000003"]
    # ANSYS takes six constants a TBDATA command: 4 terms = 8 values -> two commands
    four = write_prony("ansys", 1.0, (1.0,) * 4, (1.0, 2.0, 3.0, 4.0))
    assert [ln.split(",")[1] for ln in four.splitlines() if ln.startswith("TBDATA")] == \
        ["1", "7"]


@pytest.mark.slow
def test_fit_material_exports_and_refuses_hostile_input(tmp_path):
    def run(*argv):
        return subprocess.run([sys.executable, "-m", "ve_circuits", *argv], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120)

    data = ROOT / "netlists" / "materials" / "relaxation_6decades.csv"
    out = run("fit-material", str(data), "--model", "prony", "--arms", "3", "--export", "csv",
              "--export-file", "terms.csv")
    assert out.returncode == 0, out.stderr
    einf, _moduli, times = read_prony("csv", (tmp_path / "terms.csv").read_text())
    # the file's generator: E_inf = 0.5 MPa, arms (1, 0.01 s), (2, 1 s), (1.5 MPa, 100 s)
    assert einf == pytest.approx(0.5e6, rel=0.05)
    assert times == pytest.approx((0.01, 1.0, 100.0), rel=0.1)
    again = run("fit-material", str(data), "--model", "prony", "--export", "csv",
                "--export-file", "terms.csv")
    assert again.returncode == 2 and "use --force" in again.stderr
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "bin.csv").write_bytes(b"\x00\x01\x02\xff")
    (tmp_path / "nan.csv").write_text("t [s], G [Pa]\n1, nan\n2, 3\n3, 2\n4, 1\n")
    (tmp_path / "big.csv").write_text("t [s], G [Pa]\n" + "".join(
        f"{k}, 1e300\n" for k in range(1, 6)))
    for name, said in (("empty.csv", "no header"), ("bin.csv", "not UTF-8 text"),
                       ("nan.csv", "not a positive number"),
                       ("big.csv", "beyond any material")):
        res = run("fit-material", name, "--model", "prony")
        assert res.returncode == 2, (name, res.stderr)
        assert said in res.stderr and "Traceback" not in res.stderr, (name, res.stderr)
    huge = run("fit-material", str(data), "--model", "prony", "--arms", "100000")
    assert huge.returncode == 2
    assert "100000 arms refused: the arm budget is 200 (raise it with --max-arms N)" in \
        huge.stderr
