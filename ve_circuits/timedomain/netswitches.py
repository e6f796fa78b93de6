"""Netlists with switches: every switch state an LTI netlist, run by the switching engine.

A *switch* is any element whose law is piecewise linear with a state-dependent
condition: in each of its states it is an ordinary LTI element (or nothing),
and a switching function of the state and the input says which state holds
(:mod:`ve_circuits.timedomain.switching` runs the pieces exactly and finds the
instants).  A netlist with ``n`` switches is ``2^n`` LTI netlists, each
assembled by the normal path; the only thing a switch kind brings is its
replacement elements and its switching function.  Today's switch kind is the
check valve (:class:`~ve_circuits.netlist.elements.Role` ``SWITCH``); friction,
stops and contacts are the same construction.

A check valve ``V1 IN OUT [Ron=R] [Popen=P] [Roff=R]`` (``HV1`` in a
mechanical netlist) is replaced, in each of the ``2^n`` valve states, by
ordinary netlist elements, and each such netlist is assembled by the normal
path (:func:`~ve_circuits.analysis.statespace.numeric_state_space`):

* ``Ron > 0``, open: a resistance ``Ron`` (element ``V1_ON``) and, when
  ``Popen > 0``, a flow source ``Popen/Ron`` from OUT to IN (``V1_OPEN``);
* ideal (no ``Ron``), open: a pressure source ``p(IN) - p(OUT) = Popen`` (``V1_OPEN``);
* shut: nothing, or the leak ``Roff`` (``V1_LEAK``).

Switching functions (on exactly while ``s > 0``, :mod:`ve_circuits.timedomain.switching`):
``s = p(IN) - p(OUT) - Popen`` in both states of a resistive valve (its open
flow ``s / Ron`` is continuous at the switch), and for an ideal valve
``s = q(V1)`` (the flow through the short) while open, ``s = dp - Popen``
while shut.  The instants are found by Brent's method on the exactly
propagated ``s(t)`` to ``time_tol`` seconds; the state is carried across
unchanged.  That needs the *same* states in every valve state: an ideal valve
that, when open, puts a compliance straight across a pressure source (the
compliance's pressure stops being a state) is refused with a request for an
open resistance.

Inputs are linear between grid samples (exact for constants, PWL, PULSE and
CSV series, whose breakpoints are all on the grid; SIN, EXP and SFFM are
sampled at the grid and linear in between, an ``O(dt^2)`` approximation), and
the run is cut at every jump of an input (the state carries over).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from ve_circuits._lazy import lazy_module
from ve_circuits.errors import AnalysisError, ResourceError, TopologyError
from ve_circuits.netlist.elements import Domain, Role, kind_for
from ve_circuits.netlist.outputs import Output, parse_output
from ve_circuits.netlist.parser import FRAME, Element, Netlist, SourceSpec
from ve_circuits.netlist.topology import dangling_nodes
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.switching import (
    State,
    SwitchedMode,
    SwitchedSystem,
    SwitchEvent,
    consistent_state,
    simulate_switched,
)
from ve_circuits.timedomain.timeresponse import Response, check_response

__all__ = [
    "SwitchNetwork",
    "SwitchResponse",
    "check_states",
    "has_switches",
    "periodic_switches",
    "simulate_switches",
    "switch_network",
]

sp = lazy_module("sympy")  # loaded when used: simulate imports this module for every netlist


#: At most this many valves in one netlist (each of the 2^n valve states is assembled).
MAX_VALVES = 10


@dataclass(frozen=True)
class _Valve:
    element: Element
    ron: float
    popen: float
    goff: float

    @property
    def name(self) -> str:
        return self.element.name

    @property
    def ideal(self) -> bool:
        return self.ron == 0.0

    @property
    def offset(self) -> float | None:
        """The value of the valve's offset source, or None when it has none."""
        if self.ideal:
            return self.popen
        return self.popen / self.ron if self.popen else None


