"""Netlist records and the parser that builds them.

A netlist is SPICE-flavoured text, one element per line (see ``docs/netlist.md``).
:func:`parse_netlist` turns text into an immutable :class:`Netlist`: subcircuits
are flattened, ``.include`` files are read, parameters become sympy symbols
(numbers given with ``.param`` are their defaults) and every element remembers
the file and line it came from.
"""

from __future__ import annotations

import functools
import math
import numbers
import re
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from types import MappingProxyType

from ve_circuits._gc import paused_gc
from ve_circuits._lazy import lazy_module
from ve_circuits.checks import check_mapping
from ve_circuits.errors import InputFileError, NetlistError
from ve_circuits.netlist.elements import (
    NONLINEAR_ROLES,
    Domain,
    ElementKind,
    Role,
    kind_of_name,
    letters,
    node_domains,
    smooth_kind,
)
from ve_circuits.safeio import read_input

__all__ = [
    "FRAME",
    "Element",
    "InitialValue",
    "Location",
    "Netlist",
    "SourceSpec",
    "parse_netlist",
    "parse_plain",
    "read_netlist",
    "read_plain_netlist",
]

# sympy and the expression language are loaded on first use: a netlist of plain numbers
# read by parse_plain (simulate's fast path) needs neither (tests/cli/test_startup.py).
sp = lazy_module("sympy")
_expr = lazy_module("ve_circuits.netlist.expr")

#: The reference node: the fixed frame (mechanical) or ground (electrical).
FRAME = "0"
_FRAME_ALIASES = {"0", "gnd"}

# ASCII only, and no "." in names written in a netlist: the dot joins a
# subcircuit instance to what is inside it (X1.K1, x1.mid), so a top-level
# node called "x1.mid" would silently short to the inside of X1.
_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_PARAM_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NODE_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_\-]*")
_SUBCKT_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_\-]*")
# Function names and pi are the expression language's; s is the Laplace
# variable and t is time in the analyses, so a parameter must not take them.
#: Files shipped with the package, named ``ve:NAME`` in ``.include``/``.lib``.
_SHIPPED = Path(__file__).resolve().parent.parent / "materials"
_SHIPPED_FILES = ("models.lib",)
#: A number with SPICE's milli suffix written as a capital M (``10M``, ``2.5e3M``).
_MILLI = re.compile(r"(?<![\w.])(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)M(?![A-Za-z_\d])")
_RESERVED = {"pi", "sqrt", "exp", "log", "sin", "cos", "s", "t"}
_WAVEFORMS = {"SIN": (3, 6), "PULSE": (2, 7), "PWL": (2, None), "CSV": (1, 1), "EXP": (6, 6),
              "SFFM": (5, 5)}
#: A flattened netlist may have at most this many elements (nested subcircuits
#: multiply: ten instances of ten instances of ... explode quickly).
MAX_ELEMENTS = 100_000
# Controlled sources and switches of the analogue decks of plungers and valves: not
# network elements here; ve_circuits.analog.readback maps such a deck back.
_CONTROLLED = {"E": "voltage-controlled voltage source", "F": "current-controlled current "
               "source", "G": "voltage-controlled current source", "S": "voltage-controlled "
               "switch"}
_READ_BACK = ("an electrical netlist here holds R L C V I and X only, so the state space, "
              "transfer functions and simulation do not take this deck; 've-circuits analog "
              "--electrical --analogy force-current|force-voltage FILE' maps an analogue deck "
              "of plungers (G pairs, or E + ammeter + F) and valves (S) back to its mechanical "
              "and hydraulic netlist, which they do take, and 've-circuits check FILE' reads it")
# Control characters other than tab: a sign of a binary or corrupted file.
_CONTROL_RE = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
_TEXT_LIMIT = 240  # characters of a line shown in an error message
# Analysis cards a SPICE deck may carry; an electrical netlist ignores them.
_SPICE_ANALYSIS = {".tran", ".ac", ".dc", ".op", ".print", ".plot", ".probe", ".options",
                   ".option", ".ic", ".save", ".meas", ".measure", ".temp", ".nodeset"}


@dataclass(frozen=True)
class Location:
    """Where a piece of netlist text came from."""

    source: str
    line: int
    text: str
    via: str = ""  # "X1 at a.net:7" for lines expanded from a subcircuit

    def error(self, message: str, expected: str | None = None) -> NetlistError:
        """A :class:`NetlistError` pointing at this location."""
        if self.via:
            message = f"{message} [in subcircuit instance {self.via}]"
        text = self.text.strip()
        if len(text) > _TEXT_LIMIT:  # a 100 kB line would drown the message
            text = text[: _TEXT_LIMIT - 4] + " ..."
        return NetlistError(message, source=self.source, line=self.line, text=text,
                            expected=expected)

    def __str__(self) -> str:
        return f"{self.source}:{self.line}"


@dataclass(frozen=True)
class SourceSpec:
    """What a source applies: a constant (step at t = 0) or a SPICE waveform.

    ``kind`` is ``"DC"``, ``"SIN"``, ``"PULSE"``, ``"PWL"`` or ``"CSV"``; ``args``
    are sympy expressions in SPICE's argument order; ``path`` is the resolved
    CSV file for ``"CSV"``.  A friction pressed by another element's force
    (``N=f(K2)``) carries that element's name and the sign written in ``normal``.
    """

    kind: str
    args: tuple[sp.Expr, ...] = ()
    path: Path | None = None
    normal: tuple[str, int] | None = None

    def substitute(self, values: Mapping[sp.Symbol, sp.Expr]) -> SourceSpec:
        """The same waveform with ``values`` substituted into its arguments."""
        args = tuple(sp.sympify(a).subs(values, simultaneous=True) for a in self.args)
        return replace(self, args=args)


@dataclass(frozen=True)
class InitialValue:
    """One ``.ic`` assignment: ``x(top)=0.1``, ``v(top)=0``, ``f(K1)=2`` or ``x(K1)=0.01``.

    ``name`` is the quantity as written, without spaces (nodes lower-case,
    element names upper-case); ``value`` a sympy expression (parameters allowed).
    """

    name: str
    value: sp.Expr
    location: Location


_IC_RE = re.compile(r"([A-Za-z]+)\(\s*([^()]+?)\s*\)")


@dataclass(frozen=True)
class Element:
    """One element of a flattened netlist.

    ``name`` is upper-case and unique (``X1.K1`` for an element of subcircuit
    instance ``X1``); ``nodes`` are lower-case, the frame is ``"0"``; ``value``
    is the element's value as a sympy expression (for a source, its DC value
    or waveform in ``source``).
    """

    name: str
    kind: ElementKind
    nodes: tuple[str, ...]
    value: sp.Expr
    location: Location
    source: SourceSpec | None = None

    @property
    def role(self) -> Role:
        return self.kind.role

    @property
    def a(self) -> str:
        return self.nodes[0]

    @property
    def b(self) -> str:
        return self.nodes[1] if len(self.nodes) > 1 else FRAME


