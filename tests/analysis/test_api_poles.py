"""TransferFunction.poles()/.zeros() in the Python API come from the realisation.

The roots of an expanded denominator lose all accuracy from about 15 masses
(an undamped 50-mass chain gets real parts of +-0.6 rad/s: a lossless system
reported unstable).  Expected values: closed forms of the uniform chain, and an
independent generalised symmetric eigenproblem K v = w^2 M v built in the test.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import ve_circuits as vc
from ve_circuits.analysis.laplace import TransferFunction
from ve_circuits.errors import AnalysisError


def chain(masses: list[float], springs: list[float]) -> str:
    """Masses n1..nN between two walls: spring i joins n_i and n_{i+1} (n0, n_{N+1}: frame)."""
    n = len(masses)
    assert len(springs) == n + 1
    node = ["0", *(f"n{i}" for i in range(1, n + 1)), "0"]
    lines = [f"M{i} n{i} {m!r}" for i, m in enumerate(masses, 1)]
    lines += [f"K{i} {node[i]} {node[i + 1]} {k!r}" for i, k in enumerate(springs)]
    return "\n".join([*lines, "F1 n1 0 1"])


def stiffness(springs: list[float]) -> np.ndarray:
    n = len(springs) - 1
    K = np.zeros((n, n))
    for i in range(n):
        K[i, i] = springs[i] + springs[i + 1]
        if i + 1 < n:
            K[i, i + 1] = K[i + 1, i] = -springs[i + 1]
    return K


@pytest.mark.slow
def test_uniform_50_mass_chain_poles_closed_form() -> None:
    # fixed-fixed chain, m = k = 1: w_j = 2 sin(j pi / (2 (N + 1))), poles +-i w_j
    n = 50
    tf = vc.transfer_function(vc.parse_netlist(chain([1.0] * n, [1.0] * (n + 1))), "F1",
                              f"x(n{n})")
    poles = tf.poles()
    assert poles.size == 2 * n
    assert np.all(np.abs(poles.real) <= 1e-9 * np.abs(poles))
    w = 2 * np.sin(np.arange(1, n + 1) * np.pi / (2 * (n + 1)))
    np.testing.assert_allclose(np.sort(poles.imag[poles.imag > 0]), w, rtol=1e-9)
    assert tf.zeros().size == 0  # the numerator is a constant (k^(N-1))


@settings(max_examples=8, deadline=None)
@given(st.integers(min_value=2, max_value=50), st.integers(min_value=0, max_value=2**32 - 1))
def test_lossless_chain_poles_are_imaginary(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    masses = [float(v) for v in rng.uniform(0.5, 2.0, n)]
    springs = [float(v) for v in rng.uniform(0.5, 2.0, n + 1)]
    tf = vc.transfer_function(vc.parse_netlist(chain(masses, springs)), "F1", f"x(n{n})")
    poles = tf.poles()
    assert poles.size == 2 * n
    assert np.all(np.abs(poles.real) <= 1e-9 * np.abs(poles))
    w = np.sqrt(sla.eigh(stiffness(springs), np.diag(masses), eigvals_only=True))
    np.testing.assert_allclose(np.sort(poles.imag[poles.imag > 0]), w, rtol=1e-8)


def test_zeros_from_the_realisation_closed_form() -> None:
    # two masses: x(n1)/F1 = (m2 s^2 + k1 + k2) / det  ->  zeros +-i sqrt((k1 + k2)/m2)
    net = vc.parse_netlist(chain([1.0, 2.0], [3.0, 5.0, 7.0]))
    z = vc.transfer_function(net, "F1", "x(n1)").zeros()
    np.testing.assert_allclose(np.sort(z.imag), [-np.sqrt(6.0), np.sqrt(6.0)], rtol=1e-12)
    np.testing.assert_allclose(z.real, 0.0, atol=1e-12)


def test_subs_keeps_the_realisation() -> None:
    # m s^2 + c s + k with m = 1, c = 2, k = 4: -1 +- i sqrt(3)
    net = vc.parse_netlist(".param m=1 c=2 k=4\nM1 a m\nD1 a 0 c\nK1 a 0 k\nF1 a 0 1")
    tf = vc.transfer_function(net, "F1", "x(a)")
    with pytest.raises(AnalysisError, match="no value"):
        tf.poles()
    numeric = tf.subs({"m": 1, "c": 2, "k": 4})
    assert numeric.realisation is not None
    np.testing.assert_allclose(numeric.poles(), [-1 + np.sqrt(3) * 1j, -1 - np.sqrt(3) * 1j],
                               rtol=1e-12)


def test_hand_built_transfer_function_uses_roots() -> None:
    # no netlist behind it: (s + 1)(s + 2) by its roots
    tf = TransferFunction("u", "y", (sp.Integer(1),), (sp.Integer(1), sp.Integer(3),
                                                       sp.Integer(2)))
    np.testing.assert_allclose(np.sort(tf.poles().real), [-2.0, -1.0])
