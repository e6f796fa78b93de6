"""Netlists with Coulomb friction (``Y``) and stops (``G``): the event engine's system.

Each friction or stop element is replaced by a force source between its two
nodes (it pushes node a by ``f`` and node b by ``-f``), the rest is assembled
by the normal path (:func:`~ve_circuits.analysis.statespace.numeric_state_space`),
and its relative velocity ``w = v(a) - v(b)`` is asked for as an output.  That
gives :class:`~ve_circuits.timedomain.friction.EventSystem`; the laws and the
exact events are in :mod:`ve_circuits.timedomain.friction`.

Outputs: every output of the netlist as usual, and for a friction or stop
``NAME``: ``f(NAME)`` the force it transmits with a dashpot's sign (positive
when it resists ``v(a) > v(b)``: minus the force on node a), ``x(NAME)`` its
stretch ``x(a) - x(b)`` since ``t = 0`` [m] and ``v(NAME)`` its relative velocity.
The stretch of a stop is counted from the positions at ``t = 0``: its gap is
the free travel from there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from ve_circuits._lazy import lazy_module
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import NONLINEAR_ROLES, Domain, Role, kind_for
from ve_circuits.netlist.parser import FRAME, Element, Netlist, SourceSpec
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.elementoutputs import ordered_outputs, split_outputs
from ve_circuits.timedomain.friction import (
    EXACT_WORK_STATES,
    EventResponse,
    EventSystem,
    Nonlinear,
    simulate_events,
)
from ve_circuits.timedomain.smoothenergy import SmoothEnergy

__all__ = ["NonlinearResponse", "check_nonlinear", "event_system", "has_nonlinear",
           "periodic_nonlinear", "simulate_nonlinear"]

sp = lazy_module("sympy")  # loaded when used: simulate imports this module for every netlist


def has_nonlinear(netlist: Netlist) -> bool:
    """True when the netlist has a friction (``Y``) or a stop (``G``).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> has_nonlinear(parse_netlist("M1 a 1\\nY1 a 0 Fs=1"))
    True
    """
    return any(e.role in NONLINEAR_ROLES for e in netlist.elements)


def _float(x: object) -> float:
    return float(sp.sympify(x))


def _pressed_by(e: Element) -> tuple[str, int] | None:
    """The element whose force presses friction ``e`` (``N=f(K2)``) and its sign, or None."""
    return None if e.source is None else e.source.normal


def _element(e: Element, normal: tuple | None = None) -> Nonlinear:
    """The engine's element, its numbers checked again (``--param`` may have changed them);
    ``normal``: the rows ``(Nz, Nnu)`` of the force that presses a friction, in the
    engine's ``z`` and ``nu``."""
    numbers = [_float(x) for x in (e.value, *e.source.args)]
    if not all(np.isfinite(numbers)):
        raise e.location.error(f"{e.kind.noun} {e.name} has a value that is not finite",
                               expected="finite values")
    if e.role is Role.FRICTION and normal is not None:
        mu, c = numbers
        if not (mu > 0 and c >= 0):
            raise e.location.error(
                f"friction {e.name}: mu = {mu:g}, c = {c:g} N*s/m with these parameter "
                "values", expected="mu > 0, c >= 0")
        return Nonlinear(e.name, "friction", c=c, mu=mu, normal=normal)
    if e.role is Role.FRICTION:
        fs, fk, c = numbers
        if not (fs > 0 and 0 <= fk <= fs and c >= 0):
            raise e.location.error(
                f"friction {e.name}: Fs = {fs:g} N, Fk = {fk:g} N, c = {c:g} N*s/m with these "
                "parameter values", expected="Fs > 0, 0 <= Fk <= Fs, c >= 0")
        return Nonlinear(e.name, "friction", fs=fs, fk=fk, c=c)
    k, gap, d, sides = numbers
    if not (k > 0 and d >= 0 and (gap >= 0 or sides == 1)):
        raise e.location.error(
            f"stop {e.name}: k = {k:g} N/m, d = {d:g} N*s/m, gap = {gap:g} m with these "
            "parameter values", expected="k > 0, d >= 0 (and gap >= 0 when two-sided)")
    return Nonlinear(e.name, "stop", k=k, d=d, gap=gap, sides=int(sides))


def _velocity(e: Element) -> str:
    return f"v({e.a})" if e.b == FRAME else f"v({e.a},{e.b})"