@dataclass(frozen=True)
class Netlist:
    """An immutable, flattened netlist.

    Attributes
    ----------
    title : the ``.title`` text, or the source name.
    domain : mechanical or electrical.
    elements : the elements, in file order.
    defaults : numeric default of every parameter given a number by ``.param``.
    symbols : every parameter symbol an element value uses, by name.
    source : the file (or ``<string>``) the netlist was read from.
    warnings : things worth saying that do not stop the analysis.
    initial : the ``.ic`` initial conditions, in file order.
    """

    title: str
    domain: Domain
    elements: tuple[Element, ...]
    defaults: Mapping[sp.Symbol, sp.Rational]
    symbols: Mapping[str, sp.Symbol]
    source: str
    warnings: tuple[str, ...] = ()
    initial: tuple[InitialValue, ...] = ()
    _index: Mapping[str, Element] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", MappingProxyType({e.name: e for e in self.elements}))

    def element(self, name: str) -> Element:
        """The element called ``name`` (case-insensitive); ``KeyError`` if none."""
        return self._index[name.upper()]

    def has_element(self, name: str) -> bool:
        return name.upper() in self._index

    @functools.cached_property
    def nodes(self) -> tuple[str, ...]:
        """All node names, the frame first, then in order of appearance (computed once:
        the assembly asks a dozen times)."""
        seen: dict[str, None] = {FRAME: None}
        for element in self.elements:
            for node in (*element.nodes, FRAME) if element.role is Role.A_STORE else element.nodes:
                seen.setdefault(node, None)
        return tuple(seen)

    @functools.cached_property
    def dangling(self) -> Mapping[str, Element]:
        """Nodes (other than the frame) touched by exactly one element, with that element
        (computed once: every output asked for checks it, and a 2,000-mass ladder's
        default outputs are 2,000 of them).

        >>> net = parse_netlist("M1 a 1\\nK1 a b 4\\nF1 a 0 1")
        >>> {node: e.name for node, e in net.dangling.items()}
        {'b': 'K1'}
        """
        touching: dict[str, list[Element]] = {}
        for element in self.elements:
            for node in {*element.nodes, element.b}:
                touching.setdefault(node, []).append(element)
        return MappingProxyType({n: els[0] for n, els in touching.items()
                                 if n != FRAME and len(els) == 1})

    @functools.cached_property
    def node_set(self) -> frozenset[str]:
        """:attr:`nodes` as a set, for membership (computed once)."""
        return frozenset(self.nodes)

    @functools.cached_property
    def domains(self) -> Mapping[str, Domain]:
        """The domain of every node but the frame (:func:`node_domains`, computed once; a
        netlist whose nodes join two domains raises its ``ValueError`` on every ask)."""
        return MappingProxyType(node_domains(self.elements)[0])

    @property
    def sources(self) -> tuple[Element, ...]:
        return tuple(e for e in self.elements if e.kind.is_source)

    @property
    def free_symbols(self) -> frozenset[sp.Symbol]:
        """Parameter symbols with no numeric default."""
        return frozenset(s for s in _used_symbols(self.elements) if s not in self.defaults)

    def _symbol(self, name: str) -> sp.Symbol:
        symbol = self.symbols.get(name)
        if symbol is None:
            known = ", ".join(sorted(self.symbols)) or "none"
            raise KeyError(f"no parameter {name!r} in {self.source} (parameters: {known})")
        return symbol

    @paused_gc
    def with_values(self, values: Mapping[str, object]) -> Netlist:
        """A new netlist with the named parameters replaced by numbers.

        ``values`` maps parameter names to numbers (or numeric strings such as
        ``"2.5k"``, ``"-4"`` or ``"2*pi"``; numpy scalars too).  A ``values``
        that is not a mapping of str raises ``TypeError``.  Unknown names raise ``KeyError``
        naming the known ones; a value that is not a number raises
        :class:`NetlistError`, and so does a value that makes an element's
        value non-positive (mass, stiffness, damping ...) or not finite, at
        that element's line.

        >>> net = parse_netlist(".param k=4\\nK1 a 0 k\\nF1 a 0 1")
        >>> net.with_values({"k": 2}).element("K1").value
        2
        """
        check_mapping(values, "Netlist.with_values")
        if not values and not self.symbols and not self.defaults:
            return self  # nothing to substitute: its values passed the checks when read
        subs: dict[sp.Symbol, sp.Expr] = {}
        for name, raw in values.items():
            subs[self._symbol(name)] = _to_number(raw, name, self.source)
        # Floats of every known number, to check each value before the exact
        # substitution: sympy would compute 2**k for k = 1e10 exactly.
        known = {**self.defaults, **subs}
        env = {sym: _expr.approximate(val) for sym, val in known.items()}
        sizes = {sym: _expr.exact_digits(val) for sym, val in known.items()}
        elements = []
        # A value met before with the same kind passed the same checks and gives the same
        # number: a 6,000-element ladder has three distinct values.
        done: dict[tuple, sp.Expr] = {}
        for element in self.elements:
            key = (element.kind, type(element.value), element.value)
            if element.source is None and key in done:
                elements.append(replace(element, value=done[key]))
                continue
            _check_size(element, sizes)
            _check_value(element.kind, element.value, element.location, env, name=element.name)
            if element.source is not None:
                for arg in element.source.args:
                    _check_value(element.kind, arg, element.location, env, argument=True,
                                 name=element.name)
            value = sp.sympify(element.value).xreplace(subs)  # numbers: exact, fast
            source = element.source.substitute(subs) if element.source else None
            if source is None:
                done[key] = value
            elements.append(replace(element, value=value, source=source))
        defaults = {s: v for s, v in self.defaults.items() if s not in subs}
        symbols = {n: s for n, s in self.symbols.items() if s not in subs}
        initial = tuple(replace(v, value=sp.sympify(v.value).xreplace(subs))
                        for v in self.initial)
        return replace(self, elements=tuple(elements), defaults=MappingProxyType(defaults),
                       symbols=MappingProxyType(symbols), initial=initial)

    def substitute(self, expressions: Mapping[str, sp.Expr]) -> Netlist:
        """A new netlist with parameters replaced by sympy expressions (simultaneously).

        For symbolic work in Python, e.g. a parameter mapping between two models;
        symbols in the expressions become parameters of the new netlist (with no
        default unless they had one).  Use :meth:`with_values` for numbers.

        >>> import sympy as sp
        >>> net = parse_netlist("K1 a 0 k\\nK2 a 0 k0\\nF1 a 0 1")
        >>> k, k0 = sp.symbols("k k0")
        >>> net.substitute({"k": k * k0, "k0": k + k0}).element("K2").value
        k + k0
        """
        subs: dict[sp.Symbol, sp.Expr] = {}
        for name, value in expressions.items():
            symbol = self._symbol(name)
            if not isinstance(value, sp.Basic):
                raise TypeError(f"parameter {name}: expected a sympy expression, got "
                                f"{type(value).__name__} (use with_values for numbers)")
            subs[symbol] = value
        elements = []
        for element in self.elements:
            value = sp.sympify(element.value).subs(subs, simultaneous=True)
            source = element.source.substitute(subs) if element.source else None
            elements.append(replace(element, value=value, source=source))
        used = _used_symbols(elements)
        symbols = {str(x): x for x in sorted(used, key=str)}
        defaults = {x: v for x, v in self.defaults.items() if x in used and x not in subs}
        return replace(self, elements=tuple(elements), defaults=MappingProxyType(defaults),
                       symbols=MappingProxyType(symbols))

    def numeric(self, values: Mapping[str, object] | None = None) -> Netlist:
        """A new netlist with every parameter a number (defaults, then ``values``).

        Raises :class:`NetlistError` at the first element line that uses a
        parameter with no value.
        """
        if not values and not self.symbols:
            return self  # already numeric: nothing to substitute or check again
        merged: dict[str, object] = {n: self.defaults[s] for n, s in self.symbols.items()
                                     if s in self.defaults}
        merged.update(values or {})
        result = self.with_values(merged)
        for element in result.elements:
            exprs = [element.value, *(element.source.args if element.source else ())]
            missing = set().union(*(sp.sympify(x).free_symbols for x in exprs))
            if missing:
                names = ", ".join(sorted(str(m) for m in missing))
                raise element.location.error(
                    f"parameter {names} of {element.name} has no value and a number is needed",
                    expected=f"'.param {sorted(str(m) for m in missing)[0]}=VALUE' "
                    "or --param NAME=VALUE",
                )
        return result


def _used_symbols(elements: Iterable[Element]) -> set[sp.Symbol]:
    """Every symbol an element value or a source waveform argument uses."""
    used: set[sp.Symbol] = set()
    for element in elements:
        used |= sp.sympify(element.value).free_symbols
        if element.source is not None:
            for arg in element.source.args:
                used |= sp.sympify(arg).free_symbols
    return used


def _no_names(name: str) -> sp.Expr:
    raise _expr.ExpressionError(f"a parameter value must be a number, not the name {name!r}", 0)


def _to_number(raw: object, name: str, source: str) -> sp.Expr:
    """A parameter value given in Python (or on the command line) as an exact number."""
    if isinstance(raw, bool) or (hasattr(raw, "dtype") and raw.dtype == bool):
        raise TypeError(f"parameter {name}: expected a number, got {raw!r}")
    if isinstance(raw, numbers.Integral) and not isinstance(raw, int):
        raw = int(raw)  # numpy integers
    elif isinstance(raw, numbers.Real) and not isinstance(raw, (int, sp.Basic)):
        raw = float(raw)  # numpy floats (np.float64's repr is 'np.float64(2.0)')
    if isinstance(raw, float):
        if not math.isfinite(raw):
            raise NetlistError(f"parameter {name}: {raw!r} is not a finite number",
                               source=source, expected="a finite number")
        raw = repr(raw)  # exact decimal of the float the user typed, through the range checks
    if isinstance(raw, int):
        raw = str(raw)
    if isinstance(raw, str):
        try:
            value = _expr.parse_expression(raw.strip(), _no_names)
            _expr.approximate(value)
        except _expr.ExpressionError as err:
            raise NetlistError(f"parameter {name}: bad value {raw[:40]!r}: {err.message}",
                               source=source,
                               expected="a number such as 4, -0.2, 2.5k or 1e-3") from None
        return value
    if isinstance(raw, sp.Basic) and not raw.free_symbols:
        try:
            _expr.approximate(raw)
        except _expr.ExpressionError as err:
            raise NetlistError(f"parameter {name}: {err.message}", source=source,
                               expected="a finite real number") from None
        return raw
    raise TypeError(f"parameter {name}: expected a number, got {type(raw).__name__}")


_REFERENCE = {Domain.MECHANICAL: "the inertial frame",
              Domain.HYDRAULIC: "node 0, the reservoir"}
_ZERO = {Domain.MECHANICAL: "the frame", Domain.HYDRAULIC: "the reservoir"}
_ON_FRAME = {Domain.MECHANICAL: "a moving node: the frame does not move",
             Domain.HYDRAULIC: "a node of the fluid: node 0 is the reservoir, at zero pressure"}


def _plunger_nodes(name: str, args: list[str], loc: Location,
                   node: Callable[[str], str]) -> tuple[tuple[str, ...], list[str]]:
    """The four nodes (mechanical pair, hydraulic pair) and value field of a plunger line."""
    usage = f"'{name} MECH_A MECH_B HYD_A HYD_B AREA' (area in m^2)"
    if len(args) != 5:
        raise loc.error(f"plunger {name} needs four nodes and an area, got {len(args)} fields",
                        expected=usage)
    nodes = tuple(node(a) for a in args[:4])
    for pair, what in ((nodes[:2], "mechanical"), (nodes[2:], "hydraulic")):
        if pair[0] == pair[1]:
            raise loc.error(f"plunger {name} has both {what} ends on node {pair[0]!r}",
                            expected=usage)
    if set(nodes[:2]) & set(nodes[2:]) - {FRAME}:
        shared = sorted(set(nodes[:2]) & set(nodes[2:]) - {FRAME})
        raise loc.error(f"plunger {name} joins node {shared[0]!r} to itself: its mechanical "
                        "and hydraulic pairs share it, but a node belongs to one domain",
                        expected="a mechanical node pair and a different, hydraulic node pair")
    return nodes, args[4:]


def _check_domains(elements: list[Element]) -> None:
    """Refuse a node that elements of two domains (mechanical, hydraulic) both touch."""
    try:
        node_domains(elements)
    except ValueError as err:
        node, first, known, second, domain = err.args
        if first.role is Role.GYRATOR and second.role is not Role.GYRATOR:
            first, known, second, domain = second, domain, first, known  # blame the plunger
        side = ""
        if second.role is Role.GYRATOR:
            side = f" (its {'hydraulic' if domain is Domain.HYDRAULIC else 'mechanical'} pair)"
        raise second.location.error(
            f"{second.kind.noun} {second.name}{side} joins node {node!r}, a {domain.value} "
            f"node for it, to {first.kind.noun} {first.name} ({first.location}), which makes "
            f"it a {known.value} node: every node belongs to one domain",
            expected="mechanical elements (M K D F V S) and hydraulic ones (HR HC HL HP HQ) on "
                     "separate nodes, joined only through a plunger (HA)") from None


def _check_valves(elements: list[Element]) -> None:
    """Refuse a check valve with an end that has no pressure path to node 0.

    The rule: join the nodes by every hydraulic element that fixes a pressure
    relation whatever the valves do -- resistances, compliances (to node 0),
    inertances, pressure sources, and valves with a leak (``Roff``).  Flow
    sources, plunger sides and leak-free valves do not count.  Every end of
    every valve must then be joined to node 0: otherwise, with the valve shut,
    that end's pressure is undetermined (a subnetwork floating free of the
    reservoir, or a valve in series with a flow source, which has nowhere to go).
    """
    valves = [e for e in elements if e.role is Role.SWITCH]
    if not valves:
        return
    parent: dict[str, str] = {}

    def root(n: str) -> str:
        while parent.get(n, n) != n:
            parent[n] = parent.get(parent[n], parent[n])  # path halving
            n = parent[n]
        return n

    for e in elements:
        if e.kind.domain is not Domain.HYDRAULIC or e.role is Role.T_SOURCE:
            continue
        if e.role is Role.SWITCH and sp.sympify(e.source.args[1]).is_zero is True:
            continue
        parent[root(e.a)] = root(e.b)
    for valve in valves:
        for n in valve.nodes:
            if n != FRAME and root(n) != root(FRAME):
                raise valve.location.error(
                    f"check valve {valve.name}: node {n!r} has no pressure path to the "
                    "reservoir (node 0) except through valves, flow sources or a plunger, "
                    f"so with {valve.name} shut its pressure is undetermined",
                    expected="a resistance, compliance, inertance or pressure source joining "
                    f"node {n!r} to node 0 (or a leak Roff=... on the valve)")


