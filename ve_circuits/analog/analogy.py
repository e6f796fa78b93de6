"""Electrical analogues of mechanical networks, both classical analogies, both ways.

========================  =======================  ============================
mechanical                force–voltage            force–current
                          (impedance, Maxwell)     (mobility, Firestone)
========================  =======================  ============================
mass ``M`` m              inductor ``L = m``       capacitor ``C = m`` to ground
spring ``K`` k            capacitor ``C = 1/k``    inductor ``L = 1/k``
dashpot ``D`` c           resistor ``R = c``       resistor ``R = 1/c``
force source ``F``        voltage source ``V``     current source ``I``
velocity source ``V``     current source ``I``     voltage source ``V``
force                     voltage                  current
velocity                  current                  voltage
displacement              charge                   flux linkage
parallel                  series                   parallel
topology                  graph dual (planar only) kept
========================  =======================  ============================

The force–current analogue keeps the nodes.  The force–voltage analogue is
the planar dual: every mesh (face) of the mechanical graph becomes an
electrical node (one face becomes ground) and every element joins the two
faces it separates.  Orienting the dual of element ``a -> b`` from the face
of the half-edge ``b -> a`` to the face of ``a -> b`` makes, for every
element, ``across(dual) = through(element)`` and ``through(dual) =
across(element)``; mechanical Kirchhoff laws at nodes and around meshes
become the electrical ones around meshes and at nodes.  The same rule run on
an electrical circuit gives back its mechanical network, so one routine
serves both directions.

Every element of the analogue is named after its origin (``K1`` becomes
``CK1`` or ``LK1``; going back, ``CK1`` becomes ``K1`` again) and every
output of one network has a :class:`Reading` in the quantities of the other.
"""

from __future__ import annotations

import itertools
import re
import textwrap
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import networkx as nx
import numpy as np
import sympy as sp

from ve_circuits.checks import check_netlist
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.elements import KINDS, Domain, ElementKind, Role, kind_for
from ve_circuits.netlist.outputs import Output, parse_output
from ve_circuits.netlist.parser import FRAME, Element, Netlist, parse_netlist

__all__ = [
    "Analogue",
    "Analogy",
    "Correspondence",
    "Reading",
    "Term",
    "back_letter",
    "deck_rise",
    "electrical_analogue",
    "format_value",
    "ic_note",
    "jump_note",
    "jump_ramp",
    "mechanical_analogue",
    "read_series",
    "source_jumps",
    "source_text",
    "spice_reading",
    "to_electrical",
    "to_mechanical",
]


class Analogy(StrEnum):
    """The two classical electro-mechanical analogies."""

    FORCE_VOLTAGE = "force-voltage"  # impedance analogy (Maxwell)
    FORCE_CURRENT = "force-current"  # mobility analogy (Firestone)


_ANALOGIES = (Analogy.FORCE_VOLTAGE, Analogy.FORCE_CURRENT)  # the order of ElementKind.analogue
_TRANSLATED = [k for k in KINDS if k.domain is Domain.MECHANICAL and k.analogue[0]]
# (analogy, mechanical letter) -> electrical letter, from the element table's rows.
_LETTER = {a: {k.letter: k.analogue[i] for k in _TRANSLATED} for i, a in enumerate(_ANALOGIES)}


def _back(table: dict[str, str]) -> dict[str, str]:
    back: dict[str, str] = {}
    for mechanical, electrical in table.items():
        back.setdefault(electrical, mechanical)  # a shared letter reads back as the first row
    return back


#: (analogy, electrical letter) -> the mechanical letter it reads back as.
BACK_LETTERS = {a: _back(table) for a, table in _LETTER.items()}
#: Values: the analogue value as a function of the original (involutions of each other),
#: for the stores and losses, by mechanical letter and by the electrical letter back.
INVERTED = {a: {k.letter: k.analogue_inverted[i] for k in _TRANSLATED if not k.is_source}
            for i, a in enumerate(_ANALOGIES)}
for _a in _ANALOGIES:
    INVERTED[_a].update({e: INVERTED[_a][m] for e, m in BACK_LETTERS[_a].items()
                         if m in INVERTED[_a]})
_SPICE_SAFE = re.compile(r"[^A-Za-z0-9_]")
_WRITER_PREFIX = re.compile(r"[a-z]_(.+)", re.I)  # the hydraulic deck writer's "C_B1"


def back_letter(analogy: Analogy, letter: str, name: str, ends: tuple[str, str]) -> str:
    """The mechanical letter an electrical element reads back as, chosen by the rows.

    The candidates are the mechanical rows whose analogue in ``analogy`` is ``letter``
    (a force-current capacitor: the mass and the inerter).  The row the writer named
    it after wins (``CB1`` or ``C_B1``: ``B``) if its grounding fits the element's
    mechanical ``ends``; otherwise a grounded row (the mass) on an element with an end
    on the frame and an ungrounded row (the inerter) between two nodes; else the first.

    >>> fc = Analogy.FORCE_CURRENT
    >>> back_letter(fc, "C", "CB1", ("a", "0")), back_letter(fc, "C", "C1", ("a", "0"))
    ('B', 'M')
    >>> back_letter(fc, "C", "C1", ("a", "c")), back_letter(fc, "R", "R1", ("a", "c"))
    ('B', 'D')
    """
    rows = _back_rows(analogy, letter)
    if len(rows) < 2:
        return rows[0].letter if rows else BACK_LETTERS[analogy][letter]
    on_frame = FRAME in ends
    fits = [k for k in rows if on_frame or not k.grounded]
    named = _written_row(fits, name)
    if named is not None:
        return named.letter
    preferred = [k for k in fits if k.grounded == on_frame]
    return (preferred or fits or rows)[0].letter


def _back_rows(analogy: Analogy, letter: str) -> list[ElementKind]:
    """The mechanical rows whose analogue in ``analogy`` is the electrical ``letter``."""
    i = _ANALOGIES.index(analogy)
    return [k for k in _TRANSLATED if k.analogue[i] == letter]


