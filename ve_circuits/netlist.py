"""Netlist records and the parser that builds them.

A netlist is SPICE-flavoured text, one element per line (see ``docs/netlist.md``).
:func:`parse_netlist` turns text into an immutable :class:`Netlist`: subcircuits
are flattened, ``.include`` files are read, parameters become sympy symbols
(numbers given with ``.param`` are their defaults) and every element remembers
the file and line it came from.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import sympy as sp

from .elements import Domain, ElementKind, Role, kind_for, letters
from .errors import NetlistError
from .expr import ExpressionError, parse_expression, parse_number

__all__ = [
    "FRAME",
    "Element",
    "Location",
    "Netlist",
    "SourceSpec",
    "parse_netlist",
    "read_netlist",
]

#: The reference node: the fixed frame (mechanical) or ground (electrical).
FRAME = "0"
_FRAME_ALIASES = {"0", "gnd"}

_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_.\-]*$")
_PARAM_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NODE_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
_RESERVED = {"pi", "sqrt", "exp", "log", "sin", "cos", "s", "t"}
_WAVEFORMS = {"SIN": (2, 6), "PULSE": (2, 7), "PWL": (2, None), "CSV": (1, 1)}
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
        return NetlistError(
            message, source=self.source, line=self.line, text=self.text, expected=expected
        )

    def __str__(self) -> str:
        return f"{self.source}:{self.line}"


@dataclass(frozen=True)
class SourceSpec:
    """What a source applies: a constant (step at t = 0) or a SPICE waveform.

    ``kind`` is ``"DC"``, ``"SIN"``, ``"PULSE"``, ``"PWL"`` or ``"CSV"``; ``args``
    are sympy expressions in SPICE's argument order; ``path`` is the resolved
    CSV file for ``"CSV"``.
    """

    kind: str
    args: tuple[sp.Expr, ...] = ()
    path: Path | None = None

    def substitute(self, values: Mapping[sp.Symbol, sp.Expr]) -> SourceSpec:
        return replace(self, args=tuple(sp.sympify(a).subs(values, simultaneous=True) for a in self.args))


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
    """

    title: str
    domain: Domain
    elements: tuple[Element, ...]
    defaults: Mapping[sp.Symbol, sp.Rational]
    symbols: Mapping[str, sp.Symbol]
    source: str
    warnings: tuple[str, ...] = ()
    _index: Mapping[str, Element] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", MappingProxyType({e.name: e for e in self.elements}))

    def element(self, name: str) -> Element:
        """The element called ``name`` (case-insensitive); ``KeyError`` if none."""
        return self._index[name.upper()]

    def has_element(self, name: str) -> bool:
        return name.upper() in self._index

    @property
    def nodes(self) -> tuple[str, ...]:
        """All node names, the frame first, then in order of appearance."""
        seen: dict[str, None] = {FRAME: None}
        for element in self.elements:
            for node in (*element.nodes, FRAME) if element.role is Role.A_STORE else element.nodes:
                seen.setdefault(node, None)
        return tuple(seen)

    @property
    def sources(self) -> tuple[Element, ...]:
        return tuple(e for e in self.elements if e.kind.is_source)

    @property
    def free_symbols(self) -> frozenset[sp.Symbol]:
        """Parameter symbols with no numeric default."""
        used: set[sp.Symbol] = set()
        for element in self.elements:
            used |= sp.sympify(element.value).free_symbols
            if element.source is not None:
                for arg in element.source.args:
                    used |= sp.sympify(arg).free_symbols
        return frozenset(s for s in used if s not in self.defaults)

    def with_values(self, values: Mapping[str, object]) -> Netlist:
        """A new netlist with the named parameters replaced by numbers.

        ``values`` maps parameter names to numbers (or numeric strings with a
        SPICE suffix).  Unknown names raise ``KeyError`` naming the known ones.

        >>> net = parse_netlist(".param k=4\\nK1 a 0 k\\nF1 a 0 1")
        >>> net.with_values({"k": 2}).element("K1").value
        2
        """
        subs: dict[sp.Symbol, sp.Expr] = {}
        for name, raw in values.items():
            symbol = self.symbols.get(name)
            if symbol is None:
                known = ", ".join(sorted(self.symbols)) or "none"
                raise KeyError(f"no parameter {name!r} in {self.source} (parameters: {known})")
            subs[symbol] = _to_number(raw)
        elements = []
        for element in self.elements:
            value = sp.sympify(element.value).subs(subs, simultaneous=True)
            _check_value(element.kind, value, element.location)
            source = element.source.substitute(subs) if element.source else None
            elements.append(replace(element, value=value, source=source))
        defaults = {s: v for s, v in self.defaults.items() if s not in subs}
        symbols = {n: s for n, s in self.symbols.items() if s not in subs}
        return replace(self, elements=tuple(elements), defaults=MappingProxyType(defaults),
                       symbols=MappingProxyType(symbols))

    def numeric(self, values: Mapping[str, object] | None = None) -> Netlist:
        """A new netlist with every parameter a number (defaults, then ``values``).

        Raises :class:`NetlistError` at the first element line that uses a
        parameter with no value.
        """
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


