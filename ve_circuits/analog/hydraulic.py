"""ngspice decks of netlists with hydraulic elements, plungers and check valves.

The analogy is force–current (mobility) for the mechanical part, and the
hydraulic part keeps its topology with pressure ↔ voltage, flow ↔ current:

==========================  ============================================  =================
netlist                     deck                                          value
==========================  ============================================  =================
mass ``M`` m                capacitor to ground                           ``C = m``
spring ``K`` k              inductor                                      ``L = 1/k``
dashpot ``D`` c             resistor                                      ``R = 1/c``
force ``F`` W (into a)      current source ``I b a``                      ``W``
velocity source ``V``       voltage source                                ``U``
resistance ``HR`` R         resistor                                      ``R``
compliance ``HC`` C         capacitor to ground                           ``C``
inertance ``HL`` I          inductor                                      ``L = I``
pressure ``HP`` P           voltage source                                ``P``
flow ``HQ`` Q (into a)      current source ``I b a``                      ``Q``
plunger ``HA`` A            two VCCS (``G``): ``I(MA->MB) = A V(HA,HB)``,  ``A``
                            ``I(HB->HA) = A V(MA,MB)`` (a gyrator)
check valve ``HV``          0 V ammeter, ``Popen`` source, switch ``S``   ``RON``, ``ROFF``
==========================  ============================================  =================

With velocity ↔ voltage and pressure ↔ voltage the plunger (``F = A Δp``,
``Q = A v``) is a **gyrator**: each side's current is set by the other side's
voltage, two voltage-controlled current sources.  With ``analogy="force-voltage"``
the mechanical part is its graph dual (force ↔ voltage, velocity ↔ current) and
the plunger an **ideal transformer**, a VCVS ``E`` with an ammeter plus a CCCS
``F`` (:mod:`ve_circuits.analog.transformer`); the hydraulic part is mapped
directly in both.

**Valves** are ngspice voltage-controlled switches ``S`` driven by their own
voltage after the opening pressure: open (``RON``) while ``p(IN) - p(OUT) -
Popen > 0``, shut (``ROFF``) otherwise, no hysteresis.  The approximation: an
ideal valve (no ``Ron``) gets ``RON = 1e-6`` times the smallest other
hydraulic resistance of the deck, and a valve with no leak ``ROFF = 1e6`` times
the largest; a leaking valve (``Roff``) gets its ``Roff`` in the switch, so
its shut flow is ``(Δp - Popen)/Roff`` instead of ``Δp/Roff`` (a difference of
``Popen/Roff``).  Expect agreement with ve_circuits to about 1e-5 of the
signal from the valve approximation, plus ngspice's time-step error at the
switching instants (tolerances in ``tests/analog/test_hydraulic_spice.py``).
"""

from __future__ import annotations

import math
import re
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from ve_circuits.analog.analogy import (
    deck_rise,
    format_value,
    ic_note,
    jump_note,
    jump_ramp,
    source_text,
    spice_reading,
)
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import KINDS, Domain, Role
from ve_circuits.netlist.outputs import parse_output
from ve_circuits.netlist.parser import FRAME, Element, Netlist

__all__ = ["HydraulicCheck", "HydraulicDeck", "hydraulic_analogue_text", "hydraulic_cross_check",
           "hydraulic_deck", "hydraulic_start_values", "needs_hydraulic_deck",
           "run_hydraulic_deck"]

_OPTIONS = "reltol=1e-6 abstol=1e-15 vntol=1e-6 chgtol=1e-18"


@dataclass(frozen=True)
class HydraulicDeck:
    """An ngspice deck of a netlist with hydraulic elements, plungers or valves.

    ``outputs`` are the netlist's output names, ``vectors`` the ngspice vector of
    each (``let``), written to ``data_file``; ``notes`` the approximations made.
    """

    text: str
    outputs: tuple[str, ...]
    vectors: tuple[str, ...]
    data_file: str
    t_end: float
    dt: float
    rise: float
    notes: tuple[str, ...]


