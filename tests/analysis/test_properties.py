"""Laws that hold for every passive network (hypothesis).

- symbolic equals numeric: the state-space route (normal tree) and the Laplace
  nodal route give the same transfer function at random complex frequencies;
- passivity: a driving-point mobility v(a)/F(a) of a passive network is
  positive real (Re >= 0 on the imaginary axis) and A has no eigenvalue in the
  open right half-plane.
"""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ve_circuits import parse_netlist, transfer_function
from ve_circuits.analysis.statespace import numeric_state_space

s = sp.Symbol("s")


@st.composite
def networks(draw):
    """A random mechanical network: every node has a mass (so it is determined),
    random springs and dashpots between nodes and the frame, a force at n1."""
    n = draw(st.integers(1, 4))
    nodes = [f"n{i}" for i in range(1, n + 1)]
    value = st.integers(1, 9)
    lines = [f"M{i} {node} {draw(value)}" for i, node in enumerate(nodes, 1)]
    count = draw(st.integers(1, 6))
    for j in range(count):
        a = draw(st.sampled_from(nodes))
        b = draw(st.sampled_from([*nodes, "0"]).filter(lambda x, a=a: x != a))
        kind = draw(st.sampled_from("KD"))
        lines.append(f"{kind}{j} {a} {b} {draw(value)}")
    lines.append("F1 n1 0 1")
    return "\n".join(lines), nodes


def _evaluate_ss(ss, s_value: complex) -> np.ndarray:
    n = ss.A.shape[0]
    h = ss.C @ np.linalg.solve(s_value * np.eye(n) - ss.A, ss.B) if n else 0 * ss.D
    for k, Dk in enumerate(ss.D_derivatives, start=1):
        h = h + Dk * s_value**k
    return h + ss.D


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks(), st.sampled_from(["v", "x", "f"]))
def test_state_space_and_nodal_transfer_functions_agree(case, quantity):
    text, _ = case
    net = parse_netlist(text)
    # n1 carries the mass and the force, so it is never dangling
    output = "f(K0)" if quantity == "f" and net.has_element("K0") else f"{quantity}(n1)"
    if output.startswith("f(") and not net.has_element("K0"):
        output = "v(n1)"
    ss = numeric_state_space(net, outputs=[output])
    tf = transfer_function(net, "F1", output)
    f = sp.lambdify(s, tf.expr, "numpy")
    for s_value in (0.37 + 1.3j, -0.2 + 4.0j, 2.5 + 0.1j):
        assert np.isclose(_evaluate_ss(ss, s_value)[0, 0], complex(f(s_value)), rtol=1e-9)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks())
def test_passive_networks_are_positive_real_and_stable(case):
    text, _ = case
    net = parse_netlist(text)
    ss = numeric_state_space(net, outputs=["v(n1)"])
    if ss.A.size:
        assert np.max(np.linalg.eigvals(ss.A).real) <= 1e-9
    # frequencies no undamped resonance sqrt(p/q), p, q <= 9 can hit exactly
    for w in (0.0123, 0.3141, 1.2345, 6.7891, 51.37):
        h = _evaluate_ss(ss, 1j * w)[0, 0]
        assert h.real >= -1e-9 * max(1.0, abs(h))
