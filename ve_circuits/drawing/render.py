"""Render a :class:`~ve_circuits.drawing.layout.Drawing` with matplotlib (no LaTeX).

:func:`draw` lays a netlist out and renders it on ``ax`` (a new figure sized to
the drawing when None) and returns the axes; no backend is chosen here.
"""

from __future__ import annotations

import math
from typing import Any

from ve_circuits.netlist.parser import Netlist

from .layout import Drawing, PlacedNode, PlacedSymbol, layout

__all__ = ["draw", "figure_size", "new_axes", "render"]

_INK = "black"
_LW = 1.4


def _to_global(sym: PlacedSymbol, u: float, w: float) -> tuple[float, float]:
    (xa, ya), (xb, yb) = sym.ends
    dx, dy = xb - xa, yb - ya
    length = math.hypot(dx, dy) or 1.0
    nx, ny = -dy / length, dx / length
    return xa + u * dx + w * length * nx, ya + u * dy + w * length * ny


def _two_terminal(ax: Any, sym: PlacedSymbol, size: float) -> None:
    from matplotlib.patches import Circle, Polygon

    row = sym.symbol
    for outline in row.outlines:
        pts = [_to_global(sym, u, w) for u, w in outline]
        ax.add_patch(Polygon(pts, closed=True, facecolor="white", edgecolor=_INK, lw=_LW,
                             zorder=3))
    for stroke in row.strokes:
        pts = [_to_global(sym, u, w) for u, w in stroke]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=_INK, lw=_LW, zorder=4,
                solid_capstyle="butt")
    length = math.dist(*sym.ends)
    for u, w, r in row.circles:
        centre = _to_global(sym, u, w)
        ax.add_patch(Circle(centre, r * length, facecolor="white", edgecolor=_INK, lw=_LW,
                            zorder=3))
    if row.text:
        ax.text(*_to_global(sym, 0.5, 0.0), row.text, ha="center", va="center", zorder=5,
                fontsize=size * 1.1, parse_math=False)
    if row.name == "voltage source":  # mark the + end (terminal a)
        ax.text(*_to_global(sym, 0.22, -0.14), "+", ha="center", va="center",
                fontsize=size * 1.1)


def _block(ax: Any, sym: PlacedSymbol, size: float) -> None:
    from matplotlib.patches import Rectangle

    x0, y0, x1, y1 = sym.box
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="0.88", edgecolor=_INK,
                           lw=_LW, zorder=5))
    ax.text((x0 + x1) / 2, (y0 + y1) / 2, sym.element, ha="center", va="center", zorder=6,
            fontsize=size * 1.1, weight="bold", parse_math=False)


def _arrow(ax: Any, sym: PlacedSymbol) -> None:
    (x0, y0), (x1, y1) = sym.shaft
    ax.annotate("", xy=(x1, y1), xytext=(x0, y0), zorder=6,
                arrowprops={"arrowstyle": "-|>,head_width=0.35,head_length=0.7",
                            "color": "tab:red", "lw": 2.0, "shrinkA": 0, "shrinkB": 0})


def _hatch(ax: Any, node: PlacedNode, *, above: bool) -> None:
    """The fixed frame: a thick line with hatching (mechanical)."""
    (x0, y), (x1, _) = node.mark
    lo, hi = min(x0, x1) - 0.3, max(x0, x1) + 0.3
    ax.plot([lo, hi], [y, y], color=_INK, lw=2.6, zorder=4)
    sign = 1 if above else -1
    steps = max(int((hi - lo) / 0.18), 2)
    for i in range(steps + 1):
        x = lo + (hi - lo) * i / steps
        ax.plot([x, x + 0.15], [y, y + sign * 0.18], color=_INK, lw=0.9, zorder=4)


def _ground(ax: Any, node: PlacedNode) -> None:
    """The electrical ground symbol at the end of the ground's tap wire."""
    (x, y), _ = node.mark
    ax.plot([x, x], [y, y - 0.25], color=_INK, lw=_LW)
    for i, half in enumerate((0.3, 0.19, 0.08)):
        yy = y - 0.25 - 0.09 * i
        ax.plot([x - half, x + half], [yy, yy], color=_INK, lw=_LW)


def _reservoir(ax: Any, node: PlacedNode) -> None:
    """The hydraulic reference: an open tank (ISO 1219) at zero pressure."""
    (x, y), _ = node.mark
    ax.plot([x - 0.35, x - 0.35, x + 0.35, x + 0.35], [y, y - 0.55, y - 0.55, y], color=_INK,
            lw=_LW, zorder=4)
    ax.plot([x, x], [y, y - 0.35], color=_INK, lw=_LW, zorder=4)  # the pipe into it


def _mark(ax: Any, node: PlacedNode) -> None:
    if node.mark_kind == "hatch":
        if node.mark[0] != node.mark[1]:
            _hatch(ax, node, above=node.mark_side > 0)
        else:
            x, y = node.mark[0]
            _hatch(ax, PlacedNode(node.name, (), node.label_at, True, ((x, y), (x + 0.3, y))),
                   above=False)
    elif node.mark_kind == "reservoir":
        _reservoir(ax, node)
    else:
        _ground(ax, node)


