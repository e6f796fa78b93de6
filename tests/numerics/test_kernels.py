"""The numerics floor: the phi kernel against 50-digit arithmetic, the periodic modal
kernel against the dense periodic solver, the step matrices against Van Loan."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import scipy.linalg as sla

from ve_circuits.numerics import foh_step, modal_factors, periodic_modal, phi12
from ve_circuits.timedomain.lti import periodic_steady_state


def _exact_phi(z: complex) -> tuple[complex, complex]:
    with mpmath.workdps(50):
        zz = mpmath.mpc(z)
        e = mpmath.exp(zz)
        return complex((e - 1) / zz), complex((e - 1 - zz) / zz**2)


# Around the old fit kernel's switch to its series (|z| = 0.01), where its closed
# form (e^z - 1 - z)/z^2 lost ~4 digits, and around phi12's own switch (0.5).
POINTS = [1e-8, -3e-4, 0.0099, 0.0101, -0.02, 0.3, 0.49, 0.51, -0.7, 2.0, -40.0,
          0.011 + 0.003j, -0.2 + 0.45j, -5 + 30j, 1e-3j]


@pytest.mark.parametrize("z", POINTS)
def test_phi12_is_correct_to_rounding(z):
    p1, p2 = phi12(np.array([z], dtype=complex))
    e1, e2 = _exact_phi(z)
    assert abs(p1[0] - e1) <= 1e-15 * abs(e1)
    assert abs(p2[0] - e2) <= 1e-15 * abs(e2)


def test_phi12_at_zero_is_one_and_a_half():
    p1, p2 = phi12(np.zeros(3))
    assert p1.tolist() == [1.0] * 3 and p2.tolist() == [0.5] * 3


def test_foh_step_modal_and_van_loan_agree_on_a_stiff_step():
    # x' = A x + B u, A with modes -1 and -400: a stiff step h = 0.1 uses the eigen form
    A = np.array([[-1.0, 2.0], [0.0, -400.0]])
    B = np.array([[0.0], [1.0]])
    h = 0.1
    modal = modal_factors(A, h)
    assert modal is not None
    fast = foh_step(A, B, h, modal)
    n, m = 2, 1
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
    E = sla.expm(M)  # Van Loan, written out here
    assert np.allclose(fast.Ad, E[:n, :n], rtol=1e-13, atol=1e-15)
    assert np.allclose(fast.B1, E[:n, n + m:], rtol=1e-12, atol=1e-15)
    assert np.allclose(fast.B0, E[:n, n:n + m] - E[:n, n + m:], rtol=1e-12, atol=1e-15)


def test_periodic_modal_matches_the_dense_periodic_solver():
    # a damped oscillator z'' + 0.4 z' + 4 z = u under one period of a PWL triangle wave
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    t = np.linspace(0.0, 3.0, 301)
    u = np.interp(t, [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, -0.5, 0.0])
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    z = periodic_modal(lam, (W @ B)[:, 0], t, u)
    y = (z @ (C @ V)[0]).real
    dense = periodic_steady_state(A, B, C, np.zeros((1, 1)), t, u[:, None], method="dense")
    assert np.allclose(y, dense.y[:, 0], rtol=0, atol=1e-12 * np.max(np.abs(y)))
    assert abs(y[-1] - y[0]) < 1e-12  # periodic


def test_the_closed_form_the_fit_used_cancels_where_phi12_does_not():
    # The card fit's old kernel took (e^x - 1 - x)/x^2 from |x| = 0.01 up: at 0.02 the
    # subtraction loses ~3 digits (docs/architecture.md); phi12 stays at rounding.
    x = 0.02
    exact = _exact_phi(x)[1].real
    closed = (np.exp(x) - 1 - x) / (x * x)
    assert abs(closed - exact) > 1e-14 * exact
    assert abs(phi12(np.array([x]))[1][0] - exact) < 1e-15 * exact


def test_periodic_modal_start_is_the_fixed_point_of_one_period_by_van_loan():
    # Two modes (one fast, one a slow complex pair member), two inputs, a non-uniform grid:
    # z0 must satisfy z0 = e^{lam T} z0 + z_zs(T), with z_zs(T) stepped here by Van Loan's
    # block exponential of each interval (an independent discretisation of the same law).
    from ve_circuits.numerics import periodic_modal_start

    lam = np.array([-30.0 + 0j, -0.3 + 2.0j])
    WB = np.array([[1.0, -0.5], [0.2 + 0.1j, 1.0]])
    t = np.concatenate((np.linspace(0.0, 1.0, 40), np.linspace(1.05, 2.5, 17)))
    u = np.column_stack((np.interp(t, [0, 1.2, 2.5], [0.0, 1.0, 0.0]),
                         np.interp(t, [0, 0.4, 2.5], [2.0, -1.0, 2.0])))
    z0 = periodic_modal_start(lam, WB, t, u)
    for j in range(2):
        z = 0j
        for k in range(t.size - 1):
            h = t[k + 1] - t[k]
            M = np.zeros((3, 3), dtype=complex)  # [z, u0-weight, slope]
            M[0, 0], M[0, 1], M[1, 2] = lam[j] * h, h, 1.0
            E = sla.expm(M)
            v0, v1 = WB[j] @ u[k], WB[j] @ u[k + 1]
            z = E[0, 0] * z + (E[0, 1] - E[0, 2]) * v0 + E[0, 2] * v1
        T = t[-1] - t[0]
        expected = z / (1.0 - np.exp(lam[j] * T))
        assert abs(z0[j] - expected) <= 1e-12 * abs(expected)


def test_phi12_of_a_vector_is_each_entry_to_rounding():
    # a vector on both sides of the series' switch (0.5), one all below it (the series on
    # the whole vector, its powers by doubling, up to 15 of them), one all above it
    rng = np.random.default_rng(5)
    small = 0.4999 * rng.random(40) * np.exp(2j * np.pi * rng.random(40))
    large = (0.5 + 40 * rng.random(20)) * np.exp(2j * np.pi * rng.random(20))
    for z in (np.array(POINTS, dtype=complex), small, small.real.copy(), large,
              np.concatenate([small, large])):
        p1, p2 = phi12(z)
        assert p1.shape == p2.shape == z.shape and p1.dtype == z.dtype
        for x, a, b in zip(z, p1, p2, strict=True):
            e1, e2 = _exact_phi(complex(x))
            assert abs(a - e1) <= 2e-15 * abs(e1) and abs(b - e2) <= 2e-15 * abs(e2)


def test_eigen_form_of_a_nearly_defective_matrix_is_none_without_a_warning():
    """A mode of a friction chain met by a random sweep (five blocks, two of them stuck:
    zero rows, and sinks; four eigenvalues 0 in Jordan chains): LAPACK's eigenvectors are
    parallel to rounding, ``|V|_1 |V^-1|_1`` overflows here, and the form is None (the
    callers then use the exponential), with no RuntimeWarning on the user's terminal (one
    was printed before)."""
    import warnings

    from ve_circuits.numerics.kernels import eigen_form

    entries = [(1, 1, -0.010000000000000002), (1, 5, 204.8), (1, 6, -6.4), (2, 6, 320.0),
               (2, 7, -320.0), (3, 7, 128.0), (3, 8, -128.0), (4, 4, -1.0), (4, 8, 320.0),
               (4, 9, -320.0), (5, 0, 312.5), (5, 1, -4.8828125), (6, 1, 156.25),
               (6, 2, -312.5), (7, 2, 312.5), (7, 3, -78.125), (8, 3, 78.125),
               (8, 4, -312.5), (9, 4, 312.5), (10, 0, 1.0), (11, 1, 0.015625),
               (12, 2, 0.03125), (13, 3, 0.0078125), (14, 4, 0.03125)]
    A = np.zeros((15, 15))
    for i, j, value in entries:
        A[i, j] = value
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = eigen_form(A)
    # (another LAPACK may round V to a finite, if useless, condition number)
    assert got is None or got[3] > 1e100
