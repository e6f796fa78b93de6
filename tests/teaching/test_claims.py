"""What the notebooks and docs say about their figures, checked by independent means.

The six sentences that contradicted their figures (issue 23) each have a test: the fact
computed here by another route (the periodic steady state by harmonic balance on the
hand-written transfer function, step responses from hand-written polynomials), and the
notebook's text checked to say it, or no longer to say the contrary.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import numpy as np
import pytest
from scipy import signal

from ve_circuits.figures import KLBF
from ve_circuits.teaching import loop_crossings
from ve_circuits.timedomain.timeresponse import load_series

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
LOAD = ROOT / "netlists" / "data" / "polished_rod_load.csv"


def _text(name: str, kind: str | None = None) -> str:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    return "\n".join(c.source for c in nb.cells if kind is None or c.cell_type == kind)


def _kelvin_loop(m=1.0, k=4.0, k0=4.0, c0=0.2, samples=2**14):
    """The paper's x85 Kelvin loop (load in klbf) by harmonic balance: x_n = H(j n w0) F_n,
    with u/F = 1/(m s^2 + K(s)), K(s) = k (k0 + c0 s)/(k + k0 + c0 s) (k in series with the
    Kelvin unit), written by hand."""
    load = load_series(LOAD, periodic=True)
    t = np.arange(samples) * load.period / samples
    force = np.asarray(load.evaluate(t)) / KLBF
    w = 2 * np.pi * np.fft.rfftfreq(samples, load.period / samples)
    s = 1j * w
    stiffness = k * (k0 + c0 * s) / (k + k0 + c0 * s)
    return t, 85 * np.fft.irfft(np.fft.rfft(force) / (m * s**2 + stiffness), samples), force


def test_fig6_a_smaller_mass_moves_the_peak_later_not_left():
    t, before, _ = _kelvin_loop()
    _, after, _ = _kelvin_loop(m=0.8)
    shift = t[np.argmax(after)] - t[np.argmax(before)]
    assert shift > 5 * (t[1] - t[0])  # later, by ~0.01 s, many samples of this grid
    text = _text("paper_figures.ipynb")
    assert "the peak moves left" not in text
    assert "moves the peak *later*" in text and 'up="moves later"' in text


def test_fig6_a_larger_k0_lowers_the_end_displacement():
    _, before, _ = _kelvin_loop()
    _, after, _ = _kelvin_loop(k0=8.0)
    assert after[-1] < 0.8 * before[-1]  # 437 -> 327 in
    text = _text("paper_figures.ipynb")
    assert "*lowers* the displacement" in text
    assert '"drops" in said["larger k0"]' in text  # the notebook asserts it next to the figure


def test_fig2_the_kelvin_model_has_not_settled_at_30_s():
    """u2/F = k/(c0 m s^3 + m (k + k0) s^2 + c0 k s + k k0), paper values, W0 = 10."""
    m, k, k0, c0, w0 = 1.0, 4.0, 4.0, 0.2, 10.0
    den = [c0 * m, m * (k + k0), c0 * k, k * k0]
    tau = 1 / min(-np.roots(den).real)
    assert tau == pytest.approx(40, rel=1e-3)
    t = np.linspace(0, 5 * tau, 20001)
    _, y = signal.step(([w0 * k], den), T=t)
    late = np.abs(y[(t >= 25) & (t <= 30)] - w0 / k0).max()
    assert late > 1.0  # still swinging +-1.3 m at 30 s: "settles" in that window is false
    assert np.abs(y[t >= 5 * tau - 5] - w0 / k0).max() < 0.05 * w0 / k0
    fig2 = _text("paper_figures.ipynb")
    assert "It settles, slowly" not in fig2 and "t_end=5 * tau" in fig2


def test_exercise_2_does_not_say_the_kelvin_loop_never_crosses_itself():
    _, x, force = _kelvin_loop(samples=2048)
    assert loop_crossings(x, force) >= 1  # Fig. 4b crosses itself
    text = _text("exercises.ipynb")
    assert "does not" not in text.split("## Exercise 2")[1].split("## Exercise 3")[0]
    assert "loop_crossings(loop.x, loop.load)" in text


@pytest.mark.slow
def test_materials_notebook_does_not_state_a_time_it_does_not_print(tmp_path):
    """The creep example's data as the notebook makes it (spring and two Kelvin units, 10
    and 1000 min, 1 % noise):
    two units win and their times are near the true ones, as the sentence says; the
    sentence no longer gives 585 s (the run printed 615 s)."""
    from ve_circuits.materials.data import read_material_data, write_material_data
    from ve_circuits.materials.fit import fit_prony

    text = _text("materials.ipynb", "markdown")
    assert "585 s" not in text and "near the true 10 min and 1000 min" in text
    rng = np.random.default_rng(1)  # the notebook's noise: its DMA example draws 2 x 33 first
    rng.standard_normal(66)
    tm = np.logspace(-1, 4, 41)
    jd = (1 / 2 + (1 - np.exp(-tm / 10)) + (1 - np.exp(-tm / 1000)) / 0.5) * np.exp(
        0.01 * rng.standard_normal(tm.size))
    path = tmp_path / "creep.csv"
    write_material_data(path, "t [min], J [1/GPa]", [tm, jd])
    fit = fit_prony(read_material_data(path))
    assert fit.arms == 2
    times = sorted(v for n, v in zip(fit.names, fit.fit.values, strict=True)
                   if n.startswith("lambda"))
    assert times[0] == pytest.approx(600, rel=0.2) and times[1] == pytest.approx(6e4, rel=0.2)


def test_readme_lists_every_notebook_one_line_each():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        lines = [ln for ln in readme.splitlines() if re.match(rf"- `{path.name}` — ", ln)]
        assert len(lines) == 1, path.name


def test_docs_loop_spans_are_the_computed_ones():
    """docs/teaching.md's 331 in (Kelvin) and 362 in (Maxwell): recomputed, Kelvin by
    harmonic balance here, both by the package's paper_loop."""
    from ve_circuits.figures import paper_loop
    from ve_circuits.netlist.parser import read_netlist

    doc = (ROOT / "docs" / "teaching.md").read_text(encoding="utf-8")
    said = re.search(r"spans (\d+) in \(([\d.]+) m, Kelvin\) and (\d+) in \(([\d.]+) m, "
                     r"Maxwell\)", doc.replace("\n", " "))
    assert said, "the sentence with the spans is gone"
    _, x, _ = _kelvin_loop()
    assert float(said.group(1)) == pytest.approx(x.max() - x.min(), abs=1)
    maxwell = paper_loop(read_netlist(ROOT / "netlists" / "maxwell.net"), LOAD)
    assert float(said.group(3)) == pytest.approx(maxwell.stroke_in, abs=1)
    assert float(said.group(4)) == pytest.approx(maxwell.stroke_m, abs=0.05)
    flat = " ".join(doc.split())
    newtons = re.search(r"the magnified loop spans about ([\d.]+) × 10⁶ m", flat)
    assert newtons and float(newtons.group(1)) == pytest.approx(
        (x.max() - x.min()) * KLBF / 1e6, abs=0.05)  # the load read in N, the model in SI
    card = re.search(r"inside a ([\d.]+)–([\d.]+) klbf card", flat)
    _, _, force = _kelvin_loop()
    assert card and (float(card.group(1)), float(card.group(2))) == (
        pytest.approx(force.min(), abs=0.05), pytest.approx(force.max(), abs=0.05))


