"""The drawing's geometry as boxes: text sizes, symbol bodies, collisions, label places.

Everything a schematic puts on the page has a bounding box in drawing units
(``(x0, y0, x1, y1)``): a two-terminal symbol's body (the part between its
leads), a mass block, a force arrow, the frame hatch, the ground or reservoir
mark, and every label.  Label boxes come from the font's own advance widths
(matplotlib's DejaVu Sans at :data:`FONT_PT` points when one drawing unit is
:data:`INCH_PER_UNIT` inches; the renderer scales the font with the drawing, so
the boxes stay true at any size).  :func:`place_labels` puts each label at the
first of a few candidate places that is clear of every symbol, wire and label
placed before it; :func:`problems` lists what still collides.

>>> w, h = text_size("K1\\n4 N/m")
>>> 0.2 < w < 0.8 and 0.3 < h < 0.5
True
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from functools import lru_cache
from typing import Any

# The records (Drawing, PlacedNode, PlacedSymbol) are layout.py's; layout imports this
# module, so their annotations here are Any (no import cycle).
Drawing = PlacedNode = PlacedSymbol = Any

__all__ = ["FONT_PT", "INCH_PER_UNIT", "LINE_SPACING", "Index", "label_box", "mark_box",
           "place_labels", "problems", "symbol_box", "text_size", "top_run"]

Box = tuple[float, float, float, float]
Point = tuple[float, float]

FONT_PT = 8.0  # label font size when a drawing unit is INCH_PER_UNIT inches
INCH_PER_UNIT = 0.75
LINE_SPACING = 1.15
_PAD = 0.04  # around a label's ink
GAP = 0.05  # the least clearance between two things


@lru_cache(maxsize=1)
def _font():
    from pathlib import Path

    import matplotlib
    from matplotlib.ft2font import FT2Font

    # the font the renderer writes labels in (render.py names it): matplotlib's own copy
    font = FT2Font(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"))
    font.set_size(FONT_PT, 72)
    return font


@lru_cache(maxsize=1024)
def _advance(char: str) -> float:
    """A character's advance, in drawing units (the font at FONT_PT, 72 dpi)."""
    glyph = _font().load_char(ord(char))
    return glyph.linearHoriAdvance / 65536.0 / 72.0 / INCH_PER_UNIT


@lru_cache(maxsize=8192)
def _line_width(line: str) -> float:
    return 1.02 * sum(_advance(c) for c in line)  # 2 % for rounding and kerning


def text_size(text: str) -> tuple[float, float]:
    """Width and height, in drawing units, of ``text`` as the renderer writes it."""
    lines = text.split("\n")
    width = max(_line_width(line) for line in lines)
    height = (len(lines) - 1) * LINE_SPACING + 1.2  # matplotlib: ascent+descent ~1.2 em
    return width + 2 * _PAD, height * FONT_PT / 72.0 / INCH_PER_UNIT + 2 * _PAD


def label_box(text: str, at: Point) -> Box:
    """The box of ``text`` written with its left middle at ``at`` (ha=left, va=center).

    >>> x0, y0, x1, y1 = label_box("K1", (1.0, 2.0))
    >>> x0 < 1.0 < x1 and y0 < 2.0 < y1
    True
    """
    w, h = text_size(text)
    return (at[0] - _PAD, at[1] - h / 2, at[0] + w - _PAD, at[1] + h / 2)


def _body_extent(sym: PlacedSymbol) -> tuple[float, float, float]:
    """(u0, u1, half-width) of a two-terminal symbol in its local frame: its whole
    length (the leads are part of it) and its widest point across."""
    row = sym.symbol
    pts = [p for stroke in (*row.strokes, *row.outlines) for p in stroke if abs(p[1]) > 1e-9]
    us = [p[0] for p in pts] + [u + s * r for u, _, r in row.circles for s in (-1, 1)]
    ws = [abs(p[1]) for p in pts] + [abs(w) + r for _, w, r in row.circles]
    if not us:
        return 0.0, 1.0, 0.05
    return 0.0, 1.0, max(ws)