_NONLINEAR_USAGE = {
    Role.FRICTION: "'{name} NODE_A NODE_B Fs=F [Fk=F] [c=C]' or '{name} NODE_A NODE_B mu=M "
                   "N=F [c=C]' (forces in N, Fk <= Fs, Fk defaults to Fs; c in N*s/m; N=f(K2) "
                   "or N=-f(K2): the force of spring or dashpot K2 presses)",
    Role.STOP: "'{name} NODE_A NODE_B k=K [d=D] [gap=G] [sides=1|2]' (k in N/m, d in N*s/m, "
               "gap in m, < 0: overlapping at t = 0; engages when x(A)-x(B) < -gap, and also > gap "
               "with sides=2)",
}


_OPTION = re.compile(r"[A-Za-z][A-Za-z0-9_]*=")
#: ``N=f(K2)`` / ``N=-f(K2)`` on a friction line: another element's force presses it
_PRESSED_BY = re.compile(r"(-?)\s*[fF]\(\s*([A-Za-z][A-Za-z0-9_]*)\s*\)")
_PRESSED_START = re.compile(r"-*\s*[fF]\s*\(")
_SMOOTH_USAGE = {
    "nonlinear spring": "'{name} NODE_A NODE_B poly=k1,k2,...' (f = k1 e + k2 e^2 + ... N, e in "
                        "m) or 'table=e1:f1,e2:f2,...' or 'table=FILE.csv' (increasing)",
    "nonlinear dashpot": "'{name} NODE_A NODE_B poly=c1,c2,...' (f = sign(w)(c1|w| + c2|w|^2 "
                         "...) N, w in m/s, c_i >= 0) or 'table=...' (increasing, through 0:0)",
    "quadratic orifice": "'{name} NODE_A NODE_B quad=K [lam=R]' (dp = R Q + K Q|Q|; K in "
                         "Pa*s^2/m^6 > 0, R in Pa*s/m^3 >= 0)",
    "gas chamber": "'{name} NODE V=V0 p0=P0 [n=N]' (gas volume V0 m^3 at gauge pressure P0 Pa "
                   "at t = 0; p V^n = const, 1 <= n <= 1.67)",
}


def _check_value(kind: ElementKind, value: sp.Expr, location: Location,
                 env: Mapping[sp.Symbol, float | None], *, argument: bool = False,
                 name: str = "") -> None:
    """Refuse a value that is not finite and real, or not positive where it must be.

    ``env`` holds the floats of the parameters that have numbers.  Only the
    float shadow is computed (:func:`approximate`), never an exact ``subs``,
    so a hostile value fails here instead of hanging sympy.
    """
    known = {sym: val for sym, val in env.items() if val is not None}
    try:
        number = _expr.approximate(sp.sympify(value), known)
    except _expr.ExpressionError as err:
        raise location.error(f"value {_short(value)} of {kind.noun} {name} is not usable: "
                             f"{err.message}", expected=f"a finite {kind.value_name} in "
                             f"{kind.unit}") from None
    if number is None or argument or not kind.positive:
        return
    # Exact sign when the value is an exact number (floats would round 1e-30 + 1 - 1 to 0).
    positive = bool(value > 0) if value.is_Rational else number > 0
    if kind.zero_allowed and (value == 0 if value.is_Rational else number == 0):
        return  # zero damping: the element carries no force and drops out
    if not positive:
        shown = _short(value) if not value.free_symbols else f"{_short(value)} = {number:.6g}"
        raise location.error(f"{kind.value_name} must be positive, got {shown}",
                             expected=f"a positive {kind.value_name} in {kind.unit}")


def _check_size(element: Element, sizes: Mapping[sp.Symbol, float]) -> None:
    """Refuse a value whose exact substitution would compute a huge rational
    (``a**900`` with ``a = 1.2345678901`` has 9,000 digits) before ``xreplace`` does."""
    exprs = [element.value, *(element.source.args if element.source else ())]
    digits = max(_expr.exact_digits(sp.sympify(x), sizes) for x in exprs)
    if digits > _expr.LIMITS["max_exact_digits"]:
        raise element.location.error(
            f"the exact value of {element.name} with these parameter values would need about "
            f"{digits:.3g} digits (the limit for exact numbers is "
            f"{_expr.LIMITS['max_exact_digits']:g})",
            expected="parameter values with fewer digits, or a decimal value for the element")


def _short(value: object) -> str:
    text = str(value)
    return text if len(text) <= 60 else text[:57] + "..."


# ---------------------------------------------------------------------------
# Reading text into logical lines
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Line:
    location: Location
    body: str  # comments removed, continuations joined
    base: Path | None = None  # folder that relative paths on this line start from


def decode_netlist_bytes(data: bytes, source: str) -> str:
    """A netlist file's bytes as text: UTF-8 (a BOM dropped); a binary file refused
    with a :class:`NetlistError` at ``source``.

    >>> decode_netlist_bytes(b"K1 a 0 1\\n", "k.net")
    'K1 a 0 1\\n'
    """
    if b"\x00" in data:
        raise NetlistError("this is a binary file, not a netlist", source=source, line=1,
                           expected="UTF-8 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise NetlistError(
            f"not valid UTF-8 text (byte 0x{data[err.start]:02x})",
            source=source, line=line, expected="UTF-8 text",
        ) from None


def physical_lines(text: str) -> list[str]:
    """Split on LF, CRLF or CR only: ``str.splitlines`` also splits on form feed,
    U+0085, U+2028 ..., which would make line numbers disagree with editors.

    >>> physical_lines("a\\r\\nb\\x0cc\\rd")
    ['a', 'b\\x0cc', 'd']
    """
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def _logical_lines(text: str, source: str, base: Path | None = None) -> list[_Line]:
    lines: list[_Line] = []
    if text.startswith("\ufeff"):  # a BOM left by an editor (read_netlist strips it too)
        text = text[1:]
    for number, raw in enumerate(physical_lines(text), start=1):
        control = _CONTROL_RE.search(raw)
        if control:
            what = "a NUL byte" if control.group() == "\x00" else \
                f"control character U+{ord(control.group()):04X}"
            raise NetlistError(f"{what} in column {control.start() + 1}: this is not netlist "
                               "text", source=source, line=number,
                               text=raw.encode("unicode_escape").decode("ascii")[:_TEXT_LIMIT],
                               expected="plain UTF-8 text (tabs are fine)")
        stripped = raw.strip()
        if not stripped or stripped.startswith("*"):
            continue
        body = stripped.split(";", 1)[0].strip()
        if stripped.startswith("+"):
            if not lines:
                raise NetlistError("continuation line '+' with nothing to continue",
                                   source=source, line=number, text=raw,
                                   expected="an element or directive line before it")
            previous = lines[-1]
            joined = f"{previous.body} {body[1:].strip()}".strip()
            loc = replace(previous.location,
                          text=f"{previous.location.text.strip()} {stripped}")
            lines[-1] = _Line(loc, joined, previous.base)
            continue
        if not body:
            continue
        lines.append(_Line(Location(source, number, raw), body, base))
    return lines


def _sniff_netlist(lines: list[_Line], source: str) -> None:
    """Refuse an included file that is not netlist text without echoing any of it
    (``.include /etc/passwd`` must not print a line of that file): every line must
    begin with a directive, or an element name and at least one more field."""
    for line in lines:
        fields = line.body.split()
        if fields[0].startswith("."):
            continue
        if len(fields) < 2 or not _NAME_RE.fullmatch(fields[0]):
            raise NetlistError("this file is not a netlist (a line does not begin with an "
                               "element name or a directive); its text is not shown",
                               source=source, line=line.location.line,
                               expected="netlist lines such as 'K1 a 0 4' or '.param k=4'")


def _split_fields(body: str, location: Location) -> list[str]:
    """Split on white space, keeping ``{...}`` and ``(...)`` groups whole and
    gluing ``name = value`` into one field."""
    if not any(ch in body for ch in "{}()="):  # the usual element line: nothing to keep whole
        return body.split()
    fields: list[str] = []
    current = ""
    depth = 0
    closers = {"{": "}", "(": ")"}
    stack: list[str] = []
    for ch in body:
        if ch in closers:
            stack.append(closers[ch])
            depth += 1
        elif ch in "})":
            if not stack or stack[-1] != ch:
                raise location.error(f"unbalanced {ch!r}", expected="matching brackets")
            stack.pop()
            depth -= 1
        if ch.isspace() and depth == 0:
            if current:
                fields.append(current)
                current = ""
            continue
        current += ch
    if stack:
        raise location.error(f"missing {stack[-1]!r}", expected="matching brackets")
    if current:
        fields.append(current)
    # glue "a = 1", "a= 1", "a =1"
    glued: list[str] = []
    i = 0
    while i < len(fields):
        f = fields[i]
        if f == "=" and glued and i + 1 < len(fields):
            glued[-1] = f"{glued[-1]}={fields[i + 1]}"
            i += 2
            continue
        if f.endswith("=") and i + 1 < len(fields) and "{" not in f:
            glued.append(f + fields[i + 1])
            i += 2
            continue
        if f.startswith("=") and glued:
            glued[-1] = glued[-1] + f
            i += 1
            continue
        glued.append(f)
        i += 1
    return glued


# ---------------------------------------------------------------------------
# The parser
# ---------------------------------------------------------------------------


@dataclass
class _Subckt:
    name: str
    ports: tuple[str, ...]
    defaults: dict[str, tuple[str, Location]]
    body: list[_Line]
    location: Location


@dataclass
class _ParamDef:
    text: str
    location: Location


