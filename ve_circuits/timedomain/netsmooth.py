"""Netlists with smooth nonlinear elements: the smooth engine's system, and ``simulate``.

Each nonlinear spring or dashpot is replaced by a force source between its nodes, each
quadratic orifice by a flow source, each gas chamber by a pressure source from its node
to the reservoir; the rest is assembled by the normal path
(:func:`~ve_circuits.analysis.statespace.numeric_state_space`), which is also asked for
the variable each law reads: ``v(a,b)`` for a spring or dashpot, ``p(a,b)`` for an
orifice, the flow ``q`` into a chamber.  That is a
:class:`~ve_circuits.timedomain.smooth.SmoothSystem`.

Outputs: every output of the netlist, and for a smooth element ``NAME``: ``f(NAME)``
(spring, dashpot: the force it carries, positive when it resists ``x(a) > x(b)`` or
``v(a) > v(b)``), ``x(NAME)`` (a spring's stretch from ``t = 0`` plus its ``.ic``),
``v(NAME)`` (its relative velocity), ``q(NAME)`` (an orifice's flow from a to b, a
chamber's flow in), ``p(NAME)`` (an orifice's pressure drop, a chamber's pressure).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ve_circuits._lazy import lazy_module
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role, kind_for
from ve_circuits.netlist.parser import FRAME, Element, Netlist, SourceSpec
from ve_circuits.timedomain.elementoutputs import ordered_outputs, split_outputs
from ve_circuits.timedomain.smooth import (
    ATOL,
    RTOL,
    SmoothLaw,
    SmoothSystem,
    simulate_smooth_system,
)

sp = lazy_module("sympy")  # the symbolic side only when a law needs it (start-up)

__all__ = ["SmoothResponse", "check_smooth", "has_smooth", "input_function", "settle_loops",
           "simulate_smooth", "smooth_law", "smooth_system"]

_KIND = {"nonlinear spring": "spring", "nonlinear dashpot": "dashpot",
         "quadratic orifice": "orifice", "gas chamber": "gas"}


def has_smooth(netlist: Netlist) -> bool:
    """True when the netlist has a smooth nonlinear element.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> has_smooth(parse_netlist("M1 a 1\\nK1 a 0 poly=1,0,2"))
    True
    """
    return any(e.role is Role.SMOOTH for e in netlist.elements)


def smooth_law(e: Element) -> SmoothLaw:
    """An element's law from its line's numbers (checked again: ``--param`` may change them).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> smooth_law(parse_netlist("M1 a 1\\nD1 a 0 poly=2,3").element("D1")).value(-1.0)
    -5.0
    """
    numbers = tuple(float(sp.sympify(x)) for x in (e.value, *e.source.args))
    if not all(np.isfinite(numbers)):
        raise e.location.error(f"{e.kind.noun} {e.name} has a value that is not finite",
                               expected="finite values")
    kind = _KIND[e.kind.noun]
    if e.source.kind == "POLY":
        return SmoothLaw(e.name, kind, "POLY", numbers[1:])
    if e.source.kind == "TABLE":
        return SmoothLaw(e.name, kind, "TABLE", numbers[1:])
    if e.source.kind == "ORIFICE":
        return SmoothLaw(e.name, kind, "ORIFICE", (numbers[0], numbers[1]))
    return SmoothLaw(e.name, kind, "GAS", numbers)


def _read(e: Element) -> str:
    """The variable the law of ``e`` reads, as an output of the replaced network."""
    kind = _KIND[e.kind.noun]
    if kind == "gas":
        return f"q({e.name})"
    letter = "p" if kind == "orifice" else "v"
    return f"{letter}({e.a})" if e.b == FRAME else f"{letter}({e.a},{e.b})"


@dataclass(frozen=True)
class _Net:
    system: SmoothSystem
    names: tuple[str, ...]
    inputs: tuple[str, ...]
    states: tuple[str, ...]
    smooth: tuple[Element, ...]
    special: dict[str, tuple[str, int]]


def _replaced(numeric: Netlist, smooth: tuple[Element, ...]) -> Netlist:
    force = kind_for(Domain.MECHANICAL, "F")
    flow, pressure = kind_for(Domain.HYDRAULIC, "Q"), kind_for(Domain.HYDRAULIC, "P")
    out = []
    for e in numeric.elements:
        if e.role is not Role.SMOOTH:
            out.append(e)
            continue
        kind = _KIND[e.kind.noun]
        stand_in = {"spring": force, "dashpot": force, "orifice": flow, "gas": pressure}[kind]
        nodes = (e.a, FRAME) if kind == "gas" else e.nodes
        out.append(Element(e.name, stand_in, nodes, sp.Integer(0), e.location,
                           SourceSpec("DC")))
    return replace(numeric, elements=tuple(out))


def smooth_system(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                  values: Mapping[str, object] | None = None) -> _Net:
    """The smooth engine's system of a netlist with smooth nonlinear elements.

    Raises
    ------
    AnalysisError
        No smooth element; friction, stops or valves in the same netlist; a source that
        enters through its derivative.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = smooth_system(parse_netlist("M1 a 2\\nK1 a 0 poly=50,0,1e3"),
    ...                     outputs=["x(a)", "f(K1)"])
    >>> net.states, net.names  # x(a) asked for: the network integrates it
    (('v(a)', 'x(a)'), ('x(a)', 'f(K1)'))
    """
    from ve_circuits.analysis.statespace import default_outputs, numeric_state_space

    numeric = netlist.numeric(values)
    smooth = tuple(e for e in numeric.elements if e.role is Role.SMOOTH)
    if not smooth:
        events = [e.name for e in numeric.elements
                  if e.role in (Role.FRICTION, Role.STOP, Role.SWITCH)]
        raise AnalysisError(f"{netlist.source} has no smooth nonlinear element" + (
            f": {', '.join(events)} switch between linear laws at events (friction, stops, "
            "valves), which no operating point linearises; ss and tf take linear networks and "
            "smooth laws, simulate runs these with exact events" if events else ""))
    other = next((e for e in numeric.elements
                  if e.role in (Role.FRICTION, Role.STOP, Role.SWITCH)), None)
    if other is not None:
        raise other.location.error(
            f"{other.kind.noun} {other.name} with smooth nonlinear elements in one netlist: "
            "the event engine and the smooth engine are not joined yet",
            expected="smooth kinds, or friction/stops/valves, not both")
    base = _replaced(numeric, smooth)
    index = {e.name: j for j, e in enumerate(smooth)}
    own = {f"{h}({e.name})" for e in smooth for h in "fxvqp"}
    wanted = list(outputs) if outputs is not None else [
        o for o in default_outputs(base) if o not in own]
    special, plain = split_outputs(wanted, index, "fxvqp")
    ss = numeric_state_space(base, outputs=[*plain, *[_read(e) for e in smooth]])
    return _split(ss, smooth, plain, wanted, special)


def _split(ss, smooth, plain, wanted, special) -> _Net:
    if ss.D_derivatives or any(np.any(P) for P in ss.input_shift):
        raise AnalysisError(
            "a source or a smooth element drives a store directly (a state needs an input's "
            "derivative or integral): drive with a force or velocity source, and give a "
            "nonlinear spring or dashpot a mass on one of its nodes, a gas chamber no "
            "compliance in parallel (the smooth engine's states must be the network's)")
    names = {e.name for e in smooth}
    vcol = [ss.inputs.index(e.name) for e in smooth]
    ucol = [j for j, name in enumerate(ss.inputs) if name not in names]
    p = len(plain)
    laws = tuple(smooth_law(e) for e in smooth)
    # a spring pushes node a by -f, a dashpot too; an orifice delivers -Q into node a;
    # a chamber's pressure source holds p(a) = p; its flow in is -q(source)
    signs = np.array([1.0 if law.kind == "gas" else -1.0 for law in laws])
    state_signs = np.array([-1.0 if law.kind == "gas" else 1.0 for law in laws
                            if law.stateful])
    system = SmoothSystem(ss.A, ss.B[:, ucol], ss.B[:, vcol], ss.C[p:], ss.D[p:][:, ucol],
                          ss.D[p:][:, vcol], ss.C[:p], ss.D[:p][:, ucol], ss.D[:p][:, vcol],
                          laws, signs, state_signs)
    ordered = ordered_outputs(wanted, special, plain, ss.outputs)
    return _Net(system, ordered, tuple(ss.inputs[j] for j in ucol), ss.states,
                smooth, special)


@dataclass(frozen=True)
class SmoothResponse:
    """A response of a netlist with smooth nonlinear elements: ``t``, ``y`` with ``names``,
    ``states`` (the network's, then ``x(K)`` of each nonlinear spring and ``w(C)``, the
    volume taken in, of each gas chamber), ``z`` their values, and ``engine``."""

    t: np.ndarray
    y: np.ndarray
    names: tuple[str, ...]
    states: tuple[str, ...]
    z: np.ndarray
    engine: str
    #: The netlist it came from (what the plots read the outputs' quantities from).
    netlist: Netlist | None = None
    #: Output times a grid step (:func:`simulate_smooth`'s ``substeps``, as used): the
    #: grid's own times are every ``substeps``-th.
    substeps: int = 1

    def __getitem__(self, name: str) -> np.ndarray:
        return self.y[:, self.names.index(name)]


def _initial_state(numeric: Netlist, net: _Net, initial: Mapping[str, float] | None,
                   u0: np.ndarray | None = None) -> np.ndarray:
    """``.ic`` lines and ``initial``: a state's name, ``x(K1)`` for a spring's stretch
    (linear or nonlinear), ``f(K1)`` a linear spring's force; every spring then as
    :func:`~ve_circuits.timedomain.initial.spring_start` says (``u0``: the inputs at t = 0,
    the displacement sources' part), whatever the netlist's order; then the displacements
    the springs fix (:func:`_from_springs`)."""
    from ve_circuits.timedomain.initial import spring_start

    extra = _law_states(net)
    z = np.zeros(len(net.states) + len(extra))
    given = [(iv.name, float(sp.sympify(iv.value).subs(numeric.defaults)), iv.location)
             for iv in numeric.initial]
    given += [(k.replace(" ", ""), float(v), None) for k, v in (initial or {}).items()]
    linear = {e.name.upper(): e for e in numeric.elements
              if e.role is Role.T_STORE and e.kind.domain is Domain.MECHANICAL}
    stretches: dict[str, tuple[float, object, str]] = {}
    for name, value, loc in given:
        head, _, rest = name.partition("(")
        inner = rest[:-1]
        key = f"{head.lower()}({inner.upper() if head.lower() in 'fx' else inner})"
        where = f"initial {name!r}" if loc is None else loc
        if head.lower() in "fx" and inner.upper() in linear:
            k = float(sp.sympify(linear[inner.upper()].value))
            stretches[inner.upper()] = (value if head.lower() == "x" else value / k, where,
                                        name)
        elif key in extra and key.startswith("x("):
            stretches[inner.upper()] = (value, where, name)
        elif key in net.states:
            z[net.states.index(key)] = value
        else:
            message = (f"initial value {name}: not a state of this network (its states: "
                       f"{', '.join([*net.states, *extra])})")
            if loc is not None:
                raise loc.error(message, expected="a state name")
            raise AnalysisError(message)
    offsets = {} if u0 is None else {name: float(u0[i]) for i, name in enumerate(net.inputs)}
    start = spring_start(numeric, stretches, offsets=offsets, displacements=False)
    for name, stretch in start.items():
        if f"f({name})" in net.states and name.upper() in linear:
            z[net.states.index(f"f({name})")] = stretch * float(sp.sympify(
                linear[name.upper()].value))
        elif f"x({name})" in extra:
            z[len(net.states) + extra.index(f"x({name})")] = stretch
    _from_springs(numeric, net, z, extra, u0)
    unheld = {n: v for n, v in stretches.items() if n in linear and f"f({n})" not in
              net.states}
    if unheld:  # their forces at this start, from the engine's own output rows
        from ve_circuits.timedomain.initial import refuse_unheld

        rows = smooth_system(numeric, outputs=[f"f({n})" for n in unheld]).system
        u = np.zeros(rows.Bu.shape[1]) if u0 is None else np.asarray(u0, dtype=float)
        forces = rows.Co @ z[:len(net.states)] + rows.Duo @ u + rows.Dvo @ rows.sources(z, u)[0]
        refuse_unheld(stretches, dict(zip(unheld, forces, strict=True)),
                      {n: float(sp.sympify(linear[n].value)) for n in unheld})
    return z


def _law_states(net: _Net) -> list[str]:
    """The laws' own states after the network's: ``x(K)`` of each nonlinear spring,
    ``w(C)`` of each gas chamber."""
    stateful = [e for e, law in zip(net.smooth, net.system.laws, strict=True) if law.stateful]
    return [f"x({e.name})" if _KIND[e.kind.noun] == "spring" else f"w({e.name})"
            for e in stateful]


def settle_loops(numeric: Netlist, net, z: np.ndarray, *, u0: np.ndarray | None = None
                 ) -> tuple[np.ndarray, tuple[int, ...]]:
    """``z`` (a whole state of :func:`smooth_system` ``net``) with each nonlinear spring
    that closes a loop of springs at the stretch its loop gives it, and the indices of
    those stretches: they are no states of their own (each is conserved as the loop's
    residual), so a periodic state is sought over the others
    (:mod:`~ve_circuits.timedomain.smoothperiodic`).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 2\\nK2 a 0 poly=3,0,1")
    >>> system = smooth_system(net, outputs=[])
    >>> z, closing = settle_loops(net, system, np.array([0.0, 2.0 * 0.1, 0.7]))
    >>> system.states, round(float(z[2]), 12), closing   # K2 stretched as K1: 0.1 m
    (('v(a)', 'f(K1)'), 0.1, (2,))
    """
    out = np.array(z, dtype=float)
    closing = _from_springs(numeric, net, out, _law_states(net), u0)
    return out, tuple(closing)


def _from_springs(numeric: Netlist, net: _Net, z: np.ndarray, extra: list[str],
                  u0: np.ndarray | None) -> list[int]:
    """What the springs fix at the start, as the linear engine reads them.

    * A nonlinear spring that closes a loop of springs (linear ones, displacement sources,
      nonlinear ones before it) has the stretch the loop gives it: the sum of the others'
      along a path between its nodes.  Its own stretch is a state of the engine, so a
      start that broke the loop would act as a spring set in pre-stretched.  (A stretch
      given for it that disagrees, and a loop that leaves two or more springs to take up
      a given stretch, are refused before, by
      :func:`~ve_circuits.timedomain.initial.spring_start`, as in every engine.)
    * Each displacement state ``x(p)`` or ``x(p,q)`` (an output's integral of a velocity)
      starts at the sum of the stretches along a path of springs and displacement sources
      from ``p`` to ``q`` (the frame); with no path it is the displacement since t = 0.

    Until the fifteenth session neither was done: a Duffing mass released at
    ``x(K1)=1.5`` read ``x(a)`` 1.5 m off its spring's stretch, and a nonlinear spring in a
    triangle of springs started unstretched whatever the others' stretches (with two of
    them stretched, a spring with only a linear term moved the nodes 2-3 % off the linear
    engine's, its own force 11 %).  Returns the indices in ``z`` of the loop-closing
    stretches.
    """
    import networkx as nx

    graph = nx.MultiGraph()
    for e in numeric.elements:
        if e.role is Role.T_STORE and e.kind.domain is Domain.MECHANICAL and \
                f"f({e.name})" in net.states:
            force = float(z[net.states.index(f"f({e.name})")])
            graph.add_edge(e.a, e.b, stretch=force / float(sp.sympify(e.value)), at=e.a)
        elif e.role is Role.A_SOURCE and e.kind.integrated and u0 is not None and \
                e.name in net.inputs:
            graph.add_edge(e.a, e.b, stretch=float(u0[net.inputs.index(e.name)]), at=e.a)
    closing = []
    for e in numeric.elements:  # the nonlinear springs, each after the loops before it
        if e.role is not Role.SMOOTH or f"x({e.name})" not in extra:
            continue
        k = len(net.states) + extra.index(f"x({e.name})")
        along = _along(graph, e.a, e.b)
        if along is not None:
            closing.append(k)
            z[k] = along
        graph.add_edge(e.a, e.b, stretch=float(z[k]), at=e.a)
    for k, name in enumerate(net.states):
        if name.startswith("x("):
            p, _, q = name[2:-1].partition(",")
            along = _along(graph, p, q or FRAME)
            if along is not None:
                z[k] = along
    return closing


def _along(graph, p: str, q: str) -> float | None:
    """``x(p) - x(q)`` as the sum of the stretches along a path of ``graph`` (edges with
    their ``stretch`` from node ``at``), or None without a path."""
    import networkx as nx

    if p not in graph or q not in graph or not nx.has_path(graph, p, q):
        return None
    total = 0.0
    for here, there in itertools.pairwise(nx.shortest_path(graph, p, q)):
        edge = next(iter(graph[here][there].values()))  # parallel ones stretch alike
        total += edge["stretch"] if edge["at"] == here else -edge["stretch"]
    return total


def simulate_smooth(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                    t_end: float, dt: float | None = None,
                    values: Mapping[str, object] | None = None,
                    initial: Mapping[str, float] | None = None, rtol: float = RTOL,
                    atol: float = ATOL, z0: Sequence[float] | None = None,
                    substeps: int = 1,
                    inputs: Mapping[str, object] | None = None) -> SmoothResponse:
    """Time response of a netlist with smooth nonlinear elements (implicit, error-controlled).

    Parameters
    ----------
    netlist : a netlist with nonlinear springs or dashpots, orifices or gas chambers.
    outputs : output names (see the module docstring for the elements' own).
    t_end, dt : simulated time and output grid step [s] (``dt`` default ``t_end/1000``;
        the integrator chooses its own steps).
    values, initial : parameter values; initial states by name (with ``.ic`` lines).
    rtol, atol : the integrator's tolerances (``atol`` on every state in its SI unit).
    z0 : the whole initial state in the order of ``response.states`` (the network's, then
        each spring's stretch and chamber's volume); it replaces ``.ic`` and ``initial``.
    substeps : the response also at ``substeps - 1`` equally spaced times inside each grid
        step (the grid's own times exactly among them, every ``substeps``-th); the
        integrator's steps are its own either way (they do not follow the output times),
        so the values at the grid's times are the same.  Fewer where the output times
        would pass 1e7 (``response.substeps`` says how many).
    inputs : waveforms replacing the sources' own, by source name (``--input``,
        ``--input-csv``; :func:`~ve_circuits.timedomain.sources.source_waves`).

    Examples
    --------
    A 1 kg mass on ``f = 100 e + 1e4 e^3``, released at 0.1 m: it swings to -0.1 m.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e4\\n.ic x(K1)=0.1")
    >>> r = simulate_smooth(net, outputs=["x(K1)"], t_end=1.0, dt=0.001)
    >>> round(float(r["x(K1)"].min()), 6)
    -0.1
    """
    numeric = netlist.numeric(values)
    net = smooth_system(numeric, outputs=outputs)
    t_end = float(t_end)
    if not (np.isfinite(t_end) and t_end > 0):
        raise AnalysisError(f"t_end must be a positive time, got {t_end:g} s")
    dt = float(dt) if dt is not None else t_end / 1000
    if not (np.isfinite(dt) and 0 < dt <= t_end) or t_end / dt > 1e7:
        raise AnalysisError(f"dt {dt:g} s must be in (0, t_end] with at most 1e7 steps")
    steps = max(1, round(t_end / dt))
    if not (isinstance(substeps, int) and 1 <= substeps <= 64):
        raise AnalysisError(f"substeps must be an integer 1..64, got {substeps!r}")
    substeps = max(1, min(substeps, int(1e7 // steps)))  # the output times' bound
    t = np.linspace(0.0, t_end, steps + 1)
    if substeps > 1:  # the grid's times exactly, and equally spaced ones between
        inner = t[:-1, None] + np.diff(t)[:, None] * (np.arange(substeps) / substeps)
        t = np.append(inner.ravel(), t[-1])
    u = input_function(numeric, net.inputs, inputs, t_end=t_end, dt=dt)

    start = _initial_state(numeric, net, initial, u0=u(0.0))
    if z0 is not None:
        given = np.asarray(z0, dtype=float)
        if given.shape != start.shape or not np.all(np.isfinite(given)):
            raise AnalysisError(f"z0 must be {start.size} finite numbers (the states "
                                f"{', '.join(net.states)} and the laws' own)")
        start = given
    raw = simulate_smooth_system(net.system, t, u, z0=start, rtol=rtol, atol=atol)
    return replace(_response(net, raw), substeps=substeps)


def input_function(numeric: Netlist, names: Sequence[str], inputs: Mapping[str, object] | None,
                   *, t_end: float, dt: float | None, periodic: bool = False):
    """``u(t)``: the sources ``names`` at time ``t`` as the smooth engine asks for them
    (the waveforms of :func:`~ve_circuits.timedomain.sources.source_waves`).

    Raises
    ------
    AnalysisError
        An input for a source not in ``names``, or one that is not a waveform (sampled
        values: the implicit engine asks at the times its steps choose).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 poly=1,0,2\\nF1 a 0 PWL(0 0 1 4)")
    >>> input_function(net, ["F1"], None, t_end=1.0, dt=0.1)(0.25).tolist()
    [1.0]
    """
    from ve_circuits.timedomain import waveforms as wf
    from ve_circuits.timedomain.sources import source_waves

    waves = list(source_waves(numeric, names, inputs, t_end=t_end, dt=dt,
                              periodic=periodic).items())
    for name, w in waves:
        if not isinstance(w, wf.WAVEFORM_TYPES):
            raise AnalysisError(f"the input of {name} must be a waveform (the smooth engine "
                                "asks for it at the times its steps choose), not samples")

    def u(time: float) -> np.ndarray:
        return np.array([wf.value_at(w, time) for _, w in waves])

    return u


def _response(net: _Net, raw) -> SmoothResponse:
    sys_ = net.system
    n = sys_.A.shape[0]
    stateful = sys_.stateful
    cols, plain = [], 0
    ys = raw.reads
    for name in net.names:
        if name in net.special:
            what, j = net.special[name]
            law = sys_.laws[j]
            if what == "x" and law.kind == "spring":
                cols.append(raw.z[:, n + stateful.index(j)])
            elif (what == "f" and law.kind in ("spring", "dashpot")) or \
                    (what == "q" and law.kind == "orifice"):
                cols.append(-raw.v[:, j])  # the law's value (its source carries minus it)
            elif what == "q" and law.kind == "gas":
                cols.append(-ys[:, j])
            elif what == "p" and law.kind == "gas":
                cols.append(raw.v[:, j])
            elif what in ("v", "p") and law.kind in ("spring", "dashpot", "orifice"):
                cols.append(ys[:, j])
            else:
                raise AnalysisError(f"{name}: not an output of {law.kind} {law.name}")
        else:
            cols.append(raw.y[:, plain])
            plain += 1
    y = np.column_stack(cols) + 0.0 if cols else np.zeros((raw.t.size, 0))
    extra = tuple(f"x({sys_.laws[j].name})" if sys_.laws[j].kind == "spring"
                  else f"w({sys_.laws[j].name})" for j in stateful)
    return SmoothResponse(raw.t, y, net.names, (*net.states, *extra), raw.z, raw.engine)


def check_smooth(netlist: Netlist):
    """What ``ve-circuits check`` says of a netlist with smooth nonlinear elements.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> r = check_smooth(parse_netlist("M1 a 1\\nK1 a 0 poly=9,0,1"))
    >>> r.order, r.states
    (2, ('v(a)', 'x(K1)'))
    """
    from types import SimpleNamespace

    names = ", ".join(e.name for e in netlist.elements if e.role is Role.SMOOTH)
    inputs = tuple(e.name for e in netlist.sources)
    if netlist.free_symbols:
        return SimpleNamespace(order=0, states=(), inputs=inputs, notes=[
            f"{netlist.source}: note: smooth nonlinear {names}: the states are counted only "
            "with a number for every parameter"])
    net = smooth_system(netlist, outputs=[])
    extra = tuple(f"x({net.system.laws[j].name})" if net.system.laws[j].kind == "spring"
                  else f"w({net.system.laws[j].name})" for j in net.system.stateful)
    states = (*net.states, *extra)
    return SimpleNamespace(order=len(states), states=states, inputs=inputs, notes=[
        f"{netlist.source}: note: smooth nonlinear {names}: run by simulate, phase and loop "
        "on an implicit integrator (Radau); ss and tf linearise them with --at; analog "
        "refuses them; spice "
        "writes them as ngspice B-sources"])