@dataclass(frozen=True)
class _Net:
    system: EventSystem
    names: tuple[str, ...]
    inputs: tuple[str, ...]
    states: tuple[str, ...]
    nonlinear: tuple[Element, ...]
    special: dict[str, tuple[str, int]]  # output -> ("f"|"x"|"v", element index)
    energy_rows: tuple[tuple[int, tuple[str, str, float]], ...] = ()  # hidden outputs


def event_system(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                 values: Mapping[str, object] | None = None, energy: bool = False) -> _Net:
    """The event engine's system of a netlist with friction or stops.

    Raises
    ------
    AnalysisError
        No friction or stop; a relative velocity that jumps with the force (no mass
        at the element's nodes); a source that drives a store directly.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = event_system(parse_netlist("M1 a 2\\nK1 a 0 50\\nY1 a 0 Fs=1"),
    ...                    outputs=["x(a)", "f(Y1)"])
    >>> net.states, net.names
    (('v(a)', 'f(K1)'), ('x(a)', 'f(Y1)'))
    """
    from ve_circuits.analysis.statespace import default_outputs, numeric_state_space

    numeric = netlist.numeric(values)
    nonlinear = tuple(e for e in numeric.elements if e.role in NONLINEAR_ROLES)
    if not nonlinear:
        raise AnalysisError(f"{netlist.source} has no friction or stop")
    if numeric.domain is not Domain.MECHANICAL:
        raise AnalysisError("friction and stops are mechanical elements")
    valve = next((e for e in numeric.elements if e.role is Role.SWITCH), None)
    if valve is not None:
        raise valve.location.error(
            f"check valve {valve.name} with friction or stops in one netlist: the two "
            "piecewise-linear engines are not joined yet", expected="valves, or friction and "
            "stops, not both")
    force = kind_for(Domain.MECHANICAL, "F")
    base = replace(numeric, elements=tuple(
        Element(e.name, force, e.nodes, sp.Integer(0), e.location, SourceSpec("DC"))
        if e.role in NONLINEAR_ROLES else e for e in numeric.elements))
    wanted = list(outputs) if outputs is not None else [
        o for o in default_outputs(base) if o not in {f"f({e.name})" for e in nonlinear}]
    special, plain = split_outputs(wanted, {e.name: j for j, e in enumerate(nonlinear)},
                                   "fxv")
    hidden, pairs = _energy_terms(numeric, len(plain)) if energy else ([], [])
    pressing = [f"f({_pressed_by(e)[0]})" for e in nonlinear if _pressed_by(e)]
    ss = numeric_state_space(base, outputs=[*plain, *[o for o, _ in hidden],
                                            *[_velocity(e) for e in nonlinear], *pressing])
    net = _split(ss, nonlinear, [*plain, *[o for o, _ in hidden]], wanted, special)
    if not energy:
        return net
    col = {name: j for j, name in enumerate(net.inputs)}
    resolved = tuple((i, j if j >= 0 else -1 - col[pairs_name], c)
                     for i, j, c, pairs_name in pairs)
    system = replace(net.system, power_pairs=resolved)
    return replace(net, system=system, energy_rows=tuple(
        (len(plain) + k, what) for k, (_, what) in enumerate(hidden)))


#: The sign that makes a velocity source's ``f(V) v`` the power it gives the network
#: (``f(V)`` is reported with an output's sign convention, docs/simulation.md).
_V_SIGN = 1.0
_ENERGY_KINDS = {"M", "K", "D", "F", "V", "Y", "G"}