def symbol_box(sym: PlacedSymbol) -> Box:
    """The bounding box of a placed symbol, from terminal to terminal.

    >>> from ve_circuits.drawing import layout
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> k1 = layout(parse_netlist("K1 a 0 1\\nF1 a 0 1")).symbols[0]
    >>> x0, y0, x1, y1 = symbol_box(k1)
    >>> (y1 - y0) > (x1 - x0)  # a vertical spring
    True
    """
    if sym.box is not None:
        return sym.box
    if sym.shaft is not None:
        (x0, y0), (x1, y1) = sym.shaft
        half = 0.14
        return (min(x0, x1) - half, min(y0, y1) - half * (x0 != x1),
                max(x0, x1) + half, max(y0, y1) + half * (x0 != x1))
    (xa, ya), (xb, yb) = sym.ends
    length = math.hypot(xb - xa, yb - ya) or 1.0
    u0, u1, half = _body_extent(sym)
    p = (xa + u0 * (xb - xa), ya + u0 * (yb - ya))
    q = (xa + u1 * (xb - xa), ya + u1 * (yb - ya))
    across = half * length
    nx, ny = abs(yb - ya) / length * across, abs(xb - xa) / length * across
    return (min(p[0], q[0]) - nx, min(p[1], q[1]) - ny, max(p[0], q[0]) + nx,
            max(p[1], q[1]) + ny)


def mark_box(node: PlacedNode) -> Box | None:
    """The box of a reference node's mark (hatch, ground or reservoir), if it has one.

    >>> from ve_circuits.drawing import layout
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> d = layout(parse_netlist(".domain hydraulic\\nP1 a 0 1\\nR1 a 0 1"))
    >>> d.node("0").mark_kind, mark_box(d.node("0")) is not None
    ('reservoir', True)
    """
    if node.mark is None or not node.is_frame:
        return None
    (x0, y0), (x1, _y1) = node.mark
    kind = node.mark_kind
    if kind == "hatch":
        lo, hi = min(x0, x1) - 0.3, max(x0, x1) + 0.3
        return (lo, y0, hi + 0.15, y0 + 0.18) if node.mark_side > 0 else (lo, y0 - 0.18,
                                                                        hi + 0.15, y0)
    if kind == "reservoir":
        return (x0 - 0.4, y0 - 0.62, x0 + 0.4, y0)
    return (x0 - 0.3, y0 - 0.45, x0 + 0.3, y0)  # ground


def _overlap(a: Box, b: Box, gap: float = 0.0) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _segment_hits(seg, box: Box, gap: float = 0.0) -> bool:
    """Whether an axis-parallel (or any) segment passes through ``box`` grown by ``gap``."""
    (x0, y0), (x1, y1) = seg
    return _overlap((min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)), box, gap)


class Index:
    """A uniform grid of cells over boxes and segments, for collision queries.

    >>> index = Index()
    >>> index.add("symbol", "K1", (0.0, 0.0, 0.5, 1.3))
    >>> [owner for _, owner, _ in index.near((0.4, 1.0, 2.0, 2.0))]
    ['K1']
    """

    def __init__(self, cell: float = 1.0) -> None:
        self.cell = cell
        self.cells: dict[tuple[int, int], list[int]] = defaultdict(list)
        self.items: list[tuple[str, object, Box]] = []

    def _keys(self, box: Box):
        c = self.cell
        for i in range(math.floor(box[0] / c), math.floor(box[2] / c) + 1):
            for j in range(math.floor(box[1] / c), math.floor(box[3] / c) + 1):
                yield i, j

    def add(self, kind: str, owner: object, box: Box) -> None:
        self.items.append((kind, owner, box))
        for key in self._keys(box):
            self.cells[key].append(len(self.items) - 1)

    def near(self, box: Box, gap: float = GAP):
        grown = (box[0] - gap, box[1] - gap, box[2] + gap, box[3] + gap)
        seen: set[int] = set()
        for key in self._keys(grown):
            for i in self.cells.get(key, ()):
                if i not in seen:
                    seen.add(i)
                    yield self.items[i]