@dataclass(frozen=True)
class SwitchResponse(Response):
    """A :class:`~ve_circuits.timedomain.timeresponse.Response` with the valve switches.

    ``events`` are the switching instants (valve, open or shut, time);
    ``open`` (N, k) the valve states at the grid times (right limits).
    ``system`` is the all-valves-open network's state space.
    """

    events: tuple[SwitchEvent, ...] = ()
    open: np.ndarray | None = None


def has_switches(netlist: Netlist) -> bool:
    """True when the netlist has a check valve.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> has_switches(parse_netlist(".domain hydraulic\\nP1 a 0 1\\nV1 a b\\nR1 b 0 2"))
    True
    """
    return any(e.role is Role.SWITCH for e in netlist.elements)


def _float(value: sp.Expr, valve: Element, what: str) -> float:
    number = float(sp.sympify(value))
    if not np.isfinite(number) or number < 0:
        raise valve.location.error(f"{what} of check valve {valve.name} is {number:g}",
                                   expected=f"a finite {what} >= 0")
    return number


def _valves(numeric: Netlist) -> list[_Valve]:
    out = []
    for e in numeric.elements:
        if e.role is Role.SWITCH:
            popen, goff = e.source.args
            out.append(_Valve(e, _float(e.value, e, "open resistance Ron"),
                              _float(popen, e, "opening pressure Popen"),
                              _float(goff, e, "leak conductance 1/Roff")))
    for v in out:
        for suffix in ("_ON", "_OPEN", "_LEAK"):
            if numeric.has_element(v.name + suffix):
                raise numeric.element(v.name + suffix).location.error(
                    f"element name {v.name + suffix} is taken: check valve {v.name} names its "
                    "open and shut elements so", expected="another element name")
    return out


def _kind(letter: str):
    return kind_for(Domain.HYDRAULIC, letter)


def _mode_elements(numeric: Netlist, valves: dict[str, _Valve], on: dict[str, bool]
                   ) -> tuple[Element, ...]:
    """The netlist's elements with each valve replaced by its open or shut elements."""
    out: list[Element] = []
    for e in numeric.elements:
        if e.role is not Role.SWITCH:
            out.append(e)
            continue
        v = valves[e.name]
        if on[e.name]:
            if v.ideal:
                out.append(Element(f"{e.name}_OPEN", _kind("P"), e.nodes, sp.Float(v.popen),
                                   e.location, SourceSpec("DC")))
                continue
            out.append(Element(f"{e.name}_ON", _kind("R"), e.nodes, sp.Float(v.ron), e.location))
            if v.offset is not None:
                out.append(Element(f"{e.name}_OPEN", _kind("Q"), e.nodes, sp.Float(v.offset),
                                   e.location, SourceSpec("DC")))
        elif v.goff:
            out.append(Element(f"{e.name}_LEAK", _kind("R"), e.nodes, sp.Float(1 / v.goff),
                               e.location))
    return tuple(out)


# ("y", request), ("x", state name) or ("u", input name) -> coefficient
Combo = dict[tuple[str, object], float]


