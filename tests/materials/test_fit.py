"""Fits to material data: synthetic data from closed forms written here, known answers."""

from __future__ import annotations

import numpy as np
import pytest

from ve_circuits.fitting import FitError
from ve_circuits.materials.data import (
    MaterialData,
    MaterialDataError,
    parse_material_data,
    read_material_data,
)
from ve_circuits.materials.fit import fit_network, fit_prony, max_arms
from ve_circuits.materials.library import model_netlist
from ve_circuits.netlist.parser import parse_netlist

TRUE_EINF = 5e5
TRUE_ARMS = ((1e6, 1e-2), (2e6, 1.0), (1.5e6, 1e2))  # (E_i [Pa], tau_i [s])


def relaxation(t: np.ndarray) -> np.ndarray:
    """Generalized Maxwell closed form G(t) = Einf + sum E_i exp(-t/tau_i)."""
    return TRUE_EINF + sum(e * np.exp(-t / tau) for e, tau in TRUE_ARMS)


def noisy(y: np.ndarray, sigma: float, seed: int) -> np.ndarray:
    return y * np.exp(sigma * np.random.default_rng(seed).standard_normal(y.size))


@pytest.mark.slow
def test_six_decade_relaxation_recovers_three_arms_and_picks_three():
    t = np.logspace(-3, 3, 61)
    data = MaterialData("relaxation", t, noisy(relaxation(t), 0.01, 7), None, ("t [s]", "G [Pa]"))
    # Seven parameters: each one's own 95 % interval misses about one time in twenty
    # (benchmarks/materials_coverage.py measures it), so all seven together are checked
    # against simultaneous 95 % intervals (Sidak: each at 0.95 ** (1/7)).
    fit = fit_prony(data, confidence=0.95 ** (1 / 7))  # arms="auto": 1..7, smallest BIC
    # six decades support floor(6) + 1 = 7 arms, and every count is tried (no hidden cap)
    assert [row.n for row in fit.table] == [1, 2, 3, 4, 5, 6, 7]
    assert all(row.refined for row in fit.table)  # up to ALL_REFINED counts, each refined
    assert fit.arms == 3
    assert fit.identifiable
    est = {e.name: e for e in fit.fit.assessment.estimates}
    truth = {"Einf": TRUE_EINF}
    for i, (e, tau) in enumerate(TRUE_ARMS, start=1):
        truth[f"E{i}"], truth[f"tau{i}"] = e, tau
    for name, value in truth.items():
        assert est[name].ci_low <= value <= est[name].ci_high, (name, est[name], value)
        assert est[name].ci_high / est[name].ci_low < 1.6  # and the intervals are tight
    # more arms do not pay: the BIC of 4..7 arms is worse, and they are not identifiable
    assert all(row.bic > fit.table[2].bic for row in fit.table[3:])
    assert not any(row.identifiable for row in fit.table[3:])


def test_two_decade_curve_refuses_more_than_three_arms_with_the_reason():
    t = np.logspace(0, 2, 30)
    data = MaterialData("relaxation", t, noisy(relaxation(t), 0.01, 8), None)
    assert max_arms(data.decades) == 3
    with pytest.raises(FitError, match=r"4 arms refused: the data span 2 decades of time, "
                       r"which supports at most 3 arm\(s\) \(about one per decade"):
        fit_prony(data, arms=4)
    assert max(row.n for row in fit_prony(data).table) == 3  # auto stops at the limit
    wide = MaterialData("relaxation", np.logspace(-40, 40, 30), np.linspace(2, 1, 30), None)
    with pytest.raises(FitError, match=r"300 arms refused: the arm budget is 200 \(raise it "
                       r"with --max-arms N\)"):
        fit_prony(wide, arms=300)


