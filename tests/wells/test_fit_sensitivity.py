"""Exact sensitivities of the card fit's periodic response (ve_circuits.wells.fit_sensitivity).

Checked against central differences of the response itself (relative 1e-6 of
each column), on the Kelvin and Maxwell models, uniform and non-uniform grids,
slow modes (closed-form sums) and fast ones (the short sums and the step-by-step
recurrence); the projection's derivative against differences of a least-squares
solve written here; and the fitted optimum on the example cards against SciPy's
least_squares run on a residual built here from the general periodic solver
(``lti.periodic_steady_state``) and ``numpy.linalg.lstsq``: an independent route.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ve_circuits.netlist.parser import read_netlist
from ve_circuits.wells.cards import read_card
from ve_circuits.wells.fit import PeriodicModel, fit_card
from ve_circuits.wells.fit_sensitivity import phi12_derivatives, projection_derivative

ROOT = Path(__file__).resolve().parents[2]
NETS = ROOT / "netlists"
CARDS = NETS / "data" / "cards"
FREE = ["m", "c0", "k0"]


def _grid(uniform: bool, n: int = 240, period: float = 9.375):
    rng = np.random.default_rng(5)
    if uniform:
        t = np.arange(n + 1) * period / n
    else:
        t = np.sort(np.concatenate([[0.0, period], rng.uniform(0, period, n - 1)]))
    u = 3e3 * np.sin(2 * np.pi * t / period) + 1e3 * np.cos(6 * np.pi * t / period)
    u[-1] = u[0]
    return t, u


def _fd(model, theta, t, u, step=1e-5):
    cols, dg = [], []
    for j in range(theta.size):
        d = np.zeros_like(theta)
        d[j] = step
        yp, gp = model.evaluate(np.exp(theta + d), t, u)
        ym, gm = model.evaluate(np.exp(theta - d), t, u)
        cols.append((yp - ym) / (2 * step))
        dg.append((gp - gm) / (2 * step))
    return np.column_stack(cols), np.array(dg)


# (m, c0, k0) with k = 4 fixed, on the 240-step grid (h = 0.039 s, T = 9.375 s): the
# paper's values (Kelvin: a dashpot mode of |e^{lam h}| = 0.21, a short sum of 26
# terms); the rod-card optimum (all modes slow: closed-form sums); one with
# |Re lam| T = 215 but |e^{lam h}| = 0.41 (the step-by-step recurrence).  (A mode
# one step forgets, |e^{lam h}| < 1e-17, needs a stiffness ratio of 1e5 in these
# models, where the eigenvalues' rounding makes differences of the response too
# noisy to check 1e-6: that branch is checked on one mode below.)
CASES = [(1.0, 0.2, 4.0), (3.0, 4.2, 1.45), (0.5, 0.39, 5.0)]


@pytest.mark.parametrize("net", ["kelvin.net", "maxwell.net"])
@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("values", CASES)
def test_sensitivities_equal_central_differences(net, uniform, values):
    model = PeriodicModel(read_netlist(NETS / net), FREE)
    t, u = _grid(uniform)
    theta = np.log(values)
    state = model.modal_state(np.exp(theta), t, u)
    exact = model.sensitivities(state, np.exp(theta), t, u)
    assert exact is not None
    dy, dg0 = exact
    fd_y, fd_g = _fd(model, theta, t, u)
    for j in range(theta.size):
        scale = np.max(np.abs(fd_y[:, j]))
        assert np.max(np.abs(dy[:, j] - fd_y[:, j])) <= 1e-6 * scale
    np.testing.assert_allclose(dg0, fd_g, rtol=1e-6, atol=1e-9 * np.max(np.abs(fd_g)))


@pytest.mark.parametrize("lam", [-0.5 + 2.0j, -2000.0 + 500.0j, -300.0 + 0.0j, -23.0 + 1.0j])
@pytest.mark.parametrize("uniform", [True, False])
def test_lambda_derivative_of_one_mode_against_differences(lam, uniform):
    # slow (closed-form sums), forgotten in one step (|e^{lam h}| ~ e^-78), a short
    # sum (e^-11.7), step by step (|Re lam| T = 216, |e^{lam h}| = 0.41)
    from ve_circuits.numerics.kernels import periodic_modal
    from ve_circuits.wells.fit_sensitivity import periodic_lambda_derivative

    t, u = _grid(uniform)
    one = np.ones(1, dtype=complex)
    lam = np.array([lam])
    zeta = periodic_modal(lam, one, t, u)
    exact = periodic_lambda_derivative(lam, zeta, t, u)[:, 0]
    h = 1e-4 * abs(lam[0])
    fd = (periodic_modal(lam + h, one, t, u) - periodic_modal(lam - h, one, t, u))[:, 0] / (2 * h)
    fd2 = (periodic_modal(lam + 2 * h, one, t, u)
           - periodic_modal(lam - 2 * h, one, t, u))[:, 0] / (4 * h)
    rich = (4 * fd - fd2) / 3  # Richardson: the h^2 term removed
    assert np.max(np.abs(exact - rich)) <= 1e-6 * np.max(np.abs(rich))


def test_the_cases_reach_every_branch_of_the_recurrence():
    model = PeriodicModel(read_netlist(NETS / "kelvin.net"), FREE)
    t, _ = _grid(True)
    h, T = t[1] - t[0], t[-1] - t[0]
    decay = []
    for v in CASES:
        lam = np.linalg.eigvals(model.matrices(v)[0])
        decay += [abs(np.exp(x * h)) for x in lam if abs(x.real) * T > 200]
    assert any(1e-17 < a < 0.4 for a in decay)  # a short sum
    assert any(a >= 0.4 for a in decay)  # step by step
    assert len(decay) < 3 * len(CASES)  # and closed-form sums for the slow modes
    steps = np.diff(t)
    for lam in (-2000.0, -300.0, -23.0):
        assert abs(lam) * T > 200
    assert np.exp(-2000.0 * steps.max()) < 1e-17 < np.exp(-300.0 * steps.max()) < 0.4
    assert np.exp(-23.0 * steps.max()) > 0.4


def test_phi_derivatives_against_differences():
    x = np.array([1e-3, 0.3 + 0.2j, 0.49, 0.51, -2.0 + 5.0j, -40.0])
    from ve_circuits.numerics.kernels import phi12

    d1, d2 = phi12_derivatives(x)
    h = 1e-6
    p1p, p2p = phi12(x + h)
    p1m, p2m = phi12(x - h)
    np.testing.assert_allclose(d1, (p1p - p1m) / (2 * h), rtol=1e-7)
    np.testing.assert_allclose(d2, (p2p - p2m) / (2 * h), rtol=1e-7)


def test_projection_derivative_against_a_least_squares_solve():
    rng = np.random.default_rng(2)
    n = 50
    base = rng.normal(size=(n, 2))
    dbase = rng.normal(size=(3, n, 2))
    y = rng.normal(size=n)

    def residual(theta):  # columns base + sum theta_j dbase_j, projected
        M = base + np.einsum("j,jnm->nm", theta, dbase)
        alpha = np.linalg.lstsq(M, y, rcond=None)[0]
        return M @ alpha - y, M, alpha

    theta = np.array([0.1, -0.2, 0.3])
    r, M, alpha = residual(theta)
    q = np.einsum("jnm,m->nj", dbase, alpha)
    exact = projection_derivative(M, r, dbase, q)
    h = 1e-6
    for j in range(3):
        d = np.zeros(3)
        d[j] = h
        fd = (residual(theta + d)[0] - residual(theta - d)[0]) / (2 * h)
        np.testing.assert_allclose(exact[:, j], fd, rtol=1e-6, atol=1e-8)


def _independent_residual(model, card):
    """The fit's residual rebuilt from the general periodic solver and lstsq."""
    from ve_circuits.timedomain.lti import periodic_steady_state

    mean = float(np.mean(card.load[:-1]))
    u = card.load - mean
    y = card.position[:-1]

    def residual(theta):
        A, B, C, D, D1 = model.matrices(np.exp(theta))
        x = periodic_steady_state(A, B, C, D, card.t, u, D1=D1).y[:-1, 0]
        M = np.column_stack([x, np.ones(x.size)])
        return M @ np.linalg.lstsq(M, y, rcond=None)[0] - y

    return residual


