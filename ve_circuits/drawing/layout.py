"""Lay a netlist out as a schematic: a record of placed symbols and node wires.

The network graph (springs, dashpots, motion sources; resistors, inductors,
capacitors and sources) is reduced to series and parallel blocks between two
terminals: in a mechanical network the frame (drawn on top, hatched, as in the
paper's Fig. 1) and the node the load acts on; in a circuit the two nodes of its
source, the source drawn as the left branch.  Series blocks stack downwards,
parallel branches side by side between two bus bars.  Masses are blocks at
their node (inertia is referred to the frame, so they have no second wire) and
force sources to the frame are arrows at their node.  Circuits, hydraulic
networks and networks that are not series-parallel (a bridge) get the
orthogonal layout of :mod:`.grid`; parts that meet only at the frame are
drawn side by side; labels are placed last, clear of everything
(:mod:`.geometry`), and an arrangement that leaves anything touching gives way
to the next.

The result, a :class:`Drawing`, is plain data: every symbol with its terminal
points, every node with the wire segments drawn at its potential.  A symbol's
terminal lies on a wire of its node; the wires of one node touch each other and
never those of another node.  :func:`~ve_circuits.drawing.render.render` draws
it.

>>> from ve_circuits.netlist.parser import parse_netlist
>>> d = layout(parse_netlist("M1 top 1\\nK1 top 0 4\\nD1 top 0 0.2\\nF1 top 0 10"))
>>> d.arrangement, sorted(s.element for s in d.symbols)
('series-parallel', ['D1', 'F1', 'K1', 'M1'])
"""

from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass, field, replace

import sympy as sp

from ve_circuits.netlist.elements import Domain, ElementKind, Role
from ve_circuits.netlist.parser import FRAME, Element, Netlist

from .symbols import Symbol, symbol_for

__all__ = ["Drawing", "PlacedNode", "PlacedSymbol", "layout"]

Point = tuple[float, float]
Segment = tuple[Point, Point]

LEAF_HEIGHT = 1.3  # drawn length of a two-terminal symbol
COLUMN = 2.6  # width of one branch column (symbol and its label)
STUB = 0.3  # wire between a bus bar and the branch below it
JOINT = 0.25  # wire at a series joint without a mass
BLOCK = (1.1, 0.7)  # mass block width and height
ARROW = 0.9  # force arrow length


@dataclass(frozen=True)
class PlacedSymbol:
    """One element as drawn.

    ``ends`` are the terminal points, in the order of ``nodes``: for a
    two-terminal symbol the a and b ends; for a mass block the middles of its
    top and bottom edges (both on node a); for a force arrow the point on its
    node.  ``box`` is the mass block ``(x0, y0, x1, y1)``; ``shaft`` an arrow's
    (tail, head).
    """

    element: str
    symbol: Symbol
    nodes: tuple[str, ...]
    ends: tuple[Point, ...]
    label: str
    label_at: Point
    box: tuple[float, float, float, float] | None = None
    shaft: tuple[Point, Point] | None = None


@dataclass(frozen=True)
class PlacedNode:
    """A node as drawn: the wire segments at its potential and where its name goes."""

    name: str
    segments: tuple[Segment, ...]
    label_at: Point
    is_frame: bool
    #: where the frame hatch (a horizontal wire: its two ends) or the ground
    #: symbol (a point at the end of a tap wire) goes; ``None`` for other nodes.
    mark: tuple[Point, Point] | None = None
    #: what the reference is drawn as: ``"hatch"`` (the mechanical frame),
    #: ``"ground"`` (a circuit) or ``"reservoir"`` (hydraulic: a tank at zero pressure)
    mark_kind: str = ""
    #: the side of the wire the hatch is on (+1 above, -1 below)
    mark_side: int = 1
    #: whether the name is written (False: no clear place was found for it)
    named: bool = True


