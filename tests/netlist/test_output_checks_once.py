"""The facts every output check reads (dangling nodes, node domains, the node set) are the
netlist's, computed once: the same answers as counting by hand, for every output of a
network, on the network as it is asked (a 2,000-mass ladder's default outputs took 23 s
when each output re-counted the whole network)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.errors import AnalysisError, TopologyError
from ve_circuits.netlist.outputs import parse_output
from ve_circuits.netlist.parser import parse_netlist


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 12), st.sets(st.integers(1, 12)))
def test_every_node_output_is_checked_as_by_hand(n, loose):
    # a chain of n masses; a spring from each node in `loose` to a node of its own, "t<i>",
    # which only that spring touches: t<i> is dangling, everything else is not
    loose = sorted(i for i in loose if i <= n)
    lines = [f"M{i} n{i} 1" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} 2" for i in range(1, n)] + ["F1 n1 0 1"]
    lines += [f"KT{i} n{i} t{i} 3" for i in loose]
    net = parse_netlist("\n".join(lines))
    assert {node: e.name for node, e in net.dangling.items()} == {f"t{i}": f"KT{i}"
                                                                  for i in loose}
    for i in range(1, n + 1):
        assert parse_output(f"v(n{i})", net).a == f"n{i}"
    for i in loose:
        with pytest.raises(TopologyError, match=f"only KT{i} touches it") as err:
            parse_output(f"x(t{i})", net)
        assert err.value.line == n + (n - 1) + 1 + loose.index(i) + 1  # its own line
        assert parse_output(f"x(t{i})", net, allow_dangling=True).a == f"t{i}"
    with pytest.raises(AnalysisError, match="no node 'nowhere'"):
        parse_output("v(nowhere)", net)


def test_a_mechanical_output_at_a_hydraulic_node_is_refused():
    net = parse_netlist("M1 top 1\nK1 top 0 4\nHA1 top 0 h 0 0.01\nHR1 h 0 1e9\nF1 top 0 1")
    assert {n: d.value for n, d in net.domains.items()} == {"top": "mechanical",
                                                           "h": "hydraulic"}
    with pytest.raises(AnalysisError, match="node 'h' is a hydraulic node"):
        parse_output("v(h)", net)
    assert parse_output("p(h)", net).a == "h"