def figure_size(drawing: Drawing, *, most: float = 14.0) -> tuple[float, float]:
    """Figure width and height (inches) that show ``drawing`` at
    :data:`~ve_circuits.drawing.geometry.INCH_PER_UNIT`, scaled down to fit ``most``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> w, h = figure_size(layout(parse_netlist("K1 a 0 1\\nF1 a 0 1")))
    >>> 1 < w < 14 and 1 < h < 14.5
    True
    """
    from .geometry import INCH_PER_UNIT

    xmin, xmax, ymin, ymax = drawing.extent
    w, h = xmax - xmin + 0.8, ymax - ymin + 0.8
    scale = min(INCH_PER_UNIT, most / w, most / (h + 0.5))
    return w * scale, h * scale + 0.45


def _units_to_inch(ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> float:
    fig = ax.figure
    pos = ax.get_position()
    width, height = fig.get_size_inches()
    return min(pos.width * width / (xlim[1] - xlim[0]), pos.height * height / (ylim[1] - ylim[0]))


def render(drawing: Drawing, *, ax: Any | None = None, title: str | None = None,
           node_names: bool = True) -> Any:
    """Draw ``drawing`` on ``ax`` (a new figure when None) and return the axes.

    The labels' font is scaled with the drawing, so that they fill the boxes
    the layout reserved for them (:mod:`.geometry`).
    """
    from .geometry import FONT_PT, INCH_PER_UNIT, LINE_SPACING, top_run

    if ax is None:
        import matplotlib.pyplot as plt

        ax = new_axes(drawing, figure=plt.figure)
    xmin, xmax, ymin, ymax = drawing.extent
    xlim, ylim = (xmin - 0.4, xmax + 0.4), (ymin - 0.4, ymax + 0.4)
    ax.set_aspect("equal")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_axis_off()
    heading = title if title is not None else (
        "" if drawing.title.startswith("<") else drawing.title)
    if heading:  # before the layout engine places the axes (a title takes room)
        ax.set_title(heading, fontsize=10)
    if ax.figure.get_layout_engine() is not None:  # the axes' final place, before sizing text
        ax.figure.draw_without_rendering()
    size = FONT_PT * _units_to_inch(ax, xlim, ylim) / INCH_PER_UNIT
    text = {"fontsize": size, "parse_math": False, "linespacing": LINE_SPACING,
            "fontfamily": "DejaVu Sans"}  # the font geometry.py measures
    for node in drawing.nodes:
        for (x0, y0), (x1, y1) in node.segments:
            ax.plot([x0, x1], [y0, y1], color=_INK, lw=_LW, zorder=2, solid_capstyle="butt")
        if node.is_frame and node.mark is not None:
            _mark(ax, node)
        elif node_names and not node.is_frame and node.named:
            ax.text(*node.label_at, node.name, ha="left", va="center", color="tab:blue",
                    style="italic", **text)
    for sym in drawing.symbols:
        if sym.box is not None:
            _block(ax, sym, size)
        elif sym.shaft is not None:
            _arrow(ax, sym)
        else:
            _two_terminal(ax, sym, size)
        ax.text(*sym.label_at, sym.label, ha="left", va="center", zorder=7, **text)
    for points, label in drawing.links:  # a two-port's two sides (a plunger)
        ax.plot([p[0] for p in points], [p[1] for p in points], color="tab:purple", lw=1.2,
                ls="--", zorder=1)
        (xa, y), (xb, _) = top_run(points)
        ax.text((xa + xb) / 2, y + 0.08 + 0.04, label, ha="center", va="bottom",
                color="tab:purple", zorder=7, **text)
    return ax


def new_axes(drawing: Drawing, *, figure: Any = None) -> Any:
    """Axes on a new figure sized by :func:`figure_size`, filling it but for the title.

    ``figure`` makes the figure (``matplotlib.figure.Figure`` when None, so no
    backend is chosen; ``pyplot.figure`` to show it).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> d = layout(parse_netlist("K1 a 0 1\\nF1 a 0 1"))
    >>> ax = render(d, ax=new_axes(d))
    >>> tuple(round(x, 2) for x in ax.figure.get_size_inches()) == tuple(
    ...     round(x, 2) for x in figure_size(d))
    True
    """
    if figure is None:
        from matplotlib.figure import Figure as figure
    w, h = figure_size(drawing)
    fig = figure(figsize=(w, h))
    return fig.add_axes((0.0, 0.0, 1.0, (h - 0.45) / h))


def draw(netlist: Netlist, *, ax: Any | None = None, title: str | None = None) -> Any:
    """Lay ``netlist`` out and draw it; returns the axes.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> from matplotlib.figure import Figure
    >>> ax = draw(parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 1"), ax=Figure().add_subplot())
    >>> ax.axison
    False
    """
    return render(layout(netlist), ax=ax, title=title)