class _Parser:
    def __init__(self, source: str, domain: Domain | None,
                 include_root: Path | None = None) -> None:
        self.source = source
        self.include_root = include_root  # includes and CSV files must be inside it
        self.included = [0, 0]  # files and bytes read through .include/.lib (budgets)
        self.forced_domain = domain
        self.domain: Domain | None = domain
        self.domain_location: Location | None = None
        self.title: str | None = None
        self.params: dict[str, _ParamDef] = {}
        self.subckts: dict[str, _Subckt] = {}
        self.libraries: set[Path] = set()  # files read by .lib (read once each)
        self.top: list[_Line] = []
        self.warnings: list[str] = []
        self.instances: dict[str, Location] = {}  # flattened instance name -> where
        self.ic_raw: list[tuple[str, str, Location]] = []  # .ic quantity, value text, where
        # resolved parameters
        self.values: dict[str, sp.Expr] = {}
        self.defaults: dict[sp.Symbol, sp.Rational] = {}
        self.symbols: dict[str, sp.Symbol] = {}
        self._resolving: list[str] = []
        self._float_cache: tuple[int, dict[sp.Symbol, float | None]] = (0, {})
        self._checked: set[tuple] = set()  # (kind, value) pairs that passed _check_value

    # -- pass 1: structure ---------------------------------------------------

    def read(self, lines: list[_Line], include_stack: tuple[Path, ...], base: Path | None) -> None:
        """Collect directives, subcircuits and element lines, up to ``.end``.

        ``.end`` in an included file ends that file only (as in ngspice).
        """
        it: Iterator[_Line] = iter(lines)
        for line in it:
            word = line.body.split()[0].lower()
            if word == ".end":
                return
            if word == ".subckt":
                self._read_subckt(line, it)
            elif word == ".ends":
                raise line.location.error("'.ends' without '.subckt'",
                                          expected="'.subckt NAME PORTS...' before it")
            elif word == ".control":
                for inner in it:
                    if inner.body.split()[0].lower() == ".endc":
                        break
                else:
                    raise line.location.error("'.control' without '.endc'",
                                              expected="'.endc' closing the block")
            elif word in (".include", ".inc", ".lib"):
                self._include(line, include_stack, base, library=word == ".lib")
            elif word.startswith("."):
                self._directive(line, word)
            else:
                self.top.append(line)
                if len(self.top) > MAX_ELEMENTS:
                    raise line.location.error(f"more than {MAX_ELEMENTS} element lines",
                                              expected="a smaller netlist")

    def _include(self, line: _Line, stack: tuple[Path, ...], base: Path | None, *,
                 library: bool = False) -> None:
        parts = line.body.split(None, 1)
        if len(parts) < 2:
            raise line.location.error("'.include' needs a file name", expected=".include FILE")
        name = parts[1].strip().strip("'\"")
        wanted = None
        if library:  # .lib FILE [NAME]: read FILE once; NAME must be a subcircuit of it
            fields = parts[1].split()
            if len(fields) > 2:
                raise line.location.error("'.lib' takes a file and at most one name",
                                          expected=".lib FILE [SUBCKT_NAME]")
            name = fields[0].strip("'\"")
            wanted = fields[1].upper() if len(fields) == 2 else None
        folder = base if base is not None else Path.cwd()
        if name.lower().startswith("ve:"):  # a file shipped with ve_circuits (ve:models.lib)
            folder, name = _SHIPPED, name[3:]
            if name not in _SHIPPED_FILES:
                raise line.location.error(f"no shipped file {name!r}",
                                          expected=" or ".join(f"ve:{f}" for f in _SHIPPED_FILES))
        try:
            path = (folder / name).resolve()
        except (OSError, RuntimeError):  # RuntimeError: a symlink loop on older Pythons
            raise line.location.error(f"cannot resolve '.include {name}' (a symlink loop?)",
                                      expected="a regular netlist file") from None
        if library and path in self.libraries:
            self._check_lib_name(line, wanted, name)
            return
        if folder is not _SHIPPED:
            self._check_root(path, line.location, f"'.include {name}'")
        if path in stack:
            raise line.location.error(f"'.include {name}' includes itself (include cycle: "
                                      + " -> ".join(p.name for p in (*stack, path)) + ")",
                                      expected="no file that includes itself")
        if len(stack) > 50:  # distinct files only (cycles are caught above), but bound it
            raise line.location.error("'.include' nested more than 50 files deep",
                                      expected="fewer levels of .include")
        try:
            data = read_input(path, what="a netlist file")
        except InputFileError as err:
            if err.message == "no such file":
                raise line.location.error(f"included file {name!r} not found (looked for "
                                          f"{path})", expected="a path relative to the including "
                                          "file") from None
            if err.message.startswith("is a folder"):
                raise line.location.error(f"'.include {name}' names a folder, not a file "
                                          f"({path})", expected="a netlist file, relative to the "
                                          "including file") from None
            raise line.location.error(f"cannot read included file {name!r} ({path}): "
                                      f"{err.message}", expected="a regular netlist file") \
                from None
        self._count_include(line, len(data))
        text = decode_netlist_bytes(data, str(path))
        included = _logical_lines(text, str(path), path.parent)
        _sniff_netlist(included, str(path))
        self.read(included, (*stack, path), path.parent)
        if library:
            self.libraries.add(path)
            self._check_lib_name(line, wanted, name)

    def _check_root(self, path: Path, location: Location, what: str) -> None:
        """Refuse a file outside ``include_root`` (``--include-root``), before reading it."""
        root = self.include_root
        if root is not None and not path.is_relative_to(root):
            raise location.error(f"{what} is outside the include root {root} (it resolves to "
                                 f"{path})", expected="files inside the --include-root folder")

    def _count_include(self, line: _Line, size: int) -> None:
        """The include budgets: files read (repeats count: a DAG of includes doubles at
        each level) and their bytes, counted before the file is parsed."""
        from ve_circuits.budget import BUDGETS

        self.included[0] += 1
        self.included[1] += size
        for (name, count) in (("include_files", self.included[0]),
                              ("include_bytes", self.included[1])):
            cap, what, advice = BUDGETS[name]
            if count > cap:
                raise line.location.error(f"more than {cap:,} {what}", expected=advice)

    def _check_lib_name(self, line: _Line, wanted: str | None, name: str) -> None:
        if wanted is not None and wanted not in self.subckts:
            raise line.location.error(f"'.lib {name}' has no subcircuit {wanted}",
                                      expected="one of: " + ", ".join(sorted(self.subckts)))

    def _directive(self, line: _Line, word: str) -> None:
        rest = line.body.split(None, 1)[1] if len(line.body.split(None, 1)) > 1 else ""
        if word == ".title":
            self.title = rest.strip()
        elif word == ".domain":
            value = rest.strip().lower()
            try:
                domain = Domain(value)
            except ValueError:
                raise line.location.error(f"unknown domain {rest.strip()!r}",
                                          expected="'.domain mechanical', '.domain electrical' "
                                                   "or '.domain hydraulic'") \
                    from None
            if self.top:
                raise line.location.error("'.domain' after the first element",
                                          expected="'.domain' before any element line")
            if self.domain_location is not None and domain is not self.domain:
                raise line.location.error(
                    f"second '.domain' disagrees with {self.domain_location}",
                    expected="one '.domain' per netlist")
            if self.forced_domain is not None and domain is not self.forced_domain:
                raise line.location.error(
                    f"netlist declares {domain.value} but {self.forced_domain.value} was asked for",
                    expected=f"'.domain {self.forced_domain.value}' or no '.domain'")
            self.domain = domain
            self.domain_location = line.location
        elif word == ".param":
            self._read_params(line, rest, self.params)
        elif word == ".ic":
            self._read_ic(line, rest)
        elif word == ".model" and self.domain is Domain.ELECTRICAL:
            raise line.location.error(f"a '.model' card (the model of a switch S): {_READ_BACK}",
                                      expected="R L C V I X elements only")
        elif word in _SPICE_ANALYSIS and (self.domain or Domain.MECHANICAL) is Domain.ELECTRICAL:
            self.warnings.append(f"{line.location}: SPICE analysis card {word} ignored")
        else:
            raise line.location.error(
                f"unknown directive {word!r}",
                expected=".title .domain .param .include .lib .subckt .ends .end",
            )

    def _read_params(self, line: _Line, rest: str, into: dict) -> None:
        fields = _split_fields(rest, line.location)
        if not fields:
            raise line.location.error("'.param' with no assignment", expected="NAME=VALUE")
        for item in fields:
            name, sep, value = item.partition("=")
            if not sep or not value:
                raise line.location.error(f"malformed parameter assignment {item!r}",
                                          expected="NAME=VALUE")
            self._check_param_name(name, line.location)
            if name in into:
                prev = into[name].location if isinstance(into[name], _ParamDef) else into[name][1]
                raise line.location.error(f"parameter {name!r} defined twice (first at {prev})",
                                          expected="one definition per parameter")
            into[name] = _ParamDef(value, line.location) if into is self.params \
                else (value, line.location)

    def _read_ic(self, line: _Line, rest: str) -> None:
        """``.ic x(top)=0.1 v(top)=0 f(K1)=2``: kept as text, resolved after the parameters."""
        expected = ("'.ic QUANTITY=VALUE ...' with x(node), v(node), f(spring) or x(spring); "
                    "p(node), q(inertance) in a hydraulic netlist")
        items = re.findall(r"([A-Za-z]+\s*\([^()]*\))\s*=\s*(\S+)", rest)
        leftover = re.sub(r"([A-Za-z]+\s*\([^()]*\))\s*=\s*(\S+)", "", rest).strip()
        if not items or leftover:
            raise line.location.error(f"malformed .ic {leftover or rest.strip()!r}",
                                      expected=expected)
        for quantity, value in items:
            match = _IC_RE.fullmatch(quantity.strip())
            if match is None or match.group(1).lower() not in ("x", "v", "f", "i", "p", "q"):
                raise line.location.error(f"unknown initial quantity {quantity!r}",
                                          expected=expected)
            self.ic_raw.append((f"{match.group(1).lower()}({match.group(2)})", value,
                                line.location))

    def initial_values(self) -> list[InitialValue]:
        """The ``.ic`` values as expressions of the parameters."""
        out = []
        for name, text, loc in self.ic_raw:
            value = self._value(text, loc, self.resolve_global, what=f".ic {name}")
            out.append(InitialValue(name, value, loc))
        return out

    @staticmethod
    def _check_param_name(name: str, location: Location) -> None:
        if not _PARAM_NAME_RE.match(name):
            raise location.error(f"bad parameter name {name!r}",
                                 expected="a letter followed by letters, digits or _")
        if name in _RESERVED:
            raise location.error(f"parameter name {name!r} is reserved",
                                 expected=f"a name other than {' '.join(sorted(_RESERVED))}")

    def _read_subckt(self, line: _Line, it: Iterator[_Line]) -> None:
        fields = _split_fields(line.body, line.location)[1:]
        if not fields:
            raise line.location.error("'.subckt' needs a name and ports",
                                      expected=".subckt NAME PORT... [param=value ...]")
        name = fields[0].upper()
        if not _SUBCKT_NAME_RE.fullmatch(fields[0]):
            raise line.location.error(f"bad subcircuit name {fields[0][:40]!r}",
                                      expected="ASCII letters, digits, _ and -")
        ports: list[str] = []
        defaults: dict[str, tuple[str, Location]] = {}
        for f in fields[1:]:
            if f.lower() == "params:":
                continue
            if "=" in f:
                self._read_params(line, f, defaults)
            else:
                if defaults:
                    raise line.location.error(f"port {f!r} after parameters",
                                              expected="ports before param=value pairs")
                port = self._node(f, line.location)
                if port == FRAME:
                    raise line.location.error(
                        f"port {f!r} of subcircuit {name} is the frame",
                        expected="port names other than 0 and gnd (the frame is global: use 0 "
                        "inside the body)")
                ports.append(port)
        if name in self.subckts:
            raise line.location.error(
                f"subcircuit {name!r} defined twice (first at {self.subckts[name].location})",
                expected="one definition per subcircuit name")
        if len(set(ports)) != len(ports):
            raise line.location.error("a port is listed twice", expected="distinct port names")
        body: list[_Line] = []
        for inner in it:
            word = inner.body.split()[0].lower()
            if word == ".ends":
                self.subckts[name] = _Subckt(name, tuple(ports), defaults, body, line.location)
                return
            if word == ".subckt":
                raise inner.location.error("nested '.subckt' definition",
                                           expected=f"'.ends' closing {name} first")
            if word in (".end", ".include", ".param", ".domain", ".title"):
                raise inner.location.error(f"{word!r} inside subcircuit {name}",
                                           expected="element lines, then '.ends'")
            body.append(inner)
        raise line.location.error(f"'.subckt {name}' has no '.ends'",
                                  expected=f"'.ends' after the body of {name}")

    # -- parameters -----------------------------------------------------------

    def resolve_global(self, name: str) -> sp.Expr:
        if name in self.values:
            return self.values[name]
        definition = self.params.get(name)
        if definition is None:
            if name in _RESERVED:
                raise _expr.ExpressionError(f"{name!r} is reserved (s is the Laplace variable, "
                                            "t is time) and cannot be a parameter", 0)
            # A name with no .param value is a free symbol.
            if name not in self.symbols:
                twins = [p for p in self.params if p.lower() == name.lower()]
                if twins:
                    self.warnings.append(
                        f"{self.source}: warning: {name!r} has no value but {twins[0]!r} has "
                        "(parameter names are case-sensitive)")
            return self.symbols.setdefault(name, sp.Symbol(name))
        if name in self._resolving:
            chain = " -> ".join([*self._resolving[self._resolving.index(name):], name])
            raise definition.location.error(f"parameter {name!r} is defined in terms of itself "
                                            f"({chain})",
                                            expected="parameters that bottom out in numbers")
        if len(self._resolving) >= 50:  # keeps the recursion far from Python's limit
            raise definition.location.error(
                f"parameter {name!r} is defined through more than 50 other parameters",
                expected="a shallower chain of .param definitions")
        self._resolving.append(name)
        try:
            value = self._value(definition.text, definition.location, self.resolve_global,
                                what=f"parameter {name}")
        finally:
            self._resolving.pop()
        if value.is_number:
            # A number given by .param: the parameter stays a symbol with a default.
            symbol = self.symbols.setdefault(name, sp.Symbol(name))
            # The value is exact already (the parser never makes floats); nsimplify
            # would only risk replacing it by a nearby rational.
            self.defaults[symbol] = value
            self.values[name] = symbol
            return symbol
        self.values[name] = value
        return value

    def _value(self, text: str, location: Location, resolve: Callable[[str], sp.Expr],
               *, what: str) -> sp.Expr:
        raw = text
        # {expr} and SPICE's 'expr' both mean an expression.
        if len(text) > 1 and (text[0], text[-1]) in (("{", "}"), ("'", "'")):
            raw = text[1:-1]
        try:
            value = _expr.parse_expression(raw, resolve)
        except _expr.ExpressionError as err:
            shown = text if len(text) <= 60 else text[:57] + "..."
            raise location.error(f"bad value {shown!r} for {what}: {err.message}",
                                 expected="a number (with optional suffix T G MEG K M U N P F),"
                                 " a parameter name or {expression}") from None
        self._warn_milli(raw, location, what)
        return value

    def _warn_milli(self, raw: str, location: Location, what: str) -> None:
        """``10M`` is SPICE's milli (0.01); a mechanical value meant in mega reads 1e9
        times too small, silently: say so (``10MEG`` for mega, ``10m`` for milli)."""
        if self.domain is Domain.ELECTRICAL:
            return
        for match in _MILLI.finditer(raw):
            number = match.group(1)
            self.warnings.append(
                f"{location.source}:{location.line}: warning: {what}: {number}M is "
                f"{number} milli (SPICE's M); write {number}MEG for mega or {number}m to "
                "mean milli")

    # -- pass 2: elements ------------------------------------------------------

    def elements(self) -> list[Element]:
        for name in list(self.params):
            self.resolve_global(name)
        out: list[Element] = []
        self._expand(self.top, prefix="", ports={}, resolve=self.resolve_global, via="",
                     stack=(), out=out)
        return out

    def _node(self, text: str, location: Location) -> str:
        node = text.lower()
        if node in _FRAME_ALIASES:
            return FRAME
        if not _NODE_RE.fullmatch(text):
            shown = text if len(text) <= 40 else text[:37] + "..."
            hint = " ('.' is reserved for subcircuit paths such as x1.mid)" if "." in text else ""
            raise location.error(f"bad node name {shown!r}{hint}",
                                 expected="ASCII letters, digits, _ and - (0 or gnd is the frame)")
        return node

    def _expand(self, lines: list[_Line], *, prefix: str, ports: dict[str, str],
                resolve: Callable[[str], sp.Expr], via: str, stack: tuple[str, ...],
                out: list[Element]) -> None:
        domain = self.domain or Domain.MECHANICAL
        for line in lines:
            loc = replace(line.location, via=via) if via else line.location
            fields = _split_fields(line.body, loc)
            name = fields[0]
            if not _NAME_RE.fullmatch(name):
                shown = name if len(name) <= 40 else name[:37] + "..."
                raise loc.error(f"bad element name {shown!r}",
                                expected="an ASCII letter followed by letters, digits or _")
            letter = name[0].upper()

            def node(text: str, loc: Location = loc) -> str:
                n = self._node(text, loc)
                if n == FRAME:
                    return FRAME
                if n in ports:
                    return ports[n]
                # Internal nodes of an instance are lower-case like every node
                # (x1.mid), so outputs can name them: x(X1.mid) == x(x1.mid).
                return f"{prefix.lower()}{n}"

            if letter == "X":
                self._instance(fields, loc, node, prefix=prefix, resolve=resolve, stack=stack,
                               out=out, base=line.base)
                continue
            kind = kind_of_name(domain, name)
            if kind is None and domain is Domain.ELECTRICAL and letter in _CONTROLLED:
                raise loc.error(f"{_CONTROLLED[letter]} {name.upper()}: {_READ_BACK}",
                                expected="R L C V I X elements only")
            if kind is None:
                also = (", or E F G S as the analogue decks of plungers and valves have them"
                        if domain is Domain.ELECTRICAL else "")
                raise loc.error(f"unknown element letter {letter!r} in a {domain.value} netlist",
                                expected=f"one of {letters(domain)} X{also}")
            out.append(self._element(kind, f"{prefix}{name.upper()}", fields, loc, node,
                                     resolve, line.base))
            if len(out) > MAX_ELEMENTS:
                raise loc.error(f"the flattened netlist has more than {MAX_ELEMENTS} elements",
                                expected="fewer (or less deeply nested) subcircuit instances")

    def _element(self, kind: ElementKind, name: str, fields: list[str], loc: Location,
                 node: Callable[[str], str], resolve: Callable[[str], sp.Expr],
                 base: Path | None) -> Element:
        args = fields[1:]
        what = f"{kind.noun} {name}"
        if kind.role is Role.SWITCH:
            return self._valve(kind, name, args, loc, node, resolve)
        if kind.role in NONLINEAR_ROLES:
            return self._nonlinear(kind, name, args, loc, node, resolve)
        if any(_OPTION.match(a) for a in args) and smooth_kind(kind) is not None:
            return self._smooth(smooth_kind(kind), name, args, loc, node, resolve, base)
        if kind.role is Role.GYRATOR:
            nodes, value_fields = _plunger_nodes(name, args, loc, node)
        elif kind.grounded:
            if len(args) == 2:
                nodes: tuple[str, ...] = (node(args[0]),)
                value_fields = args[1:]
            elif len(args) == 3:
                nodes = (node(args[0]), node(args[1]))
                if nodes[1] != FRAME:
                    raise loc.error(f"{kind.noun} {name} has second node {args[1]!r}: a "
                                    f"{kind.noun} is always referenced to "
                                    f"{_REFERENCE[kind.domain]}",
                                    expected=f"'{name} NODE VALUE' or '{name} NODE 0 VALUE'")
                value_fields = args[2:]
            elif len(args) < 2:
                raise loc.error(f"{what} needs a node and a value",
                                expected=f"'{name} NODE VALUE'")
            else:
                raise loc.error(f"too many fields for {what}", expected=f"'{name} NODE VALUE'")
            if nodes[0] == FRAME:
                raise loc.error(f"{kind.noun} {name} sits on {_ZERO[kind.domain]} (node "
                                f"{args[0]!r})",
                                expected=_ON_FRAME[kind.domain])
        else:
            if len(args) < 3:
                missing = "a value" if len(args) == 2 else "two nodes and a value"
                raise loc.error(f"{what} is missing {missing}",
                                expected=f"'{name} NODE_A NODE_B VALUE'")
            nodes = (node(args[0]), node(args[1]))
            value_fields = args[2:]
            if nodes[0] == nodes[1]:
                raise loc.error(f"{what} has both ends on node {args[0]!r}",
                                expected="two different nodes")
        if kind.is_source:
            value, source = self._source(value_fields, loc, resolve, name, kind, base)
            return Element(name, kind, nodes, value, loc, source)
        if len(value_fields) != 1:
            raise loc.error(f"too many fields for {what}: {' '.join(value_fields)[:60]!r}",
                            expected=f"one value ({kind.value_name} in {kind.unit})")
        value = self._value(value_fields[0], loc, resolve, what=what)
        key = (kind, type(value), value, len(self.defaults))
        if key not in self._checked:  # the same value and kind passes the same check
            _check_value(kind, value, loc, self._floats(), name=name)
            self._checked.add(key)
        return Element(name, kind, nodes, value, loc)

    def _valve(self, kind: ElementKind, name: str, args: list[str], loc: Location,
               node: Callable[[str], str], resolve: Callable[[str], sp.Expr]) -> Element:
        """A check valve line: two nodes, then ``Ron=``, ``Popen=``, ``Roff=`` in any order."""
        usage = (f"'{name} NODE_IN NODE_OUT [Ron=R] [Popen=P] [Roff=R]' (Ron, Roff in "
                 "Pa*s/m^3, Popen in Pa; no Ron: ideal, no Roff: no leak)")
        if len(args) < 2 or any("=" in a for a in args[:2]):
            raise loc.error(f"check valve {name} needs two nodes", expected=usage)
        nodes = (node(args[0]), node(args[1]))
        if nodes[0] == nodes[1]:
            raise loc.error(f"check valve {name} has both ends on node {args[0]!r}",
                            expected="two different nodes")
        options: dict[str, sp.Expr] = {}
        for item in args[2:]:
            key, sep, text = item.partition("=")
            key = key.strip().lower()
            if not sep or key not in ("ron", "popen", "roff") or not text:
                raise loc.error(f"bad field {item[:40]!r} for check valve {name}",
                                expected=usage)
            if key in options:
                raise loc.error(f"check valve {name} gives {key} twice", expected=usage)
            options[key] = self._value(text, loc, resolve, what=f"{key} of check valve {name}")
        env = self._floats()
        ron = options.get("ron", sp.Integer(0))
        popen = options.get("popen", sp.Integer(0))
        for value, what, unit in ((ron, "open resistance Ron", "Pa*s/m^3 (0: ideal)"),
                                  (popen, "opening pressure Popen", "Pa")):
            _check_value(kind, value, loc, env, argument=True, name=name)  # finite, real
            number = _expr.approximate(sp.sympify(value), {k: v for k, v in env.items()
                                                     if v is not None})
            if number is not None and number < 0:
                shown = _short(value) if not sp.sympify(value).free_symbols else \
                    f"{_short(value)} = {number:.6g}"
                raise loc.error(f"{what} of check valve {name} must be >= 0, got {shown}",
                                expected=f"{what} >= 0 in {unit}")
        goff = sp.Integer(0)
        if "roff" in options:
            _check_value(replace(kind, value_name="shut (leak) resistance Roff",
                                 zero_allowed=False), options["roff"], loc, env, name=name)
            goff = 1 / options["roff"]
        return Element(name, kind, nodes, ron, loc, SourceSpec("VALVE", (popen, goff)))

    def _nonlinear(self, kind: ElementKind, name: str, args: list[str], loc: Location,
                   node: Callable[[str], str], resolve: Callable[[str], sp.Expr]) -> Element:
        """A friction (``Y``) or stop (``G``) line: two nodes, then ``key=value`` options."""
        from ve_circuits.netlist.nonlinear import element_options

        usage = _NONLINEAR_USAGE[kind.role].format(name=name)
        if len(args) < 2 or any("=" in a for a in args[:2]):
            raise loc.error(f"{kind.noun} {name} needs two nodes", expected=usage)
        nodes = (node(args[0]), node(args[1]))
        if nodes[0] == nodes[1]:
            raise loc.error(f"{kind.noun} {name} has both ends on node {args[0]!r}",
                            expected="two different nodes")
        options: dict[str, sp.Expr] = {}
        normal: tuple[str, int] | None = None
        for item in args[2:]:
            key, sep, text = item.partition("=")
            key = key.strip().lower()
            if not sep or not text:
                raise loc.error(f"bad field {item[:40]!r} for {kind.noun} {name}",
                                expected=usage)
            if key in options or (key == "n" and normal is not None):
                raise loc.error(f"{kind.noun} {name} gives {key} twice", expected=usage)
            pressed = _PRESSED_BY.fullmatch(text.strip()) if kind.role is Role.FRICTION \
                and key == "n" else None
            if pressed is None and key == "n" and _PRESSED_START.match(text.strip()):
                raise loc.error(f"bad normal force {text[:40]!r} of friction {name}",
                                expected="N=f(NAME) or N=-f(NAME), NAME a spring or dashpot "
                                "of the netlist (or a number of newtons)")
            if pressed:  # another element's force (named as the subcircuit names it)
                prefix = name.rpartition(".")[0]
                normal = (f"{prefix}.{pressed[2].upper()}" if prefix else pressed[2].upper(),
                          -1 if pressed[1] else 1)
                continue
            options[key] = self._value(text, loc, resolve, what=f"{key} of {kind.noun} {name}")
        env = {k: v for k, v in self._floats().items() if v is not None}
        value, tag, spec_args = element_options(kind, name, options, loc, usage,
                                                lambda x: _expr.approximate(sp.sympify(x), env),
                                                normal=normal)
        return Element(name, kind, nodes, value, loc, SourceSpec(tag, spec_args, normal=normal))

    def _smooth(self, kind: ElementKind, name: str, args: list[str], loc: Location,
                node: Callable[[str], str], resolve: Callable[[str], sp.Expr],
                base: Path | None) -> Element:
        """A smooth nonlinear line (netlist/smooth.py): nodes, then ``key=value`` options."""
        from ve_circuits.netlist.smooth import smooth_options

        usage = _SMOOTH_USAGE[kind.noun].format(name=name)
        fields = [a for a in args if not _OPTION.match(a)]
        if kind.grounded:
            if len(fields) not in (1, 2) or (len(fields) == 2 and node(fields[1]) != FRAME):
                raise loc.error(f"{kind.noun} {name} needs one node (to the reservoir)",
                                expected=usage)
            nodes: tuple[str, ...] = (node(fields[0]),)
        else:
            if len(fields) != 2:
                raise loc.error(f"{kind.noun} {name} needs two nodes", expected=usage)
            nodes = (node(fields[0]), node(fields[1]))
            if nodes[0] == nodes[1]:
                raise loc.error(f"{kind.noun} {name} has both ends on node {fields[0]!r}",
                                expected="two different nodes")
        raw: dict[str, str] = {}
        for item in args[len(fields):]:
            key, sep, text = item.partition("=")
            if not sep or not text or not _OPTION.match(item):
                raise loc.error(f"bad field {item[:40]!r} for {kind.noun} {name}",
                                expected=usage)
            if key.lower() in raw:
                raise loc.error(f"{kind.noun} {name} gives {key} twice", expected=usage)
            raw[key.lower()] = text
        env = {k: v for k, v in self._floats().items() if v is not None}

        def number(text: str, what: str) -> float | None:
            return _expr.approximate(sp.sympify(self._value(text.strip(), loc, resolve, what=what)),
                               env)

        value, tag, spec_args = smooth_options(kind.noun, name, raw, loc, usage, number, base,
                                               locate=Location)
        # exact rationals of the checked floats: the value checks evaluate them again
        return Element(name, kind, nodes, sp.Rational(value), loc,
                       SourceSpec(tag, tuple(sp.Rational(a) for a in spec_args)))

    def _floats(self) -> dict[sp.Symbol, float | None]:
        """Floats of the parameter defaults, for the value checks.

        Computed once per set of defaults (they only grow, one parameter at a time,
        and never change), not once per element line: a 6,000-element netlist paid
        6,000 times for every parameter.
        """
        size, floats = self._float_cache
        if size != len(self.defaults):
            floats = {sym: _expr.approximate(val) for sym, val in self.defaults.items()}
            self._float_cache = (len(self.defaults), floats)
        return dict(floats)

    def _source(self, fields: list[str], loc: Location, resolve: Callable[[str], sp.Expr],
                name: str, kind: ElementKind, base: Path | None) -> tuple[sp.Expr, SourceSpec]:
        what = f"{kind.noun} {name}"
        if fields and fields[0].upper() == "DC":
            fields = fields[1:]
        # "SIN (0 1 2)" with a space, as SPICE allows, is one waveform.
        if len(fields) == 2 and fields[0].upper() in _WAVEFORMS and fields[1].startswith("("):
            fields = [fields[0] + fields[1]]
        if len(fields) != 1:
            raise loc.error(f"bad value for {what}: {' '.join(fields)[:60] or 'nothing'}",
                            expected="a constant, SIN(...), PULSE(...), PWL(...), EXP(...), "
                            "SFFM(...) or CSV(file)")
        text = fields[0]
        match = re.fullmatch(r"([A-Za-z]+)\s*\((.*)\)", text, re.S)
        if match and match.group(1).upper() in _WAVEFORMS:
            wave = match.group(1).upper()
            inner = match.group(2)
            low, high = _WAVEFORMS[wave]
            if wave == "CSV":
                return sp.Integer(0), SourceSpec("CSV", (), self._csv_path(inner, loc, base))
            parts = _split_fields(inner.replace(",", " "), loc)
            if len(parts) < low or (high is not None and len(parts) > high):
                count = (f"{low}" if low == high else f"{low} to {high}") if high \
                    else f"at least {low}"
                raise loc.error(f"{wave}() takes {count} values, got {len(parts)}",
                                expected=_WAVEFORM_HELP[wave])
            if wave == "PWL" and len(parts) % 2:
                raise loc.error("PWL() needs time-value pairs, got an odd count",
                                expected=_WAVEFORM_HELP[wave])
            args = tuple(self._value(p, loc, resolve, what=f"{what} {wave}()") for p in parts)
            env = {s: v for s, v in self._floats().items() if v is not None}
            for arg in args:
                _check_value(kind, arg, loc, env, argument=True, name=name)
            self._check_times(wave, args, env, loc)
            offset = args[1] if wave == "PWL" else args[0]
            return sp.sympify(offset), SourceSpec(wave, args)
        if match:
            raise loc.error(f"unknown waveform {match.group(1)[:20]!r} for {what}",
                            expected="a constant, SIN(...), PULSE(...), PWL(...), EXP(...), "
                            "SFFM(...) or CSV(file)")
        value = self._value(text, loc, resolve, what=what)
        _check_value(kind, value, loc, self._floats(), name=name)
        return value, SourceSpec("DC", (value,))

    @staticmethod
    def _check_times(wave: str, args: tuple[sp.Expr, ...], env: Mapping[sp.Symbol, float],
                     loc: Location) -> None:
        """The time arguments that are numbers must make sense (as ngspice requires)."""
        values = [_expr.approximate(a, env) for a in args]
        if wave == "PWL":
            times = values[0::2]
            for i in range(1, len(times)):
                earlier, later = times[i - 1], times[i]
                if earlier is not None and later is not None and later < earlier:
                    raise loc.error(f"PWL() time {later:g} comes before {earlier:g}",
                                    expected="non-decreasing times (a repeated time is a jump)")
        elif wave == "PULSE":
            names = ("v1", "v2", "delay", "rise", "fall", "width", "period")
            for label, v in zip(names[2:], values[2:], strict=False):
                if v is not None and v < 0:
                    raise loc.error(f"PULSE() {label} is negative ({v:g})",
                                    expected=_WAVEFORM_HELP[wave] + " with times >= 0")
            if len(values) == 7 and values[6] is not None and values[6] <= 0:
                raise loc.error(f"PULSE() period must be positive, got {values[6]:g}",
                                expected=_WAVEFORM_HELP[wave])
        elif wave == "EXP":
            td1, tau1, td2, tau2 = values[2:6]
            if td1 is not None and td1 < 0:
                raise loc.error(f"EXP() td1 is negative ({td1:g})", expected=_WAVEFORM_HELP[wave])
            for label, v in (("tau1", tau1), ("tau2", tau2)):
                if v is not None and v <= 0:
                    raise loc.error(f"EXP() {label} must be positive, got {v:g}",
                                    expected=_WAVEFORM_HELP[wave])
            if td1 is not None and td2 is not None and td2 < td1:
                raise loc.error(f"EXP() td2 = {td2:g} comes before td1 = {td1:g}",
                                expected=_WAVEFORM_HELP[wave] + " with td2 >= td1")
        elif wave == "SFFM":
            for label, v in zip(("carrier_freq", "modulation_index", "signal_freq"), values[2:5],
                                strict=True):
                if v is not None and v < 0:
                    raise loc.error(f"SFFM() {label} is negative ({v:g})",
                                    expected=_WAVEFORM_HELP[wave])
        elif wave == "SIN" and values[2] is not None and values[2] < 0:
            raise loc.error(f"SIN() frequency is negative ({values[2]:g})",
                            expected=_WAVEFORM_HELP[wave] + " with freq >= 0 in Hz")

    def _csv_path(self, inner: str, loc: Location, base: Path | None) -> Path:
        path_text = inner.strip().strip("'\"")
        if not path_text:
            raise loc.error("CSV() needs a file name", expected=_WAVEFORM_HELP["CSV"])
        # Relative to the file this line is in (or base_dir for text given directly).
        try:
            path = ((base if base is not None else Path.cwd()) / path_text).resolve()
            exists = path.exists()
        except (OSError, RuntimeError):  # a symlink loop
            raise loc.error(f"cannot resolve CSV file {path_text!r} (a symlink loop?)",
                            expected="a regular CSV file") from None
        if not path.is_file():
            problem = ("is a folder" if path.is_dir() else
                       "is not a regular file (a device, FIFO or socket)" if exists
                       else "not found")
            raise loc.error(f"CSV file {path_text!r} {problem} (looked for {path})",
                            expected="a CSV file, relative to the netlist that names it")
        self._check_root(path, loc, f"CSV file {path_text!r}")
        return path

    def _instance(self, fields: list[str], loc: Location, node: Callable[[str], str], *,
                  prefix: str, resolve: Callable[[str], sp.Expr], stack: tuple[str, ...],
                  out: list[Element], base: Path | None) -> None:
        name = fields[0].upper()
        # SPICE's optional 'params:' keyword before the overrides (docs/netlist.md)
        fields = [f for f in fields if f.lower() != "params:"]
        positional = [f for f in fields[1:] if "=" not in f]
        overrides_raw = [f for f in fields[1:] if "=" in f]
        if not positional:
            raise loc.error(f"subcircuit instance {name} names no subcircuit",
                            expected=f"'{name} NODE... SUBCKT_NAME [param=value ...]'")
        full = f"{prefix}{name}"
        if full in self.instances:
            raise loc.error(f"duplicate subcircuit instance name {full} (first at "
                            f"{self.instances[full]})", expected="unique names (case-insensitive)")
        self.instances[full] = loc
        sub_name = positional[-1].upper()
        sub = self.subckts.get(sub_name)
        if sub is None:
            known = ", ".join(sorted(self.subckts)) or "none defined"
            raise loc.error(f"unknown subcircuit {positional[-1][:40]!r}",
                            expected=f"one of: {known}")
        if sub_name in stack:
            raise loc.error(f"subcircuit {sub_name} instantiates itself "
                            f"({' -> '.join((*stack, sub_name))})",
                            expected="no recursive subcircuits")
        nodes = [node(n) for n in positional[:-1]]
        if len(nodes) != len(sub.ports):
            raise loc.error(
                f"{name} connects {len(nodes)} nodes but subcircuit {sub_name} has "
                f"{len(sub.ports)} ports ({' '.join(sub.ports)})",
                expected=f"{len(sub.ports)} nodes before {sub_name}")
        overrides: dict[str, tuple[str, Location]] = {}
        for item in overrides_raw:
            self._read_params(_Line(loc, item), item, overrides)
        unknown = set(overrides) - set(sub.defaults)
        if unknown:
            raise loc.error(f"{name} sets unknown parameter(s) {', '.join(sorted(unknown))} of "
                            f"{sub_name}", expected=f"one of: {', '.join(sub.defaults) or 'none'}")
        local: dict[str, sp.Expr] = {}

        def default_resolve(pname: str) -> sp.Expr:
            # A default may use the subcircuit parameters before it, then globals.
            return local[pname] if pname in local else self.resolve_global(pname)

        for pname, (ptext, ploc) in sub.defaults.items():
            if pname in overrides:
                ptext, ploc = overrides[pname]
                local[pname] = self._value(ptext, ploc, resolve, what=f"parameter {pname}")
            else:
                local[pname] = self._value(ptext, ploc, default_resolve,
                                           what=f"parameter {pname}")

        def sub_resolve(pname: str) -> sp.Expr:
            return local[pname] if pname in local else self.resolve_global(pname)

        port_map = dict(zip(sub.ports, nodes, strict=True))
        self._expand(sub.body, prefix=f"{full}.", ports=port_map, resolve=sub_resolve,
                     via=f"{full} at {loc}", stack=(*stack, sub_name), out=out)


