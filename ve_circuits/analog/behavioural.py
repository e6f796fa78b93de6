"""ngspice decks with behavioural sources (B-sources) for the smooth kinds and friction.

Force-current analogy for the mechanical part: a node's velocity is a node voltage, a
force a current.  A mass is a capacitor ``C = m`` to ground, a linear spring an inductor
``L = 1/k``, a linear dashpot a resistor ``R = 1/c``, a force source a current source
into its node a, a velocity source a voltage source.  The hydraulic part keeps its
topology (pressure = voltage, flow = current: a resistance ``R``, a compliance a
capacitor to ground, an inertance an inductor, pressure and flow sources) and a plunger
is two voltage-controlled current sources (a gyrator), as in
:mod:`ve_circuits.analog.hydraulic`.

The nonlinear kinds (laws as text in :mod:`ve_circuits.analog.bsource`):

* a nonlinear **dashpot** is ``B a b I={f(V(a,b))}``; a nonlinear **spring** is ``B a b
  I={f(V(xK))}`` where ``V(xK)`` is its stretch, the integral of ``V(a,b)`` on an
  auxiliary node (a unit capacitor charged by ``G 0 xK a b 1``, held by a 1e15 ohm leak
  so that it has a DC path: a time constant of 1e15 s); polynomials and tables (the
  engine's PCHIP cubics) are written exactly;
* a **quadratic orifice** is ``B a b I={Q(V(a,b))}``, exact with a laminar part;
  without one a laminar part ``2 sqrt(k dp_eps)`` is added (stated);
* a **gas chamber** is ``B c 0 V={p(V(wC))}`` behind a 0 V ammeter from its node;
  ``V(wC)``, the volume it has taken in, is the ammeter's current integrated on a unit
  capacitor (``F 0 wC vam 1``, 1e15 ohm leak);
* **Coulomb friction** ``Y`` is smoothed, ``B a b I={Fk tanh(V(a,b)/v_eps) + c V(a,b)}``:
  it cannot stick, so where the engine sticks it creeps at ``v_eps atanh(F/Fk)``
  (stated in the deck with ``v_eps``).  A static force above the kinetic one (``Fs >
  Fk``) is refused: the smoothed law holds no force above ``Fk`` at rest, so every
  stick phase the engine finds between ``Fk`` and ``Fs`` would become a slide;
* a **stop** ``G`` is its law exactly, ``B a b I={...}`` of its stretch (an auxiliary node
  as a spring's) and velocity: ``k`` times the penetration plus ``d`` times its rate past
  the gap, never pulling (``max(0, ...)``); its contact instants are not located as events
  but resolved by ngspice's step control (stated).

**Approximations, stated in the deck**: ngspice integrates with its own method and
tolerances (``.options`` below), not the smooth engine's Radau or the event engine's
exact events; the 1e15 ohm leaks; the orifice's added laminar part; the smoothed friction;
the stops' contacts not located.  Check valves, inerters, displacement and acceleration
sources are refused.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy as sp

from ve_circuits.analog.bsource import (
    DP_EPS,
    V_EPS,
    friction_expression,
    gas_expression,
    orifice_expression,
    orifice_regularisation,
    poly_expression,
    stop_expression,
    table_expression,
    wrap,
)
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import FRAME, Element, Netlist

__all__ = ["BehaviouralDeck", "behavioural_cross_check", "behavioural_deck",
           "default_behavioural_outputs", "needs_behavioural_deck"]

_LEAK = "1e15"


def needs_behavioural_deck(netlist: Netlist) -> bool:
    """True when the netlist has a smooth nonlinear element, a Coulomb friction or a stop (its
    deck is written here).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> needs_behavioural_deck(parse_netlist("M1 a 1\\nK1 a 0 poly=1,0,2"))
    True
    >>> needs_behavioural_deck(parse_netlist("M1 a 1\\nK1 a 0 9\\nY1 a 0 Fs=1"))
    True
    """
    return any(e.role in (Role.SMOOTH, Role.FRICTION, Role.STOP) for e in netlist.elements)


@dataclass(frozen=True)
class BehaviouralDeck:
    """A B-source deck: its ``text``, the outputs it writes (in order, to ``data_file``:
    time and value of each in turn) and the approximations it made (``notes``, also in
    its header)."""

    text: str
    outputs: tuple[str, ...]
    data_file: str
    notes: tuple[str, ...]


def _node(n: str) -> str:
    return "0" if n == FRAME else "n_" + re.sub(r"[^A-Za-z0-9_]", "_", n).lower()


def _float(x) -> float:
    return float(sp.sympify(x))


def _hydraulic(e: Element) -> bool:
    return e.kind.domain is Domain.HYDRAULIC


@dataclass
class _Writer:
    """The element lines, their notes and each element's own vectors, as they are written."""

    initial: dict[str, float]
    v_eps: float
    dp_eps: float
    notes: list[str]
    force: dict[str, str]  # element -> the ngspice expression of its force / flow
    used: set[str]  # the .ic names taken
    elements: Mapping[str, Element] = field(default_factory=dict)  # by name (a pressing spring)
    jump: float = 0.0  # the ramp a source's jump is written as (analogy.jump_ramp)

    def ic(self, key: str, default: float = 0.0) -> float:
        if key in self.initial:
            self.used.add(key)
            return self.initial[key]
        return default

    def nodes(self, e: Element) -> tuple[str, str]:
        return _node(e.a), _node(e.b) if len(e.nodes) > 1 else "0"

    def smooth(self, e: Element) -> list[str]:
        a, b = self.nodes(e)
        tag, args = e.source.kind, [_float(x) for x in e.source.args]
        name = e.name.lower()
        if e.kind.noun == "gas chamber":
            volume, (p0, n) = _float(e.value), args
            w = f"w_{name}"
            self.force[e.name] = f"i(vam_{name})"
            return [f"vam_{name} {a} c_{name} 0",
                    *wrap(f"B{e.name} c_{name} 0 V={{{gas_expression(volume, p0, n, f'V({w})')}}}"),
                    f"F{e.name} 0 {w} vam_{name} 1", f"C{e.name}w {w} 0 1 IC=0",
                    f"R{e.name}w {w} 0 {_LEAK}"]
        if tag == "ORIFICE":
            k, lam = _float(e.value), args[0]
            used = orifice_regularisation(k, lam, dp_eps=self.dp_eps)
            if used != lam:
                self.notes.append(
                    f"orifice {e.name} has no laminar part: the deck adds lam = {used:.3g} "
                    f"Pa*s/m^3 (2 sqrt(k dp_eps), dp_eps = {self.dp_eps:g} Pa): its flow is "
                    f"within sqrt({self.dp_eps:g} Pa/|dp|) of the quadratic law's")
            expr = orifice_expression(k, used, f"V({a},{b})")
            self.force[e.name] = expr
            return wrap(f"B{e.name} {a} {b} I={{{expr}}}")
        spring = e.kind.noun == "nonlinear spring"
        x = f"V(x_{name})" if spring else f"V({a},{b})"
        if tag == "POLY":
            expr = poly_expression(args, x, odd=not spring)
        elif tag == "TABLE":
            expr = table_expression(list(zip(args[0::2], args[1::2], strict=True)), x)
        else:
            raise e.location.error(f"{e.kind.noun} {e.name}: its law {tag} is not written",
                                   expected="poly= or table=")
        self.force[e.name] = expr
        lines = wrap(f"B{e.name} {a} {b} I={{{expr}}}")
        if spring:
            ic = f" IC={self.ic(f'x({e.name})')!r}"
            lines += [f"G{e.name} 0 x_{name} {a} {b} 1", f"C{e.name}x x_{name} 0 1{ic}",
                      f"R{e.name}x x_{name} 0 {_LEAK}"]
        return lines

    def friction(self, e: Element) -> list[str]:
        if e.source.normal is not None:
            return self._pressed_friction(e)
        a, b = self.nodes(e)
        fs, (fk, c) = _float(e.value), (_float(x) for x in e.source.args)
        if fk != fs:
            raise e.location.error(
                f"friction {e.name}: Fs = {fs:g} N > Fk = {fk:g} N is not written into a deck: "
                "the smoothed law Fk tanh(w/v_eps) holds no force above Fk at rest, so the "
                "stick phases with a force between Fk and Fs would become slides",
                expected="Fs = Fk (or simulate, which has exact stick/slip)")
        expr = friction_expression(fk, c, f"V({a},{b})", v_eps=self.v_eps)
        self.force[e.name] = expr
        self.notes.append(
            f"friction {e.name} smoothed: f = {fk:g} tanh(w / v_eps){f' + {c:g} w' if c else ''}"
            f" N with v_eps = {self.v_eps:g} m/s; it does not stick: where the exact law sticks"
            " (|force| < Fk) it creeps at w = v_eps atanh(force / Fk)")
        return [f"B{e.name} {a} {b} I={{{expr}}}"]

    def _pressed_friction(self, e: Element) -> list[str]:
        """``mu max(N, 0) tanh(w / v_eps) + c w`` with ``N`` the pressing spring's inductor
        current or the dashpot's ``c_D V(a, b)`` (the force with a dashpot's sign)."""
        a, b = self.nodes(e)
        mu, c = _float(e.value), _float(e.source.args[0])
        name, sign = e.source.normal
        other = self.elements[name]
        if other.kind.letter == "K":
            force = f"i(L{name})"
        else:
            oa, ob = self.nodes(other)
            force = f"{_float(other.value)!r}*V({oa},{ob})"
        expr = friction_expression(mu, c, f"V({a},{b})", v_eps=self.v_eps,
                                   normal=f"{'-' if sign < 0 else ''}{force}")
        self.force[e.name] = expr
        self.notes.append(
            f"friction {e.name} smoothed: f = {mu:g} max(N, 0) tanh(w / v_eps)"
            f"{f' + {c:g} w' if c else ''} N, N = {'-' if sign < 0 else ''}f({name}), with "
            f"v_eps = {self.v_eps:g} m/s; it does not stick: where the exact law sticks "
            "(|force| < mu N) it creeps at w = v_eps atanh(force / (mu N))")
        return wrap(f"B{e.name} {a} {b} I={{{expr}}}")

    def stop(self, e: Element) -> list[str]:
        a, b = self.nodes(e)
        k, (gap, d, sides) = _float(e.value), (_float(x) for x in e.source.args)
        name = e.name.lower()
        expr = stop_expression(k, d, gap, int(sides), f"V(x_{name})", f"V({a},{b})")
        self.force[e.name] = expr
        self.notes.append(f"stop {e.name}: its law exactly (it pushes only), but its contact "
                          "instants are not located: ngspice's step control resolves the kink "
                          "(the event engine locates them to 1e-12 s)")
        return [*wrap(f"B{e.name} {a} {b} I={{{expr}}}"), f"G{e.name} 0 x_{name} {a} {b} 1",
                f"C{e.name}x x_{name} 0 1 IC={self.ic(f'x({e.name})')!r}",
                f"R{e.name}x x_{name} 0 {_LEAK}"]

    def linear(self, e: Element) -> list[str]:
        a, b = self.nodes(e)
        letter, name = e.kind.letter, e.name
        if e.role is Role.GYRATOR:
            area = _float(e.value)
            ma, mb, ha, hb = (_node(n) for n in e.nodes)
            return [f"G{name}m {ma} {mb} {ha} {hb} {area!r}",
                    f"G{name}h {hb} {ha} {ma} {mb} {area!r}"]
        if e.kind.is_source and letter in ("F", "V", "P", "Q"):
            return [_source(e, a, b, self.jump)]
        inerter = letter == "B" and not _hydraulic(e)
        if e.kind.is_source or e.role is Role.SWITCH or inerter:
            raise e.location.error(
                f"{e.kind.noun} {e.name}: not written in a behavioural deck",
                expected="masses, springs, dashpots, force and velocity sources, the "
                "hydraulic R C L P Q, plungers, the smooth kinds, friction (Fs = Fk), stops")
        value = _float(e.value)
        hydraulic = _hydraulic(e)
        if letter in ("M", "C"):
            ic = self.ic(f"v({e.a})") if not hydraulic else 0.0
            return [f"C{name} {a} 0 {value!r} IC={ic!r}"]
        if letter in ("K", "L"):
            inductance = value if hydraulic else 1 / value
            force = value * self.ic(f"x({name})") if not hydraulic else 0.0
            force = self.ic(f"f({name})", force) if not hydraulic else 0.0
            self.force[name] = f"i(L{name})"
            return [f"L{name} {a} {b} {inductance!r} IC={force!r}"]
        if hydraulic:
            return [f"R{name} {a} {b} {value!r}"]
        return [f"R{name} {a} {b} {1 / value!r}"] if value else []


