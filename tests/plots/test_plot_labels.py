"""Time-response plots say what each output is, by its domain and quantity.

`simulate --plot` on a circuit used to label v(n) a velocity.  The y label (one
unit) and the legend entries come from the output's own domain: voltage [V],
current [A], charge [C]; force [N], velocity [m/s], displacement [m]; pressure
[Pa] and flow [m³/s] at the hydraulic nodes of a mixed netlist.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ve_circuits import plots
from ve_circuits.cli.app import main
from ve_circuits.netlist.parser import parse_netlist, read_netlist
from ve_circuits.timedomain.timeresponse import simulate

RC = ".domain electrical\nV1 1 0 1\nR1 1 a 2\nC1 a 0 0.5\n"
PLUNGER = Path(__file__).resolve().parents[2] / "netlists" / "hydraulic" / "plunger.net"


def _labels(ax) -> tuple[str, list[str]]:
    return ax.get_ylabel(), [t.get_text() for t in ax.get_legend().get_texts()]


@pytest.fixture
def captured(monkeypatch, record_returns):
    """The axes the CLI's plot_response drew (the PNG itself has no text to read)."""
    return record_returns(monkeypatch, plots, "plot_response")


def test_cli_plot_of_a_circuit_labels_voltages(tmp_path, captured, capsys):
    net = tmp_path / "rc.net"
    net.write_text(RC)
    png = tmp_path / "rc.png"
    assert main(["simulate", str(net), "--to", "v(a)", "--to", "v(1)", "--t-end", "2",
                 "--dt", "0.1", "--plot", str(png)]) == 0
    assert png.is_file() and png.stat().st_size > 1000
    ylabel, legend = _labels(captured[-1])
    assert ylabel == "voltage [V]"
    assert legend == ["v(a) [V]", "v(1) [V]"]


def test_cli_plot_of_a_current(tmp_path, captured):
    net = tmp_path / "rc.net"
    net.write_text(RC)
    assert main(["simulate", str(net), "--to", "i(R1)", "--t-end", "1", "--dt", "0.1",
                 "--plot", str(tmp_path / "i.png")]) == 0
    assert _labels(captured[-1]) == ("current [A]", ["i(R1) [A]"])


@pytest.mark.parametrize("outputs, ylabel, legend", [
    (["q(C1)"], "charge [C]", ["q(C1) [C]"]),
    (["v(a)", "i(C1)"], "value (units in the legend)", ["v(a) [V]", "i(C1) [A]"]),
])
def test_circuit_quantities(outputs, ylabel, legend):
    r = simulate(parse_netlist(RC), outputs=outputs, t_end=1.0, dt=0.1)
    assert _labels(plots.plot_response(r)) == (ylabel, legend)


@pytest.mark.parametrize("outputs, ylabel, legend", [
    (["x(top)"], "displacement [m]", ["x(top) [m]"]),
    (["v(top)"], "velocity [m/s]", ["v(top) [m/s]"]),
    (["f(K1)"], "force [N]", ["f(K1) [N]"]),
])
def test_mechanical_quantities(outputs, ylabel, legend):
    net = parse_netlist("M1 top 1\nK1 top 0 4\nD1 top 0 1\nF1 top 0 1")
    r = simulate(net, outputs=outputs, t_end=1.0, dt=0.1)
    assert _labels(plots.plot_response(r)) == (ylabel, legend)


@pytest.mark.parametrize("outputs, ylabel, legend", [
    (["p(h)"], "pressure [Pa]", ["p(h) [Pa]"]),
    (["q(HR1)"], "flow [m³/s]", ["q(HR1) [m³/s]"]),
    (["v(top)", "p(c)"], "value (units in the legend)", ["v(top) [m/s]", "p(c) [Pa]"]),
])
def test_hydraulic_quantities_in_a_mixed_netlist(outputs, ylabel, legend):
    r = simulate(read_netlist(PLUNGER), outputs=outputs, t_end=0.1, dt=0.01)
    assert _labels(plots.plot_response(r)) == (ylabel, legend)


def test_plot_time_with_a_callers_unit_keeps_the_word():
    """A unit the table does not know (a caller's field unit): the letter names it."""
    ax = plots.plot_time([0, 1], {"x(top)": [0, 2]}, units={"x(top)": "in"})
    assert ax.get_ylabel() == "displacement [in]"


def test_cli_plot_of_mixed_units_draws_one_panel_per_unit(tmp_path, monkeypatch):
    """A pressure and a flow on one axis would show the flow as a flat line at zero."""
    seen = []
    original = plots.plot_response_by_unit

    def spy(*args, **kwargs):
        axes = original(*args, **kwargs)
        seen.append([(a.get_ylabel(), [t.get_text() for t in a.get_legend().get_texts()])
                     for a in axes])
        return axes

    monkeypatch.setattr(plots, "plot_response_by_unit", spy)
    png = tmp_path / "mixed.png"
    assert main(["simulate", str(PLUNGER), "--to", "v(top)", "--to", "p(c)", "--to", "x(top)",
                 "--t-end", "0.1", "--dt", "0.01", "--plot", str(png)]) == 0
    assert png.is_file()
    assert seen == [[("velocity [m/s]", ["v(top) [m/s]"]), ("pressure [Pa]", ["p(c) [Pa]"]),
                     ("displacement [m]", ["x(top) [m]"])]]


def test_plot_response_by_unit_wants_one_axes_per_unit():
    r = simulate(read_netlist(PLUNGER), outputs=["v(top)", "p(c)"], t_end=0.1, dt=0.01)
    import matplotlib.pyplot as plt

    fig = plt.figure()
    with pytest.raises(ValueError, match="2 units need 2 axes, got 1"):
        plots.plot_response_by_unit(r, axes=[fig.add_subplot()])
    plt.close(fig)