def needs_hydraulic_deck(netlist: Netlist) -> bool:
    """True for a netlist with a hydraulic element, a plunger or a check valve.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> needs_hydraulic_deck(parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 1"))
    False
    """
    return netlist.domain is Domain.HYDRAULIC or any(
        e.kind.domain is Domain.HYDRAULIC or e.role is Role.GYRATOR for e in netlist.elements)


def _n(node: str) -> str:
    return FRAME if node == FRAME else re.sub(r"[^A-Za-z0-9_]", "_", node).lower()


def _resistances(numeric: Netlist) -> list[float]:
    out = []
    for e in numeric.elements:
        if e.kind.domain is Domain.HYDRAULIC and e.role is Role.DISSIPATOR:
            out.append(float(e.value))
        elif e.role is Role.SWITCH:
            if float(e.value) > 0:
                out.append(float(e.value))
            if float(e.source.args[1]) > 0:
                out.append(1 / float(e.source.args[1]))
    return out or [1.0]


def _source_value(e: Element, rise: float, jump: float | None = None) -> str:
    """A source's value field: a constant as a step ramped over ``rise``; a jump of a
    waveform as a ramp of ``jump`` (:func:`~ve_circuits.analog.analogy.jump_ramp`; None in
    an analogue's text, which keeps the netlist's waveform)."""
    if e.source is None or e.source.kind == "DC":
        return f"PWL(0 0 {rise:.6g} {format_value(e.value, numeric=True)})"
    return source_text(e, numeric=True, jumps_as=jump)


def _valve_lines(e: Element, r_small: float, r_large: float, notes: list[str]) -> list[str]:
    a, b = (_n(x) for x in e.nodes)
    name = e.name.lower()
    ron, (popen, goff) = float(e.value), (float(x) for x in e.source.args)
    if ron == 0:
        ron = 1e-6 * r_small
        notes.append(f"ideal valve {e.name}: RON = {ron:.3g} Pa*s/m^3 (1e-6 x the smallest "
                     "resistance)")
    if goff == 0:
        roff = 1e6 * r_large
        notes.append(f"leak-free valve {e.name}: ROFF = {roff:.3g} Pa*s/m^3 (1e6 x the largest "
                     "resistance)")
    else:
        roff = 1 / goff
        if popen:
            notes.append(f"valve {e.name} shut flows (dp - Popen)/Roff, not dp/Roff")
    return [f"* check valve {e.name}: ammeter, opening pressure, switch",
            f"vam_{name} {a} {name}_1 0",
            f"vpo_{name} {name}_1 {name}_2 {popen:.12g}",
            f"s_{name} {name}_2 {b} {name}_2 {b} sw_{name}",
            f".model sw_{name} sw(vt=0 vh=0 ron={ron:.12g} roff={roff:.12g})"]


#: (mechanical?, letter) -> (SPICE card, grounded, value inverted): the mechanical part in
#: the force-current (mobility) analogy (from the element table's rows), the hydraulic
#: part as it stands.
_STORES_AND_LOSSES = {
    **{(True, k.letter): (k.analogue[1].lower(), k.grounded, k.analogue_inverted[1])
       for k in KINDS if k.domain is Domain.MECHANICAL and k.analogue[1] and not k.is_source},
    (False, "R"): ("r", False, False), (False, "C"): ("c", True, False),
    (False, "L"): ("l", False, False),
}
#: (mechanical?, letter) -> (SPICE card, nodes reversed): through sources are current sources
#: from b to a, across sources voltage sources from a to b.
_SOURCE_CARDS = {(True, "F"): ("i", True), (True, "V"): ("v", False),
                 (False, "P"): ("v", False), (False, "Q"): ("i", True)}


