"""Tests of the numeric LTI kernel against closed forms and independent solvers.

Expected values come from formulas written here, from scipy.signal.lsim or
from scipy.integrate.solve_ivp run interval by interval on the exact
piecewise-linear input -- never from ve_circuits itself.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.signal import lsim

from ve_circuits.timedomain.lti import (
    LtiResponse,
    bilinear_weight,
    discretize_foh,
    input_slopes,
    periodic_steady_state,
    quadratic_integral,
    simulate_lti,
)

METHODS = ["modal", "dense"]
RTOL = 1e-9


def assert_rel(actual: np.ndarray, expected: np.ndarray, rtol: float = RTOL) -> None:
    """Max error relative to the largest magnitude of the expected signal."""
    actual = np.asarray(actual)
    expected = np.asarray(expected)
    assert actual.shape == expected.shape
    scale = np.max(np.abs(expected))
    err = np.max(np.abs(actual - expected)) / scale
    assert err <= rtol, f"relative error {err:.3e} > {rtol:.1e}"


def lag(tau: float) -> tuple[np.ndarray, ...]:
    """First-order lag x' = (u - x)/tau, y = x."""
    return (np.array([[-1 / tau]]), np.array([[1 / tau]]), np.eye(1), np.zeros((1, 1)))


def oscillator(m: float, c: float, k: float) -> tuple[np.ndarray, ...]:
    """m x'' + c x' + k x = F with state [x, v], outputs [x, v]."""
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    B = np.array([[0.0], [1.0 / m]])
    return A, B, np.eye(2), np.zeros((2, 1))


def kelvin3() -> tuple[np.ndarray, ...]:
    """A stable 3-state standard-linear-solid-like system (m, k, c0, k0)."""
    m, k, c0, k0 = 1.0, 4.0, 0.2, 4.0
    A = np.array([[0, -1 / m, -1 / m], [k, 0, 0], [k0, 0, -k0 / c0]])
    B = np.array([[1 / m], [0.0], [0.0]])
    return A, B, np.eye(3), np.zeros((3, 1))


def ivp_reference(A, B, t, u, x0=None):
    """States from solve_ivp integrating each PWL interval separately."""
    n = A.shape[0]
    x = np.zeros((t.size, n))
    x[0] = np.zeros(n) if x0 is None else x0
    for k in range(t.size - 1):
        t0, t1 = t[k], t[k + 1]
        u0, u1 = u[k], u[k + 1]

        def rhs(s, xs, t0=t0, t1=t1, u0=u0, u1=u1):
            uu = u0 + (u1 - u0) * (s - t0) / (t1 - t0)
            return A @ xs + B @ uu

        sol = solve_ivp(rhs, (t0, t1), x[k], method="DOP853", rtol=1e-13, atol=1e-15)
        x[k + 1] = sol.y[:, -1]
    return x


# ---------------------------------------------------------------------------
# closed forms
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_first_order_step_closed_form(method):
    tau = 0.7
    t = np.linspace(0.0, 5.0, 501)
    r = simulate_lti(*lag(tau), t, np.ones_like(t), method=method)
    assert isinstance(r, LtiResponse)
    assert r.x.shape == (501, 1) and r.y.shape == (501, 1)
    assert_rel(r.y[:, 0], 1 - np.exp(-t / tau))


@pytest.mark.parametrize("method", METHODS)
def test_first_order_ramp_nonuniform_grid(method):
    tau = 0.3
    rng = np.random.default_rng(1)
    t = np.concatenate(([0.0], np.sort(rng.uniform(0, 4, 300)), [4.0]))
    r = simulate_lti(*lag(tau), t, t[:, None], method=method)
    assert_rel(r.x[:, 0], t - tau * (1 - np.exp(-t / tau)))