class _Requests:
    """The outputs one valve state's state space is asked for, and the rows built from them."""

    def __init__(self, net: Netlist) -> None:
        self.net = net
        self.dangling = dangling_nodes(net)
        self.names: list[str] = []

    def ask(self, name: str) -> Combo:
        if name not in self.names:
            self.names.append(name)
        return {("y", name): 1.0}

    def node(self, node: str, letter: str) -> tuple[str, Combo]:
        """A node with the same across variable as ``node``, and the input terms between.

        A node that only one element touches (a valve's end while it is shut) has
        the pressure of the element's other end: no flow through a resistance, or a
        pressure source's offset."""
        offset: Combo = {}
        seen = set()
        while node in self.dangling and node not in seen:
            seen.add(node)
            e = self.dangling[node]
            if e.role is Role.A_STORE and letter in ("p", "v"):  # its pressure is a state
                offset[("x", f"{letter}({node})")] = 1.0
                return FRAME, offset
            other = e.nodes[1] if e.nodes[0] == node else e.nodes[0]
            if e.role is Role.DISSIPATOR and len(e.nodes) == 2:
                node = other
            elif e.role is Role.A_SOURCE and letter == "p":
                sign = 1.0 if node == e.nodes[0] else -1.0
                offset[("u", e.name)] = offset.get(("u", e.name), 0.0) + sign
                node = other
            else:
                raise AnalysisError(f"node {node!r} hangs on {e.name} alone in a valve state: "
                                    "its motion is not determined there")
        return node, offset

    def across(self, letter: str, a: str, b: str) -> Combo:
        a, off_a = self.node(a, letter)
        b, off_b = self.node(b, letter)
        combo: Combo = dict(off_a)
        for k, c in off_b.items():
            combo[k] = combo.get(k, 0.0) - c
        if a != b:
            combo.update(self.ask(f"{letter}({a},{b})"))
        return combo


def _add(target: Combo, other: Combo, scale: float) -> None:
    for k, c in other.items():
        target[k] = target.get(k, 0.0) + scale * c


def _output_combo(req: _Requests, out: Output, valves: dict[str, _Valve],
                  on: dict[str, bool]) -> Combo:
    if out.variable == "across":
        return req.across(out.name[0], out.a, out.b)
    v = valves.get(out.element)
    if v is None:
        return req.ask(out.name)
    return _valve_flow(req, v, on[v.name])


def _valve_flow(req: _Requests, v: _Valve, is_open: bool) -> Combo:
    """The flow IN -> OUT through valve ``v``."""
    a, b = v.element.nodes
    combo: Combo = {}
    if is_open and v.ideal:
        # q(P) is the flow the pressure source delivers into its first node: minus ours
        _add(combo, req.ask(f"q({v.name}_OPEN)"), -1.0)
    elif is_open:
        _add(combo, req.across("p", a, b), 1.0 / v.ron)
        if v.offset is not None:
            combo[("u", f"{v.name}_OPEN")] = -1.0
    elif v.goff:
        _add(combo, req.across("p", a, b), v.goff)
    return combo


def _switch_combo(req: _Requests, v: _Valve, is_open: bool) -> Combo:
    if is_open and v.ideal:
        return _valve_flow(req, v, True)
    combo = req.across("p", *v.element.nodes)
    if v.offset is not None:  # s = dp - Popen, with the offset input's value Popen or Popen/Ron
        key = ("u", f"{v.name}_OPEN")
        combo[key] = combo.get(key, 0.0) - (1.0 if v.ideal else v.ron)
    return combo


def _where(valves: Sequence[_Valve], on: dict[str, bool]) -> str:
    return ", ".join(f"{v.name} {'open' if on[v.name] else 'shut'}" for v in valves)


def _state_space(net: Netlist, names: list[str], valves, on):
    from ve_circuits.analysis.statespace import numeric_state_space

    try:
        return numeric_state_space(net, outputs=names)
    except TopologyError as err:
        raise TopologyError(f"with {_where(valves, on)}: {err.message}", source=err.source,
                            line=err.line, text=err.text, expected=err.expected) from None
    except AnalysisError as err:
        raise AnalysisError(f"with {_where(valves, on)}: {err}") from None


@dataclass(frozen=True)
class _Built:
    mode: SwitchedMode
    states: tuple[str, ...]
    ss: object
    net: Netlist | None = None  # the mode's netlist (its valves replaced)


