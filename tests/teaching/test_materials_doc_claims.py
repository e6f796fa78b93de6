"""docs/materials.md's numbers and trends, read from the page and recomputed (docs/claims.md
lists them).  Each test finds its sentence by a pattern, so a changed sentence fails here
until the test changes with it.  The console blocks (the DMA and creep fit reports, the
master-curve report) are run by tests/teaching/test_doc_consoles.py; the sentences beside
them are checked here against those blocks and against the data files' own comments.  The
pyvisco comparison is recomputed without pyvisco where an independent route exists (its
``shift.fit_WLF`` is an unweighted least squares, done here by ``scipy.optimize.curve_fit``);
the rows only pyvisco can give skip, saying so, when it is not installed."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import curve_fit

ROOT = Path(__file__).resolve().parents[2]
PYVISCO = ROOT / "tests" / "data" / "pyvisco"
MATERIALS = ROOT / "netlists" / "materials"


def _page() -> str:
    return (ROOT / "docs" / "materials.md").read_text(encoding="utf-8")


def _flat() -> str:
    return " ".join(_page().split())


def _said(pattern: str, text: str | None = None) -> tuple[str, ...]:
    found = re.search(pattern, _flat() if text is None else text)
    assert found, f"docs/materials.md: the sentence /{pattern}/ is gone or changed: update the test"
    return found.groups()


def _console(first_line: str) -> str:
    """The console block whose command line starts with ``first_line``."""
    for block in re.findall(r"^```console\n(.*?)^```$", _page(), flags=re.M | re.S):
        if block.startswith("$ " + first_line):
            return block
    raise AssertionError(f"docs/materials.md: no console block `{first_line}`: update this test")


def _intervals(block: str) -> dict[str, tuple[float, float, float]]:
    """value, low, high of every parameter row of a fit report."""
    number = r"([-\d.e+]+)"
    rows = re.findall(rf"^(\w+)\s+{number}\s+\[\s*{number},\s*{number}\]", block, flags=re.M)
    return {name: (float(v), float(lo), float(hi)) for name, v, lo, hi in rows}


# --- the example fits: truths in the files, inside the printed intervals ---------------

def test_dma_example_truths_are_the_files_and_inside_the_printed_intervals():
    e0, e1, eta1, noise = map(float, _said(
        r"The file was made from E0 = ([\d.]+) MPa, E1 = ([\d.]+) MPa, eta1 = ([\d.]+) MPa s "
        r"\(([\d.]+) % noise\): all three inside their intervals"))
    comment = (MATERIALS / "dma_sls.csv").read_text()
    assert f"E0 = {e0:g} MPa, E1 = {e1:g} MPa, eta1 = {eta1:g} MPa*s" in comment
    assert f"{noise:g} % noise" in comment
    rows = _intervals(_console("ve-circuits fit-material netlists/materials/dma_sls.csv"))
    for name, truth in (("E0", e0 * 1e6), ("E1", e1 * 1e6), ("eta1", eta1 * 1e6)):
        _, lo, hi = rows[name]
        assert lo <= truth <= hi, (name, truth, lo, hi)


def test_dma_example_counts_its_points_and_decades():
    block = _console("ve-circuits fit-material netlists/materials/dma_sls.csv")
    points, decades = map(int, _said(r"\((\d+) points, (\d+) decades;", block))
    lines = [ln for ln in (MATERIALS / "dma_sls.csv").read_text().splitlines()
             if ln.strip() and not ln.startswith("#")]
    f = np.array([float(ln.split(",")[0]) for ln in lines[1:]])
    assert len(f) == points
    assert round(math.log10(f.max() / f.min())) == decades


def test_creep_example_two_units_win_and_more_do_not_pay():
    e0, e1, l1, l1s, e2, l2, l2s = map(float, _said(
        r"The file was made from E0 = ([\d.]+) GPa; ([\d.]+) GPa with λ1 = ([\d.]+) min "
        r"\(([\d.]+) s\); ([\d.]+) GPa with λ2 = ([\d.]+) min \(([\d.e]+) s\)\. Two units win; "
        r"three or more fit the noise a little better but do not pay in BIC, and their verdict "
        r"is \*not identifiable\*"))
    assert (l1s, l2s) == (60 * l1, 60 * l2)
    comment = (MATERIALS / "creep_kelvin2.csv").read_text()
    assert (f"E0 = {e0:g} GPa; E1 = {e1:g} GPa, lambda1 = {l1:g} min; E2 = {e2:g} GPa, "
            f"lambda2 = {l2:g} min") in comment
    block = _console("ve-circuits fit-material netlists/materials/creep_kelvin2.csv")
    table = re.findall(r"^\s+(\d)\s+([-\d.]+)\s+([-\d.]+)\s+([\d.]+)\s+(yes|no)", block, flags=re.M)
    arms = {int(n): (float(bic), float(rms), ok == "yes") for n, bic, _, rms, ok in table}
    assert sorted(arms) == [1, 2, 3, 4, 5, 6]
    assert min(arms, key=lambda n: arms[n][0]) == 2                   # two units win
    assert all(arms[n][1] < arms[2][1] for n in (3, 4, 5, 6))           # the noise a little better
    assert all(arms[n][1] > 0.9 * arms[2][1] for n in (3, 4, 5, 6))     # ... only a little
    assert all(not arms[n][2] for n in (3, 4, 5, 6)) and arms[2][2]     # not identifiable
    rows = _intervals(block)
    for name, truth in (("E0", e0 * 1e9), ("E1", e1 * 1e9), ("E2", e2 * 1e9),
                        ("lambda1", l1s), ("lambda2", l2s)):
        _, lo, hi = rows[name]
        assert lo <= truth <= hi, (name, truth, lo, hi)


@pytest.mark.slow  # the automatic fit tries every count up to seven arms: ~8 s idle, 26 s loaded
def test_six_decade_relaxation_picks_three_arms_and_recovers_them():
    """The package's own fit (no other route): the sentence says 3 arms, recovered."""
    (n,) = _said(r"\*\*Relaxation\*\* over six decades \(`relaxation_6decades\.csv`, three arms "
                 r"two decades apart\) picks (\d) arms and recovers them")
    from ve_circuits.materials.data import read_material_data
    from ve_circuits.materials.fit import fit_prony

    path = MATERIALS / "relaxation_6decades.csv"
    comment = path.read_text()
    truth = [float(v) for v in re.findall(r"\(([\d.]+) MPa, [\d.]+ s\)", comment)]
    taus = [float(v) for v in re.findall(r"\([\d.]+ MPa, ([\d.]+) s\)", comment)]
    assert len(truth) == int(n) == 3
    assert np.allclose(np.diff(np.log10(taus)), 2.0)                   # two decades apart
    fit = fit_prony(read_material_data(path), arms="auto")
    assert fit.arms == int(n)
    values = fit.values
    got_taus = sorted(values[f"tau{i}"] for i in range(1, 4))
    assert np.allclose(got_taus, taus, rtol=0.1)
    got = [values[f"E{i}"] for i in range(1, 4)]
    order = np.argsort([values[f"tau{i}"] for i in range(1, 4)])
    assert np.allclose(np.array(got)[order], np.array(truth) * 1e6, rtol=0.1)