def _energy_terms(numeric: Netlist, first: int):
    """Hidden outputs for the energy balance and the power pairs over them.

    Returns ``([(output, (kind, element, coefficient)) ...], [(i, j, c, input) ...])``:
    masses ``v(node)`` (stored ``m v^2 / 2``), springs ``f(K)`` (``f^2 / (2 k)``),
    dashpots ``v(a,b)`` (dissipating ``c v^2``), force sources ``v(a,b)`` (their work
    ``F v``, ``j = -1`` naming the source's input).

    Raises
    ------
    AnalysisError
        A kind the balance does not cover (velocity, displacement, acceleration
        sources, inerters, hydraulic elements).
    """
    hidden, pairs = [], []
    for e in numeric.elements:
        letter = e.kind.letter if not e.kind.prefix else e.kind.spelling
        if letter not in _ENERGY_KINDS or e.kind.domain is not Domain.MECHANICAL:
            raise AnalysisError(f"the energy balance with friction or stops covers masses, "
                                f"springs, dashpots, force and velocity sources; {e.kind.noun} "
                                f"{e.name} is not covered (simulate without --energy)")
        value = _float(e.value) if e.role not in NONLINEAR_ROLES else 0.0
        row = first + len(hidden)
        if letter == "M":
            hidden.append((f"v({e.a})", ("stored", e.name, 0.5 * value)))
        elif letter == "K":
            hidden.append((f"f({e.name})", ("stored", e.name, 0.5 / value)))
        elif letter == "D" and value > 0:
            hidden.append((_velocity(e), ("dissipated", e.name, value)))
            pairs.append((row, row, value, ""))
        elif letter == "F":
            hidden.append((_velocity(e), ("work", e.name, 1.0)))
            pairs.append((row, -1, 1.0, e.name))
        elif letter == "V":  # its work: the force it must apply, times its velocity
            hidden.append((f"f({e.name})", ("work", e.name, _V_SIGN)))
            pairs.append((row, -1, _V_SIGN, e.name))
    return hidden, pairs


def _refuse_derivatives(ss, nonlinear, wanted: Sequence[str], first: int) -> None:
    """Refuse, naming them, outputs that are a source's derivative (the velocity of a
    displacement source's node): the event engine takes inputs linear between samples,
    without their derivatives.  ``first``: the row of the elements' own velocity outputs
    (after the asked-for and hidden ones).  Returns when every derivative is of an
    element's own force."""
    own = {e.name for e in nonlinear}
    velocity_rows = {first + j: e for j, e in enumerate(nonlinear)}
    hits = [(int(i), ss.inputs[j]) for P in ss.D_derivatives
            for i, j in zip(*np.nonzero(P), strict=True) if ss.inputs[j] not in own]
    if not hits:
        return
    sources = ", ".join(sorted({name for _, name in hits}))
    driven = sorted({velocity_rows[i].name for i, _ in hits if i in velocity_rows})
    if driven:
        raise AnalysisError(
            f"the relative velocity of {', '.join(driven)} is the derivative of source(s) "
            f"{sources} (a displacement source on its node sets its motion): no force of it "
            "can change that motion, and the event engine takes inputs linear between "
            "samples, not their derivatives; put a spring between the source and the "
            "element's mass, or drive with a velocity source V through a spring")
    outs = sorted({ss.outputs[i] for i, _ in hits if ss.outputs[i] in wanted})
    what = f"the output(s) {', '.join(outs)} are" if outs else "an output is"
    raise AnalysisError(f"{what} the derivative of source(s) {sources} (the velocity of a "
                        "displacement source's node): the event engine takes each input "
                        "linear between samples, not its derivative; ask for other outputs "
                        "(--to), e.g. the node's position x(...), or drive with a velocity "
                        "source V")


def _refuse_imposed(nonlinear, Cw: np.ndarray, Dw: np.ndarray, ucol: list[int],
                    inputs: Sequence[str]) -> None:
    """Refuse a friction or stop whose relative velocity the sources alone set (a velocity
    source on its node): no force of it can change that velocity, so it cannot stick."""
    for j, e in enumerate(nonlinear):
        if np.any(Cw[j] != 0):
            continue
        set_by = [inputs[c] for c in ucol if Dw[j, c] != 0]
        if set_by:
            raise AnalysisError(
                f"{e.kind.noun} {e.name}: its relative velocity is set by source(s) "
                f"{', '.join(set_by)} alone (a velocity source on its node), so no force of "
                "it can change it: it could never stick or hold a contact; put a mass and a "
                "spring between the source and the element's node")