_WAVEFORM_HELP = {
    "SIN": "SIN(offset amplitude freq [delay damping phase_deg])",
    "PULSE": "PULSE(v1 v2 [delay rise fall width period])",
    "PWL": "PWL(t1 v1 t2 v2 ...)",
    "CSV": "CSV(file.csv)",
    "EXP": "EXP(v1 v2 td1 tau1 td2 tau2)",
    "SFFM": "SFFM(offset amplitude carrier_freq modulation_index signal_freq)",
}


_HEADER_DOMAIN_RE = re.compile(r"\(domain=(mechanical|electrical)\)")


def header_domain(text: str) -> Domain | None:
    """The domain a generated deck states in its leading comment lines, if any.

    Analogue decks cannot carry ``.domain`` (SPICE does not know it), so they say
    ``(domain=electrical)`` in a ``*`` comment before the first element; a
    ``.domain`` card still overrides it.

    >>> header_domain("* a deck (domain=electrical);\\nR1 a 0 1")
    <Domain.ELECTRICAL: 'electrical'>
    >>> header_domain("K1 a 0 1\\n* (domain=electrical)") is None
    True
    """
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("*"):
            return None
        found = _HEADER_DOMAIN_RE.search(stripped)
        if found:
            return Domain(found.group(1))
    return None


