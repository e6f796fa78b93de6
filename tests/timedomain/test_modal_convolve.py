"""The classical engine's convolution form: sums of mode powers in blocks (issue 25).

Expected values come from ``numpy.exp`` of every power written out here, and from the
exact first-order-hold recurrence of each mode run step by step in this file (its
coefficients from the closed forms of ``phi1`` and ``phi2``) -- never from the blocked
products under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.lti import (
    _TILE,
    _modal_convolve,
    _power_blocks,
    _power_contract,
    _power_sums,
    _tiled_matmul,
)


def _modes(rng: np.random.Generator, k: int) -> np.ndarray:
    """Complex pairs, real (overdamped) modes, one decaying below the flush, one at rest."""
    lam = -rng.uniform(0.05, 3.0, k) + 1j * rng.uniform(-60.0, 60.0, k)
    lam[:4] = -rng.uniform(0.5, 40.0, 4)
    lam[4] = -3000.0 + 5j  # e^{lam h l} < 1e-75 after a few samples
    lam[5] = 0.0
    return lam


@pytest.mark.parametrize(("N", "L"), [(1, 1), (7, 2), (100, 10), (1001, 37), (2000, 90)])
def test_power_sums_equal_every_power_summed(N, L):
    rng = np.random.default_rng(N)
    lam, h = _modes(rng, 40), 0.01
    G = rng.normal(size=(40, 3)) + 1j * rng.normal(size=(40, 3))
    direct = (np.exp(np.outer(h * np.arange(N), lam)) @ G).real
    got = _power_sums(*_power_blocks(lam, h, N, L), G, N)
    assert got.shape == (N, 3)
    assert np.max(np.abs(got - direct)) <= 1e-13 * np.max(np.abs(direct))


@pytest.mark.parametrize(("N", "L"), [(1, 1), (9, 4), (1000, 31), (1999, 64)])
def test_power_contract_equals_every_power_summed(N, L):
    rng = np.random.default_rng(N + 1)
    lam, h = _modes(rng, 30), 0.01
    X = rng.normal(size=(N, 2))
    direct = np.exp(np.outer(lam, h * np.arange(N))) @ X
    got = _power_contract(*_power_blocks(lam, h, N + 1, L), X)  # blocks cover >= N rows
    assert np.max(np.abs(got - direct)) <= 1e-13 * np.max(np.abs(direct))


def _foh_recurrence(lam, WB, z0, CV, u, h):
    """Each mode stepped exactly under the piecewise-linear input:
    ``z[k+1] = e^{lam h} z[k] + h (phi1 - phi2) b.u[k] + h phi2 b.u[k+1]``."""
    x = lam * h
    phi1 = np.expm1(x) / x
    phi2 = (np.expm1(x) - x) / (x * x)
    a, c0, c1 = np.exp(x), h * (phi1 - phi2), h * phi2
    bu = u @ WB.T  # (N, modes)
    z = np.empty((u.shape[0], lam.size), dtype=complex)
    z[0] = z0
    for k in range(u.shape[0] - 1):
        z[k + 1] = a * z[k] + c0 * bu[k] + c1 * bu[k + 1]
    return (z @ CV.T).real, z[-1]


@given(seed=st.integers(0, 2**32 - 1), N=st.integers(3, 400), p=st.integers(1, 3),
       m=st.integers(1, 2))
@settings(max_examples=25, deadline=None)
def test_convolution_equals_the_modes_stepped_one_by_one(seed, N, p, m):
    rng = np.random.default_rng(seed)
    k, h = 70, 0.05  # |lam h| >= 0.5: the closed forms of phi1, phi2 are exact enough
    lam = -rng.uniform(0.5, 3.0, k) + 1j * rng.choice([-1, 1], k) * rng.uniform(10.0, 60.0, k)
    lam[:5] = -rng.uniform(10.0, 60.0, 5)
    WB = rng.normal(size=(k, m)) + 1j * rng.normal(size=(k, m))
    CV = rng.normal(size=(p, k)) + 1j * rng.normal(size=(p, k))
    z0 = rng.normal(size=k) + 1j * rng.normal(size=k)
    u = rng.normal(size=(N, m))
    y, z_end = _modal_convolve(lam, WB, z0, CV, u, h)
    y_ref, z_ref = _foh_recurrence(lam, WB, z0, CV, u, h)
    z_end = z_end()  # the final modes are formed when asked for
    assert np.max(np.abs(y - y_ref)) <= 1e-12 * np.max(np.abs(y_ref))
    assert np.max(np.abs(z_end - z_ref)) <= 1e-12 * np.max(np.abs(z_ref))


def test_a_step_from_rest_on_one_mode_is_its_closed_form():
    """``z' = lam z + 1`` from 0 under a unit step: ``z = (e^{lam t} - 1) / lam``."""
    lam, h, N = np.array([-0.25 + 20.0j, -0.25 - 20.0j, -2.0 + 0j]), 0.01, 3001
    t = h * np.arange(N)
    y, z_end = _modal_convolve(lam, np.ones((3, 1)), np.zeros(3), np.ones((1, 3)),
                               np.ones((N, 1)), h)
    exact = (np.expm1(np.outer(t, lam)) / lam).real.sum(axis=1)
    assert np.max(np.abs(y[:, 0] - exact)) <= 1e-13 * np.max(np.abs(exact))
    assert np.allclose(z_end(), np.expm1(lam * t[-1]) / lam, rtol=1e-12, atol=0)