def _element_lines(e: Element, rise: float, r_small: float, r_large: float,
                   notes: list[str], jump: float | None = None) -> list[str]:
    name = e.name.lower()
    nodes = [_n(x) for x in e.nodes]
    a, b = nodes[0], nodes[1] if len(nodes) > 1 else FRAME
    letter, role = e.kind.letter, e.role
    if role is Role.SWITCH:
        return _valve_lines(e, r_small, r_large, notes)
    if role is Role.GYRATOR:
        area = format_value(e.value, numeric=True)
        ma, mb, ha, hb = nodes
        return [f"* plunger {e.name}: force = A p(ha,hb) through the mechanical pair, flow "
                "A v(ma,mb) into ha",
                f"g_{name}_m {ma} {mb} {ha} {hb} {area}",
                f"g_{name}_h {hb} {ha} {ma} {mb} {area}"]
    key = (e.kind.domain is Domain.MECHANICAL, letter)
    if key in _STORES_AND_LOSSES:
        card, grounded, inverse = _STORES_AND_LOSSES[key]
        value = 1 / float(e.value) if inverse else float(e.value)
        return [f"{card}_{name} {a} {'0' if grounded else b} {value:.12g}"]
    if key in _SOURCE_CARDS:
        card, reversed_nodes = _SOURCE_CARDS[key]
        first, second = (b, a) if reversed_nodes else (a, b)
        return [f"{card}_{name} {first} {second} {_source_value(e, rise, jump)}"]
    raise e.location.error(f"{e.kind.noun} {e.name} has no element in the hydraulic deck",
                           expected="M K D F V and the hydraulic elements, plungers, valves")


def _across(a: str, b: str) -> str:
    a, b = _n(a), _n(b)
    if b == FRAME:
        return f"v({a})"
    return f"(v({a})-v({b}))" if a != FRAME else f"(-v({b}))"


def _through(numeric: Netlist, name: str, port: int) -> str:
    e = numeric.element(name)
    n = e.name.lower()
    role = e.role
    if role is Role.SWITCH:
        return f"i(vam_{n})"
    if role is Role.GYRATOR:
        pair = e.nodes[:2] if port == 1 else e.nodes[2:]
        return f"{float(e.value):.12g}*{_across(*pair)}"
    if role is Role.DISSIPATOR:
        coef = float(e.value) if e.kind.domain is Domain.MECHANICAL else 1 / float(e.value)
        return f"{coef:.12g}*{_across(e.a, e.b)}"
    if role is Role.T_STORE:
        return f"i(l_{n})"
    if role is Role.A_SOURCE:
        return f"(-i(v_{n}))"  # ngspice's i(V) flows into the + node: minus, out of it
    raise AnalysisError(f"f()/q() of {e.kind.noun} {e.name} is not written to the deck "
                        "(ask for a node's motion or pressure, or a resistance's flow)")


def _vector(numeric: Netlist, output: str) -> str:
    out = parse_output(output, numeric)
    if out.variable == "across":
        expr = _across(out.a, out.b)
        if out.order == -1:
            return f"integ({expr})"
        if out.order == 1:
            return f"deriv({expr})"
        return expr
    return _through(numeric, out.element, out.port)


@dataclass(frozen=True)
class _Circuit:
    head: list[str]
    body: list[str]
    notes: list[str]
    saves: list[str]
    across: dict[str, str]  # force-voltage: a mechanical element's velocity (its dual's current)
    through: dict[str, str]  # ... and its force (its dual's voltage)

    def vector(self, numeric: Netlist, output: str) -> str:
        if not self.across:  # force-current: every node a voltage
            return _vector(numeric, output)
        out = parse_output(output, numeric)
        if out.unit == "N":  # a mechanical element's force
            return self.through[out.element]
        if out.variable == "through" and out.port == 1:  # q(plunger) = A v(ma, mb)
            e = numeric.element(out.element)
            return f"{float(e.value):.12g}*{self.across[e.name]}"
        if out.unit in ("m", "m/s", "m/s^2"):
            from ve_circuits.analog.transformer import node_velocity

            expr = node_velocity(numeric, self.across, out.a, out.b)
            return {-1: f"integ({expr})", 1: f"deriv({expr})"}.get(out.order, expr)
        return _vector(numeric, output)


