"""Minimal state spaces for the dependent stores the normal tree does not catch.

Two families (ve_circuits/analysis/conserved.py): a cut-set of capacitors (or a
force between free masses), and a loop of springs through springs of the tree
(springs meeting at massless nodes).  Each test states the minimal order by hand
and checks the transfer function against a closed form worked out here (the
equivalent capacitance or stiffness, or the static condensation of the massless
nodes solved by sympy in the test), and the rank of the controllability and
observability matrices at random values, computed here.  Networks that are
minimal already (dashpots at the massless nodes, a leak across a capacitor) must
keep every state.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from ve_circuits.analysis.statespace import numeric_state_space, s, state_space
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.timeresponse import simulate


def _ranks(ss) -> tuple[int, int, int]:
    """Order, rank of [B AB ...] and of [C; CA; ...] (numeric model)."""
    A, B, C = ss.A, ss.B, ss.C
    n = A.shape[0]
    if n == 0:
        return 0, 0, 0
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(n)])
    obsv = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(n)])

    def rank(M: np.ndarray) -> int:
        sv = np.linalg.svd(M, compute_uv=False)
        return int(np.sum(sv > 1e-9 * sv[0])) if sv.size and sv[0] > 0 else 0

    return n, rank(ctrb), rank(obsv)


def _random_values(names: str, seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    return {name: float(rng.uniform(0.5, 2.0)) for name in names.split()}


def _same(tf: sp.Expr, want: sp.Expr) -> None:
    assert sp.cancel(sp.together(tf - want)) == 0, (tf, want)


# ---------------------------------------------------------------------------
# cut-sets of capacitors (masses)
# ---------------------------------------------------------------------------

SERIES3 = (".domain electrical\n.param R=1 c1=1 c2=2 c3=3\nV1 1 0 1\nR1 1 a R\n"
           "C1 a b c1\nC2 b e c2\nC3 e 0 c3")


def test_three_capacitors_in_series_are_one_state():
    """Ceq = 1/(1/c1 + 1/c2 + 1/c3); v(e) = q/c3 with q' = (V - q/Ceq)/R."""
    R, c1, c2, c3 = sp.symbols("R c1 c2 c3")
    net = parse_netlist(SERIES3)
    ss = state_space(net, outputs=["v(e)", "v(a)"], values={})
    assert ss.order == 1 and ss.states == ("v(C1)",)
    ceq = 1 / (1 / c1 + 1 / c2 + 1 / c3)
    _same(ss.transfer_function("V1", "v(e)"), (ceq / c3) / (R * ceq * s + 1))
    _same(ss.transfer_function("V1", "v(a)"), 1 / (R * ceq * s + 1))  # v(a) = V - R i
    assert "v(C2) = (c1/c2)*v(C1)" in ss.state_definitions[0]
    num = numeric_state_space(net, outputs=["v(e)", "v(a)"])
    assert num.states == ss.states
    ref = ss.subs({"R": 1, "c1": 1, "c2": 2, "c3": 3})
    for a, b in ((num.A, ref.A), (num.B, ref.B), (num.C, ref.C)):
        assert np.allclose(a, np.array(b, dtype=float), rtol=1e-13, atol=0)


def test_series_capacitors_step_response_matches_the_closed_form():
    """A unit step through R into c1, c2, c3 in series (6/11 F): v(e) = (ceq/c3)(1 - e^-t/RC)."""
    net = parse_netlist(SERIES3)
    t = np.array([0.0, 0.1, 0.5, 1.0, 3.0])
    r = simulate(net, outputs=["v(e)", "i(C2)"], t=t)
    ceq = 1 / (1 + 1 / 2 + 1 / 3)
    want = ceq / 3 * (1 - np.exp(-t / ceq))
    assert np.allclose(r["v(e)"], want, rtol=1e-12, atol=1e-15)
    assert np.allclose(r["i(C2)"], np.exp(-t / ceq), rtol=1e-12)  # the one current i = V/R e^..