# --- arithmetic the page does by hand ----------------------------------------------------

def test_coverage_arithmetic_and_element_counts():
    (joint,) = _said(r"all seven at once (\d+) % of the time — 0\.95⁷")
    assert round(100 * 0.95 ** 7) == int(joint)
    arms50, elements50 = map(int, _said(r"a (\d+)-arm chain has (\d+) and takes"))
    assert 2 * arms50 + 1 == elements50            # the arms' spring and dashpot, Einf
    (elements40,) = map(int, _said(r"`material` on an (\d+)-element network"))
    assert elements40 == 2 * 40 + 1
    (limit,) = map(int, _said(r"over (\d+) springs, dashpots and masses \(`--max-elements N`"))
    assert elements50 < limit < 2 * 200 + 1
    from ve_circuits.materials.fit import max_arms

    decades, arms = map(int, _said(r"a (\d+)-decade master curve gets up to (\d+) arms"))
    assert max_arms(decades) == arms == math.floor(decades) + 1


def test_pyvisco_master_curves_span_the_decades_said():
    e_t, e_f = map(int, _said(r"pyvisco's own example master curves \((\d+) decades of E\(t\), "
                              r"(\d+) of E', E''\)"))
    for name, said in (("time_master.csv", e_t), ("freq_master.csv", e_f)):
        rows = [ln for ln in (PYVISCO / name).read_text().splitlines()
                if ln.strip() and not ln.startswith("#")]
        x = np.array([float(r.split(",")[0]) for r in rows[1:]])
        assert round(math.log10(x.max() / x.min())) == said, name