def test_uniform_grid_far_from_origin():
    # linspace steps differ by rounding noise; they must still be exact.
    tau = 0.5
    t = np.linspace(1000.0, 1003.0, 3001)
    s = t - t[0]
    r = simulate_lti(*lag(tau), t, s)
    assert_rel(r.x[:, 0], s - tau * (1 - np.exp(-s / tau)))


@pytest.mark.parametrize("method", METHODS)
def test_damped_oscillator_step_closed_form(method):
    m, c, k, F = 2.0, 0.6, 50.0, 3.0
    wn = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 10.0, 2001)
    r = simulate_lti(*oscillator(m, c, k), t, np.full(t.size, F), method=method)
    env = np.exp(-zeta * wn * t)
    x = F / k * (1 - env * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))
    v = F / k * wn / np.sqrt(1 - zeta**2) * env * np.sin(wd * t)
    assert_rel(r.y[:, 0], x)
    assert_rel(r.y[:, 1], v)


@pytest.mark.parametrize("method", ["auto", "dense"])
def test_free_mass_is_defective_and_exact(method):
    # x'' = F/m is a Jordan block at 0; ramp force F = t gives x = t^3/(6m).
    m = 2.0
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1 / m]])
    t = np.sort(np.concatenate(([0.0, 3.0], np.random.default_rng(2).uniform(0, 3, 50))))
    r = simulate_lti(A, B, np.eye(2), np.zeros((2, 1)), t, t, method=method)
    assert_rel(r.x[:, 0], t**3 / (6 * m))
    assert_rel(r.x[:, 1], t**2 / (2 * m))


@pytest.mark.parametrize("method", METHODS)
def test_mass_on_dashpot_zero_pole_step(method):
    # m v' = F - c v, x' = v: pole at 0 (diagonalisable); closed form.
    m, c, F = 2.0, 0.5, 3.0
    A = np.array([[0.0, 1.0], [0.0, -c / m]])
    B = np.array([[0.0], [1 / m]])
    t = np.geomspace(1e-4, 20.0, 400)
    t = np.concatenate(([0.0], t))  # log grid: every step length differs
    r = simulate_lti(A, B, np.eye(2), np.zeros((2, 1)), t, np.full(t.size, F), method=method)
    tau = m / c
    assert_rel(r.x[:, 1], F / c * -np.expm1(-t / tau))
    assert_rel(r.x[:, 0], F / c * (t + tau * np.expm1(-t / tau)))


def test_no_inputs_free_response():
    A, _, C, _ = oscillator(1.0, 0.2, 4.0)
    t = np.linspace(0, 3, 31)
    r = simulate_lti(A, np.zeros((2, 0)), C, np.zeros((2, 0)), t, np.zeros((31, 0)), x0=[1.0, 0.0])
    np.testing.assert_allclose(
        r.x, np.stack([sla.expm(A * s) @ [1.0, 0.0] for s in t]), rtol=0, atol=1e-13
    )


def test_modal_rejects_defective_matrix():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="defective"):
        simulate_lti(A, np.eye(2)[:, :1], np.eye(2), np.zeros((2, 1)), t, t, method="modal")


def test_long_uniform_run_uses_blocked_dense_recurrence():
    # 5000 steps: the dense engine's chunked recurrence (chunk starts chained
    # with Ad^L) must reproduce the closed form too.
    m, c, k = 1.0, 0.4, 9.0
    t = np.linspace(0.0, 50.0, 5001)
    r = simulate_lti(*oscillator(m, c, k), t, np.ones_like(t), method="dense")
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    env = np.exp(-zeta * wn * t)
    x = 1 / k * (1 - env * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))
    assert_rel(r.x[:, 0], x)


# ---------------------------------------------------------------------------
# stiffness
# ---------------------------------------------------------------------------


def _phi2_series(z: float) -> float:
    return sum(z**j / np.prod(np.arange(1, j + 3, dtype=float)) for j in range(25))