def _to_number(raw: object) -> sp.Expr:
    if isinstance(raw, sp.Basic):
        return raw
    if isinstance(raw, bool):
        raise TypeError(f"expected a number, got {raw!r}")
    if isinstance(raw, int):
        return sp.Integer(raw)
    if isinstance(raw, float):
        return sp.Rational(repr(raw))
    if isinstance(raw, str):
        try:
            return parse_number(raw)
        except ExpressionError as err:
            raise ValueError(f"{err.message} (expected a number such as 4, 0.2 or 2.5k)") from None
    raise TypeError(f"expected a number, got {type(raw).__name__}")


def _check_value(kind: ElementKind, value: sp.Expr, location: Location) -> None:
    if not kind.positive:
        return
    if value.is_number:
        number = complex(value.evalf())
        if number.imag != 0 or number.real <= 0:
            raise location.error(
                f"{kind.value_name} must be positive, got {value}",
                expected=f"a positive {kind.value_name} in {kind.unit}",
            )


# ---------------------------------------------------------------------------
# Reading text into logical lines
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Line:
    location: Location
    body: str  # comments removed, continuations joined


def _decode(data: bytes, source: str) -> str:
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


def _logical_lines(text: str, source: str) -> list[_Line]:
    lines: list[_Line] = []
    for number, raw in enumerate(text.splitlines(), start=1):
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
            lines[-1] = _Line(loc, joined)
            continue
        if not body:
            continue
        lines.append(_Line(Location(source, number, raw), body))
    return lines


