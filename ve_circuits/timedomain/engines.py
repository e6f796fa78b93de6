"""Which time-domain engine runs a netlist, and a run of it from rest or to its periodic state.

One rule, used by ``simulate`` and the course curves (``phase``, ``loop``):

* ``"smooth"`` -- nonlinear springs or dashpots, quadratic orifices, gas chambers: the
  implicit integrator (:mod:`~ve_circuits.timedomain.netsmooth`; it refuses them mixed
  with friction, stops or valves);
* ``"events"`` -- Coulomb friction or stops: the exact-event engine
  (:mod:`~ve_circuits.timedomain.netfriction`; valves may be among them);
* ``"valves"`` -- check valves only: the piecewise-linear switching engine
  (:mod:`~ve_circuits.timedomain.netswitches`);
* ``"linear"`` -- the rest: the exact LTI engine (:mod:`~ve_circuits.timedomain.timeresponse`).

:func:`transient` and :func:`periodic` call the engine's own function with the options
every engine takes (outputs, time, step, inputs, parameter values); each returns that
engine's response, which every caller reads as ``r.t`` and ``r[name]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ve_circuits.netlist.parser import Netlist

__all__ = ["ENGINES", "check_start", "engine_for", "periodic", "start_outputs", "transient"]

#: the engines by name, with what sends a netlist to each (in the order they are tried)
ENGINES: Mapping[str, str] = {
    "smooth": "a nonlinear spring or dashpot, a quadratic orifice or a gas chamber",
    "events": "Coulomb friction or a stop",
    "valves": "a check valve",
    "linear": "none of those",
}


def engine_for(netlist: Netlist) -> str:
    """The name of the engine that runs ``netlist`` (a key of :data:`ENGINES`).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> [engine_for(parse_netlist(text)) for text in ("M1 a 1\\nK1 a 0 poly=1,0,2",
    ...  "M1 a 1\\nK1 a 0 1\\nY1 a 0 Fs=1", ".domain hydraulic\\nP1 a 0 1\\nV1 a b\\nR1 b 0 2",
    ...  "M1 a 1\\nK1 a 0 1")]
    ['smooth', 'events', 'valves', 'linear']
    """
    from ve_circuits.timedomain.netfriction import has_nonlinear
    from ve_circuits.timedomain.netsmooth import has_smooth
    from ve_circuits.timedomain.netswitches import has_switches

    if has_smooth(netlist):
        return "smooth"
    if has_nonlinear(netlist):
        return "events"
    return "valves" if has_switches(netlist) else "linear"


#: each engine's run from rest and to its periodic state: (module, function) pairs of
#: this subpackage, the first taking ``t_end``, the second ``period``
_RUNS: Mapping[str, tuple[tuple[str, str], tuple[str, str]]] = {
    "smooth": (("netsmooth", "simulate_smooth"), ("smoothperiodic", "periodic_smooth")),
    "events": (("netfriction", "simulate_nonlinear"), ("netfriction", "periodic_nonlinear")),
    "valves": (("netswitches", "simulate_switches"), ("netswitches", "periodic_switches")),
    "linear": (("timeresponse", "simulate"), ("timeresponse", "periodic_response")),
}


def _run(netlist: Netlist, which: int, **options):
    from importlib import import_module

    module, name = _RUNS[engine_for(netlist)][which]
    return getattr(import_module(f"ve_circuits.timedomain.{module}"), name)(netlist, **options)


def transient(netlist: Netlist, *, outputs: Sequence[str], t_end: float,
              dt: float | None = None, inputs: Mapping[str, object] | None = None,
              values: Mapping[str, object] | None = None):
    """The response from the initial state (rest, or the netlist's ``.ic``) over
    ``t_end`` [s], by the engine :func:`engine_for` names.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> r = transient(parse_netlist("M1 a 1\\nK1 a 0 1\\nY1 a 0 Fs=0.1\\nF1 a 0 1"),
    ...               outputs=["v(a)"], t_end=1.0, dt=0.5)
    >>> [round(float(v), 6) for v in r["v(a)"]]  # (1 - 0.1) sin t
    [0.0, 0.431483, 0.757324]
    """
    return _run(netlist, 0, outputs=list(outputs), t_end=t_end, dt=dt, inputs=inputs,
                values=values)


def periodic(netlist: Netlist, *, outputs: Sequence[str], period: float,
             dt: float | None = None, inputs: Mapping[str, object] | None = None,
             values: Mapping[str, object] | None = None):
    """The periodic steady state over one period ``period`` [s] (the sources, and the CSV
    series of ``inputs``, repeated), by the engine :func:`engine_for` names; the last
    sample is the next period's first.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e3\\nD1 a 0 20\\n"
    ...                     "F1 a 0 SIN(0 10 1)")
    >>> r = periodic(net, outputs=["x(K1)"], period=1.0, dt=0.01)
    >>> bool(abs(r["x(K1)"][-1] - r["x(K1)"][0]) < 1e-7 * abs(r["x(K1)"]).max())
    True
    """
    return _run(netlist, 1, outputs=list(outputs), period=period, dt=dt, inputs=inputs,
                values=values)


def check_start(netlist: Netlist) -> None:
    """Read the netlist's ``.ic`` lines as :func:`transient` would, and raise what it would
    raise (an unknown quantity, a loop of springs the start leaves open, a stretch at a
    massless node ..., at the line): the engine's own start, on a run of one instant.
    ``ve-circuits check`` calls it; nothing without ``.ic`` lines.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> check_start(parse_netlist("M1 a 1\\nK1 a 0 1\\nK2 a 0 2\\n.ic x(K2)=0.1"))
    >>> try:
    ...     check_start(parse_netlist("M1 a 1\\nK1 a 0 1\\n.ic x(zz)=0.1"))
    ... except Exception as err:
    ...     print(str(err)[:44])
    <string>:3: cannot start from x(zz): no such
    """
    if not netlist.initial:
        return
    from ve_circuits.analysis.statespace import default_outputs

    outputs = default_outputs(netlist)[:1]
    if outputs:
        transient(netlist, outputs=outputs, t_end=1e-9, dt=1e-9)


def start_outputs(numeric: Netlist, names: list[str]) -> dict[str, float]:
    """The outputs ``names`` at t = 0 in the start the netlist's ``.ic`` lines give (the
    valve engine's :meth:`~ve_circuits.timedomain.netswitches.SwitchNetwork.start` for a
    netlist with valves, read on its all-open mode's rows: a store's quantity is the same
    in every valve state; else
    :func:`~ve_circuits.timedomain.initial.initial_state`), one assembly for all; inputs zero
    before t = 0.  What a SPICE deck's ``IC=`` and offsets are made of.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> start_outputs(parse_netlist("M1 a 1\\nK1 a 0 100\\n.ic x(K1)=0.01"), ["f(K1)"])
    {'f(K1)': 1.0}
    """
    from ve_circuits.analysis.statespace import numeric_state_space
    from ve_circuits.timedomain.netswitches import has_switches, switch_network

    if not names:
        return {}
    if has_switches(numeric):
        vs = switch_network(numeric, outputs=names)
        values = vs.system.modes[max(vs.system.modes)].C @ vs.start()
    else:
        from ve_circuits.timedomain.initial import initial_state

        ss = numeric_state_space(numeric, outputs=names)
        values = ss.C @ initial_state(ss, numeric, None)
    return dict(zip(names, values.tolist(), strict=True))
