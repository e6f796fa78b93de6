"""The direct (vectorised) assembly of grounded-mass networks against the general one.

A network with a mass on every node and only springs, dashpots and force sources has
its matrices built straight from the elements (``_direct_state_space``, one COO build).
The references are independent of it: the dense normal-tree assembly
(:func:`numeric_state_space`, its own code path) on random networks, and a small ladder's
matrices written out by hand here.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sps
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.sparse_assembly import _direct_state_space, sparse_state_space
from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.errors import AnalysisError, TopologyError
from ve_circuits.netlist.parser import parse_netlist, parse_plain


@st.composite
def grounded_networks(draw):
    """A mass on each of 1-7 nodes; springs as a tree from the frame (each node to an
    earlier node or the frame), dashpots and force sources anywhere; outputs of every
    kind the direct path writes."""
    n = draw(st.integers(1, 7))
    nodes = [f"n{i}" for i in range(1, n + 1)]
    value = st.sampled_from(["1", "2.5", "3", "0.125", "7k", "4m"])
    order = draw(st.permutations(range(n)))  # elements in any order in the file
    lines = [f"M{i} {nodes[i]} {draw(value)}" for i in order]
    for i in range(n):
        parent = draw(st.sampled_from(["0", *nodes[:i]]))
        a, b = (nodes[i], parent) if draw(st.booleans()) else (parent, nodes[i])
        lines.append(f"K{i + 1} {a} {b} {draw(value)}")
    for j in range(draw(st.integers(0, 5))):
        a = draw(st.sampled_from(nodes))
        b = draw(st.sampled_from([x for x in [*nodes, "0"] if x != a]))
        lines.append(f"D{j + 1} {a} {b} {draw(value)}")
    for j in range(draw(st.integers(1, 3))):
        a = draw(st.sampled_from(nodes))
        b = draw(st.sampled_from([x for x in [*nodes, "0"] if x != a]))
        lines.append(f"F{j + 1} {a} {b} {draw(value)}")
    lines = draw(st.permutations(lines))
    outputs = [f"{q}({node})" for node in nodes for q in "xva"]
    if n > 1:
        outputs += [f"x({nodes[-1]},{nodes[0]})", f"a({nodes[0]},{nodes[-1]})"]
    outputs += [f"f({line.split()[0]})" for line in lines if line[0] in "KD"]
    return "\n".join(lines), outputs


def _equal(direct, general) -> None:
    assert (direct.states, direct.inputs, direct.outputs, direct.state_definitions) == (
        general.states, general.inputs, general.outputs, general.state_definitions)
    for got, want in ((direct.A, general.A), (direct.B, general.B), (direct.C, general.C)):
        assert sps.issparse(got)
        want = want.toarray() if sps.issparse(want) else want
        assert got.shape == want.shape
        np.testing.assert_allclose(got.toarray(), want, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(direct.D, general.D, rtol=1e-14, atol=1e-300)
    assert direct.D_derivatives == () and direct.input_shift == ()
    assert len(general.D_derivatives) == len(general.input_shift) == 0


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grounded_networks())
def test_direct_assembly_equals_the_normal_tree_one(case):
    text, outputs = case
    net = parse_plain(text)
    assert net is not None
    direct = _direct_state_space(net, outputs)
    assert direct is not None  # a tree of springs and a mass on every node: always direct
    _equal(direct, numeric_state_space(net, outputs=outputs))
    _equal(sparse_state_space(net, outputs=outputs), numeric_state_space(net, outputs=outputs))


def test_a_small_ladder_by_hand():
    # n1 -K1- n2 -K2- frame, masses 2 and 4, dashpot 0.5 from n1 to the frame and 3 across K1,
    # force F1 on n1 (its node b the frame); states v1, v2, f1 = 5 (x1 - x2), f2 = 7 x2
    text = "F1 n1 0 1\nM1 n1 2\nM2 n2 4\nK1 n1 n2 5\nK2 n2 0 7\nD1 n1 0 0.5\nD2 n2 n1 3"
    ss = _direct_state_space(parse_plain(text), ["x(n1)", "v(n2)", "a(n1)", "f(D2)"])
    assert ss.states == ("v(n1)", "v(n2)", "f(K1)", "f(K2)")
    A = np.array([[-(0.5 + 3) / 2, 3 / 2, -1 / 2, 0],  # 2 v1' = -0.5 v1 - 3 (v1 - v2) - f1 + u
                  [3 / 4, -3 / 4, 1 / 4, -1 / 4],  # 4 v2' = -3 (v2 - v1) + f1 - f2
                  [5, -5, 0, 0],
                  [0, 7, 0, 0]])
    B = np.array([[1 / 2], [0], [0], [0]])
    C = np.array([[0, 0, 1 / 5, 1 / 7], [0, 1, 0, 0], A[0], [-3, 3, 0, 0]])
    D = np.array([[0], [0], [1 / 2], [0]])
    for got, want in ((ss.A, A), (ss.B, B), (ss.C, C)):
        np.testing.assert_allclose(got.toarray(), want, rtol=1e-15, atol=0)
    np.testing.assert_allclose(ss.D, D, rtol=1e-15, atol=0)


@pytest.mark.parametrize("text, outputs", [
    ("M1 a 1\nM2 b 1\nK1 a b 1\nK2 a b 2\nK3 b 0 1\nF1 a 0 1", ["v(a)"]),  # a spring loop
    ("M1 a 1\nK1 a 0 1\nF1 a 0 1\nM2 b 1\nM3 c 1\nK2 b c 1\nK3 b c 2\nD1 b 0 1",
     ["v(a)"]),  # ... undriven, off the frame
    ("M1 a 1\nM2 b 1\nK1 a b 1\nD1 a 0 0\nK3 b 0 1\nF1 a 0 1", ["v(a)"]),  # a zero dashpot
    ("M1 a 1\nK1 a b 1\nK2 b 0 1\nF1 a 0 1", ["v(a)"]),  # a node without a mass
    ("M1 a 1\nM2 a 2\nK1 a 0 1\nF1 a 0 1", ["v(a)"]),  # two masses on a node
    ("M1 a 1\nM2 b 1\nD1 a b 1\nK1 b 0 1\nF1 a 0 1", ["x(a)"]),  # no spring path: integrator
    ("M1 a 1\nK1 a 0 1\nF1 a 0 1", ["f(M1)"]),  # an output it does not write
    ("M1 a 1\nM2 b 1\nK1 a b 1\nF1 a b 1", ["v(a)"]),  # free masses: momentum conserved
])
def test_other_networks_go_to_the_general_path_with_the_same_result(text, outputs):
    net = parse_plain(text) or parse_netlist(text).numeric()
    assert _direct_state_space(net, outputs) is None
    general = numeric_state_space(net, outputs=outputs)
    sparse = sparse_state_space(net, outputs=outputs)
    assert sparse.states == general.states
    np.testing.assert_allclose(sparse.A.toarray(), general.A, rtol=1e-14, atol=1e-300)


def test_bad_outputs_are_refused_as_the_general_path_refuses_them():
    net = parse_plain("M1 a 1\nM2 b 1\nK1 a b 1\nK2 b 0 1\nF1 a 0 1\nM3 c 1")
    with pytest.raises(AnalysisError, match="no node 'zz'"):
        sparse_state_space(net, outputs=["x(zz)"])
    with pytest.raises(TopologyError, match="dangling"):
        sparse_state_space(net, outputs=["v(c)"])


@st.composite
def mass_on_every_node(draw):
    """A mass on each of 1-6 nodes and springs, dashpots and force sources anywhere: loops
    of springs, floating parts and undriven parts included (direct or general path)."""
    n = draw(st.integers(1, 6))
    nodes = [f"n{i}" for i in range(1, n + 1)]
    lines = [f"M{i} {node} {draw(st.integers(1, 9))}" for i, node in enumerate(nodes, 1)]
    for j in range(draw(st.integers(0, 9))):
        a = draw(st.sampled_from(nodes))
        b = draw(st.sampled_from([x for x in [*nodes, "0"] if x != a]))
        lines.append(f"{draw(st.sampled_from('KKDF'))}{j} {a} {b} {draw(st.integers(1, 9))}")
    if not any(line[0] == "F" for line in lines):
        lines.append(f"F99 {nodes[0]} 0 1")
    touched = [x for line in lines for x in line.split()[1:3]]
    outputs = [f"{q}({node})" for node in nodes for q in "xva" if touched.count(node) > 1]
    outputs += [f"f({line.split()[0]})" for line in lines if line[0] in "KD"]
    return "\n".join(draw(st.permutations(lines))), outputs


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mass_on_every_node())
def test_sparse_assembly_of_a_mass_on_every_node_equals_the_dense_one(case):
    text, outputs = case
    net = parse_plain(text)
    try:
        general = numeric_state_space(net, outputs=outputs)
    except (AnalysisError, TopologyError) as err:  # a network or output it cannot give
        with pytest.raises(type(err)):
            sparse_state_space(net, outputs=outputs)
        return
    sparse = sparse_state_space(net, outputs=outputs)
    assert (sparse.states, sparse.inputs, sparse.outputs, sparse.state_definitions) == (
        general.states, general.inputs, general.outputs, general.state_definitions)
    for got, want in ((sparse.A, general.A), (sparse.B, general.B), (sparse.C, general.C)):
        np.testing.assert_allclose(got.toarray(), want, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(sparse.D, general.D, rtol=1e-14, atol=1e-14)



def test_every_node_s_velocity_is_a_sparse_output_matrix():
    # the default outputs (every node's velocity): C holds one entry a row, built sparse
    n = 200
    lines = ["F1 n1 0 1", *(f"M{i} n{i} 1" for i in range(1, n + 1)),
             *(f"K{i} n{i} n{i + 1} 3" for i in range(1, n)), f"K{n} n{n} 0 3"]
    net = parse_plain("\n".join(lines))
    ss = sparse_state_space(net)
    assert ss.outputs == tuple(f"v(n{i})" for i in range(1, n + 1))
    assert sps.issparse(ss.C) and ss.C.nnz == n
    assert np.array_equal(ss.C.toarray(), np.eye(n, 2 * n))