def _split(ss, nonlinear, plain, wanted, special) -> _Net:
    if ss.D_derivatives or any(np.any(P) for P in ss.input_shift):
        own = {e.name for e in nonlinear}
        shifted = [name for j, name in enumerate(ss.inputs)
                   if name not in own and any(np.any(P[:, j]) for P in ss.input_shift)]
        if shifted:
            raise AnalysisError(f"source(s) {', '.join(shifted)} enter the states through their "
                                "integral or derivative (a displacement or acceleration source): "
                                "the event engine takes their velocity instead; drive with a "
                                "velocity source V")
        _refuse_derivatives(ss, nonlinear, wanted, len(plain))
        names = ", ".join(e.name for e in nonlinear)
        raise AnalysisError("a source drives a store directly (an output or a state needs an "
                            "input's derivative): the event engine needs the states to be the "
                            "same in every phase.  A friction or stop on a node without mass "
                            f"does this ({names}: each needs a mass on one of its nodes)")
    names = {e.name for e in nonlinear}
    fcol = [ss.inputs.index(e.name) for e in nonlinear]
    ucol = [j for j, name in enumerate(ss.inputs) if name not in names]
    p, q = len(plain), len(nonlinear)
    Cw, Dw_all = ss.C[p:p + q], ss.D[p:p + q]
    _refuse_imposed(nonlinear, Cw, Dw_all, ucol, ss.inputs)
    if np.any(np.abs(Dw_all[:, fcol]) > 0):
        bad = [e.name for j, e in enumerate(nonlinear) if np.any(Dw_all[j, fcol] != 0)]
        raise AnalysisError(f"{', '.join(bad)}: the relative velocity jumps with the element's "
                            "force (no mass on its nodes): friction and stops need a mass on "
                            "at least one of their nodes")
    normals = _normal_rows(ss, nonlinear, p + q, fcol, ucol)
    system = EventSystem(ss.A, ss.B[:, ucol], ss.B[:, fcol], Cw, Dw_all[:, ucol],
                         ss.C[:p], ss.D[:p][:, ucol], ss.D[:p][:, fcol],
                         tuple(_element(e, normals.get(e.name)) for e in nonlinear))
    ordered = ordered_outputs(wanted, special, plain, ss.outputs)
    return _Net(system, ordered, tuple(ss.inputs[j] for j in ucol), ss.states,
                nonlinear, special)


def _normal_rows(ss, nonlinear, first: int, fcol, ucol) -> dict[str, tuple]:
    """The rows ``(Nz, Nnu)`` of each pressed friction's normal force (``N = sign f(K2)``)
    in the engine's ``z = [x, e]`` and ``nu = [u, du/dt, 1]`` (outputs from ``first``).

    Raises
    ------
    NetlistError
        A normal force that moves with the nonlinear elements' own forces (its element
        on a node without mass): the stick band would depend on the force it bounds.
    """
    out, row = {}, first
    q, m = len(nonlinear), len(ucol)
    for e in nonlinear:
        pressed = _pressed_by(e)
        if pressed is None:
            continue
        name, sign = pressed
        if np.any(ss.D[row, fcol] != 0):
            raise e.location.error(
                f"friction {e.name}: the force of {name} that presses it moves with the "
                "friction and stop forces themselves (a node of it without mass)",
                expected=f"{name} between nodes with mass (its force then follows the state)")
        Nz = np.concatenate([sign * ss.C[row], np.zeros(q)])
        Nnu = np.concatenate([sign * ss.D[row, ucol], np.zeros(m + 1)])
        out[e.name] = (tuple(Nz.tolist()), tuple(Nnu.tolist()))
        row += 1
    return out


@dataclass(frozen=True)
class NonlinearResponse:
    """A response of a netlist with friction or stops.

    ``t`` (N,), ``y`` (N, p) with ``names``; ``events`` the phase changes;
    ``dissipated`` the energy each friction dissipated and each stop took in
    (stored plus dissipated) since ``t = 0`` [J], by element name; ``raw`` the
    engine's record; ``engine`` what ran.
    """

    t: np.ndarray
    y: np.ndarray
    names: tuple[str, ...]
    events: tuple
    dissipated: dict[str, np.ndarray]
    raw: EventResponse
    states: tuple[str, ...]
    engine: str
    energy: SmoothEnergy | None = None
    #: The netlist it came from (what the plots read the outputs' quantities from).
    netlist: Netlist | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.y[:, self.names.index(name)]


def check_nonlinear(netlist: Netlist) -> SimpleNamespace:
    """What ``ve-circuits check`` says of a netlist with friction or stops.

    Returns ``order``, ``states``, ``inputs`` and ``notes`` (printed by the caller).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> r = check_nonlinear(parse_netlist("M1 a 1\\nK1 a 0 9\\nY1 a 0 Fs=1"))
    >>> r.order, r.states
    (3, ('v(a)', 'f(K1)', 'x(Y1)'))
    """
    names = ", ".join(e.name for e in netlist.elements if e.role in NONLINEAR_ROLES)
    inputs = tuple(e.name for e in netlist.sources)
    if netlist.free_symbols:
        return SimpleNamespace(order=0, states=(), inputs=inputs, notes=[
            f"{netlist.source}: note: friction/stops {names}: the states are counted only "
            "with a number for every parameter"])
    net = event_system(netlist, outputs=[])
    states = (*net.states, *(f"x({e.name})" for e in net.nonlinear))
    return SimpleNamespace(order=len(states), states=states, inputs=inputs, notes=[
        f"{netlist.source}: note: friction/stops {names}: nonlinear, run by simulate, phase "
        "and loop with exact stick/slip/contact events (ss, tf and analog refuse them; spice "
        "writes them "
        "as B-sources, a friction with Fs = Fk smoothed, said in its deck)"])


