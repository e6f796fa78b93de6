"""The time engines of ve_circuits.timedomain.lti agree with each other and with closed forms.

Engines: ``dense`` (Van Loan matrix exponentials and a blocked recurrence),
``modal`` (dense eigendecomposition) and ``classical`` (modes of classically
damped second-order networks from a banded symmetric eigenproblem).  The
reference values are the other engines, scipy's ``expm`` of the augmented
system written here, or the closed-form modal solution of a chain from
``numpy.linalg.eigh`` -- never the engine under test alone.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sps
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.numerics.banded import classical_modes
from ve_circuits.timedomain.lti import periodic_steady_state, simulate_lti
from ve_circuits.timedomain.timeresponse import simulate

RTOL = 1e-10


def rel_err(actual: np.ndarray, expected: np.ndarray) -> float:
    return float(np.max(np.abs(actual - expected)) / np.max(np.abs(expected)))


def tree_netlist(rng: np.random.Generator, n: int, damping: str, *, chain: bool = False) -> str:
    """Masses on a random tree (or a chain) of springs, classically damped.

    ``damping``: ``"frame"`` (dashpot to the frame, c = alpha m), ``"kv"``
    (dashpot across every spring, c = beta k), ``"both"`` or ``"none"``.
    """
    alpha, beta = rng.uniform(0.05, 0.5), rng.uniform(1e-4, 2e-3)
    lines = ["F1 n1 0 1"]
    for i in range(1, n + 1):
        m = rng.uniform(0.5, 2.0)
        k = rng.uniform(50.0, 500.0)
        parent = (i - 1 if chain else int(rng.integers(0, i))) if i > 1 else 0
        node = f"n{parent}" if parent else "0"
        lines += [f"M{i} n{i} {m!r}", f"K{i} n{i} {node} {k!r}"]
        if damping in ("frame", "both"):
            lines.append(f"DF{i} n{i} 0 {alpha * m!r}")
        if damping in ("kv", "both"):
            lines.append(f"DK{i} n{i} {node} {beta * k!r}")
    return "\n".join(lines)


def system(text: str, outputs: list[str]):
    ss = numeric_state_space(parse_netlist(text).numeric(), outputs=outputs)
    return ss.A, ss.B, ss.C, ss.D


def random_input(rng: np.random.Generator, t: np.ndarray) -> np.ndarray:
    """A random piecewise-linear force with a few corners."""
    knots = np.sort(rng.uniform(t[0], t[-1], 6))
    return np.interp(t, knots, rng.normal(size=knots.size))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12),
       damping=st.sampled_from(["frame", "kv", "both", "none"]), uniform=st.booleans())
def test_classical_equals_dense_and_modal(seed: int, n: int, damping: str, uniform: bool) -> None:
    rng = np.random.default_rng(seed)
    text = tree_netlist(rng, n, damping)
    A, B, C, D = system(text, [f"x(n{n})", "v(n1)", f"f(K{n})"])
    if uniform:
        t = np.linspace(0.0, 3.0, 601)
    else:
        t = np.concatenate(([0.0], np.sort(rng.uniform(0.0, 3.0, 400)), [3.0]))
        t = np.unique(t)
    u = random_input(rng, t)
    x0 = rng.normal(size=A.shape[0]) * 0.01
    ref = simulate_lti(A, B, C, D, t, u, x0=x0, method="dense")
    got = simulate_lti(A, B, C, D, t, u, x0=x0, method="classical")
    assert got.engine == "classical"
    assert rel_err(got.y, ref.y) <= RTOL
    assert rel_err(got.x, ref.x) <= RTOL
    assert rel_err(got.x_final, ref.x[-1]) <= RTOL * np.max(np.abs(ref.x)) / np.max(
        np.abs(ref.x[-1]))
    modal = simulate_lti(A, B, C, D, t, u, x0=x0, method="modal")
    assert rel_err(modal.y, ref.y) <= RTOL


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 10))
def test_non_classical_damping_is_refused_and_auto_falls_back(seed: int, n: int) -> None:
    """Random dashpots (not proportional to mass or stiffness) do not decouple."""
    rng = np.random.default_rng(seed)
    lines = [tree_netlist(rng, n, "none", chain=True)]
    lines += [f"DX{i} n{i} 0 {rng.uniform(0.1, 3.0)!r}" for i in range(1, n + 1)]
    A, B, C, D = system("\n".join(lines), [f"x(n{n})"])
    assert classical_modes(A, B, C, np.zeros(A.shape[0])) is None
    t = np.linspace(0.0, 2.0, 201)
    u = random_input(rng, t)
    with pytest.raises(ValueError, match="classically damped"):
        simulate_lti(A, B, C, D, t, u, method="classical")
    ref = simulate_lti(A, B, C, D, t, u, method="dense")
    auto = simulate_lti(A, B, C, D, t, u)
    assert auto.engine == "modal"
    assert rel_err(auto.y, ref.y) <= RTOL


def test_classical_against_augmented_expm() -> None:
    """Independent reference: expm of the system augmented with the ramp input."""
    rng = np.random.default_rng(7)
    A, B, C, D = system(tree_netlist(rng, 6, "both"), ["x(n6)", "x(n1)"])
    n = A.shape[0]
    t = np.linspace(0.0, 2.0, 101)
    slope, offset = 0.7, 0.3
    u = offset + slope * t
    # z = [x; u; 1] with u' = slope * 1: exact for a linear input
    F = np.zeros((n + 2, n + 2))
    F[:n, :n] = A
    F[:n, n] = B[:, 0]
    F[n, n + 1] = slope
    z0 = np.zeros(n + 2)
    z0[n], z0[n + 1] = offset, 1.0
    ref = np.array([(sla.expm(F * tk) @ z0)[:n] for tk in t]) @ C.T
    got = simulate_lti(A, B, C, D, t, u, method="classical")
    assert rel_err(got.y, ref) <= RTOL


def test_chain_matches_closed_form_modes() -> None:
    """A uniform chain in [x, v] states: closed form from the eigenvectors of K/M."""
    N, m, c, k = 40, 1.0, 0.5, 100.0
    K = 2 * k * np.eye(N) - k * np.eye(N, k=1) - k * np.eye(N, k=-1)
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K / m, -(c / m) * np.eye(N)]])
    B = np.zeros((2 * N, 1))
    B[N, 0] = 1.0 / m
    C = np.zeros((2, 2 * N))
    C[0, 0] = C[1, N - 1] = 1.0
    t = np.arange(2001) * 1e-2  # the wave reaches the far end after ~4 s
    w2, Phi = np.linalg.eigh(K / m)
    a = c / (2 * m)
    wd = np.sqrt((w2 - a**2).astype(complex))
    q = Phi[0] / m / w2 * (1 - np.exp(-a * t[:, None]) * (np.cos(wd * t[:, None])
                                                           + a / wd * np.sin(wd * t[:, None])))
    ref = q.real @ Phi.T
    got = simulate_lti(A, B, C, np.zeros((2, 1)), t, np.ones_like(t), method="classical")
    assert rel_err(got.y[:, 0], ref[:, 0]) <= RTOL
    assert rel_err(got.y[:, 1], ref[:, N - 1]) <= RTOL


def test_sparse_matrix_input_is_kept_sparse_and_agrees() -> None:
    rng = np.random.default_rng(3)
    A, B, C, D = system(tree_netlist(rng, 8, "frame", chain=True), ["x(n8)"])
    t = np.linspace(0.0, 1.0, 301)
    u = random_input(rng, t)
    ref = simulate_lti(A, B, C, D, t, u, method="dense")
    got = simulate_lti(sps.csr_matrix(A), B, C, D, t, u)
    assert got.engine == "classical"
    assert rel_err(got.y, ref.y) <= RTOL


@pytest.mark.parametrize("damping", ["frame", "kv"])
def test_periodic_steady_state_per_mode(damping: str) -> None:
    rng = np.random.default_rng(11)
    A, B, C, D = system(tree_netlist(rng, 10, damping, chain=True), ["x(n10)", "f(K1)"])
    T = 1.7
    t = np.linspace(0.0, T, 341)
    u = np.sin(2 * np.pi * t / T) + 0.3 * np.cos(6 * np.pi * t / T)
    ref = periodic_steady_state(A, B, C, D, t, u, method="dense")
    got = periodic_steady_state(A, B, C, D, t, u, method="classical")
    assert got.engine == "classical"
    assert rel_err(got.y, ref.y) <= RTOL
    np.testing.assert_allclose(got.x[0], got.x[-1], rtol=0, atol=1e-10 * np.abs(got.x).max())


def test_critical_damping_is_refused() -> None:
    """One mass, critically damped: a defective 2x2 mode."""
    m, k = 1.0, 4.0
    c = 2 * np.sqrt(k * m)
    A = np.array([[-c / m, -1 / m], [k, 0.0]])
    assert classical_modes(A, np.array([[1.0], [0.0]]), np.eye(2), np.zeros(2)) is None


def test_netlist_ladder_uses_classical_and_matches_dense() -> None:
    """From 32 states ``auto`` picks the banded engine; the states are formed on demand."""
    N = 60
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    net = parse_netlist("\n".join(lines))
    r = simulate(net, outputs=[f"x(n{N})", "x(n1)"], t_end=2.0, dt=0.01)
    assert r.engine == "classical"
    ss = r.system
    ref = simulate_lti(ss.A, ss.B, ss.C, ss.D, r.t, r.u, method="dense")
    assert rel_err(r.y, ref.y) <= RTOL
    assert rel_err(r.x, ref.x) <= RTOL


def test_cli_verbose_names_the_engine(tmp_path) -> None:
    net = tmp_path / "lad.net"
    net.write_text("F1 a 0 1\nM1 a 1\nK1 a b 100\nM2 b 1\nK2 b 0 100\nD1 a 0 0.5\nD2 b 0 0.5\n")
    out = subprocess.run([sys.executable, "-m", "ve_circuits", "simulate", str(net), "--to",
                          "x(b)", "--t-end", "1", "--verbose"], capture_output=True, text=True,
                         timeout=60, env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.returncode == 0, out.stderr
    assert "engine: modal (4 states" in out.stderr


def augmented_with_sine(A, B, C, D, w: float):
    """The plant driven through input 0 by a sine generator w' = [[0, w], [-w, 0]] w."""
    n = A.shape[0]
    S = np.array([[0.0, w], [-w, 0.0]])
    c = np.array([1.0, 0.0])
    Aa = np.zeros((n + 2, n + 2))
    Aa[:n, :n], Aa[n:, n:], Aa[:n, n:] = A, S, np.outer(B[:, 0], c)
    Ba = np.zeros((n + 2, B.shape[1]))
    Ba[:n] = B
    Ca = np.zeros((C.shape[0], n + 2))
    Ca[:, :n], Ca[:, n:] = C, np.outer(D[:, 0], c)
    return Aa, Ba, Ca


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), damping=st.sampled_from(["frame", "kv"]))
def test_sine_generator_states_keep_the_classical_engine(seed: int, damping: str) -> None:
    """A source's own linear generator (exosystem) appended to a ladder's states."""
    rng = np.random.default_rng(seed)
    n_mass = int(rng.integers(16, 24))
    A, B, C, D = system(tree_netlist(rng, n_mass, damping, chain=True),
                        [f"x(n{n_mass})", "a(n1)"])
    Aa, Ba, Ca = augmented_with_sine(A, B, C, D, float(rng.uniform(0.5, 5.0)))
    t = np.linspace(0.0, 4.0, 801)
    u = random_input(rng, t)
    x0 = np.zeros(Aa.shape[0])
    x0[-2:] = rng.normal(size=2)
    ref = simulate_lti(Aa, Ba, Ca, D, t, u, x0=x0, method="dense")
    got = simulate_lti(Aa, Ba, Ca, D, t, u, x0=x0)
    assert got.engine == "classical"
    assert rel_err(got.y, ref.y) <= RTOL
    assert rel_err(got.x, ref.x) <= RTOL


def test_generator_resonant_with_an_undamped_mode_falls_back() -> None:
    """Forcing an undamped chain at one of its frequencies: secular growth, no closed form."""
    rng = np.random.default_rng(5)
    A, B, C, D = system(tree_netlist(rng, 20, "none", chain=True), ["x(n20)"])
    w = float(np.max(np.abs(np.linalg.eigvals(A).imag)))
    Aa, Ba, Ca = augmented_with_sine(A, B, C, D, w)
    t = np.linspace(0.0, 2.0, 401)
    x0 = np.zeros(Aa.shape[0])
    x0[-1] = 1.0
    got = simulate_lti(Aa, Ba, Ca, D, t, np.zeros_like(t), x0=x0)
    ref = simulate_lti(Aa, Ba, Ca, D, t, np.zeros_like(t), x0=x0, method="dense")
    assert got.engine != "classical"
    assert rel_err(got.y, ref.y) <= 1e-8