_HOW = {"force-current": [
    "* Written by ve_circuits.  force-current (mobility) analogy for the mechanical part:",
    "* velocity <-> voltage, force <-> current; hydraulic part: pressure <-> voltage,",
    "* flow <-> current (topology kept).  Plungers: two VCCS (a gyrator).  Valves:",
    "* voltage-controlled switches.  Approximations:"], "force-voltage": [
    "* Written by ve_circuits.  force-voltage (impedance) analogy for the mechanical part:",
    "* force <-> voltage, velocity <-> current, its graph dual (faces become nodes d_n1 ...);",
    "* hydraulic part: pressure <-> voltage, flow <-> current (topology kept).  Plungers:",
    "* an ideal transformer, VCVS E + CCCS F.  Valves: voltage-controlled switches.",
    "* Approximations:"]}


def _circuit(numeric: Netlist, rise: float, analogy: str = "force-current",
             jump: float | None = None) -> _Circuit:
    """The header comment, the element lines and the approximations of a netlist's circuit."""
    resist = _resistances(numeric)
    notes: list[str] = []
    body: list[str] = []
    across: dict[str, str] = {}
    through: dict[str, str] = {}
    saves: list[str] = []
    if analogy == "force-voltage":
        from ve_circuits.analog.transformer import dual_mechanical_lines

        body, across, through, saves = dual_mechanical_lines(
            numeric, rise, partial(_source_value, jump=jump), _n)
    elif analogy != "force-current":
        raise AnalysisError(f"unknown analogy {analogy!r} (expected force-voltage or "
                            "force-current)")
    for e in numeric.elements:
        if analogy == "force-voltage" and e.role is Role.GYRATOR:
            ha, hb = (_n(x) for x in e.nodes[2:])
            body.append(f"f_{e.name.lower()} {hb} {ha} vam_{e.name.lower()} "
                        f"{float(e.value):.12g}")
        elif analogy == "force-current" or e.kind.domain is Domain.HYDRAULIC:
            body += _element_lines(e, rise, min(resist), max(resist), notes, jump)
    if jump is None:  # the analogue's text: the netlist's waveforms, and what SPICE reads
        notes += spice_reading(numeric)
    elif note := jump_note(numeric, jump):
        notes.append(note)
    head = [f"* ngspice deck of {numeric.source}: {numeric.title}", *_HOW[analogy],
            *[f"*   {n}" for n in notes or ["none"]]]
    return _Circuit(head, body, notes, saves, across, through)


def hydraulic_analogue_text(netlist: Netlist, *, analogy: str = "force-current",
                            values: dict[str, object] | None = None) -> str:
    """The electrical analogue of a netlist with hydraulic elements, plungers or valves, as
    SPICE text (no analysis card; constants written as DC values).

    :mod:`ve_circuits.analog.readback` reads it back into the netlist (``ve-circuits
    analog --electrical``, ``ve-circuits check``); its header says ``(domain=electrical)``.

    Raises
    ------
    NetlistError
        An element with no circuit line (a displacement or acceleration source), or a
        parameter with no number.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 10\\nR1 a b 1e9\\nC1 b 1e-10")
    >>> print(hydraulic_analogue_text(net).splitlines()[-4:])
    ['v_p1 a 0 10', 'r_r1 a b 1000000000', 'c_c1 b 0 1e-10', '.end']
    """
    numeric = netlist.numeric(values)
    circuit = _circuit(numeric, 0.0, analogy)
    head = [f"* electrical analogue of {numeric.source}: {numeric.title}", *circuit.head[1:],
            *ic_note(numeric),
            "* ve_circuits reads this file as an electrical netlist (domain=electrical) and"
            " maps it back",
            "* with 've-circuits analog --electrical'; no '.domain' card (SPICE does not know"
            " it)."]
    body = [re.sub(r"PWL\(0 0 0 ([^ )]+)\)$", r"\1", line) for line in circuit.body]
    return "\n".join([*head, f".title {numeric.title} (electrical analogue)", *body, ".end"]) \
        + "\n"