def test_tts_recovery_sentence_is_what_the_synthetic_sweeps_give():
    """The sentence's constants are the ones the synthetic sweeps are made with; the
    recovery it states is recomputed on those sweeps."""

    c1, c2, tref = map(float, _said(
        r"sweeps made with WLF C1 = ([\d.]+), C2 = ([\d.]+) °C at (\d+) °C, time and frequency, "
        r"give the constants back within two of their standard errors \(each under 5 %\)"))
    mod = _tts_tests()
    assert (c1, c2, tref) == (mod.C1, mod.C2, mod.TREF)
    from ve_circuits.materials.tts import fit_wlf, shift_factors

    for domain in ("time", "freq"):
        fit = fit_wlf(shift_factors(mod.sweeps(domain), reference=tref, domain=domain))
        for value, se, true in zip(fit.values, fit.stderr, (c1, c2), strict=True):
            assert abs(value - true) <= 2 * se and se < 0.05 * true, (domain, value, se)


# --- the pyvisco table --------------------------------------------------------------------

def _tts_tests():
    """tests/materials/test_tts.py as a module: its synthetic sweeps and pyvisco file helper."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "tts_tests", ROOT / "tests" / "materials" / "test_tts.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _wlf(t, ref, c1, c2):
    return -c1 * (t - ref) / (c2 + t - ref)


def _unweighted(temps, log_at, ref) -> tuple[float, float]:
    """pyvisco's shift.fit_WLF is an unweighted least squares of the WLF form: here by scipy."""
    popt, _ = curve_fit(lambda t, c1, c2: _wlf(t, ref, c1, c2), temps, log_at, p0=(10.0, 100.0))
    return float(popt[0]), float(popt[1])


def _table() -> dict[str, tuple[float, ...]]:
    rows = {}
    for line in _page().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and re.match(r"[\d.]+$", cells[1]):
            nums = [float(v) for v in re.findall(r"[\d.]+", " ".join(cells[2:]))]
            rows[cells[0]] = (float(cells[1]), *nums)
    return rows


def _ours():
    from ve_circuits.materials.tts import fit_wlf, read_sweeps, shift_factors

    domain, sweeps = read_sweeps(PYVISCO / "time_raw.csv")
    ref = min((s.temperature for s in sweeps), key=lambda t: abs(t - 3.0))
    sf = shift_factors(sweeps, reference=ref, domain=domain)
    return sf, fit_wlf(sf)


def _published() -> tuple[np.ndarray, np.ndarray]:
    pub = np.loadtxt(PYVISCO / "time_raw_shift_factors.csv", delimiter=",", comments="#",
                     skiprows=4)
    return pub[:, 0], pub[:, 1]


def test_pyvisco_table_rows_we_can_recompute_without_pyvisco():
    table = _table()
    sf, ours = _ours()
    ref, c1, se1, c2, se2 = table["ve_circuits (± standard errors, widened 5.1x: chi²/dof 26.1)"]
    widen, chi2 = map(float, _said(r"widened ([\d.]+)x: chi²/dof ([\d.]+)\)"))
    assert ref == round(sf.reference, 2)
    assert (round(ours.values[0], 2), round(ours.values[1], 1)) == (c1, c2)
    assert (round(ours.stderr[0], 1), round(ours.stderr[1])) == (se1, se2)
    assert round(ours.misfit, 1) == chi2 and round(math.sqrt(ours.misfit), 1) == widen
    # moved to 3 C by hand: C2' = C2 + dT, C1' = C1 C2 / (C2 + dT)
    d = 3.0 - sf.reference
    moved = (ours.values[0] * ours.values[1] / (ours.values[1] + d), ours.values[1] + d)
    assert table["ve_circuits, moved to 3 °C"] == (3.0, round(moved[0], 2), round(moved[1], 1))
    (change,) = map(float, _said(r"changes them by ([\d.]+) %: the reference temperature is not "
                                 r"the difference"))
    assert max(abs(m / v - 1) for m, v in zip(moved, ours.values, strict=True)) == pytest.approx(
        change / 100, abs=0.05 / 100)
    # pyvisco's fit of its published factors = an unweighted least squares of them
    temps, log_at = _published()
    assert table["pyvisco `shift.fit_WLF` of its published shift factors"] == pytest.approx(
        (3.0, *_unweighted(temps, log_at, 3.0)), abs=0.05)  # the table's rounding
    # ... and of ours, at our reference
    on_ours = _unweighted(sf.temperatures, sf.log_at, sf.reference)
    assert table["pyvisco `shift.fit_WLF` of *our* shift factors"] == pytest.approx(
        (round(sf.reference, 2), *on_ours), abs=0.06)


