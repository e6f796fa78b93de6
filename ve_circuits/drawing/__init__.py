"""Schematics drawn from netlists: textbook mechanical symbols and the analogue circuits.

:func:`layout` turns a netlist into a :class:`Drawing` record (placed symbols,
node wires, label places); :func:`render` draws a record with matplotlib;
:func:`draw` does both.  Symbols are data, one row per element kind
(:mod:`.symbols`; a smooth nonlinear kind is marked apart from the linear kind of its
letter); series-parallel mechanical networks are drawn as the paper's Fig. 1
(:mod:`.layout`), everything else orthogonally (:mod:`.grid`), and every symbol and
label has a box that :func:`problems` checks (:mod:`.geometry`).
"""

from ve_circuits.drawing.geometry import label_box, problems, symbol_box
from ve_circuits.drawing.layout import Drawing, PlacedNode, PlacedSymbol, layout
from ve_circuits.drawing.render import draw, figure_size, new_axes, render
from ve_circuits.drawing.symbols import NONLINEAR_MARK, SYMBOLS, Symbol, symbol_for

__all__ = ["NONLINEAR_MARK", "SYMBOLS", "Drawing", "PlacedNode", "PlacedSymbol", "Symbol", "draw",
           "figure_size", "label_box", "layout", "new_axes", "problems", "render", "symbol_box",
           "symbol_for"]