@pytest.mark.parametrize("shape", [(1, 1, 1), (_TILE, _TILE, _TILE), (_TILE + 1, 3, 2 * _TILE - 1),
                                   (200, 300, 130), (5, 1000, 7)])
def test_tiled_products_equal_numpy_s(shape):
    M, K, N = shape
    rng = np.random.default_rng(M * K * N)
    A, B = rng.normal(size=(M, K)), rng.normal(size=(K, N))
    exact = np.abs(A) @ np.abs(B)  # the rounding bound's scale
    assert np.all(np.abs(_tiled_matmul(A, B) - A @ B) <= 1e-14 * (exact + 1))


def _ladder_step(n: int, t: np.ndarray) -> np.ndarray:
    """x(n1), x(nN) of the frame-damped ladder (m = 1, k = 100, c = 0.5 to the frame) under a
    unit step force on n1 from rest, from the uniform free-fixed chain's closed-form modes."""
    th = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * (2 * n + 1))
    kappa = 400.0 * np.sin(th) ** 2
    u1 = np.sqrt(2 / (n + 0.5)) * np.cos(th)
    un = np.sqrt(2 / (n + 0.5)) * np.cos((2 * n - 1) * th)
    mu = np.sqrt((0.0625 - kappa).astype(complex))[None, :]
    tt = np.maximum(t, 0.0)[:, None]
    q = ((1 - np.exp(-0.25 * tt) * (np.cosh(mu * tt) + 0.25 * np.sinh(mu * tt) / mu))
         / kappa[None, :]).real
    return np.column_stack((q @ (u1 * u1), q @ (u1 * un)))


def test_a_pulse_carries_the_final_modes_over_its_edge(monkeypatch):
    # The force switches off at t = 2: the run is cut there, and the second segment starts
    # from the first's final modes (formed on demand).  Reference: the step response minus
    # the step response delayed by 2 s, each from the closed form.
    from ve_circuits.netlist.parser import parse_plain
    from ve_circuits.timedomain import lti
    from ve_circuits.timedomain.timeresponse import simulate

    n = 100
    calls = []
    convolve = lti._modal_convolve
    monkeypatch.setattr(lti, "_modal_convolve", lambda *a: calls.append(1) or convolve(*a))
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 PULSE(0 1 0 0 0 2 100)"]
    lines += [f"M{i} n{i} m" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, n)] + [f"K{n} n{n} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, n + 1)]
    net = parse_plain("\n".join(lines)) or parse_netlist("\n".join(lines))
    r = simulate(net, outputs=["x(n1)", f"x(n{n})"], t_end=5.0, dt=0.01)
    assert r.engine == "classical" and len(calls) >= 2  # both segments by convolution
    ref = _ladder_step(n, r.t) - _ladder_step(n, r.t - 2.0) * (r.t >= 2.0)[:, None]
    assert np.max(np.abs(r.y - ref)) < 1e-10 * np.max(np.abs(ref))
