"""The downhole card: a forward rod-string simulation with a pump card we choose, and back.

The pump card chosen is a full-pump rectangle: the plunger dwells at the
bottom while the load rises 0 -> Fo (the rods stretch), rises S with the load
at Fo, dwells at the top while the load falls, and returns with no load.  Its
area is exactly ``Fo * S`` (the load changes only while the plunger stands).
The surface card comes from the forward chain matrix (pump end -> top); the
downhole card inverts it.  The chain matrices themselves are checked against
the netlist engine and closed forms in test_rodstring.py.
"""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.errors import AnalysisError
from ve_circuits.wells.cards import read_card
from ve_circuits.wells.downhole import (
    BBL,
    downhole_card,
    downhole_report,
    hydraulic_work,
    plot_downhole,
    solve_damping,
    surface_card,
)
from ve_circuits.wells.line import Damping, ladder_chain, string_chain
from ve_circuits.wells.rodstring import parse_rods, rod_string

IN, FT, LBF = 0.0254, 0.3048, 4.4482216152605
ROOT = Path(__file__).resolve().parents[2]
T = 60 / 7.0  # 7 SPM
N = 300
S, FO = 80 * IN, 8000 * LBF
# bare-bar weights: the cards and tolerances below were set on them (the method, not rod data)
RODS = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield", fluid_sg=1.0,
                  bare_steel=True)
MODELS = [Damping("viscous", c=0.3), Damping("kelvin-voigt", tau=0.05),
          Damping("maxwell", tau=3.0), Damping("sls", ratio=0.5, tau=0.5)]


def pump_card(n: int = N, dwell: float = 0.12):
    t = np.arange(n) * T / n
    ph = t / T

    def rc(u):
        return 0.5 - 0.5 * np.cos(np.pi * np.clip(u, 0, 1))

    x = np.where(ph < 0.5, S * rc((ph - dwell) / (0.5 - dwell)),
                 S * (1 - rc((ph - 0.5 - dwell) / (0.5 - dwell))))
    f = np.where(ph < 0.5, FO * rc(ph / dwell), FO * (1 - rc((ph - 0.5) / dwell)))
    return t, x, f