@paused_gc
def parse_netlist(text: str, *, source: str = "<string>", domain: Domain | str | None = None,
                  base_dir: str | Path | None = None,
                  include_root: str | Path | None = None) -> Netlist:
    """Parse netlist text into a flattened, immutable :class:`Netlist`.

    Parameters
    ----------
    text : the netlist.
    source : the name used in error messages (a file name).
    domain : force a domain (for SPICE files that carry no ``.domain``).
    base_dir : where ``.include`` and ``CSV(...)`` paths start (default: the
        folder of ``source`` when it is a file, else the working folder).
    include_root : for untrusted netlists: ``.include``, ``.lib`` and ``CSV(...)``
        files must resolve inside this folder (symlinks followed); others are
        refused before they are read.  Files shipped as ``ve:NAME`` are allowed.

    Raises
    ------
    NetlistError
        A line that cannot be read (source, line, the text and what was expected),
        including bad ``{expression}`` text and an empty netlist.
    InputFileError
        An ``.include`` or ``CSV(...)`` file that cannot be read safely.

    Examples
    --------
    >>> net = parse_netlist('''
    ... .param m=1 k=4
    ... M1 top m
    ... K1 top 0 k
    ... F1 top 0 10
    ... ''')
    >>> [e.name for e in net.elements], net.nodes
    (['M1', 'K1', 'F1'], ('0', 'top'))
    >>> net.defaults
    mappingproxy({k: 4, m: 1})
    """
    _check_parse_arguments(text, source, base_dir, include_root)
    forced = Domain(domain) if domain is not None else None
    root = Path(include_root).resolve() if include_root is not None else None
    parser = _Parser(source, forced, root)
    if forced is None:  # a deck ve_circuits wrote names its domain in its header comment
        parser.domain = header_domain(text)
    if base_dir is None and not source.startswith("<"):
        base_dir = Path(source).parent
    base = Path(base_dir).resolve() if base_dir is not None else None
    lines = _logical_lines(text, source, base)
    if not lines:
        raise NetlistError("empty netlist: no element lines", source=source, line=1,
                           expected="at least one element line such as 'K1 a 0 4'")
    stack = (Path(source).resolve(),) if not source.startswith("<") else ()
    parser.read(lines, stack, base)
    elements = parser.elements()
    if not elements:
        raise NetlistError("empty netlist: no element lines", source=source,
                           line=lines[-1].location.line,
                           expected="at least one element line such as 'K1 a 0 4'")
    _check_domains(elements)
    _check_valves(elements)
    if any(e.role is Role.FRICTION for e in elements):
        from ve_circuits.netlist.nonlinear import check_pressing

        check_pressing(elements)  # N=f(NAME): a spring or dashpot of this netlist
    seen: dict[str, Element] = {}
    for element in elements:
        if element.name in seen:
            raise element.location.error(
                f"duplicate element name {element.name} (first at {seen[element.name].location})",
                expected="unique names (case-insensitive)")
        seen[element.name] = element
    initial = parser.initial_values()
    used = _used_symbols(elements) | set().union(*(sp.sympify(v.value).free_symbols
                                                   for v in initial))
    symbols = {str(s): s for s in sorted(used, key=str)}
    defaults = {s: v for s, v in sorted(parser.defaults.items(), key=lambda kv: str(kv[0]))
                if s in used}
    return Netlist(
        title=parser.title or source,
        domain=parser.domain or Domain.MECHANICAL,
        elements=tuple(elements),
        defaults=MappingProxyType(defaults),
        symbols=MappingProxyType(symbols),
        source=source,
        warnings=tuple(parser.warnings),
        initial=tuple(initial),
    )