def _build_mode(numeric: Netlist, valves: Sequence[_Valve], on: dict[str, bool],
                outputs: Sequence[Output], inputs: Sequence[str]) -> _Built:
    by_name = {v.name: v for v in valves}
    net = replace(numeric, elements=_mode_elements(numeric, by_name, on))
    req = _Requests(net)
    rows = [_output_combo(req, o, by_name, on) for o in outputs]
    switches = [_switch_combo(req, v, on[v.name]) for v in valves]
    ss = _state_space(net, req.names, valves, on)
    if ss.D_derivatives or any(np.any(P) for P in ss.input_shift):
        raise AnalysisError(f"with {_where(valves, on)}, a source drives a store directly "
                            "(an output or state needs an input's derivative): the valve "
                            "engine needs states that are the same physical quantities in "
                            "every valve state; give the valves an open resistance Ron=...")
    col = {name: j for j, name in enumerate(inputs)}
    row = {name: i for i, name in enumerate(ss.outputs)}
    n, m = len(ss.states), len(inputs)
    Bg = np.zeros((n, m))
    Dg = np.zeros((len(ss.outputs), m))
    for j, name in enumerate(ss.inputs):
        Bg[:, col[name]] = ss.B[:, j]
        Dg[:, col[name]] = ss.D[:, j]

    def matrices(combos: list[Combo]) -> tuple[np.ndarray, np.ndarray]:
        C = np.zeros((len(combos), n))
        D = np.zeros((len(combos), m))
        for i, combo in enumerate(combos):
            for (what, key), c in combo.items():
                if what == "y":
                    C[i] += c * ss.C[row[key]]
                    D[i] += c * Dg[row[key]]
                elif what == "x":
                    C[i, ss.states.index(key)] += c
                else:
                    D[i, col[key]] += c
        return C, D

    C, D = matrices(rows)
    S, T = matrices(switches)
    return _Built(SwitchedMode(ss.A, Bg, C, D, S, T), ss.states, ss, net)


def _inputs(numeric: Netlist, valves: Sequence[_Valve]) -> list[str]:
    return [e.name for e in numeric.sources] + [f"{v.name}_OPEN" for v in valves
                                                 if v.offset is not None]


def _aligned(built: dict[State, _Built], valves: Sequence[_Valve]) -> dict[State, SwitchedMode]:
    """Every mode with its states in the order of the all-open mode's (refused if they differ)."""
    ref_key = max(built)  # all open
    ref = built[ref_key].states
    out = {}
    for key, b in built.items():
        if set(b.states) != set(ref):
            on = {v.name: o for v, o in zip(valves, key, strict=True)}
            ref_on = {v.name: o for v, o in zip(valves, ref_key, strict=True)}
            raise AnalysisError(
                f"the valve states change the network's states: with {_where(valves, on)} "
                f"they are {', '.join(b.states) or 'none'}, with {_where(valves, ref_on)} "
                f"{', '.join(ref) or 'none'}.  An ideal valve (no Ron) that, open, joins a "
                "compliance straight to a pressure source (or shut, cuts an inertance) does "
                "this; give it an open resistance Ron=... (Pa*s/m^3)")
        p = [b.states.index(s) for s in ref]
        mode = b.mode
        out[key] = SwitchedMode(mode.A[np.ix_(p, p)], mode.B[p], mode.C[:, p], mode.D,
                                mode.S[:, p], mode.T)
    return out


@dataclass(frozen=True)
class SwitchNetwork:
    """The piecewise-linear system of a netlist with valves.

    ``system`` has one mode per tuple of valve states (True = open, valves in
    netlist order); ``outputs`` the output names; ``inputs`` the netlist's
    sources, then each valve's offset source ``V1_OPEN``; ``offsets`` the
    offset inputs' constant values (NaN for the netlist's own sources);
    ``states`` the state names (the same in every mode); ``reference`` the all-open
    mode's state space and netlist, which :meth:`start` reads the initial values with.
    """

    system: SwitchedSystem
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    offsets: np.ndarray
    states: tuple[str, ...]
    reference: tuple | None = None

    def start(self, initial: Mapping[str, float] | None = None) -> np.ndarray:
        """The state at t = 0 from the netlist's ``.ic`` lines and ``initial`` (which
        wins), as the linear engine reads them
        (:func:`~ve_circuits.timedomain.initial.initial_state`: ``p(node)`` of a
        compliance to the reservoir, a state's name, a spring's stretch ...); rest
        without them.  The states are the same quantities in every valve state.

        >>> from ve_circuits.netlist.parser import parse_netlist
        >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 1\\nV1 a b Ron=1\\nC1 b 0 2\\n"
        ...                     "R1 b 0 4\\n.ic p(b)=3")
        >>> switch_network(net, outputs=["p(b)"]).start().tolist()
        [3.0]
        """
        if self.reference is None:
            return np.zeros(self.system.order)
        from ve_circuits.timedomain.initial import initial_state

        ss, net = self.reference
        return initial_state(ss, net, initial)


