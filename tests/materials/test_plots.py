"""The materials plot functions draw the data they are given on the axes they are given."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from ve_circuits.materials import plots
from ve_circuits.materials.functions import Geometry, material_functions
from ve_circuits.netlist.parser import parse_netlist


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_each_plot_function_returns_the_axes_it_was_given_with_log_axes_and_units():
    t = np.logspace(-2, 2, 50)
    _, axs = plt.subplots(2, 2)
    G = 1e6 + 9e6 * np.exp(-t)
    assert plots.plot_relaxation(t, G, ax=axs[0, 0]) is axs[0, 0]
    assert axs[0, 0].get_xscale() == "log" and "[MPa]" in axs[0, 0].get_ylabel()
    line = axs[0, 0].get_lines()[-1]
    assert np.allclose(line.get_ydata(), G / 1e6)  # drawn in MPa, as labelled
    assert plots.plot_creep(t, 1 / G, ax=axs[0, 1]) is axs[0, 1]
    assert "[1/MPa]" in axs[0, 1].get_ylabel()
    assert plots.plot_moduli(t, G, G / 10, ax=axs[1, 0], unit="N/m") is axs[1, 0]
    assert "[N/m]" in axs[1, 0].get_ylabel()
    assert plots.plot_loss_tangent(t, np.full_like(t, 0.1), ax=axs[1, 1]) is axs[1, 1]
    assert axs[1, 1].get_yscale() == "log"


def test_a_sign_change_gets_a_symmetric_log_axis():
    w = np.logspace(-1, 2, 30)
    ax = plots.plot_moduli(w, 4 - w**2, 0.1 * w)  # a mass: E' < 0 above resonance
    assert ax.get_yscale() == "symlog"


@pytest.mark.slow
def test_material_figure_of_a_network_in_pascal(tmp_path):
    net = parse_netlist(".include ve:models.lib\nX1 a 0 ZENER E0=10 E1=990 eta1=99")
    mat = material_functions(net, "a,0", geometry=Geometry(area=1e-6, length=1.0))
    fig = plots.material_figure(mat, path=tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 10_000
    creep_ax = fig.axes[0]
    (line,) = creep_ax.get_lines()
    t, J = line.get_xdata(), line.get_ydata()
    # Zener creep, by hand in 1/MPa: J = 1/E0 - E1/(E0 (E0+E1)) exp(-t/lambda),
    # lambda = eta1 (E0+E1)/(E0 E1) = 10 s; the grid spans the times 0.1 s and 10 s
    by_hand = 0.1 - 990 / (10 * 1000) * np.exp(-t / 10)
    assert np.allclose(J, by_hand, rtol=1e-9, atol=0)
    assert t.min() < 0.1 / 10 and t.max() > 10 * 10
