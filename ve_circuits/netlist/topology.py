"""Network topology: the checks made before any algebra, and the normal tree.

The network is a multigraph whose edges are elements (a mass is an edge from its
node to the frame).  The checks find what would make the motion undetermined or
over-determined and name the elements and their lines.  A network that passes is
checked with a union-find alone; networkx is imported only to name the elements
of a failure (and by :func:`graph_of`), so a numeric run does not load it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from itertools import pairwise

from ve_circuits._lazy import lazy_module
from ve_circuits.errors import TopologyError
from ve_circuits.netlist.elements import Role
from ve_circuits.netlist.parser import FRAME, Element, Netlist

__all__ = ["NormalTree", "UnionFind", "check_network", "dangling_nodes", "graph_of",
           "normal_tree", "winding_key", "windings"]

nx = lazy_module("networkx")

# Normal-tree priority: sources of the across variable first, through sources never.
_TREE_PRIORITY = {Role.A_SOURCE: 0, Role.A_STORE: 1, Role.DISSIPATOR: 2, Role.T_STORE: 3,
                  Role.T_SOURCE: 4}
# A plunger (gyrator) is never a tree branch: each of its two node pairs ("windings")
# is a link whose through variable the other pair's across variable sets.


class UnionFind:
    """Disjoint sets of hashable items (networkx's ``UnionFind`` without networkx).

    ``forest[x]`` is the representative of ``x``'s set (a new item is a set of its
    own); ``union(a, b)`` joins two sets; ``to_sets()`` lists them.

    >>> forest = UnionFind(["a", "b", "c"])
    >>> forest.union("a", "b")
    >>> forest["a"] == forest["b"], forest["a"] == forest["c"]
    (True, False)
    >>> sorted(sorted(s) for s in forest.to_sets())
    [['a', 'b'], ['c']]
    """

    def __init__(self, items: Iterable[object] = ()) -> None:
        self.parent: dict[object, object] = {x: x for x in items}

    def __getitem__(self, item: object) -> object:
        parent = self.parent
        root = parent.setdefault(item, item)
        while parent[root] != root:
            root = parent[root]
        while parent[item] != root:  # path compression
            parent[item], item = root, parent[item]
        return root

    def union(self, a: object, b: object) -> None:
        """Join the sets of ``a`` and ``b``."""
        ra, rb = self[a], self[b]
        if ra != rb:
            self.parent[rb] = ra

    def to_sets(self) -> list[set[object]]:
        """The sets, each once."""
        groups: dict[object, set[object]] = {}
        for item in self.parent:
            groups.setdefault(self[item], set()).add(item)
        return list(groups.values())


def winding_key(name: str, port: int) -> str:
    """The link key of a plunger's winding: ``"HA1/0"`` mechanical, ``"HA1/1"`` hydraulic.

    >>> winding_key("HA1", 1)
    'HA1/1'
    """
    return f"{name}/{port}"


def windings(element: Element) -> tuple[tuple[str, str], tuple[str, str]]:
    """A plunger's mechanical and hydraulic node pairs.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 1\\nHA1 top 0 h 0 0.01\\nHR1 h 0 1e9")
    >>> windings(net.element("HA1"))
    (('top', '0'), ('h', '0'))
    """
    return (element.nodes[0], element.nodes[1]), (element.nodes[2], element.nodes[3])


def graph_of(netlist: Netlist, roles: Iterable[Role] | None = None) -> nx.MultiGraph:
    """The netlist as a multigraph (nodes: node names; edges keyed by element name)."""
    wanted = set(roles) if roles is not None else None
    graph = nx.MultiGraph()
    graph.add_nodes_from(netlist.nodes)
    edges = []  # added at once: add_edge one by one costs more than the rest of the work
    for element in netlist.elements:
        if wanted is not None and element.role not in wanted:
            continue
        if element.role is Role.GYRATOR:
            for port, (a, b) in enumerate(windings(element)):
                edges.append((a, b, winding_key(element.name, port), {"element": element}))
        else:
            edges.append((element.a, element.b, element.name, {"element": element}))
    graph.add_edges_from(edges)
    return graph


def _describe(elements: Iterable[Element]) -> str:
    return ", ".join(f"{e.name} (line {e.location.line})" for e in elements)


def _first(elements: list[Element]) -> Element:
    return min(elements, key=lambda e: (e.location.source, e.location.line))


def _error(elements: list[Element], message: str, expected: str) -> TopologyError:
    where = _first(elements).location
    return TopologyError(message, source=where.source, line=where.line, text=where.text,
                         expected=expected)


def dangling_nodes(netlist: Netlist) -> dict[str, Element]:
    """Nodes (other than the frame) touched by exactly one element, with that element
    (:attr:`Netlist.dangling`, computed once per netlist)."""
    return dict(netlist.dangling)


def check_network(netlist: Netlist) -> tuple[str, ...]:
    """Raise :class:`TopologyError` for a network whose motion is not determined.

    Returns the warnings (dangling nodes), each naming the element and line.

    Errors: a mass with a second node other than the frame (the parser
    refuses it too; this guards elements built in Python); a part with no
    path to the frame (or to a mass: masses always reach the frame); a loop
    made only of velocity/displacement (or voltage) sources; a cut set made
    only of force (or current) sources.

    Raises
    ------
    TopologyError
        The network cannot determine its motion (a floating part, a loop of
        motion sources, a cut set of force sources ...), at the elements' lines.
    """
    for element in netlist.elements:
        if (element.kind.grounded and element.kind.domain.value == "mechanical"
                and len(element.nodes) > 1 and element.nodes[1] != FRAME):
            raise _error([element],
                         f"mass {element.name} has second node {element.nodes[1]!r}: a mass is "
                         "always referenced to the inertial frame",
                         f"'{element.name} NODE VALUE' or '{element.name} NODE 0 VALUE'")
    if _passes(netlist):
        return _dangling_warnings(netlist)
    full = graph_of(netlist)
    for component in nx.connected_components(full):
        if FRAME not in component:
            elements = [d["element"] for _, _, d in full.subgraph(component).edges(data=True)]
            raise _error(
                elements,
                f"nodes {', '.join(sorted(component))} have no path to the frame or to a mass, "
                f"so their motion is undetermined: {_describe(elements)}",
                "every part connected to node 0 (the frame), e.g. through a mass, spring or "
                "dashpot",
            )
    sources = graph_of(netlist, [Role.A_SOURCE])
    forest = nx.utils.UnionFind()
    for a, b, data in sources.edges(data=True):
        if forest[a] == forest[b]:
            loop_graph = nx.MultiGraph(sources)
            loop_graph.remove_edge(a, b, key=data["element"].name)
            path = nx.shortest_path(loop_graph, a, b)
            members = [data["element"]]
            for p, q in pairwise(path):
                members.append(next(iter(loop_graph.get_edge_data(p, q).values()))["element"])
            kind = {"mechanical": "velocity/displacement", "electrical": "voltage",
                    "hydraulic": "pressure"}[netlist.domain.value]
            raise _error(
                members,
                f"loop made only of {kind} sources (over-determined): {_describe(members)}",
                "no closed loop of sources: put a spring or dashpot in the loop",
            )
        forest.union(a, b)
    without = graph_of(netlist, [r for r in Role if r not in (Role.T_SOURCE, Role.GYRATOR)])
    for component in nx.connected_components(without):
        if FRAME in component:
            continue
        cut = [e for e in netlist.elements if _crosses(e, component)]
        kind = {"mechanical": "force", "electrical": "current",
                "hydraulic": "flow"}[netlist.domain.value]
        if any(e.role is Role.GYRATOR for e in cut):
            raise _error(
                cut,
                f"cut set made only of sources and plunger sides: node(s) "
                f"{', '.join(sorted(component))} reach node 0 only through {_describe(cut)}; a "
                "plunger sets the flow (force) on one side from the other side's velocity "
                "(pressure), so nothing sets their own pressure (velocity)",
                "at those nodes a path of their own domain to node 0: a hydraulic resistance, "
                "compliance or pressure source (or a mass, spring or dashpot)")
        raise _error(
            cut,
            f"cut set made only of {kind} sources (the {kind} has nowhere to go): "
            f"{_describe(cut)} separate node(s) {', '.join(sorted(component))} from the frame",
            "a mass, spring or dashpot at the nodes the source drives",
        )
    return _dangling_warnings(netlist)  # pragma: no cover (_passes said it fails)


def _dangling_warnings(netlist: Netlist) -> tuple[str, ...]:
    return tuple(f"{element.location}: warning: node {node!r} is connected only to "
                 f"{element.name}" for node, element in dangling_nodes(netlist).items())


def _edges(netlist: Netlist, roles: Iterable[Role] | None = None) -> list[tuple[str, str]]:
    """The node pairs of :func:`graph_of`'s edges, without building the graph."""
    wanted = set(roles) if roles is not None else None
    pairs: list[tuple[str, str]] = []
    for element in netlist.elements:
        if wanted is not None and element.role not in wanted:
            continue
        pairs.extend(windings(element) if element.role is Role.GYRATOR
                     else [(element.a, element.b)])
    return pairs