def _initial_state(numeric: Netlist, net: _Net, initial: Mapping[str, float] | None
                   ) -> np.ndarray:
    """The states at t = 0 from ``.ic`` lines and ``initial`` (a state's name, or ``x(K1)``
    for a spring's stretch, ``f(K1)`` its force); the springs as
    :func:`~ve_circuits.timedomain.initial.spring_start` says, whatever the netlist's
    order; the stretches of the friction and stop elements start at 0."""
    from ve_circuits.timedomain.initial import spring_start

    x = np.zeros(len(net.states) + len(net.nonlinear))
    given = [(iv.name, float(sp.sympify(iv.value).subs(numeric.defaults)), iv.location)
             for iv in numeric.initial]
    given += [(k.replace(" ", ""), float(v), None) for k, v in (initial or {}).items()]
    springs = {e.name.upper(): e for e in numeric.elements
               if e.role is Role.T_STORE and e.kind.domain is Domain.MECHANICAL}
    stretches: dict[str, tuple[float, object, str]] = {}
    for name, value, loc in given:
        head, _, rest = name.partition("(")
        key = f"{head.lower()}({rest[:-1].upper() if head.lower() == 'f' else rest[:-1]})"
        spring = springs.get(rest[:-1].upper()) if head.lower() in ("x", "f") else None
        if spring is not None:
            k = _float(spring.value)
            stretches[spring.name] = (value if head.lower() == "x" else value / k,
                                      f"initial {name!r}" if loc is None else loc, name)
        elif key in net.states:
            x[net.states.index(key)] = value
        else:
            message = (f"initial value {name}: not a state of this network (its states: "
                       f"{', '.join(net.states)}; or x(SPRING) for a spring's stretch)")
            if loc is not None:
                raise loc.error(message, expected="a state name")
            raise AnalysisError(message)
    start = spring_start(numeric, stretches, displacements=False)
    for name, e in springs.items():
        if f"f({name})" in net.states:
            x[net.states.index(f"f({name})")] = _float(e.value) * start[e.name]
    unheld = {n: v for n, v in stretches.items() if f"f({n.upper()})" not in net.states}
    if unheld:  # their forces at this start, from the engine's own output rows
        from ve_circuits.timedomain.initial import refuse_unheld

        rows = event_system(numeric, outputs=[f"f({n})" for n in unheld]).system
        forces = rows.Cy @ x[:len(net.states)]
        refuse_unheld(stretches, dict(zip(unheld, forces, strict=True)),
                      {n: _float(springs[n.upper()].value) for n in unheld})
    return x


def _grid_and_inputs(numeric: Netlist, net: _Net, t_end: float, dt: float | None, inputs, *,
                     periodic: bool = False):
    """The grid, the inputs on it and their left limits, and ``(name, waveform)`` pairs
    (``periodic``: a netlist's ``CSV(...)`` source read repeated)."""
    from ve_circuits.timedomain.gridsize import simulation_grid
    from ve_circuits.timedomain.sources import source_waves

    t_end = float(t_end)
    if not (np.isfinite(t_end) and t_end > 0):
        raise AnalysisError(f"t_end must be a positive time, got {t_end:g} s")
    dt = float(dt) if dt is not None else t_end / 1000
    named = source_waves(numeric, net.inputs, inputs, t_end=t_end, dt=dt, periodic=periodic)
    waves = list(named.values())
    grid = simulation_grid(t_end, dt, waves)
    # right limits, as simulate's: evaluated at a pulse's corner, rounding can give the
    # value before its edge (TD 0.2 s, PW 0.5 s: 0.7 - 0.2 < 0.5, still high at 0.7 s)
    u = np.column_stack([wf.grid_values(w, grid) for w in waves]) if waves else \
        np.zeros((grid.size, 0))
    u_left = u.copy()
    if waves:
        u_left[1:] = np.column_stack([wf.left_limits(w, grid[1:], grid) for w in waves])
    return grid, u, u_left, list(named.items())


