"""Output names: ``x(node)``, ``v(a,b)``, ``f(K1)``, ``i(R1)``, ``q(C1)``, ``p(node)`` ...

An :class:`Output` says which quantity of which nodes or element is wanted.
In the engine's words, ``order`` counts time derivatives of the across
variable (``x`` is -1, ``v`` is 0, ``a`` is 1) or of the through variable
(``f``/``i`` is 0, ``q`` is -1).  Hydraulic outputs are ``p(node)`` (pressure,
Pa) and ``q(ELEMENT)`` (flow, m^3/s); a mechanical netlist with hydraulic
elements takes them at its hydraulic nodes and elements, and a plunger has both
``f(HA1)`` (the force on its mechanical pair) and ``q(HA1)`` (the flow it
delivers into its hydraulic node pair).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ve_circuits.errors import AnalysisError, TopologyError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import FRAME, Netlist

__all__ = ["Output", "parse_output"]

_OUTPUT_RE = re.compile(r"^\s*([A-Za-z])\s*\(\s*([^,()\s]+)\s*(?:,\s*([^,()\s]+)\s*)?\)\s*$")

# quantity letter -> (variable, order)
_QUANTITIES = {
    Domain.MECHANICAL: {"x": ("across", -1), "v": ("across", 0), "a": ("across", 1),
                        "f": ("through", 0)},
    Domain.ELECTRICAL: {"v": ("across", 0), "i": ("through", 0), "q": ("through", -1)},
    Domain.HYDRAULIC: {"p": ("across", 0), "q": ("through", 0)},
}
_UNIT = {
    Domain.MECHANICAL: {"x": "m", "v": "m/s", "a": "m/s^2", "f": "N"},
    Domain.ELECTRICAL: {"v": "V", "i": "A", "q": "C"},
    Domain.HYDRAULIC: {"p": "Pa", "q": "m^3/s"},
}
_HELP = {
    Domain.MECHANICAL: "x(node), v(node), a(node), x(n1,n2), v(n1,n2), a(n1,n2) or f(ELEMENT)",
    Domain.ELECTRICAL: "v(node), v(n1,n2), i(ELEMENT) or q(ELEMENT)",
    Domain.HYDRAULIC: "p(node), p(n1,n2) or q(ELEMENT)",
}


@dataclass(frozen=True)
class Output:
    """A requested output.

    ``variable`` is ``"across"`` (nodes ``a``, ``b``) or ``"through"`` (``element``).
    ``unit`` is the SI unit; ``port`` is 1 for the hydraulic side of a plunger
    (``q(HA1)``), else 0.
    """

    name: str
    variable: str
    order: int
    a: str = FRAME
    b: str = FRAME
    element: str = ""
    unit: str = ""
    port: int = 0


def _quantity(letter: str, netlist: Netlist) -> tuple[Domain, tuple[str, int]] | None:
    """The domain and (variable, order) of an output letter in a netlist."""
    domain = netlist.domain
    if letter in _QUANTITIES[domain]:
        return domain, _QUANTITIES[domain][letter]
    if _mixed(netlist) and letter in _QUANTITIES[Domain.HYDRAULIC]:
        return Domain.HYDRAULIC, _QUANTITIES[Domain.HYDRAULIC][letter]
    return None


def _mixed(netlist: Netlist) -> bool:
    """A mechanical netlist with hydraulic elements or a plunger."""
    return netlist.domain is Domain.MECHANICAL and any(
        e.kind.domain is Domain.HYDRAULIC or e.role is Role.GYRATOR for e in netlist.elements)


def _help(netlist: Netlist) -> str:
    if _mixed(netlist):
        return f"{_HELP[Domain.MECHANICAL]}; at hydraulic nodes {_HELP[Domain.HYDRAULIC]}"
    return _HELP[netlist.domain]


def _check_domain(text: str, netlist: Netlist, wanted: Domain, *, nodes: tuple[str, ...] = (),
                  element: str = "") -> int:
    """Refuse an output whose quantity is of another domain than its nodes/element.

    Returns the plunger port the output means (1: hydraulic side), else 0.
    """
    if netlist.domain is not Domain.MECHANICAL:
        return 0
    if element:
        kind = netlist.element(element).kind
        if kind.role is Role.GYRATOR:
            return 1 if wanted is Domain.HYDRAULIC else 0
        if kind.domain is not wanted:
            raise AnalysisError(f"output {text!r}: {element} is a {kind.domain.value} element "
                                f"(expected {_help(netlist)})")
        return 0
    domains = netlist.domains
    for node in nodes:
        have = domains.get(node, wanted)
        if node != FRAME and have is not wanted:
            raise AnalysisError(f"output {text!r}: node {node!r} is a {have.value} node "
                                f"(expected {_help(netlist)})")
    return 0


#: Most names an error lists; a rod string of thousands of segments has tens of thousands.
_LIST_LIMIT = 20


def _listing(wanted: str, names: list[str], *, what: str = "elements") -> str:
    """``elements: A, B, ...`` -- all of them, or the closest and a count when there are many.

    >>> _listing("x1", [f"k{i}" for i in range(100)] + ["x10"])
    'closest: x10, k1; 101 elements in all'
    """
    if len(names) <= _LIST_LIMIT:
        return f"{what}: {', '.join(names)}"
    import difflib

    by_case = {n.lower(): n for n in names}
    close = difflib.get_close_matches(wanted.lower(), list(by_case), n=5, cutoff=0.5)
    head = (f"closest: {', '.join(by_case[c] for c in close)}" if close else
            f"first: {', '.join(names[:_LIST_LIMIT])}")
    return f"{head}; {len(names)} {what} in all"


def parse_output(text: str, netlist: Netlist, *, allow_dangling: bool = False) -> Output:
    """Parse and validate an output name against a netlist.

    Node names are case-insensitive (``x(X1.mid)`` is node ``x1.mid``).

    Raises
    ------
    AnalysisError
        A malformed output, an unknown quantity, node or element.
    TopologyError
        An output that asks for a dangling node (one touched by a single
        element); it points at that element's line.  ``allow_dangling=True``
        skips this check, for callers that handle such nodes themselves.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 1\\nK1 top 0 4\\nF1 top 0 1")
    >>> parse_output("x(top)", net)
    Output(name='x(top)', variable='across', order=-1, a='top', b='0', element='', unit='m', port=0)
    >>> parse_output("f(k1)", net).element
    'K1'
    """
    match = _OUTPUT_RE.match(text)
    domain = netlist.domain
    if not match:
        raise AnalysisError(f"malformed output {text!r} (expected {_help(netlist)})")
    letter, first, second = match.groups()
    letter = letter.lower()
    found = _quantity(letter, netlist)
    if found is None:
        raise AnalysisError(f"unknown output quantity {letter!r} in {text!r} for a "
                            f"{domain.value} netlist (expected {_help(netlist)})")
    wanted, (variable, order) = found
    unit = _UNIT[wanted][letter]
    if variable == "through":
        if second is not None:
            raise AnalysisError(f"output {text!r}: {letter}() takes one element name "
                                f"(expected {_help(netlist)})")
        if not netlist.has_element(first):
            names = _listing(first, [e.name for e in netlist.elements])
            raise AnalysisError(f"unknown output {text!r}: no element {first!r} in "
                                f"{netlist.source} ({names})")
        element = netlist.element(first).name
        port = _check_domain(text, netlist, wanted, element=element)
        return Output(f"{letter}({element})", variable, order, element=element, unit=unit,
                      port=port)
    nodes = []
    for raw in (first, second):
        if raw is None:
            nodes.append(FRAME)
            continue
        node = FRAME if raw.lower() in ("0", "gnd") else raw.lower()
        if node not in netlist.node_set:
            known = _listing(raw, [n for n in netlist.nodes if n != FRAME], what="nodes")
            raise AnalysisError(f"unknown output {text!r}: no node {raw!r} in {netlist.source} "
                                f"({known}; 0 is the frame)")
        nodes.append(node)
    dangling = {} if allow_dangling else netlist.dangling
    for node in nodes:
        if node in dangling:
            element = dangling[node]
            where = element.location
            raise TopologyError(
                f"output {text.strip()!r} asks for node {node!r}, which is dangling: only "
                f"{element.name} touches it, so nothing else sets its motion",
                source=where.source, line=where.line, text=where.text,
                expected="an output at a node joined to two or more elements")
    _check_domain(text, netlist, wanted, nodes=tuple(nodes))
    name = f"{letter}({nodes[0]})" if second is None else f"{letter}({nodes[0]},{nodes[1]})"
    return Output(name, variable, order, a=nodes[0], b=nodes[1], unit=unit)
