"""Time responses against closed forms written here (never ve_circuits' own transfer functions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.signal import residue

from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist, read_netlist
from ve_circuits.timedomain import timeresponse as simmod
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.timeresponse import (
    LBF,
    load_series,
    parse_waveform,
    periodic_response,
    simulate,
)

ROOT = Path(__file__).resolve().parents[2]
NETS = ROOT / "netlists"
m, k, c0, k0, W0 = 1.0, 4.0, 0.2, 4.0, 10.0


def step_by_residues(num: list[float], den: list[float], t: np.ndarray, W: float) -> np.ndarray:
    """Inverse Laplace of G(s) W / s by residues (simple poles)."""
    r, p, direct = residue(np.asarray(num) * W, np.polymul(den, [1.0, 0.0]))
    assert len(direct) == 0 or np.all(np.asarray(direct) == 0)
    return np.real(np.exp(np.outer(t, p)) @ r)


def _doc_accuracy() -> float:
    """docs/simulation.md's accuracy sentence, read: its bound is the one these tests assert
    (the Kelvin, Maxwell and stiff-network closed forms below), and the stiff network it
    describes is the one simulated here."""
    import re

    text = " ".join((ROOT / "docs" / "simulation.md").read_text(encoding="utf-8").split())
    found = re.search(r"Accuracy: the Kelvin and Maxwell step responses agree with their closed "
                      r"forms \(residues of the hand-derived transfer functions\) to better than "
                      r"(1e-\d+) relative; stiff networks \(time constants 1e-6 s and 1e3 s in one "
                      r"model, step 1 s\) too", text)
    assert found, "docs/simulation.md: the accuracy sentence changed: update this test"
    return float(found.group(1))


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_kelvin_step_matches_closed_form():
    # x(mid)/F = k / (m c0 s^3 + m (k + k0) s^2 + k c0 s + k k0)
    den = [m * c0, m * (k + k0), k * c0, k * k0]
    r = simulate(read_netlist(NETS / "kelvin.net"), outputs=["x(mid)", "a(top)"], t_end=30.0,
                 dt=0.01)
    expected = step_by_residues([k], den, r.t, W0)
    assert max_rel(r["x(mid)"], expected) < _doc_accuracy()
    assert r["a(top)"][0] == pytest.approx(W0 / m, rel=1e-12)


def test_maxwell_step_matches_closed_form():
    # x(top)/F = (c0 s + k0) / (m c0 s^3 + m k0 s^2 + c0 (k + k0) s + k k0)
    den = [m * c0, m * k0, c0 * (k + k0), k * k0]
    r = simulate(read_netlist(NETS / "maxwell.net"), outputs=["x(top)", "a(top)", "v(top)"],
                 t_end=30.0, dt=0.01)
    expected = step_by_residues([c0, k0], den, r.t, W0)
    assert max_rel(r["x(top)"], expected) < _doc_accuracy()
    assert r["a(top)"][0] == pytest.approx(W0 / m, rel=1e-12)
    assert r["v(top)"][0] == 0.0
    assert r["x(top)"].max() == pytest.approx(4.638, abs=5e-4)


def paper_maxwell(t: np.ndarray, y0: np.ndarray) -> np.ndarray:
    """The paper's state form y' = A y + f, F' term dropped, solved with expm.

    ``t`` is uniform from 0 or not: every sample is ``y_inf + expm(A t) (y0 - y_inf)``,
    stepped with one ``expm(A h)`` per distinct step (exact for a constant f).
    """
    A = np.array([[0, 1, 0], [0, 0, 1], [-k * k0 / (m * c0), -(k + k0) / m, -k0 / c0]])
    f = np.array([0, 0, k0 * W0 / (m * c0)])
    y_inf = -np.linalg.solve(A, f)
    e = sla.expm(A * t[0]) @ (y0 - y_inf)
    out = np.empty(t.size)
    out[0] = y_inf[0] + e[0]
    h = np.diff(t)
    Phi = sla.expm(A * h[0])
    for i, hi in enumerate(h, start=1):
        e = (Phi if hi == h[0] else sla.expm(A * hi)) @ e
        out[i] = y_inf[0] + e[0]
    return out


def test_maxwell_consistent_start_against_paper_form():
    r = simulate(read_netlist(NETS / "maxwell.net"), outputs=["x(top)"], t_end=30.0, dt=0.01)
    t = r.t[::5]
    dropped = paper_maxwell(t, np.zeros(3))  # F' dropped, u''(0) = 0
    # The F' = W0 delta(t) term only sets u''(0+) = W0/m; with that start the paper's form
    # is the netlist's response.
    consistent = paper_maxwell(t, np.array([0.0, 0.0, W0 / m]))
    assert max_rel(r["x(top)"][::5], consistent) < 1e-9
    assert np.max(np.abs(dropped - consistent)) == pytest.approx(0.23, abs=0.005)
    # Peaks on a fine grid around the first maximum.  The issue quotes 4.618 m for the
    # F'-dropped form; the exact solution peaks at 4.627 m (t = 1.615 s).
    fine = 1.4 + 0.0005 * np.arange(801)
    assert paper_maxwell(fine, np.array([0.0, 0.0, W0 / m])).max() == pytest.approx(4.638,
                                                                                    abs=5e-4)
    assert paper_maxwell(fine, np.zeros(3)).max() == pytest.approx(4.627, abs=5e-4)


def test_pwl_ramp_is_exact_on_a_coarse_grid():
    # m x'' + k x = a t  ->  x = (a/k) (t - sin(w t)/w),  w = sqrt(k/m)
    net = parse_netlist("M1 a 1\nK1 a 0 4\nF1 a 0 PWL(0 0 10 20)")
    r = simulate(net, outputs=["x(a)"], t_end=5.0, dt=0.5)
    expected = (2.0 / 4.0) * (r.t - np.sin(2.0 * r.t) / 2.0)
    assert np.max(np.abs(r["x(a)"] - expected)) < 1e-12


def test_stiff_network_matches_closed_form():
    # Two Kelvin units in series: time constants 1e-6 s and 1e3 s
    net = parse_netlist("K1 a b 1e6\nD1 a b 1\nK2 b 0 1\nD2 b 0 1e3\nF1 a 0 2")
    r = simulate(net, outputs=["x(a,b)", "x(b)"], t_end=5000.0, dt=1.0)
    assert max_rel(r["x(b)"], 2.0 * (1 - np.exp(-r.t / 1e3))) < _doc_accuracy()
    ab = 2e-6 * (1 - np.exp(-r.t / 1e-6))
    assert max_rel(r["x(a,b)"], ab) < _doc_accuracy()


def test_velocity_source_on_a_mass_jumps_at_start():
    net = parse_netlist("M1 a 2\nK1 a 0 4\nV1 a 0 3")
    r = simulate(net, outputs=["v(a)", "f(K1)", "x(a)"], t_end=2.0, dt=0.1)
    assert r["v(a)"][0] == pytest.approx(3.0)
    assert np.allclose(r["x(a)"], 3.0 * r.t, rtol=1e-12, atol=1e-14)
    assert np.allclose(r["f(K1)"], 4 * 3.0 * r.t, rtol=1e-12, atol=1e-13)


def test_initial_values_free_vibration():
    net = parse_netlist("M1 a 1\nK1 a 0 4\nF1 a 0 0")
    r = simulate(net, outputs=["x(a)"], t_end=3.0, dt=0.01, initial={"f(K1)": 2.0})
    assert np.max(np.abs(r["x(a)"] - 0.5 * np.cos(2 * r.t))) < 1e-12
    with pytest.raises(AnalysisError, match="no such state"):
        simulate(net, outputs=["x(a)"], t_end=1.0, initial={"x(b)": 1.0})


def test_inputs_override_and_errors():
    net = read_netlist(NETS / "kelvin.net")
    r = simulate(net, outputs=["f(F1)"], t_end=2.0, dt=0.5, inputs={"F1": wf.Sine(0, 1, 0.25)})
    assert np.allclose(r["f(F1)"], np.sin(2 * np.pi * 0.25 * r.t), atol=1e-12)
    with pytest.raises(AnalysisError, match="unknown source"):
        simulate(net, outputs=["x(mid)"], t_end=1.0, inputs={"F9": wf.Step(1.0)})
    t = np.linspace(0, 1, 11)
    r2 = simulate(net, outputs=["f(F1)"], t=t, inputs={"F1": 2 * t})
    assert np.allclose(r2.y[:, 0], 2 * t)
    assert set(r2.outputs) == {"f(F1)"}


def test_breakpoints_are_on_the_grid():
    net = parse_netlist("M1 a 1\nK1 a 0 4\nF1 a 0 PWL(0 0 0.123 1 0.777 -1)")
    r = simulate(net, outputs=["x(a)"], t_end=1.0, dt=0.1)
    assert np.any(np.isclose(r.t, 0.123, rtol=0, atol=1e-15))
    assert np.any(np.isclose(r.t, 0.777, rtol=0, atol=1e-15))
    assert np.all(np.isclose(r.t[None, :], 0.1 * np.arange(11)[:, None], atol=1e-12).any(1))


def test_chunked_run_equals_one_shot(monkeypatch):
    net = read_netlist(NETS / "maxwell.net")
    one = simulate(net, outputs=["x(top)", "a(top)"], t_end=10.0, dt=0.01)
    monkeypatch.setattr(simmod, "CHUNK", 97)
    seen: list[float] = []
    chunked = simulate(net, outputs=["x(top)", "a(top)"], t_end=10.0, dt=0.01,
                       progress=seen.append)
    assert np.allclose(chunked.y, one.y, rtol=0, atol=1e-12)
    assert seen[-1] == 1.0 and len(seen) > 5


def test_periodic_equals_long_simulation():
    load = load_series(NETS / "data" / "polished_rod_load.csv", periodic=True)
    T = load.period
    for name, out in (("kelvin", "x(mid)"), ("maxwell", "x(top)")):
        net = read_netlist(NETS / f"{name}.net")
        p = periodic_response(net, outputs=[out], inputs={"F1": load}, dt=0.05)
        # Slowest decay: Kelvin poles -0.025 +- 1.41j; 120 periods (1124 s) -> e^-28 ~ 1e-12.
        cycles = 120
        long = simulate(net, outputs=[out], t=np.concatenate(
            [c * T + p.t[:-1] for c in range(cycles)] + [[cycles * T]]), inputs={"F1": load})
        last = long.y[-p.t.size:, 0]
        assert max_rel(last, p.y[:, 0]) < 1e-9
        assert np.allclose(p.x[0], p.x[-1], rtol=1e-12, atol=1e-9 * np.abs(p.x).max())


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mass=st.floats(0.2, 5), stiff=st.floats(0.5, 20), damp=st.floats(0.1, 5),
       amp=st.floats(-3, 3).map(lambda v: round(v, 3)), freq=st.sampled_from([0.5, 1.0, 2.0]))
def test_periodic_is_a_fixed_point_of_one_period(mass, stiff, damp, amp, freq):
    net = parse_netlist(f"M1 a {mass}\nK1 a b {stiff}\nK2 b 0 {stiff / 2}\nD1 b 0 {damp}\n"
                        f"F1 a 0 PULSE(0 {amp} 0 0.1 0.2 0.3 {1 / freq})")
    p = periodic_response(net, outputs=["x(a)", "f(K1)"], dt=0.01)
    again = simulate(net, outputs=["x(a)", "f(K1)"], t=p.t, initial=dict(zip(p.states, p.x[0],
                                                                           strict=True)))
    scale = max(np.abs(p.y).max(), 1e-300)
    assert np.max(np.abs(again.y - p.y)) <= 1e-9 * scale


def test_periodic_refuses_non_periodic_and_free_masses():
    net = read_netlist(NETS / "kelvin.net")
    with pytest.raises(AnalysisError, match="not periodic"):
        periodic_response(net, outputs=["x(mid)"], period=2.0,
                          inputs={"F1": wf.Pwl((0.0, 1.0), (0.0, 1.0))})
    free = parse_netlist("M1 a 1\nD1 a 0 1\nF1 a 0 SIN(0 1 1)")
    with pytest.raises(AnalysisError, match="periodic"):
        periodic_response(free, outputs=["x(a)"])


def test_load_series_units_and_errors(tmp_path):
    good = tmp_path / "f.csv"
    good.write_text("# comment\ntime [ms],load [lbf]\n0,1\n500,2\n")
    s = load_series(good)
    assert s.times == (0.0, 0.5)
    assert s.values == (LBF, 2 * LBF)
    cases = {
        "t,f\n0,1\n0,2\n": ":3: error: time 0 does not increase",
        "t,f\n0,1\n1,nan\n": ":3: error: NaN",
        "t,f\n0,1\n": "fewer than two data rows",
        "t [s],f [furlong]\n0,1\n1,2\n": ":1: error: unknown unit 'furlong'",
        "t,f\n0,1\n1,x\n": ":3: error: bad data row",
    }
    for text, message in cases.items():
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(NetlistError, match=message.replace("(", r"\(")):
            load_series(bad)
    with pytest.raises(NetlistError, match="no such file"):
        load_series(tmp_path / "missing.csv")


def test_shipped_load():
    path = NETS / "data" / "polished_rod_load.csv"
    header = path.read_text().lower()
    assert "synthetic" in header and "lbf" in header
    s = load_series(path, periodic=True)
    t, f = np.asarray(s.times), np.asarray(s.values) / LBF
    assert np.allclose(np.diff(t), 1 / 30, atol=1e-6)
    assert 60 / s.period == pytest.approx(6.4, abs=0.05)
    assert f.min() == pytest.approx(7300, abs=1) and f.max() == pytest.approx(12200, abs=1)
    assert f[0] == f[-1]
    for name in ("kelvin", "maxwell"):
        r = periodic_response(read_netlist(NETS / f"{name}.net"), outputs=["x(top)"],
                              inputs={"F1": s}, dt=0.05)
        assert np.all(np.isfinite(r.y)) and np.ptp(r.y) > 0


def test_csv_source_in_netlist(tmp_path):
    (tmp_path / "f.csv").write_text("t [s],F [kN]\n0,0\n1,0.002\n2,0.002\n")
    (tmp_path / "n.net").write_text("M1 a 1\nK1 a 0 4\nF1 a 0 CSV(f.csv)\n")
    r = simulate(read_netlist(tmp_path / "n.net"), outputs=["f(F1)"], t_end=2.0, dt=0.5)
    assert np.allclose(r["f(F1)"], np.interp(r.t, [0, 1, 2], [0, 2, 2]))


def test_parse_waveform_uses_the_netlist_parser():
    net = read_netlist(NETS / "maxwell.net")
    assert parse_waveform("SIN(0 {W0} 0.5)", net, "F1") == wf.Sine(0, 10, 0.5)
    assert parse_waveform("PWL(0 0 1 {2*W0})", net, "f1") == wf.Pwl((0, 1), (0, 20))
    assert parse_waveform("7", net, "F1") == wf.Step(7.0)
    for bad in ("__import__('os')", "SIN(0 1", "SIN(0 {nope} 1)"):
        with pytest.raises(NetlistError):
            parse_waveform(bad, net, "F1")
    with pytest.raises(AnalysisError, match="no source"):
        parse_waveform("1", net, "K1x")


def test_a_card_file_drives_a_source_in_its_declared_units_and_stroke(tmp_path):
    """The package's card files say their units and speed in comments ('# units: time=s,
    position=in, load=lbf', '# spm: 6.4') and sample one stroke without its closing row.
    Read as a series: the position in inches (it was taken as metres), and periodic with
    the stroke 60/6.4 = 9.375 s, closed by the first sample."""
    from ve_circuits.timedomain.timeresponse import load_series

    card = Path(__file__).resolve().parents[2] / "netlists" / "data" / "cards" / \
        "rodstring_20seg.csv"
    s = load_series(card)
    assert s.times[3] == pytest.approx(0.1) and s.values[3] == pytest.approx(
        0.1458933738 * 0.0254, rel=1e-12)
    p = load_series(card, periodic=True)
    assert p.times[-1] == pytest.approx(60 / 6.4, rel=1e-12) and p.values[-1] == p.values[0]
    assert p.period == pytest.approx(9.375, rel=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text(card.read_text().replace("# spm: 6.4", "# spm: 6"))
    from ve_circuits.errors import NetlistError as Err

    with pytest.raises(Err, match=r"spans 9\.36667 s but '# spm: 6' makes the stroke 10 s"):
        load_series(bad, periodic=True)