def _seg_box(seg) -> Box:
    (x0, y0), (x1, y1) = seg
    return (min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


def _obstacles(drawing: Drawing) -> Index:
    """Every symbol body, mark and wire of ``drawing`` in one index."""
    index = Index()
    for sym in drawing.symbols:
        index.add("symbol", sym, symbol_box(sym))
    for node in drawing.nodes:
        box = mark_box(node)
        if box is not None:
            index.add("mark", node, box)
        for seg in node.segments:
            index.add("wire", node, _seg_box(seg))
    for points, _ in drawing.links:
        for seg in itertools.pairwise(points):
            index.add("link", None, _seg_box(seg))
    return index


def top_run(points) -> tuple[Point, Point]:
    """The highest horizontal run of a link's polyline (its label goes above it).

    >>> top_run([(0, 0), (1, 0), (1, 2), (4, 2), (4, 1)])
    ((1, 2), (4, 2))
    """
    runs = [(p, q) for p, q in itertools.pairwise(points) if p[1] == q[1]]
    return max(runs, key=lambda r: (r[0][1], abs(r[1][0] - r[0][0])))


def link_label_box(points, text: str) -> Box:
    """The box of a two-port link's label (centred above the link's top run).

    >>> box = link_label_box([(0, 0), (0, 2), (4, 2), (4, 0)], "plunger")
    >>> box[1] > 2 and box[0] < 2 < box[2]
    True
    """
    (xa, y), (xb, _) = top_run(points)
    w, h = text_size(text)
    cx = (xa + xb) / 2
    return (cx - w / 2, y + 0.08, cx + w / 2, y + 0.08 + h)


def _around(box: Box, size: tuple[float, float], *, flat: bool) -> list[Point]:
    """Candidate anchors (left middle of the label) round a symbol's box."""
    x0, y0, x1, y1 = box
    w, h = size
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    d = 0.1
    right, left = (x1 + d, cy), (x0 - d - w, cy)
    above, below = (cx - w / 2, y1 + d + h / 2), (cx - w / 2, y0 - d - h / 2)
    first = [above, below, right, left] if flat else [right, left, above, below]
    extra = [(right[0], cy + s * (h / 2 + 0.15)) for s in (1, -1)]
    extra += [(left[0], cy + s * (h / 2 + 0.15)) for s in (1, -1)]
    far = [(x + dx, y + dy) for x, y in first for dx, dy in
           ((0.5, 0), (-0.5, 0), (0, 0.4), (0, -0.4), (1.0, 0), (0, 0.8), (0, -0.8))]
    return first + extra + far


def _node_candidates(node: PlacedNode, size: tuple[float, float]) -> list[Point]:
    """Beside the node's wires: the left end of its longest bar first, then along it."""
    w, h = size
    segs = sorted(node.segments, key=lambda s: (s[0][1] != s[1][1],
                                                -abs(s[1][0] - s[0][0]) - abs(s[1][1] - s[0][1])))
    out: list[Point] = []
    for (x0, y0), (x1, y1) in segs[:8]:
        if (x0, y0) > (x1, y1):
            (x0, y0), (x1, y1) = (x1, y1), (x0, y0)
        for f in (0.0, 1.0, 0.5, 0.25, 0.75):
            x, y = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            out += [(x + 0.1, y + h / 2 + 0.1), (x - w - 0.1, y + h / 2 + 0.1),
                    (x + 0.1, y - h / 2 - 0.1), (x - w - 0.1, y - h / 2 - 0.1)]
    for (x0, y0), (x1, y1) in segs[:8]:  # clear of a block or a symbol on the wire
        for d in (0.7, 1.0):
            out += [(min(x0, x1) - w - d, (y0 + y1) / 2), (max(x0, x1) + d, (y0 + y1) / 2)]
    return out


def _clear(index: Index, box: Box, owner: object) -> bool:
    return not any(_overlap(box, other, GAP) for _, _, other in index.near(box))


def place_labels(drawing: Drawing) -> tuple[Drawing, list[str]]:
    """``drawing`` with every label moved to its first clear candidate place.

    Returns the new record and the names whose labels found no clear place
    (they keep their first candidate).

    >>> from ve_circuits.drawing.layout import _attempt
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> d, unplaced = place_labels(_attempt(parse_netlist("K1 a 0 1\\nF1 a 0 1"), "orthogonal"))
    >>> unplaced, problems(d)
    ([], [])
    """
    from dataclasses import replace

    index = _obstacles(drawing)
    for points, text in drawing.links:
        index.add("label", None, link_label_box(points, text))
    failed: list[str] = []
    symbols = []
    for sym in drawing.symbols:
        size = text_size(sym.label)
        box = symbol_box(sym)
        flat = sym.box is None and sym.shaft is None and abs(box[2] - box[0]) > abs(
            box[3] - box[1])
        at = _first_clear(index, sym.label, _around(box, size, flat=flat), sym.element,
                          failed)
        symbols.append(replace(sym, label_at=at))
    nodes = []
    for node in drawing.nodes:
        if node.is_frame or not node.segments:
            nodes.append(node)
            continue
        at = _first_clear(index, node.name, _node_candidates(node, text_size(node.name)),
                          f"node {node.name}", failed)
        nodes.append(replace(node, label_at=at, named=True))
    return replace(drawing, symbols=tuple(symbols), nodes=tuple(nodes)), failed


def _first_clear(index: Index, text: str, candidates: list[Point], name: str,
                 failed: list[str]) -> Point:
    for at in candidates:
        box = label_box(text, at)
        if _clear(index, box, name):
            index.add("label", name, box)
            return at
    failed.append(name)
    at = candidates[0]
    index.add("label", name, label_box(text, at))
    return at


def problems(drawing: Drawing) -> list[str]:
    """What collides in ``drawing``: overlapping symbols or labels, a label on a wire,
    a wire through a symbol (a mass block's own node may run through it), a slanted wire.

    >>> from ve_circuits.drawing import layout
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> problems(layout(parse_netlist("M1 a 1\\nK1 a b 1\\nK2 a c 2\\nK3 b 0 3\\nK4 c 0 4\\n"
    ...                                "K5 b c 5\\nF1 a 0 1")))
    []
    """
    found: list[str] = []
    things: list[tuple[str, str, Box, str | None]] = []  # (kind, name, box, own node)
    for sym in drawing.symbols:
        own = sym.nodes[0] if sym.box is not None else None
        things.append(("symbol", sym.element, symbol_box(sym), own))
        things.append(("label", f"label of {sym.element}", label_box(sym.label, sym.label_at),
                       None))
    for node in drawing.nodes:
        box = mark_box(node)
        if box is not None:
            things.append(("symbol", f"mark of {node.name}", box, None))
        if not node.is_frame and node.segments and node.named:
            things.append(("label", f"name of {node.name}", label_box(node.name, node.label_at),
                           None))
    for points, text in drawing.links:
        things.append(("label", "link label", link_label_box(points, text), None))
    index = Index()
    for i, (_, _, box, _) in enumerate(things):
        index.add("thing", i, box)
    for i, (_, a, box_a, _) in enumerate(things):
        for _, j, box_b in index.near(box_a, 0.0):
            if j > i and _overlap(box_a, box_b, -1e-6):
                found.append(f"{a} overlaps {things[j][1]}")
    for node in drawing.nodes:
        for seg in node.segments:
            (x0, y0), (x1, y1) = seg
            if abs(x0 - x1) > 1e-9 and abs(y0 - y1) > 1e-9:
                found.append(f"a wire of {node.name} is slanted")
            for _, j, box in index.near(_seg_box(seg), 0.0):
                kind, name, _, own = things[j]
                if own == node.name or not _segment_hits(seg, box, -1e-6):
                    continue
                found.append(f"a wire of {node.name} runs through {name}" if kind == "symbol"
                             else f"{name} lies on a wire of {node.name}")
    return found