def _source(e: Element, a: str, b: str, jump: float) -> str:
    """A force or flow source into node a (``I b a``), a velocity or pressure source from
    a to b (``V a b``); DC, SIN, PULSE and PWL as SPICE writes them, a jump as a ramp of
    ``jump``."""
    from ve_circuits.analog.analogy import source_text

    spec = e.source
    if spec is not None and spec.kind not in ("DC", "SIN", "PULSE", "PWL"):
        raise e.location.error(f"{e.kind.noun} {e.name} ({spec.kind}): not written in a "
                               "behavioural deck", expected="DC, SIN, PULSE or PWL")
    text = source_text(e, numeric=True, jumps_as=jump)
    if spec is None or spec.kind == "DC":
        text = f"DC {_float(e.value)!r}"
    card = "I" if e.kind.letter in ("F", "Q") else "V"
    first, second = (b, a) if card == "I" else (a, b)
    return f"{card}{e.name} {first} {second} {text}"


def _initial(netlist: Netlist) -> dict[str, float]:
    """``.ic`` lines by their normal name: ``x(K1)``, ``f(K1)``, ``v(node)``."""
    out: dict[str, float] = {}
    for iv in netlist.initial:
        head, _, rest = iv.name.replace(" ", "").partition("(")
        inner = rest[:-1]
        key = f"{head.lower()}({inner.lower() if head.lower() == 'v' else inner.upper()})"
        out[key] = float(sp.sympify(iv.value).subs(netlist.defaults))
    return out