def test_force_between_two_free_masses_is_one_state():
    """F acts on a and, reversed, on b: the total momentum stays 0, v(b) = -m1/m2 v(a)."""
    m1, m2 = sp.symbols("m1 m2")
    net = parse_netlist(".param m1=1 m2=3\nF1 a b 1\nM1 a m1\nM2 b m2")
    ss = state_space(net, outputs=["v(a)", "v(b)"])
    assert ss.order == 1
    _same(ss.transfer_function("F1", "v(a)"), 1 / (m1 * s))
    _same(ss.transfer_function("F1", "v(b)"), -1 / (m2 * s))
    assert _ranks(numeric_state_space(net, outputs=["v(a)", "v(b)"])) == (1, 1, 1)


def test_a_leak_across_a_series_capacitor_keeps_both_states():
    """R2 from the middle node to ground: two time constants, truly second order."""
    text = ".domain electrical\nV1 1 0 1\nR1 1 a 1\nC1 a b 1\nC2 b 0 2\nR2 b 0 3"
    net = parse_netlist(text)
    values = _random_values("r1 r2 c1 c2", 3)
    generic = parse_netlist(".domain electrical\nV1 1 0 1\n"
                            f"R1 1 a {values['r1']}\nC1 a b {values['c1']}\n"
                            f"C2 b 0 {values['c2']}\nR2 b 0 {values['r2']}")
    for one in (net, generic):
        assert _ranks(numeric_state_space(one, outputs=["v(b)", "v(a)"])) == (2, 2, 2)


def test_undriven_free_body_keeps_its_states_for_initial_conditions():
    """Two masses and a spring that no source reaches: momentum is conserved but an
    initial condition can set it, so those states stay."""
    net = parse_netlist("F1 a 0 1\nD1 a 0 1\nM1 b 1\nM2 c 2\nK1 b c 1")
    ss = numeric_state_space(net, outputs=["v(b)"])
    assert set(ss.states) == {"v(b)", "v(c)", "f(K1)"}


# ---------------------------------------------------------------------------
# loops of springs through massless nodes
# ---------------------------------------------------------------------------


def test_springs_in_a_star_behind_a_velocity_source_are_one_stretch():
    """Centre h, arms to the source node d and to p and q, each on a spring to ground:
    k_eq = k1 in series with ((k2 + k4 in series) parallel (k3 + k5 in series))."""
    k1, k2, k3, k4, k5 = sp.symbols("k1:6")
    net = parse_netlist(".param k1=1 k2=2 k3=3 k4=4 k5=5\nV1 d 0 1\nK1 d h k1\nK2 h p k2\n"
                        "K3 h q k3\nK4 p 0 k4\nK5 q 0 k5")
    ss = state_space(net, outputs=["f(V1)", "f(K4)"])
    assert ss.order == 1
    arm_p, arm_q = k2 * k4 / (k2 + k4), k3 * k5 / (k3 + k5)
    keq = 1 / (1 / k1 + 1 / (arm_p + arm_q))
    _same(ss.transfer_function("V1", "f(V1)"), keq / s)  # the force the source applies
    _same(ss.transfer_function("V1", "f(K4)"), keq * arm_p / (arm_p + arm_q) / s)
    assert _ranks(numeric_state_space(net, outputs=["f(V1)"])) == (1, 1, 1)


def _condensed_stiffness(springs: list[tuple[str, str, sp.Expr]], port: str) -> sp.Expr:
    """Static condensation: unit displacement at ``port``, ground fixed, every other
    node massless (force balance); the force needed at ``port``."""
    nodes = sorted({n for a, b, _ in springs for n in (a, b)} - {"0", port})
    x = {n: sp.Symbol(f"x_{n}") for n in nodes}
    x[port], x["0"] = sp.Integer(1), sp.Integer(0)
    balance = [sum(k * (x[n] - x[b if a == n else a]) for a, b, k in springs if n in (a, b))
               for n in nodes]
    sol = sp.solve(balance, [x[n] for n in nodes], dict=True)[0]
    force = sum(k * (x[port] - x[b if a == port else a]) for a, b, k in springs
                if port in (a, b))
    return sp.cancel(force.subs(sol))