def test_docs_say_where_the_papers_rules_do_not_hold_with_the_computed_numbers():
    """docs/teaching.md: the peak 0.01 s later for m = 0.8, the end displacement 437 -> 327
    in for k0 = 8, decay time 40 s, +-1.3 m at 30 s about 2.5 m, settled over 200 s."""
    doc = " ".join((ROOT / "docs" / "teaching.md").read_text(encoding="utf-8").split())
    patterns = (r"it moves it later, by ([\d.]+) s;", r"it lowers it \(about (\d+) → (\d+) in\)",
                r"decay time \((\d+) s\): at 30 s `u2` still swings ±([\d.]+) m about its "
                r"end value ([\d.]+) m", r"five decay times \((\d+) s\)")
    found = [re.search(p, doc) for p in patterns]
    said = None if not all(found) else re.match(
        r"(.*) (.*) (.*) (.*) (.*) (.*) (.*)", " ".join(g for f in found for g in f.groups()))
    assert said, "the paragraph on the paper's rules changed: update this test"
    t, base, _ = _kelvin_loop()
    _, light, _ = _kelvin_loop(m=0.8)
    _, stiff, _ = _kelvin_loop(k0=8.0)
    assert float(said.group(1)) == pytest.approx(t[np.argmax(light)] - t[np.argmax(base)],
                                                 abs=0.002)
    assert float(said.group(2)) == pytest.approx(base[-1], abs=1)
    assert float(said.group(3)) == pytest.approx(stiff[-1], abs=1)
    den = [0.2, 8.0, 0.8, 16.0]  # c0 m, m (k + k0), c0 k, k k0 at the paper's values
    tau = 1 / min(-np.roots(den).real)
    assert float(said.group(4)) == pytest.approx(tau, abs=0.5)
    tt = np.linspace(0, 30, 6001)
    _, y = signal.step(([40.0], den), T=tt)  # W0 k = 40
    assert float(said.group(5)) == pytest.approx(np.abs(y[tt >= 25] - 2.5).max(), abs=0.05)
    assert float(said.group(6)) == 10 / 4 and float(said.group(7)) == pytest.approx(5 * tau, abs=1)