@pytest.mark.parametrize("card", ["kelvin_known.csv", "rodstring_20seg.csv"])
@pytest.mark.slow
def test_fitted_optimum_is_scipys_on_an_independent_residual(card):
    from scipy.optimize import least_squares

    net = read_netlist(NETS / "kelvin.net")
    c = read_card(CARDS / card)
    fit = fit_card(net, c, free=FREE, n_starts=2)
    theta = np.log([fit.values[n] for n in FREE])
    model = PeriodicModel(net, FREE)
    # from a start 10 % off the fit's optimum, central differences, tight tolerances
    ref = least_squares(_independent_residual(model, c), theta + 0.1, method="trf",
                        jac="3-point", xtol=1e-12, ftol=1e-14, gtol=1e-14)
    np.testing.assert_allclose(theta, ref.x, rtol=0, atol=2e-5)
    assert fit.rss == pytest.approx(2 * ref.cost, rel=1e-8)


@pytest.mark.parametrize("shape", ["linear", "quadratic"])
def test_pump_trapezoid_derivatives_against_differences(shape):
    # fit-rods' Jacobian in the pump's times: the harmonics of the trapezoid differentiated
    from ve_circuits.wells.rodfit import _trapezoid_derivatives, _trapezoid_harmonics

    k = np.arange(31)
    period = 9.375
    p = np.array([2.1, 1.2, 6.7, 1.35])  # t_up, ramp_up, t_down, ramp_down [s]
    exact = _trapezoid_derivatives(k, period, *p, shape=shape)
    for j in range(4):
        d = np.zeros(4)
        d[j] = 1e-6
        fd = (_trapezoid_harmonics(k, period, *(p + d), shape=shape)
              - _trapezoid_harmonics(k, period, *(p - d), shape=shape)) / 2e-6
        assert np.max(np.abs(exact[j] - fd)) <= 1e-6 * np.max(np.abs(fd))