@pytest.mark.parametrize("tau", [1e-6, 1e-3, 1.0, 1e3])
def test_discretize_foh_scalar_closed_form(tau):
    h = 1e-2
    a = -1.0 / tau
    Ad, B0, B1 = discretize_foh([[a]], [[1.0]], h)
    z = a * h
    gamma1 = np.expm1(z) / a  # int_0^h e^{a s} ds
    b1 = h * (_phi2_series(z) if abs(z) < 1 else (np.expm1(z) - z) / z**2)
    assert Ad[0, 0] == pytest.approx(np.exp(z), rel=1e-13, abs=0)
    assert B1[0, 0] == pytest.approx(b1, rel=1e-12)
    assert B0[0, 0] == pytest.approx(gamma1 - b1, rel=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_stiff_system_time_constants_1e_minus6_to_1e3(method):
    # Modes with tau = 1e-6, 1e-2 and 1e3 mixed by a rotation; ramp-then-hold
    # input; each mode's response is a closed form.
    taus = np.array([1e-6, 1e-2, 1e3])
    Q = sla.expm(np.array([[0, 0.3, -0.2], [-0.3, 0, 0.5], [0.2, -0.5, 0]]))  # orthogonal
    A = Q @ np.diag(-1 / taus) @ Q.T
    b = np.array([1.0, 2.0, -1.0])
    B = (Q @ b)[:, None]
    t = np.concatenate((np.linspace(0, 1e-5, 11), np.linspace(1e-5, 100, 1001)[1:]))
    T1 = 1e-5
    u = np.minimum(t, T1) / T1  # ramp to 1 over 1e-5 s, then hold

    def mode(tau: float, bj: float) -> np.ndarray:
        # q' = -q/tau + bj u.  Ramp phase: q = bj tau x^2 phi2(-x) / T1 with
        # x = t/tau and phi2(z) = (e^z - 1 - z)/z^2 (no cancellation); hold
        # phase: relaxation from q(T1) toward bj tau.
        def ramp(s: np.ndarray) -> np.ndarray:
            x = s / tau
            phi2 = np.array([_phi2_series(-v) if v < 1 else (np.exp(-v) - 1 + v) / v**2 for v in x])
            return bj * tau**2 * x**2 * phi2 / T1

        q_T1 = ramp(np.array([T1]))[0]
        decay = np.exp(-np.maximum(t - T1, 0.0) / tau)
        hold = q_T1 * decay - bj * tau * np.expm1(-np.maximum(t - T1, 0.0) / tau)
        return np.where(t <= T1, ramp(np.minimum(t, T1)), hold)

    q = np.stack([mode(tau, bj) for tau, bj in zip(taus, b, strict=True)], axis=1)
    # Decoupled (diagonal) form: every mode to 1e-9 of its own size.
    r = simulate_lti(
        np.diag(-1 / taus), b[:, None], np.eye(3), np.zeros((3, 1)), t, u, method=method
    )
    for j in range(3):
        assert_rel(r.x[:, j], q[:, j])
    # Coupled form: physical states to 1e-9 of the overall state size (a tiny
    # fast mode cannot be resolved below rounding of the large slow one).
    r = simulate_lti(A, B, np.eye(3), np.zeros((3, 1)), t, u, method=method)
    assert_rel(r.x, q @ Q.T)


# ---------------------------------------------------------------------------
# independent solvers
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_matches_scipy_lsim(method):
    A, B, C, D = kelvin3()
    t = np.linspace(0.0, 40.0, 20001)
    u = np.sin(1.3 * t) + 0.5 * np.sign(np.sin(0.4 * t))
    x0 = np.array([0.1, -0.2, 0.3])
    _, y_ref, x_ref = lsim((A, B, C, D), u, t, X0=x0, interp=True)
    r = simulate_lti(A, B, C, D, t, u, x0=x0, method=method)
    assert_rel(r.x, x_ref)
    assert_rel(r.y, y_ref)


@pytest.mark.parametrize("method", METHODS)
def test_matches_solve_ivp_on_nonuniform_grid_multi_input(method):
    rng = np.random.default_rng(7)
    A = np.array([[-1.0, 2.0, 0.0, 0.0], [-2.0, -1.0, 0.5, 0.0], [0, 0, -0.3, 4], [0, 0, -4, -0.2]])
    B = rng.normal(size=(4, 2))
    C = rng.normal(size=(3, 4))
    D = rng.normal(size=(3, 2))
    t = np.concatenate(([0.0], np.sort(rng.uniform(0, 6, 40)), [6.0]))
    u = np.stack((np.cos(t), rng.normal(size=t.size)), axis=1)
    x0 = rng.normal(size=4)
    x_ref = ivp_reference(A, B, t, u, x0)
    r = simulate_lti(A, B, C, D, t, u, x0=x0, method=method)
    assert_rel(r.x, x_ref, 1e-10)
    assert_rel(r.y, x_ref @ C.T + u @ D.T, 1e-10)


def test_chain_large_dense_matches_modal_reference_from_eigh():
    # 40 masses on springs with uniform dashpots c/m: A decouples through the
    # symmetric eigenproblem of the stiffness matrix (independent of A's eig).
    N, m, c, k = 40, 1.0, 0.5, 100.0
    K = 2 * k * np.eye(N) - k * np.eye(N, k=1) - k * np.eye(N, k=-1)
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K / m, -c / m * np.eye(N)]])
    B = np.zeros((2 * N, 1))
    B[N, 0] = 1 / m
    t = np.linspace(0.0, 2.0, 2001)
    r = simulate_lti(A, B, np.eye(2 * N), np.zeros((2 * N, 1)), t, np.ones_like(t), method="dense")
    w2, Phi = np.linalg.eigh(K / m)
    # Modal step response of q'' + (c/m) q' + w2 q = f, f = Phi^T e_0 / m.
    f = Phi[0] / m
    a = c / (2 * m)
    wd = np.sqrt(w2 - a**2)
    env = np.exp(-a * t[:, None])
    q = f / w2 * (1 - env * (np.cos(wd * t[:, None]) + a / wd * np.sin(wd * t[:, None])))
    assert_rel(r.x[:, :N], q @ Phi.T)