def _split_fields(body: str, location: Location) -> list[str]:
    """Split on white space, keeping ``{...}`` and ``(...)`` groups whole and
    gluing ``name = value`` into one field."""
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
    def __init__(self, source: str, domain: Domain | None) -> None:
        self.source = source
        self.forced_domain = domain
        self.domain: Domain | None = domain
        self.domain_location: Location | None = None
        self.title: str | None = None
        self.params: dict[str, _ParamDef] = {}
        self.subckts: dict[str, _Subckt] = {}
        self.top: list[_Line] = []
        self.warnings: list[str] = []
        # resolved parameters
        self.values: dict[str, sp.Expr] = {}
        self.defaults: dict[sp.Symbol, sp.Rational] = {}
        self.symbols: dict[str, sp.Symbol] = {}
        self._resolving: list[str] = []

    # -- pass 1: structure ---------------------------------------------------

    def read(self, lines: list[_Line], include_stack: tuple[Path, ...], base: Path | None) -> bool:
        """Collect directives, subcircuits and element lines. Returns False at ``.end``."""
        it: Iterator[_Line] = iter(lines)
        for line in it:
            word = line.body.split()[0].lower()
            if word == ".end":
                return False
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
                    raise line.location.error("'.control' without '.endc'")
            elif word == ".include" or word == ".inc":
                if not self._include(line, include_stack, base):
                    return False
            elif word.startswith("."):
                self._directive(line, word)
            else:
                self.top.append(line)
        return True

    def _include(self, line: _Line, stack: tuple[Path, ...], base: Path | None) -> bool:
        parts = line.body.split(None, 1)
        if len(parts) < 2:
            raise line.location.error("'.include' needs a file name", expected=".include FILE")
        name = parts[1].strip().strip("'\"")
        folder = base if base is not None else Path.cwd()
        path = (folder / name).resolve()
        if path in stack:
            raise line.location.error(f"'.include {name}' includes itself (include cycle: "
                                      + " -> ".join(p.name for p in (*stack, path)) + ")")
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise line.location.error(f"included file {name!r} not found (looked for {path})",
                                      expected="a path relative to the including file") from None
        except OSError as err:
            raise line.location.error(f"cannot read included file {name!r}: {err.strerror}") \
                from None
        text = _decode(data, str(path))
        return self.read(_logical_lines(text, str(path)), (*stack, path), path.parent)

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
                                          expected="'.domain mechanical' or '.domain electrical'") \
                    from None
            if self.top:
                raise line.location.error("'.domain' after the first element",
                                          expected="'.domain' before any element line")
            if self.domain_location is not None and domain is not self.domain:
                raise line.location.error(
                    f"second '.domain' disagrees with {self.domain_location}")
            if self.forced_domain is not None and domain is not self.forced_domain:
                raise line.location.error(
                    f"netlist declares {domain.value} but {self.forced_domain.value} was asked for")
            self.domain = domain
            self.domain_location = line.location
        elif word == ".param":
            self._read_params(line, rest, self.params)
        elif word in _SPICE_ANALYSIS and (self.domain or Domain.MECHANICAL) is Domain.ELECTRICAL:
            self.warnings.append(f"{line.location}: SPICE analysis card {word} ignored")
        else:
            raise line.location.error(
                f"unknown directive {word!r}",
                expected=".title .domain .param .include .subckt .ends .end",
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
                raise line.location.error(f"parameter {name!r} defined twice (first at {prev})")
            into[name] = _ParamDef(value, line.location) if into is self.params \
                else (value, line.location)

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
                ports.append(self._node(f, line.location))
        if name in self.subckts:
            raise line.location.error(
                f"subcircuit {name!r} defined twice (first at {self.subckts[name].location})")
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
            # A name with no .param value is a free symbol.
            symbol = self.symbols.setdefault(name, sp.Symbol(name))
            return symbol
        if name in self._resolving:
            chain = " -> ".join([*self._resolving[self._resolving.index(name):], name])
            raise definition.location.error(f"parameter {name!r} is defined in terms of itself "
                                            f"({chain})")
        self._resolving.append(name)
        try:
            value = self._value(definition.text, definition.location, self.resolve_global,
                                what=f"parameter {name}")
        finally:
            self._resolving.pop()
        if value.is_number:
            # A number given by .param: the parameter stays a symbol with a default.
            symbol = self.symbols.setdefault(name, sp.Symbol(name))
            self.defaults[symbol] = sp.nsimplify(value) if not value.is_Rational else value
            self.values[name] = symbol
            return symbol
        self.values[name] = value
        return value

    def _value(self, text: str, location: Location, resolve: Callable[[str], sp.Expr],
               *, what: str) -> sp.Expr:
        raw = text
        if text.startswith("{") and text.endswith("}"):
            raw = text[1:-1]
        elif text.startswith("'") and text.endswith("'") and len(text) > 1:
            raw = text[1:-1]
        try:
            return parse_expression(raw, resolve)
        except ExpressionError as err:
            raise location.error(f"bad value {text!r} for {what}: {err.message}",
                                 expected="a number (with optional suffix T G MEG K M U N P F),"
                                 " a parameter name or {expression}") from None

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
        if not _NODE_RE.match(text):
            raise location.error(f"bad node name {text!r}",
                                 expected="letters, digits, _ . -  (0 or gnd is the frame)")
        return node

    def _expand(self, lines: list[_Line], *, prefix: str, ports: dict[str, str],
                resolve: Callable[[str], sp.Expr], via: str, stack: tuple[str, ...],
                out: list[Element]) -> None:
        domain = self.domain or Domain.MECHANICAL
        for line in lines:
            loc = replace(line.location, via=via) if via else line.location
            fields = _split_fields(line.body, loc)
            name = fields[0]
            if not _NAME_RE.match(name):
                raise loc.error(f"bad element name {name!r}",
                                expected="a letter followed by letters, digits or _")
            letter = name[0].upper()

            def node(text: str, loc: Location = loc) -> str:
                n = self._node(text, loc)
                if n == FRAME:
                    return FRAME
                if n in ports:
                    return ports[n]
                return f"{prefix}{n}" if prefix else n

            if letter == "X":
                self._instance(fields, loc, node, prefix=prefix, resolve=resolve, stack=stack,
                               out=out)
                continue
            kind = kind_for(domain, letter)
            if kind is None:
                raise loc.error(f"unknown element letter {letter!r} in a {domain.value} netlist",
                                expected=f"one of {letters(domain)} X")
            out.append(self._element(kind, f"{prefix}{name.upper()}", fields, loc, node,
                                     resolve))

    def _element(self, kind: ElementKind, name: str, fields: list[str], loc: Location,
                 node: Callable[[str], str], resolve: Callable[[str], sp.Expr]) -> Element:
        args = fields[1:]
        what = f"{kind.noun} {name}"
        if kind.role is Role.A_STORE and kind.domain is Domain.MECHANICAL:
            if len(args) == 2:
                nodes = (node(args[0]),)
                value_fields = args[1:]
            elif len(args) == 3:
                nodes = (node(args[0]), node(args[1]))
                if nodes[1] != FRAME:
                    raise loc.error(f"mass {name} has second node {args[1]!r}: a mass is always "
                                    "referenced to the inertial frame",
                                    expected=f"'{name} NODE VALUE' or '{name} NODE 0 VALUE'")
                if nodes[0] == FRAME:
                    raise loc.error(f"mass {name} sits on the frame", expected="a moving node")
                value_fields = args[2:]
            elif len(args) < 2:
                raise loc.error(f"{what} needs a node and a value",
                                expected=f"'{name} NODE VALUE'")
            else:
                raise loc.error(f"too many fields for {what}", expected=f"'{name} NODE VALUE'")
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
            value, source = self._source(value_fields, loc, resolve, what)
            return Element(name, kind, nodes, value, loc, source)
        if len(value_fields) != 1:
            raise loc.error(f"too many fields for {what}: {' '.join(value_fields)!r}",
                            expected=f"one value ({kind.value_name} in {kind.unit})")
        value = self._value(value_fields[0], loc, resolve, what=what)
        _check_value(kind, self._with_defaults(value), loc)
        return Element(name, kind, nodes, value, loc)

    def _with_defaults(self, value: sp.Expr) -> sp.Expr:
        return value.subs(self.defaults)

    def _source(self, fields: list[str], loc: Location, resolve: Callable[[str], sp.Expr],
                what: str) -> tuple[sp.Expr, SourceSpec]:
        if fields and fields[0].upper() == "DC":
            fields = fields[1:]
        if len(fields) != 1:
            raise loc.error(f"bad value for {what}: {' '.join(fields) or 'nothing'}",
                            expected="a constant, SIN(...), PULSE(...), PWL(...) or CSV(file)")
        text = fields[0]
        match = re.match(r"^([A-Za-z]+)\s*\((.*)\)$", text, re.S)
        if match and match.group(1).upper() in _WAVEFORMS:
            kind = match.group(1).upper()
            inner = match.group(2)
            low, high = _WAVEFORMS[kind]
            if kind == "CSV":
                path_text = inner.strip().strip("'\"")
                if not path_text:
                    raise loc.error("CSV() needs a file name", expected="CSV(path/to/file.csv)")
                base = Path(loc.source).parent if not loc.source.startswith("<") else Path.cwd()
                path = (base / path_text).resolve()
                return sp.Integer(0), SourceSpec("CSV", (), path)
            parts = _split_fields(inner.replace(",", " "), loc)
            if len(parts) < low or (high is not None and len(parts) > high):
                count = f"{low} to {high}" if high else f"at least {low}"
                raise loc.error(f"{kind}() takes {count} values, got {len(parts)}",
                                expected=_WAVEFORM_HELP[kind])
            if kind == "PWL" and len(parts) % 2:
                raise loc.error("PWL() needs time-value pairs, got an odd count",
                                expected=_WAVEFORM_HELP[kind])
            args = tuple(self._value(p, loc, resolve, what=f"{what} {kind}()") for p in parts)
            offset = args[0] if kind in ("SIN", "PULSE") else (args[1] if args else 0)
            return sp.sympify(offset), SourceSpec(kind, args)
        if match:
            raise loc.error(f"unknown waveform {match.group(1)!r} for {what}",
                            expected="SIN PULSE PWL CSV")
        value = self._value(text, loc, resolve, what=what)
        return value, SourceSpec("DC", (value,))

    def _instance(self, fields: list[str], loc: Location, node: Callable[[str], str], *,
                  prefix: str, resolve: Callable[[str], sp.Expr], stack: tuple[str, ...],
                  out: list[Element]) -> None:
        name = fields[0].upper()
        positional = [f for f in fields[1:] if "=" not in f]
        overrides_raw = [f for f in fields[1:] if "=" in f]
        if not positional:
            raise loc.error(f"subcircuit instance {name} names no subcircuit",
                            expected=f"'{name} NODE... SUBCKT_NAME [param=value ...]'")
        sub_name = positional[-1].upper()
        sub = self.subckts.get(sub_name)
        if sub is None:
            known = ", ".join(sorted(self.subckts)) or "none defined"
            raise loc.error(f"unknown subcircuit {positional[-1]!r}",
                            expected=f"one of: {known}")
        if sub_name in stack:
            raise loc.error(f"subcircuit {sub_name} instantiates itself "
                            f"({' -> '.join((*stack, sub_name))})")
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
        for pname, (ptext, ploc) in sub.defaults.items():
            if pname in overrides:
                ptext, ploc = overrides[pname]
                local[pname] = self._value(ptext, ploc, resolve, what=f"parameter {pname}")
            else:
                local[pname] = self._value(ptext, ploc, self.resolve_global,
                                           what=f"parameter {pname}")

        def sub_resolve(pname: str) -> sp.Expr:
            return local[pname] if pname in local else self.resolve_global(pname)

        port_map = dict(zip(sub.ports, nodes, strict=True))
        self._expand(sub.body, prefix=f"{prefix}{name}.", ports=port_map, resolve=sub_resolve,
                     via=f"{prefix}{name} at {loc}", stack=(*stack, sub_name), out=out)


_WAVEFORM_HELP = {
    "SIN": "SIN(offset amplitude freq [delay damping phase])",
    "PULSE": "PULSE(v1 v2 [delay rise fall width period])",
    "PWL": "PWL(t1 v1 t2 v2 ...)",
    "CSV": "CSV(file.csv)",
}


def parse_netlist(text: str, *, source: str = "<string>", domain: Domain | str | None = None,
                  base_dir: str | Path | None = None) -> Netlist:
    """Parse netlist text into a flattened, immutable :class:`Netlist`.

    Parameters
    ----------
    text : the netlist.
    source : the name used in error messages (a file name).
    domain : force a domain (for SPICE files that carry no ``.domain``).
    base_dir : where ``.include`` and ``CSV(...)`` paths start (default: the
        folder of ``source`` when it is a file, else the working folder).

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
    forced = Domain(domain) if domain is not None else None
    parser = _Parser(source, forced)
    lines = _logical_lines(text, source)
    if not lines:
        raise NetlistError("empty netlist: no element lines", source=source, line=1,
                           expected="at least one element line such as 'K1 a 0 4'")
    if base_dir is None and not source.startswith("<"):
        base_dir = Path(source).parent
    base = Path(base_dir).resolve() if base_dir is not None else None
    stack = (Path(source).resolve(),) if not source.startswith("<") else ()
    parser.read(lines, stack, base)
    elements = parser.elements()
    if not elements:
        raise NetlistError("empty netlist: no element lines", source=source,
                           line=lines[-1].location.line,
                           expected="at least one element line such as 'K1 a 0 4'")
    seen: dict[str, Element] = {}
    for element in elements:
        if element.name in seen:
            raise element.location.error(
                f"duplicate element name {element.name} (first at {seen[element.name].location})",
                expected="unique names (case-insensitive)")
        seen[element.name] = element
    used: set[sp.Symbol] = set()
    for element in elements:
        used |= sp.sympify(element.value).free_symbols
        if element.source:
            for arg in element.source.args:
                used |= sp.sympify(arg).free_symbols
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
    )


def read_netlist(path: str | Path, *, domain: Domain | str | None = None) -> Netlist:
    """Read and parse a netlist file (UTF-8 text).

    Raises :class:`NetlistError` for a missing, binary or non-UTF-8 file.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise NetlistError("no such file", source=str(path), expected="an existing netlist file") \
            from None
    except IsADirectoryError:
        raise NetlistError("is a folder, not a netlist file", source=str(path)) from None
    except OSError as err:
        raise NetlistError(f"cannot read file: {err.strerror}", source=str(path)) from None
    return parse_netlist(_decode(data, str(path)), source=str(path), domain=domain)
