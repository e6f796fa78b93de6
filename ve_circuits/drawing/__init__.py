"""Schematics drawn from netlists: textbook mechanical symbols and the analogue circuits.

:func:`layout` turns a netlist into a :class:`Drawing` record (placed symbols,
node wires); :func:`render` draws a record with matplotlib; :func:`draw` does
both.  Symbols are data, one row per element kind (:mod:`.symbols`).
"""

from ve_circuits.drawing.layout import Drawing, PlacedNode, PlacedSymbol, layout
from ve_circuits.drawing.render import draw, render
from ve_circuits.drawing.symbols import SYMBOLS, Symbol, symbol_for

__all__ = ["SYMBOLS", "Drawing", "PlacedNode", "PlacedSymbol", "Symbol", "draw", "layout",
           "render", "symbol_for"]