def default_behavioural_outputs(netlist: Netlist) -> list[str]:
    """The outputs a deck writes when none are asked for: every nonlinear spring's
    stretch, every orifice's and chamber's flow, every friction's and stop's force, and the
    velocity
    (or pressure) of every node.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> default_behavioural_outputs(parse_netlist("M1 a 1\\nK1 a 0 poly=1,0,2"))
    ['x(K1)', 'v(a)']
    """
    own = []
    for e in netlist.elements:
        if e.kind.noun == "nonlinear spring":
            own.append(f"x({e.name})")
        elif e.kind.noun in ("quadratic orifice", "gas chamber"):
            own.append(f"q({e.name})")
        elif e.role in (Role.FRICTION, Role.STOP):
            own.append(f"f({e.name})")
    hydraulic = {n for e in netlist.elements if _hydraulic(e) for n in e.nodes[:2]}
    if any(e.role is Role.GYRATOR for e in netlist.elements):
        hydraulic |= {n for e in netlist.elements if e.role is Role.GYRATOR
                      for n in e.nodes[2:]}
    nodes = sorted({n for e in netlist.elements for n in e.nodes} - {FRAME})
    return own + [f"{'p' if n in hydraulic else 'v'}({n})" for n in nodes]


def _vector(out: str, netlist: Netlist, force: dict[str, str]) -> str:
    """The ngspice expression of one output."""
    head, _, rest = out.replace(" ", "").partition("(")
    head, name = head.lower(), rest[:-1] if rest.endswith(")") else ""
    if head in ("v", "p") and name and "," not in name and not netlist.has_element(name):
        return f"V({_node(name.lower())})"
    e = netlist.element(name.upper()) if name and netlist.has_element(name) else None
    noun = e.kind.noun if e is not None else ""
    if e is not None and head == "x" and (noun == "nonlinear spring" or e.role is Role.STOP):
        return f"V(x_{e.name.lower()})"
    if e is not None and head == "x" and e.name in force and noun == "spring":
        return f"{force[e.name]}/{_float(e.value)!r}"  # i(LK1)/k
    if e is not None and head == "f" and e.name in force and e.kind.domain is Domain.MECHANICAL:
        return force[e.name]
    if e is not None and head == "q" and noun in ("quadratic orifice", "gas chamber"):
        return force[e.name]
    if e is not None and head == "p" and noun == "gas chamber":
        return f"V({_node(e.a)})"
    raise AnalysisError(f"output {out}: a behavioural deck writes v(node), p(node), x(K) of a "
                        "spring or x(G) of a stop, f(K), f(D), f(Y) or f(G) of a spring, "
                        "nonlinear dashpot, friction or stop, q(R) of an orifice, q(C) or "
                        "p(C) of a gas chamber")