# ---------------------------------------------------------------------------
# feedthrough and derivative terms
# ---------------------------------------------------------------------------


def test_pure_feedthrough_n0_with_d1_right_sided_slopes():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    u = np.array([0.0, 2.0, 2.0, -1.0])
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((2, 0))
    D = np.array([[3.0], [0.0]])
    D1 = np.array([[0.0], [1.0]])
    r = simulate_lti(A, B, C, D, t, u, D1=D1)
    assert r.x.shape == (4, 0)
    np.testing.assert_array_equal(r.y[:, 0], 3 * u)
    # right-sided slope; last sample takes the last interval's slope
    np.testing.assert_array_equal(r.y[:, 1], [2.0, 0.0, -3.0, -3.0])


def test_d1_term_with_states():
    # y = x + 0.5 u' for the lag with a ramp input u = 2t: u' = 2.
    tau = 0.4
    t = np.linspace(0, 2, 41)
    A, B, C, D = lag(tau)
    r = simulate_lti(A, B, C, D, t, 2 * t, D1=[[0.5]])
    assert_rel(r.y[:, 0], 2 * (t - tau * (1 - np.exp(-t / tau))) + 1.0)


def test_input_slopes_periodic_convention():
    t = [0.0, 1.0, 2.0]
    u = [0.0, 1.0, 0.0]
    assert input_slopes(t, u).tolist() == [1.0, -1.0, -1.0]
    assert input_slopes(t, u, periodic=True).tolist() == [1.0, -1.0, 1.0]


def test_single_sample_returns_initial_state():
    A, B, C, D = lag(1.0)
    r = simulate_lti(A, B, C, D, [0.0], [[2.0]], x0=[0.5])
    assert r.x.tolist() == [[0.5]] and r.y.tolist() == [[0.5]]


