"""The periodic start by GMRES with the march as the product (timedomain/periodic_start.py).

Expected values come from elsewhere: ``scipy.linalg.expm`` (the modal products), the
dense start ``solve(I - expm(A T), x(T))`` over the exact segment run (a few hundred
states, where both run), an independent Fourier/phasor solution of a 1000-segment
ladder written here (exact Fourier coefficients of the periodic PWL force, a banded
solve of ``(K - w^2 M + i w C) X = F`` per harmonic), and ``simulate`` from the start
found, which must come back to it after one period.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sla

from ve_circuits.errors import AnalysisError, ResourceError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.numerics.banded import classical_modes
from ve_circuits.timedomain import timeresponse as tr
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.periodic_start import krylov_start, residual_tolerance
from ve_circuits.timedomain.timeresponse import periodic_response, simulate

MASS, STIFF, DAMP, T = 1.0, 100.0, 0.5, 4.0
# a periodic force with corners at odd times, and its period's knots
KNOTS = ((0.0, 0.7123, 2.3457, 3.1, 4.0), (0.0, 1.0, -0.4, 0.2, 0.0))


def _ladder(N: int, sources: str, damp: float = DAMP) -> str:
    lines = [sources]
    lines += [f"M{i} n{i} {MASS}" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} {STIFF}" for i in range(1, N)] + [f"K{N} n{N} 0 {STIFF}"]
    if damp:
        lines += [f"D{i} n{i} 0 {damp}" for i in range(1, N + 1)]
    return "\n".join(lines)


def _plant(N: int) -> np.ndarray:
    net = parse_netlist(_ladder(N, "F1 n1 0 0"))
    return np.asarray(tr._system(net, ["x(n1)"], None)[1].A)


def test_the_modal_products_are_the_matrix_exponential():
    A = _plant(40)
    n = A.shape[0]
    modes = classical_modes(A, np.zeros((n, 1)), np.zeros((1, n)), np.zeros(n))
    x = np.random.default_rng(3).standard_normal(n)
    z = modes.project_state(x)
    np.testing.assert_allclose(modes.state_of(z), x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(modes.state_of(np.exp(modes.lam * 1.3) * z),
                               sla.expm(1.3 * A) @ x, rtol=0, atol=1e-11)
    start = krylov_start(modes, 1.3, x, cond=modes.cond)
    np.testing.assert_allclose(start.x0, np.linalg.solve(np.eye(n) - sla.expm(1.3 * A), x),
                               rtol=0, atol=1e-10 * np.max(np.abs(start.x0)))
    assert start.residual <= start.tolerance and 1 <= start.products <= 8


@pytest.mark.parametrize("sources", [
    "F1 n1 0 PULSE(0 1 0.3 0 0.5 1.1 4)",  # jumps: the run is cut at both edges
    "F1 n1 0 0\nF2 n3 0 SIN(0.1 0.5 0.5)",  # a periodic series plus a sine generator
])
@pytest.mark.slow
def test_gmres_start_matches_the_dense_start_at_400_states(sources, monkeypatch):
    net = parse_netlist(_ladder(200, sources))
    inputs = {"F1": wf.Series(*KNOTS, periodic=True)} if "F2" in sources else None
    out = ["x(n2)", "x(n200)", "f(K1)"]
    r = periodic_response(net, outputs=out, inputs=inputs, period=T, dt=4e-3)
    assert "GMRES" in r.start
    monkeypatch.setattr(tr, "_KRYLOV_MIN", 10**9)  # the dense expm start
    d = periodic_response(net, outputs=out, inputs=inputs, period=T, dt=4e-3)
    assert d.start.startswith("dense expm")
    np.testing.assert_allclose(r.y, d.y, rtol=0, atol=1e-9 * np.max(np.abs(d.y)))


def test_a_sampled_polished_rod_motion_on_400_states_matches_the_dense_start(monkeypatch):
    # a periodic series has a corner at T: the per-mode route read past the grid's end
    # there (IndexError) before; a displacement source at the top, 31 samples per stroke
    net = parse_netlist(_ladder(200, "S1 n1 0 0"))
    tt = np.linspace(0.0, T, 31)
    motion = wf.Series(tuple(tt), tuple(0.5 * (1 - np.cos(2 * np.pi * tt / T))
                                        + 0.05 * np.sin(6 * np.pi * tt / T)), periodic=True)
    out = ["f(K1)", "x(n200)"]
    r = periodic_response(net, outputs=out, inputs={"S1": motion}, dt=3e-3)
    assert r.start.startswith("per-mode closed form")
    monkeypatch.setattr(tr, "_PERIODIC_MODAL_MIN", 10**9)
    monkeypatch.setattr(tr, "_KRYLOV_MIN", 10**9)
    d = periodic_response(net, outputs=out, inputs={"S1": motion}, dt=3e-3)
    assert d.start.startswith("dense expm")
    scale = np.max(np.abs(d.y), axis=0)
    np.testing.assert_allclose(r.y / scale, d.y / scale, rtol=0, atol=1e-9)


def test_the_state_comes_back_after_one_period():
    net = parse_netlist(_ladder(200, "F1 n1 0 PULSE(0 1 0.3 0 0.5 1.1 4)"))
    r = periodic_response(net, outputs=["x(n2)"], period=T, dt=4e-3)
    again = simulate(net, outputs=["x(n2)"], t_end=T, dt=4e-3, initial=r.x[0])
    # to the tolerance GMRES was held to (the march's rounding cond * n * eps, x100)
    tol = residual_tolerance(r.x.shape[1], r.cond)
    assert np.linalg.norm(again.x[-1] - r.x[0]) <= tol * np.linalg.norm(r.x[0])
    np.testing.assert_allclose(again["x(n2)"], r["x(n2)"], rtol=0,
                               atol=1e-10 * np.max(np.abs(r["x(n2)"])))


def _fourier(k: np.ndarray) -> np.ndarray:
    """Exact coefficients c_k = (1/T) int_0^T F e^{-i w_k t} dt of the continuous
    periodic PWL force (by parts twice: only the slopes remain)."""
    t, f = (np.asarray(a) for a in KNOTS)
    slope = np.diff(f) / np.diff(t)
    w = 2 * np.pi * k / T
    e = np.exp(-1j * np.outer(w, t))
    return (e[:, 1:] - e[:, :-1]) @ slope / (T * w**2)


@pytest.mark.slow
def test_1000_segment_ladder_matches_an_independent_harmonic_solution():
    N = 1000
    net = parse_netlist(_ladder(N, "F1 n1 0 0\nF2 n3 0 SIN(0.1 0.5 0.5)"))
    r = periodic_response(net, outputs=["x(n1)", f"x(n{N})"], period=T, dt=4e-3,
                          inputs={"F1": wf.Series(*KNOTS, periodic=True)})
    assert "GMRES" in r.start and r.system.A.shape == (2 * N, 2 * N)
    # (K - w^2 M + i w C) X = F: tridiagonal K, diagonal M and C, by banded solves
    diag = np.full(N, 2 * STIFF)
    diag[0] = STIFF  # n1 has only K1 above it (the force end)
    band = np.zeros((3, N), complex)
    band[0, 1:] = band[2, :-1] = -STIFF

    def solve(w: float, rhs: np.ndarray) -> np.ndarray:
        band[1] = diag - w**2 * MASS + 1j * w * DAMP
        return sla.solve_banded((1, 1), band, rhs)

    e1, e3 = np.zeros(N), np.zeros(N)
    e1[0], e3[2] = 1.0, 1.0
    mean = np.trapezoid(KNOTS[1], KNOTS[0]) / T
    want = np.outer(np.ones(r.t.size), solve(0.0, mean * e1 + 0.1 * e3).real[[0, N - 1]])
    ks = np.arange(1, 3001)
    for k, c in zip(ks, _fourier(ks), strict=True):
        w = 2 * np.pi * k / T
        X = solve(w, c * e1 + (0.5 / 2j * e3 if k == 2 else 0.0))[[0, N - 1]]
        want += 2 * np.real(np.exp(1j * w * r.t)[:, None] * X[None, :])
    got = np.column_stack([r["x(n1)"], r[f"x(n{N})"]])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.max(np.abs(want)))


def test_an_undamped_chain_under_a_pulse_is_refused():
    net = parse_netlist(_ladder(200, "F1 n1 0 PULSE(0 1 0.3 0 0.5 1.1 4)", damp=0.0))
    with pytest.raises(AnalysisError, match=r"no periodic steady state.*imaginary axis"):
        periodic_response(net, outputs=["x(n2)"], period=T, dt=4e-3)


def test_a_mode_nearly_resonant_with_the_period_is_refused_by_name():
    # m = 1, k = (2 pi)^2: 1 Hz, period 1 s, Re(lam) = -5e-8: 1/|1 - e^{lam T}| = 2e7.
    # Not a pole on the imaginary axis by the periodic rule (|Re lam| T > 1e-9 ||A|| T) ...
    w = 2 * np.pi
    A = np.array([[-1e-7, -1.0], [w**2, 0.0]])
    modes = classical_modes(A, np.zeros((2, 1)), np.zeros((1, 2)), np.zeros(2))
    tr._refuse_without_periodic_state(modes.lam, 1.0, float(np.linalg.norm(A, 1)))
    # ... but a march with error amplification 1e3 (cond * n * eps = 4.4e-13) times 2e7
    # is beyond the 1e-6 accepted
    with pytest.raises(AnalysisError, match=r"mode at 1 Hz.*add damping"):
        krylov_start(modes, 1.0, np.array([1.0, 0.0]), cond=1e3)
    # with a march accurate to 4.4e-16 it is found: against solve(I - expm(A T), b)
    start = krylov_start(modes, 1.0, np.array([1.0, 0.0]), cond=1.0)
    want = np.linalg.solve(np.eye(2) - sla.expm(A), [1.0, 0.0])
    assert np.linalg.norm(start.x0 - want) <= 1e-6 * np.linalg.norm(want)  # normwise


@pytest.mark.slow
def test_verbose_names_the_periodic_start(tmp_path):
    path = tmp_path / "ladder.net"
    path.write_text(_ladder(200, "F1 n1 0 PULSE(0 1 0.3 0 0.5 1.1 4)") + "\n")
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(path), "--to",
                           "x(n2)", "--periodic", "--t-end", "4", "--dt", "0.004", "--verbose"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "periodic start: sparse GMRES" in done.stderr and "residual" in done.stderr


@pytest.mark.slow
def test_a_large_model_without_classical_damping_is_refused_with_the_reason():
    # 2,700 segments (5,400 states, sparse) with dashpots not in proportion to the masses:
    # no banded modes, so no GMRES start; the dense start is refused by the budget
    N = 2700
    text = _ladder(N, "F1 n1 0 PULSE(0 1 0.3 0 0.5 1.1 4)", damp=0.0)
    text += "\n" + "\n".join(f"D{i} n{i} 0 {0.5 + 0.4 * (i % 3)}" for i in range(1, N + 1))
    with pytest.raises(ResourceError, match=r"2 GiB.*needs a classically damped model"):
        periodic_response(parse_netlist(text), outputs=["x(n2)"], period=T, dt=4e-2)


@pytest.mark.slow
def test_stiff_rod_units_are_not_mistaken_for_marginal_poles():
    # rod-string numbers: k = 2e8 N/m per segment puts 2e8 in A (spring-force states), the
    # poles have Re = -0.3 /s (e^{-0.3} per 1 s period): the rule |Re lam| T <= 1e-9 ||A|| T
    # called them marginal; against the last period of a 100-period run from rest
    N, T = 40, 1.0
    lines = ["F1 n1 0 PULSE(0 1000 0.1 0 0 0.4 1)"]
    lines += [f"M{i} n{i} 1.2" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} 2e8" for i in range(1, N)] + [f"K{N} n{N} 0 2e8"]
    lines += [f"D{i} n{i} 0 0.72" for i in range(1, N + 1)]
    net = parse_netlist("\n".join(lines))
    r = periodic_response(net, outputs=["x(n1)", "f(K1)"], period=T, dt=5e-3)
    assert "GMRES" in r.start
    long = simulate(net, outputs=["x(n1)", "f(K1)"], t_end=100 * T, dt=5e-3)
    last = long.y[-r.t.size:]  # e^{-0.3 * 99} of the start-up is left: 1e-13
    scale = np.max(np.abs(last), axis=0)
    np.testing.assert_allclose(r.y / scale, last / scale, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_blocked_modes_start_satisfies_the_periodic_condition_by_expm_multiply():
    # 4,100 modes: the eigenvectors come in blocks (banded.BLOCKED_FROM); the condition
    # (I - e^{A T}) x0 = b is checked with scipy's expm_multiply on the sparse A (no modes)
    from scipy.sparse.linalg import expm_multiply

    from ve_circuits.numerics.banded import TridiagonalVectors

    N = 4100
    A = tr._system(parse_netlist(_ladder(N, "F1 n1 0 0")), ["x(n1)"], None)[1].A
    n = A.shape[0]
    modes = classical_modes(A, np.zeros((n, 1)), np.zeros((1, n)), np.zeros(n))
    assert isinstance(modes._basis[3], TridiagonalVectors)
    b = np.random.default_rng(0).standard_normal(n)
    start = krylov_start(modes, T, b, cond=modes.cond)
    residual = np.linalg.norm(start.x0 - expm_multiply(A * T, start.x0) - b)
    assert residual <= start.tolerance * np.linalg.norm(b)
    assert start.products <= 3


def test_a_march_that_does_not_close_is_refused_not_answered(monkeypatch):
    # fault injection: every product of the march is off by 1e-7 (relative, random), far
    # beyond its rounding; GMRES cannot reach the tolerance and says so, naming the mode
    from ve_circuits.numerics.banded import ClassicalModes

    A = _plant(40)
    n = A.shape[0]
    modes = classical_modes(A, np.zeros((n, 1)), np.zeros((1, n)), np.zeros(n))
    exact = ClassicalModes.state_of
    rng = np.random.default_rng(5)

    def noisy(self, z, *, keep=False):
        x = exact(self, z, keep=keep)
        return x + 1e-7 * np.linalg.norm(x) * rng.standard_normal(x.size) / np.sqrt(x.size)

    monkeypatch.setattr(ClassicalModes, "state_of", noisy)
    with pytest.raises(AnalysisError,
                       match=r"did not converge: GMRES left a residual .* damped: the mode at"):
        krylov_start(modes, 1.3, rng.standard_normal(n), cond=modes.cond)