def test_spring_bridge_under_a_mass_is_one_equivalent_spring():
    """A Wheatstone bridge of springs from the mass to the frame (massless b, c): the
    mass and one equivalent spring, x(a)/F = 1/(m s^2 + k_eq)."""
    k = sp.symbols("k1:6")
    m = sp.Symbol("m")
    springs = [("a", "b", k[0]), ("b", "0", k[1]), ("a", "c", k[2]), ("c", "0", k[3]),
               ("b", "c", k[4])]
    text = ".param m=1 k1=1 k2=2 k3=3 k4=4 k5=5\nM1 a m\nF1 a 0 1\n" + "\n".join(
        f"K{i + 1} {a} {b} k{i + 1}" for i, (a, b, _) in enumerate(springs))
    net = parse_netlist(text)
    ss = state_space(net, outputs=["x(a)", "f(K5)"])
    assert ss.order == 2
    keq = _condensed_stiffness(springs, "a")
    _same(ss.transfer_function("F1", "x(a)"), 1 / (m * s**2 + keq))
    values = {"m": 1.3, **_random_values("k1 k2 k3 k4 k5", 5)}
    assert _ranks(numeric_state_space(net, outputs=["x(a)"], values=values)) == (2, 2, 2)


def test_spring_network_behind_a_force_source_has_no_state():
    """F on a massless node held by springs only: every force and stretch follows the
    force at once, x(a) = F / k_eq with no dynamics."""
    k1, k2, k3, k4 = sp.symbols("k1:5")
    springs = [("a", "0", k1), ("a", "b", k2), ("b", "0", k3), ("b", "0", k4)]
    net = parse_netlist(".param k1=1 k2=2 k3=3 k4=4\nF1 a 0 1\nK1 a 0 k1\nK2 a b k2\n"
                        "K3 b 0 k3\nK4 b 0 k4")
    ss = state_space(net, outputs=["x(a)", "f(K3)"])
    assert ss.order == 0
    _same(ss.transfer_function("F1", "x(a)"), 1 / _condensed_stiffness(springs, "a"))
    share = 1 / (1 / k2 + 1 / (k3 + k4)) / (k1 + 1 / (1 / k2 + 1 / (k3 + k4)))
    _same(ss.transfer_function("F1", "f(K3)"), share * k3 / (k3 + k4))


def test_spring_loop_at_massless_nodes_behind_a_force_on_a_mass_chain():
    """The issue's shape behind a mass: M at d, the four springs to massless a, c:
    x(d)/F = 1/(m s^2 + k_eq) with k_eq from the condensation."""
    m = sp.Symbol("m")
    k = sp.symbols("k1:5")
    springs = [("d", "a", k[0]), ("a", "0", k[1]), ("c", "a", k[2]), ("c", "0", k[3])]
    net = parse_netlist(".param m=2 k1=1 k2=2 k3=3 k4=4\nM1 d m\nF1 d 0 1\nK1 d a k1\n"
                        "K2 a 0 k2\nK3 c a k3\nK4 c 0 k4")
    ss = state_space(net, outputs=["x(d)", "v(d)"])
    assert ss.order == 2
    _same(ss.transfer_function("F1", "x(d)"), 1 / (m * s**2 + _condensed_stiffness(springs, "d")))
    num = numeric_state_space(net, outputs=["x(d)", "v(d)"])
    assert num.states == ss.states
    assert _ranks(num) == (2, 2, 2)