def _written_row(rows: list[ElementKind], name: str) -> ElementKind | None:
    """The row among ``rows`` the writer named an element after (``CB1``, ``C_B1``: B)."""
    m = _WRITER_PREFIX.fullmatch(name)
    written = (m.group(1) if m else name[1:]).upper()
    return next((k for k in rows if written.startswith(k.spelling) and len(written) > 1), None)


@dataclass(frozen=True)
class Correspondence:
    """One element and its analogue.

    Attributes
    ----------
    original, analogue : element names in the original and the analogue netlist.
    sign : +1 or -1.  Force–current: ``across(analogue) = sign * across(original)``
        and the same for the through variables; force–voltage:
        ``across(analogue) = sign * through(original)`` and ``through(analogue) =
        sign * across(original)``.  Variables are the passive ones, along the
        element's written node order.
    note : a one-line description for netlist comments.
    """

    original: str
    analogue: str
    sign: int
    note: str


@dataclass(frozen=True)
class Term:
    """``coefficient * quantity`` (or its time integral when ``integrated``)."""

    coefficient: sp.Expr
    quantity: str
    integrated: bool = False

    def __str__(self) -> str:
        q = f"integral({self.quantity})" if self.integrated else self.quantity
        c = sp.sympify(self.coefficient)
        if c == 1:
            return q
        if c == -1:
            return f"-{q}"
        return f"({c})*{q}"


@dataclass(frozen=True)
class Reading:
    """An output of one netlist as a sum of quantities of its analogue.

    ``output`` is a (normalised) output name of the netlist it was asked of;
    ``terms`` are outputs of the other netlist (``v(a,b)``, ``i(E)``, ``q(E)``
    for a circuit; ``x``, ``v``, ``f`` ... for a mechanism).  An empty sum is
    zero (an element that carries no force and does not move).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 1")
    >>> str(electrical_analogue(net, analogy="force-current").electrical_reading("x(a)"))
    'x(a) = (1/k)*i(LK1)'
    """

    output: str
    terms: tuple[Term, ...]

    def __str__(self) -> str:
        body = " + ".join(str(t) for t in self.terms).replace("+ -", "- ") or "0"
        return f"{self.output} = {body}"


@dataclass(frozen=True)
class Analogue:
    """A netlist and its electro-mechanical analogue, with the maps between them.

    Attributes
    ----------
    analogy : which analogy.
    original : the netlist that was converted.
    analogue : the converted netlist (parsed from ``text``).
    text : the analogue as netlist text (valid SPICE when it is electrical).
    correspondences : element by element, in the original's order.
    omitted : original elements with no analogue: force–voltage drops bridges
        (elements whose removal cuts the graph), which carry no force and no
        relative motion, because their duals would be short-circuited.
    """

    analogy: Analogy
    original: Netlist
    analogue: Netlist
    text: str
    correspondences: tuple[Correspondence, ...]
    omitted: tuple[str, ...] = ()

    @property
    def mechanical(self) -> Netlist:
        return self.original if self.original.domain is Domain.MECHANICAL else self.analogue

    @property
    def electrical(self) -> Netlist:
        return self.analogue if self.original.domain is Domain.MECHANICAL else self.original

    def counterpart(self, name: str) -> str:
        """The element of the other netlist that corresponds to ``name``.

        >>> from ve_circuits.netlist.parser import parse_netlist
        >>> net = parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 1")
        >>> electrical_analogue(net, analogy="force-voltage").counterpart("k1")
        'CK1'
        """
        key = name.upper()
        for c in self.correspondences:
            if c.original == key:
                return c.analogue
            if c.analogue == key:
                return c.original
        if key in self.omitted:
            raise AnalysisError(f"{key} has no analogue: it is a bridge of the network, carries "
                                "no force and does not move")
        raise AnalysisError(f"no element {name!r} in either netlist")

    def electrical_reading(self, output: str) -> Reading:
        """A mechanical output (``x(mid)``, ``f(K1)`` ...) in electrical quantities."""
        return _reading(self, self.mechanical, output)

    def mechanical_reading(self, output: str) -> Reading:
        """An electrical output (``v(n1)``, ``i(L1)``, ``q(C1)``) in mechanical quantities."""
        return _reading(self, self.electrical, output)

    def transfer_function(self, source: str, output: str) -> sp.Expr:
        """Transfer function of the *original* netlist, computed on the analogue.

        ``source`` and ``output`` name a source and an output of the original;
        the exact transfer functions of the analogue's readings are summed.
        """
        from ve_circuits.analysis.laplace import transfer_function
        from ve_circuits.analysis.statespace import s

        if not self.original.has_element(source):
            raise AnalysisError(f"no source {source!r} in {self.original.source}")
        other = self.counterpart(source)
        reading = _reading(self, self.original, output)
        total = sp.Integer(0)
        for term in reading.terms:
            tf = transfer_function(self.analogue, other, term.quantity).expr
            total += term.coefficient * (tf / s if term.integrated else tf)
        return sp.cancel(sp.together(total))


# ---------------------------------------------------------------------------
# Values and names as text
# ---------------------------------------------------------------------------


def format_value(value: object, *, numeric: bool = False) -> str:
    """A value as netlist text that ve_circuits and ngspice both read.

    Exact decimals are written as numbers, anything else as ``{expression}``;
    ``numeric=True`` writes a float with 17 significant digits.

    >>> k = sp.Symbol("k")
    >>> format_value(sp.Rational(1, 5)), format_value(1 / k), format_value(sp.Rational(1, 3))
    ('0.2', '{1/k}', '{1/3}')
    """
    expr = sp.sympify(value)
    if numeric:
        if expr.free_symbols:
            names = ", ".join(sorted(str(x) for x in expr.free_symbols))
            raise AnalysisError(f"parameter {names} has no value and a number is needed")
        text = repr(float(expr))  # shortest text that reads back as the same double
        return text[:-2] if text.endswith(".0") else text
    if expr.is_Integer:
        return _short_decimal(str(expr), int(expr), 0)
    if expr.is_Rational:
        q = int(expr.q)
        twos = fives = 0
        while q % 2 == 0:
            q //= 2
            twos += 1
        while q % 5 == 0:
            q //= 5
            fives += 1
        if q == 1:  # an exact decimal: write it out without rounding
            digits = max(twos, fives)
            whole = abs(int(expr.p)) * 10**digits // int(expr.q)
            text = f"{whole}".rjust(digits + 1, "0")
            sign = "-" if expr < 0 else ""
            return _short_decimal(f"{sign}{text[:-digits]}.{text[-digits:]}",
                                  -whole if sign else whole, -digits)
        p, q = int(expr.p), int(expr.q)  # (2/3) 10^200: numerator and denominator so too
        return "{" + _short_decimal(str(p), p, 0) + "/" + _short_decimal(str(q), q, 0) + "}"
    return "{" + sp.sstr(expr) + "}"


