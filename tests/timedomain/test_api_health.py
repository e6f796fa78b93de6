"""Numerical health and grid budgets hold in the Python API, not only on the command line.

``simulate`` and ``periodic_response`` refuse a NaN/inf result (naming the output
and the time), a model whose matrices span more than floating point simulates
reliably, inputs in the engines' flush-to-zero range, and a grid (steps plus
breakpoints) over the budget before anything is allocated.  Expected values
are closed forms worked in each test.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

import ve_circuits as vc
from ve_circuits.errors import NumericalError, ResourceError
from ve_circuits.timedomain.gridsize import MAX_GRID_POINTS


def test_tiny_spring_refused_not_zero() -> None:
    # x(1) = (1 - cos(sqrt(k)))/k -> 0.5; the engines would flush the 1e-150 entry and print 0
    net = vc.parse_netlist("M1 a 1\nK1 a 0 1e-150\nF1 a 0 1\n")
    with pytest.raises(NumericalError, match=r"span 1e\+150.*condition number"):
        vc.simulate(net, outputs=["x(a)"], t_end=1.0, dt=0.5)


def test_tiny_spring_refused_periodic() -> None:
    net = vc.parse_netlist("M1 a 1\nK1 a 0 1e-150\nD1 a 0 1\nF1 a 0 SIN(0 1 1)\n")
    with pytest.raises(NumericalError, match=r"span 1e\+150"):
        vc.periodic_response(net, outputs=["x(a)"], dt=0.01)


@pytest.mark.parametrize("k", [1e-50, 1e-90])
def test_small_spring_still_right(k: float) -> None:
    # (1 - cos w)/w^2 with w^2 = k: 1/2 - k/24 + ... = 0.5 to far below 1e-12
    net = vc.parse_netlist(f"M1 a 1\nK1 a 0 {k!r}\nF1 a 0 1\n")
    r = vc.simulate(net, outputs=["x(a)"], t_end=1.0, dt=0.5)
    assert r["x(a)"][-1] == pytest.approx(0.5, rel=1e-12)


def test_nan_result_names_output_and_time() -> None:
    net = vc.parse_netlist("M1 top 1\nK1 top mid 4\nK0 mid 0 4\nD0 mid 0 0.2\nF1 top 0 10\n")
    with pytest.raises(NumericalError, match=r"not finite: x\(top\) = (nan|inf|-inf) at t = "):
        vc.simulate(net, outputs=["x(top)"], t_end=1e300)


def test_inputs_in_flush_range_refused_and_small_ones_right() -> None:
    with pytest.raises(NumericalError, match="1e-160"):
        vc.simulate(vc.parse_netlist("K1 a 0 1\nD1 a 0 1\nF1 a 0 1e-160\n"),
                    outputs=["x(a)"], t_end=1.0)
    # Kelvin-Voigt creep under a step F: x = (F/k)(1 - exp(-k t / c)), k = c = 1
    r = vc.simulate(vc.parse_netlist("K1 a 0 1\nD1 a 0 1\nF1 a 0 1e-100\n"),
                    outputs=["x(a)"], t_end=2.0, dt=0.5)
    np.testing.assert_allclose(r["x(a)"], 1e-100 * (1 - np.exp(-r.t)), rtol=1e-12, atol=0)


RC = "K1 a 0 1\nD1 a 0 1\nF1 a 0 1\n"


@pytest.mark.parametrize(("dt", "says"), [(5e-324, "beyond what a float can count"),
                                          (1e-12, "about 1e[+]12 points")])
def test_grid_too_fine_refused(dt: float, says: str) -> None:
    # t_end / dt + 1 steps (+1 breakpoint of the step): 1e12 + 2, or inf for a subnormal dt
    start = time.perf_counter()
    with pytest.raises(ResourceError, match=says) as err:
        vc.simulate(vc.parse_netlist(RC), outputs=["x(a)"], t_end=1.0, dt=dt)
    assert "inf" not in str(err.value)
    assert time.perf_counter() - start < 5.0


def test_grid_budget_edge_by_hand() -> None:
    # 1/dt + 1 = MAX uniform points plus the step's one breakpoint: one over the limit
    with pytest.raises(ResourceError, match="the limit is 5e"):
        vc.simulate(vc.parse_netlist(RC), outputs=["x(a)"], t_end=1.0,
                    dt=1.0 / (MAX_GRID_POINTS - 1))


@pytest.mark.parametrize("how", ["uniform", "explicit", "periodic"])
def test_picosecond_pulse_counted_before_allocating(how: str) -> None:
    # 4 corners per 4 ps period over 1000 s: 1e15 breakpoints, refused in bounded memory
    net = vc.parse_netlist("K1 a 0 1\nD1 a 0 1\nF1 a 0 PULSE(0 1 0 1p 1p 1p 4p)\n")
    tracemalloc.start()
    try:
        with pytest.raises(ResourceError, match=r"about 1e\+15 points"):
            if how == "uniform":
                vc.simulate(net, outputs=["x(a)"], t_end=1000.0, dt=1.0)
            elif how == "explicit":
                vc.simulate(net, outputs=["x(a)"], t=[0.0, 500.0, 1000.0])
            else:
                vc.periodic_response(net, outputs=["x(a)"], period=1000.0, dt=1.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6


def test_cli_has_no_copy_of_the_checks() -> None:
    from pathlib import Path

    import ve_circuits.cli.simulate as cli

    text = Path(cli.__file__).read_text()
    for name in ("check_numerical_health", "check_grid", "isfinite"):
        assert name not in text


@pytest.mark.parametrize("call_", [
    lambda: vc.to_electrical("k.net", analogy="force-current"),
    lambda: vc.to_mechanical("k.net", analogy="force-current"),
    lambda: vc.electrical_analogue("k.net", analogy="force-current"),
    lambda: vc.mechanical_analogue("k.net", analogy="force-current"),
    lambda: vc.spice_deck("k.net", analogy="force-current", t_end=1.0, dt=0.1),
    lambda: vc.periodic_response("k.net", period=1.0),
    lambda: __import__("ve_circuits.analysis.laplace", fromlist=["x"]).numeric_factors(
        "k.net", "F1", "x(a)"),
])
def test_documented_type_errors_are_raised(call_) -> None:
    # each of these documents "TypeError: netlist is not a Netlist" in its Raises section
    with pytest.raises(TypeError, match="expected a Netlist"):
        call_()


@pytest.mark.parametrize(("call", "what"), [
    (lambda net: vc.simulate(net, outputs=["x(a)"], t_end="1"), "simulate: t_end"),
    (lambda net: vc.simulate(net, outputs=["x(a)"], t_end=1.0, dt="0.1"), "simulate: dt"),
    (lambda net: vc.periodic_response(net, outputs=["x(a)"], period="1"),
     "periodic_response: period"),
])
def test_times_must_be_numbers(call, what: str) -> None:
    with pytest.raises(TypeError, match=f"{what} must be a real number, got str"):
        call(vc.parse_netlist(RC))


def test_times_of_any_numpy_type() -> None:
    r = vc.simulate(vc.parse_netlist(RC), outputs=["x(a)"], t_end=np.float32(1.0),
                    dt=np.int64(1))
    np.testing.assert_allclose(r["x(a)"], [0.0, 1 - np.exp(-1.0)], rtol=1e-12, atol=1e-15)
