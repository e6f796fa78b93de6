"""Initial conditions of a time response: ``--ic x(top)=0.1`` and friends -> the state
vector at ``t = 0`` (positions of massless nodes found from the springs, stretches,
velocities, voltages).  Moved out of :mod:`ve_circuits.timedomain.timeresponse`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ve_circuits.analysis.statespace import NumericStateSpace
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import Netlist

__all__ = ["initial_state", "refuse_unheld", "spring_start"]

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
    given: dict[str, tuple[float, object, str]] = {}  # key -> (value, where, as written)
    for ic in numeric.initial:  # (the location itself: a loop's refusal points at its line)
        given[_ic_key(ic.name)] = (_ic_number(ic.value, str(ic.location)), ic.location,
                                   ic.name)
    for key, value in (initial or {}).items():
        given[_ic_key(key)] = (_ic_number(value, f"initial {key!r}"), f"initial {key!r}",
                               key)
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
                    given: Mapping[str, tuple[float, object, str]]) -> FloatArray:
    """Map ``x(node)``, ``v(node)``, ``f(spring)``, ``x(spring)`` and state names to states.

    Without node displacements the springs start as :func:`spring_start` says (a stretch
    or force may be given for any spring, a state of the engine or not).  With them, the
    nodes not given are at 0: a spring's force is ``k (x(a) - x(b))`` unless its force or
    stretch is given itself."""
    x0 = np.zeros(len(ss.states))
    plain = {s.rstrip("~").lower(): i for i, s in enumerate(ss.states)}
    springs = {e.name.lower(): e for e in numeric.elements if e.role is Role.T_STORE and
               e.kind.domain is Domain.MECHANICAL}  # (a pump's inertance is no spring)
    nodes = {nd.lower() for nd in numeric.nodes}
    displacement: dict[str, float] = {}
    stretches: dict[str, tuple[float, object, str]] = {}  # spring -> (stretch, where, key)
    set_by_hand: set[int] = set()
    mech = numeric.domain is Domain.MECHANICAL
    for key, (value, where, written) in given.items():
        kind, _, arg = key.partition("(")
        arg = arg.rstrip(")")
        if mech and kind in ("x", "f") and arg in springs and not (kind == "x" and
                                                                   arg in nodes):
            k = float(springs[arg].kind.coefficient(springs[arg].value))
            stretches[arg] = (value if kind == "x" else value / k, where, written)
        elif key in plain and not (kind == "x" and arg in nodes and mech):
            x0[plain[key]] = value
            set_by_hand.add(plain[key])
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
    if not mech:
        return x0
    start = spring_start(numeric, stretches)  # every spring's, or the loop's refusal
    if displacement:  # the nodes' displacements fix the stretches not given
        for arg, (stretch, where, key) in stretches.items():
            i = plain.get(f"f({arg})")
            if i is None:
                raise _not_a_state(where, key, ss, "its stretch is fixed by other springs "
                                   "or a motion source")
            x0[i] = float(springs[arg].kind.coefficient(springs[arg].value)) * stretch
            set_by_hand.add(i)
        _from_displacements(numeric, displacement, springs, plain, set_by_hand, x0)
        return x0
    for name, e in springs.items():
        i = plain.get(f"f({name})")
        if i is not None and i not in set_by_hand:
            x0[i] = float(e.kind.coefficient(e.value)) * start[e.name]
    _check_unheld(numeric, ss, x0, stretches, [a for a in stretches
                                                if f"f({a})" not in plain], springs)
    return x0


def _check_unheld(numeric: Netlist, ss: NumericStateSpace, x0: FloatArray,
                  given: Mapping[str, tuple[float, object, str]], unheld: list[str],
                  springs) -> None:
    """:func:`refuse_unheld` of the given springs ``unheld`` that are no states, their
    forces at ``x0`` from the assembly's output rows (inputs zero before t = 0)."""
    if not unheld:
        return
    from ve_circuits.analysis.statespace import numeric_state_space

    names = [springs[a].name for a in unheld]
    rows = numeric_state_space(numeric, outputs=[f"f({name})" for name in names])
    if rows.states != ss.states:  # (one assembly: never seen)
        raise AnalysisError("internal: the start's check assembled other states")
    refuse_unheld({springs[a].name: v for a, v in given.items()},
                  dict(zip(names, rows.C @ x0, strict=True)),
                  {springs[a].name: float(springs[a].kind.coefficient(springs[a].value))
                   for a in unheld})


def _from_displacements(numeric: Netlist, displacement: dict[str, float], springs,
                        plain, set_by_hand: set[int], x0: FloatArray) -> None:
    """The spring states and displacement states the given node displacements fix (the
    massless nodes between placed by their springs; the others at 0 unless given)."""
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


#: Two stretches within this fraction of the larger, or of the sum of every stretch and
#: displacement given (the terms a loop adds), are one stretch: a loop that closes to
#: rounding closes.
CLOSE_RTOL = 1e-9