def simulate_nonlinear(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                       t_end: float, dt: float | None = None,
                       inputs: Mapping[str, wf.Waveform] | None = None,
                       values: Mapping[str, object] | None = None,
                       initial: Mapping[str, float] | None = None, time_tol: float = 1e-12,
                       max_events: int | None = None, energy: bool = False
                       ) -> NonlinearResponse:
    """Time response of a netlist with Coulomb friction or stops, with exact events.

    Parameters
    ----------
    netlist : a mechanical netlist with at least one ``Y`` or ``G``.
    outputs : output names; ``f(Y1)``, ``x(Y1)``, ``v(Y1)`` for the nonlinear elements.
    t_end, dt : simulated time and grid step [s] (``dt`` default ``t_end/1000``).
    inputs : waveforms replacing the sources' own.
    values : parameter values.
    initial : initial states by name (``v(a)``, ``f(K1)``, ``x(K1)``), with ``.ic`` lines.
    time_tol : events are located to this many seconds.
    max_events : the event budget (default :data:`ve_circuits.budget.EVENT_BUDGET`).
    energy : also compute the energy balance (``response.energy``): the work of the
        force sources, the energy stored in masses and springs, dissipated in
        dashpots and taken by each friction and stop, each integrated on its own.

    Examples
    --------
    A 1 kg block on a 100 N/m spring, released 0.1 m out, with 1 N of Coulomb
    friction: the swings end at 0.1 - 0.02 k for k = 1..5 and it sticks at 0.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 100\\nY1 a 0 Fs=1\\n.ic x(K1)=0.1")
    >>> r = simulate_nonlinear(net, outputs=["x(a)"], t_end=2.0, dt=0.01)
    >>> round(r.events[-1].time / (np.pi / 10), 9), r.events[-1].after
    (5.0, 'stick')
    """
    from ve_circuits.budget import EVENT_BUDGET

    numeric = netlist.numeric(values)
    net = event_system(numeric, outputs=outputs, energy=energy)
    grid, u, u_left, _ = _grid_and_inputs(numeric, net, t_end, dt, inputs)
    z0 = _initial_state(numeric, net, initial)
    raw = simulate_events(net.system, grid, u, z0=z0, time_tol=time_tol, u_left=u_left,
                          max_events=EVENT_BUDGET if max_events is None else max_events)
    response = _response(net, raw, time_tol)
    return replace(response, energy=_balance(net, raw)) if energy else response


def periodic_nonlinear(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                       period: float, dt: float | None = None,
                       inputs: Mapping[str, wf.Waveform] | None = None,
                       values: Mapping[str, object] | None = None,
                       initial: Mapping[str, float] | None = None, time_tol: float = 1e-12,
                       max_events: int | None = None, tol: float = 1e-8,
                       max_periods: int = 200, energy: bool = False) -> NonlinearResponse:
    """The periodic steady state over one period ``[0, T]`` of a netlist with Coulomb
    friction or stops: the period run again from where it ended, the phases as they were,
    until every state returns to within ``tol`` of its range over the period
    (:func:`~ve_circuits.timedomain.friction.periodic_events`; the event budget counts
    every period's events).

    The start is the initial state (rest, the netlist's ``.ic``, or ``initial``): with
    stiction the periodic state need not be unique (a block that sticks under a weak
    force stays where it stuck), and the one returned is the one this start reaches.
    The response's ``engine`` says how many periods it took; its last sample is the first
    of the next period (a left limit), and with ``energy`` the balance is the last
    period's.  Parameters as :func:`simulate_nonlinear`, ``period`` for ``t_end``.

    Raises
    ------
    AnalysisError
        As :func:`simulate_nonlinear`; a source that does not repeat with the period; no
        periodic state after ``max_periods`` periods.

    Examples
    --------
    A 1 kg block with 1 N of Coulomb friction pushed by a square wave of +-3 N, 1 s: by
    hand, each half period it turns round after ``T (F0 - Fk) / (4 F0)`` = 1/6 s and ends
    at ``T (F0^2 - Fk^2) / (4 m F0)`` = 2/3 m/s the other way.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nY1 a 0 Fs=1\\nF1 a 0 PULSE(-3 3 0 0 0 0.5 1)")
    >>> r = periodic_nonlinear(net, outputs=["v(a)"], period=1.0, dt=0.01, tol=1e-13)
    >>> print(f"{r['v(a)'][0]:.12f} {r.events[0].time:.12f} {r.events[0].after}")
    -0.666666666667 0.166666666667 stick
    """
    from ve_circuits.budget import EVENT_BUDGET
    from ve_circuits.timedomain.friction import periodic_events
    from ve_circuits.timedomain.sources import refuse_unrepeating

    numeric = netlist.numeric(values)
    net = event_system(numeric, outputs=outputs, energy=energy)
    grid, u, u_left, waves = _grid_and_inputs(numeric, net, period, dt, inputs, periodic=True)
    refuse_unrepeating(waves, float(period), grid)
    z0 = _initial_state(numeric, net, initial)
    raw, periods = periodic_events(
        net.system, grid, u, z0=z0, tol=tol, max_periods=max_periods, time_tol=time_tol,
        advice="simulate --periodic --max-periods N, max_periods= in Python",
        max_events=EVENT_BUDGET if max_events is None else max_events, u_left=u_left)
    response = _response(net, raw, time_tol)
    response = replace(response, engine=f"{response.engine}; periodic steady state after "
                       f"{periods} period{'' if periods == 1 else 's'} (every state back to "
                       f"{tol:g} of its range)")
    return replace(response, energy=_balance(net, raw)) if energy else response


