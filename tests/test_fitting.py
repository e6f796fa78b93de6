"""The shared fit machinery on problems whose answers are known by hand.

y = a exp(-b t) with white noise: the true (a, b) inside the 99% intervals and
the standard errors equal to those of the linearised closed form
``s^2 (J^T J)^-1`` written out here; a model y = a b exp(-t) has one null
direction (log a - log b); a parameter pushed to its bound is named.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.fitting import Coordinate, FitError, assess, fit_log_parameters

T = np.linspace(0.0, 3.0, 60)


def decay(a: float, b: float) -> np.ndarray:
    return a * np.exp(-b * T)


def test_recovery_and_standard_errors_match_the_closed_form():
    rng = np.random.default_rng(3)
    y = decay(2.0, 1.5) + rng.normal(0, 0.01, T.size)
    fit = fit_log_parameters(lambda th: decay(*np.exp(th)) - y, names=("a", "b"),
                             starts=[(1.0, 1.0)], errors="white", confidence=0.99)
    a, b = fit.values
    est = {e.name: e for e in fit.assessment.estimates}
    assert est["a"].ci_low < 2.0 < est["a"].ci_high and est["b"].ci_low < 1.5 < est["b"].ci_high
    # closed form: d y / d log a = y, d y / d log b = -b t y
    model = decay(a, b)
    J = np.column_stack([model, -b * T * model])
    r = model - y
    cov = (r @ r) / (T.size - 2) * np.linalg.inv(J.T @ J)
    assert est["a"].log_stderr == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-4)
    assert est["b"].log_stderr == pytest.approx(math.sqrt(cov[1, 1]), rel=1e-4)
    assert fit.assessment.identifiable


def test_a_product_is_one_null_direction():
    y = 3.0 * np.exp(-T)
    fit = fit_log_parameters(lambda th: np.exp(th[0] + th[1]) * np.exp(-T) - y,
                             names=("a", "b"), starts=[(1.0, 1.0)])
    ass = fit.assessment
    assert not ass.identifiable and ass.rank == 1
    assert "+1 log a -1 log b" in ass.verdict  # a b is all the data see
    assert all(e.stderr == math.inf for e in ass.estimates)


def test_parameter_at_its_bound_is_in_the_verdict():
    y = decay(2.0, 1.5)
    fit = fit_log_parameters(lambda th: decay(*np.exp(th)) - y, names=("a", "b"),
                             starts=[(1.0, 1.0)], bounds={"b": (0.1, 1.0)})
    assert fit.values[1] == pytest.approx(1.0)
    assert "b ended on its bound" in fit.assessment.verdict
    free = fit_log_parameters(lambda th: decay(*np.exp(th)) - y, names=("a", "b"),
                              starts=[(1.0, 1.0)])
    assert "bound" not in free.assessment.verdict


def test_white_and_ar1_errors_and_bad_input():
    smooth = np.sin(T)  # strongly correlated residuals: the AR(1) widening applies
    J = np.column_stack([np.ones_like(T)])
    white = assess(J, 0.01 * smooth, [Coordinate("x0", "m", log=False)], [0.0], errors="white")
    ar1 = assess(J, 0.01 * smooth, [Coordinate("x0", "m", log=False)], [0.0])
    assert ar1.variance_inflation > 4 and white.variance_inflation == 1.0
    assert ar1.estimates[0].stderr == pytest.approx(
        white.estimates[0].stderr * math.sqrt(ar1.variance_inflation))
    with pytest.raises(FitError, match="positive start"):
        fit_log_parameters(lambda th: th, names=("a",), starts=[(-1.0,)])


def test_starts_that_meet_a_reached_optimum_stop_and_the_result_does_not_change(monkeypatch):
    import ve_circuits.fitting as fitting

    monkeypatch.setattr(fitting, "HOPELESS_FACTOR", 1e300)  # no start is hopeless here
    rng = np.random.default_rng(4)
    y = decay(2.0, 1.5) + rng.normal(0, 0.01, T.size)

    def residual(th):
        return decay(*np.exp(th)) - y

    many = fit_log_parameters(residual, names=("a", "b"), starts=[(0.02, 20.0)], n_starts=8,
                              seed=2)
    one = fit_log_parameters(residual, names=("a", "b"), starts=[(0.02, 20.0)], n_starts=1)
    assert many.values == pytest.approx(one.values, rel=1e-8)
    assert many.dropped >= 1  # one basin: later starts stop where an earlier one ended
    assert sum(math.isfinite(c) for c in many.start_costs) == 8 - many.dropped


# --- the solver and the t quantile of ve_circuits.fitting (no SciPy on the start-up path) ---


@pytest.mark.parametrize("dof", [1.0, 1.5, 2.0, 3.0, 7.0, 30.0, 282.0, 456.0, 1000.0, 1e4])
def test_student_t_quantile_equals_scipys(dof):
    # (1e-10 at dof 1e4: the lgamma differences of the prefactor lose digits; documented)
    from scipy.special import stdtrit  # the independent program

    from ve_circuits.fitting import student_t_quantile

    for p in (0.52, 0.6, 0.75, 0.9, 0.95, 0.975, 0.99, 0.995, 0.9999, 1 - 1e-8, 0.025, 1e-3):
        assert student_t_quantile(dof, p) == pytest.approx(float(stdtrit(dof, p)),
                                                           rel=2e-11 if dof <= 1e3 else 1e-10)


def test_student_t_quantile_closed_forms_and_bad_input():
    from ve_circuits.fitting import student_t_quantile

    # dof 1 is the Cauchy distribution, dof 2 has t = (2p - 1) / sqrt(2 p (1 - p))
    for p in (0.6, 0.9, 0.975, 0.999):
        assert student_t_quantile(1.0, p) == pytest.approx(math.tan(math.pi * (p - 0.5)),
                                                           rel=1e-12)
        assert student_t_quantile(2.0, p) == pytest.approx(
            (2 * p - 1) / math.sqrt(2 * p * (1 - p)), rel=1e-12)
    assert student_t_quantile(5.0, 0.5) == 0.0
    for dof, p in ((0.0, 0.9), (3.0, 1.0), (3.0, 0.0), (math.nan, 0.9)):
        with pytest.raises(FitError):
            student_t_quantile(dof, p)


def test_box_least_squares_reaches_the_linear_least_squares_optimum():
    from ve_circuits.fitting import box_least_squares

    rng = np.random.default_rng(7)
    M = rng.normal(size=(40, 4))
    y = rng.normal(size=40)
    exact = np.linalg.lstsq(M, y, rcond=None)[0]  # independent: the normal equations' answer
    big = np.full(4, 1e3)
    sol = box_least_squares(lambda x: M @ x - y, lambda x: M, np.zeros(4), -big, big)
    assert sol.status in (1, 2, 3)
    np.testing.assert_allclose(sol.x, exact, rtol=1e-9, atol=1e-12)


def test_box_least_squares_holds_a_bound_and_stops_when_told():
    from ve_circuits.fitting import box_least_squares

    def residual(x):
        return decay(x[0], x[1]) - decay(2.0, 1.5)

    def jac(x):
        e = np.exp(-x[1] * T)
        return np.column_stack([e, -x[0] * T * e])

    lo, hi = np.array([0.0, 0.0]), np.array([10.0, 1.0])
    sol = box_least_squares(residual, jac, np.array([1.0, 0.5]), lo, hi)
    # b on its bound 1: the best a is sum(2 e^{-2.5 t}) / sum(e^{-2 t}) (linear in a)
    a_best = 2 * np.sum(np.exp(-2.5 * T)) / np.sum(np.exp(-2.0 * T))
    assert sol.x[1] == 1.0 and sol.x[0] == pytest.approx(a_best, rel=1e-9)
    few = box_least_squares(residual, jac, np.array([1.0, 0.5]), lo, np.array([10.0, 5.0]),
                            max_nfev=2)
    assert few.status == 0 and few.nfev == 2

    def stop(x):
        raise StopIteration

    told = box_least_squares(residual, jac, np.array([1.0, 0.5]), lo, hi, callback=stop)
    assert told.status == -2 and told.njev == 2


def test_the_box_optimiser_finds_scipys_optimum():
    rng = np.random.default_rng(11)
    y = decay(2.0, 1.5) + rng.normal(0, 0.02, T.size)
    fits = [fit_log_parameters(lambda th: decay(*np.exp(th)) - y, names=("a", "b"),
                               starts=[(0.1, 10.0)], n_starts=4, optimiser=o)
            for o in ("box", "trf")]
    np.testing.assert_allclose(fits[0].values, fits[1].values, rtol=1e-7)
    assert fits[0].assessment.estimates[0].stderr == pytest.approx(
        fits[1].assessment.estimates[0].stderr, rel=1e-5)


def test_box_least_squares_stops_a_start_that_cannot_reach_the_target():
    from ve_circuits.fitting import box_least_squares

    def residual(x):  # Rosenbrock's valley: slow progress along the curve x1 = x0^2
        return np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]])

    def jac(x):
        return np.array([[-20 * x[0], 10.0], [-1.0, 0.0]])

    box = np.array([-5.0, -5.0]), np.array([5.0, 5.0])
    free = box_least_squares(residual, jac, np.array([-1.2, 1.0]), *box)
    np.testing.assert_allclose(free.x, [1.0, 1.0], atol=1e-8)  # the known minimum
    # a target no run can reach (a cost below zero): stopped once its rate of descent
    # cannot close the gap in the evaluations left
    told = box_least_squares(residual, jac, np.array([-1.2, 1.0]), *box, target=-1.0,
                             max_nfev=30)
    assert told.status == -3 and told.cost > 0