@dataclass(frozen=True)
class Drawing:
    """A laid-out schematic (see the module notes)."""

    title: str
    domain: Domain
    #: "series-parallel", "orthogonal", "one node per row", "N parts (...)" or
    #: "MECH + HYD" (a network with plungers)
    arrangement: str
    symbols: tuple[PlacedSymbol, ...]
    nodes: tuple[PlacedNode, ...]
    notes: tuple[str, ...] = ()
    #: two-port links (a plunger's two sides): (polyline from one side to the other, label)
    links: tuple[tuple[tuple[Point, ...], str], ...] = ()

    def node(self, name: str) -> PlacedNode:
        return next(n for n in self.nodes if n.name == name)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of everything placed, labels included."""
        from .geometry import label_box, link_label_box, mark_box, symbol_box

        boxes = []
        for n in self.nodes:
            boxes += [(*a, *b) for a, b in n.segments]
            if mark_box(n) is not None:
                boxes.append(mark_box(n))
            if not n.is_frame and n.segments and n.named:
                boxes.append(label_box(n.name, n.label_at))
        for s in self.symbols:
            boxes += [symbol_box(s), label_box(s.label, s.label_at)]
        for points, text in self.links:
            boxes += [(*p, *p) for p in points] + [link_label_box(points, text)]
        xs = [x for b in boxes for x in (b[0], b[2])]
        ys = [y for b in boxes for y in (b[1], b[3])]
        return min(xs), max(xs), min(ys), max(ys)


# -- series-parallel reduction ---------------------------------------------


@dataclass(frozen=True)
class _Leaf:
    element: Element
    top: str  # the node drawn at the top end

    def flipped(self) -> _Leaf:
        a, b = self.element.a, self.element.b
        return _Leaf(self.element, b if self.top == a else a)


@dataclass(frozen=True)
class _Series:
    parts: tuple  # blocks, top to bottom
    joints: tuple[str, ...]  # node between parts[i] and parts[i+1]

    def flipped(self) -> _Series:
        return _Series(tuple(p.flipped() for p in reversed(self.parts)), self.joints[::-1])


@dataclass(frozen=True)
class _Parallel:
    branches: tuple

    def flipped(self) -> _Parallel:
        return _Parallel(tuple(b.flipped() for b in self.branches))


def _series(first, joint: str, second) -> _Series:
    parts, joints = [], []
    for i, block in enumerate((first, second)):
        if i:
            joints.append(joint)
        if isinstance(block, _Series):
            parts += block.parts
            joints += block.joints
        else:
            parts.append(block)
    return _Series(tuple(parts), tuple(joints))


def _parallel(blocks) -> _Parallel:
    branches = []
    for block in blocks:
        branches += block.branches if isinstance(block, _Parallel) else [block]
    return _Parallel(tuple(branches))


def _reduce(edges: list[tuple[str, str, object]], top: str, bottom: str):
    """Series-parallel reduction between ``top`` and ``bottom``; ``None`` if not SP."""
    edges = list(edges)
    changed = True
    while changed and len(edges) > 1:
        changed = False
        groups: dict[frozenset, list[int]] = defaultdict(list)
        for i, (u, v, _) in enumerate(edges):
            if u != v:
                groups[frozenset((u, v))].append(i)
        for ids in groups.values():
            if len(ids) > 1:
                u, v, _ = edges[ids[0]]
                blocks = [b if (x, y) == (u, v) else b.flipped()
                          for x, y, b in (edges[i] for i in ids)]
                edges = [e for i, e in enumerate(edges) if i not in ids] + [
                    (u, v, _parallel(blocks))]
                changed = True
                break
        if changed:
            continue
        ends: dict[str, list[int]] = defaultdict(list)
        for i, (u, v, _) in enumerate(edges):
            ends[u].append(i)
            ends[v].append(i)
        for node, ids in ends.items():
            if node in (top, bottom) or len(ids) != 2 or ids[0] == ids[1]:
                continue
            (u1, v1, b1), (u2, v2, b2) = edges[ids[0]], edges[ids[1]]
            if v1 != node:
                u1, v1, b1 = v1, u1, b1.flipped()
            if u2 != node:
                u2, v2, b2 = v2, u2, b2.flipped()
            edges = [e for i, e in enumerate(edges) if i not in ids] + [
                (u1, v2, _series(b1, node, b2))]
            changed = True
            break
    if len(edges) != 1:
        return None
    u, v, block = edges[0]
    if {u, v} != {top, bottom}:
        return None
    return block if u == top else block.flipped()


# -- placing blocks ----------------------------------------------------------


@dataclass
class _Canvas:
    netlist: Netlist
    masses: dict[str, list[Element]]
    arrows: dict[str, list[Element]]
    wires: dict[str, list[Segment]] = field(default_factory=lambda: defaultdict(list))
    symbols: list[PlacedSymbol] = field(default_factory=list)
    top: str | None = None  # the node drawn at the top (series-parallel arrangement)
    reference_bar: tuple[float, float] | None = None  # the frame's bar (orthogonal)

    def wire(self, node: str, p: Point, q: Point) -> None:
        if p != q:
            self.wires[node].append((p, q))

    def two(self, e: Element, pa: Point, pb: Point) -> None:
        """A two-terminal symbol with its a end at ``pa`` and its b end at ``pb``."""
        mid = ((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2)
        row = symbol_for(e.kind.domain, e.kind.letter, e.kind.noun)
        self.symbols.append(PlacedSymbol(e.name, row, (e.a, e.b), (pa, pb),
                                         _label(e, self.netlist), mid))

    def mass(self, e: Element, x: float, top: float) -> None:
        _block(e, self, x, top)

    def load(self, e: Element, start: Point, direction: Point) -> None:
        _arrow(e, self, start, direction)


def _size(block, canvas: _Canvas) -> tuple[float, float]:
    if isinstance(block, _Leaf):
        return COLUMN, LEAF_HEIGHT
    if isinstance(block, _Series):
        sizes = [_size(p, canvas) for p in block.parts]
        joints = sum(_joint_height(j, canvas) for j in block.joints)
        return max(w for w, _ in sizes), sum(h for _, h in sizes) + joints
    sizes = [_size(b, canvas) for b in block.branches]
    return sum(w for w, _ in sizes), max(h for _, h in sizes) + 2 * STUB


def _joint_height(node: str, canvas: _Canvas) -> float:
    return BLOCK[1] * len(canvas.masses.get(node, ())) if node in canvas.masses else JOINT


def _place(block, canvas: _Canvas, x: float, y: float, top: str, bottom: str) -> None:
    """Place ``block`` with its top end at ``(x, y)``; its bottom end at ``(x, y - height)``."""
    if isinstance(block, _Leaf):
        e = block.element
        pa, pb = (x, y), (x, y - LEAF_HEIGHT)
        ends = (pa, pb) if block.top == e.a else (pb, pa)
        canvas.symbols.append(PlacedSymbol(
            e.name, symbol_for(e.kind.domain, e.kind.letter, e.kind.noun), (e.a, e.b), ends,
            _label(e, canvas.netlist), (x + 0.32, y - LEAF_HEIGHT / 2)))
        return
    if isinstance(block, _Series):
        for i, part in enumerate(block.parts):
            upper = top if i == 0 else block.joints[i - 1]
            lower = bottom if i == len(block.parts) - 1 else block.joints[i]
            _place(part, canvas, x, y, upper, lower)
            y -= _size(part, canvas)[1]
            if i < len(block.joints):
                y = _joint(block.joints[i], canvas, x, y)
        return
    width, height = _size(block, canvas)
    left = x - width / 2
    centres = []
    for branch in block.branches:
        w, h = _size(branch, canvas)
        cx = left + w / 2
        centres.append(cx)
        canvas.wire(top, (cx, y), (cx, y - STUB))
        _place(branch, canvas, cx, y - STUB, top, bottom)
        canvas.wire(bottom, (cx, y - STUB - h), (cx, y - height))
        left += w
    canvas.wire(top, (centres[0], y), (centres[-1], y))
    canvas.wire(bottom, (centres[0], y - height), (centres[-1], y - height))


def _joint(node: str, canvas: _Canvas, x: float, y: float, *, arrows: str = "side") -> float:
    """Draw a series joint (a wire, or the node's mass blocks) from ``y`` down; new ``y``.

    The node's force arrows point right from the joint (``arrows="side"``) or
    down from its bottom (``"below"``, the load under the last mass).
    """
    masses = canvas.masses.get(node, [])
    bottom = y - _joint_height(node, canvas)
    canvas.wire(node, (x, y), (x, bottom))
    for i, mass in enumerate(masses):
        _block(mass, canvas, x, y - i * BLOCK[1])
    for i, force in enumerate(canvas.arrows.get(node, [])):
        if arrows == "side":
            edge = x + (BLOCK[0] / 2 if masses else 0.0)
            start = (edge, (y + bottom) / 2 - 0.15 * i)
            if masses:  # a wire under the block to its edge, where the arrow starts
                canvas.wire(node, (x, start[1]), start)
            _arrow(force, canvas, start, (1.0, 0.0))
        else:
            _arrow(force, canvas, (x + 0.25 * i, bottom), (0.0, -1.0))
    return bottom


def _block(mass: Element, canvas: _Canvas, x: float, top: float) -> None:
    w, h = BLOCK
    canvas.symbols.append(PlacedSymbol(
        mass.name, symbol_for(mass.kind.domain, mass.kind.letter), (mass.a,),
        ((x, top), (x, top - h)), _label(mass, canvas.netlist), (x + w / 2 + 0.12, top - h / 2),
        box=(x - w / 2, top - h, x + w / 2, top)))


def _arrow(force: Element, canvas: _Canvas, start: Point, direction: Point) -> None:
    """A force arrow at ``start`` (on its node), pointing along ``direction`` if the
    source pushes its node that way (``F1 node 0``), else at the node (``F1 0 node``)."""
    node, away = (force.b, False) if force.a == FRAME else (force.a, True)
    far = (start[0] + ARROW * direction[0], start[1] + ARROW * direction[1])
    shaft = (start, far) if away else (far, start)
    label_at = (max(start[0], far[0]) + 0.12, (start[1] + far[1]) / 2 - 0.1)
    canvas.symbols.append(PlacedSymbol(
        force.name, symbol_for(force.kind.domain, force.kind.letter), (node,), (start,),
        _label(force, canvas.netlist), label_at, shaft=shaft))


def _terminal_end(node: str, canvas: _Canvas, x: float, y: float, *, on_bus: bool) -> None:
    """The bottom terminal: its masses and loads below it (a bare bus bar needs nothing)."""
    if on_bus and node not in canvas.masses and node not in canvas.arrows:
        return
    _joint(node, canvas, x, y, arrows="below")


def _frame_mark(canvas: _Canvas, domain: Domain, top: str | None) -> tuple[Point, Point] | None:
    """Where the frame hatch or ground symbol goes; adds a tap wire when it needs one."""
    segs = canvas.wires.get(FRAME)
    if not segs:
        return None
    flat = [s for s in segs if s[0][1] == s[1][1] and s[0][0] != s[1][0]]
    if domain is Domain.MECHANICAL and top == FRAME and flat:
        (x0, y), (x1, _) = max(flat, key=lambda s: (s[0][1], abs(s[1][0] - s[0][0])))
        return (min(x0, x1), y), (max(x0, x1), y)
    if flat:
        (x0, y), (x1, _) = min(flat, key=lambda s: s[0][1])
        start = (max(x0, x1), y)
    else:
        start = min((p for s in segs for p in s), key=lambda p: (p[1], -p[0]))
    end = (start[0] + 0.7, start[1])
    canvas.wire(FRAME, start, end)
    return end, end


# -- labels -------------------------------------------------------------------


def _label(e: Element, netlist: Netlist) -> str:
    if e.role is Role.SMOOTH:  # the law as written (docs/nonlinear.md, smooth kinds)
        from ve_circuits.netlist.smooth import describe

        return f"{e.name} {e.kind.noun}\n{describe(e, lines=True)}"
    if e.kind in _SIDE.values():  # one side of a plunger (the link carries its area)
        return (f"{e.name} mechanical side\nF = A·Δp" if e.kind.domain is Domain.MECHANICAL
                else f"{e.name} hydraulic side\nQ = A·v")
    if e.role in (Role.FRICTION, Role.STOP):  # their options, as written (docs/nonlinear.md)
        shown = [f"{float(x):.4g}" if x.is_number else x
                 for x in (sp.sympify(x) for x in (e.value, *e.source.args))]
        if e.source.normal is not None:  # pressed by another element's force
            name, sign = e.source.normal
            extra = f" c={shown[1]} N·s/m" if shown[1] != "0" else ""
            return f"{e.name} friction\nmu={shown[0]} N={'-' if sign < 0 else ''}f({name}){extra}"
        a, b, *rest = shown
        extra = f" c={rest[0]} N·s/m" if rest[0] != "0" else ""
        if e.role is Role.FRICTION:
            return f"{e.name} friction\nFs={a} N Fk={b} N{extra}"
        extra = (f" d={rest[0]} N·s/m" if rest[0] != "0" else "") + \
            (" two-sided" if rest[1] == "2" else "")
        return f"{e.name} stop k={a} N/m\ngap={b} m{extra}"
    if e.role is Role.SWITCH:
        popen, goff = (sp.sympify(x) for x in e.source.args)

        def shown(x: sp.Expr) -> str:
            return f"{float(x):.4g}" if x.is_number else str(x)

        parts = [f"Ron={shown(e.value)}" if e.value != 0 else "ideal"]
        parts += [f"Popen={shown(popen)} Pa"] if popen != 0 else []
        parts += [f"Roff={shown(1 / goff)}"] if goff != 0 else []
        return f"{e.name} check valve\n{' '.join(parts)}"
    value = sp.sympify(e.value)
    shown = str(value)
    number = value.subs(netlist.defaults)
    unit = e.kind.unit.replace("*", "·")
    if e.source is not None and e.source.kind != "DC":
        return f"{e.name}\n{e.source.kind}(...) [{unit}]"
    if number.is_number and not value.is_number:
        return f"{e.name}\n{shown} = {float(number):.4g} {unit}"
    if value.is_number:
        return f"{e.name}\n{float(value):.4g} {unit}"
    return f"{e.name}\n{shown} [{unit}]"


# -- the two arrangements ------------------------------------------------------


def _is_edge(e: Element) -> bool:
    if e.kind.domain is Domain.MECHANICAL and e.kind.grounded:  # a mass: a block at its node
        return False
    return not (e.kind.domain is Domain.MECHANICAL and e.role is Role.T_SOURCE
                and FRAME in (e.a, e.b))


def _terminals(netlist: Netlist, edges: list[Element],
               arrows: dict[str, list[Element]],
               masses: dict[str, list[Element]]) -> tuple[str, str, Element | None]:
    sources = [e for e in edges if e.kind.is_source]
    if sources:
        src = sources[0]
        a, b = src.a, src.b
        if a == FRAME and netlist.domain is Domain.ELECTRICAL:
            a, b = b, a
        if b == FRAME and netlist.domain is Domain.MECHANICAL:
            a, b = b, a
        return a, b, src
    if arrows:
        return FRAME, next(iter(arrows)), None
    if masses:
        return FRAME, next(iter(masses)), None
    far = _depths(netlist, edges)
    return FRAME, max(far, key=lambda n: far[n]) if far else FRAME, None


def _depths(netlist: Netlist, edges: list[Element]) -> dict[str, int]:
    adj: dict[str, set[str]] = defaultdict(set)
    for e in edges:
        adj[e.a].add(e.b)
        adj[e.b].add(e.a)
    depth = {FRAME: 0}
    queue = deque([FRAME])
    while queue:
        n = queue.popleft()
        for m in sorted(adj[n]):
            if m not in depth:
                depth[m] = depth[n] + 1
                queue.append(m)
    last = max(depth.values()) + 1
    for n in netlist.nodes:
        depth.setdefault(n, last)
    return depth


def _series_parallel(netlist: Netlist, canvas: _Canvas, edges: list[Element]) -> bool:
    top, bottom, source = _terminals(netlist, edges, canvas.arrows, canvas.masses)
    rest = [e for e in edges if e is not source]
    block = _reduce([(e.a, e.b, _Leaf(e, e.a)) for e in rest], top, bottom) if rest else None
    if block is None and rest:
        return False
    if source is not None:
        leaf = _Leaf(source, top)
        block = leaf if block is None else _Parallel((leaf, *(
            block.branches if isinstance(block, _Parallel) else (block,))))
    if block is None or top == bottom:
        return False
    placed_nodes = {top, bottom, *_joints_of(block)}
    if set(netlist.nodes) - placed_nodes:
        return False  # a node off the series-parallel structure
    _, height = _size(block, canvas)
    canvas.wire(top, (-0.6, 0.0), (0.6, 0.0))
    _place(block, canvas, 0.0, 0.0, top, bottom)
    for i, force in enumerate(canvas.arrows.get(top, [])):
        _arrow(force, canvas, (0.6 + 0.2 * i, 0.0), (0.0, 1.0))
    _terminal_end(bottom, canvas, 0.0, -height, on_bus=isinstance(block, _Parallel))
    canvas.top = top
    return True


def _joints_of(block) -> set[str]:
    if isinstance(block, _Leaf):
        return set()
    if isinstance(block, _Series):
        out = set(block.joints)
        for p in block.parts:
            out |= _joints_of(p)
        return out
    out: set[str] = set()
    for b in block.branches:
        out |= _joints_of(b)
    return out


def _grid(netlist: Netlist, canvas: _Canvas, edges: list[Element], *,
          one_per_row: bool = False) -> None:
    """The orthogonal layout (:mod:`.grid`) of ``netlist`` on ``canvas``."""
    from .geometry import text_size
    from .grid import emit, grid_layout

    width: dict[str, float] = {}
    heights: dict[str, float] = {}
    for e in edges:
        w, h = text_size(_label(e, netlist))
        width[e.name], heights[e.name] = max(2.0, 0.75 + w + 0.35), h
    pendants: dict[str, list[Element]] = {}
    for node in sorted(set(canvas.masses) | set(canvas.arrows)):
        masses, loads = canvas.masses.get(node, []), canvas.arrows.get(node, [])
        pendants[node] = [*masses, *loads]
        w = max(text_size(_label(e, netlist))[0] for e in pendants[node])
        width[f"pendant {node}"] = max(2.0, BLOCK[0] / 2 + 0.7 * len(loads) + w + 0.4)
        heights[f"pendant {node}"] = 0.35 + BLOCK[1] * len(masses) + (ARROW + 0.1) * bool(loads)
    wired = {n for e in edges for n in (e.a, e.b)}
    nodes = [n for n in netlist.nodes if n != FRAME or FRAME in wired]  # masses alone: no frame
    root = FRAME if FRAME in nodes else next((n for n in nodes if n in wired), nodes[0])
    grid = grid_layout(nodes, edges, pendants, root, width=width, heights=heights,
                       one_per_row=one_per_row)
    sign = -1.0 if netlist.domain is Domain.MECHANICAL else 1.0
    bars = emit(grid, canvas, sign=sign, block_h=BLOCK[1])
    canvas.top = root
    canvas.reference_bar = bars.get(FRAME)


def _grid_mark(canvas: _Canvas, domain: Domain) -> tuple[tuple[Point, Point] | None, str, int]:
    """The reference's mark in the orthogonal layout: the frame hatched above its bar,
    or a ground (reservoir) under the middle of the ground bar on a tap wire."""
    bar = canvas.reference_bar
    if bar is None:
        return None, "", 1
    x0, x1 = bar
    xc = (x0 + x1) / 2
    if domain is Domain.MECHANICAL:
        if x1 - x0 < 1.2:
            x0, x1 = xc - 0.6, xc + 0.6
            canvas.wire(FRAME, (x0, 0.0), (x1, 0.0))
        return ((x0, 0.0), (x1, 0.0)), "hatch", 1
    canvas.wire(FRAME, (xc, 0.0), (xc, -0.35))
    kind = "reservoir" if domain is Domain.HYDRAULIC else "ground"
    return ((xc, -0.35), (xc, -0.35)), kind, 1


_SIDE = {Domain.MECHANICAL: ElementKind("HA", Domain.MECHANICAL, "plunger (mechanical side)",
                                        Role.GYRATOR, "area A", "m^2"),
         Domain.HYDRAULIC: ElementKind("HA", Domain.HYDRAULIC, "plunger (hydraulic side)",
                                       Role.GYRATOR, "area A", "m^2")}


def _with_plungers(netlist: Netlist) -> Drawing:
    """A mechanical part and a hydraulic part side by side, each plunger a symbol in both
    (its mechanical pair a piston rod, its hydraulic pair a cylinder) joined by a link."""
    from .geometry import symbol_box, text_size

    parts: dict[Domain, list[Element]] = {Domain.MECHANICAL: [], Domain.HYDRAULIC: []}
    for e in netlist.elements:
        if e.role is Role.GYRATOR:
            for dom, pair in ((Domain.MECHANICAL, e.nodes[:2]), (Domain.HYDRAULIC, e.nodes[2:])):
                parts[dom].append(replace(e, kind=_SIDE[dom], nodes=tuple(pair)))
        else:
            parts[e.kind.domain].append(e)
    mech = _layout(replace(netlist, elements=tuple(parts[Domain.MECHANICAL])))
    hyd = _layout(replace(netlist, elements=tuple(parts[Domain.HYDRAULIC]),
                          domain=Domain.HYDRAULIC))
    _, x1, _, y1 = mech.extent
    hx0, _, _, hy1 = hyd.extent
    dx, dy = x1 - hx0 + 1.5, y1 - hy1

    shifted = _shifted(hyd, dx, dy)
    hsyms, hnodes = shifted.symbols, shifted.nodes
    symbols, links = [], []
    by_name = {s.element: s for s in hsyms if s.symbol.letter == "HA"}
    for s in mech.symbols:
        if s.symbol.letter == "HA":
            area = _label(netlist.element(s.element), netlist).split("\n", 1)[1]
            links.append((s.element, _middle(s), _middle(by_name[s.element]),
                          f"plunger {s.element}, area {area}"))
        symbols.append(s)
    symbols += [by_name.get(s.element, s) if s.symbol.letter == "HA" else s for s in hsyms]
    top = max(y1, hy1 + dy) + 0.6
    beside = max(x1, max(p[0] for n in mech.nodes for seg in n.segments for p in seg) + 0.5)
    routes = []
    for k, (name, a, b, text) in enumerate(links):  # out of the mechanical part to its right,
        level = top + 0.45 * k                # over the top, down beside the other side
        side = by_name[name]
        xh = symbol_box(side)[2] + text_size(side.label)[0] + 0.35  # right of its label
        xm = beside + 0.3 * k
        routes.append(((a, (xm, a[1]), (xm, level), (xh, level), (xh, b[1]), b), text))
    notes = (*mech.notes, *hyd.notes, "node 0 is the frame (left) and the reservoir at zero "
             "pressure (right); a plunger's two sides are joined by a dashed link")
    drawing = Drawing(netlist.title, netlist.domain, f"{mech.arrangement} + {hyd.arrangement}",
                      tuple(symbols), (*mech.nodes, *hnodes), notes, tuple(routes))
    return _relabelled(drawing)


def _relabelled(drawing: Drawing) -> Drawing:
    """Labels placed again on the whole drawing (after its parts were put together)."""
    from .geometry import place_labels

    drawing, unplaced = place_labels(drawing)
    return _unname(drawing, [u for u in unplaced if u.startswith("node ")])


def _middle(s: PlacedSymbol) -> Point:
    (xa, ya), (xb, yb) = s.ends
    return ((xa + xb) / 2, (ya + yb) / 2)


def layout(netlist: Netlist) -> Drawing:
    """The schematic of ``netlist`` as a :class:`Drawing` record (see the module notes).

    A netlist with plungers is drawn in two parts, mechanical and hydraulic, each
    plunger a symbol in both joined by a dashed link (``Drawing.links``).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 2\\nF1 top 0 1\\nHA1 top 0 h 0 0.01\\nHR1 h 0 1e9")
    >>> [s.label.splitlines()[0] for s in layout(net).symbols if s.element == "HA1"]
    ['HA1 mechanical side', 'HA1 hydraulic side']
    """
    from ve_circuits.budget import check_count

    # placing and routing grow faster than the element count: refused before any of it
    check_count("draw_symbols", len(netlist.elements), detail="draw")
    if any(e.role is Role.GYRATOR for e in netlist.elements):
        return _with_plungers(netlist)
    return _layout(netlist)


def _split(netlist: Netlist):
    masses: dict[str, list[Element]] = defaultdict(list)
    arrows: dict[str, list[Element]] = defaultdict(list)
    edges = []
    for e in netlist.elements:
        if e.kind.domain is Domain.MECHANICAL and e.kind.grounded:
            masses[e.a].append(e)
        elif not _is_edge(e):
            arrows[e.b if e.a == FRAME else e.a].append(e)
        else:
            edges.append(e)
    return dict(masses), dict(arrows), edges


def _parts(netlist: Netlist) -> list[Netlist]:
    """The parts of ``netlist`` that meet only at the reference node, in file order."""
    parent: dict[str, str] = {}

    def find(n: str) -> str:
        while parent.setdefault(n, n) != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for e in netlist.elements:
        ends = [n for n in e.nodes[:2] if n != FRAME]
        for n in ends[1:]:
            parent[find(n)] = find(ends[0])
    groups: dict[str, list[Element]] = {}
    for e in netlist.elements:
        ends = [n for n in e.nodes[:2] if n != FRAME]
        key = find(ends[0]) if ends else next(iter(groups), "")
        groups.setdefault(key, []).append(e)
    return [replace(netlist, elements=tuple(els)) for els in groups.values()]


def _layout(netlist: Netlist) -> Drawing:
    parts = _parts(netlist)
    if len(parts) == 1:
        return _one_part(netlist)
    drawn = [_one_part(part) for part in parts]
    symbols, nodes, x = [], [], 0.0
    for i, d in enumerate(drawn):
        x0, x1, _, _ = d.extent
        dx = 0.0 if i == 0 else x - x0
        moved = _shifted(d, dx, 0.0)
        symbols += moved.symbols
        nodes += moved.nodes
        x = x1 + dx + 1.5
    kinds = ", ".join(d.arrangement for d in drawn)
    notes = tuple(dict.fromkeys(n for d in drawn for n in d.notes))
    notes += (f"{len(drawn)} parts that meet only at node 0, side by side",)
    return Drawing(netlist.title, netlist.domain, f"{len(drawn)} parts ({kinds})",
                   tuple(symbols), tuple(nodes), notes)


def _shifted(d: Drawing, dx: float, dy: float) -> Drawing:
    def moved(p: Point) -> Point:
        return (p[0] + dx, p[1] + dy)

    symbols = [replace(s, ends=tuple(moved(p) for p in s.ends), label_at=moved(s.label_at),
                       box=None if s.box is None else (*moved(s.box[:2]), *moved(s.box[2:])),
                       shaft=None if s.shaft is None else (moved(s.shaft[0]), moved(s.shaft[1])))
               for s in d.symbols]
    nodes = [replace(n, segments=tuple((moved(a), moved(b)) for a, b in n.segments),
                     label_at=moved(n.label_at),
                     mark=None if n.mark is None else (moved(n.mark[0]), moved(n.mark[1])))
             for n in d.nodes]
    links = tuple((tuple(moved(p) for p in pts), text) for pts, text in d.links)
    return replace(d, symbols=tuple(symbols), nodes=tuple(nodes), links=links)


def _attempt(netlist: Netlist, how: str) -> Drawing | None:
    masses, arrows, edges = _split(netlist)
    canvas = _Canvas(netlist, masses, arrows)
    if how == "series-parallel":
        if not _series_parallel(netlist, canvas, edges):
            return None
        mark = _frame_mark(canvas, netlist.domain, canvas.top)
        kind, side = "hatch", 1 if canvas.top == FRAME else -1
        if netlist.domain is not Domain.MECHANICAL:
            kind = "reservoir" if netlist.domain is Domain.HYDRAULIC else "ground"
    else:
        _grid(netlist, canvas, edges, one_per_row=how != "orthogonal")
        mark, kind, side = _grid_mark(canvas, netlist.domain)
    nodes = []
    for name in netlist.nodes:
        segs = tuple(canvas.wires.get(name, ()))
        if segs:
            frame = name == FRAME
            nodes.append(PlacedNode(name, segs, segs[0][0], frame, mark if frame else None,
                                    kind if frame else "", side))
    notes = ()
    if netlist.domain is Domain.MECHANICAL:
        notes = ("positive displacement points away from the frame (down the page)",)
    return Drawing(netlist.title, netlist.domain, how, tuple(canvas.symbols), tuple(nodes),
                   notes)


def _unname(drawing: Drawing, unplaced: list[str]) -> Drawing:
    """Leave out the names of nodes that found no clear place, and say so."""
    if not unplaced:
        return drawing
    names = {u.split(" ", 1)[1] for u in unplaced}
    nodes = tuple(replace(n, named=False) if n.name in names else n for n in drawing.nodes)
    note = f"no clear place for the name of node(s) {', '.join(sorted(names))}: left out"
    return replace(drawing, nodes=nodes, notes=(*drawing.notes, note))


def _one_part(netlist: Netlist) -> Drawing:
    """The first arrangement whose labels all find a clear place and nothing collides:
    series-parallel (mechanical), orthogonal, orthogonal with one node per row."""
    from .geometry import place_labels, problems

    ways = ["orthogonal", "one node per row"]
    if netlist.domain is Domain.MECHANICAL:
        ways.insert(0, "series-parallel")
    best = None
    for how in ways:
        drawing = _attempt(netlist, how)
        if drawing is None:
            continue
        drawing, unplaced = place_labels(drawing)
        drawing = _unname(drawing, [u for u in unplaced if u.startswith("node ")])
        found = problems(drawing)
        if not found:
            return drawing
        if best is None or len(found) < len(best[1]):
            best = (drawing, found)
    drawing, found = best
    return replace(drawing, notes=(*drawing.notes, f"{len(found)} overlaps left: "
                                   + "; ".join(found[:3])))