def hydraulic_start_values(numeric: Netlist, outputs: Sequence[str] = (), *,
                           analogy: str = "force-current"
                           ) -> tuple[dict[str, float], tuple[float, ...]]:
    """The netlist's ``.ic`` start in its deck: the ``IC=`` of each store's line, by the
    line's element name (force-current: a mass's or compliance's capacitor its velocity
    or pressure, a spring's or inertance's inductor its force or flow; force-voltage: the
    mechanical part's dual, a mass's inductor its velocity, a spring's capacitor its
    force, the hydraulic part as in force-current), and what each of
    ``outputs`` that the deck integrates (a displacement: ``integ`` of a velocity) held at
    t = 0; from the start the engine that runs the netlist makes (the valve engine's
    :meth:`~ve_circuits.timedomain.netswitches.SwitchNetwork.start`, else the linear
    engine's :func:`~ve_circuits.timedomain.initial.initial_state`).  Until the sixteenth
    session such decks started from rest whatever the ``.ic`` lines said.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 2\\nK1 top 0 100\\nHA1 top 0 h 0 0.01\\n"
    ...                     "HC1 h 0 1e-9\\n.ic x(K1)=0.01 v(top)=0.2")
    >>> hydraulic_start_values(net, ["x(top)"])
    ({'c_m1': 0.2, 'l_k1': 1.0, 'c_hc1': 0.0}, (0.01,))
    """
    wanted: dict[str, str] = {}  # deck element -> the quantity its IC= is
    for e in numeric.elements:
        key = (e.kind.domain is Domain.MECHANICAL, e.kind.letter)
        if key not in _STORES_AND_LOSSES or _STORES_AND_LOSSES[key][0] not in ("c", "l"):
            continue
        card = _STORES_AND_LOSSES[key][0]
        if key[0] and analogy == "force-voltage":  # the dual: its own card, the same names
            card = e.kind.analogue[0].lower()
        across = (card == "c") == (analogy == "force-current" or not key[0])
        ends = f"{e.a}" if e.b == FRAME else f"{e.a},{e.b}"
        if across:  # a velocity (a mass's, an inerter's) or a compliance's pressure
            wanted[f"{card}_{e.name.lower()}"] = f"{'v' if key[0] else 'p'}({ends})"
        else:  # a spring's force or an inertance's flow
            wanted[f"{card}_{e.name.lower()}"] = f"{'f' if key[0] else 'q'}({e.name})"
    parsed = [parse_output(o, numeric) for o in outputs]
    integrated = [o.name for o in parsed if o.variable == "across" and o.order == -1]
    from ve_circuits.timedomain.engines import start_outputs

    value = start_outputs(numeric, list(dict.fromkeys([*wanted.values(), *integrated])))
    return ({name: value[q] for name, q in wanted.items()},
            tuple(value[o.name] if o.name in integrated else 0.0 for o in parsed))