# ---------------------------------------------------------------------------
# The plain fast path: numbers only, no sympy
# ---------------------------------------------------------------------------

_PLAIN_NUMBER = re.compile(r"-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d{1,3})?(meg|[tgkmunpf])?",
                           re.IGNORECASE)
_PLAIN_SCALE = {"t": 12, "g": 9, "meg": 6, "k": 3, "m": -3, "u": -6, "n": -9, "p": -12,
                "f": -15}
_PLAIN_ROLES = (Role.A_STORE, Role.T_STORE, Role.DISSIPATOR, Role.A_SOURCE, Role.T_SOURCE)


def _plain_number(text: str) -> Fraction | None:
    """A plain number as :func:`ve_circuits.netlist.expr.parse_number` reads it, or None
    for anything else (a capital ``M``: SPICE's milli, which the full parser warns of)."""
    match = _PLAIN_NUMBER.fullmatch(text)
    if match is None or len(text) > 40 or "M" in text:
        return None
    suffix = match.group(1)
    value = Fraction(text[: len(text) - len(suffix)] if suffix else text)
    if suffix:
        value *= Fraction(10) ** _PLAIN_SCALE[suffix.lower()]
    if value and not 1e-290 < abs(value) < 1e290:  # the full parser's range checks
        return None
    return value