# ---------------------------------------------------------------------------
# periodic steady state
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_periodic_steady_state_matches_long_simulation(method):
    A, B, C, D = kelvin3()
    D1 = np.array([[0.1], [0.0], [0.0]])
    T = 2 * np.pi / 1.1
    npp = 200
    t1 = np.linspace(0.0, T, npp + 1)
    u1 = np.sin(1.1 * t1) + 0.3 * np.cos(3.3 * t1)
    u1[-1] = u1[0]
    pss = periodic_steady_state(A, B, C, D, t1, u1, D1=D1, method=method)
    periods = 300  # slowest pole -0.1: transient e^{-0.1*300*T} ~ 1e-75
    tl = np.linspace(0.0, periods * T, periods * npp + 1)
    ul = np.concatenate([np.tile(u1[:-1], periods), u1[:1]])
    _, y_ref, x_ref = lsim((A, B, C, D), ul, tl, interp=True)
    assert_rel(pss.x, x_ref[-(npp + 1) :])
    slopes = np.diff(ul) / np.diff(tl)
    y_ref = y_ref + D1[:, 0] * np.append(slopes, slopes[0])[:, None]
    assert_rel(pss.y, y_ref[-(npp + 1) :])
    np.testing.assert_allclose(pss.x[-1], pss.x[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(pss.y[-1], pss.y[0], rtol=0, atol=1e-12)


def test_periodic_first_order_square_wave_closed_form():
    # Lag with a symmetric square-ish PWL wave (+1 on [0, T/2), -1 after):
    # steady state at t = 0 is -tanh(T / (4 tau)) (classic closed form).
    tau, T = 0.3, 2.0
    eps = 1e-9  # the jumps are ramps of width eps on the grid
    t = np.array([0.0, eps, T / 2, T / 2 + eps, T])
    u = np.array([-1.0, 1.0, 1.0, -1.0, -1.0])
    r = periodic_steady_state(*lag(tau), t, u)
    # jumps at 0 and T/2 are width-eps ramps: O(eps/tau) error allowed
    assert r.x[0, 0] == pytest.approx(-np.tanh(T / (4 * tau)), abs=1e-8)
    assert r.x[2, 0] == pytest.approx(np.tanh(T / (4 * tau)), abs=1e-8)


def test_periodic_steady_state_rejects_free_mass_on_dashpot():
    m, c = 1.0, 0.5
    A = np.array([[0.0, 1.0], [0.0, -c / m]])
    B = np.array([[0.0], [1 / m]])
    t = np.linspace(0, 1, 11)
    u = np.sin(2 * np.pi * t)
    with pytest.raises(ValueError, match=r"imaginary axis.*dashpot"):
        periodic_steady_state(A, B, np.eye(2), np.zeros((2, 1)), t, u)


def test_periodic_steady_state_rejects_undamped_oscillator():
    A, B, C, D = oscillator(1.0, 0.0, 4.0)
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="imaginary axis"):
        periodic_steady_state(A, B, C, D, t, np.sin(2 * np.pi * t))


def test_periodic_steady_state_input_must_close():
    A, B, C, D = lag(1.0)
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match=r"u\[-1\] == u\[0\]"):
        periodic_steady_state(A, B, C, D, t, t)


def test_periodic_steady_state_unstable_needs_opt_in():
    A = np.array([[0.5]])
    B = np.array([[1.0]])
    t = np.linspace(0, 2 * np.pi, 101)
    u = np.sin(t)
    u[-1] = u[0]
    with pytest.raises(ValueError, match="not asymptotically stable"):
        periodic_steady_state(A, B, np.eye(1), np.zeros((1, 1)), t, u)
    r = periodic_steady_state(A, B, np.eye(1), np.zeros((1, 1)), t, u, require_stable=False)
    assert r.x[-1, 0] == pytest.approx(r.x[0, 0], rel=1e-12)