def test_dma_sweep_fits_a_standard_linear_solid():
    # Zener: E' = E0 + E1 u^2/(1+u^2), E'' = E1 u/(1+u^2), u = w tau, tau = eta1/E1
    e0, e1, eta1 = 1e7, 9.9e8, 9.9e7
    w = np.logspace(-1, 3, 25)
    u = w * eta1 / e1
    data = MaterialData("dma", w, noisy(e0 + e1 * u**2 / (1 + u**2), 0.02, 1),
                        noisy(e1 * u / (1 + u**2), 0.02, 2))
    fit = fit_network(data, parse_netlist(model_netlist("ZENER")))
    est = {e.name: e for e in fit.fit.assessment.estimates}
    for name, value in (("E0", e0), ("E1", e1), ("eta1", eta1)):
        assert est[name].ci_low <= value <= est[name].ci_high
    assert fit.identifiable and fit.rms_log < 0.03


def test_creep_fit_of_a_network_and_of_a_retardation_series_agree():
    # J(t) = 1/E0 + sum (1 - exp(-t/lambda_j))/E_j
    t = np.logspace(0, 6, 40)
    J = 1 / 2e9 + (1 - np.exp(-t / 600)) / 1e9 + (1 - np.exp(-t / 6e4)) / 5e8
    data = MaterialData("creep", t, noisy(J, 0.005, 3), None)
    series = fit_prony(data, arms=2).values
    net = fit_network(data, parse_netlist(model_netlist("GKELVIN2"))).values
    assert series["lambda1"] == pytest.approx(600, rel=0.05)
    assert series["lambda2"] == pytest.approx(6e4, rel=0.05)
    assert net["eta1"] / net["E1"] == pytest.approx(series["lambda1"], rel=1e-3)
    assert net["E0"] == pytest.approx(series["E0"], rel=1e-3)


def test_an_unseen_parameter_is_reported_not_identifiable():
    # a Burgers fluid fitted to a pure Zener-like solid curve over a short span: eta1 (the
    # flow) is not seen, and the verdict says so
    t = np.logspace(-1, 1, 20)
    J = 1 / 2e9 + (1 - np.exp(-t / 1.0)) / 1e9
    data = MaterialData("creep", t, noisy(J, 0.003, 4), None)
    fit = fit_network(data, parse_netlist(model_netlist("BURGERS")))
    assert not fit.identifiable
    assert "eta1" in fit.verdict


def test_data_files_units_and_errors(tmp_path):
    d = parse_material_data("t [h], J [1/MPa]\n1, 1\n2, 1.5\n3, 1.7\n4, 1.8\n")
    assert d.kind == "creep" and d.x[0] == 3600 and d.y[0] == pytest.approx(1e-6)
    d = parse_material_data("f [Hz], E' [GPa], E'' [GPa]\n1, 1, 0.1\n2, 1, 0.1\n3, 1, 0.1\n"
                            "4, 1, 0.1\n")
    assert d.kind == "dma" and d.x[0] == pytest.approx(2 * np.pi) and d.y2[0] == 1e8
    d = parse_material_data("omega [rad/s], E' [psi], E'' [psi]\n1, 1, 0\n2, 1, 1\n3, 1, 1\n"
                            "4, 1, 1\n")
    assert d.x[0] == 1.0 and d.y[0] == pytest.approx(6894.757, rel=1e-6)
    real = parse_material_data(
        "Temperature (C), Frequency (Hz), Storage Modulus (MPa), Loss Modulus (MPa), Tan Delta\n"
        + "".join(f"30, {f}, {10 + f}, 1, {1 / (10 + f)}\n" for f in (1, 2, 3, 4)))
    assert real.kind == "dma" and real.y[0] == 11e6 and real.stress_unit == "mpa"
    bad = {
        "temp [C], f [Hz], E' [MPa], E'' [MPa]\n" + "".join(
            f"{c}, {f}, 1, 1\n" for c, f in ((30, 1), (30, 2), (60, 1), (60, 2))):
            "several temperatures .30 to 60.: fit each on its own, or shift them onto a "
            "master curve",
        "t, G [MPa]\n1, 2\n": "the time column has no unit",
        "t [fortnight], G [MPa]\n1, 2\n": "unknown time unit 'fortnight'",
        "t [s], G [MPa]\n1, 2\n2, -1\n": "G value -1 is not a positive number",
        "t [s], G [MPa]\n1, 2\n2\n": "1 values, the header has 2",
        "t [s], Q [MPa]\n": "unknown column 'Q'",
        "t [s], E' [MPa]\n": "columns E1, time are not one test",
        "t [s], G [MPa]\n1, 2\n2, 2\n3, 1\n": "only 3 data rows",
        "omega [Hz], E' [MPa], E'' [MPa]\n": "angular frequency but its unit is Hz",
    }
    for text, message in bad.items():
        with pytest.raises(MaterialDataError, match=message.replace("(", r"\(")):
            parse_material_data(text, source="x.csv")
    path = tmp_path / "d.csv"
    path.write_text("t [s], G [MPa]\n1, 2\n2, oops\n")
    with pytest.raises(MaterialDataError, match=r"d\.csv:3: error: a value is not a number"):
        read_material_data(path)