def _is_spring(e) -> bool:
    """A linear mechanical spring, or a nonlinear one (a smooth law's spring)."""
    return (e.role is Role.T_STORE and e.kind.domain is Domain.MECHANICAL) or (
        e.role is Role.SMOOTH and e.kind.noun == "nonlinear spring")


class _Offsets:
    """Union-find of nodes with each node's position relative to its set's root."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}
        self.off: dict[str, float] = {}  # x(node) - x(parent)

    def find(self, node: str) -> tuple[str, float]:
        """``(root, x(node) - x(root))``."""
        path, total = [], 0.0
        while self.parent.get(node, node) != node:
            path.append(node)
            node = self.parent[node]
        root = node
        for p in reversed(path):  # compress: each straight onto the root
            total += self.off[p]
            self.off[p], self.parent[p] = total, root
        return root, (self.off[path[0]] if path else 0.0)

    def join(self, a: str, b: str, stretch: float) -> float | None:
        """Tie ``x(a) - x(b) = stretch``; or, when already tied, return what the ties
        give ``x(a) - x(b)`` (and tie nothing)."""
        ra, pa = self.find(a)
        rb, pb = self.find(b)
        if ra == rb:
            return pa - pb
        self.parent[rb], self.off[rb] = ra, pa - stretch - pb
        return None


def _close(x: float, y: float, scale: float = 0.0) -> bool:
    return abs(x - y) <= CLOSE_RTOL * max(abs(x), abs(y), scale, 1e-300 / CLOSE_RTOL)


def _scale(given: Mapping[str, tuple], offsets: Mapping[str, float] | None) -> float:
    """The sum of the sizes of the stretches and displacements given: what a loop's
    rounding is relative to."""
    return float(sum(abs(float(v[0])) for v in given.values()) +
                 sum(abs(float(v)) for v in (offsets or {}).values()))


def _refuse(where, message: str, expected: str):
    """A located :class:`NetlistError` (``where`` a netlist location), else an
    :class:`AnalysisError` naming ``where`` (a text: ``initial 'x(K1)'``)."""
    if hasattr(where, "error"):
        return where.error(message, expected=expected)
    return AnalysisError(f"{where}: {message} (expected {expected})")


def spring_start(numeric: Netlist, given: Mapping[str, tuple[float, object, str]], *,
                 offsets: Mapping[str, float] | None = None,
                 displacements: bool = True) -> dict[str, float]:
    """The stretch of every spring of a mechanical netlist at the start [m] (linear and
    nonlinear springs, by name): one rule for every engine, whatever the netlist's order.

    ``given``: spring name (any case) -> ``(stretch, where, as written)``, in the order
    given (``where``: the ``.ic`` line's location, or a text for a value given by a
    caller); ``offsets``: each displacement source's value at the start (0 if absent: the
    linear engine's sources are zero before t = 0).  The given stretches and the
    displacement sources tie their nodes' relative positions; a spring between two tied
    nodes has the stretch the ties give it; every other spring starts unstretched, and the
    groups of tied nodes are placed so that it is.  Two refusals:

    * a given stretch that the other ties already fix otherwise (the loop it closes does
      not close): refused at its line, with the stretch the loop gives;
    * springs not given that cannot all start unstretched: a loop of them through the tied
      groups that does not close.  One of them must take up the difference, and which one
      is the state assembly's choice (the netlist's order), so it is refused, naming them.

    A spring in parallel with a given one (both ends tied) is no choice: it has the given
    stretch.  ``displacements``: whether the engine also takes node displacements
    ``x(node)=`` (said in the advice).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 1\\nK2 a 0 3")  # K2 in parallel with K1
    >>> spring_start(net, {"K2": (0.01, "ic", "x(K2)")})
    {'K1': 0.01, 'K2': 0.01}
    >>> tri = parse_netlist("M1 a 1\\nM2 b 1\\nK1 a 0 1\\nK2 a b 2\\nK3 b 0 3")
    >>> try:
    ...     spring_start(tri, {"K1": (0.01, "ic", "x(K1)")})
    ... except AnalysisError as err:
    ...     print(str(err)[:75])
    ic: cannot start from x(K1): K2, K3 (not given) close a loop with the given
    """
    springs = [e for e in numeric.elements if _is_spring(e)]
    by_name = {e.name.upper(): e for e in springs}
    scale = _scale(given, offsets)
    ties = _Offsets()
    for e in numeric.elements:  # the displacement sources tie their nodes first
        if e.role is Role.A_SOURCE and e.kind.integrated:
            value = float((offsets or {}).get(e.name, 0.0))
            had = ties.join(e.a.lower(), e.b.lower(), value)
            if had is not None and not _close(had, value, scale):
                raise AnalysisError(f"the motion sources of a loop disagree at the start "
                                    f"({e.name} {value:g} m, the loop {had:g} m)")
    out: dict[str, float] = {}
    for name, (stretch, where, written) in given.items():
        e = by_name[name.upper()]
        had = ties.join(e.a.lower(), e.b.lower(), float(stretch))
        if had is not None and not _close(had, float(stretch), scale):
            raise _refuse(where, f"cannot start from {written} = {float(stretch):g} m: its "
                          f"stretch is fixed by the other springs (and motion sources) of "
                          f"its loop ({had:g} m)", "a stretch that closes its loop, or "
                          "none for one spring of the loop")
        out[e.name] = float(stretch)
    _unstretched(springs, out, ties, given, by_name, displacements, scale)
    return {e.name: out[e.name] for e in springs}


def refuse_unheld(given: Mapping[str, tuple[float, object, str]],
                  forces: Mapping[str, float], stiffness: Mapping[str, float]) -> None:
    """Refuse a stretch given for a spring that is no state of the engine when the start
    the engine made does not have it (``given``: every stretch given, as for
    :func:`spring_start`): ``forces`` are such springs' forces at that start
    (from the engine's own output rows), ``stiffness`` their ``k``.  A spring the state
    assembly leaves out because its loop fixes it has the given stretch
    (:func:`spring_start` closed the loop); one at a massless node does not (the node's
    balance fixes its force), nor one a conserved combination removed.

    >>> refuse_unheld({"K1": (0.01, "ic", "x(K1)")}, {"K1": 0.3}, {"K1": 10.0})
    Traceback (most recent call last):
    ...
    ve_circuits.errors.AnalysisError: ic: cannot start from x(K1) = 0.01 m: K1 is no state \
of its own here, and its stretch follows from the others' (0.03 m): the balance of a \
massless node at its end, or its loop (expected the stretch of a spring the network leaves \
free, or none for this one)
    """
    scale = _scale(given, None)
    for name, force in forces.items():
        stretch, where, written = given[name]
        got = force / stiffness[name]
        if not _close(got, stretch, scale):
            raise _refuse(where, f"cannot start from {written} = {stretch:g} m: {name} is "
                          f"no state of its own here, and its stretch follows from the "
                          f"others' ({got:g} m): the balance of a massless node at its "
                          f"end, or its loop", "the stretch of a spring the network leaves "
                          "free, or none for this one")


def _unstretched(springs, out: dict, ties: _Offsets, given, by_name, displacements: bool,
                 scale: float) -> None:
    """:func:`spring_start`'s springs not given: tied at both ends, the ties' stretch;
    else 0, the tied groups placed by a second union-find (its loops must close)."""
    groups = _Offsets()
    links: dict[str, list[tuple[str, str]]] = {}  # the groups' tree of springs not given
    for e in springs:
        if e.name in out:
            continue
        ra, pa = ties.find(e.a.lower())
        rb, pb = ties.find(e.b.lower())
        if ra == rb:
            out[e.name] = pa - pb
            continue
        # unstretched: X(ra) + pa = X(rb) + pb, X a group's placement
        had = groups.join(ra, rb, pb - pa)
        if had is not None and not _close(had, pb - pa, scale):
            raise _open_loop(e, ra, rb, links, ties, given, by_name, had - (pb - pa),
                             displacements)
        out[e.name] = 0.0
        if had is None:
            links.setdefault(ra, []).append((rb, e.name))
            links.setdefault(rb, []).append((ra, e.name))


def _open_loop(e, ra: str, rb: str, links, ties: _Offsets, given, by_name, gap: float,
               displacements: bool):
    """The refusal of a loop of springs not given that does not close by ``gap``."""
    path = _tree_path(links, ra, rb)
    groups = {ra, rb} | {g for g, _ in path}
    open_ = sorted({name for _, name in path} | {e.name})
    cause = [name for name in given if ties.find(
        by_name[name.upper()].a.lower())[0] in groups]
    where, written = given[cause[-1]][1:] if cause else ("initial", e.name)
    advice = ("the stretch or force of every spring of the loop but one" +
              (", or the nodes' displacements x(node)=" if displacements else ""))
    named = [by_name[c.upper()].name for c in cause]
    return _refuse(where, f"cannot start from {written}: {_few(open_)} (not given) close a "
                   f"loop with the given stretch(es) of {_few(named) or 'none'} that "
                   f"leaves {abs(gap):g} m to take up, and which of them takes it is the "
                   "engine's choice", advice)


def _few(names: list[str], most: int = 8) -> str:
    """At most ``most`` names, then how many more (a loop of a rod string's springs can be
    thousands long: the message stays a line).

    >>> _few(["K1", "K2"]), _few([f"K{i}" for i in range(10)], most=3)
    ('K1, K2', 'K0, K1, K2 ... (7 more)')
    """
    shown = ", ".join(names[:most])
    return shown + (f" ... ({len(names) - most} more)" if len(names) > most else "")


def _tree_path(links, a: str, b: str) -> list[tuple[str, str]]:
    """The ``(group, spring)`` steps from ``a`` to ``b`` along the groups' tree."""
    back = {a: None}
    todo = [a]
    while todo and b not in back:
        here = todo.pop()
        for there, name in links.get(here, ()):
            if there not in back:
                back[there] = (here, name)
                todo.append(there)
    steps, node = [], b
    while back.get(node) is not None:
        prev, name = back[node]
        steps.append((node, name))
        node = prev
    return steps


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
