"""Connected components on numpy alone, against two independent programs: networkx's
breadth-first search and scipy.sparse.csgraph's C implementation."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ve_circuits.numerics.graphs import component_labels, components


def _networkx_sets(n: int, a, b) -> list[list[int]]:
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(zip(a.tolist(), b.tolist(), strict=True))
    return sorted(sorted(c) for c in nx.connected_components(g))


@st.composite
def graphs(draw):
    n = draw(st.integers(0, 60))
    if n == 0:
        return 0, np.zeros(0, int), np.zeros(0, int)
    m = draw(st.integers(0, 3 * n))
    a = np.array(draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m)), dtype=int)
    b = np.array(draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m)), dtype=int)
    return n, a, b


@settings(max_examples=300, deadline=None)
@given(graphs())
def test_components_are_networkx_s(graph):
    n, a, b = graph
    got = components(n, a, b)
    assert [c.tolist() for c in got] == _networkx_sets(n, a, b)  # sets in first-node order


@settings(max_examples=200, deadline=None)
@given(graphs())
def test_labels_are_the_least_node_and_split_as_scipy_does(graph):
    n, a, b = graph
    labels = component_labels(n, a, b)
    if not n:
        assert labels.size == 0
        return
    count, theirs = connected_components(coo_matrix((np.ones(a.size), (a, b)), shape=(n, n)),
                                         directed=False)
    assert np.unique(labels).size == count
    for lab in np.unique(labels):  # the same partition, each labelled by its least node
        members = np.flatnonzero(labels == lab)
        assert members.min() == lab
        assert np.unique(theirs[members]).size == 1
        assert np.count_nonzero(theirs == theirs[members[0]]) == members.size


def test_a_long_path_in_scrambled_order_is_one_component():
    """5,000 nodes on one path numbered at random: the worst case for label passing
    (the hooking with pointer jumps settles it in a few rounds)."""
    rng = np.random.default_rng(7)
    perm = rng.permutation(5000)
    a, b = perm[:-1], perm[1:]
    got = components(5000, b[::-1], a[::-1])
    assert len(got) == 1 and got[0].tolist() == list(range(5000))


def test_edge_cases():
    assert components(0, np.zeros(0, int), np.zeros(0, int)) == []
    none = components(3, np.zeros(0, int), np.zeros(0, int))
    assert [c.tolist() for c in none] == [[0], [1], [2]]
    loops = components(3, np.array([1, 1, 2]), np.array([1, 1, 0]))  # self-loops, repeats
    assert [c.tolist() for c in loops] == [[0, 2], [1]]