def _plain_value(text: str, params: Mapping[str, Fraction]) -> Fraction | None:
    """``4``, ``2.5k``, ``k`` or ``{k}`` of a plain netlist; None otherwise."""
    if len(text) > 2 and text[0] == "{" and text[-1] == "}":
        text = text[1:-1].strip()
    if text in params:
        return params[text]
    return _plain_number(text)


def _plain_lines(text: str) -> list[tuple[int, str, str]] | None:
    """(line number, raw line, body) of the lines that are not blank or comments, up
    to ``.end``; None for anything the full parser must see (continuations, control
    characters, a domain named in a header comment)."""
    if text.startswith("\ufeff") or _CONTROL_RE.search(text):
        return None
    out = []
    for number, raw in enumerate(physical_lines(text), start=1):
        stripped = raw.strip()
        if stripped.startswith("*") and "(domain=" in stripped:
            return None
        if not stripped or stripped.startswith("*"):
            continue
        if stripped.startswith("+"):
            return None
        body = stripped.split(";", 1)[0].strip()
        if body.split(None, 1)[0].lower() == ".end" if body else False:
            break
        if body:
            out.append((number, raw, body))
    return out


def _plain_directives(lines: list[tuple[int, str, str]]
                      ) -> tuple[str | None, dict[str, Fraction]] | None:
    """The ``.title`` and the ``.param`` numbers; None for any other directive (or a
    ``.domain`` after an element line, which the full parser refuses)."""
    title, params, elements_seen = None, {}, False
    for _, _, body in lines:
        word, rest = [*body.split(None, 1), ""][:2]
        word = word.lower()
        if not word.startswith("."):
            elements_seen = True
        elif word == ".title":
            title = rest.strip()
        elif word == ".domain" and rest.strip().lower() == "mechanical" and not elements_seen:
            continue
        elif word == ".param" and rest.split():
            for item in rest.split():
                name, sep, value = item.partition("=")
                number = _plain_number(value) if sep else None
                if (number is None or not _PARAM_NAME_RE.fullmatch(name)
                        or name in _RESERVED or name in params):
                    return None
                params[name] = number
        else:
            return None
    return title, params


_PLAIN_REFUSED = re.compile(r"[()=']")  # a waveform, an expression or an option


@dataclass
class _PlainMemo:
    """What :func:`_plain_element` found of the kinds, nodes and values of a netlist so
    far (a generated netlist repeats them on every line): ``None`` for text it refuses."""

    params: Mapping[str, Fraction]
    kinds: dict[str, ElementKind | None] = field(default_factory=dict)
    nodes: dict[str, str | None] = field(default_factory=dict)
    values: dict[tuple[str, str], Fraction | None] = field(default_factory=dict)

    def kind(self, name: str) -> ElementKind | None:
        if name[:2] not in self.kinds:
            kind = kind_of_name(Domain.MECHANICAL, name)
            self.kinds[name[:2]] = kind if (kind is not None
                                             and kind.domain is Domain.MECHANICAL
                                             and kind.role in _PLAIN_ROLES) else None
        return self.kinds[name[:2]]

    def node(self, text: str) -> str | None:
        if text not in self.nodes:
            self.nodes[text] = None if not _NODE_RE.fullmatch(text) else (
                FRAME if text.lower() in _FRAME_ALIASES else text.lower())
        return self.nodes[text]

    def value(self, name: str, kind: ElementKind, text: str) -> Fraction | None:
        """The value of an element ``name`` of ``kind``, or None (not plain, or one the
        full parser refuses at the line); the kind follows from the name's first two
        letters (:meth:`kind`)."""
        key = (name[:2], text)
        if key not in self.values:
            value = _plain_value(text, self.params)
            if value is not None and not kind.is_source and kind.positive and not (
                    value > 0 or (kind.zero_allowed and value == 0)):
                value = None
            self.values[key] = value
        return self.values[key]


def _plain_element(body: str, location: Location, memo: _PlainMemo) -> Element | None:
    """One element line of a plain netlist, as the full parser reads it, or None."""
    fields = body.split()
    name = fields[0]
    kind = memo.kind(name) if _NAME_RE.fullmatch(name) else None
    if kind is None:
        return None
    # no waveform, expression or option; braces only around the whole value ({k})
    if _PLAIN_REFUSED.search(body) or body.count("{") + body.count("}") not in (0, 2):
        return None
    nodes = tuple(memo.node(n) for n in fields[1:-1])
    if None in nodes:
        return None
    if kind.grounded:  # 'M1 top m' or 'M1 top 0 m' (the nodes kept as written)
        if not 1 <= len(nodes) <= 2 or nodes[0] == FRAME or (len(nodes) == 2
                                                              and nodes[1] != FRAME):
            return None
    elif len(nodes) != 2 or nodes[0] == nodes[1]:
        return None
    value = memo.value(name, kind, fields[-1])
    if value is None:
        return None  # not plain, or refused: the full parser says what is wrong, at the line
    source = SourceSpec("DC", (value,)) if kind.is_source else None
    return Element(name.upper(), kind, nodes, value, location, source)


def parse_plain(text: str, *, source: str = "<string>") -> Netlist | None:
    """A netlist of plain numbers read without sympy, or None when it is not one.

    *Plain*: mechanical elements (masses, springs, dashpots, inerters, force and
    motion sources with constant values), ``.title``, ``.domain mechanical``,
    ``.param NAME=NUMBER`` and ``.end``; each value a number with an optional scale
    suffix, a parameter name or ``{name}``.  Anything else -- expressions,
    waveforms, subcircuits, includes, ``.ic``, a capital ``M`` (milli, warned of),
    a value out of range, a duplicate name -- returns None, and the full
    :func:`parse_netlist` reads it (and says what is wrong).

    The netlist returned is the full parser's with every parameter substituted
    (``parse_netlist(text).numeric()``): the same elements, nodes, order and
    locations, its values ``fractions.Fraction`` (exact, as sympy's ``Rational``);
    it has no parameters, so ``--param`` needs the full parser.

    Examples
    --------
    >>> net = parse_plain(".param k=4\\nM1 top 1\\nK1 top 0 k\\nF1 top 0 {k}")
    >>> [(e.name, e.nodes, str(e.value)) for e in net.elements]
    [('M1', ('top',), '1'), ('K1', ('top', '0'), '4'), ('F1', ('top', '0'), '4')]
    >>> parse_plain("K1 a 0 {2*k}") is None
    True
    """
    lines = _plain_lines(text) if isinstance(text, str) else None
    directives = _plain_directives(lines) if lines else None
    if directives is None:
        return None
    title, params = directives
    elements: list[Element] = []
    memo = _PlainMemo(params)
    for number, raw, body in lines:
        if body.startswith("."):
            continue
        element = _plain_element(body, Location(source, number, raw), memo)
        if element is None or len(elements) >= MAX_ELEMENTS:
            return None
        elements.append(element)
    if not elements or len({e.name for e in elements}) != len(elements):
        return None
    return Netlist(title=title or source, domain=Domain.MECHANICAL, elements=tuple(elements),
                   defaults=MappingProxyType({}), symbols=MappingProxyType({}), source=source)


def read_plain_netlist(path: str | Path, *, include_root: str | Path | None = None
                       ) -> Netlist:
    """Read a netlist file by :func:`parse_plain` when it is plain, else by the full parser
    (:func:`read_netlist`: the same errors).  A plain netlist comes back numeric.

    Raises
    ------
    InputFileError
        As :func:`read_netlist`.
    NetlistError
        As :func:`read_netlist`.
    TypeError
        ``path`` is not a path.
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"read_plain_netlist: expected a path (str or pathlib.Path), got "
                        f"{type(path).__name__}")
    path = Path(path)
    data = read_input(path, what="a netlist file")
    text = decode_netlist_bytes(data, str(path))
    plain = parse_plain(text, source=str(path))
    if plain is not None:
        return plain
    return parse_netlist(text, source=str(path), include_root=include_root)


def _check_parse_arguments(text: object, source: object, base_dir: object,
                           include_root: object) -> None:
    """TypeError for a wrong type, before anything is read (not an AttributeError inside)."""
    if not isinstance(text, str):
        hint = " (decode bytes first, or use read_netlist for a file)" \
            if isinstance(text, bytes | bytearray) else ""
        raise TypeError(f"parse_netlist: expected the netlist text as a str, got "
                        f"{type(text).__name__}{hint}")
    if not isinstance(source, str):
        raise TypeError(f"parse_netlist: source must be a str, got {type(source).__name__}")
    for name, value in (("base_dir", base_dir), ("include_root", include_root)):
        if value is not None and not isinstance(value, str | Path):
            raise TypeError(f"parse_netlist: {name} must be a path (str or pathlib.Path), "
                            f"got {type(value).__name__}")


def read_netlist(path: str | Path, *, domain: Domain | str | None = None,
                 include_root: str | Path | None = None) -> Netlist:
    """Read and parse a netlist file (UTF-8 text).

    Raises
    ------
    InputFileError
        A missing file, a folder, FIFO, device, symlink loop or a file over
        :data:`ve_circuits.safeio.MAX_INPUT_BYTES` (a :class:`NetlistError`).
    NetlistError
        A binary or non-UTF-8 file, or bad netlist text (file and line).
    TypeError
        ``path`` is not a path.
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"read_netlist: expected a path (str or pathlib.Path), got "
                        f"{type(path).__name__}")
    path = Path(path)
    data = read_input(path, what="a netlist file")
    return parse_netlist(decode_netlist_bytes(data, str(path)), source=str(path), domain=domain,
                         include_root=include_root)
