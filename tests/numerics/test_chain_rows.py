"""Rows of a chain's eigenvectors by recurrence, and the ladder response built on them,
against the closed form of the uniform free-fixed chain.

The chain n1 - K - n2 - ... - nN - K - frame of equal masses has the stiffness matrix
(k/m) tridiag(-1, [1, 2, ..., 2], -1), whose modes are known in closed form:
kappa_j = 4 (k/m) sin^2(theta_j), u_j(i) = sqrt(2 / (N + 1/2)) cos((2i - 1) theta_j),
theta_j = (2j - 1) pi / (2 (2N + 1)).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from ve_circuits.netlist.parser import parse_plain
from ve_circuits.numerics import banded
from ve_circuits.numerics.banded import chain_rows
from ve_circuits.timedomain.timeresponse import simulate


def _theta(n: int) -> np.ndarray:
    return (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * (2 * n + 1))


def _chain(n: int, k_over_m: float) -> tuple[np.ndarray, np.ndarray]:
    a = np.full(n, 2 * k_over_m)
    a[0] = k_over_m
    return a, np.full(n - 1, -k_over_m)


def test_rows_and_refined_eigenvalues_match_the_closed_form():
    n, km = 3000, 100.0
    a, b = _chain(n, km)
    kappa = sla.eigvalsh_tridiagonal(a, b, lapack_driver="sterf")
    rows = np.array([0, 1, n // 2, n - 1])
    Z, refined, residual = chain_rows(a, b, kappa, rows)
    th = _theta(n)
    exact_kappa = 4 * km * np.sin(th) ** 2
    U = np.sqrt(2 / (n + 0.5)) * np.cos((2 * rows[:, None] + 1) * th[None, :])
    # the lowest eigenvalue: dsterf is ~eps ||T|| off, the Newton step makes it relative
    assert abs(refined[0] - exact_kappa[0]) < 1e-13 * exact_kappa[0]
    assert np.max(np.abs(refined - exact_kappa) / exact_kappa) < 1e-12
    assert residual < 1e-10
    # one sign per column (a vector's sign is arbitrary): every row with it
    scale = np.sqrt(2 / (n + 0.5))
    err = np.abs(Z * np.sign(Z[0] * U[0])[None, :] - U) / scale
    assert np.max(err[:, :100]) < 1e-12  # the low modes, which carry a displacement
    assert np.max(err) < 1e-7  # near the top of the band: eps ||T|| / gap


def test_a_split_chain_is_refused():
    a, b = _chain(10, 1.0)
    b[4] = 0.0
    assert chain_rows(a, b, np.linalg.eigvalsh(np.diag(a)), np.array([0])) is None


def _ladder(n: int) -> str:
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, n)] + [f"K{n} n{n} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, n + 1)]
    return "\n".join(lines)


def _closed_form(n: int, t: np.ndarray) -> np.ndarray:
    """x(n1), x(nN) of the frame-damped ladder (m = 1, k = 100, c = 0.5) under a unit
    step force on n1 from rest: sum over modes of u_j(1) u_j(i) q_j(t), with
    q'' + c q' + kappa q = 1: q = (1 - e^(-ct/2) (cosh(mu t) + (c/2) sinh(mu t)/mu)) / kappa,
    mu = sqrt(c^2/4 - kappa) (complex for the underdamped modes)."""
    th = _theta(n)
    kappa = 400.0 * np.sin(th) ** 2
    u1 = np.sqrt(2 / (n + 0.5)) * np.cos(th)
    un = np.sqrt(2 / (n + 0.5)) * np.cos((2 * n - 1) * th)
    mu = np.sqrt((0.0625 - kappa).astype(complex))[None, :]
    tt = t[:, None]
    q = ((1 - np.exp(-0.25 * tt) * (np.cosh(mu * tt) + 0.25 * np.sinh(mu * tt) / mu))
         / kappa[None, :]).real
    return np.column_stack((q @ (u1 * u1), q @ (u1 * un)))


@pytest.mark.parametrize("blocked_from", [10, 10**9], ids=["end-rows", "eigh_tridiagonal"])
def test_the_ladder_response_matches_the_closed_form(monkeypatch, blocked_from):
    # The end-rows route (from 10 modes) and the full-vector one (never lazy) agree with
    # the closed form to 1e-10 of the largest displacement.
    n = 1500
    monkeypatch.setattr(banded, "BLOCKED_FROM", blocked_from)
    monkeypatch.setattr(banded, "END_ROWS_FROM", blocked_from)
    r = simulate(parse_plain(_ladder(n)), outputs=["x(n1)", f"x(n{n})"], t_end=20.0, dt=0.02)
    assert r.engine == "classical"
    ref = _closed_form(n, r.t)
    assert np.max(np.abs(r.y - ref)) < 1e-10 * np.max(np.abs(ref))


def test_rows_of_a_graded_chain_match_dense_eigh():
    # Springs and masses graded by 2 %: no closed form; numpy's dense eigh is the reference
    # for the modes the recurrence from row 0 follows well (the low ones carry the response).
    n = 600
    x = np.linspace(0.0, 1.0, n)
    k, m = 1 + 0.02 * np.sin(3 * x), 1 + 0.02 * x
    a = np.zeros(n)
    a[:-1] += k[:-1]
    a[1:] += k[:-1]
    a[-1] += k[-1]
    a, b = a / m, -k[:-1] / np.sqrt(m[:-1] * m[1:])
    kappa, V = np.linalg.eigh(np.diag(a) + np.diag(b, 1) + np.diag(b, -1))
    rows = np.array([0, 5, n - 1])
    Z, residual, newton = banded._sweep(a, b, kappa, rows, derivative=True)
    good = residual < 1e-12 * 4
    assert good[:100].all() and good.sum() > n // 2
    err = np.abs(Z * np.sign(Z[0] * V[0])[None, :] - V[rows])
    assert np.max(err[:, good]) < 1e-10
    # dense eigh is ~eps ||T|| from each eigenvalue: the Newton step is of that size
    assert np.max(np.abs(newton[:100])) < 1e-13 * 4
