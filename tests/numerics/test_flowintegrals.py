"""``quadratic_integrals`` against independent integrations: mpmath at 40 digits for stiff
and ringing flows, composite Gauss-Legendre of scipy's ``expm`` for random ones (and
scipy's adaptive quadrature of a closed form)."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.numerics.flowintegrals import quadratic_integrals


def _damper_energy(k, d, v0, f0, tau):
    """``int_0^tau d v^2`` for ``v' = -d v - f``, ``f' = k v`` by hand at 40 digits:
    ``v = a e^(r1 s) + b e^(r2 s)`` with ``r^2 + d r + k = 0``, ``a + b = v0``,
    ``r1 a + r2 b = -d v0 - f0``; each product of exponentials integrated exactly."""
    with mp.workdps(40):
        k, d, v0, f0, tau = (mp.mpf(x) for x in (k, d, v0, f0, tau))
        root = mp.sqrt(mp.mpc(d * d - 4 * k))
        r1, r2 = (-d + root) / 2, (-d - root) / 2
        a = (-d * v0 - f0 - r2 * v0) / (r1 - r2)
        b = v0 - a

        def span(r):  # int_0^tau e^(r s) ds
            return tau if r == 0 else mp.expm1(r * tau) / r
        total = a * a * span(2 * r1) + 2 * a * b * span(r1 + r2) + b * b * span(2 * r2)
        return float(mp.re(d * total))


@pytest.mark.parametrize(("k", "d", "tau"), [
    (1e10, 1e4, 2e-3),  # a stiff contact ringing 200 radians, decaying e^-10
    (1e6, 1e7, 2e-3),  # overdamped: a 1e7 /s mode beside a 0.1 /s one
    (1e6, 50.0, 2e-3),  # ordinary
])
def test_a_mass_on_a_spring_damper_against_40_digits(k, d, tau):
    # states (v, f): v' = -d v - f, f' = k v (m = 1); the damper's power d v^2
    M = np.array([[-d, -1.0], [k, 0.0]])
    Q = np.array([[d, 0.0], [0.0, 0.0]])
    x0 = np.array([1.4, 0.3])
    J, E, L = quadratic_integrals(M, Q[None], tau)
    ref = _damper_energy(k, d, x0[0], x0[1], tau)
    assert x0 @ J[0] @ x0 == pytest.approx(ref, rel=1e-12)
    assert np.allclose(E, sla.expm(M * tau), rtol=1e-10, atol=1e-14 * np.abs(E).max())
    # L = int e^(M s) ds: M L = e^(M tau) - J (M invertible here)
    assert np.allclose(M @ L, E - np.eye(2), atol=1e-12)


def test_ramped_inputs_appended_as_states():
    # x' = -2 x + u, u = u0 + s du: states (x, u, du); int x^2 by hand below
    M = np.array([[-2.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    Q = np.zeros((1, 3, 3))
    Q[0, 0, 0] = 1.0
    x0 = np.array([0.5, 1.0, -3.0])
    tau = 0.7
    J, _, _ = quadratic_integrals(M, Q, tau)
    # x(s) = a + b s + c e^(-2 s): b = du/2, a = (u0 - b)/2, c = x0 - a
    b = x0[2] / 2
    a = (x0[1] - b) / 2
    c = x0[0] - a
    ref = si.quad(lambda s: (a + b * s + c * np.exp(-2 * s)) ** 2, 0, tau, epsabs=1e-16,
                  epsrel=1e-13)[0]
    assert x0 @ J[0] @ x0 == pytest.approx(ref, rel=1e-13)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10 ** 6), st.floats(0.01, 3.0))
def test_random_stable_flows_against_adaptive_quadrature(seed, tau):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 5))
    A = rng.normal(size=(n, n))
    M = A - (np.abs(np.linalg.eigvals(A)).max() + 0.5) * np.eye(n)  # stable
    Q = rng.normal(size=(2, n, n))
    x0 = rng.normal(size=n)
    J, _, _ = quadratic_integrals(M, Q, tau)
    # the reference: composite Gauss-Legendre of scipy's expm (16 panels of 20 nodes; each
    # panel spans |lambda| h < 4 of the flow's fastest rate, so the rule is exact to
    # rounding).  scipy's adaptive quad here warned of roundoff on some seeds, its own
    # tolerance not reached: an oracle that says it is unsure is no oracle.
    nodes, weights = np.polynomial.legendre.leggauss(20)
    edges = np.linspace(0.0, tau, 17)
    half = np.diff(edges) / 2
    s = ((edges[:-1] + edges[1:]) / 2)[:, None] + half[:, None] * nodes[None, :]
    w = (half[:, None] * weights[None, :]).ravel()
    X = np.array([sla.expm(M * t) @ x0 for t in s.ravel()])
    assert np.abs(np.linalg.eigvals(M)).max() * tau / 16 < 4
    for e in range(2):
        ref = float(w @ np.einsum("ki,ij,kj->k", X, Q[e], X))
        assert x0 @ J[e] @ x0 == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match=r"need M"):
        quadratic_integrals(np.eye(2), np.ones((1, 3, 3)), 1.0)
    with pytest.raises(ValueError, match="span"):
        quadratic_integrals(np.eye(2), np.ones((1, 2, 2)), -1.0)
    with pytest.raises(ValueError, match="finite"):
        quadratic_integrals(np.array([[np.nan]]), np.ones((1, 1, 1)), 1.0)
    J, E, L = quadratic_integrals(np.eye(2), np.ones((1, 2, 2)), 0.0)
    assert not J.any() and not L.any() and np.array_equal(E, np.eye(2))