def switch_network(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                 values: Mapping[str, object] | None = None) -> SwitchNetwork:
    """The piecewise-linear system of a netlist with check valves.

    Raises
    ------
    NetlistError
        A parameter with no number, or a valve value that is negative (at its line).
    TopologyError
        A valve state whose network cannot determine its motion (at the lines).
    AnalysisError
        Valve states with different states (an ideal valve making a store
        dependent), or an unknown output.
    ResourceError
        More than :data:`MAX_VALVES` valves.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 1\\nV1 a b\\nR1 b 0 2")
    >>> vs = switch_network(net, outputs=["q(V1)"])
    >>> vs.system.names, vs.outputs, vs.inputs
    (('V1',), ('q(V1)',), ('P1', 'V1_OPEN'))
    """
    numeric = netlist.numeric(values)
    valves = _valves(numeric)
    if not valves:
        raise AnalysisError(f"{netlist.source} has no check valve")
    if len(valves) > MAX_VALVES:  # 2^n valve states, each assembled: bounded before spent
        raise ResourceError(f"{len(valves)} check valves make {2 ** len(valves):.3g} valve "
                            f"states to assemble; the limit is {MAX_VALVES} valves "
                            f"({2 ** MAX_VALVES} states)")
    if outputs is None:
        from ve_circuits.analysis.statespace import default_outputs

        outputs = default_outputs(numeric)
    parsed = [parse_output(o, numeric) for o in outputs]
    inputs = _inputs(numeric, valves)
    built = {}
    for key in np.ndindex(*(2,) * len(valves)):
        on = tuple(bool(k) for k in key)
        built[on] = _build_mode(numeric, valves, {v.name: o for v, o in zip(valves, on,
                                                                             strict=True)},
                                parsed, inputs)
    modes = _aligned(built, valves)
    offsets = np.full(len(inputs), np.nan)
    for v in valves:
        if v.offset is not None:
            offsets[inputs.index(f"{v.name}_OPEN")] = v.offset
    system = SwitchedSystem(tuple(v.name for v in valves), modes)
    ref = built[max(built)]
    return SwitchNetwork(system, tuple(o.name for o in parsed), tuple(inputs), offsets,
                         ref.states, (ref.ss, ref.net))


def check_states(netlist: Netlist) -> SimpleNamespace:
    """What ``ve-circuits check`` says of a netlist with switches: its states and inputs.

    With numbers for every parameter, every switch state is assembled (and
    refused if the states differ); otherwise the states are not counted, and
    ``notes`` says so (the caller shows them: nothing is printed here).

    Returns
    -------
    SimpleNamespace
        ``order``, ``states``, ``inputs`` and ``notes`` (lines of text, each
        ``SOURCE: note: ...``).

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> r = check_states(parse_netlist(".domain hydraulic\\nP1 a 0 1\\nV1 a b\\nR1 b 0 2"))
    >>> r.order, r.inputs, r.notes[0][:38]
    (0, ('P1',), '<string>: note: check valves V1: piece')
    """
    names = ", ".join(e.name for e in netlist.elements if e.role is Role.SWITCH)
    inputs = tuple(e.name for e in netlist.sources)
    if netlist.free_symbols:
        return SimpleNamespace(order=0, states=(), inputs=inputs, notes=[
            f"{netlist.source}: note: check valves {names}: the states of the valve states "
            "are counted only with a number for every parameter"])
    vs = switch_network(netlist, outputs=[])
    return SimpleNamespace(order=len(vs.states), states=vs.states, inputs=inputs, notes=[
        f"{netlist.source}: note: check valves {names}: piecewise linear, "
        f"{len(vs.system.modes)} valve states, the same states in each (simulate runs them; "
        "ss and tf refuse)"])


