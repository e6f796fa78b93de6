"""Initial conditions of a time response: ``--ic x(top)=0.1`` and friends -> the state
vector at ``t = 0`` (positions of massless nodes found from the springs, stretches,
velocities, voltages).  Moved out of :mod:`ve_circuits.timedomain.timeresponse`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ve_circuits.analysis.statespace import NumericStateSpace
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import Netlist

__all__ = ["initial_state", "refuse_open_loop"]

FloatArray = NDArray[np.float64]


def initial_state(ss: NumericStateSpace, numeric: Netlist,
             initial: Mapping[str, float] | ArrayLike | None) -> FloatArray:
    """The engine's state at ``t = 0`` from the ``.ic`` cards and ``initial`` (which wins).

    Sources are zero before ``t = 0``, so a shifted state (``x = z - P u``)
    starts at the physical value ``z(0-)``."""
    n = len(ss.states)
    if initial is not None and not isinstance(initial, Mapping):
        x0 = np.asarray(initial, dtype=float)
        if x0.shape != (n,):
            raise AnalysisError(f"initial state needs {n} values ({', '.join(ss.states)}), "
                                f"got shape {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise AnalysisError("initial values must be finite")
        return x0
    given: dict[str, tuple[float, str]] = {}
    for ic in numeric.initial:
        given[_ic_key(ic.name)] = (_ic_number(ic.value, str(ic.location)), str(ic.location))
    for key, value in (initial or {}).items():
        given[_ic_key(key)] = (_ic_number(value, f"initial {key!r}"), f"initial {key!r}")
    return _initial_states(ss, numeric, given)


def _ic_key(name: str) -> str:
    return name.replace(" ", "").lower()


def _ic_number(value: object, where: str) -> float:
    try:
        # never sympify user text (it would eval it): strings go through float()
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise AnalysisError(f"{where}: the initial value {value!r} is not a number") from None
    if not math.isfinite(number):
        raise AnalysisError(f"{where}: initial values must be finite, got {number!r}")
    return number


def _initial_states(ss: NumericStateSpace, numeric: Netlist,
                    given: Mapping[str, tuple[float, str]]) -> FloatArray:
    """Map ``x(node)``, ``v(node)``, ``f(spring)``, ``x(spring)`` and state names to states.

    Node displacements not given are 0: a spring's force is ``k (x(a) - x(b))``
    unless its force or stretch is given itself."""
    x0 = np.zeros(len(ss.states))
    plain = {s.rstrip("~").lower(): i for i, s in enumerate(ss.states)}
    springs = {e.name.lower(): e for e in numeric.elements if e.role is Role.T_STORE}
    nodes = {nd.lower() for nd in numeric.nodes}
    displacement: dict[str, float] = {}
    set_by_hand: set[int] = set()
    mech = numeric.domain is Domain.MECHANICAL
    for key, (value, where) in given.items():
        kind, _, arg = key.partition("(")
        arg = arg.rstrip(")")
        if key in plain and not (kind == "x" and arg in nodes and mech):
            x0[plain[key]] = value
            set_by_hand.add(plain[key])
            if mech and kind == "f" and arg in springs:
                refuse_open_loop(numeric, springs[arg], _springs_given(given), where, key)
        elif mech and kind == "x" and arg in springs:
            name = f"f({arg})"
            if name not in plain:
                raise _not_a_state(where, key, ss, "its stretch is fixed by other springs or a "
                                   "motion source")
            x0[plain[name]] = float(springs[arg].kind.coefficient(springs[arg].value)) * value
            set_by_hand.add(plain[name])
            refuse_open_loop(numeric, springs[arg], _springs_given(given), where, key)
        elif mech and kind == "x" and arg in nodes:
            displacement[arg] = value
        elif kind == "v" and arg in nodes and not mech:
            i, sign = _grounded_capacitor(numeric, plain, arg)
            if i is None and value == 0.0:
                continue  # at rest anyway (the decks ve_circuits writes say v(node)=0)
            if i is None:
                raise _not_a_state(where, key, ss, f"no capacitor state from node {arg} to "
                                   "ground (its voltage follows from the others)")
            x0[i] = sign * value
            set_by_hand.add(i)
        elif kind == "v" and arg in nodes:
            raise _not_a_state(where, key, ss, f"node {arg} has no mass of its own: its "
                               "velocity follows from the forces")
        else:
            raise _not_a_state(where, key, ss, "no such state, node or spring")
    if displacement:
        displacement.update(_massless_positions(numeric, displacement))
        for name, e in springs.items():
            i = plain.get(f"f({name})")
            if i is None or i in set_by_hand:
                continue
            a, b = e.a.lower(), e.b.lower()
            stretch = displacement.get(a, 0.0) - displacement.get(b, 0.0)
            x0[i] = float(e.kind.coefficient(e.value)) * stretch
        for node, value in displacement.items():
            i = plain.get(f"x({node})")
            if i is not None and i not in set_by_hand:
                x0[i] = value
    return x0


def refuse_open_loop(numeric: Netlist, spring, given: Collection[str], where: str, key: str,
                     *, displacements: bool = True) -> None:
    """Refuse a spring's stretch or force given in a loop of springs (linear or nonlinear,
    and displacement sources) in which two or more others are not given: the loop's
    remainder must go to one of them, and which one would be the engine's choice (the
    linear engine's state assembly: the netlist's order; a triangle of springs with one
    stretched started differently with its lines swapped).  ``given``: the names of the
    springs whose stretch or force is given (any case); ``displacements``: whether the
    engine takes node displacements ``x(node)=``, which fix every stretch at once (said
    in the advice).  Both engines call it (the smooth one:
    :mod:`~ve_circuits.timedomain.netsmooth`).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nM2 b 1\\nK1 a 0 1\\nK2 b a 2\\nK3 b 0 3")
    >>> try:
    ...     refuse_open_loop(net, net.element("K1"), {"K1"}, "ic", "x(k1)")
    ... except Exception as err:
    ...     print(str(err)[:80])
    ic: cannot start from x(k1): K1 is in a loop of springs (K1, K2, K3) whose other
    """
    import networkx as nx

    def is_spring(e) -> bool:
        return e.role is Role.T_STORE or (e.role is Role.SMOOTH and
                                          e.kind.noun == "nonlinear spring")

    if not is_spring(spring):
        return
    graph = nx.MultiGraph()
    for e in numeric.elements:
        if is_spring(e) or (e.role is Role.A_SOURCE and e.kind.integrated):
            graph.add_edge(e.a.lower(), e.b.lower(), name=e.name)
    a, b = spring.a.lower(), spring.b.lower()
    graph.remove_edges_from([(a, b, k) for k, d in list(graph[a][b].items())
                             if d["name"] == spring.name])
    if not nx.has_path(graph, a, b):
        return  # no loop through it
    loop = [graph[p][q][next(iter(graph[p][q]))]["name"]
            for p, q in itertools.pairwise(nx.shortest_path(graph, a, b))]
    named = {n.upper() for n in given}
    open_ = [n for n in loop if n.upper() not in named and is_spring(numeric.element(n))]
    if len(open_) >= 2:
        advice = ("give the nodes' displacements x(node)= instead, or the stretch or force "
                  "of every spring of the loop but one" if displacements else
                  "give the stretch or force of every spring of the loop but one")
        raise AnalysisError(
            f"{where}: cannot start from {key}: {spring.name} is in a loop of springs "
            f"({', '.join([spring.name, *loop])}) whose other stretches {', '.join(open_)} are "
            f"not given, so which of them takes up {spring.name}'s is the engine's choice; "
            f"{advice}")


def _springs_given(given: Mapping[str, tuple[float, str]]) -> set[str]:
    """The names whose ``x(NAME)`` or ``f(NAME)`` is among the given keys."""
    return {key[2:-1] for key in given if key[:2] in ("x(", "f(") and key.endswith(")")}


def _massless_positions(numeric: Netlist, given: Mapping[str, float]) -> dict[str, float]:
    """Positions of massless nodes held only by springs, from the given displacements.

    Such a node cannot sit anywhere: at rest its springs' forces balance, so its
    position follows from its neighbours' (a node with mass, or not given, is at 0
    unless given).  Without this, ``x(top)=0.1`` on a mass hung from the frame by
    two springs in series set the stretch of neither (the node between counted as
    at 0, so the lower spring unstretched and the state 0).
    """
    elements_at: dict[str, list] = {}
    for e in numeric.elements:
        for node in e.nodes[:2]:
            elements_at.setdefault(node.lower(), []).append(e)
    free = sorted(n for n, touching in elements_at.items()
                  if n != "0" and n not in given
                  and all(e.role is Role.T_STORE for e in touching))
    if not free:
        return {}
    index = {n: k for k, n in enumerate(free)}
    L = np.zeros((len(free), len(free)))
    rhs = np.zeros(len(free))
    for e in numeric.elements:
        if e.role is not Role.T_STORE:
            continue
        k = float(e.kind.coefficient(e.value))
        a, b = e.a.lower(), e.b.lower()
        for p, q in ((a, b), (b, a)):
            if p in index:
                L[index[p], index[p]] += k
                if q in index:
                    L[index[p], index[q]] -= k
                else:
                    rhs[index[p]] += k * given.get(q, 0.0)
    x = np.linalg.lstsq(L, rhs, rcond=None)[0]  # a floating group of springs: least norm
    return {n: float(x[index[n]]) for n in free}


def _grounded_capacitor(numeric: Netlist, plain: Mapping[str, int], node: str
                        ) -> tuple[int | None, float]:
    """The state of a capacitor between ``node`` and ground (SPICE's ``.ic v(node)=``)."""
    for e in numeric.elements:
        i = plain.get(f"v({e.name.lower()})")
        if i is None or e.role is not Role.A_STORE:
            continue
        if (e.a.lower(), e.b) == (node, "0"):
            return i, 1.0
        if (e.b.lower(), e.a) == (node, "0"):
            return i, -1.0
    return None, 1.0


def _not_a_state(where: str, key: str, ss: NumericStateSpace, why: str) -> AnalysisError:
    return AnalysisError(f"{where}: cannot start from {key}: {why} (states: "
                         f"{', '.join(s.rstrip('~') for s in ss.states) or 'none'}; also "
                         "x(node) displacements and x(spring) stretches)")
