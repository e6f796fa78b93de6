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