def _jumps(waves: Sequence[wf.Waveform], grid: np.ndarray, right: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """Grid indices > 0 where an input jumps, and the inputs' left limits there (rows);
    ``right``: the inputs on the grid (right limits, a column each)."""
    T = float(grid[-1])
    times = np.unique(np.concatenate([wf.breakpoints(w, 0.0, T) for w in waves]
                                     or [np.zeros(0)]))
    times = times[times > 0]
    if times.size == 0:
        return np.zeros(0, dtype=int), np.zeros((0, len(waves)))
    # each breakpoint's grid time: itself, or the uniform time it was merged into (within
    # 1e-9 dt, simulation_grid), the nearer of the two grid times around it
    hi = np.clip(np.searchsorted(grid, times), 1, grid.size - 1)
    idx = np.where(np.abs(grid[hi] - times) <= np.abs(grid[hi - 1] - times), hi, hi - 1)
    near = np.abs(grid[idx] - times) <= 1e-9 * max(T - float(grid[0]), 1e-300)
    idx = np.unique(idx[near & (idx > 0)])
    if idx.size == 0:
        return np.zeros(0, dtype=int), np.zeros((0, len(waves)))
    left = np.column_stack([wf.left_limits(w, grid[idx], grid) for w in waves])
    right = right[idx]
    scale = np.maximum(np.abs(left), np.abs(right)) + 1e-300
    jump = np.any(np.abs(left - right) > 1e-12 * scale, axis=1)
    return idx[jump], left[jump]


def simulate_switches(netlist: Netlist, *, outputs: Sequence[str] | None = None, t_end: float,
                    dt: float | None = None, inputs: Mapping[str, wf.Waveform] | None = None,
                    values: Mapping[str, object] | None = None,
                    time_tol: float = 1e-9,
                    initial: Mapping[str, float] | None = None) -> SwitchResponse:
    """Time response of a netlist with check valves, from rest or the ``.ic`` lines.

    Parameters
    ----------
    netlist : a netlist with at least one check valve; every parameter needs a number.
    outputs : output names (``p(node)``, ``q(V1)`` the flow through valve V1 ...).
    t_end, dt : simulated time and largest step [s] (``dt`` default ``t_end/1000``); the
        grid holds every input breakpoint.
    inputs : waveforms replacing the sources' own, by source name.
    values : parameter values.
    time_tol : the switching instants are located to this many seconds.
    initial : initial values by name, over the netlist's ``.ic`` lines
        (:meth:`SwitchNetwork.start`; until the sixteenth session ``.ic`` lines were
        ignored here, the run from rest).

    Raises
    ------
    NetlistError, TopologyError, AnalysisError
        As :func:`switch_network`; a bad grid; chattering valves; an initial value that
        is no state (as :func:`~ve_circuits.timedomain.initial.initial_state`).

    Examples
    --------
    A half-wave rectifier: a sine pressure, an ideal valve and a resistance,
    ``q = max(p, 0)/R``:

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 SIN(0 10 1)\\nV1 a b\\nR1 b 0 2")
    >>> r = simulate_switches(net, outputs=["q(V1)"], t_end=1.0, dt=0.125)
    >>> np.round(r["q(V1)"], 6).tolist()
    [0.0, 3.535534, 5.0, 3.535534, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    numeric, vs, waves, grid, u, jump_idx, jump_left = _prepare(netlist, outputs, t_end, dt,
                                                                inputs, values)
    X, Y, ON, events, y_left = _run(vs.system, grid, u, jump_idx, jump_left, time_tol,
                                    x0=vs.start(initial))
    return _response(numeric, vs, waves, grid, u, jump_idx, X, Y, ON, events, y_left,
                     time_tol, periodic=False)


def periodic_switches(netlist: Netlist, *, outputs: Sequence[str] | None = None, period: float,
                    dt: float | None = None, inputs: Mapping[str, wf.Waveform] | None = None,
                    values: Mapping[str, object] | None = None, time_tol: float = 1e-9,
                    tol: float = 1e-8, max_periods: int = 200,
                    initial: Mapping[str, float] | None = None) -> SwitchResponse:
    """Periodic steady state of a netlist with check valves, over one period ``[0, T]``.

    From rest, or the ``.ic`` lines and ``initial`` (:meth:`SwitchNetwork.start`), the
    period is run again from where it ended, the valves as they were, until
    the state at its end differs from its start by less than ``tol`` of each
    state's range over the period (the piecewise-linear network has no closed
    form for its cycle).  Every input must repeat with period ``T``.

    Raises
    ------
    NetlistError, TopologyError, AnalysisError
        As :func:`simulate_switches`; inputs that do not repeat with ``period``; no
        steady state after ``max_periods`` periods.

    Examples
    --------
    A sine pressure charging a compliance through a check valve and a
    resistance, drained by a leak: the steady cycle is reached and repeats.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 SIN(0 10 1)\\nV1 a b Ron=1\\n"
    ...                     "C1 b 0.5\\nR1 b 0 4")
    >>> r = periodic_switches(net, outputs=["p(b)"], period=1.0, dt=0.01)
    >>> bool(abs(r["p(b)"][-1] - r["p(b)"][0]) < 1e-7 * abs(r["p(b)"]).max())
    True
    """
    period = float(period)
    if not (np.isfinite(period) and period > 0):
        raise AnalysisError(f"the period must be a positive time, got {period:g} s")
    numeric, vs, waves, grid, u, jump_idx, jump_left = _prepare(netlist, outputs, period, dt,
                                                                inputs, values, periodic=True)
    _check_periodic(numeric, waves, grid, period)
    from ve_circuits.timedomain.periodicity import check_max_periods, period_change

    max_periods = check_max_periods(max_periods)
    x, on, changes = vs.start(initial), None, []
    for _ in range(max_periods):
        X, Y, ON, events, y_left = _run(vs.system, grid, u, jump_idx, jump_left, time_tol,
                                        x0=x, on0=on)
        change = period_change(X)
        x, on = X[-1].copy(), tuple(bool(b) for b in ON[-1])
        changes.append(change)
        if change < tol:
            return _response(numeric, vs, waves, grid, u, jump_idx, X, Y, ON, events, y_left,
                             time_tol, periodic=True)
    from ve_circuits.timedomain.periodicity import no_steady_state

    raise no_steady_state(changes, tol, what=f" of {period:g} s",
                          advice="simulate --periodic --max-periods N, max_periods= in Python")


def _check_periodic(numeric: Netlist, waves, grid: np.ndarray, period: float) -> None:
    """Refuse inputs that do not repeat with ``period`` (checked on the grid and a shift)."""
    from ve_circuits.timedomain.sources import refuse_unrepeating

    refuse_unrepeating([(e.name, w) for e, w in zip(numeric.sources, waves, strict=True)],
                       period, grid)


def _prepare(netlist: Netlist, outputs, t_end: float, dt: float | None, inputs, values, *,
             periodic: bool = False):
    """The valve system, the sources' waveforms, the grid and the input samples
    (``periodic``: a netlist's ``CSV(...)`` source read repeated)."""
    from ve_circuits.timedomain.gridsize import simulation_grid
    from ve_circuits.timedomain.sources import source_waves

    numeric = netlist.numeric(values)
    vs = switch_network(numeric, outputs=outputs)
    t_end = float(t_end)
    dt = float(dt) if dt is not None else t_end / 1000
    waves = list(source_waves(numeric, [e.name for e in numeric.sources], inputs, t_end=t_end,
                              dt=dt, periodic=periodic).values())
    grid = simulation_grid(t_end, dt, waves)
    u = np.tile(np.where(np.isnan(vs.offsets), 0.0, vs.offsets), (grid.size, 1))
    for j, w in enumerate(waves):
        u[:, j] = wf.grid_values(w, grid)  # right limits (a pulse's corner: not by rounding)
    jump_idx, jump_left = _jumps(waves, grid, u[:, :len(waves)])
    return numeric, vs, waves, grid, u, jump_idx, jump_left


def _response(numeric, vs, waves, grid, u, jump_idx, X, Y, ON, events, y_left, time_tol,
              *, periodic: bool) -> SwitchResponse:
    """The response record of a valve run (``system``: the all-open network)."""
    system, names = vs.system, vs.outputs
    first = max(system.modes)
    mode = system.modes[first]
    from ve_circuits.analysis.statespace import NumericStateSpace

    ss = NumericStateSpace(mode.A, mode.B, mode.C, mode.D, (), vs.states, vs.inputs, names,
                           vs.states)
    return check_response(SwitchResponse(
        grid, Y, names, X, u, ss, numeric, {e.name: w for e, w in zip(numeric.sources, waves,
                                                                         strict=True)},
        periodic=periodic, jumps=grid[jump_idx], y_left=y_left,
        x_left=np.zeros((jump_idx.size, X.shape[1])),
        engine=f"piecewise linear ({len(events)} valve switches located to {time_tol:g} s)",
        events=tuple(events), open=ON))


def _run(system: SwitchedSystem, grid: np.ndarray, u: np.ndarray, jump_idx: np.ndarray,
         jump_left: np.ndarray, time_tol: float, *, x0: np.ndarray | None = None,
         on0: State | None = None):
    """Simulate segment by segment, cut at the inputs' jumps (left limits at the ends)."""
    n = system.order
    X = np.zeros((grid.size, n))
    Y = np.zeros((grid.size, next(iter(system.modes.values())).C.shape[0]))
    ON = np.zeros((grid.size, len(system.names)), dtype=bool)
    y_left = np.zeros((jump_idx.size, Y.shape[1]))
    events: list[SwitchEvent] = []
    x, on = (np.zeros(n) if x0 is None else np.asarray(x0, float)), on0
    cuts = [0, *[int(i) for i in jump_idx], grid.size - 1]
    for s, (i0, i1) in enumerate(itertools.pairwise(cuts)):
        if i1 <= i0:
            continue
        useg = u[i0:i1 + 1].copy()
        ends_in_jump = s < jump_idx.size and i1 == int(jump_idx[s])
        if ends_in_jump:
            useg[-1, :jump_left.shape[1]] = jump_left[s]
        r = simulate_switched(system, grid[i0:i1 + 1], useg, x0=x, on0=on, time_tol=time_tol)
        X[i0:i1 + 1], Y[i0:i1 + 1], ON[i0:i1 + 1] = r.x, r.y, r.on
        events.extend(r.events)
        x, on = r.x[-1], tuple(bool(b) for b in r.on[-1])
        if ends_in_jump:
            y_left[s] = r.y[-1]
    if jump_idx.size and int(jump_idx[-1]) == grid.size - 1:  # a jump at t_end: right limit
        on = consistent_state(system, on, x, u[-1], where=float(grid[-1]))
        mode = system.modes[on]
        Y[-1], ON[-1] = mode.C @ x + mode.D @ u[-1], on
    return X, Y, ON, events, y_left


# The names of the valve-only days, for callers that still use them.
ValveResponse = SwitchResponse
ValveSystem = SwitchNetwork
has_valves = has_switches
periodic_valves = periodic_switches
simulate_valves = simulate_switches
valve_system = switch_network
