"""Schematic symbols as data: one row per element kind, for every domain.

A two-terminal symbol is drawn in a local frame: ``u`` runs along the element
from terminal a (``u = 0``) to terminal b (``u = 1``), ``w`` is across it, both
in units of the element's drawn length.  A row lists the strokes (open
polylines), closed outlines (filled white, so wires behind them vanish) and
circles of the symbol in that frame, and the text shown inside (a source's
letter) if any.  Masses are drawn as blocks at their node and force sources to
the frame as arrows at their node; those rows have ``placement`` ``"block"`` or
``"arrow"`` and no geometry.

Adding an element kind is adding a row; a kind with no row is drawn as a
labelled box (:data:`FALLBACK`).  The plunger, a two-port, has two rows with
the letters ``HA``: its mechanical side (a piston on its rod, between the
mechanical node pair) and its hydraulic side (a cylinder with the piston in
it, between the hydraulic pair); the layout draws each side in its domain's
part of the schematic and joins the two with a dashed link.

>>> symbol_for("mechanical", "K").name
'zig-zag spring'
>>> symbol_for("hydraulic", "R").name
'restriction'
>>> symbol_for("pneumatic", "Z").name
'box'
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FALLBACK", "NONLINEAR_MARK", "SYMBOLS", "Symbol", "symbol_for"]

Point = tuple[float, float]
Polyline = tuple[Point, ...]


@dataclass(frozen=True)
class Symbol:
    """One row of the symbol table.

    Attributes
    ----------
    domain, letter : the element kind this row draws (as in the element table).
    name : what the symbol is (``"dashpot"``).
    placement : ``"two-terminal"`` (drawn along the element), ``"block"`` (a mass
        block at node a) or ``"arrow"`` (a force arrow at node a).
    strokes : open polylines in the local ``(u, w)`` frame.
    outlines : closed polylines, filled white.
    circles : ``(u, w, radius)``.
    text : drawn at the middle of the symbol (a source's letter), or ``""``.
    """

    domain: str
    letter: str
    name: str
    placement: str = "two-terminal"
    strokes: tuple[Polyline, ...] = ()
    outlines: tuple[Polyline, ...] = ()
    circles: tuple[tuple[float, float, float], ...] = ()
    text: str = ""
    #: The kind's noun when the row draws a smooth nonlinear kind that shares its letter
    #: with a linear one (``"nonlinear spring"``); ``""`` for the letter's own row.
    noun: str = ""


def _zigzag(start: float, end: float, teeth: int, amplitude: float) -> Polyline:
    step = (end - start) / (2 * teeth)
    points = [(0.0, 0.0), (start, 0.0)]
    for i in range(2 * teeth):
        points.append((start + step * (i + 0.5), amplitude if i % 2 == 0 else -amplitude))
    points += [(end, 0.0), (1.0, 0.0)]
    return tuple(points)


def _coil(start: float, end: float, turns: int, radius: float) -> Polyline:
    import math

    points = [(0.0, 0.0), (start, 0.0)]
    width = (end - start) / turns
    for i in range(turns):
        for j in range(1, 13):
            angle = math.pi * j / 12
            centre = start + width * (i + 0.5)
            points.append((centre - width / 2 * math.cos(angle), radius * math.sin(angle)))
    points += [(end, 0.0), (1.0, 0.0)]
    return tuple(points)


def _capsule(start: float, end: float, half: float, points: int = 8) -> Polyline:
    """A stadium from ``start`` to ``end`` along the element, ``half`` across: its two ends
    half circles (of ``points`` segments each)."""
    import math

    out = []
    for centre, first in ((end - half, -math.pi / 2), (start + half, math.pi / 2)):
        for j in range(points + 1):
            angle = first + math.pi * j / points
            out.append((centre + half * math.cos(angle), half * math.sin(angle)))
    return tuple(out)


_LEADS = (((0.0, 0.0), (0.3, 0.0)), ((0.7, 0.0), (1.0, 0.0)))
_CIRCLE_LEADS = (((0.0, 0.0), (0.32, 0.0)), ((0.68, 0.0), (1.0, 0.0)))
#: IEC 60617's mark of an inherent nonlinear variability (as on a varistor or a
#: thermistor): a slanted line across the symbol with a short foot at its lower end.
NONLINEAR_MARK: Polyline = ((0.2, -0.3), (0.3, -0.3), (0.72, 0.3))

SYMBOLS: tuple[Symbol, ...] = (
    # -- mechanical --------------------------------------------------------
    Symbol("mechanical", "M", "mass block", placement="block"),
    Symbol("mechanical", "K", "zig-zag spring", strokes=(_zigzag(0.22, 0.78, 4, 0.16),)),
    Symbol("mechanical", "D", "dashpot", strokes=(
        ((0.0, 0.0), (0.42, 0.0)),                              # rod to the piston
        ((0.42, -0.13), (0.42, 0.13)),                          # piston
        ((0.3, -0.19), (0.62, -0.19), (0.62, 0.19), (0.3, 0.19)),  # cylinder, open at a
        ((0.62, 0.0), (1.0, 0.0)),                              # cylinder to terminal b
    )),
    Symbol("mechanical", "B", "inerter", strokes=(                  # a flywheel on a rack
        ((0.0, 0.0), (0.3, 0.0)), ((0.7, 0.0), (1.0, 0.0)),
        ((0.3, -0.14), (0.3, 0.14)), ((0.7, -0.14), (0.7, 0.14)),  # the two terminals' plates
        ((0.3, 0.0), (0.42, 0.0)), ((0.58, 0.0), (0.7, 0.0)),
    ), circles=((0.5, 0.0, 0.08),)),
    Symbol("mechanical", "Y", "Coulomb friction (a block on a rough surface)", strokes=(
        ((0.0, 0.0), (0.35, 0.0)),                                  # a to the block
        ((0.28, -0.15), (0.72, -0.15)),                             # the surface, on b
        ((0.34, -0.15), (0.30, -0.21)), ((0.46, -0.15), (0.42, -0.21)),
        ((0.58, -0.15), (0.54, -0.21)), ((0.70, -0.15), (0.66, -0.21)),  # its roughness
        ((0.72, -0.15), (0.72, 0.0), (1.0, 0.0)),                   # the surface to b
    ), outlines=(((0.35, -0.15), (0.6, -0.15), (0.6, 0.1), (0.35, 0.1)),)),
    Symbol("mechanical", "G", "stop (elasto-gap: a plate, a gap, a bumper)", strokes=(
        ((0.0, 0.0), (0.4, 0.0)), ((0.4, -0.16), (0.4, 0.16)),      # a's plate
        ((0.5, -0.16), (0.5, 0.16)),                                # the bumper's face
        ((0.5, 0.0), (0.58, 0.0), (0.62, 0.1), (0.68, -0.1), (0.74, 0.1), (0.78, 0.0),
         (1.0, 0.0)),                                               # its contact spring
    )),
    Symbol("mechanical", "F", "force arrow", placement="arrow"),
    Symbol("mechanical", "V", "velocity source", strokes=_CIRCLE_LEADS,
           circles=((0.5, 0.0, 0.18),), text="v"),
    Symbol("mechanical", "S", "displacement source", strokes=_CIRCLE_LEADS,
           circles=((0.5, 0.0, 0.18),), text="x"),
    Symbol("mechanical", "A", "acceleration source", strokes=_CIRCLE_LEADS,
           circles=((0.5, 0.0, 0.18),), text="a"),
    # -- electrical --------------------------------------------------------
    Symbol("electrical", "R", "resistor", strokes=(_zigzag(0.25, 0.75, 3, 0.12),)),
    Symbol("electrical", "L", "inductor", strokes=(_coil(0.25, 0.75, 4, 0.1),)),
    Symbol("electrical", "C", "capacitor", strokes=(
        ((0.0, 0.0), (0.45, 0.0)), ((0.45, -0.2), (0.45, 0.2)),
        ((0.55, -0.2), (0.55, 0.2)), ((0.55, 0.0), (1.0, 0.0)),
    )),
    Symbol("electrical", "V", "voltage source", strokes=_CIRCLE_LEADS,
           circles=((0.5, 0.0, 0.18),), text="±"),
    Symbol("electrical", "I", "current source", strokes=(
        *_CIRCLE_LEADS, ((0.4, 0.0), (0.6, 0.0)), ((0.53, -0.06), (0.6, 0.0), (0.53, 0.06)),
    ), circles=((0.5, 0.0, 0.18),)),
    # -- hydraulic (pressure across, flow through) --------------------------
    Symbol("hydraulic", "R", "restriction", strokes=(
        ((0.0, 0.0), (0.3, 0.0)), ((0.7, 0.0), (1.0, 0.0)),
        ((0.3, 0.15), (0.45, 0.04), (0.55, 0.04), (0.7, 0.15)),     # narrowing wall
        ((0.3, -0.15), (0.45, -0.04), (0.55, -0.04), (0.7, -0.15)),
    )),
    Symbol("hydraulic", "L", "long pipe (inertance)", strokes=(
        ((0.0, 0.0), (0.2, 0.0)), ((0.8, 0.0), (1.0, 0.0)),
        ((0.2, 0.07), (0.8, 0.07)), ((0.2, -0.07), (0.8, -0.07)),  # pipe walls
        ((0.2, -0.07), (0.2, 0.07)), ((0.8, -0.07), (0.8, 0.07)),
    )),
    Symbol("hydraulic", "C", "accumulator (compliance)", strokes=(
        *_LEADS, ((0.3, 0.04), (0.7, 0.04)),                     # gas over liquid
    ), outlines=(((0.3, -0.2), (0.7, -0.2), (0.7, 0.2), (0.3, 0.2)),)),
    Symbol("hydraulic", "P", "pressure source", strokes=_CIRCLE_LEADS,
           circles=((0.5, 0.0, 0.18),), text="p"),
    Symbol("hydraulic", "Q", "flow source", strokes=_CIRCLE_LEADS,  # delivers into node a
           circles=((0.5, 0.0, 0.18),), text="Q"),
    # a gas chamber (p V^n = const): ISO 1219's gas-loaded accumulator -- a capsule, the
    # separator across it, the gas (an open triangle: pneumatic) on the far side of the port
    Symbol("hydraulic", "C", "gas-loaded accumulator (gas chamber)", noun="gas chamber",
           strokes=(((0.0, 0.0), (0.26, 0.0)), ((0.74, 0.0), (1.0, 0.0)),
                    ((0.5, -0.17), (0.5, 0.17))),
           outlines=(_capsule(0.26, 0.74, 0.17), ((0.56, -0.07), (0.56, 0.07), (0.66, 0.0)))),
    Symbol("hydraulic", "V", "check valve", strokes=(             # flow a -> b only
        ((0.0, 0.0), (0.38, 0.0)), ((0.62, 0.0), (1.0, 0.0)),
        ((0.62, -0.16), (0.62, 0.16)),                             # seat
    ), outlines=(((0.38, -0.16), (0.38, 0.16), (0.62, 0.0)),)),   # ball/poppet, pointing a->b
    # -- the plunger: a two-port, one row per side --------------------------
    Symbol("mechanical", "HA", "plunger, mechanical side (piston rod)", strokes=(
        ((0.0, 0.0), (0.5, 0.0)), ((0.64, 0.0), (1.0, 0.0)),
    ), outlines=(((0.5, -0.22), (0.64, -0.22), (0.64, 0.22), (0.5, 0.22)),), text=""),
    Symbol("hydraulic", "HA", "plunger, hydraulic side (cylinder)", strokes=(
        ((0.0, 0.0), (0.28, 0.0)), ((0.72, 0.0), (1.0, 0.0)),
        ((0.42, -0.2), (0.42, 0.2)),                               # the piston in the bore
    ), outlines=(((0.28, -0.2), (0.72, -0.2), (0.72, 0.2), (0.28, 0.2)),)),
)

#: What a kind without a row of its own is drawn as: a box with its letter.
FALLBACK = Symbol("", "", "box", strokes=_LEADS,
                  outlines=(((0.3, -0.15), (0.7, -0.15), (0.7, 0.15), (0.3, 0.15)),))

def _marked(domain: str, letter: str, noun: str) -> Symbol:
    """The row of a smooth nonlinear kind drawn as its letter's linear row with the
    :data:`NONLINEAR_MARK` across it."""
    row = next(r for r in SYMBOLS if (r.domain, r.letter, r.noun) == (domain, letter, ""))
    return Symbol(domain, letter, f"{row.name}, nonlinear (IEC mark)", row.placement,
                  (*row.strokes, NONLINEAR_MARK), row.outlines, row.circles, row.text, noun)


#: The smooth kinds drawn with the mark (the gas chamber has a row of its own).
_MARKED = (("mechanical", "K", "nonlinear spring"), ("mechanical", "D", "nonlinear dashpot"),
           ("hydraulic", "R", "quadratic orifice"))

_BY_KEY = {(row.domain, row.letter, row.noun): row
           for row in (*SYMBOLS, *(_marked(*key) for key in _MARKED))}


def symbol_for(domain: str, letter: str, noun: str = "") -> Symbol:
    """The symbol row of an element kind (the :data:`FALLBACK` box if none); ``noun``, the
    kind's noun, picks a smooth nonlinear kind's own row where it has one.

    >>> symbol_for("mechanical", "K", "nonlinear spring").strokes[-1] == NONLINEAR_MARK
    True
    >>> symbol_for("hydraulic", "C", "gas chamber").name
    'gas-loaded accumulator (gas chamber)'
    >>> symbol_for("hydraulic", "C", "compliance").name  # the letter's own row
    'accumulator (compliance)'
    """
    key = (str(domain), letter.upper())
    row = _BY_KEY.get((*key, noun)) or _BY_KEY.get((*key, ""))
    if row is None:
        return Symbol(str(domain), letter.upper(), FALLBACK.name, strokes=FALLBACK.strokes,
                      outlines=FALLBACK.outlines, text=letter.upper())
    return row
