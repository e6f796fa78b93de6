"""The numbers and trends the docs, the README and the notebooks' text state about results,
read from the files and recomputed (docs/claims.md lists every claim and where it is
checked).  Each test finds its sentence by a pattern, so a sentence that changes fails
here until the test is updated with it; the values are recomputed by a route written in the
test where one is cheap (harmonic balance or ``scipy.signal`` on the hand-written
transfer functions, ``numpy`` on the CSV), else by the package's own run, to keep the text
equal to what the code gives.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import numpy as np
import pytest
from scipy import signal

ROOT = Path(__file__).resolve().parents[2]
LOAD = ROOT / "netlists" / "data" / "polished_rod_load.csv"
LBF = 4.4482216152605  # N, the definition
KLBF = 1e3 * LBF
INCH = 0.0254  # m
# the paper's values, as netlists/kelvin.net and maxwell.net give them
M, K, K0, C0, W0 = 1.0, 4.0, 4.0, 0.2, 10.0


def _flat(relative: str) -> str:
    return " ".join((ROOT / relative).read_text(encoding="utf-8").split())


def _markdown(name: str) -> str:
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    return " ".join(" ".join(c.source for c in nb.cells if c.cell_type == "markdown").split())


def _number(text: str) -> float:
    return float(text.replace(",", ""))


def _said(pattern: str, text: str, where: str) -> tuple[float, ...]:
    found = re.search(pattern, text)
    assert found, f"{where}: the sentence /{pattern}/ is gone or changed: update this test"
    return tuple(_number(g) for g in found.groups())


def _load() -> tuple[np.ndarray, np.ndarray]:
    """The shipped load by numpy alone: time [s], load [lbf] (the header says lbf)."""
    lines = [ln for ln in LOAD.read_text().splitlines() if ln and not ln.startswith("#")]
    assert "lbf" in lines[0]
    data = np.array([[float(c) for c in ln.split(",")[:2]] for ln in lines[1:]])
    return data[:, 0], data[:, 1]


def _loops(samples: int = 4096) -> dict[str, np.ndarray]:
    """The models' periodic x(top) under the load in klbf, by harmonic balance on the
    hand-written transfer functions: Kelvin 1/(m s^2 + k (k0 + c0 s)/(k + k0 + c0 s)),
    Maxwell (c0 s + k0)/(m c0 s^3 + m k0 s^2 + c0 (k + k0) s + k k0)."""
    t, f = _load()
    period = t[-1] - t[0]
    grid = t[0] + np.arange(samples) * period / samples
    force = np.interp(grid, t, f) / 1e3
    s = 2j * np.pi * np.fft.rfftfreq(samples, period / samples)
    kelvin = 1 / (M * s**2 + K * (K0 + C0 * s) / (K + K0 + C0 * s))
    maxwell = (C0 * s + K0) / (M * C0 * s**3 + M * K0 * s**2 + C0 * (K + K0) * s + K * K0)
    spectrum = np.fft.rfft(force)
    return {name: np.fft.irfft(spectrum * h, samples)
            for name, h in (("Kelvin", kelvin), ("Maxwell", maxwell))}


# --- the paper's loops, their load and their units -------------------------------------

def test_the_load_file_is_what_every_text_says():
    t, f = _load()
    step = np.diff(t)
    period = t[-1] - t[0]
    for where, text in (("docs/simulation.md", _flat("docs/simulation.md")),):
        rate, num, den, spm, low, high = _said(
            r"(\d+) samples/s, T = (\d+)/(\d+) s \(([\d.]+) strokes/min\), ([\d,]+) to "
            r"([\d,]+) lbf", text, where)
        assert np.allclose(step, 1 / rate, atol=1e-6) and period == pytest.approx(num / den)
        assert spm == pytest.approx(60 / period, abs=0.005)
        assert (low, high) == (pytest.approx(f.min(), abs=0.5), pytest.approx(f.max(), abs=0.5))
    for name in ("paper_figures.ipynb", "kelvin_maxwell.ipynb"):
        low, high = _said(r"([\d,]+)–([\d,]+) lbf", _markdown(name), name)
        assert (low, high) == (pytest.approx(f.min(), abs=0.5), pytest.approx(f.max(), abs=0.5))
    spm, = _said(r"([\d.]+) strokes/min\)", _markdown("paper_figures.ipynb"), "paper_figures")
    assert spm == pytest.approx(60 / period, abs=0.05)
    low, high = _said(r"the card's ([\d.]+)–([\d.]+) klbf", _markdown("paper_figures.ipynb"),
                      "paper_figures")
    assert (low, high) == (pytest.approx(f.min() / 1e3, abs=0.05),
                           pytest.approx(f.max() / 1e3, abs=0.05))
    kn, = _said(r"under a load of about (\d+) kN", _flat("docs/simulation.md"), "simulation")
    assert kn == pytest.approx(np.mean(f) * LBF / 1e3, rel=0.05)


def test_the_loop_spans_in_readme_simulation_and_teaching():
    loops = _loops()
    stroke = {name: 85 * np.ptp(x) for name, x in loops.items()}  # inches
    newtons = stroke["Kelvin"] * KLBF / 1e6  # the load read in N, the model in SI: 1e6 m
    readme = _flat("README.md")
    kel, mx, big = _said(r"the loops span (\d+) in and (\d+) in, .*?span ([\d.]+)e6 m", readme,
                         "README.md")
    assert (kel, mx) == (pytest.approx(stroke["Kelvin"], abs=1),
                         pytest.approx(stroke["Maxwell"], abs=1))
    assert big == pytest.approx(newtons, abs=0.05)
    sim = _flat("docs/simulation.md")
    kel, mx = _said(r"85 × the displacement spans (\d+) in \(Kelvin\) and (\d+) in \(Maxwell\)",
                    sim, "docs/simulation.md")
    assert (kel, mx) == (pytest.approx(stroke["Kelvin"], abs=1),
                         pytest.approx(stroke["Maxwell"], abs=1))
    assert _said(r"would span ~([\d.]+)e6 m", sim, "simulation")[0] == pytest.approx(
        newtons, abs=0.05)
    assert _said(r"85 × its swing the (\d+) in", sim, "simulation")[0] == pytest.approx(
        stroke["Kelvin"], abs=1)
    for name in ("paper_figures.ipynb", "kelvin_maxwell.ipynb"):
        big, = _said(r"span[s]? (?:about |~)([\d.]+) × 10⁶ m", _markdown(name), name)
        assert big == pytest.approx(newtons, abs=0.05)
    low, high = _said(r"within the ~(\d+)–(\d+) in of long-stroke units",
                      _markdown("paper_figures.ipynb"), "paper_figures")
    assert low < min(stroke.values()) and max(stroke.values()) < high


def test_the_paper_values_in_the_notebooks_are_the_netlists():
    text = (ROOT / "netlists" / "kelvin.net").read_text() + (ROOT / "netlists" / "maxwell.net"
                                                              ).read_text()
    params = dict(re.findall(r"\b(m|k|k0|c0|W0)\s*=\s*([\d.]+)", text))
    assert {n: float(v) for n, v in params.items()} == {"m": M, "k": K, "k0": K0, "c0": C0,
                                                        "W0": W0}
    md = _markdown("paper_figures.ipynb")
    m, k, c0, w0 = _said(r"`m = ([\d.]+) kg`, `k = k0 = ([\d.]+) N/m`, `c0 = ([\d.]+) N·s/m`, "
                         r"`W0 = ([\d.]+) N`", md, "paper_figures")
    assert (m, k, c0, w0) == (M, K, C0, W0)
    end, = _said(r"`W0/k = ([\d.]+) m`", md, "paper_figures")
    assert end == W0 / K  # Maxwell: the arm's dashpot carries nothing at rest
    w0, = _said(r"A dead weight `W0 = ([\d.]+) N`", _markdown("kelvin_maxwell.ipynb"),
                "kelvin_maxwell")
    assert w0 == W0


def test_simulate_units_doc_numbers_are_hand_calculations():
    sim = _flat("docs/simulation.md")
    tonnes, = _said(r"is 1 klbf·s²/in, (\d+) t\)", sim, "simulation")
    assert tonnes == pytest.approx(KLBF / INCH / 1e3, abs=0.5)  # klbf*s^2/in in kg, / 1000
    k, f, x = _said(r"A spring of ([\d.]+) klbf/in pushed by a series rising to ([\d.]+) klbf "
                    r"stretches ([\d.]+) in", sim, "simulation")
    assert x == f / k
    low, high = _said(r"the load between ([\d.]+) and ([\d.]+) klbf", sim, "simulation")
    _, load = _load()
    assert (low, high) == (pytest.approx(load.min() / 1e3, abs=0.05),
                           pytest.approx(load.max() / 1e3, abs=0.05))


# --- the dead-weight responses ------------------------------------------------------------

def test_simulation_md_maxwell_consistent_start_table():
    """First peaks of x(top) under W0 from rest: the netlist's (x/F = (c0 s + k0)/D) and the
    paper's form without the F' term (x/F = k0/D), D = m c0 s^3 + m k0 s^2 + c0 (k+k0) s + k k0."""
    sim = _flat("docs/simulation.md")
    consistent, dropped, at, gap = _said(
        r"u''\(0\+\) = W0/m\) \| ([\d.]+) m \| — \| \| paper's form, F' term dropped, u''\(0\) "
        r"= 0 \| ([\d.]+) m \(exact, t = ([\d.]+) s\) \| ([\d.]+) m \|", sim, "simulation")
    den = [M * C0, M * K0, C0 * (K + K0), K * K0]
    t = np.linspace(0, 30, 60001)
    _, full = signal.step(([W0 * C0, W0 * K0], den), T=t)
    _, without = signal.step(([W0 * K0], den), T=t)

    def first_peak(y):
        i = int(np.argmax(np.diff(np.sign(np.diff(y))) < 0)) + 1
        return y[i], t[i]

    assert consistent == pytest.approx(first_peak(full)[0], abs=5e-4)
    assert (dropped, at) == (pytest.approx(first_peak(without)[0], abs=5e-4),
                             pytest.approx(first_peak(without)[1], abs=5e-4))
    assert gap == pytest.approx(np.abs(full - without).max(), abs=0.005)


def test_tutorial_poles_decay_and_end_value():
    text = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    params = dict(re.findall(r"(\w+)=([\d.]+)", re.search(r"\.param (.*)", text).group(1)))
    m, k, c, w = (float(params[n]) for n in ("m", "k", "c", "W"))
    flat = " ".join(text.split())
    re_, im_, inv, tau = _said(r"The poles `(-[\d.]+) ± ([\d.]+)j`: it rings at about [\d.]+ "
                               r"rad/s and the ringing decays with the time constant `1/([\d.]+) "
                               r"= ([\d.]+) s`", flat, "tutorial")
    poles = np.roots([m, c, k])
    assert re_ == pytest.approx(poles[0].real, abs=5e-3)
    assert im_ == pytest.approx(abs(poles[0].imag), abs=5e-3)
    assert inv == -re_ and tau == pytest.approx(-1 / poles[0].real)
    t_end, decays = _said(r"over (\d+) s \((\w+) decay times\)", flat.replace("eight", "8"),
                          "tutorial")
    assert decays == pytest.approx(t_end / tau)
    end, = _said(r"overshoots and settles at `W/k = ([\d.]+) m`", flat, "tutorial")
    assert end == w / k
    zeta = c / (2 * np.sqrt(k * m))
    assert zeta < 1  # it overshoots: underdamped, by 1 + exp(-pi zeta / sqrt(1 - zeta^2))
    assert np.exp(-t_end / tau) < 1e-3  # and has settled by t_end


# --- periodic steady state and energy (docs/simulation.md) --------------------------------

@pytest.mark.slow
def test_periodic_state_agrees_with_a_long_run_and_the_energy_closes():
    from ve_circuits.netlist.parser import read_netlist
    from ve_circuits.timedomain.energy import energy_balance, loop_area
    from ve_circuits.timedomain.timeresponse import load_series, periodic_response, simulate

    sim = _flat("docs/simulation.md")
    agree, = _said(r"It agrees with the last period of a long simulation to (1e-\d+)", sim,
                   "simulation")
    per_cycle, = _said(r"equals the energy dissipated per cycle \(to (1e-\d+)\)", sim,
                       "simulation")
    area, dt = _said(r"\((1e-\d+) relative at dt = ([\d.]+) s for the shipped load\)", sim,
                     "simulation")
    closes, = _said(r"the balance .*? is a real check \(it closes to ~(1e-\d+)\)", sim,
                    "simulation")
    net = read_netlist(ROOT / "netlists" / "kelvin.net")
    load = load_series(LOAD, periodic=True)
    p = periodic_response(net, outputs=["x(top)", "f(F1)"], inputs={"F1": load}, dt=dt)
    periods = 100  # the slowest decay time is 40 s: 100 periods are 23 of them
    long = simulate(net, outputs=["x(top)"], inputs={"F1": load}, t_end=periods * load.period,
                    dt=dt)
    shifted = long.t - (periods - 1) * load.period  # the last period, on the periodic grid
    at = np.searchsorted(shifted, p.t - 1e-9)
    common = np.abs(shifted[np.minimum(at, shifted.size - 1)] - p.t) < 1e-9
    assert common.sum() > 200  # the load's knots (30 a second) are on both grids
    gap = long["x(top)"][at[common]] - p["x(top)"][common]
    assert np.abs(gap).max() <= agree * np.abs(p["x(top)"]).max()
    e = energy_balance(p)
    assert e.relative_residual <= 10 * closes
    work, lost = float(e.total_work[-1]), float(e.total_dissipated[-1])  # over one period
    assert abs(work - lost) <= per_cycle * abs(lost)
    exact = abs(lost)
    shoelace = abs(loop_area(p["x(top)"], -p["f(F1)"]))
    assert abs(shoelace / exact - 1) <= 3 * area


# --- teaching.md and analogies.md --------------------------------------------------------

def test_teaching_counts_the_notebooks():
    said = re.search(r"\b(\w+) notebooks, listed in the README", _flat("docs/teaching.md"))
    words = {"five": 5, "six": 6, "seven": 7}
    assert said and words[said.group(1).lower()] == len(list((ROOT / "notebooks").glob(
        "*.ipynb")))


def test_analogies_mode_frequency_of_the_paper_models():
    w_k, w_m, t_end, dt, e_k, e_m = _said(
        r"their lightly damped modes at `ω ≈ ([\d.]+) rad/s`, Kelvin, and `([\d.]+) rad/s`, "
        r"Maxwell; (\d+) s, (\d+) ms\) that is about (\de-\d) and (\de-\d) of the mode's",
        _flat("docs/analogies.md"), "analogies")
    kelvin = np.roots([M * C0, M * (K + K0), C0 * K, K * K0])
    maxwell = np.roots([M * C0, M * K0, C0 * (K + K0), K * K0])
    for said, roots, bound in ((w_k, kelvin, e_k), (w_m, maxwell, e_m)):
        omega = max(abs(r.imag) for r in roots)
        assert said == pytest.approx(omega, abs=0.005)
        error = t_end * (dt * 1e-3) ** 2 * omega**3 / 12  # the text's trapezoidal estimate
        assert bound == pytest.approx(error, rel=0.1)


# --- the pump (docs/pump.md) ----------------------------------------------------------

@pytest.mark.slow
def test_pump_table_model_columns_and_energy():
    """The model columns of the typical-well table (PPRL / MPRL) at each speed and the
    energy paragraph, recomputed by the package (2000 steps a stroke, the default; the
    energy at 1,000 as the text says); the hand columns are tested in test_predict.py."""
    from ve_circuits.pump.predict import HP, card_energy, example_well, predict_card

    doc = (ROOT / "docs" / "pump.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| \**([\d.]+)(, c = ([\d.]+))?\** \| [\d.]+ \| \**([\d,]+) [/(].*?\| "
                      r"\**([\d,]+) [/(]", doc, flags=re.M)
    assert len(rows) == 7, rows
    for spm, _, damping, pprl, mprl in rows:
        changes = {"spm": float(spm)} | ({"damping": float(damping)} if damping else {})
        card = predict_card(example_well(**changes))
        assert _number(pprl) == pytest.approx(card.surface_load.max() / LBF, abs=1)
        assert _number(mprl) == pytest.approx(card.surface_load.min() / LBF, abs=1)
    flat = " ".join(doc.split())
    imbalance, hp, area, pump, rods = _said(
        r"it closes to ([\d.]+e-\d+) at 1,000 steps for the full pump.*?The typical well "
        r"takes ([\d.]+) hp at the polished rod \(a surface card of ([\d,]+) in·lbf\), gives "
        r"([\d.]+) hp to the pump and loses ([\d.]+) hp in the rods", flat, "pump")
    e = card_energy(predict_card(example_well(), steps=1000))
    assert abs(e.imbalance) == pytest.approx(imbalance, rel=0.05)
    assert (hp, pump, rods) == (pytest.approx(e.surface_power / HP, abs=0.005),
                                pytest.approx(e.pump_power / HP, abs=0.005),
                                pytest.approx(e.rod_dissipation / e.period / HP, abs=0.005))
    assert area == pytest.approx(e.surface_work / (INCH * LBF), abs=1)


@pytest.mark.slow
def test_pump_grid_steps_change_the_loads_as_the_text_says():
    from ve_circuits.pump.predict import example_well, predict_card

    flat = _flat("docs/pump.md")
    typical, slow_bound, slow_spm = _said(
        r"1000 and 4000 give the same peak and minimum loads to (\de-\d) for the typical well "
        r"at 6.4 SPM, to (\de-\d) at (\d) SPM", flat, "pump")
    for spm, bound in ((6.4, typical), (slow_spm, slow_bound)):
        coarse, fine = (predict_card(example_well(spm=spm), steps=n).surface_load
                        for n in (1000, 4000))
        worst = max(abs(coarse.max() / fine.max() - 1), abs(coarse.min() / fine.min() - 1))
        assert worst <= bound and (spm == 6.4 or worst > typical)  # 8e-4 is not 2e-4


# --- the card classifier's pasted results (docs/wells.md) --------------------------------

def _confusion_blocks(text: str) -> list[tuple[tuple[float, ...], np.ndarray, int, float]]:
    """Each pasted classifier result: (right, total, percent), the matrix, the number of
    'not generated' lines after it, the worst fillage difference [%]."""
    out = []
    for head in re.finditer(r"(\d+) of (\d+) cards classified correctly \(([\d.]+)%\)", text):
        rest = text[head.end():]
        rows = []
        for line in rest.splitlines()[1:]:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if line.startswith("| true") or line.startswith("|---") or not line.strip():
                continue
            if not line.startswith("|"):
                break
            rows.append([int(c) for c in cells[1:]])
        block = rest.split("fillage of", 1)
        missing = block[0].count("- not generated:")
        worst = float(re.match(r" (\d+) intake-limited cards: worst \|reported - "
                               r"travelling-valve opening\| = ([\d.]+)%", block[1]).group(2))
        out.append((tuple(float(g) for g in head.groups()), np.array(rows), missing, worst))
    return out


def test_wells_classifier_results_add_up_as_the_text_reads_them():
    """The pasted output of benchmarks/card_classes.py (355 + 158 generated cards: minutes,
    not rerun here): its counts, percentages, missing cards and the sentences that quote
    them agree with the tables."""
    doc = (ROOT / "docs" / "wells.md").read_text(encoding="utf-8")
    (tuning, held) = _confusion_blocks(doc)
    for (right, total, percent), matrix, missing, _ in (tuning, held):
        assert matrix.shape == (10, 10)
        assert np.trace(matrix) == right and matrix.sum() == total
        assert percent == pytest.approx(100 * right / total, abs=0.05)
        per_class = matrix.sum(axis=1)
        assert per_class.max() * 10 - per_class.sum() == missing  # the not-generated ones
    flat = " ".join(doc.split())
    said = _said(r"\*\*not generated\*\*: (\d+) cards of the tuning grid and (\d+) of the "
                 r"held-out one", flat, "wells")
    assert said == (tuning[2], held[2])
    within = _said(r"within ([\d.]+) % \((\d+) tuning cards\) and ([\d.]+) % \((\d+) held-out "
                   r"cards\)", flat, "wells")
    assert within[0] == round(tuning[3], 1) and within[2] == round(held[3], 1)
    names = ["full", "pound", "gas", "tv_leak", "sv_leak", "tag_up", "tag_down", "unanchored",
             "worn_barrel", "parted"]
    tm, hm = tuning[1], held[1]
    ix = names.index
    said = _said(r"unanchored tubing given as full pump\*\* \((\d+) tuning cards", flat, "wells")
    assert said[0] == tm[ix("unanchored"), ix("full")]
    said = _said(r"standing-valve leak given as full pump\*\* \((\d+) tuning \+ (\d+) "
                 r"held-out card", flat, "wells")
    assert said == (tm[ix("sv_leak"), ix("full")], hm[ix("sv_leak"), ix("full")])
    off = (tm.sum() - np.trace(tm)) + (hm.sum() - np.trace(hm))
    assert off == 3 + 1 + 1  # every confusion is one of the two explained


def test_pump_table_percentages_are_the_ratios_of_its_own_columns():
    """Every 'A / B (+x %)' of docs/pump.md's typical-well table: x = 100 (A/B - 1), with A
    the model column (or the row's first number), B the hand estimate."""
    doc = (ROOT / "docs" / "pump.md").read_text(encoding="utf-8")
    block = doc.split("| SPM | N/N_o | PPRL model / Mills / rod-wave [lbf]", 1)[1]
    table = [ln for ln in block.split("\n\n", 1)[0].splitlines()[2:] if ln.startswith("| ")]
    assert len(table) == 7
    checked = 0
    for line in table:
        for cell in line.replace("*", "").split("|")[3:]:
            numbers = re.findall(r"([\d,.]+)(?: \(([+−-][\d.]+) %\))?", cell.strip())
            model = _number(numbers[0][0]) if numbers and numbers[0][0] else None
            for value, pct in numbers[1:] if numbers and not numbers[0][1] else []:
                if pct:
                    expected = 100 * (model / _number(value) - 1)
                    assert float(pct.replace("−", "-")) == pytest.approx(expected, abs=0.051), line
                    checked += 1
    assert checked >= 20


# --- the example cards and their fits (docs/fitting.md) ------------------------------------

def test_fitting_example_cards_are_as_described():
    """Samples, rate, period and load range by numpy on the CSV (in lbf, as its header says)."""
    flat = _flat("docs/fitting.md")
    samples, rate, spm, period = _said(r"(\d+) samples at (\d+) samples/s over one stroke at "
                                       r"([\d.]+) strokes/min \(T = ([\d.]+) s", flat, "fitting")
    low, high = _said(r"Loads ([\d,]+)–([\d,]+) lbf\. No noise", flat, "fitting")
    lines = [ln for ln in (ROOT / "netlists/data/cards/rodstring_20seg.csv").read_text()
             .splitlines() if ln and not ln.startswith("#")]
    header = lines[0].lower()
    assert "lbf" in header or "load" in header
    data = np.array([[float(c) for c in ln.split(",")[:3]] for ln in lines[1:]])
    assert data.shape[0] == samples
    assert np.allclose(np.diff(data[:, 0]), 1 / rate, atol=1e-6)
    assert period == pytest.approx(60 / spm, abs=1e-3)
    assert samples / rate == pytest.approx(period, abs=1.5 / rate)  # one stroke, open at its end
    assert (low, high) == (round(data[:, 2].min(), -2), round(data[:, 2].max(), -2))


@pytest.mark.slow
def test_fitting_kelvin_fits_of_the_example_cards():
    """The Kelvin row of the table and the kelvin_known recovery, by the package's fit (the
    figures the text quotes from its report)."""
    import ve_circuits as vc

    flat = _flat("docs/fitting.md")
    nrmse, r2, rms, aic = _said(r"\| Kelvin \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) in \| −([\d.]+) "
                                r"\| yes \|", flat, "fitting")
    inflated, = _said(r"standard errors are inflated ×(\d+) for that", flat, "fitting")
    kel = vc.read_netlist(ROOT / "netlists" / "kelvin.net")
    report = vc.fit_card(kel, vc.read_card(ROOT / "netlists/data/cards/rodstring_20seg.csv"),
                         free=["m", "c0", "k0"]).report()
    got = re.search(r"NRMSE ([\d.]+) \(RMS ([\d.]+) in .*?R\^2 ([\d.]+)\s+AIC (-[\d.]+)", report,
                    flags=re.S)
    assert float(got.group(1)) == pytest.approx(nrmse, abs=5e-6)
    assert float(got.group(3)) == pytest.approx(r2, abs=5e-6)
    assert float(got.group(2)) == pytest.approx(rms, abs=0.005)
    assert float(got.group(4)) == pytest.approx(-aic, abs=0.05)
    assert "identifiable: yes" in report
    variance = float(re.search(r"variance x([\d.]+) \(ar1", report).group(1))
    assert inflated == round(np.sqrt(variance))
    said = _said(r"the fit returns `m = ([\d.]+) ± ([\d.]+)`, `c0 = ([\d.]+) ± ([\d.]+)`, "
                 r"`k0 = ([\d.]+) ± ([\d.]+)` \(the true values lie inside the 99 % intervals\), "
                 r"NRMSE (\d+\.\d+) \(the noise level\), residual autocorrelation (\d+\.\d+)", flat,
                 "fitting")
    known = vc.fit_card(kel, vc.read_card(ROOT / "netlists/data/cards/kelvin_known.csv"),
                        free=["m", "c0", "k0"]).report()
    for i, (name, true) in enumerate((("m", 0.5), ("c0", 2.0), ("k0", 3.0))):
        value, err = (float(g) for g in re.search(
            rf"^\s+{name}\s+([\d.]+)\s+([\d.]+)", known, flags=re.M).groups())
        assert said[2 * i] == pytest.approx(value, abs=10 ** -(len(str(said[2 * i])) - 2))
        assert said[2 * i + 1] == pytest.approx(err, rel=0.05)
        assert abs(value - true) < 2.576 * err  # inside the 99 % interval
    nrmse_known = float(re.search(r"NRMSE ([\d.]+)", known).group(1))
    lag = float(re.search(r"lag-1 autocorrelation ([\d.]+)", known).group(1))
    assert said[6] == pytest.approx(nrmse_known, abs=5e-5) and said[7] == pytest.approx(lag,
                                                                                        abs=5e-3)


def test_the_fast_extra_speedup_quoted_is_the_benchmark_table():
    """README and docs/engines.md quote the [fast] extra's speed-up; it is the ratio of the
    pure-Python and gmpy2 columns of benchmarks/README.md's Ground types table (a
    measurement, dated there: the quote must be that table's, not a time of its own)."""
    bench = (ROOT / "benchmarks" / "README.md").read_text(encoding="utf-8")
    table = bench.split("| N | pure Python | python-flint 0.9 | gmpy2 2.3 |", 1)[1]
    rows = re.findall(r"^\| (\d+) \| ([\d.]+) s \| ([\d.]+) s \| ([\d.]+) s \|$", table, re.M)
    ratios = [float(pure) / float(gmpy) for _, pure, _, gmpy in rows]
    assert len(ratios) == 3
    low, high = _said(r"transfer functions (\d+)-(\d+)x faster", _flat("README.md"), "README")
    assert (low, high) == (int(min(ratios)), round(max(ratios)))
    low, high = _said(r"measured ([\d.]+)-([\d.]+)x faster on", _flat("docs/engines.md"),
                      "engines")
    assert (low, high) == (round(min(ratios), 1), round(max(ratios), 1))


def test_symbolic_md_term_count_at_five_segments():
    """docs/symbolic.md: 571 denominator terms at N = 5, counted here by expanding the
    tridiagonal determinant's recurrence by hand, D_i = a_i D_(i-1) - k_(i-1)^2 D_(i-2),
    a_i = m_i s^2 + c_i s + k_(i-1) + k_i (the 413,403 at N = 10 take the package 24 s: not
    rerun)."""
    import sympy as sp

    said = re.search(r"the N-segment rod string has ([\d,]+) denominator terms at N = (\d+)",
                     _flat("docs/symbolic.md"))
    assert said, "docs/symbolic.md's term count changed"
    terms, n = _number(said.group(1)), int(said.group(2))
    s = sp.Symbol("s")
    m, c, k = (sp.symbols(f"{x}1:{n + 1}") for x in "mck")
    a = [m[i] * s**2 + c[i] * s + k[i] + (k[i - 1] if i else 0) for i in range(n)]
    det = [sp.Integer(1), a[0]]
    for i in range(1, n):
        det.append(sp.expand(a[i] * det[-1] - k[i - 1] ** 2 * det[-2]))
    assert len(sp.Add.make_args(det[-1])) == terms


def test_wells_kinematics_of_the_by_position_card():
    """docs/wells.md: the by-position card re-timed with the crank law against the harmonic
    default (the package's downhole card of the shipped file, both ways)."""
    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.downhole import downhole_card
    from ve_circuits.wells.line import Damping
    from ve_circuits.wells.rodstring import read_rods

    said = re.search(r"\(`--kinematics (crank:[\d.,]+)`\) gives a fluid load of ([\d,]+) lbf, "
                     r"with the harmonic default ([\d,]+) lbf \((\d+) % lower, and a (\d+) lbf "
                     r"lower plateau instead of (\d+)\)", _flat("docs/wells.md"))
    assert said, "docs/wells.md's sentence on the by-position card's kinematics changed"
    kinematics = said.group(1)
    law, harmonic, percent, plateau, crank_plateau = (_number(g) for g in said.groups()[1:])
    rods = read_rods(ROOT / "netlists/data/rods/rodstring_20seg.toml")
    path = ROOT / "netlists/data/cards/formats/crank_by_position.csv"
    cards = {k: downhole_card(read_card(path, **({"kinematics": k} if k else {})), rods,
                              damping=Damping("viscous", c=0.4)) for k in (None, kinematics)}
    fluid = {k: dh.fluid_load / LBF for k, dh in cards.items()}
    lower = {k: dh.load_levels()[0] / LBF for k, dh in cards.items()}
    assert (law, harmonic) == (round(fluid[kinematics]), round(fluid[None]))
    assert percent == round(100 * (1 - fluid[None] / fluid[kinematics]))
    assert (plateau, crank_plateau) == (round(lower[None]), round(lower[kinematics]))


def test_wells_wave_speed_paragraph_by_hand():
    """docs/wells.md: steel's bar speed sqrt(E/rho) at 30.5e6 psi and 490 lb/ft^3; the
    couplings' extra mass per foot from the table's own columns; 7/8 in with couplings."""
    flat = _flat("docs/wells.md")
    bar, = _said(r"with E = 30.5e6 psi and 490 lb/ft\^3, is ([\d,]+) ft/s", flat, "wells")
    low, high = _said(r"carries (\d+)-(\d+) % more mass per foot", flat, "wells")
    seven_eighths, = _said(r"([\d,]+) ft/s for 7/8 in, the field's figure", flat, "wells")
    g = 9.80665 / 0.3048  # ft/s^2
    modulus = 30.5e6 * 144  # lbf/ft^2
    assert bar == round(np.sqrt(modulus * g / 490))
    rows = re.findall(r"^\| ([\d /]+) \| ([\d.]+) \| ([\d.]+) \| [\d,]+ \|$",
                      (ROOT / "docs" / "wells.md").read_text(encoding="utf-8"), re.M)
    extra = [100 * (float(w) / float(b) - 1) for _, w, b in rows]
    assert len(rows) >= 6 and low <= min(extra) and max(extra) <= high + 0.5
    area = np.pi / 4 * (0.875 / 12) ** 2  # ft^2
    assert seven_eighths == round(np.sqrt(modulus * area * g / 2.224))


def test_wells_rodstring_console_shows_what_the_command_prints(tmp_path):
    """The documented `ve-circuits rodstring` command, run in a fresh folder (by the CLI's
    main, in this process): every line shown under it is printed, in order ('...' skips)."""
    import contextlib
    import io
    import os
    import shlex

    from ve_circuits.cli import main

    text = (ROOT / "docs" / "wells.md").read_text(encoding="utf-8")
    block = re.search(r"```console\n\$ (ve-circuits rodstring [^\n]+)\n(.*?)```", text, re.S)
    assert block, "docs/wells.md's rodstring example changed"
    (tmp_path / "netlists").symlink_to(ROOT / "netlists")
    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(shlex.split(block.group(1))[1:])
    finally:
        os.chdir(here)
    assert code == 0, err.getvalue()
    printed = (out.getvalue() + err.getvalue()).splitlines()
    at = 0
    for line in block.group(2).splitlines():
        if line.strip() == "...":
            continue
        while at < len(printed) and printed[at] != line:
            at += 1
        assert at < len(printed), f"not printed (in this order): {line!r}"
        at += 1