@pytest.mark.parametrize("text, order", [
    # dashpots at the massless nodes: two relaxation times, nothing to remove
    ("V1 d 0 1\nK1 d a k1\nD1 a 0 c1\nK2 a b k2\nD2 b 0 c2", 2),
    # the issue's spring network with a dashpot across K3: the loop is no longer springs only
    ("V1 d 0 1\nK4 d a k1\nK1 a 0 k2\nK5 c a k3\nD5 c a c1\nK3 c 0 k4", 2),
    # a Maxwell arm and a Kelvin arm behind a force on a mass
    ("M1 d m\nF1 d 0 1\nK1 d a k1\nD1 a 0 c1\nK2 d b k2\nD2 d b c2\nK3 b 0 k3", 4),
])
def test_minimal_dashpot_spring_networks_are_not_reduced(text, order):
    net = parse_netlist(text)
    used = {str(p) for p in net.free_symbols}
    values = {k: v for k, v in {"m": 1.1, **_random_values("k1 k2 k3 k4 c1 c2", 11)}.items()
              if k in used}
    outs = [f"v({n})" for n in net.nodes if n != "0"]
    outs += [f"f({e.name})" for e in net.elements if not e.kind.is_source]
    ss = numeric_state_space(net, outputs=outs, values=values)
    assert _ranks(ss) == (order, order, order)
    assert state_space(net, outputs=outs).order == order


def test_issue_spring_network_simulates_as_its_equivalent_spring():
    """V1 at constant 1 m/s into the issue's network: f(V1) = k_eq t, k_eq = 3/5."""
    net = parse_netlist("V1 d 0 1\nK4 d a 1\nK1 a 0 1\nK5 c a 1\nK3 c 0 1")
    t = np.array([0.0, 0.5, 2.0])
    r = simulate(net, outputs=["f(V1)", "f(K3)", "x(d)"], t=t)
    assert np.allclose(r["f(V1)"], 0.6 * t, rtol=1e-13, atol=1e-15)
    assert np.allclose(r["x(d)"], t, rtol=1e-13, atol=1e-15)
    # K1 and K5 + K3 share the 0.6 t stretching K4: K5-K3 in series (1/2) takes 1/3 of it
    assert np.allclose(r["f(K3)"], 0.2 * t, rtol=1e-13, atol=1e-15)


def test_steps_say_why_a_free_store_is_not_a_state():
    """ss --steps calls both series capacitors free stores; it must then say which is kept."""
    from ve_circuits.analysis.steps import derive

    net = parse_netlist(".domain electrical\nV1 1 0 1\nR1 1 a 1\nC1 a b 1\nC2 b 0 2")
    text = derive(net).text()
    # from rest the floating node b holds no charge: C1 v1 = C2 v2, so v2 = v1 / 2
    assert "v(C1) is kept; v(C2) = (1/2)*v(C1)" in text
    assert "states: v(C1) (order 1)" in text


def test_a_spring_beside_a_tree_spring_in_a_forced_cut_set_is_not_a_state():
    # F drives node a; K1 and K4 both hold a to the frame; D1 and K3 carry the rest to the
    # mass.  {K1, K4, K3, F1} is a cut set of springs and a force source: one of the
    # springs is a tree branch, and K4 beside it has its stretch at every instant.  The
    # order is 2 (the mass and one spring force), not 3 (found by hypothesis: the third
    # state was an uncontrollable mode).
    text = (".param m=1 c=1 k1=1 k4=1 k3=1\nF1 a 0 1\nK1 a 0 k1\nK4 a 0 k4\n"
            "D1 a b c\nK3 b n m0\nM1 n m\n").replace("m0", "k3")
    ss = state_space(parse_netlist(text), outputs=["v(n)"])
    assert ss.order == 2
    # by hand: F = (k1+k4) x_a + f3, f3 = c s (x_a - x_b), x_b = x_n + f3/k3, m s^2 x_n = f3
    m, c, k1, k4, k3 = sp.symbols("m c k1 k4 k3", positive=True)
    xa, xb, xn, f3 = sp.symbols("xa xb xn f3")
    sol = sp.solve([sp.Eq(1, (k1 + k4) * xa + f3), sp.Eq(f3, c * s * (xa - xb)),
                    sp.Eq(xb, xn + f3 / k3), sp.Eq(m * s**2 * xn, f3)], [xa, xb, xn, f3],
                   dict=True)[0]
    by_hand = sp.cancel(s * sol[xn])  # v = s x
    got = ss.transfer_function("F1", "v(n)")
    names = {str(p): p for p in got.free_symbols}
    by_hand = by_hand.subs({v: names.get(str(v), v) for v in by_hand.free_symbols})
    assert sp.cancel(got - by_hand) == 0