def _short_decimal(plain: str, mantissa: int, exponent: int) -> str:
    """``plain``, the exact decimal ``mantissa * 10**exponent``, or past 24 characters the
    same number as ``M e E`` (exact too: the netlist parser reads ``1e300`` as 10^300, and
    a literal may have at most 100 digits).

    >>> _short_decimal("1" + "0" * 300, 10**300, 0), _short_decimal("0.5", 5, -1)
    ('1e300', '0.5')
    >>> format_value(sp.Rational(2, 3) * 10**200)
    '{2e200/3}'
    """
    if len(plain) <= 24 or mantissa == 0:
        return plain
    while mantissa % 10 == 0:
        mantissa //= 10
        exponent += 1
    return f"{mantissa}e{exponent}"


def _safe(name: str) -> str:
    return _SPICE_SAFE.sub("_", name)


def read_series(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``CSV(...)`` source file as (times, values) in SI units.

    Delegates to :func:`ve_circuits.timedomain.timeresponse.load_series`, so a load given in
    lbf reaches a SPICE deck in newtons exactly as it reaches the simulator.
    """
    from ve_circuits.timedomain.timeresponse import load_series

    series = load_series(path)
    return np.asarray(series.times, dtype=float), np.asarray(series.values, dtype=float)


def source_text(element: Element, *, numeric: bool = False,
                jumps_as: float | None = None) -> str:
    """The value field of a source as SPICE text (``CSV`` files become ``PWL``).

    ``jumps_as``: a deck's ramp [s].  A PULSE's TR or TF of 0 and a PWL's repeated time
    are jumps in ve_circuits, but SPICE reads a zero TR or TF as TSTEP (and ngspice can
    step over the second of two PWL points at one time): with ``jumps_as`` each such jump
    is written as a ramp of that length from its instant (a PULSE's PW shortened by it
    after a zero TR, so that its fall starts where the netlist's does).

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("V1 a 0 PULSE(0 2 0.1 0 0 0.2 1)\\nV2 b 0 PWL(0 0 1 0 1 3)")
    >>> source_text(net.element("V1"), numeric=True, jumps_as=1e-9)
    'PULSE(0 2 0.1 1e-09 1e-09 0.199999999 1)'
    >>> source_text(net.element("V2"), numeric=True, jumps_as=1e-9)
    'PWL(0 0 1 0 1.000000001 3)'
    """
    spec = element.source
    if spec is None or spec.kind == "DC":
        return format_value(element.value, numeric=numeric)
    if jumps_as is not None and spec.kind in ("PULSE", "PWL"):
        args = [float(format_value(a, numeric=True)) for a in spec.args]
        args = _pulse_ramps(args, jumps_as) if spec.kind == "PULSE" else \
            _pwl_ramps(args, jumps_as)
        return f"{spec.kind}({' '.join(format_value(a, numeric=True) for a in args)})"
    if spec.kind == "CSV":
        assert spec.path is not None
        t, y = read_series(spec.path)
        pairs = [f"{format_value(a, numeric=True)} {format_value(b, numeric=True)}"
                 for a, b in zip(t.tolist(), y.tolist(), strict=True)]
        chunks = [" ".join(pairs[i:i + 4]) for i in range(0, len(pairs), 4)]
        return "PWL(" + "\n+ ".join(chunks) + ")"
    args = " ".join(format_value(a, numeric=numeric) for a in spec.args)
    return f"{spec.kind}({args})"


def deck_rise(t_end: float, dt: float) -> float:
    """The ramp [s] a deck writes for a constant source's step at t = 0:
    ``min(1e-9 t_end, 1e-3 dt)``, far inside ngspice's first step; a cross-check's samples
    inside it are left out.

    >>> deck_rise(1.0, 1e-3)
    1e-09
    """
    return min(1e-9 * t_end, 1e-3 * dt)


def jump_ramp(max_step: float) -> float:
    """The ramp [s] a deck writes for a source's jump after t = 0 (a PULSE's TR or TF of 0,
    a PWL's repeated time): ``1e-3`` of ngspice's maximum step.  ngspice does not land on
    two breakpoints much closer than ~1e-4 of it (seen with ngspice 42 at a 1e-4 s step: a
    PULSE fall of 1e-8 s was stepped over, 2e-8 s landed on) and then integrates the
    jump inside a step; a cross-check's samples on the ramp are left out.

    >>> jump_ramp(1e-3)
    1e-06
    """
    return 1e-3 * max_step


def source_jumps(element: Element) -> bool:
    """Whether a source's waveform jumps after t = 0 as it is written: a PULSE with a TR or
    TF of 0 between two levels, a PWL with a repeated time whose first and last values
    there differ (values or parameters alike; a parameter not known equal counts as
    different).  A PULSE of no width and no edges never leaves V1 (the engine's reading):
    it does not jump.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param T=1\\nV1 a 0 PWL(0 0 {T} 0 {T} 1)\\nV2 b 0 PULSE(0 1 0 1m)"
    ...                     "\\nV3 c 0 PULSE(0 1 0 0 0 0 1)\\nV4 d 0 PWL(0 0 1 2 1 5 1 2)")
    >>> [source_jumps(net.element(name)) for name in ("V1", "V2", "V3", "V4")]
    [True, False, False, False]
    """
    spec = element.source
    if not element.kind.is_source or spec is None:
        return False
    args = [sp.sympify(a) for a in spec.args]
    if spec.kind == "PULSE":
        edge = [len(args) > k and args[k] == 0 for k in (3, 4)]
        empty = edge[0] and edge[1] and len(args) > 5 and args[5] == 0
        return len(args) > 1 and args[0] != args[1] and any(edge) and not empty
    if spec.kind == "PWL":  # a time given more than once: its first and last values
        times, values = args[0::2], args[1::2]
        return any(values[times.index(t)] != values[len(times) - 1 - times[::-1].index(t)]
                   for t, u in itertools.pairwise(times) if t == u)
    return False


def spice_reading(netlist: Netlist) -> list[str]:
    """What SPICE makes of the sources that jump as an analogue writes them (the
    netlist's waveform kept): one sentence a source.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> spice_reading(parse_netlist("M1 a 1\\nF1 a 0 PULSE(0 1 0.1 0 0 1 2)"))[0][:40]
    "Source F1 jumps (a PULSE's TR or TF of 0"
    """
    return [f"Source {e.name} jumps (a PULSE's TR or TF of 0, a PWL's repeated time): SPICE "
            "reads a TR or TF of 0 as TSTEP, and ngspice may step over a PWL's second point "
            "at one time; 've-circuits spice' writes each jump as a short ramp."
            for e in netlist.elements if source_jumps(e)]


def jump_note(netlist: Netlist, ramp: float) -> str | None:
    """The deck's sentence on the sources whose jumps it writes as ramps of ``ramp``
    (:func:`source_text`'s ``jumps_as``), or None when no source jumps.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> jump_note(parse_netlist("M1 a 1\\nF1 a 0 PWL(0 0 1 0 1 2)"), 1e-6)[:40]
    "F1's jumps (a PULSE's TR or TF of 0, a P"
    >>> jump_note(parse_netlist("M1 a 1\\nF1 a 0 PWL(0 0 1 2)"), 1e-6) is None  # a ramp
    True
    """
    names = [e.name for e in netlist.elements if source_jumps(e)]
    if not names:
        return None
    return (f"{', '.join(names)}'s jumps (a PULSE's TR or TF of 0, a PWL's repeated time) "
            f"are written as ramps of {ramp:.3g} s from their instants (SPICE reads a TR "
            "or TF of 0 as TSTEP)")


def _pulse_ramps(args: list[float], ramp: float) -> list[float]:
    """PULSE ``V1 V2 TD TR TF PW PER`` with a TR or TF of 0 made a ramp (PW less the new
    TR, so the area is kept when both were 0); omitted ones stay omitted (SPICE's
    defaults, as the engine's).  A pulse of no width and no edges never leaves V1 (the
    engine's reading): written so.  The ramp is ``ramp``, or the width when narrower."""
    out = list(args)
    tr0 = len(out) > 3 and out[3] == 0
    tf0 = len(out) > 4 and out[4] == 0
    width = out[5] if len(out) > 5 else None
    if tr0 and tf0 and width == 0:
        out[1] = out[0]
        return out
    r = min(ramp, width) if tr0 and width else ramp
    if tr0:
        out[3] = r
        if width is not None:
            out[5] = max(width - r, 0.0)
    if tf0:
        out[4] = r
    return out


def _pwl_ramps(args: list[float], ramp: float) -> list[float]:
    """PWL ``T1 V1 T2 V2 ...`` with each run of points at one time spread over ``ramp``
    from it (at most half the way to the next time)."""
    times, values = args[0::2], args[1::2]
    out_t = list(times)
    i = 0
    while i < len(times):
        j = i
        while j + 1 < len(times) and times[j + 1] == times[i]:
            j += 1
        if j > i:
            room = ramp if j + 1 >= len(times) else min(ramp, (times[j + 1] - times[i]) / 2)
            for k in range(i + 1, j + 1):
                out_t[k] = times[i] + room * (k - i) / (j - i)
        i = j + 1
    return [x for pair in zip(out_t, values, strict=True) for x in pair]


# ---------------------------------------------------------------------------
# The planar dual
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Faces:
    sides: dict[str, tuple[int, int]]  # element -> (face of a->b, face of b->a)
    reference: int  # the face that becomes ground / the frame


def _faces(edges: list[Element], hub: Iterable[str]) -> _Faces | None:
    """Faces of a planar embedding; ``hub`` elements must all border the reference face.

    Every element is subdivided (parallel elements become a simple graph).  To
    make the ``hub`` elements share a face, their midpoints are joined to an
    extra vertex; deleting it merges the faces around it into the reference.
    """
    graph = nx.Graph()
    for e in edges:
        graph.add_edge(("n", e.a), ("e", e.name))
        graph.add_edge(("e", e.name), ("n", e.b))
    hub = list(hub)
    for name in hub:
        graph.add_edge(("hub",), ("e", name))
    planar, embedding = nx.check_planarity(graph)
    if not planar:
        return None
    face_of: dict[tuple, int] = {}
    members: list[list[tuple]] = []
    for half in embedding.edges():
        if half in face_of:
            continue
        fid = len(members)
        members.append([])
        here = half
        while here not in face_of:
            face_of[here] = fid
            members[fid].append(here)
            here = embedding.next_face_half_edge(*here)
    merged = {f for f, hs in enumerate(members) if any(("hub",) in h for h in hs)}
    sides = {}
    for e in edges:
        fa = face_of[(("n", e.a), ("e", e.name))]
        fb = face_of[(("n", e.b), ("e", e.name))]
        sides[e.name] = (-1 if fa in merged else fa, -1 if fb in merged else fb)
    if merged:
        reference = -1
    else:
        # No constraint: the face with the most elements (the "outer" face of a drawing).
        size: dict[int, int] = {}
        for fa, fb in sides.values():
            size[fa] = size.get(fa, 0) + 1
            size[fb] = size.get(fb, 0) + 1
        reference = max(size, key=lambda f: (size[f], -f))
    return _Faces(sides, reference)


def _nonplanar_nodes(edges: list[Element]) -> list[str]:
    graph = nx.Graph()
    for e in edges:
        graph.add_edge(("n", e.a), ("e", e.name))
        graph.add_edge(("e", e.name), ("n", e.b))
    _, kuratowski = nx.check_planarity(graph, counterexample=True)
    return sorted(n[1] for n in kuratowski.nodes if n[0] == "n")


def _bridges(edges: list[Element]) -> set[str]:
    """Elements whose removal cuts the graph (a parallel partner means it is not one)."""
    simple = nx.Graph()
    count: dict[frozenset, int] = {}
    for e in edges:
        simple.add_edge(e.a, e.b)
        count[frozenset((e.a, e.b))] = count.get(frozenset((e.a, e.b)), 0) + 1
    cut = {frozenset(pair) for pair in nx.bridges(simple)}
    return {e.name for e in edges if frozenset((e.a, e.b)) in cut
            and count[frozenset((e.a, e.b))] == 1}


# ---------------------------------------------------------------------------
# Conversion
# ---------------------------------------------------------------------------


def as_analogy(value: Analogy | str) -> Analogy:
    """An :class:`Analogy` from its name; an :class:`AnalysisError` for another name.

    >>> as_analogy("force-current").name
    'FORCE_CURRENT'
    """
    try:
        return Analogy(value)
    except ValueError:
        raise AnalysisError(f"unknown analogy {value!r} (expected force-voltage or "
                            "force-current)") from None


def _new_names(netlist: Netlist, analogy: Analogy, to: Domain,
               ends: Mapping[str, tuple[str, str]]) -> dict[str, str]:
    """Analogue names: the new letter before the old name; going back, strip it."""
    if to is Domain.ELECTRICAL:
        table = {e.name: _LETTER[analogy][e.kind.letter] for e in netlist.elements}
    else:  # by the rows: a capacitor between two nodes is an inerter, to the frame a mass
        table = {e.name: back_letter(analogy, e.kind.letter, e.name, ends[e.name])
                 for e in netlist.elements if e.name in ends}
    names: dict[str, str] = {}
    for e in netlist.elements:
        if e.name not in table:
            continue
        letter = table[e.name]
        rest = e.name[1:]
        stripped = to is Domain.MECHANICAL and rest[:1].upper() == letter and len(rest) > 1
        names[e.name] = _safe(rest if stripped else letter + e.name)
    if len(set(names.values())) != len(names):  # stripping collided: prefix everything
        names = {e.name: _safe(table[e.name] + e.name) for e in netlist.elements
                 if e.name in table}
    return names


def _check_convertible(netlist: Netlist) -> None:
    from ve_circuits.netlist.topology import check_network

    check_network(netlist)
    for e in netlist.elements:
        if e.kind.domain is Domain.HYDRAULIC or e.role is Role.GYRATOR:
            raise e.location.error(
                f"{e.kind.noun} {e.name} has no R L C V I analogue netlist in this version "
                "(the analogues read back by ve_circuits cover mechanical networks)",
                expected="'ve-circuits spice FILE --analogy force-current ...', which writes "
                         "the deck of hydraulic elements, plungers (two VCCS) and valves "
                         "(switches)")
        if e.kind.domain is Domain.MECHANICAL and e.kind.letter == "S":
            raise e.location.error(
                f"displacement source {e.name} has no R L C V I analogue (it would need the "
                "derivative of its waveform)",
                expected="a velocity source V with the derivative of the displacement")
        if e.kind.accelerating:
            raise e.location.error(
                f"acceleration source {e.name} has no R L C V I analogue (it would need the "
                "integral of its waveform)",
                expected="a velocity source V with the integral of the acceleration")


#: Outputs whose reading the analogue's header lists (nodes first).  Each reading is a
#: pass over the network: all of them made the header quadratic in its size (22 s for a
#: 600-segment ladder).
HEADER_READINGS = 200


def _convert(netlist: Netlist, analogy: Analogy) -> Analogue:
    _check_convertible(netlist)
    to = Domain.ELECTRICAL if netlist.domain is Domain.MECHANICAL else Domain.MECHANICAL
    elements = list(netlist.elements)
    omitted: list[str] = []
    if analogy is Analogy.FORCE_CURRENT:
        node_names = _node_names(netlist)
        ends = {e.name: (node_names[e.a], node_names[e.b]) for e in elements}
    else:
        ends, omitted = dual_ends(netlist, elements)
    names = _new_names(netlist, analogy, to, ends)
    lines: list[str] = []
    corr: list[Correspondence] = []
    for e in elements:
        if e.name in omitted:
            continue
        letter = names[e.name][0]
        n1, n2 = ends[e.name]
        sign = 1
        # Sources keep their value; the node order gives the analogue's sign.  A force
        # source's passive through variable is -W, so its analogue runs the other way:
        # force-current I b a W injects W into a; force-voltage: across(V) = W = -through(F).
        # Going back, the sources that become force sources are swapped the same way.
        if analogy is Analogy.FORCE_CURRENT or to is Domain.ELECTRICAL:
            swap = e.role is Role.T_SOURCE
        else:
            swap = e.role is Role.A_SOURCE  # electrical V -> force source
        if swap:
            n1, n2, sign = n2, n1, -1
        is_mass = to is Domain.MECHANICAL and kind_for(to, letter).grounded
        if is_mass:
            if n1 == FRAME and n2 != FRAME:  # a mass is written NODE -> frame
                n1, n2, sign = n2, n1, -sign
            if n2 != FRAME:
                raise e.location.error(
                    f"{e.kind.noun} {e.name} becomes a mass, and a mass is referenced to the "
                    f"frame, but {e.name} joins {e.a} and {e.b} (neither is ground)",
                    expected=f"{e.kind.noun}s to ground only, or the other analogy")
        if e.kind.is_source:
            value = source_text(e)
        else:
            invert = INVERTED[analogy][letter if to is Domain.MECHANICAL else e.kind.letter]
            value = format_value(1 / sp.sympify(e.value) if invert else e.value)
        what = f"{e.kind.noun} {e.name}"
        lines.append(_element_line(names[e.name], n1, n2, value, is_mass, f"from {what}"))
        new_noun = kind_for(to, letter).noun
        corr.append(Correspondence(e.name, names[e.name], sign,
                                   f"{what} {_describe_value(e)} -> {new_noun} {names[e.name]} "
                                   f"({_short(value)})"))
    text = _header(netlist, analogy, to, corr, omitted) + "\n".join(lines) + "\n.end\n"
    try:
        analogue = parse_netlist(text, source=f"<{analogy.value} analogue of {netlist.source}>",
                                 domain=to)
    except Exception as err:  # pragma: no cover - a bug here, not bad input
        raise AnalysisError(f"internal: the analogue text does not parse: {err}") from err
    result = Analogue(analogy, netlist, analogue, text, tuple(corr), tuple(omitted))
    # The header also says how to read the original's node outputs from the analogue.
    readings = []
    quantities = ("x", "v") if netlist.domain is Domain.MECHANICAL else ("v",)
    wanted = [f"{q}({node})" for node in netlist.nodes if node != FRAME for q in quantities]
    letter = "f" if netlist.domain is Domain.MECHANICAL else "i"
    wanted += [f"{letter}({e.name})" for e in netlist.elements]
    for done, output in enumerate(wanted):
        if len(readings) == HEADER_READINGS:  # each costs a pass over the network
            readings.append(f"*   ... and {len(wanted) - done} more (ask for any output by "
                            "name: 've-circuits spice --to OUT' writes its reading)")
            break
        try:
            readings.append(f"*   {_reading(result, netlist, output)}")
        except (AnalysisError, NetlistError):
            continue  # e.g. a dangling node: no output there
    if readings:
        what = "Mechanical" if netlist.domain is Domain.MECHANICAL else "Circuit"
        where = "circuit" if netlist.domain is Domain.MECHANICAL else "mechanical"
        head, title, rest = text.partition("\n.title ")
        text = "\n".join([head, f"* {what} outputs in {where} quantities:", *readings]) + \
            title + rest
        result = Analogue(analogy, netlist, analogue, text, tuple(corr), tuple(omitted))
    return result


def _element_line(name: str, n1: str, n2: str, value: str, mass: bool, comment: str) -> str:
    nodes = n1 if mass else f"{n1} {n2}"
    if "\n" in value:
        return f"{name} {nodes} {value}\n* ({comment})"
    return f"{name:<6} {nodes:<12} {value:<12} ; {comment}"


def _short(value: str) -> str:
    """A value for the mapping comments: long waveforms by their kind only."""
    return value if "\n" not in value and len(value) <= 40 else value.split("(", 1)[0] + "(...)"


def _describe_value(e: Element) -> str:
    if e.kind.is_source:
        return f"({e.source.kind if e.source and e.source.kind != 'DC' else e.value})"
    return f"({e.kind.value_name.split()[-1]} = {format_value(e.value).strip('{}')})"


def _node_names(netlist: Netlist) -> dict[str, str]:
    out: dict[str, str] = {}
    used: set[str] = set()
    for node in netlist.nodes:
        name = FRAME if node == FRAME else _safe(node).lower()
        while name in used:
            name += "_"
        used.add(name)
        out[node] = name
    return out


def dual_ends(netlist: Netlist, elements: list[Element]) -> tuple[dict[str, tuple[str, str]],
                                                                   list[str]]:
    """Nodes of each dual element: (face of b->a, face of a->b); bridges are omitted."""
    to_mech = netlist.domain is Domain.ELECTRICAL
    bridges = _bridges(elements)
    for name in sorted(bridges):
        e = netlist.element(name)
        if e.kind.is_source:
            raise e.location.error(
                f"{e.kind.noun} {name} drives a dangling part of the network: its "
                "force-voltage dual would be short-circuited", expected="--analogy force-current")
    kept = [e for e in elements if e.name not in bridges]
    span = nx.MultiGraph()
    span.add_edges_from((e.a, e.b) for e in kept)
    if not kept or not nx.is_connected(span) or FRAME not in span:
        raise AnalysisError(
            f"{netlist.source}: part of the network hangs from the rest by a single element "
            "(a bridge), so the force-voltage dual cannot be drawn; use --analogy "
            "force-current")
    # the inductors that become grounded stores (masses): all but those the writer named
    # after an ungrounded row (an inerter's LB1 may sit between two meshes)
    back = _back_rows(Analogy.FORCE_VOLTAGE, "L")
    hub = [e.name for e in kept if to_mech and e.kind.letter == "L"
           and getattr(_written_row(back, e.name), "grounded", True)]
    faces = _faces(kept, hub)
    if faces is None and not hub:
        nodes = ", ".join(_nonplanar_nodes(kept))
        raise AnalysisError(
            f"{netlist.source}: the force-voltage analogue is the graph dual of the network, "
            f"which exists only for a planar network, and this one is not planar (it contains "
            f"a K5 or K3,3 subdivision on nodes {nodes}); use --analogy force-current, which "
            "keeps the topology")
    if faces is None:
        raise AnalysisError(
            f"{netlist.source}: inductors {', '.join(hub)} become masses, and masses all touch "
            "the frame, so the inductors must all border one mesh of a planar drawing; no such "
            "drawing exists (or the circuit is not planar); use --analogy force-current")
    order: dict[int, str] = {}
    for e in kept:
        for f in faces.sides[e.name]:
            if f != faces.reference and f not in order:
                order[f] = f"n{len(order) + 1}"
    order[faces.reference] = FRAME
    ends = {e.name: (order[faces.sides[e.name][1]], order[faces.sides[e.name][0]]) for e in kept}
    return ends, sorted(bridges, key=lambda n: [e.name for e in elements].index(n))


def ic_note(netlist: Netlist) -> list[str]:
    """The comment lines an analogue's text says of the netlist's ``.ic`` lines (it does
    not carry them; a deck does, as ``IC=``); none without them.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> ic_note(parse_netlist("M1 a 1\\nK1 a 0 1\\n.ic x(K1)=0.1"))[0][:44]
    "* The netlist's .ic (x(K1)=0.1) is not carri"
    """
    if not netlist.initial:
        return []
    given = " ".join(f"{iv.name}={format_value(iv.value)}" for iv in netlist.initial)
    return textwrap.wrap(f"The netlist's .ic ({given}) is not carried into this text, which "
                         "runs from rest; 've-circuits spice' writes it as IC= on the "
                         "inductors and capacitors.", 88, initial_indent="* ",
                         subsequent_indent="* ", break_on_hyphens=False)


def _header(netlist: Netlist, analogy: Analogy, to: Domain, corr: list[Correspondence],
            omitted: list[str]) -> str:
    kind = "electrical" if to is Domain.ELECTRICAL else "mechanical"
    how = ("force-voltage (impedance) analogy: force <-> voltage, velocity <-> current, "
           "displacement <-> charge"
           if analogy is Analogy.FORCE_VOLTAGE else
           "force-current (mobility) analogy: force <-> current, velocity <-> voltage, "
           "displacement <-> flux linkage")
    out = [f"* {netlist.title}: {kind} analogue ({analogy.value}) of {netlist.source}",
           f"* Written by ve_circuits. {how}.",
           "* The first line is the title (SPICE reads it so); add an analysis card, e.g.",
           "* '.tran 1m 30 uic', before .end to run it in ngspice."]
    if to is Domain.ELECTRICAL:
        out.append("* ve_circuits reads this file as an electrical netlist (domain=electrical);")
        out.append("* no '.domain' card is written because SPICE does not know it.")
        for sentence in spice_reading(netlist):
            out += textwrap.wrap(sentence, 88, initial_indent="* ", subsequent_indent="* ",
                                 break_on_hyphens=False)
    out += ic_note(netlist)  # said, not dropped without a word
    if analogy is Analogy.FORCE_VOLTAGE:
        out.append("* Topology: graph dual (meshes become nodes n1, n2 ...; one mesh is "
                   + ("ground)." if to is Domain.ELECTRICAL else "the frame)."))
    else:
        out.append("* Topology: kept (nodes keep their names; the frame is ground).")
    out.append("* What maps to what:")
    out += [f"*   {c.note}" for c in corr]
    for name in omitted:
        out.append(f"*   {name}: left out, a bridge (no force, no relative motion)")
    # an analogue's analogue by the same analogy is the original: its title comes back
    suffix = f" ({analogy.value} analogue)"
    title = netlist.title.removesuffix(suffix)
    out.append(f".title {title if title != netlist.title else netlist.title + suffix}")
    params = [f"{k}={format_value(v)}" for k, v in netlist.defaults.items()]
    if params:
        out.append(".param " + " ".join(params))
    return "\n".join(out) + "\n"


def electrical_analogue(netlist: Netlist, *, analogy: Analogy | str) -> Analogue:
    """The electrical analogue of a mechanical netlist, with the maps between them.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist.
    AnalysisError
        The netlist is already electrical, or an unknown analogy.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 1")
    >>> an = electrical_analogue(net, analogy="force-current")
    >>> [(e.name, e.nodes, e.value) for e in an.electrical.elements]
    [('CM1', ('a', '0'), m), ('LK1', ('a', '0'), 1/k), ('IF1', ('0', 'a'), 1)]
    """
    check_netlist(netlist, "electrical_analogue")
    if netlist.domain is Domain.ELECTRICAL:
        raise AnalysisError(f"{netlist.source} is already electrical (use to_mechanical)")
    from ve_circuits.netlist.elements import refuse_nonlinear

    refuse_nonlinear(netlist.elements, "an electrical analogue of linear elements (spice "
                     "--analogy force-current writes the smooth kinds, stops and a friction "
                     "with Fs = Fk as B-sources, the friction smoothed)")
    return _convert(netlist, as_analogy(analogy))


def mechanical_analogue(netlist: Netlist, *, analogy: Analogy | str) -> Analogue:
    """The mechanical model of an electrical netlist (for example a SPICE circuit).

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist.
    AnalysisError
        The netlist is already mechanical, or an unknown analogy.

    Examples
    --------
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("V1 a 0 1\\nL1 a b 2\\nC1 b 0 0.25", domain="electrical")
    >>> an = mechanical_analogue(net, analogy="force-voltage")
    >>> sorted((e.name, e.value) for e in an.mechanical.elements)
    [('FV1', 1), ('KC1', 4), ('ML1', 2)]
    """
    check_netlist(netlist, "mechanical_analogue")
    if netlist.domain is not Domain.ELECTRICAL:
        raise AnalysisError(f"{netlist.source} is already mechanical (use to_electrical)")
    return _convert(netlist, as_analogy(analogy))


def to_electrical(netlist: Netlist, *, analogy: Analogy | str) -> Netlist:
    """The electrical analogue netlist (R L C V I) of a mechanical netlist.

    See :func:`electrical_analogue` for the maps between the two.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist.
    AnalysisError
        The netlist is already electrical, or an unknown analogy.
    """
    return electrical_analogue(netlist, analogy=analogy).electrical


def to_mechanical(netlist: Netlist, *, analogy: Analogy | str) -> Netlist:
    """The mechanical netlist (M K D F V) of an electrical one.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist.
    AnalysisError
        The netlist is already mechanical, or an unknown analogy.
    """
    return mechanical_analogue(netlist, analogy=analogy).mechanical


# ---------------------------------------------------------------------------
# Readings
# ---------------------------------------------------------------------------


def _reading(an: Analogue, side: Netlist, output: str) -> Reading:
    out = parse_output(output, side)
    other = an.analogue if side is an.original else an.original
    corr: dict[str, tuple[str, int]] = {}
    for c in an.correspondences:
        corr[c.original] = (c.analogue, c.sign)
        corr[c.analogue] = (c.original, c.sign)
    if out.variable == "through":
        if out.element in an.omitted:
            return Reading(out.name, ())
        return Reading(out.name, _through_terms(an, side, other, out, corr))
    return Reading(out.name, _across_terms(an, side, other, out, corr))


def _through_terms(an: Analogue, side: Netlist, other: Netlist, out: Output,
                   corr: Mapping[str, tuple[str, int]]) -> tuple[Term, ...]:
    """f(E) / i(E) / q(E) of ``side`` in quantities of ``other``.

    Force-current: through(E) = sign * through(twin); force-voltage: through(E) =
    sign * across(twin) (passive variables along the written node orders).
    """
    element = side.element(out.element)
    twin_name, sign = corr[element.name]
    twin = other.element(twin_name)
    fv = an.analogy is Analogy.FORCE_VOLTAGE
    if out.order == -1 and element.role is Role.A_STORE:
        # q of a capacitor is C * v(capacitor), and v(capacitor) = sign * (twin's variable).
        coef = sp.sympify(element.value)
        inner = (_twin_through(other, twin, sign, 0) if fv
                 else _across_nodes(other, twin.a, twin.b, sign, 0))
        return tuple(Term(coef * t.coefficient, t.quantity, t.integrated) for t in inner)
    scale = sp.Integer(element.kind.output_sign * sign)
    if fv:
        # Outputs v(a,b) / x(a,b) of the twin's nodes are its across variable and integral.
        if out.order == 0:
            return (Term(scale, f"v({twin.a},{twin.b})"),)
        if other.domain is Domain.MECHANICAL:
            return (Term(scale, f"x({twin.a},{twin.b})"),)
        return (Term(scale, f"v({twin.a},{twin.b})", integrated=True),)
    return _twin_through(other, twin, int(scale), out.order)


def _twin_through(other: Netlist, twin: Element, sign: int, order: int) -> tuple[Term, ...]:
    """``sign`` times the time derivative of order ``order`` of the twin's passive through
    variable, as outputs of ``other``."""
    coef = sp.Integer(sign * twin.kind.output_sign)  # passive = output_sign * reported
    if other.domain is Domain.ELECTRICAL:
        if order == 0:
            return (Term(coef, f"i({twin.name})"),)
        if order == -1:
            return (Term(coef, f"q({twin.name})"),)
        if twin.kind.letter == "L":  # di/dt = v / L
            return (Term(sign / sp.sympify(twin.value), f"v({twin.a},{twin.b})"),)
        raise AnalysisError(f"the derivative of the current of {twin.name} is not an output "
                            "of the circuit; ask for v() or x() instead of a()")
    if order == 0:
        return (Term(coef, f"f({twin.name})"),)
    return (Term(coef, f"f({twin.name})", integrated=True),)


def _across_nodes(other: Netlist, a: str, b: str, sign: int, order: int) -> tuple[Term, ...]:
    """``sign`` times across(a, b) of order ``order`` of ``other`` (force-current)."""
    if order == 0:
        return (Term(sp.Integer(sign), f"v({a},{b})"),)
    if other.domain is Domain.MECHANICAL:
        return (Term(sp.Integer(sign), f"{'x' if order == -1 else 'a'}({a},{b})"),)
    # The circuit has no flux or dv/dt output: go element by element along a path.
    if order == -1:
        costs = {e.name: {"L": 1, "R": 2}.get(e.kind.letter) for e in other.elements}
    else:
        costs = {e.name: 1 if e.kind.letter == "C" else None for e in other.elements}
    path = _element_path(other, a, b, costs)
    if path is None:
        if order == -1:
            return (Term(sp.Integer(sign), f"v({a},{b})", integrated=True),)
        raise AnalysisError(f"the derivative of v({a},{b}) needs capacitors (masses) from "
                            f"{a} to {b}; ask for v() instead")
    terms = []
    for element, forward in path:
        sgn = sign if forward else -sign
        value = sp.sympify(element.value)
        if element.kind.letter == "L":  # flux of L is L i
            terms.append(Term(sgn * value, f"i({element.name})"))
        elif element.kind.letter == "R":  # flux of R is R q
            terms.append(Term(sgn * value, f"q({element.name})"))
        else:  # dv/dt of C is i / C
            terms.append(Term(sgn / value, f"i({element.name})"))
    return tuple(terms)


# Force-voltage path costs by the twin's letter, per order: prefer quantities a circuit
# simulator prints directly (inductor and source currents, capacitor charges).
_FV_COST = {
    0: {"L": 1, "V": 1, "I": 1, "R": 2, "C": 5},
    -1: {"C": 1, "L": 4, "V": 4, "I": 4, "R": 4},
    1: {"L": 1},
}


def _across_terms(an: Analogue, side: Netlist, other: Netlist, out: Output,
                  corr: Mapping[str, tuple[str, int]]) -> tuple[Term, ...]:
    if an.analogy is Analogy.FORCE_CURRENT:
        rename = _fc_nodes(an, side, other)
        return _across_nodes(other, rename[out.a], rename[out.b], 1, out.order)
    # Force-voltage: along a path of ``side`` elements each across is the twin's through.
    costs: dict[str, int | None] = {}
    for e in side.elements:
        if e.name in an.omitted:
            costs[e.name] = 0  # a bridge: no relative motion
        elif other.domain is Domain.ELECTRICAL:
            costs[e.name] = _FV_COST[out.order].get(corr[e.name][0][0])
        else:
            costs[e.name] = 1
    path = _element_path(side, out.a, out.b, costs)
    if path is None:
        raise AnalysisError(f"{out.name} cannot be read from the analogue: no path from "
                            f"{out.a} to {out.b} of elements whose analogue gives it "
                            "(a() needs a mass at the node)")
    terms: list[Term] = []
    for element, forward in path:
        if element.name in an.omitted:
            continue
        twin_name, sign = corr[element.name]
        terms += _twin_through(other, other.element(twin_name), sign if forward else -sign,
                               out.order)
    return tuple(terms)


def _element_path(net: Netlist, a: str, b: str,
                  costs: Mapping[str, int | None]) -> list[tuple[Element, bool]] | None:
    """Cheapest path of elements from a to b (cost None: unusable); (element, forward)."""
    if a == b:
        return []
    graph = nx.Graph()
    for e in net.elements:
        c = costs.get(e.name)
        if c is None or (graph.has_edge(e.a, e.b) and graph[e.a][e.b]["weight"] <= c):
            continue
        graph.add_edge(e.a, e.b, weight=c, element=e)
    if a not in graph or b not in graph or not nx.has_path(graph, a, b):
        return None
    nodes = nx.shortest_path(graph, a, b, weight="weight")
    return [(graph[p][q]["element"], graph[p][q]["element"].a == p)
            for p, q in itertools.pairwise(nodes)]


def _fc_nodes(an: Analogue, side: Netlist, other: Netlist) -> dict[str, str]:
    """Force-current node names of ``side`` in ``other`` (equal up to SPICE-safe renaming)."""
    if side is an.original:
        return _node_names(side)
    back = {v: k for k, v in _node_names(other).items()}
    return {n: back.get(n, n) for n in side.nodes}