def behavioural_deck(netlist: Netlist, *, t_end: float, dt: float,
                     outputs: Sequence[str] = (), data_file: str = "ve_circuits.data",
                     reltol: float = 1e-6, v_eps: float = V_EPS,
                     dp_eps: float = DP_EPS) -> BehaviouralDeck:
    """The ngspice deck of a netlist with smooth nonlinear elements or Coulomb friction.

    ``outputs`` (default :func:`default_behavioural_outputs`): ``v(node)``, ``p(node)``,
    ``x(K)``, ``x(G)``, ``f(K)``, ``f(D)``, ``f(Y)``, ``f(G)``, ``q(R)`` of an orifice,
    ``q(C)``/``p(C)`` of a gas chamber; ``wrdata`` writes them to ``data_file`` (time,
    then each output).
    ``v_eps`` [m/s]: friction's smoothing velocity; ``dp_eps`` [Pa]: an orifice with no
    laminar part is given ``lam = 2 sqrt(k dp_eps)``.

    Raises
    ------
    AnalysisError
        An electrical netlist, an output the deck does not write, an ``.ic`` it does not
        take, a bad step or smoothing.
    NetlistError
        An element the deck does not write (at its line).

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> deck = behavioural_deck(parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e4"),
    ...                         t_end=1.0, dt=0.01, outputs=["x(K1)"])
    >>> [line for line in deck.text.splitlines() if line.startswith("BK1")]
    ['BK1 n_a 0 I={(100.0*(V(x_k1)) + 10000.0*(V(x_k1))*(V(x_k1))*(V(x_k1)))}']
    """
    if netlist.domain is Domain.ELECTRICAL:
        raise AnalysisError("behavioural decks are written for mechanical and hydraulic "
                            "netlists only")
    if not (0 < dt <= t_end and t_end / dt <= 1e7):
        raise AnalysisError(f"--dt {dt:g} s and --t-end {t_end:g} s: need 0 < dt <= t_end "
                            "and at most 1e7 steps")
    if not (0 < v_eps < float("inf") and 0 < dp_eps < float("inf")):
        raise AnalysisError(f"v_eps {v_eps:g} m/s and dp_eps {dp_eps:g} Pa must be finite "
                            "and > 0")
    from ve_circuits.analog.analogy import jump_note, jump_ramp

    numeric = netlist.numeric()
    writer = _Writer(_initial(numeric), v_eps, dp_eps, [], {}, set(),
                     MappingProxyType({x.name: x for x in numeric.elements}),
                     jump_ramp(dt / 10))  # the deck's maximum step: dt / 10
    body: list[str] = []
    for e in numeric.elements:
        if e.role is Role.SMOOTH:
            body += writer.smooth(e)
        elif e.role is Role.FRICTION:
            body += writer.friction(e)
        elif e.role is Role.STOP:
            body += writer.stop(e)
        else:
            body += writer.linear(e)
    unused = sorted(set(writer.initial) - writer.used)
    if unused:
        raise AnalysisError(f".ic {unused[0]}: a behavioural deck takes x(K) or f(K) of a "
                            "spring and v(node) of a mass")
    note = jump_note(numeric, writer.jump)
    if note:
        writer.notes.append(note)
    outputs = tuple(outputs) or tuple(default_behavioural_outputs(numeric))
    vectors = [_vector(o, numeric, writer.force) for o in outputs]
    return _assemble(numeric, body, outputs, vectors, writer.notes, t_end=t_end, dt=dt,
                     data_file=data_file, reltol=reltol)