def forward(damping, chain=string_chain, **kw):
    """Surface card from the pump card by the forward chain matrix, all harmonics."""
    t, xp, fp = pump_card()
    m = chain(2j * np.pi * np.arange(1, N // 2 + 1) / T, RODS.sections, damping, **kw)
    X, F = np.fft.rfft(xp), np.fft.rfft(fp)
    X0, F0 = X.copy(), F.copy()
    X0[1:] = m[:, 0, 0] * X[1:] + m[:, 0, 1] * F[1:]
    F0[1:] = m[:, 1, 0] * X[1:] + m[:, 1, 1] * F[1:]
    F0[0] += N * RODS.buoyant_weight
    return t, np.fft.irfft(X0, N), np.fft.irfft(F0, N), xp, fp


def as_card(t, x, f):
    return SimpleNamespace(t=np.append(t, T), position=np.append(x, x[0]),
                           load=np.append(f, f[0]), period=T, position_unit="in",
                           load_unit="lbf", source="forward.csv")


@pytest.mark.parametrize("damping", MODELS, ids=lambda d: d.model)
def test_motion_driven_string_gives_the_surface_card_and_back(damping):
    t, xs, fs, xp, fp = forward(damping)
    # the motion-driven problem (polished rod position imposed, pump load given)
    load, pump_x = surface_card(t, xs, fp, period=T, rods=RODS, damping=damping)
    np.testing.assert_allclose(load, fs, atol=1e-9 * FO)
    np.testing.assert_allclose(pump_x - pump_x.mean(), xp - xp.mean(), atol=1e-9 * S)
    # and the downhole card recovers the pump card to rounding with every harmonic
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=damping, harmonics=N // 2 - 1)
    assert np.max(np.abs(dh.pump_load[:-1] - fp)) < 1e-6 * FO
    np.testing.assert_allclose(dh.pump_position[:-1] - dh.pump_position.min(), xp,
                               atol=1e-6 * S)


def test_recovery_error_shrinks_with_harmonics():
    damping = MODELS[0]
    t, xs, fs, _, fp = forward(damping)
    card = as_card(t, xs, fs)
    errors = [np.max(np.abs(downhole_card(card, RODS, damping=damping, harmonics=k)
                            .pump_load[:-1] - fp)) / FO for k in (5, 10, 20, 40, 80)]
    assert all(a > b for a, b in itertools.pairwise(errors))
    assert errors[0] > 0.05 and errors[-1] < 2e-3


def test_recovery_error_shrinks_with_segments_of_the_simulated_string():
    damping = MODELS[0]
    errors, own = [], []
    for n in (5, 10, 20, 40):
        t, xs, fs, _, fp = forward(damping, ladder_chain, segments=n)
        card = as_card(t, xs, fs)
        exact = downhole_card(card, RODS, damping=damping, harmonics=N // 2 - 1)
        errors.append(np.max(np.abs(exact.pump_load[:-1] - fp)) / FO)
        lumped = downhole_card(card, RODS, damping=damping, harmonics=N // 2 - 1,
                               method="lumped", segments=n)
        own.append(np.max(np.abs(lumped.pump_load[:-1] - fp)) / FO)
    assert all(a > 2.5 * b for a, b in itertools.pairwise(errors))  # ~1/n^2
    assert errors[-1] < 5e-3
    assert max(own) < 1e-9  # the ladder's own chain matrix inverts it exactly


@pytest.mark.parametrize("damping", MODELS, ids=lambda d: d.model)
@pytest.mark.parametrize("method", ["exact", "lumped"])
def test_energy_balance_closes_and_the_pump_card_area_is_fo_times_s(damping, method):
    kw = {"segments": 8} if method == "lumped" else {}
    chain = ladder_chain if method == "lumped" else string_chain
    t, xs, fs, _, _ = forward(damping, chain, **kw)
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=damping, harmonics=N // 2 - 1,
                       method=method, **kw)
    # (the sampled rectangle is not band-limited: its harmonic area is Fo S to ~1e-7)
    assert dh.pump_work == pytest.approx(FO * S, rel=1e-6)
    assert dh.damping_work > 0.01 * dh.surface_work
    assert abs(dh.energy_residual) < 1e-10
    # the loop area by the trapezoid rule (linear between samples, so not the same
    # interpolation as the harmonics: 1e-2 on this ringing card) agrees with the work
    area = abs(np.trapezoid(dh.surface_load, dh.surface_position))
    assert area == pytest.approx(dh.surface_work, rel=2e-2)


def test_rod_weight_and_buoyancy_come_off_the_mean_load():
    t, xs, fs, _, fp = forward(MODELS[0])
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=MODELS[0], harmonics=40)
    vol = math.pi / 4 * sum((d * IN) ** 2 * ft * FT
                            for d, ft in [(1, 1200), (0.875, 1400), (0.75, 1900)])
    steel = 490 * 0.45359237 / FT**3
    buoyant = (steel - 999.0) * vol * 9.80665
    assert dh.buoyant_weight == pytest.approx(buoyant, rel=1e-12)
    assert dh.pump_load[:-1].mean() == pytest.approx(fs.mean() - buoyant, rel=1e-12)
    assert dh.pump_load[:-1].mean() == pytest.approx(fp.mean(), rel=1e-9)


def test_report_figures_for_the_full_pump():
    t, xs, fs, _, _ = forward(MODELS[0])
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=MODELS[0], harmonics=N // 2 - 1)
    assert dh.fluid_load == pytest.approx(FO, rel=1e-6)
    assert dh.pump_stroke == pytest.approx(S, rel=1e-6)
    assert dh.net_pump_stroke == pytest.approx(S, rel=1e-3)  # full pump: net = gross
    text = downhole_report(dh)
    for needle in ("8,000 lbf", "80 in gross", "640,000 lbf*in", "buoyant", "7 SPM",
                   "viscous c=0.3 1/s (given)", "149 harmonics"):
        assert needle in text, needle


def test_gibbs_criterion_finds_the_damping_of_the_simulation():
    t, xs, fs, _, _ = forward(MODELS[0])
    card = as_card(t, xs, fs)
    depth = RODS.length
    area = FO / (999.0 * 9.80665 * depth)  # plunger area for this fluid load at this depth
    bbl_d = area * S / T * 86400 / BBL  # a full pump's displacement
    work = hydraulic_work(production_bbl_d=bbl_d, pump_depth=depth, fluid_sg=1.0, period=T)
    assert work == pytest.approx(FO * S, rel=1e-12)
    dh = solve_damping(card, RODS, target_work=work, harmonics=N // 2 - 1)
    assert dh.damping.c == pytest.approx(0.3, rel=1e-6)
    assert "Gibbs' criterion" in dh.criterion
    with pytest.raises(AnalysisError, match="no viscous damping"):
        solve_damping(card, RODS, target_work=2 * dh.surface_work, harmonics=20)


def test_bad_requests():
    t, xs, fs, _, _ = forward(MODELS[0])
    card = as_card(t, xs, fs)
    with pytest.raises(AnalysisError, match="at least 301 samples"):
        downhole_card(card, RODS, damping=MODELS[0], harmonics=150)
    with pytest.raises(AnalysisError, match="needs segments"):
        downhole_card(card, RODS, damping=MODELS[0], method="lumped")
    with pytest.raises(AnalysisError, match="unknown method"):
        downhole_card(card, RODS, damping=MODELS[0], method="spline")


def test_example_card_gives_a_rectangular_pump_card():
    """netlists/data/cards/rodstring_20seg.csv: a nonlinear valve simulation (make_cards.py).

    Its fluid load is 900 kg/m^3 * g * 4000 ft * (pi/4) 1.75 in^2; the pump card is a
    rectangle of that height, up to the 20-segment lumping of the simulation.
    """
    card = read_card(ROOT / "netlists/data/cards/rodstring_20seg.csv")
    rods = parse_rods('units = "si"\nfluid_sg = 0.9009\n[[section]]\ndiameter = 0.022225\n'
                      'length = 1219.2\nmodulus = 2.05e11\ndensity = 7850\n')
    dh = downhole_card(card, rods, damping=Damping("viscous", c=0.4), harmonics=30)
    fo = 900 * 9.81 * 1219.2 * math.pi / 4 * (1.75 * IN) ** 2
    assert dh.fluid_load == pytest.approx(fo, rel=0.01)
    lower, _ = dh.load_levels()
    assert abs(lower) < 0.01 * fo
    assert dh.net_pump_stroke > 0.9 * dh.pump_stroke  # full pump
    assert abs(dh.energy_residual) < 1e-12
    # docs/wells.md quotes this card's fluid load, the hand figure and how far apart they are
    doc = " ".join((ROOT / "docs" / "wells.md").read_text(encoding="utf-8").split())
    said = re.search(r"fluid load ([\d,]+) lbf against ([\d,]+) lbf = 900 kg/m\^3 · g · 4000 ft "
                     r"· \(pi/4\)\(1.75 in\)\^2 \(([\d.]+) % low", doc)
    assert said, "docs/wells.md's sentence on the example card's fluid load changed"
    got, hand, low = (float(g.replace(",", "")) for g in said.groups())
    by_hand = 900 * 9.80665 * 1219.2 * math.pi / 4 * (1.75 * IN) ** 2 / LBF
    assert got == round(dh.fluid_load / LBF, -1) and hand == round(by_hand)
    assert low == round(100 * (1 - dh.fluid_load / LBF / by_hand), 2)


def test_plot_takes_an_axis_and_labels_units():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, xs, fs, _, _ = forward(MODELS[0])
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=MODELS[0], harmonics=30)
    fig, ax = plt.subplots()
    assert plot_downhole(dh, ax=ax) is ax
    assert ax.get_xlabel() == "position [in]" and ax.get_ylabel() == "load [lbf]"
    xs_in = ax.lines[1].get_xdata()
    assert np.ptp(xs_in) == pytest.approx(80, rel=0.01)
    plt.close(fig)


def run_cli(*args, cwd=ROOT):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_cli_downhole_with_plot_csv_and_the_hydraulic_criterion(tmp_path):
    card = "netlists/data/cards/rodstring_20seg.csv"
    rods = "netlists/data/rods/rodstring_20seg.toml"
    out = run_cli("downhole", card, "--rods", rods, "--damping", "viscous:c=0.4",
                  "--plot", str(tmp_path / "dh.png"), "--csv", str(tmp_path / "dh.csv"))
    assert out.returncode == 0, out.stderr
    assert "fluid load : 3,72" in out.stdout and "buoyant 7,247" in out.stdout
    assert (tmp_path / "dh.png").stat().st_size > 10_000
    rows = (tmp_path / "dh.csv").read_text().splitlines()
    assert rows[2] == "t,surface_position,surface_load,pump_position,pump_load"
    assert len(rows) == 3 + 283
    again = run_cli("downhole", card, "--rods", rods, "--damping", "viscous:c=0.4",
                    "--csv", str(tmp_path / "dh.csv"))
    assert again.returncode == 2 and "use --force" in again.stderr
    # the production of the simulated pump (make_cards.py): the plunger travels
    # gross - Fo/k_f with the standing valve open (k_f = 1.3e5 N/m, the fluid's stiffness)
    gross_in = float(out.stdout.split("pump stroke: ")[1].split(" in gross")[0])
    area = math.pi / 4 * (1.75 * IN) ** 2
    fo = 900 * 9.81 * 1219.2 * area
    stroke = gross_in * IN - fo / 1.3e5
    bbl_d = area * stroke * 6.4 * 1440 / BBL
    found = run_cli("downhole", card, "--rods", rods, "--production", f"{bbl_d:.6g}",
                    "--pump-depth", "4000")
    assert found.returncode == 0, found.stderr
    c = float(found.stdout.split("damping    : viscous c=")[1].split(" ")[0])
    assert c == pytest.approx(0.4, rel=0.03)  # the simulation's 0.4 1/s
    assert "Gibbs' criterion" in found.stdout


@pytest.mark.parametrize(("args", "message"), [
    (["--damping", "viscous:c=0.4", "--production", "100"], "not --damping and --production"),
    ([], "the damping is needed"),
    (["--damping", "viscose:1"], "unknown damping model"),
    (["--damping", "viscous:0.4", "--harmonics", "200"], "harmonics need at least"),
])
def test_cli_downhole_bad_input_exits_2(args, message, capsys):
    from ve_circuits.cli.app import main

    code = main(["downhole", str(ROOT / "netlists/data/cards/rodstring_20seg.csv"), "--rods",
                 str(ROOT / "netlists/data/rods/rodstring_20seg.toml"), *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err


def test_cli_rodstring_writes_a_netlist_the_engine_reads(tmp_path):
    from ve_circuits.analysis.statespace import numeric_state_space
    from ve_circuits.netlist.parser import read_netlist

    target = tmp_path / "rods.net"
    out = run_cli("rodstring", "netlists/data/rods/taper_86.toml", "--segments", "3",
                  "--damping", "kelvin-voigt:tau=0.01", "-o", str(target))
    assert out.returncode == 0, out.stderr
    # the 1 in taper with couplings: sqrt(E A g / w), w = 2.904 lbf/ft (API), g in ft/s^2
    a = math.sqrt(30.5e6 * math.pi / 4 * (9.80665 / FT) / 2.904)  # ft/s: about 16,291
    assert f"wave speed {a:,.0f} ft/s" in out.stdout and "buoyant" in out.stdout
    assert "API 2.904 lb/ft with couplings" in out.stdout
    (tmp_path / "top.net").write_text(".include rods.net\nX1 top pump rodstring\n"
                                      "S1 top 0 0\nF1 pump 0 0\n")
    ss = numeric_state_space(read_netlist(tmp_path / "top.net"), outputs=["x(pump)"])
    assert ss.A.shape == (18, 18)  # 9 springs, 10 masses of which the top one is driven
    bad = tmp_path / "bad.toml"
    bad.write_text('units = "oilfield"\nfluid_sg = 1\n[[section]]\nsize = "9/8"\nlength = 1\n')
    out = run_cli("rodstring", str(bad), "--segments", "3", "--damping", "none")
    assert out.returncode == 2 and "bad.toml" in out.stderr and "unknown API rod size" \
        in out.stderr


@pytest.mark.parametrize("damping", [MODELS[0], MODELS[1]], ids=lambda d: d.model)
def test_forward_problem_agrees_with_the_engines_periodic_steady_state(damping):
    """The netlist through the engine's time-domain periodic steady state (exact for
    piecewise-linear inputs, an independent path from the chain matrices): polished rod
    driven by SIN, pump loaded by two SIN sources."""
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.timeresponse import periodic_response
    from ve_circuits.wells.rodstring import rodstring_netlist

    period, f = 7.5, 1 / 7.5
    text = rodstring_netlist(RODS, segments=10, damping=damping) + (
        f"X1 top pump rodstring\nS1 top 0 SIN(0 1.0 {f})\n"
        f"F1 pump 0 SIN(0 20000 {f} 0 0 30)\nF2 pump 0 SIN(0 5000 {3 * f} 0 0 -50)\n")
    net = parse_netlist(text)
    kv = ["f(X1.D1)"] if damping.model == "kelvin-voigt" else []  # dashpot across K1
    r = periodic_response(net, outputs=["f(X1.K1)", "x(pump)", *kv], period=period,
                          dt=period / 2000)
    t, w = r.t[:-1], 2 * math.pi * f
    value = {e.name: float(e.value) for e in net.elements}
    # top load = the first spring's tension + the top half-mass's inertia (+ its dashpot)
    top = (r.y[:-1, 0] - value["X1.M0"] * w * w * np.sin(w * t)
           + value.get("X1.DV0", 0.0) * w * np.cos(w * t))
    if kv:
        top = top + r.y[:-1, 2]
    fp = -(20000 * np.sin(w * t + math.radians(30))
           + 5000 * np.sin(3 * w * t - math.radians(50)))
    load, xp = surface_card(t, np.sin(w * t), fp, period=period, rods=RODS, damping=damping,
                            method="lumped", segments=10, harmonics=10)
    # the engine samples SIN as piecewise linear: second order in dt, except that a
    # dashpot on the driven node sees a piecewise-constant velocity (first order: the
    # Kelvin-Voigt difference, 4.7e-3 at T/2000, measured 2.1e-3 at T/4000)
    tol = 1e-2 if kv else 2e-4
    assert np.max(np.abs(load - RODS.buoyant_weight - top)) < tol * np.ptp(top)
    assert np.max(np.abs(xp - r.y[:-1, 1])) < 1e-5 * np.ptp(xp)


@pytest.mark.parametrize(("name", "options"), [
    ("crank_card.csv", {}), ("crank_card_semicolon.csv", {}),
    ("crank_card_whitespace.txt", {}), ("crank_card.json", {}), ("crank_card.mat", {}),
    ("crank_by_position.csv", {"kinematics": "crank:50,0.3"}),
    ("crank_headerless.txt", {"columns": "load,position", "kinematics": "crank:50,0.3",
                              "spm": 6.4}),
])
def test_every_card_format_gets_the_same_downhole_card(name, options):
    """The example crank card in each format the reader takes (netlists/data/cards/formats)."""
    rods = parse_rods('units = "si"\nfluid_sg = 0.9009\n[[section]]\ndiameter = 0.022225\n'
                      'length = 1219.2\nmodulus = 2.05e11\ndensity = 7850\n')
    card = read_card(ROOT / "netlists/data/cards/formats" / name, **options)
    dh = downhole_card(card, rods, damping=Damping("viscous", c=0.4), harmonics=30)
    fo = 900 * 9.81 * 1219.2 * math.pi / 4 * (1.75 * IN) ** 2
    # 200 samples by position and re-timed by the crank law: within 1 %; sampled in time: 0.7 %
    assert dh.fluid_load == pytest.approx(fo, rel=0.012)
    assert dh.pump_stroke == pytest.approx(92.1 * IN, rel=0.002)
    assert abs(dh.energy_residual) < 1e-12


@settings(max_examples=15, deadline=None)
@given(model=st.sampled_from(["viscous", "kelvin-voigt", "maxwell", "sls"]),
       value=st.floats(0.01, 3.0), ratio=st.floats(0.05, 2.0),
       harmonics=st.integers(3, 60))
def test_energy_balance_closes_for_any_damping(model, value, ratio, harmonics):
    params = {"viscous": {"c": value}, "kelvin-voigt": {"tau": value / 50},
              "maxwell": {"tau": value * 3}, "sls": {"ratio": ratio, "tau": value}}[model]
    damping = Damping(model, **params)
    t, xs, fs, _, _ = forward(damping)
    dh = downhole_card(as_card(t, xs, fs), RODS, damping=damping, harmonics=harmonics)
    assert abs(dh.energy_residual) < 1e-10
    assert dh.damping_work > 0