def test_example_files_are_the_documented_models():
    fit = fit_network(read_material_data("netlists/materials/dma_sls.csv"),
                      parse_netlist(model_netlist("ZENER")))
    assert fit.values["E0"] == pytest.approx(10e6, rel=0.03)
    assert fit.values["E1"] == pytest.approx(990e6, rel=0.03)
    assert fit.values["eta1"] / fit.values["E1"] == pytest.approx(0.1, rel=0.03)


def test_report_gives_the_files_units_and_warns_of_times_outside_the_data():
    d = parse_material_data("t [min], J [1/GPa]\n1, 0.5\n2, 0.6\n5, 0.7\n10, 0.9\n")
    assert (d.time_unit, d.stress_unit) == ("min", "gpa")
    assert d.in_file_units(600.0, "s") == (10.0, "min")
    assert d.in_file_units(2e9, "Pa") == (2.0, "GPa")
    assert d.in_file_units(6e10, "Pa*s") == (1.0, "GPa*min")
    # relaxation over 1..100 s with arms at 10 s and 1e4 s (noise-free): the slow arm's
    # time lies beyond the data, and the report says it is extrapolated
    t = np.logspace(0, 2, 30)
    g = 1e6 + 1e6 * np.exp(-t / 10) + 1e6 * np.exp(-t / 1e4)
    fit = fit_prony(MaterialData("relaxation", t, g, None), arms=2)
    assert fit.values["tau1"] == pytest.approx(10, rel=1e-3)
    assert fit.values["tau2"] > 100
    assert "tau2" in fit.report() and "outside the times the data reach" in fit.report()
    assert "tau1 =" not in " ".join(fit.plausibility())


def test_a_fluid_prony_series_has_no_equilibrium_modulus():
    # two Maxwell arms, no equilibrium spring: G = 1e6 e^{-t/0.1} + 5e5 e^{-t/10}
    t = np.logspace(-2, 2.3, 35)
    g = noisy(1e6 * np.exp(-t / 0.1) + 5e5 * np.exp(-t / 10), 0.01, 9)
    data = MaterialData("relaxation", t, g, None)
    fluid = fit_prony(data, arms=2, fluid=True)
    assert "Einf" not in fluid.names and fluid.identifiable
    assert fluid.values["tau1"] == pytest.approx(0.1, rel=0.05)
    assert fluid.values["tau2"] == pytest.approx(10, rel=0.02)
    solid = fit_prony(data, arms=2)  # a solid's Einf is then not determined, and it says so
    assert not solid.identifiable and "Einf" in solid.verdict
    with pytest.raises(FitError, match="fluid=True is for relaxation and DMA"):
        fit_prony(MaterialData("creep", t, 1 / g[::-1], None), fluid=True)