def _balance(net: _Net, raw: EventResponse) -> SmoothEnergy:
    """The energy balance [J] over the grid: ``work = stored - stored(0) + dissipated +
    taken`` (taken: into the frictions and stops), each term computed on its own."""
    stored = {name: c * raw.y[:, i] ** 2 for i, (what, name, c) in net.energy_rows
              if what == "stored"}
    ported = [(what, name) for _, (what, name, _) in net.energy_rows
              if what in ("dissipated", "work")]
    work = {name: raw.port_work[:, k] for k, (what, name) in enumerate(ported)
            if what == "work"}
    dissipated = {name: raw.port_work[:, k] for k, (what, name) in enumerate(ported)
                  if what == "dissipated"}
    taken = {e.name: raw.dissipated[:, j] for j, e in enumerate(net.nonlinear)}
    total_stored = sum(stored.values(), np.zeros(raw.t.size))
    residual = (sum(work.values(), np.zeros(raw.t.size)) - (total_stored - total_stored[0])
                - sum(dissipated.values(), np.zeros(raw.t.size))
                - sum(taken.values(), np.zeros(raw.t.size)))
    scale = max(float(np.max(np.abs(total_stored))), 1e-300)
    with np.errstate(invalid="ignore"):  # an inf or NaN term: relative NaN, not closed
        relative = float(np.max(np.abs(residual))) / scale
    return SmoothEnergy(raw.t, work, stored, dissipated, residual, relative,
                        "each term integrated on its own", taken=taken,
                        advice=_BALANCE_ADVICE)


#: What a balance that does not close says: the two causes left when every term is
#: exact (ve_circuits.timedomain.friction: EXACT_WORK_STATES, _Run.work).
_BALANCE_ADVICE = ("the exact-event balance closes to rounding when every energy is integrated "
                   "exactly: a term out of floating point's range (inf or nan above), or, in a "
                   f"network past {EXACT_WORK_STATES} states and inputs, a viscous friction, "
                   "contact damping or dashpot too stiff for the Gauss-Legendre panels of a grid "
                   "step (a smaller --dt)")


def _response(net: _Net, raw: EventResponse, time_tol: float) -> NonlinearResponse:
    cols, plain = [], 0
    n = len(net.states)
    for name in net.names:
        if name in net.special:
            what, j = net.special[name]
            cols.append(-raw.f[:, j] if what == "f" else raw.w[:, j] if what == "v"
                        else raw.z[:, n + j])
        else:
            cols.append(raw.y[:, plain])
            plain += 1
    y = np.column_stack(cols) + 0.0 if cols else np.zeros((raw.t.size, 0))  # no -0
    dissipated = {e.name: raw.dissipated[:, j] for j, e in enumerate(net.nonlinear)}
    return NonlinearResponse(raw.t, y, net.names, raw.events, dissipated, raw, net.states,
                             f"exact events ({len(raw.events)} stick/slip/contact "
                             f"event{'' if len(raw.events) == 1 else 's'} located to "
                             f"{time_tol:g} s)")