def _passes(netlist: Netlist) -> bool:
    """Whether :func:`check_network`'s three checks all pass (union-find only).

    Every component of the whole graph holds the frame; no edge of the across
    sources closes a loop; every component without the through sources and
    plungers holds the frame.  A failure is then named by the networkx code.
    """
    def all_reach_frame(pairs: list[tuple[str, str]]) -> bool:
        forest = UnionFind(netlist.nodes)
        for a, b in pairs:
            forest.union(a, b)
        frame = forest[FRAME]
        return all(forest[node] == frame for node in netlist.nodes)

    if not all_reach_frame(_edges(netlist)):
        return False
    forest = UnionFind()
    for a, b in _edges(netlist, [Role.A_SOURCE]):
        if forest[a] == forest[b]:
            return False
        forest.union(a, b)
    return all_reach_frame(_edges(netlist, [r for r in Role
                                            if r not in (Role.T_SOURCE, Role.GYRATOR)]))


def _crosses(element: Element, component: set[str]) -> bool:
    """A through source or plunger winding with one end in ``component``."""
    if element.role is Role.GYRATOR:
        return any((a in component) != (b in component) for a, b in windings(element))
    return element.role is Role.T_SOURCE and (element.a in component) != (element.b in component)


@dataclass(frozen=True)
class NormalTree:
    """A normal tree: tree branches and links, and each link's fundamental loop.

    ``loops[link][branch]`` is +1/-1 when the tree ``branch`` lies on the link's
    fundamental loop with that orientation: across(link) = sum(sign * across(branch)).
    ``potentials[node]`` gives a node's across variable the same way.
    ``windings[winding_key(name, port)]`` is the loop of a plunger's node pair
    (plungers are neither tree branches nor ``links``).
    """

    tree: tuple[Element, ...]
    links: tuple[Element, ...]
    loops: dict[str, dict[str, int]]
    potentials: dict[str, dict[str, int]]
    windings: dict[str, dict[str, int]] = field(default_factory=dict)


