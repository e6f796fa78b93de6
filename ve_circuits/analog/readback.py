"""Read an electrical analogue deck with plungers and valves back into its netlist.

``ve-circuits analog`` writes the electrical analogue of a netlist with hydraulic
elements, plungers and check valves (:mod:`ve_circuits.analog.hydraulic`): the
plunger as a pair of VCCS ``G`` (force-current, a gyrator) or as a VCVS ``E``,
a 0 V ammeter and a CCCS ``F`` (force-voltage, an ideal transformer,
:mod:`ve_circuits.analog.transformer`), each valve as an ammeter, an
opening-pressure source and a voltage-controlled switch ``S`` with its
``.model ... sw(...)`` card.  This module reads such a deck: it recognises
those patterns and writes the mechanical and hydraulic netlist again
(``HA``, ``HR``, ``HC``, ``HL``, ``HP``, ``HQ``, ``HV``; in a netlist with no
mechanical part, ``.domain hydraulic`` and ``R C L P Q V``).

=====================================================  ===========================
deck                                                   netlist
=====================================================  ===========================
``G1 MA MB HA HB A`` + ``G2 HB HA MA MB A``            ``HA MA MB HA HB A``
``E1 N1 X HA HB A`` + ``V1 X N2 0`` + ``F1 HB HA V1 A``  ``HA`` on the dual of N1-N2
``V IN N1 0`` + ``V N1 N2 P`` + ``S N2 OUT N2 OUT M``  ``HV IN OUT Ron= Popen=P Roff=``
=====================================================  ===========================

The ammeter and the opening-pressure source of a valve are optional (a switch
``S N+ N- N+ N- M`` alone is a valve opening at the model's ``vt``).  Which
elements are hydraulic: those joined (through nodes other than ground) to a
plunger's hydraulic side or to a valve; in a part joined to neither, those the
writer named after a hydraulic element (``r_hr1``, ``c_hc1``, ``l_hl1``,
``v_hp1``, ``i_hq1``, or ``r_r1`` ... ``v_p1`` from a ``.domain hydraulic``
netlist) when every element of that part is so named.  Everything else is
mechanical and maps back by the analogy.  The writer's stand-ins are undone:
a switch ``RON`` equal to 1e-6 x the smallest other hydraulic resistance is an
ideal valve (no ``Ron``), a ``ROFF`` equal to 1e6 x the largest a leak-free one
(no ``Roff``).

Refused, with ``FILE:LINE: error:``: a controlled source that is not one of
those patterns (a lone ``G``, an ``E`` without its ammeter, an ``F`` naming a
missing ``V``), ``E``/``F``/``G`` in non-linear or polynomial form, ``H``,
``B`` and other SPICE elements, a switch without its ``.model``, a switch model
with hysteresis or another model type, and controlled sources or switches
inside a ``.subckt``.  Gains and model values must be numbers.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import networkx as nx
import sympy as sp

from ve_circuits.analog.analogy import (
    INVERTED,
    Analogy,
    as_analogy,
    back_letter,
    dual_ends,
    format_value,
    source_text,
)
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role, kind_for
from ve_circuits.netlist.expr import parse_number
from ve_circuits.netlist.parser import (
    FRAME,
    Element,
    Location,
    Netlist,
    decode_netlist_bytes,
    header_domain,
    parse_netlist,
    physical_lines,
)
from ve_circuits.safeio import read_input

__all__ = ["Deck", "ReadBack", "is_electrical_text", "parse_deck", "read_back", "read_deck"]

_CARD_LETTERS = "EFGS"
_FORMS = {
    "E": "'Ename N+ N- NC+ NC- GAIN' (a linear VCVS, GAIN a number)",
    "G": "'Gname N+ N- NC+ NC- GM' (a linear VCCS, GM a number)",
    "F": "'Fname N+ N- VNAME GAIN' (a linear CCCS sensing a V source, GAIN a number)",
    "S": "'Sname N+ N- NC+ NC- MODEL' (a voltage switch with a '.model MODEL sw(...)' card)",
}
_MODEL_KEYS = {"vt", "vh", "ron", "roff"}
_HYD_NAME = {"C": ("HC", "C"), "L": ("HL", "L"), "R": ("HR", "R"), "V": ("HP", "P"),
             "I": ("HQ", "Q")}
_WRITER_NAME = re.compile(r"([a-z])_([a-z][a-z0-9_]*)", re.I)
_FRAME_ALIASES = {"0", "gnd"}
_TRANSFORMER = ("the ideal-transformer pattern 'E N1 X HA HB A', 'V X N2 0' (an ammeter "
                "joined to the E alone at X) and 'F HB HA V A' (same A)")
_GYRATOR = ("the plunger's gyrator pair 'G_m MA MB HA HB A' and 'G_h HB HA MA MB A' "
            "(same A)")


@dataclass(frozen=True)
class _Card:
    """A controlled source or switch line: letter, name, nodes, control, value, where."""

    letter: str
    name: str
    nodes: tuple[str, str]
    control: tuple[str, ...]  # (NC+, NC-) or (VNAME,) or (NC+, NC-, MODEL)
    gain: sp.Rational
    location: Location


@dataclass(frozen=True)
class _Model:
    name: str
    values: Mapping[str, sp.Rational]
    location: Location


@dataclass(frozen=True)
class Deck:
    """An electrical deck split into its R L C V I netlist and its controlled cards.

    Attributes
    ----------
    netlist : the deck without its ``E F G S`` lines and ``.model`` cards (electrical).
    cards : the controlled sources and switches, in file order.
    models : the switch models by (lower-case) name.
    """

    netlist: Netlist
    cards: tuple[_Card, ...]
    models: Mapping[str, _Model]

    @property
    def needs_read_back(self) -> bool:
        """True when the deck has controlled sources, switches or writer-named hydraulic parts."""
        return bool(self.cards) or any(_hydraulic_name(e) for e in self.netlist.elements)


@dataclass(frozen=True)
class ReadBack:
    """A deck read back into the mechanical and hydraulic netlist it is the analogue of.

    Attributes
    ----------
    netlist : the netlist (mechanical with ``H`` elements, or ``.domain hydraulic``).
    text : the same as netlist text, with a header saying what came from what.
    analogy : the analogy the mechanical part was read with.
    notes : one line per recognised pattern or undone stand-in.
    """

    netlist: Netlist
    text: str
    analogy: Analogy
    notes: tuple[str, ...]


# ---------------------------------------------------------------------------
# Reading the deck
# ---------------------------------------------------------------------------


def _is_card(word: str) -> bool:
    return (word[:1].upper() in _CARD_LETTERS and word[1:2] != "") or word.lower() == ".model"


def _split_cards(text: str, source: str) -> tuple[str, list[tuple[Location, str]]]:
    """The text with E F G S lines and .model cards blanked (line numbers kept) and those
    lines as (location, body with continuations joined)."""
    out: list[str] = []
    cards: list[tuple[Location, str]] = []
    depth = 0
    taking = False
    in_control = False
    for number, raw in enumerate(physical_lines(text), start=1):
        stripped = raw.strip()
        body = stripped.split(";", 1)[0].strip()
        word = body.split()[0].lower() if body else ""
        if in_control or word == ".control":
            in_control = word != ".endc"
            taking = False
            out.append(raw)
            continue
        if stripped.startswith("+") and taking:
            loc, joined = cards[-1]
            cards[-1] = (replace(loc, text=f"{loc.text.strip()} {stripped}"),
                         f"{joined} {body[1:].strip()}")
            out.append("")
            continue
        if not body or stripped.startswith("*"):
            out.append(raw)
            continue
        depth += {".subckt": 1, ".ends": -1}.get(word, 0)
        taking = _is_card(body.split()[0])
        if taking:
            loc = Location(source, number, raw)
            if depth > 0:
                raise loc.error("a controlled source, switch or .model inside a .subckt "
                                "cannot be read back",
                                expected="E F G S lines and .model cards at the top level")
            cards.append((loc, body))
            out.append("")
        elif not word.startswith(".") and "." in body.split()[0]:
            # the writer names a subcircuit's element after its path (c_x1.m1): no '.' here
            first = body.split()[0]
            out.append(raw.replace(first, first.replace(".", "_"), 1))
        else:
            out.append(raw)
        if word == ".end":
            break
    return "\n".join(out), cards


def _node(text: str, loc: Location) -> str:
    node = text.lower()
    if node in _FRAME_ALIASES:
        return FRAME
    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_\-]*", text):
        raise loc.error(f"bad node name {text[:40]!r}",
                        expected="ASCII letters, digits, _ and - (0 or gnd is the frame)")
    return node


def _number(text: str, loc: Location, what: str) -> sp.Rational:
    try:
        return parse_number(text)
    except ValueError:
        raise loc.error(f"{what} {text[:40]!r} is not a number",
                        expected="a number such as 0.01 or 1e9 (no expressions here)") from None


def _card(loc: Location, body: str) -> _Card:
    fields = body.split()
    name, letter = fields[0].upper().replace(".", "_"), fields[0][0].upper()
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_.]*", fields[0]):
        raise loc.error(f"bad element name {fields[0][:40]!r}",
                        expected="an ASCII letter followed by letters, digits or _")
    size = {"E": 6, "G": 6, "F": 5, "S": 6}[letter]
    extra = fields[6:] if letter == "S" else []
    if len(fields) != size and not (letter == "S" and [f.lower() for f in extra] in
                                    (["on"], ["off"])):
        kind = {"E": "VCVS", "G": "VCCS", "F": "CCCS", "S": "switch"}[letter]
        raise loc.error(f"{kind} {name}: cannot read this form ({len(fields)} fields)",
                        expected=_FORMS[letter])
    nodes = (_node(fields[1], loc), _node(fields[2], loc))
    if letter == "F":
        return _Card(letter, name, nodes, (fields[3].upper(),),
                     _number(fields[4], loc, f"the gain of {name}"), loc)
    control = (_node(fields[3], loc), _node(fields[4], loc))
    if letter == "S":
        return _Card(letter, name, nodes, (*control, fields[5].lower()), sp.Integer(0), loc)
    return _Card(letter, name, nodes, control, _number(fields[5], loc, f"the gain of {name}"),
                 loc)


def _model(loc: Location, body: str) -> _Model:
    m = re.fullmatch(r"\.model\s+(\S+)\s+([A-Za-z]+)\s*(?:\((.*)\)|(.*))", body, re.I | re.S)
    if m is None:
        raise loc.error("cannot read this .model card", expected=".model NAME sw(vt=0 vh=0 "
                        "ron=R roff=R)")
    name, kind = m.group(1).lower(), m.group(2).lower()
    if kind != "sw":
        raise loc.error(f"model {name} is a {kind!r} model: only voltage-switch models (sw) "
                        "are read back", expected=".model NAME sw(vt=0 vh=0 ron=R roff=R)")
    values: dict[str, sp.Rational] = {}
    for pair in re.split(r"[\s,]+", (m.group(3) or m.group(4) or "").strip()):
        if not pair:
            continue
        key, _, value = pair.partition("=")
        if key.lower() not in _MODEL_KEYS or not value:
            raise loc.error(f"switch model {name}: cannot read {pair[:40]!r}",
                            expected="vt=V vh=V ron=R roff=R, each a number")
        values[key.lower()] = _number(value, loc, f"{key} of model {name}")
    return _Model(name, values, loc)


def parse_deck(text: str, *, source: str = "<string>") -> Deck:
    """Split an electrical deck into its R L C V I netlist and its E F G S cards.

    Raises
    ------
    NetlistError
        A line that cannot be read (file and line), including a controlled
        source or switch of a form that is not read back, or one inside a ``.subckt``.
    TypeError
        ``text`` is not a string.

    Examples
    --------
    >>> deck = parse_deck("C1 a 0 2\\nG1 a 0 h 0 0.01\\nG2 0 h a 0 0.01\\nR1 h 0 1e9")
    >>> [e.name for e in deck.netlist.elements], [c.name for c in deck.cards]
    (['C1', 'R1'], ['G1', 'G2'])
    """
    if not isinstance(text, str):
        raise TypeError(f"parse_deck: expected the deck as text (str), got {type(text).__name__}")
    rest, raw_cards = _split_cards(text, source)
    cards: list[_Card] = []
    models: dict[str, _Model] = {}
    for loc, body in raw_cards:
        if body.split()[0].lower() == ".model":
            model = _model(loc, body)
            models[model.name] = model
        else:
            cards.append(_card(loc, body))
    if cards and not any(ln.strip() and not ln.strip().startswith(("*", "."))
                 for ln in physical_lines(rest)):
        raise cards[0].location.error("the deck has controlled sources or switches and no "
                                      "R L C V I element",
                                      expected="the analogue deck 've-circuits analog' wrote")
    netlist = parse_netlist(rest, source=source, domain=Domain.ELECTRICAL)
    names = {e.name for e in netlist.elements}
    for card in cards:
        if card.name in names:
            raise card.location.error(f"duplicate element name {card.name}",
                                      expected="unique names (case-insensitive)")
        names.add(card.name)
    return Deck(netlist, tuple(cards), models)


def read_deck(path: str | Path) -> Deck:
    """Read an electrical deck file (see :func:`parse_deck`).

    Raises
    ------
    InputFileError
        A file that cannot be read safely.
    NetlistError
        Bad deck text (file and line).
    """
    path = Path(path)
    return parse_deck(decode_netlist_bytes(read_input(path, what="a netlist file"), str(path)),
                      source=str(path))


def is_electrical_text(text: str, domain: str | None) -> bool:
    """The deck is read as electrical: ``domain`` says so, or its header comment does.

    Raises
    ------
    ValueError
        ``domain`` is not a domain's name.

    >>> is_electrical_text("* a deck (domain=electrical)\\nR1 a 0 1", None)
    True
    """
    if domain is not None:
        return Domain(domain) is Domain.ELECTRICAL
    return header_domain(text) is Domain.ELECTRICAL


# ---------------------------------------------------------------------------
# Patterns
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plunger:
    """A recognised plunger: its mechanical pair (the dual's ends for force-voltage), its
    hydraulic pair, its area, the cards it came from and the line of the first."""

    stem: str
    mech: tuple[str, str]
    hyd: tuple[str, str]
    area: sp.Rational
    parts: tuple[str, ...]
    location: Location


@dataclass(frozen=True)
class _Valve:
    stem: str
    nodes: tuple[str, str]
    ron: sp.Rational
    popen: sp.Rational
    roff: sp.Rational
    parts: tuple[str, ...]
    location: Location


def _terminals(deck: Deck) -> dict[str, list[str]]:
    """Node -> names of the elements and cards touching it (controls included)."""
    out: dict[str, list[str]] = {}
    for e in deck.netlist.elements:
        for n in e.nodes:
            out.setdefault(n, []).append(e.name)
    for c in deck.cards:
        for n in (*c.nodes, *(c.control[:2] if c.letter != "F" else ())):
            out.setdefault(n, []).append(c.name)
    return out


def _stem(name: str) -> str:
    """The writer's element name without its SPICE letter (G_HA1_M -> HA1)."""
    m = _WRITER_NAME.fullmatch(name)
    base = m.group(2) if m else name
    return re.sub(r"_(M|H)$", "", base, flags=re.I).upper()


def _transformers(deck: Deck) -> tuple[list[_Plunger], set[str]]:
    """E + ammeter + F triples (force-voltage plungers); every E and F must be in one."""
    sources = {e.name: e for e in deck.netlist.elements if e.kind.letter == "V"}
    es = {c.name: c for c in deck.cards if c.letter == "E"}
    touch = _terminals(deck)
    plungers, used = [], set()
    for f in (c for c in deck.cards if c.letter == "F"):
        v = sources.get(f.control[0])
        if v is None:
            raise f.location.error(f"F source {f.name} senses the current of "
                                   f"{f.control[0]}, which is not a V source of the deck",
                                   expected=_TRANSFORMER)
        e = next((x for x in es.values() if x.nodes[1] == v.a and x.nodes[1] != FRAME
                  and sorted(touch[v.a]) == sorted((x.name, v.name))), None)
        if v.value != 0 or (v.source is not None and v.source.kind != "DC") or e is None:
            raise f.location.error(f"F source {f.name} senses {v.name}, which is not a 0 V "
                                   "ammeter in series with an E source", expected=_TRANSFORMER)
        if (f.nodes != (e.control[1], e.control[0]) or f.gain != e.gain or e.gain == 0
                or e.name in used):
            raise f.location.error(f"F source {f.name} and E source {e.name} do not make the "
                                   "plunger's ideal transformer", expected=_TRANSFORMER)
        used |= {e.name, v.name, f.name}
        plungers.append(_Plunger(_stem(e.name), (e.nodes[0], v.b), e.control, e.gain,
                                 (e.name, v.name, f.name), e.location))
    for e in es.values():
        if e.name not in used:
            raise e.location.error(f"E source {e.name} has no ammeter sensed by an F source: "
                                   "it is not a plunger's transformer", expected=_TRANSFORMER)
    return plungers, used


def _partner_gain(g: _Card, other: _Card) -> sp.Rational | None:
    """The area A when ``g`` (mechanical side) and ``other`` make the gyrator, else None."""
    ma, mb = g.nodes
    ha, hb = g.control
    a = g.gain
    if (other.nodes, other.control, other.gain) in (
            ((hb, ha), (ma, mb), a), ((ha, hb), (ma, mb), -a),
            ((hb, ha), (mb, ma), -a), ((ha, hb), (mb, ma), a)):
        return a
    return None


def _gyrators(deck: Deck) -> list[_Plunger]:
    """Pairs of G (force-current plungers); the writer's _M / _H suffix or the first
    written says which side is mechanical."""
    gs = [c for c in deck.cards if c.letter == "G"]
    plungers, used = [], set()
    for i, g in enumerate(gs):
        if g.name in used:
            continue
        partner = next((h for h in gs[i + 1:] if h.name not in used
                        and _partner_gain(g, h) is not None), None)
        if partner is None or g.gain == 0:
            raise g.location.error(f"G source {g.name} is not one of a plunger's gyrator pair "
                                   "(no G to match it)", expected=_GYRATOR)
        mech, other = g, partner
        if g.name.endswith("_H") and partner.name.endswith("_M"):
            mech, other = partner, g
            if _partner_gain(mech, other) is None:  # pragma: no cover - the pair is symmetric
                raise g.location.error("bad gyrator pair", expected=_GYRATOR)
        used |= {g.name, partner.name}
        nodes, area = mech.nodes, mech.gain
        if area < 0:  # -A on (ma, mb) is +A on (mb, ma)
            nodes, area = (nodes[1], nodes[0]), -area
        plungers.append(_Plunger(_stem(mech.name), nodes, mech.control, area,
                                 (mech.name, other.name), mech.location))
    return plungers


def _switch_model(s: _Card, deck: Deck) -> _Model:
    model = deck.models.get(s.control[2])
    if model is None:
        raise s.location.error(f"switch {s.name} names model {s.control[2]!r}, which no "
                               ".model card of the deck defines",
                               expected=f".model {s.control[2]} sw(vt=0 vh=0 ron=R roff=R)")
    missing = sorted({"ron", "roff"} - set(model.values))
    if missing:
        raise model.location.error(f"switch model {model.name} does not give "
                                   f"{' and '.join(missing)} (ngspice's defaults, 1 and 1e12 "
                                   "ohm, are not a valve's)", expected="ron=R roff=R")
    if model.values.get("vh", 0) != 0:
        raise model.location.error(f"switch model {model.name} has hysteresis (vh), which "
                                   "a check valve does not have", expected="vh=0")
    if model.values["ron"] <= 0 or model.values["roff"] <= model.values["ron"]:
        raise model.location.error(f"switch model {model.name}: need 0 < ron < roff",
                                   expected="ron=R roff=R with 0 < ron < roff")
    return model


def _series_source(node: str, exclude: str, sources: Mapping[str, Element],
                   touch: Mapping[str, list[str]], used: set[str]) -> Element | None:
    """The DC V source whose - node is ``node`` when ``node`` joins it and ``exclude`` only."""
    names = [n for n in touch.get(node, []) if n != exclude]
    if node == FRAME or len(names) != 1 or names[0] not in sources or names[0] in used:
        return None
    v = sources[names[0]]
    if v.b != node or (v.source is not None and v.source.kind != "DC") or v.value.free_symbols:
        return None
    return v


def _valves(deck: Deck, used: set[str]) -> list[_Valve]:
    """Switches with their control on their own nodes, and the ammeter and opening-pressure
    source in series before them."""
    sources = {e.name: e for e in deck.netlist.elements if e.kind.letter == "V"}
    sensed = {c.control[0] for c in deck.cards if c.letter == "F"}
    touch = _terminals(deck)
    valves = []
    for s in (c for c in deck.cards if c.letter == "S"):
        model = _switch_model(s, deck)
        if s.control[:2] != s.nodes or s.nodes[0] == s.nodes[1]:
            raise s.location.error(f"switch {s.name} is controlled by other nodes than its "
                                   "own: it is not a check valve",
                                   expected="'S N+ N- N+ N- MODEL' (the valve's own pressure "
                                            "drop opens it)")
        parts, popen = [s.name], model.values.get("vt", sp.Integer(0))
        inlet = s.nodes[0]
        po = _series_source(inlet, s.name, sources, touch, used | sensed)
        if po is not None:
            parts.append(po.name)
            popen += po.value
            inlet = po.a
            am = _series_source(inlet, po.name, sources, touch, used | sensed)
            if am is not None and am.value == 0:
                parts.append(am.name)
                inlet = am.a
        used |= set(parts)
        valves.append(_Valve(_stem(s.name), (inlet, s.nodes[1]), model.values["ron"], popen,
                             model.values["roff"], tuple(reversed(parts)), s.location))
    return valves


# ---------------------------------------------------------------------------
# Domains, names and values
# ---------------------------------------------------------------------------


def _hydraulic_name(e: Element) -> bool:
    """``e`` carries the name the writer gives a hydraulic element (``r_hr1``, ``v_p1``)."""
    m = _WRITER_NAME.fullmatch(e.name)
    if m is None or m.group(1).upper() != e.kind.letter or e.kind.letter not in _HYD_NAME:
        return False
    return m.group(2).upper().startswith(_HYD_NAME[e.kind.letter])


def _domains(plain: list[Element], plungers: list[_Plunger], valves: list[_Valve]
             ) -> dict[str, Domain]:
    """The domain of every plain element: by the plungers' and valves' sides it joins,
    else by its part's names."""
    graph = nx.Graph()
    for e in plain:
        ends = [n for n in e.nodes if n != FRAME]
        graph.add_node(("e", e.name))
        graph.add_edges_from((("e", e.name), ("n", n)) for n in ends)
    seeds: dict[str, tuple[Domain, Location, str]] = {}

    def seed(node: str, domain: Domain, loc: Location, what: str) -> None:
        if node == FRAME:
            return
        old = seeds.setdefault(node, (domain, loc, what))
        if old[0] is not domain:
            raise loc.error(f"node {node} is on the {domain.value} side of {what} and on "
                            f"the {old[0].value} side of {old[2]}",
                            expected="mechanical and hydraulic parts that meet only at a "
                                     "plunger")
        graph.add_node(("n", node))

    for p in plungers:
        for n in p.mech:
            seed(n, Domain.MECHANICAL, p.location, f"plunger {'+'.join(p.parts)}")
        for n in p.hyd:
            seed(n, Domain.HYDRAULIC, p.location, f"plunger {'+'.join(p.parts)}")
    for v in valves:
        for n in v.nodes:
            seed(n, Domain.HYDRAULIC, v.location, f"valve {'+'.join(v.parts)}")
    by_name = {e.name: e for e in plain}
    out: dict[str, Domain] = {}
    for part in nx.connected_components(graph):
        names = [x[1] for x in part if x[0] == "e"]
        found = {seeds[x[1]] for x in part if x[0] == "n" and x[1] in seeds}
        kinds = {d for d, _, _ in found}
        if len(kinds) > 1:
            (_, loc, what), (_, _, other) = sorted(found, key=lambda t: t[1].line)[:2]
            raise loc.error(f"{what} and {other} join one part of the deck from a "
                            "mechanical and a hydraulic side",
                            expected="mechanical and hydraulic parts that meet only at a "
                                     "plunger")
        if kinds:
            domain = kinds.pop()
        elif names and all(_hydraulic_name(by_name[n]) for n in names):
            domain = Domain.HYDRAULIC
        else:
            domain = Domain.MECHANICAL
        out.update(dict.fromkeys(names, domain))
    return out


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _stand_ins(valves: list[_Valve], resistances: list[float]) -> tuple[set[str], set[str]]:
    """Valves whose RON / ROFF are the writer's stand-ins for an ideal / leak-free valve."""
    if not valves:
        return set(), set()
    rons = [float(v.ron) for v in valves]
    roffs = [float(v.roff) for v in valves]
    every = resistances + rons + roffs
    lo, hi = min(every), max(every)
    real = [r for r in every if not (_close(r, lo) and any(_close(r, x) for x in rons))
            and not (_close(r, hi) and any(_close(r, x) for x in roffs))]
    base_lo, base_hi = (min(real), max(real)) if real else (1.0, 1.0)
    ideal = {v.stem for v in valves if _close(float(v.ron), lo) and _close(lo, 1e-6 * base_lo)}
    tight = {v.stem for v in valves if _close(float(v.roff), hi) and _close(hi, 1e6 * base_hi)}
    return ideal, tight


def _back_name(name: str, spelling: str) -> str:
    """The netlist name of a deck element: the writer's ``x_NAME`` gives ``NAME`` back when
    it is spelled right, else the spelling goes in front."""
    m = _WRITER_NAME.fullmatch(name)
    orig = (m.group(2) if m else name).upper()
    if orig.startswith(spelling):
        return orig
    if len(spelling) == 2 and orig.startswith(spelling[1]):  # R1 of a hydraulic netlist
        return "H" + orig
    if len(spelling) == 1 and orig.startswith("H" + spelling):  # HR1, no mechanical part
        return orig[1:]
    if orig.rsplit("_", 1)[-1].startswith(spelling):  # X1.M1 of a subcircuit, as X1_M1
        return spelling + orig
    return spelling + re.sub(r"[^A-Z0-9_]", "_", name.upper())


class _Names:
    def __init__(self) -> None:
        self.used: set[str] = set()

    def __call__(self, name: str, spelling: str) -> str:
        out = _back_name(name, spelling)
        while out in self.used:
            out += "_"
        self.used.add(out)
        return out


# ---------------------------------------------------------------------------
# Writing the netlist
# ---------------------------------------------------------------------------


def _line(name: str, nodes: Iterable[str], value: str, comment: str) -> str:
    return f"{name:<6} {' '.join(nodes):<14} {value:<12} ; {comment}"


def _value(e: Element, invert: bool) -> str:
    if e.kind.is_source:
        return source_text(e)
    return format_value(1 / sp.sympify(e.value) if invert else e.value)


def _grounded(e: Element, noun: str) -> str:
    if e.b == FRAME:
        return e.a
    if e.a == FRAME:
        return e.b
    raise e.location.error(f"{e.kind.noun} {e.name} becomes a {noun}, which is referenced to "
                           f"ground, but it joins {e.a} and {e.b}",
                           expected=f"{e.kind.noun}s to ground only (node 0)")


def _mechanical_lines(mech: list[Element], plungers: list[_Plunger], analogy: Analogy,
                      deck: Deck, names: _Names, taken: set[str]
                      ) -> tuple[list[str], dict[str, tuple[str, str]], list[str]]:
    """Lines of the mechanical part, the mechanical pair of every plunger, left-out bridges."""
    if analogy is Analogy.FORCE_CURRENT or not (mech or plungers):
        ends = {e.name: e.nodes[:2] for e in mech}
        pairs = {p.parts[0]: p.mech for p in plungers}
        omitted: list[str] = []
    else:
        pseudo = [Element(p.parts[0], kind_for(Domain.ELECTRICAL, "R"), p.mech, p.area,
                          p.location) for p in plungers]
        sub = replace(deck.netlist, elements=tuple(mech + pseudo))
        faces, omitted = dual_ends(sub, list(sub.elements))
        rename = {FRAME: FRAME}
        for a, b in faces.values():
            for f in (a, b):
                if f not in rename:
                    rename[f] = f if f not in taken else f"{f}_m"
        ends = {k: (rename[a], rename[b]) for k, (a, b) in faces.items()}
        lost = [p for p in plungers if p.parts[0] in omitted]
        if lost:
            raise lost[0].location.error(
                f"plunger {'+'.join(lost[0].parts)} hangs from the mechanical circuit by one "
                "branch: its mechanical dual would carry no force", expected="a plunger in a "
                "mesh of the mechanical circuit (or the force-current deck)")
        pairs = {p.parts[0]: ends[p.parts[0]] for p in plungers}
    lines = []
    for e in mech:
        if e.name in omitted:
            continue
        n1, n2 = ends[e.name]
        letter = back_letter(analogy, e.kind.letter, e.name, (n1, n2))
        swap = e.role is (Role.T_SOURCE if analogy is Analogy.FORCE_CURRENT else Role.A_SOURCE)
        if swap:
            n1, n2 = n2, n1
        value = _value(e, INVERTED[analogy].get(letter, False))
        name = names(e.name, letter)
        what = f"from {e.kind.noun} {e.name}"
        if kind_for(Domain.MECHANICAL, letter).grounded:
            node = _grounded(replace(e, nodes=(n1, n2)), kind_for(Domain.MECHANICAL, letter).noun)
            lines.append(_line(name, [node], value, what))
        else:
            lines.append(_line(name, [n1, n2], value, what))
    return lines, pairs, omitted


_HYD_LETTER = {"C": "C", "L": "L", "R": "R", "V": "P", "I": "Q"}


def _hydraulic_lines(hyd: list[Element], valves: list[_Valve], names: _Names, prefix: str
                     ) -> tuple[list[str], list[str]]:
    lines, notes = [], []
    resistances = [float(e.value) for e in hyd if e.kind.letter == "R"
                   and not e.value.free_symbols]
    ideal, tight = _stand_ins(valves, resistances)
    for e in hyd:
        letter = prefix + _HYD_LETTER[e.kind.letter]
        name = names(e.name, letter)
        what = f"from {e.kind.noun} {e.name}"
        nodes = [e.b, e.a] if e.kind.letter == "I" else list(e.nodes)
        if e.kind.letter == "C":
            nodes = [_grounded(e, "compliance")]
        lines.append(_line(name, nodes, _value(e, False), what))
    for v in valves:
        name = names(v.stem, prefix + "V")
        fields = [] if v.stem in ideal else [f"Ron={format_value(v.ron)}"]
        if v.popen:
            fields.append(f"Popen={format_value(v.popen)}")
        if v.stem not in tight:
            fields.append(f"Roff={format_value(v.roff)}")
        lines.append(_line(name, v.nodes, " ".join(fields), f"check valve from "
                           f"{' + '.join(v.parts)}"))
        undone = [w for w, s in (("ideal (RON was the writer's 1e-6 x the smallest "
                                  "resistance)", ideal), ("leak-free (ROFF was the writer's "
                                  "1e6 x the largest resistance)", tight)) if v.stem in s]
        notes.append(f"valve {name}: {' + '.join(v.parts)}"
                     + (f"; {', '.join(undone)}" if undone else ""))
    return lines, notes


def _deck_analogy(deck: Deck, analogy: Analogy | str | None) -> Analogy:
    """The analogy of the deck's plungers (G: force-current, E + F: force-voltage)."""
    letters = {c.letter for c in deck.cards}
    found = None
    if "G" in letters and letters & {"E", "F"}:
        first = next(c for c in deck.cards if c.letter in "EF")
        raise first.location.error("the deck has both gyrator (G) and transformer (E, F) "
                                   "plungers: it is written in no one analogy",
                                   expected="G pairs only (force-current) or E + F only "
                                            "(force-voltage)")
    if "G" in letters:
        found = Analogy.FORCE_CURRENT
    elif letters & {"E", "F"}:
        found = Analogy.FORCE_VOLTAGE
    if analogy is None:
        return found or Analogy.FORCE_CURRENT
    asked = as_analogy(analogy)
    if found is not None and asked is not found:
        pattern = "gyrator pairs of G" if found is Analogy.FORCE_CURRENT else \
            "E + ammeter + F transformers"
        raise AnalysisError(f"{deck.netlist.source}: its plungers are {pattern}, the "
                            f"{found.value} pattern; read it with --analogy {found.value}")
    return asked


def read_back(deck: Deck, *, analogy: Analogy | str | None = None) -> ReadBack:
    """The mechanical and hydraulic netlist of an analogue deck.

    ``analogy`` says how the mechanical part maps back; ``None`` takes it from the
    plungers (force-current when the deck has none).

    Raises
    ------
    NetlistError
        A controlled source, switch or model that is not one of the writer's patterns,
        or an element the netlist cannot hold (a capacitor that becomes a mass off
        ground), at its line.
    AnalysisError
        An analogy that disagrees with the deck's plungers, or a force-voltage
        mechanical part with no dual.
    TypeError
        ``deck`` is not a :class:`Deck`.

    Examples
    --------
    >>> deck = parse_deck("C_M1 top 0 2\\nI_F1 0 top 100\\nG_HA1_M top 0 h 0 0.01\\n"
    ...                   "G_HA1_H 0 h top 0 0.01\\nR_HR1 h c 1e9\\nC_HC1 c 0 1e-10")
    >>> [(e.name, e.nodes) for e in read_back(deck).netlist.elements][-3:]
    [('HR1', ('h', 'c')), ('HC1', ('c',)), ('HA1', ('top', '0', 'h', '0'))]
    """
    if not isinstance(deck, Deck):
        raise TypeError(f"read_back: expected a Deck (from parse_deck or read_deck), got "
                        f"{type(deck).__name__}")
    plungers, used = _transformers(deck)
    plungers += _gyrators(deck)
    valves = _valves(deck, used)
    chosen = _deck_analogy(deck, analogy)
    used |= {n for v in valves for n in v.parts}
    plain = [e for e in deck.netlist.elements if e.name not in used]
    domain = _domains(plain, plungers, valves)
    mech = [e for e in plain if domain[e.name] is Domain.MECHANICAL]
    hyd = [e for e in plain if domain[e.name] is Domain.HYDRAULIC]
    mechanical = bool(mech or plungers)
    names = _Names()
    taken = {n for e in hyd for n in e.nodes} | {n for p in plungers for n in p.hyd} | \
        {n for v in valves for n in v.nodes}
    lines, pairs, omitted = _mechanical_lines(mech, plungers, chosen, deck, names, taken)
    hyd_lines, notes = _hydraulic_lines(hyd, valves, names, "H" if mechanical else "")
    lines += hyd_lines
    for p in plungers:
        name = names(p.stem, "HA")
        lines.append(_line(name, [*pairs[p.parts[0]], *p.hyd], format_value(p.area),
                           f"plunger from {' + '.join(p.parts)}"))
        notes.insert(0, f"plunger {name}: {' + '.join(p.parts)}")
    notes += [f"{name}: left out, a bridge of the force-voltage circuit (no current, no "
              "voltage)" for name in omitted]
    text = _text(deck, chosen, lines, notes, mechanical)
    source = f"<netlist read back from {deck.netlist.source}>"
    netlist = parse_netlist(text, source=source,
                            domain=Domain.MECHANICAL if mechanical else Domain.HYDRAULIC)
    return ReadBack(netlist, text, chosen, tuple(notes))


def _text(deck: Deck, analogy: Analogy, lines: list[str], notes: list[str],
          mechanical: bool) -> str:
    title = re.sub(r"\s*\((electrical|force-current|force-voltage) analogue\)$", "",
                   deck.netlist.title)
    what = "mechanical and hydraulic" if mechanical else "hydraulic"
    head = [f"* {title}: the {what} netlist of the electrical analogue deck "
            f"{deck.netlist.source}",
            f"* Read back by ve_circuits ({analogy.value} analogy for the mechanical part; "
            "hydraulic part: pressure <-> voltage, flow <-> current).",
            *[f"*   {n}" for n in notes],
            f".title {title}",
            f".domain {'mechanical' if mechanical else 'hydraulic'}"]
    params = [f"{k}={format_value(v)}" for k, v in deck.netlist.defaults.items()]
    if params:
        head.append(".param " + " ".join(params))
    return "\n".join([*head, *lines, ".end"]) + "\n"