def hydraulic_deck(netlist: Netlist, *, t_end: float, dt: float, outputs: Sequence[str],
                   analogy: str = "force-current", data_file: str = "ve_circuits.data",
                   values: dict[str, object] | None = None) -> HydraulicDeck:
    """An ngspice deck of a mechanical/hydraulic netlist (force–current for the mechanical part).

    Parameters
    ----------
    netlist : a netlist with numbers for every parameter (or ``values``).
    t_end, dt : ``.tran`` stop time and largest step [s].
    outputs : output names of the netlist (``x(top)``, ``p(c)``, ``q(HR1)``, ``q(HV1)`` ...).
    data_file : the file ``wrdata`` writes.

    Raises
    ------
    AnalysisError
        A bad ``t_end``/``dt``, no outputs, or an output the deck cannot write.
    NetlistError
        An element with no deck line (a displacement or acceleration source).  (The
        netlist's ``.ic`` start is written as ``IC=`` on the stores,
        :func:`hydraulic_start_values`; until the sixteenth session every such deck
        started from rest without a word.)

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 2\\nF1 top 0 100\\nHA1 top 0 h 0 0.01\\nHR1 h 0 1e9")
    >>> deck = hydraulic_deck(net, t_end=1, dt=1e-3, outputs=["v(top)"])
    >>> [line for line in deck.text.splitlines() if line.startswith("g_")]
    ['g_ha1_m top 0 h 0 0.01', 'g_ha1_h 0 h top 0 0.01']
    """
    if not (math.isfinite(t_end) and t_end > 0 and math.isfinite(dt) and 0 < dt <= t_end):
        raise AnalysisError(f"t_end and dt must be positive times with dt <= t_end, got "
                            f"{t_end!r}, {dt!r}")
    if t_end / dt > 5e7:
        raise AnalysisError(f"t_end/dt = {t_end / dt:.3g} time steps is too many for a deck")
    if not outputs:
        raise AnalysisError("no outputs to write")
    numeric = netlist.numeric(values)
    names = tuple(parse_output(o, numeric).name for o in outputs)
    rise = deck_rise(t_end, dt)
    circuit = _circuit(numeric, rise, analogy, jump_ramp(dt))
    head, body, notes = circuit.head, circuit.body, circuit.notes
    offsets = (0.0,) * len(names)
    if numeric.initial:
        start, offsets = hydraulic_start_values(numeric, names, analogy=analogy)
        body = [f"{line} IC={start[line.split()[0]]!r}" if line.split()[0] in start
                else line for line in body]
        head = [*head, "* The netlist's .ic start: IC= on every store (inductors and "
                "capacitors) with '.tran ... uic'; a displacement adds its start."]
    vectors = tuple(f"out{i}" for i in range(len(names)))
    inner = {f"{e.name.lower()}_{k}" for e in numeric.elements if e.role is Role.SWITCH
             for k in (1, 2)}  # a valve's inner nodes: set by its Popen source
    nodes = sorted({line.split()[k] for line in body if line[:1] in "clrgivsef"
                    for k in (1, 2)} - {FRAME} - inner)
    lines = [*head, f".title {numeric.title}", *body,
             f".options {_OPTIONS}",
             f".tran {dt:.12g} {t_end:.12g} 0 {dt:.12g} uic"]
    if nodes:
        lines.append(".ic " + " ".join(f"v({n})=0" for n in nodes))
    lines += ["* outputs: " + ", ".join(f"{v} = {n}" for v, n in zip(vectors, names,
                                                                      strict=True)),
              ".control"]
    if circuit.saves:
        lines.append("save all " + " ".join(circuit.saves))
    lines.append("run")
    lines += [f"let {v} = {circuit.vector(numeric, n)}" + (f" + ({x!r})" if x else "")
              for v, n, x in zip(vectors, names, offsets, strict=True)]
    lines += ["set wr_singlescale", "set wr_vecnames", f"wrdata {data_file} {' '.join(vectors)}",
              "quit 0", ".endc", ".end"]
    return HydraulicDeck("\n".join(lines) + "\n", names, vectors, data_file, float(t_end),
                         float(dt), rise, tuple(notes))


