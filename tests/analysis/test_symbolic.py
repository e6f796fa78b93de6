"""State space and transfer functions against closed forms derived by hand here.

Every expected transfer function below is written from hand algebra (series and
parallel combination of mechanical impedances), never from the code under test.
The state-space route and the Laplace nodal route are two independent
algorithms; both are checked against the hand forms and against each other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from ve_circuits import (
    parse_netlist,
    read_netlist,
    state_space,
    transfer_function,
)
from ve_circuits.analysis.statespace import numeric_state_space

NETLISTS = Path(__file__).resolve().parents[2] / "netlists"
s = sp.Symbol("s")
m, k, k0, c0, c = sp.symbols("m k k0 c0 c")


def same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.cancel(sp.together(a - b)) == 0


KELVIN_U2 = k / (m * c0 * s**3 + m * (k + k0) * s**2 + k * c0 * s + k * k0)
MAXWELL_U = (c0 * s + k0) / (m * c0 * s**3 + m * k0 * s**2 + c0 * (k + k0) * s + k * k0)


def test_kelvin_u2_transfer_function_matches_the_corrected_paper_equation():
    # (m c0/k) u2''' + (m/k)(k+k0) u2'' + c0 u2' + k0 u2 = F, times k.
    net = read_netlist(NETLISTS / "kelvin.net")
    tf = transfer_function(net, "F1", "x(mid)")
    assert same(tf.expr, KELVIN_U2)
    ss = state_space(net, outputs=["x(mid)"])
    assert same(ss.transfer_function("F1", "x(mid)"), KELVIN_U2)
    assert ss.order == 3


def test_maxwell_u_transfer_function_matches_the_corrected_paper_equation():
    # (m/k0) u''' + (m/c0) u'' + ((k+k0)/k0) u' + (k/c0) u = F'/k0 + F/c0, times k0 c0.
    net = read_netlist(NETLISTS / "maxwell.net")
    tf = transfer_function(net, "F1", "x(top)")
    assert same(tf.expr, MAXWELL_U)
    assert same(state_space(net, outputs=["x(top)"]).transfer_function("F1", "x(top)"), MAXWELL_U)


def test_kelvin_mass_displacement():
    # x(top) = x(mid) + f_K1/k and f_K1 = (k0 + c0 s) x(mid)
    net = read_netlist(NETLISTS / "kelvin.net")
    expected = KELVIN_U2 * (1 + (k0 + c0 * s) / k)
    assert same(transfer_function(net, "F1", "x(top)").expr, expected)


def test_coefficients_collected_and_sign_normalised():
    tf = transfer_function(read_netlist(NETLISTS / "kelvin.net"), "F1", "x(mid)")
    assert tf.num_coeffs == (k,)
    assert [sp.expand(x) for x in tf.den_coeffs] == [
        sp.expand(m * c0), sp.expand(m * (k + k0)), sp.expand(k * c0), sp.expand(k * k0)]


def test_maxwell_with_mapped_parameters_is_the_kelvin_model():
    # Standard linear solid: the two models are one family.
    kelvin = transfer_function(read_netlist(NETLISTS / "kelvin.net"), "F1", "x(top)")
    mapping = {"k": k * k0 / (k + k0), "k0": k**2 / (k + k0), "c0": c0 * k**2 / (k + k0) ** 2}
    maxwell = read_netlist(NETLISTS / "maxwell.net").substitute(mapping)
    assert same(transfer_function(maxwell, "F1", "x(top)").expr, kelvin.expr)


def test_special_cases_of_the_paper():
    maxwell = transfer_function(read_netlist(NETLISTS / "maxwell.net"), "F1", "x(top)").expr
    assert same(maxwell.subs(c0, 0), 1 / (m * s**2 + k))  # no c0 u' term
    kelvin_top = transfer_function(read_netlist(NETLISTS / "kelvin.net"), "F1", "x(top)").expr
    assert same(kelvin_top.subs(c0, 0), 1 / (m * s**2 + k * k0 / (k + k0)))
    kelvin_u2 = transfer_function(read_netlist(NETLISTS / "kelvin.net"), "F1", "x(mid)").expr
    assert same(sp.limit(kelvin_u2, k, sp.oo), 1 / (m * s**2 + c0 * s + k0))


def test_numeric_values_poles_and_dc_gain():
    net = read_netlist(NETLISTS / "kelvin.net")
    tf = transfer_function(net, "F1", "x(mid)", values={"m": 1, "k": 4, "c0": "0.2", "k0": 4})
    assert tf.dc_gain() == sp.Rational(1, 4)  # k/(k k0)
    expected = np.roots([0.2, 8.0, 0.8, 16.0])
    assert np.allclose(sorted(tf.poles(), key=lambda z: (z.real, z.imag)),
                       sorted(expected, key=lambda z: (z.real, z.imag)))


# -- degenerate stores ---------------------------------------------------------------------


def test_two_masses_on_one_node_give_one_state():
    m1, m2 = sp.symbols("m1 m2")
    net = parse_netlist("M1 a m1\nM2 a m2\nD1 a 0 c\nF1 a 0 1")
    ss = state_space(net, outputs=["v(a)", "f(M2)"])
    assert ss.order == 1
    assert same(ss.transfer_function("F1", "v(a)"), 1 / ((m1 + m2) * s + c))
    # the second mass takes its share of the force
    assert same(transfer_function(net, "F1", "f(M2)").expr, m2 * s / ((m1 + m2) * s + c))


def test_spring_in_series_with_force_source_has_its_state_fixed_by_the_input():
    net = parse_netlist("K1 a b k\nD1 b 0 c\nF1 a 0 1")
    ss = state_space(net, outputs=["f(K1)", "v(b)"])
    assert ss.order == 0
    assert ss.D.tolist() == [[1], [1 / c]]
    # its end velocity needs dF/dt: v(a) = F/c + F'/k -> improper, reported not failed
    ss_a = state_space(net, outputs=["v(a)"])
    assert not ss_a.is_proper
    assert ss_a.D_derivatives[0].tolist() == [[1 / k]]
    assert same(transfer_function(net, "F1", "v(a)").expr, 1 / c + s / k)


def test_mass_driven_by_velocity_source_reports_the_derivative_term():
    net = parse_netlist("M1 a m\nV1 a 0 1\nK1 a b k\nD1 b 0 c")
    ss = state_space(net, outputs=["f(V1)"])
    assert ss.order == 1  # only the spring: the mass moves with the source
    assert ss.D_derivatives and ss.D_derivatives[0][0, 0] == m
    # force on a = m s U + (spring in series with dashpot) mobility^-1
    expected = m * s + 1 / (s / k + 1 / c)
    assert same(ss.transfer_function("V1", "f(V1)"), expected)
    assert same(transfer_function(net, "V1", "f(V1)").expr, expected)


def test_mass_driven_by_displacement_source_needs_the_second_derivative():
    net = parse_netlist("M1 a m\nS1 a 0 1\nD1 a 0 c")
    ss = state_space(net, outputs=["f(S1)", "x(a)", "a(a)"])
    assert ss.order == 0
    assert [d.tolist() for d in ss.D_derivatives] == [[[c], [0], [0]], [[m], [0], [1]]]
    assert same(transfer_function(net, "S1", "f(S1)").expr, m * s**2 + c * s)


def test_masses_across_a_velocity_source_share_momentum():
    m1, m2 = sp.symbols("m1 m2")
    net = parse_netlist("M1 a m1\nM2 b m2\nV1 a b 1\nD1 a 0 c\nF1 a 0 1")
    ss = state_space(net, outputs=["v(a)"])
    assert ss.order == 1
    assert ss.states == ("v(a)~",)
    assert same(ss.input_shift[0][0, 0], m2 / (m1 + m2))
    # (m1+m2) v_a' + c v_a = F + m2 U'
    assert same(ss.transfer_function("V1", "v(a)"), m2 * s / ((m1 + m2) * s + c))
    assert same(ss.transfer_function("F1", "v(a)"), 1 / ((m1 + m2) * s + c))


def test_displacement_output_adds_an_integrator_only_when_asked():
    net = parse_netlist("M1 a m\nD1 a 0 c\nF1 a 0 1")
    assert state_space(net, outputs=["v(a)"]).order == 1
    ss = state_space(net, outputs=["x(a)"])
    assert ss.order == 2
    assert same(ss.transfer_function("F1", "x(a)"), 1 / (s * (m * s + c)))
    # with a spring to the frame the deflection gives x directly: no integrator
    assert state_space(parse_netlist("M1 a m\nK1 a 0 k\nF1 a 0 1"), outputs=["x(a)"]).order == 2


def test_relative_displacement_and_acceleration_outputs():
    net = read_netlist(NETLISTS / "kelvin.net")
    u1 = transfer_function(net, "F1", "x(top,mid)").expr  # spring k deflection
    assert same(u1, KELVIN_U2 * (k0 + c0 * s) / k)
    acc = transfer_function(net, "F1", "a(top)").expr
    assert same(acc, s**2 * KELVIN_U2 * (1 + (k0 + c0 * s) / k))


# -- the two cases lcapy 1.26 fails on -----------------------------------------------------


def test_kelvin_in_its_natural_orientation():
    # lcapy raised a false "inductor in series with independent current source" here.
    net = parse_netlist("""
        .param m=1 k=4 c0=0.2 k0=4 W0=10
        F1 top 0 {W0}
        M1 top m
        K1 top mid k
        K0 mid 0 k0
        D0 mid 0 c0
    """)
    assert same(transfer_function(net, "F1", "x(mid)").expr, KELVIN_U2)
    assert state_space(net, outputs=["x(mid)"]).order == 3


@pytest.mark.slow
def test_two_cells_driven_by_a_velocity_source():
    # lcapy's state space for this did not finish in 600 s.
    m1, m2, k1, k2, c1, c2 = sp.symbols("m1 m2 k1 k2 c1 c2")
    net = parse_netlist("""
        V1 n0 0 U
        K1 n0 n1 k1
        D1 n0 n1 c1
        M1 n1 m1
        K2 n1 n2 k2
        D2 n1 n2 c2
        M2 n2 m2
    """)
    ss = state_space(net, outputs=["v(n2)", "f(V1)"])
    assert ss.order == 4
    y1, y2 = k1 / s + c1, k2 / s + c2  # admittances (force per velocity) of the cells
    v2 = y1 * y2 / ((y1 + m1 * s) * (y2 + m2 * s) + y2 * m2 * s)
    assert same(ss.transfer_function("V1", "v(n2)"), v2)
    assert same(transfer_function(net, "V1", "v(n2)").expr, v2)


# -- sign conventions -----------------------------------------------------------------------


def test_force_source_pushes_its_first_node_positive():
    net = parse_netlist("M1 top 1\nK1 top 0 4\nF1 top 0 10")
    assert transfer_function(net, "F1", "x(top)").dc_gain() == sp.Rational(1, 4)
    reversed_ = parse_netlist("M1 top 1\nK1 top 0 4\nF1 0 top 10")
    assert transfer_function(reversed_, "F1", "x(top)").dc_gain() == -sp.Rational(1, 4)
    # f(F1) is the force on node a; f(K1) = k (x(a) - x(b)) is then +F at rest
    assert transfer_function(net, "F1", "f(F1)").expr == 1
    assert transfer_function(net, "F1", "f(K1)").dc_gain() == 1


def test_velocity_source_imposes_va_minus_vb_and_reports_force_on_a():
    net = parse_netlist("V1 a b 1\nD1 a 0 2\nD2 b 0 3")
    assert transfer_function(net, "V1", "v(a,b)").expr == 1
    # series dashpots: force = U / (1/2 + 1/3); on a it is +force
    assert transfer_function(net, "V1", "f(V1)").expr == sp.Rational(6, 5)
    assert transfer_function(net, "V1", "v(a)").expr == sp.Rational(3, 5)


def test_electrical_rc_and_spice_current_source_direction():
    R, C = sp.symbols("R C")
    rc = parse_netlist(".domain electrical\nV1 in 0 1\nR1 in out R\nC1 out 0 C")
    assert same(transfer_function(rc, "V1", "v(out)").expr, 1 / (R * C * s + 1))
    assert same(transfer_function(rc, "V1", "q(C1)").expr, C / (R * C * s + 1))
    # SPICE: I1 0 out flows from 0 through the source to out, i.e. into node out
    tank = parse_netlist(".domain electrical\nI1 0 out 1\nR1 out 0 R\nC1 out 0 C")
    assert same(transfer_function(tank, "I1", "v(out)").expr, R / (R * C * s + 1))


# -- numeric assembly equals symbolic -------------------------------------------------------


@pytest.mark.parametrize("name,output", [("kelvin", "x(mid)"), ("maxwell", "x(top)")])
def test_numeric_state_space_equals_symbolic_with_values(name, output):
    net = read_netlist(NETLISTS / f"{name}.net")
    outputs = [output, "f(F1)", "a(top)", "f(D0)"]
    sym = state_space(net, outputs=outputs).subs(net.defaults)
    num = numeric_state_space(net, outputs=outputs)
    for a, b in ((sym.A, num.A), (sym.B, num.B), (sym.C, num.C), (sym.D, num.D)):
        assert np.allclose(np.array(a, dtype=float), b, rtol=1e-14, atol=0)


def test_interoperates_with_sympy_and_scipy():
    from sympy.physics.control import StateSpace as SympyStateSpace
    from sympy.physics.control import TransferFunction as SympyTF

    net = read_netlist(NETLISTS / "kelvin.net")
    assert isinstance(state_space(net, outputs=["x(mid)"]).to_sympy(), SympyStateSpace)
    tf = transfer_function(net, "F1", "x(mid)")
    assert isinstance(tf.to_sympy(), SympyTF)
    lti = tf.subs(net.defaults).to_scipy()
    assert np.allclose(lti.den / lti.den[0], np.array([0.2, 8, 0.8, 16]) / 0.2)
    ss = numeric_state_space(net, outputs=["x(mid)"]).to_scipy()
    w = np.array([0.3, 1.0, 5.0])
    h_ss = [(ss.C @ np.linalg.solve(1j * x * np.eye(3) - ss.A, ss.B))[0, 0] + ss.D[0, 0]
            for x in w]
    h_hand = 4 / (0.2 * (1j * w) ** 3 + 8 * (1j * w) ** 2 + 0.8 * (1j * w) + 16)
    assert np.allclose(h_ss, h_hand, rtol=1e-12)


def test_interoperates_with_python_control():
    import control
    net = read_netlist(NETLISTS / "kelvin.net")
    sys_ss = numeric_state_space(net, outputs=["x(mid)"]).to_control()
    assert list(sys_ss.state_labels) == ["v(top)", "f(K1)", "f(K0)"]
    sys_tf = transfer_function(net, "F1", "x(mid)").subs(net.defaults).to_control()
    # DC gain 1/k0 by hand (the springs carry the whole dead weight at rest)
    assert control.dcgain(sys_ss) == pytest.approx(0.25)
    assert control.dcgain(sys_tf) == pytest.approx(0.25)
    poles = sorted(control.poles(sys_tf), key=lambda z: (z.real, z.imag))
    hand = sorted(np.roots([0.2, 8.0, 0.8, 16.0]), key=lambda z: (z.real, z.imag))
    assert np.allclose(poles, hand)


def test_long_numeric_ladder_transfer_function_is_exact():
    # 60 segments, numbers: nodal route vs the state-space route at complex frequencies.
    n = 60
    lines = [f"M{i} n{i} 1" for i in range(1, n + 1)]
    lines += [f"D{i} n{i} 0 1/2" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} 100" for i in range(1, n)] + [f"K{n} n{n} 0 100"]
    net = parse_netlist("\n".join([*lines, "F1 n1 0 1"]))
    tf = transfer_function(net, "F1", f"x(n{n})")
    assert len(tf.den_coeffs) == 2 * n + 1  # order 2N, no spurious cancellation
    ss = numeric_state_space(net, outputs=[f"x(n{n})"])
    num = [complex(c) for c in tf.num_coeffs]
    den = [complex(c) for c in tf.den_coeffs]
    for z in (0.3 + 2.0j, 1.1 + 0.4j):
        h_ss = (ss.C @ np.linalg.solve(z * np.eye(2 * n) - ss.A, ss.B))[0, 0]
        assert np.isclose(np.polyval(num, z) / np.polyval(den, z), h_ss, rtol=1e-8)