# ---------------------------------------------------------------------------
# quadratic integrals
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("rate", [1.0, 1e6])
def test_quadratic_integral_exponential_squared(rate):
    # x' = -rate x, x(0)=1: int_0^t x^2 = (1 - e^{-2 rate t}) / (2 rate).
    t = np.linspace(0.0, 3.0, 31)
    J = quadratic_integral([[-rate]], [[0.0]], t, np.zeros_like(t), Q=[[1.0]], x0=[1.0])
    assert_rel(J, -np.expm1(-2 * rate * t) / (2 * rate), 1e-12)


def test_quadratic_integral_input_and_cross_terms():
    # lag tau=1 with unit step: x = 1 - e^{-t}; int 2 x u = 2 (t - 1 + e^{-t});
    # ramp u = t: int u^2 = t^3/3.
    t = np.linspace(0.0, 2.0, 21)
    A, B, _, _ = lag(1.0)
    J = quadratic_integral(A, B, t, np.ones_like(t), S=[[1.0]])
    assert_rel(J, 2 * (t - 1 + np.exp(-t)))
    J2 = quadratic_integral(A, B, t, t, R=[[1.0]])
    assert_rel(J2, t**3 / 3, 1e-13)


def test_quadratic_integral_weight_with_input_slope():
    # int (u')^2 dt for a PWL input = sum slope^2 * h.
    t = np.array([0.0, 0.5, 2.0, 2.5])
    u = np.array([0.0, 1.0, -2.0, -2.0])
    A, B, _, _ = lag(1.0)
    W = np.zeros((3, 3))
    W[2, 2] = 1.0
    J = quadratic_integral(A, B, t, u, weight=W)
    expected = np.concatenate(([0.0], np.cumsum(np.diff(u) ** 2 / np.diff(t))))
    assert_rel(J, expected, 1e-13)


@pytest.mark.parametrize("method", METHODS)
def test_energy_balance_mass_spring_dashpot(method):
    # Work by a PWL force on the mass = stored energy change + dissipation,
    # each term computed independently; closes to 1e-9 relative.
    m, c, k = 1.5, 0.3, 20.0
    A, B, _, _ = oscillator(m, c, k)
    rng = np.random.default_rng(3)
    t = np.concatenate(([0.0], np.sort(rng.uniform(0, 10, 400)), [10.0]))
    F = rng.normal(size=t.size)
    x0 = np.array([0.05, -0.2])
    r = simulate_lti(A, B, np.eye(2), np.zeros((2, 1)), t, F, x0=x0, method=method)
    # z = [x, v, F, F']
    L_v = np.array([[0.0, 1.0, 0.0, 0.0]])
    L_F = np.array([[0.0, 0.0, 1.0, 0.0]])
    work = quadratic_integral(A, B, t, F, weight=bilinear_weight(L_F, L_v), x=r.x)
    dissipated = quadratic_integral(A, B, t, F, Q=[[0.0, 0.0], [0.0, c]], x=r.x)
    energy = 0.5 * m * r.x[:, 1] ** 2 + 0.5 * k * r.x[:, 0] ** 2
    balance = work - (energy - energy[0]) - dissipated
    assert np.max(np.abs(balance)) <= 1e-9 * np.max(np.abs(work))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("uniform", [True, False])
