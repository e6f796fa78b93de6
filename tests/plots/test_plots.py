"""Plots: no backend chosen at import, axes returned with labels, readable PNG files written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits import plots
from ve_circuits.errors import AnalysisError
from ve_circuits.figures import FIGURE_NAMES, prepare_folder, write_demo_figures
from ve_circuits.netlist.parser import read_netlist
from ve_circuits.timedomain.timeresponse import simulate

NETS = Path(__file__).resolve().parents[2] / "netlists"


@pytest.mark.slow
def test_import_chooses_no_backend():
    # In a fresh interpreter with no MPLBACKEND, importing the plotting modules
    # must leave the backend to matplotlib: a notebook's inline backend is only
    # kept if nobody calls matplotlib.use("Agg").
    modules = ["ve_circuits.plots", "ve_circuits.wells.fit_plots", "ve_circuits.figures",
               "ve_circuits.drawing"]
    code = (f"import matplotlib, importlib; [importlib.import_module(m) for m in {modules!r}]; "
            "print(matplotlib.rcParams._get_backend_or_none())")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "None"


def test_functions_return_what_they_drew_on():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    assert plots.plot_time([0, 1], {"x(a)": [0, 1]}, ax=ax) is ax
    assert plots.plot_loop([0, 1, 0], [0, 1, 1], ax=ax) is ax
    assert plots.plot_pole_zero(([1.0], [1.0, 1.0]), ax=ax) is ax
    pair = Figure().subplots(2, 1)
    assert plots.plot_bode(([1.0], [1.0, 1.0]), ax=pair) is pair


def test_time_and_response(tmp_path):
    r = simulate(read_netlist(NETS / "kelvin.net"), outputs=["x(mid)", "x(top)"], t_end=5.0)
    ax = plots.plot_response(r)
    assert ax.get_xlabel() == "time t [s]"
    assert ax.get_ylabel() == "displacement [m]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["x(mid) [m]", "x(top) [m]"]
    path = plots.save(ax, tmp_path / "r.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_loop_scale_and_labels():
    theta = np.linspace(0, 2 * np.pi, 50)
    ax = plots.plot_loop(np.cos(theta), np.sin(theta), scale=85, label="model")
    assert ax.get_xlabel() == "85 × displacement [m]"
    assert ax.get_ylabel() == "load [N]"
    x = ax.lines[0].get_xdata()
    assert x.max() == pytest.approx(85.0)
    assert x[0] == x[-1]  # closed


def test_bode_and_pole_zero():
    # x(top)/F of a mass-spring-dashpot: 1/(s^2 + 0.4 s + 4)
    mag, ph = plots.plot_bode(([1.0], [1.0, 0.4, 4.0]), title="bode")
    w = mag.lines[0].get_xdata()
    db = mag.lines[0].get_ydata()
    h = 1 / ((1j * w) ** 2 + 0.4j * w + 4)
    assert np.allclose(db, 20 * np.log10(np.abs(h)))
    assert ph.get_xlabel().startswith("angular frequency")
    ax = plots.plot_pole_zero(([1.0, 2.0], [1.0, 0.4, 4.0]))
    offsets = ax.collections[0].get_offsets()
    assert np.allclose(sorted(offsets[:, 1]), [-np.sqrt(4 - 0.04), np.sqrt(4 - 0.04)])
    assert ax.get_xlabel().startswith("real part")


def test_step_responses_overlaid():
    t = np.linspace(0, 1, 5)
    ax = plots.plot_step_responses({"a": (t, t), "b": (t, 2 * t)}, title="steps")
    assert len(ax.lines) == 2 and ax.get_title() == "steps"


@pytest.mark.slow
def test_demo_figures(tmp_path):
    out = write_demo_figures(tmp_path / "demo-output", dt=0.02)
    assert [p.name for p in out.paths] == list(FIGURE_NAMES)
    for p in out.paths:
        assert p.stat().st_size > 10_000
    assert "4.638" in out.summary and "W0/m" in out.summary
    # reused when it holds only our files; refused when it holds others
    write_demo_figures(tmp_path / "demo-output", dt=0.05)
    (tmp_path / "demo-output" / "notes.txt").write_text("mine")
    with pytest.raises(AnalysisError, match="not the demo's"):
        prepare_folder(tmp_path / "demo-output")


def test_paper_loop_units_make_a_real_stroke():
    from ve_circuits.figures import INCH, KLBF, paper_loop
    from ve_circuits.timedomain.timeresponse import load_series, periodic_response

    kelvin = read_netlist(NETS / "kelvin.net")
    path = NETS / "data" / "polished_rod_load.csv"
    loop = paper_loop(kelvin, path, dt=0.02)
    assert loop.load.min() == pytest.approx(7.3, abs=0.01)  # klbf: the card's 7,300 lbf
    assert loop.load.max() == pytest.approx(12.2, abs=0.01)
    assert 1.0 < loop.stroke_m < 10.0 and loop.stroke_m == pytest.approx(loop.stroke_in * INCH)
    # the same model fed newtons: linear, so every displacement is KLBF times larger,
    # and the x85 loop would span ~1e6 m (the figure's old bug)
    r = periodic_response(kelvin, outputs=["x(top)"], inputs={"F1": load_series(path,
                          periodic=True)}, dt=0.02)
    span_newtons = 85 * (r["x(top)"].max() - r["x(top)"].min())
    assert span_newtons == pytest.approx(loop.stroke_in * KLBF, rel=1e-6)
    assert span_newtons > 1e6