def _assemble(numeric: Netlist, body: list[str], outputs: tuple[str, ...],
              vectors: list[str], notes: list[str], *, t_end: float, dt: float,
              data_file: str, reltol: float) -> BehaviouralDeck:
    method = "gear" if any(e.role in (Role.FRICTION, Role.STOP) for e in numeric.elements) \
        else "trap"
    notes = [f"ngspice's own integration ({'Gear' if method == 'gear' else 'trapezoidal'}, "
             f"reltol {reltol:g}, at most {dt / 10:g} s a step), not ve_circuits' engine",
             "each nonlinear spring's and stop's stretch and each gas chamber's volume is the "
             "integral of its velocity or flow on a unit capacitor with a 1e15 ohm leak (a DC "
             "path)",
             *notes]
    names = [f"out{i}" for i in range(len(vectors))]
    probes: list[str] = []  # expressions of node voltages: a B-source on a node of its own
    lets: list[str] = []
    for name, vector in zip(names, vectors, strict=True):
        if vector.startswith("i(") or (vector.startswith("V(") and vector.count("(") == 1):
            lets += wrap(f"let {name} = {vector}")  # a node voltage or a branch current
        else:
            probes += wrap(f"B{name} o_{name} 0 V={{{vector}}}")
            lets.append(f"let {name} = V(o_{name})")
    lines = [f"* {numeric.source}: behavioural (B-source) deck written by ve_circuits",
             "* force-current analogy: velocity = node voltage, force = current; "
             "pressure = voltage, flow = current",
             "* approximations:", *[f"*   {n}" for n in notes], *body,
             *(["* output nodes, each driven by its output's expression"] if probes else []),
             *probes,
             f".options reltol={reltol:g} abstol=1e-15 vntol=1e-12 method={method}",
             ".control", f"tran {dt!r} {t_end!r} 0 {dt / 10!r} uic",
             *[f"* out{i} = {o}" for i, o in enumerate(outputs)], *lets]
    lines += ["set numdgt=15", f"wrdata {data_file} {' '.join(names) or 'V(0)'}", "quit",
              ".endc", ".end"]
    return BehaviouralDeck("\n".join(lines) + "\n", outputs, data_file, tuple(notes))