def test_energy_balance_stiff_maxwell_arm(method, uniform):
    # Mass on a spring k plus a Maxwell arm (spring k0 in series with dashpot
    # c0, time constant c0/k0 = 1e-6 s) driven by a force; steps of ~1e-2 s.
    # States [x, v, d] with d the k0 spring deflection; dashpot power
    # c0 (v - d')^2 = (k0^2/c0) d^2.
    m, k, k0, c0 = 1.0, 4.0, 1e3, 1e-3
    A = np.array([[0, 1, 0], [-k / m, 0, -k0 / m], [0, 1, -k0 / c0]])
    B = np.array([[0.0], [1 / m], [0.0]])
    rng = np.random.default_rng(11)
    if uniform:
        t = np.linspace(0, 20, 2001)
    else:
        t = np.sort(np.concatenate(([0, 20], rng.uniform(0, 20, 300))))
    F = np.sin(1.7 * t) + 0.2 * rng.normal(size=t.size)
    r = simulate_lti(A, B, np.eye(3), np.zeros((3, 1)), t, F, x0=[0.1, 0, 0], method=method)
    L_v = np.array([[0.0, 1.0, 0.0, 0.0, 0.0]])
    L_F = np.array([[0.0, 0.0, 0.0, 1.0, 0.0]])
    work = quadratic_integral(A, B, t, F, weight=bilinear_weight(L_F, L_v), x=r.x)
    dissipated = quadratic_integral(A, B, t, F, Q=np.diag([0.0, 0.0, k0**2 / c0]), x=r.x)
    energy = 0.5 * m * r.x[:, 1] ** 2 + 0.5 * k * r.x[:, 0] ** 2 + 0.5 * k0 * r.x[:, 2] ** 2
    balance = work - (energy - energy[0]) - dissipated
    assert np.max(np.abs(balance)) <= 1e-9 * np.max(np.abs(work))


def test_discretize_foh_stiff_coupled_closed_form():
    # Exactly representable triangular A with poles -1e6 and -1e-3 coupled by c:
    # e^{Ah} = [[e^{ah}, c (e^{ah} - e^{bh}) / (a - b)], [0, e^{bh}]] and
    # G1 = B0 + B1 = A^{-1} (e^{Ah} - I) B.
    a, b, c, h = -1e6, -1e-3, 1e3, 0.05
    A = np.array([[a, c], [0.0, b]])
    B = np.array([[0.0], [1.0]])
    Ad, B0, B1 = discretize_foh(A, B, h)
    ea, eb = np.exp(a * h), np.exp(b * h)
    Ad_ref = np.array([[ea, c * (ea - eb) / (a - b)], [0.0, eb]])
    np.testing.assert_allclose(Ad, Ad_ref, rtol=1e-14, atol=1e-14 * np.abs(Ad_ref).max())
    v = np.array([c * (ea - eb) / (a - b), np.expm1(b * h)])  # (e^{Ah} - I) B
    G1_ref = np.array([v[0] / a - c / (a * b) * v[1], v[1] / b])
    np.testing.assert_allclose((B0 + B1)[:, 0], G1_ref, rtol=1e-13)


def test_quadratic_integral_matches_quadrature_nonuniform():
    A, B, _, _ = kelvin3()
    rng = np.random.default_rng(5)
    t = np.concatenate(([0.0], np.sort(rng.uniform(0, 3, 12)), [3.0]))
    u = rng.normal(size=t.size)
    Q = np.diag([1.0, 2.0, 0.5])
    J = quadratic_integral(A, B, t, u, Q=Q, R=[[0.7]])
    # independent: integrate [x; x^T Q x + 0.7 u^2] with solve_ivp per interval
    ref = np.zeros(t.size)
    x = np.zeros(3)
    for i in range(t.size - 1):

        def rhs(s, z, i=i):
            uu = u[i] + (u[i + 1] - u[i]) * (s - t[i]) / (t[i + 1] - t[i])
            xs = z[:3]
            return np.append(A @ xs + B[:, 0] * uu, xs @ Q @ xs + 0.7 * uu**2)

        sol = solve_ivp(
            rhs, (t[i], t[i + 1]), np.append(x, 0.0), method="DOP853", rtol=1e-13, atol=1e-15
        )
        x = sol.y[:3, -1]
        ref[i + 1] = ref[i] + sol.y[3, -1]
    assert_rel(J, ref, 1e-10)