def normal_tree(netlist: Netlist) -> NormalTree:
    """Choose a normal tree (sources, then masses, dashpots, springs) of a checked network."""
    order = sorted((e for e in netlist.elements if e.role is not Role.GYRATOR),
                   key=lambda e: _TREE_PRIORITY[e.role])
    forest = UnionFind(netlist.nodes)
    tree: list[Element] = []
    links: list[Element] = []
    for element in order:
        if forest[element.a] != forest[element.b]:
            forest.union(element.a, element.b)
            tree.append(element)
        else:
            links.append(element)
    # Node potentials from the frame along tree branches (across = phi(a) - phi(b)).
    adjacency: dict[str, list[tuple[str, Element]]] = {}
    for element in tree:
        adjacency.setdefault(element.a, []).append((element.b, element))
        adjacency.setdefault(element.b, []).append((element.a, element))
    potentials: dict[str, dict[str, int]] = {FRAME: {}}
    stack = [FRAME]
    while stack:
        here = stack.pop()
        for there, element in adjacency.get(here, []):
            if there in potentials:
                continue
            phi = dict(potentials[here])
            sign = -1 if element.a == here else 1  # phi(b) = phi(a) - v ; phi(a) = phi(b) + v
            phi[element.name] = phi.get(element.name, 0) + sign
            potentials[there] = {k: v for k, v in phi.items() if v}
            stack.append(there)
    def loop(a: str, b: str) -> dict[str, int]:
        combined = dict(potentials[a])
        for name, sign in potentials[b].items():
            combined[name] = combined.get(name, 0) - sign
        return {k: v for k, v in combined.items() if v}

    loops = {link.name: loop(link.a, link.b) for link in links}
    plungers = {winding_key(e.name, port): loop(a, b)
                for e in netlist.elements if e.role is Role.GYRATOR
                for port, (a, b) in enumerate(windings(e))}
    return NormalTree(tuple(tree), tuple(links), loops, potentials, plungers)