def _engine(netlist: Netlist, outputs: Sequence[str], t_end: float, dt: float):
    """ve_circuits' own response: the exact-event engine with friction or stops and no
    smooth kind, else the smooth one (which refuses friction or stops beside smooth kinds,
    saying that the two engines are not joined)."""
    roles = {e.role for e in netlist.elements}
    if Role.SMOOTH not in roles and roles & {Role.FRICTION, Role.STOP}:
        from ve_circuits.timedomain.netfriction import simulate_nonlinear

        return simulate_nonlinear(netlist, outputs=list(outputs), t_end=t_end, dt=dt)
    from ve_circuits.timedomain.netsmooth import simulate_smooth

    return simulate_smooth(netlist, outputs=list(outputs), t_end=t_end, dt=dt)


def behavioural_cross_check(netlist: Netlist, *, t_end: float, dt: float,
                            outputs: Sequence[str] = (), tolerance: float,
                            v_eps: float = V_EPS, dp_eps: float = DP_EPS
                            ) -> tuple[bool, str]:
    """Run the behavioural deck in ngspice and compare with ve_circuits' engine.

    Each output's largest difference over its range, from ``t = dt`` on (ngspice's first
    sample is after 0), must be within ``tolerance``; the samples at an input's jump
    (written as a ramp, :func:`~ve_circuits.analog.spice.at_jumps`) and within ``dt / 10``
    of an event of the exact-event engine (where its forces jump) are left out, and the
    report counts them.
    Returns ``(agrees, report)``; the report states the deck's approximations.

    Raises
    ------
    AnalysisError
        ngspice is missing, fails, or writes no table.
    ResourceError
        The inputs' breakpoints are more than a simulation's grid may hold (counted
        before ngspice runs).
    """
    import numpy as np

    from ve_circuits.analog.analogy import jump_ramp
    from ve_circuits.analog.spice import at_jumps
    from ve_circuits.timedomain.sources import input_jumps

    deck = behavioural_deck(netlist, t_end=t_end, dt=dt, outputs=outputs,
                            data_file="out.data", v_eps=v_eps, dp_eps=dp_eps)
    instants = input_jumps(netlist, t_end=t_end, dt=dt)  # (the grid counted before ngspice)
    mine = _engine(netlist, deck.outputs, t_end, dt)  # (a refusal before ngspice runs)
    data = _run(deck)
    ramp = jump_ramp(dt / 10)
    jumps = at_jumps(mine.t, instants, ramp)
    # a stick, slip or contact: the exact forces jump at the instant the engine located,
    # while the smoothed deck's pass through the jump within its step (dt / 10)
    events = sorted({float(e.time) for e in getattr(mine, "events", ())})
    at_events = at_jumps(mine.t, events, dt / 10, after=dt / 10) & ~jumps
    keep = (mine.t >= dt) & ~jumps & ~at_events
    head = f"ngspice (behavioural deck) against {mine.engine}"
    left = [f"{int(np.count_nonzero(jumps))} at the inputs' jumps (there the deck's "
            f"{ramp:.3g} s ramp stands for the jump)" if np.any(jumps) else "",
            f"{int(np.count_nonzero(at_events))} within {dt / 10:.3g} s of an event (there "
            "the exact forces jump, and the deck's smoothed ones pass through the jump)"
            if np.any(at_events) else ""]
    if any(left):
        head += f" (samples left out: {'; '.join(x for x in left if x)})"
    lines, agrees = [head + ":"], True
    for k, name in enumerate(mine.names):
        theirs = np.interp(mine.t[keep], data[:, 2 * k], data[:, 2 * k + 1])
        ours = mine.y[keep, k]
        rel = float(np.abs(theirs - ours).max() / max(np.ptp(ours), 1e-300))
        agrees &= rel <= tolerance
        lines.append(f"  {name}: largest difference {rel:.2e} of its range "
                     f"({'within' if rel <= tolerance else 'OUTSIDE'} {tolerance:g})")
    if not agrees:  # most often ngspice's own steps (at most dt / 10), whose error ~ dt^2
        lines.append(f"  ngspice's steps (at most dt/10) err as their square, or as the step "
                     f"itself at a stop's contact: rerun with --dt {dt / 10:g}; a difference "
                     "that does not shrink (about 100 times, at least 10) is a real one")
    lines += [f"  approximation: {n}" for n in deck.notes]
    return agrees, "\n".join(lines)


def _run(deck: BehaviouralDeck):
    """ngspice's table of the deck's outputs (time and value of each in turn)."""
    import subprocess
    import tempfile
    from pathlib import Path

    import numpy as np

    from ve_circuits.analog.spice import find_ngspice

    exe = find_ngspice()
    if exe is None:
        raise AnalysisError("--run needs ngspice, which is not installed")
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "deck.cir").write_text(deck.text)
        try:
            done = subprocess.run([exe, "-b", "deck.cir"], cwd=folder, capture_output=True,
                                  text=True, timeout=600, check=False)
        except subprocess.TimeoutExpired:
            raise AnalysisError("ngspice ran longer than 600 s on the deck") from None
        table = Path(folder) / deck.data_file
        log = done.stdout + done.stderr
        bad = [ln for ln in log.splitlines() if ln.lower().lstrip().startswith("error")]
        if done.returncode != 0 or bad or not table.exists():
            raise AnalysisError("ngspice failed on the behavioural deck: "
                                + "\n".join((bad or log.splitlines())[-6:]))
        return np.loadtxt(table, ndmin=2)