def test_pyvisco_comparison_sentences():
    sf, ours = _ours()
    temps, log_at = _published()
    theirs = _unweighted(temps, log_at, 3.0)
    d = 3.0 - sf.reference
    moved = (ours.values[0] * ours.values[1] / (ours.values[1] + d), ours.values[1] + d)
    narrow = np.array(ours.stderr) / math.sqrt(ours.misfit)
    # "within our errors ... even before they are widened"
    _said(r"Our constants are within our errors of pyvisco's WLF fit of its \*\*published\*\* "
          r"shift factors .*?within the errors even before they are widened")
    assert all(abs(m - t) <= n for m, t, n in zip(moved, theirs, narrow, strict=True))
    # "ours differ from the published ones by up to 0.6 decade"
    (up_to,) = map(float, _said(r"from the published ones by up to ([\d.]+) decade"))
    order = np.argsort(temps)  # sweep by sweep: the published rows are the same 21 sets
    assert np.allclose(temps[order], sf.temperatures, atol=1.0)
    assert round(float(np.max(np.abs(sf.log_at - log_at[order]))), 1) == up_to
    # "pyvisco's WLF fit of our factors (88.4, 386 C) is within one of our errors of ours"
    f1, f2 = map(float, _said(r"pyvisco's WLF fit of \*our\* factors \(([\d.]+), (\d+) °C\) is "
                              r"within one of our errors of ours"))
    on_ours = _unweighted(sf.temperatures, sf.log_at, sf.reference)
    assert (round(on_ours[0], 1), round(on_ours[1])) == (f1, f2)
    assert all(abs(a - b) <= se for a, b, se in zip(on_ours, ours.values, ours.stderr, strict=True))
    # "chi-square per degree of freedom 26: it is 1.6 decades high at -50 C"
    chi, high = map(float, _said(r"chi-square per degree of freedom (\d+): it is ([\d.]+) decades "
                                 r"high at −50 °C"))
    assert round(ours.misfit) == chi
    coldest = int(np.argmin(sf.temperatures))
    off = _wlf(sf.temperatures[coldest], sf.reference, *ours.values) - sf.log_at[coldest]
    assert round(float(off), 1) == high
    # "our widened errors (+-11 %, +-12 %), where the propagated ones alone (+-2 %) would not"
    w1, w2, alone = map(float, _said(r"our widened errors \(±(\d+) %, ±(\d+) %\) say so, where the "
                                     r"propagated ones alone \(±(\d+) %\)"))
    rel = np.array(ours.stderr) / np.array(ours.values)
    assert np.round(100 * rel).tolist() == [w1, w2]
    assert np.round(100 * rel / math.sqrt(ours.misfit)).tolist() == [alone, alone]


def test_a_cubic_follows_the_shift_factors():
    (chi,) = map(float, _said(r"A cubic polynomial follows them closer \(`--shift poly`: "
                              r"chi-square per degree of freedom ([\d.]+)\), though not to within "
                              r"their errors either"))
    from ve_circuits.materials.tts import fit_shift

    sf, ours = _ours()
    cubic = fit_shift(sf, "poly", degree=3)
    assert round(cubic.misfit, 1) == chi
    assert 1 < cubic.misfit < ours.misfit / 3  # closer than WLF, not within the errors


@pytest.mark.slow  # pyvisco's master.get_aT takes ~11 s on these sweeps
def test_pyvisco_own_shift_routine_row():
    """The one row only pyvisco gives: its get_aT + fit_WLF, and how far its factors are
    from its published ones.  Skips when pyvisco (the `bench` extra) is not installed."""
    visco = pytest.importorskip("pyvisco", reason="pyvisco (the bench extra) is not installed: "
                                "the get_aT row of docs/materials.md is not recomputed")
    import warnings

    mod = _tts_tests()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = visco.load.file(str(mod.pyvisco_file("time_raw.csv", "t,E_relax,T,Set\ns,MPa,C,-\n")))
        df_raw, _, _ = visco.load.user_raw(raw, "time", "E")
        df_at, _ = visco.master.get_aT(df_raw, 3.0)
        _, c1, c2 = visco.shift.fit_WLF(3.0, df_at).values[0]
    row = _table()["pyvisco 2.1: `master.get_aT` + `shift.fit_WLF` (unweighted)"]
    assert row == pytest.approx((3.0, c1, c2), abs=0.06)
    (up_to,) = map(float, _said(r"its factors differ from its published ones by up to "
                                r"([\d.]+) decade"))
    temps, log_at = _published()
    theirs = df_at.sort_values("T")["log_aT"].to_numpy()
    assert round(float(np.max(np.abs(theirs - log_at[np.argsort(temps)]))), 2) == up_to