# ---------------------------------------------------------------------------
# properties
# ---------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    poles=st.lists(st.floats(0.05, 50.0), min_size=1, max_size=3),
    values=st.lists(st.floats(-5, 5), min_size=3, max_size=12),
    seed=st.integers(0, 2**16),
)
def test_property_modal_dense_and_lsim_agree(poles, values, seed):
    rng = np.random.default_rng(seed)
    n = len(poles)
    V = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    A = V @ np.diag(-np.array(poles)) @ np.linalg.inv(V)
    B = rng.normal(size=(n, 1))
    C = rng.normal(size=(1, n))
    D = np.zeros((1, 1))
    u = np.repeat(values, 20)
    t = np.linspace(0.0, 5.0, u.size)
    _, y_ref, _ = lsim((A, B, C, D), u, t, interp=True)
    y_ref = np.atleast_1d(y_ref)
    for method in METHODS:
        r = simulate_lti(A, B, C, D, t, u, method=method)
        scale = max(np.max(np.abs(y_ref)), 1e-12)
        assert np.max(np.abs(r.y[:, 0] - y_ref)) <= 1e-8 * scale


@settings(max_examples=20, deadline=None)
@given(split=st.integers(1, 48), seed=st.integers(0, 2**16))
def test_property_restart_equals_continuous_run(split, seed):
    # Simulating [0, t_s] then restarting from x(t_s) gives the same states.
    rng = np.random.default_rng(seed)
    A, B, C, D = kelvin3()
    t = np.sort(np.concatenate(([0.0, 5.0], rng.uniform(0, 5, 48))))
    u = rng.normal(size=t.size)
    full = simulate_lti(A, B, C, D, t, u)
    first = simulate_lti(A, B, C, D, t[: split + 1], u[: split + 1])
    second = simulate_lti(A, B, C, D, t[split:], u[split:], x0=first.x[-1])
    np.testing.assert_allclose(second.x, full.x[split:], rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------


def test_error_messages():
    A, B, C, D = lag(1.0)
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match=r"u must have shape \(len\(t\), m\) = \(5, 1\), got \(4,"):
        simulate_lti(A, B, C, D, t, np.ones((4, 1)))
    with pytest.raises(ValueError, match=r"strictly increasing; t\[1\] = 1.0 >= t\[2\] = 1.0"):
        simulate_lti(A, B, C, D, [0.0, 1.0, 1.0], np.ones(3))
    with pytest.raises(ValueError, match="NaN or inf at sample 2"):
        simulate_lti(A, B, C, D, t, [0, 1, np.nan, 1, 1])
    with pytest.raises(ValueError, match=r"B must have shape \(1, \*\), got \(2, 1\)"):
        simulate_lti(A, np.ones((2, 1)), C, D, t, np.ones(5))
    with pytest.raises(ValueError, match="A must be square"):
        simulate_lti(np.ones((1, 2)), B, C, D, t, np.ones(5))
    with pytest.raises(ValueError, match=r"D must have shape \(1, 1\), got \(2, 1\)"):
        simulate_lti(A, B, C, np.ones((2, 1)), t, np.ones(5))
    with pytest.raises(ValueError, match=r"x0 must have shape \(1,\)"):
        simulate_lti(A, B, C, D, t, np.ones(5), x0=[1.0, 2.0])
    with pytest.raises(ValueError, match="method must be"):
        simulate_lti(A, B, C, D, t, np.ones(5), method="euler")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="t must be 1-D"):
        simulate_lti(A, B, C, D, np.ones((5, 1)), np.ones(5))
    with pytest.raises(ValueError, match="dt must be a finite positive"):
        discretize_foh(A, B, 0.0)
    with pytest.raises(TypeError, match="A must be a real numeric array"):
        discretize_foh("abc", B, 1.0)
    with pytest.raises(TypeError, match="either weight or Q/S/R"):
        quadratic_integral(A, B, t, np.ones(5), Q=[[1.0]], weight=np.eye(3))
    with pytest.raises(ValueError, match=r"weight must have shape \(3, 3\)"):
        quadratic_integral(A, B, t, np.ones(5), weight=np.eye(2))