def run_hydraulic_deck(deck: HydraulicDeck, *, ngspice: str | None = None,
                       timeout: float = 300.0) -> tuple[np.ndarray, np.ndarray]:
    """Run the deck in ngspice; the times (N,) and outputs (N, p).

    Raises
    ------
    AnalysisError
        ngspice is missing, fails or writes no data.
    """
    from ve_circuits.analog.spice import find_ngspice

    exe = ngspice or find_ngspice()
    if exe is None:
        raise AnalysisError("ngspice is not installed (no 'ngspice' on PATH)")
    with tempfile.TemporaryDirectory(prefix="ve_circuits_hyd_") as folder:
        Path(folder, "deck.cir").write_text(deck.text, encoding="utf-8")
        try:
            done = subprocess.run([exe, "-b", "deck.cir"], cwd=folder, capture_output=True,
                                  text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            raise AnalysisError(f"ngspice did not finish within {timeout:g} s") from None
        data = Path(folder, deck.data_file)
        log = done.stdout + done.stderr
        bad = [ln for ln in log.splitlines() if ln.lower().startswith("error")]
        if done.returncode != 0 or bad or not data.is_file():
            raise AnalysisError("ngspice failed:\n" + "\n".join((bad or log.splitlines())[-8:]))
        table = np.loadtxt(data, skiprows=1, ndmin=2)
    keep = np.concatenate((np.diff(table[:, 0]) > 0, [True]))
    return table[keep, 0], table[keep, 1:]


@dataclass(frozen=True)
class HydraulicCheck:
    """ngspice against ve_circuits on ve_circuits' grid (ngspice interpolated linearly).

    ``deviation[i] = max |y_ngspice - y_ve|`` and ``peak[i] = max |y_ve|`` of output ``i``.
    """

    deck: HydraulicDeck
    t: np.ndarray
    ngspice: np.ndarray
    reference: np.ndarray
    deviation: tuple[float, ...]
    peak: tuple[float, ...]

    def relative(self) -> tuple[float, ...]:
        return tuple(d / p if p else d for d, p in zip(self.deviation, self.peak, strict=True))


def hydraulic_cross_check(netlist: Netlist, *, t_end: float, dt: float,
                          outputs: Sequence[str], analogy: str = "force-current",
                          ngspice: str | None = None) -> HydraulicCheck:
    """Run the deck in ngspice and compare with ve_circuits' own simulation (from the
    netlist's start: rest, or its ``.ic`` lines).

    Valves: :func:`ve_circuits.timedomain.netswitches.simulate_switches`; else
    :func:`ve_circuits.timedomain.timeresponse.simulate`.

    Raises
    ------
    AnalysisError
        As :func:`hydraulic_deck` and :func:`run_hydraulic_deck`.
    """
    from ve_circuits.analog.spice import at_jumps
    from ve_circuits.timedomain.netswitches import has_switches, simulate_switches
    from ve_circuits.timedomain.sources import input_jumps
    from ve_circuits.timedomain.timeresponse import simulate

    deck = hydraulic_deck(netlist, t_end=t_end, dt=dt, outputs=outputs, analogy=analogy)
    numeric = netlist.numeric()
    jumps = input_jumps(numeric, t_end=t_end, dt=dt)  # (the grid counted before ngspice runs)
    t_sp, y_sp = run_hydraulic_deck(deck, ngspice=ngspice)
    if has_switches(numeric):
        ref = simulate_switches(numeric, outputs=list(deck.outputs), t_end=t_end, dt=dt)
    else:
        ref = simulate(numeric, outputs=list(deck.outputs), t_end=t_end, dt=dt)
    # after the constant sources' ramp at 0, and away from the inputs' jumps' ramps
    keep = (ref.t >= 10 * deck.rise) & ~at_jumps(ref.t, jumps, jump_ramp(dt))
    t, y_ref = ref.t[keep], ref.y[keep]
    y = np.column_stack([np.interp(t, t_sp, y_sp[:, j]) for j in range(y_sp.shape[1])])
    dev = tuple(float(np.max(np.abs(y[:, j] - y_ref[:, j]))) for j in range(y.shape[1]))
    peak = tuple(float(np.max(np.abs(y_ref[:, j]))) for j in range(y.shape[1]))
    return HydraulicCheck(deck, t, y, y_ref, dev, peak)
