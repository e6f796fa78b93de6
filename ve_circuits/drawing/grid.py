"""An orthogonal layout for any network: nodes as bus bars in rows, elements as
vertical or horizontal symbols between them.

Rows are the distance from the reference node (the frame, or the ground of a
circuit) in the graph of two-terminal elements, adjusted so that the elements
between nodes of one row form chains: a node between two nodes of one row
(a series joint) moves into their row, and of a triangle in one row the node
with most elements towards the reference moves up a row (so a bridge comes out
as two arms and a rung, a ladder as a rail over the ground).  An element
between rows further apart runs straight through the rows between.  Each node
is a horizontal bar spanning the columns of its elements; an element between
two rows is a vertical symbol in the gap between them (with a jog in its wire
where the two bars' columns differ); elements between neighbours in one row
are horizontal symbols on the row (parallel ones stacked on tracks beside it).
Masses and loads (mechanical) hang from their node's bar away from the frame.
The rows go down the page from the frame (mechanical) or up from the ground
(circuits), and the reference bar carries its mark.

The result is what :func:`~ve_circuits.drawing.layout.layout` assembles into a
:class:`~ve_circuits.drawing.layout.Drawing`: wires per node and placed symbols.
"""

from __future__ import annotations

import itertools
from collections import defaultdict, deque
from dataclasses import dataclass, field

from ve_circuits.netlist.parser import Element

__all__ = ["Grid", "grid_layout", "levels"]

Point = tuple[float, float]
LEAF = 1.3  # drawn length of a symbol
TRACK = 0.95  # between stacked parallel horizontal symbols
JOG = 0.22  # between jogs in one gap
MIN_COL = 2.0  # least distance between two columns
THROUGH = "\x00"  # names of pass-through points start so (no netlist node does)


@dataclass
class _Piece:
    """The part of an element in one gap: from ``lo`` (row g) to ``hi`` (row g+1)."""

    element: Element
    lo: str
    hi: str
    symbol: bool  # the element's symbol is drawn in this piece
    real_lo: str = ""  # the element's node in the lower row
    real_hi: str = ""  # ... and in the upper row
    x_lo: float = 0.0
    x_hi: float = 0.0
    jog: int = -1
    want: float | None = None  # where the upper end was on the last pass


@dataclass
class Grid:
    """The orthogonal layout in depth coordinates (``t`` away from the reference)."""

    row: dict[str, int]  # node (or pass-through point) -> row
    order: list[list[str]]  # nodes of each row, left to right
    pieces: list[_Piece]
    flats: dict[tuple[str, str], list[Element]]  # (left, right) neighbours -> elements
    pendants: dict[str, list[Element]]  # node -> masses then loads hanging from it
    x: dict[str, tuple[float, float]] = field(default_factory=dict)  # node bar (x0, x1)
    pendant_x: dict[str, float] = field(default_factory=dict)
    t: list[float] = field(default_factory=list)  # depth of each row
    gap: list[tuple[float, float, float]] = field(default_factory=list)  # tracks, jogs, band
    by_lo: dict[str, list[_Piece]] = field(default_factory=lambda: defaultdict(list))
    by_hi: dict[str, list[_Piece]] = field(default_factory=lambda: defaultdict(list))
    by_gap: dict[int, list[_Piece]] = field(default_factory=lambda: defaultdict(list))

    def index(self) -> None:
        for p in self.pieces:
            self.by_lo[p.lo].append(p)
            self.by_hi[p.hi].append(p)
            self.by_gap[self.row[p.lo]].append(p)


def _adjacency(edges: list[Element]) -> dict[str, set[str]]:
    adj: dict[str, set[str]] = defaultdict(set)
    for e in edges:
        if e.a != e.b:
            adj[e.a].add(e.b)
            adj[e.b].add(e.a)
    return adj


def _bfs(adj: dict[str, set[str]], root: str, nodes: list[str]) -> dict[str, int]:
    depth = {root: 0}
    queue = deque([root])
    while queue:
        n = queue.popleft()
        for m in sorted(adj[n]):
            if m not in depth:
                depth[m] = depth[n] + 1
                queue.append(m)
    for n in nodes:  # a node with no element to the rest (a lone mass): row 1
        depth.setdefault(n, 1)
    return depth


def _linear_forest(level: list[str], adj: dict[str, set[str]], depth: dict[str, int]) -> bool:
    members = set(level)
    degree = {n: sum(depth[m] == depth[n] for m in adj[n]) for n in level}
    if any(d > 2 for d in degree.values()):
        return False
    links = sum(degree.values()) // 2
    seen: set[str] = set()
    parts = 0
    for n in level:
        if n in seen:
            continue
        parts += 1
        todo = [n]
        seen.add(n)
        while todo:
            u = todo.pop()
            for m in adj[u]:
                if m in members and m not in seen and depth[m] == depth[u]:
                    seen.add(m)
                    todo.append(m)
    return links == len(level) - parts


def _at(depth: dict[str, int], d: int) -> list[str]:
    return [n for n in depth if depth[n] == d]


def levels(nodes: list[str], edges: list[Element], root: str, *,
           one_per_row: bool = False) -> dict[str, int]:
    """The row of every node (see the module notes); the root is row 0.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("K1 a b 1\\nK2 a c 1\\nK3 b 0 1\\nK4 c 0 1\\nK5 b c 1")
    >>> sorted(levels(list(net.nodes), list(net.elements), "0").items())
    [('0', 0), ('a', 2), ('b', 1), ('c', 1)]
    """
    adj = _adjacency(edges)
    depth = _bfs(adj, root, nodes)
    if one_per_row:
        return _one_per_row(depth, root)
    for n in sorted(depth, key=lambda n: -depth[n]):  # series joints into their row
        near = adj[n]
        if n == root or len(near) != 2 or any(depth[m] != depth[n] - 1 for m in near):
            continue
        if depth[n] - 1 == 0:
            continue
        depth[n] -= 1
        if not _linear_forest(_at(depth, depth[n]), adj, depth):
            depth[n] += 1
    toward = dict.fromkeys(depth, 0)
    for e in edges:
        for n, m in ((e.a, e.b), (e.b, e.a)):
            toward[n] += depth[m] < depth[n]
    for _ in range(4 * len(depth) + 10):  # of a row that is not chains, lift a node
        rows: dict[int, list[str]] = defaultdict(list)
        for n in depth:
            rows[depth[n]].append(n)
        bad = next((d for d in sorted(rows) if d and not _linear_forest(rows[d], adj, depth)),
                   None)
        if bad is None:
            return depth
        row = rows[bad]
        same = {n: sum(depth[m] == bad for m in adj[n]) for n in row}
        pick = max(row, key=lambda n: (same[n] > 0, same[n] > 2, toward[n], same[n], n))
        depth[pick] += 1
    return _one_per_row(depth, root)


def _one_per_row(depth: dict[str, int], root: str) -> dict[str, int]:
    """Every node a row of its own, in the order of distance from the root."""
    order = sorted((n for n in depth if n != root), key=lambda n: (depth[n], n))
    return {n: i for i, n in enumerate([root, *order])}


def _pieces(edges: list[Element], row: dict[str, int]) -> tuple[list[_Piece], list[Element]]:
    """Each element between rows as pieces gap by gap (pass-through points between);
    the elements within one row apart."""
    pieces, flat = [], []
    for e in edges:
        if e.a == e.b:
            continue
        lo, hi = (e.a, e.b) if row[e.a] <= row[e.b] else (e.b, e.a)
        if row[lo] == row[hi]:
            flat.append(e)
            continue
        chain = [lo] + [f"{THROUGH}{e.name}@{r}" for r in range(row[lo] + 1, row[hi])] + [hi]
        for i, (u, v) in enumerate(itertools.pairwise(chain)):
            row.setdefault(v, row[u] + 1)
            pieces.append(_Piece(e, u, v, symbol=i == 0, real_lo=lo, real_hi=hi))
    return pieces, flat


def _chains(members: list[str], flat: list[Element], row: dict[str, int]) -> list[list[str]]:
    """The nodes of one row as chains of elements within the row (paths), others alone."""
    adj: dict[str, set[str]] = defaultdict(set)
    for e in flat:
        if e.a in members and e.b in members:
            adj[e.a].add(e.b)
            adj[e.b].add(e.a)
    seen: set[str] = set()
    out = []
    rank = {n: i for i, n in enumerate(members)}
    starts = sorted(members, key=lambda n: (len(adj[n]) != 1, rank[n]))  # from path ends
    for n in starts:
        if n in seen:
            continue
        path, cur = [n], n
        seen.add(n)
        while True:
            nxt = next((m for m in sorted(adj[cur]) if m not in seen), None)
            if nxt is None:
                break
            path.append(nxt)
            seen.add(nxt)
            cur = nxt
        out.append(path)
    return sorted(out, key=lambda path: min(rank[n] for n in path))


def _sweep(blocks: list[list[str]], pos: dict[str, float],
           near: dict[str, list[str]]) -> list[list[str]]:
    """Order a row's blocks by the mean position of their neighbours in the row swept from."""
    def key(block: list[str], i: int) -> float:
        xs = [pos[m] for n in block for m in near.get(n, ()) if m in pos]
        return sum(xs) / len(xs) if xs else float(i)

    keyed = []
    for i, block in enumerate(blocks):
        first, last = block[0], block[-1]
        if len(block) > 1 and key([first], 0) > key([last], 0):
            block = block[::-1]
        keyed.append((key(block, i), i, block))
    return [b for _, _, b in sorted(keyed)]


def _order(row: dict[str, int], pieces: list[_Piece], flat: list[Element]) -> list[list[str]]:
    """Left to right in each row: sources first (a circuit reads from its source), then
    by the mean place of the neighbours, swept up, down and up again."""
    sourced = {p.lo for p in pieces if p.element.kind.is_source}
    sourced |= {p.hi for p in pieces if p.element.kind.is_source}
    sourced |= {n for e in flat if e.kind.is_source for n in (e.a, e.b)}
    rows: dict[int, list[str]] = defaultdict(list)
    for n in sorted(row, key=lambda n: (n not in sourced, n.lstrip(THROUGH))):
        rows[row[n]].append(n)
    top = max(rows)
    blocks = {r: _chains(rows[r], flat, row) for r in range(top + 1)}
    down: dict[str, list[str]] = defaultdict(list)
    up: dict[str, list[str]] = defaultdict(list)
    for p in pieces:
        down[p.hi].append(p.lo)
        up[p.lo].append(p.hi)

    def positions(r: int) -> dict[str, float]:
        flat_row = [n for b in blocks[r] for n in b]
        return {n: float(i) for i, n in enumerate(flat_row)}

    for r in range(1, top + 1):
        blocks[r] = _sweep(blocks[r], positions(r - 1), down)
    for r in range(top - 1, 0, -1):
        blocks[r] = _sweep(blocks[r], positions(r + 1), up)
    for r in range(1, top + 1):
        blocks[r] = _sweep(blocks[r], positions(r - 1), down)
    return [[n for b in blocks[r] for n in b] for r in range(top + 1)]


def _bump(x: float, taken: list[tuple[float, float]], keys: list[float], own: float) -> float:
    """``x`` moved right until it is clear of every ``(x, clearance)`` in ``taken``
    (sorted, ``keys`` their x; clearances at most 1.0) but ``own``."""
    from bisect import bisect_left

    for _ in range(len(taken) + 1):
        lo = bisect_left(keys, x - 1.0)
        near = [(f, c) for f, c in taken[lo:lo + 64] if f <= x + 1.0 and f != own]
        hit = [f + c for f, c in near if abs(x - f) < c]
        if not hit:
            return x
        x = max(hit)  # just clear of the furthest it touches
    return x


def _place_row(grid: Grid, r: int, width: dict[str, float], span: dict[tuple, float]) -> None:
    """x of the ports of row ``r``'s nodes (rows below already placed)."""
    pos_up = {n: i for i, n in enumerate(grid.order[r + 1])} if r + 1 < len(grid.order) else {}
    below_taken = [(p.x_lo, 0.3) for p in grid.by_gap.get(r - 1, ())]
    below_taken += [(grid.pendant_x[n], 1.0) for n in grid.order[r - 1]
                    if n in grid.pendant_x] if r else []  # a mass block is wide
    below_taken.sort()
    keys = [f for f, _ in below_taken]
    prev, reach = None, None
    for n in grid.order[r]:
        start = reach if reach is not None else None
        if prev is not None and (prev, n) in grid.flats:
            start = max(reach, grid.x[prev][1] + 0.6 + span[(prev, n)])
        below = sorted(grid.by_hi.get(n, ()), key=lambda p: (p.x_lo, p.element.name))

        above = sorted(grid.by_lo.get(n, ()),
                       key=lambda p: (pos_up.get(p.hi, 0), p.element.name))
        cursor, xs, reaches = start, [], []
        for p in below:
            x = p.x_lo if cursor is None else max(p.x_lo, cursor)
            x = _bump(x, below_taken, keys, p.x_lo)
            p.x_hi = x
            cursor = x + (width[p.element.name] if p.symbol else 0.8)
            xs.append(x)
            reaches.append(cursor)
        first = xs[0] if xs else (start if start is not None else 0.0)
        cursor = first
        for p in above:
            p.x_lo = cursor if p.want is None else max(cursor, p.want)
            cursor = p.x_lo
            xs.append(cursor)
            cursor += width[p.element.name] if p.symbol else 0.8
            reaches.append(cursor)
        if grid.pendants.get(n):
            px = (min(xs) + max(xs)) / 2 if xs and not above else cursor
            grid.pendant_x[n] = px
            xs.append(px)
            reaches.append(px + width[f"pendant {n}"])
        xs = xs or [first]
        grid.x[n] = (min(xs), max(xs))
        reach = max([*reaches, max(xs) + 0.8])
        prev = n


def _gaps(grid: Grid, heights: dict[str, float]) -> None:
    """Depth of every row: tracks, jogs and the symbol band of each gap."""
    top = len(grid.order) - 1
    t = [0.0]
    stacked: dict[int, list[int]] = defaultdict(list)
    for (u, _), v in grid.flats.items():
        stacked[grid.row[u]].append(len(v) - 1)
    for g in range(top + 1):
        stacks = stacked.get(g, [])
        tracks = (max(stacks) * TRACK + 0.35) if stacks and max(stacks) else 0.0
        inside = grid.by_gap.get(g, [])
        jogged = sorted((p for p in inside if abs(p.x_lo - p.x_hi) > 1e-9),
                        key=lambda p: (p.x_lo, p.x_hi))
        for j, p in enumerate(jogged):
            p.jog = j
        jogs = 0.3 + JOG * len(jogged) if jogged else 0.0
        band = [LEAF + 0.8 if p.symbol else 0.6 for p in inside]
        band += [heights[p.element.name] + 0.5 for p in inside if p.symbol]
        band += [heights[f"pendant {n}"] + 0.5 for n in grid.order[g] if grid.pendants.get(n)]
        least = 1.0 if g < top else 0.0  # rows apart even with nothing between them
        grid.gap.append((tracks, jogs, max(band, default=least)))
        t.append(t[-1] + tracks + jogs + max(band, default=least))
    grid.t = t[:top + 1]


def grid_layout(nodes: list[str], edges: list[Element], pendants: dict[str, list[Element]],
                root: str, *, width: dict[str, float], heights: dict[str, float],
                one_per_row: bool = False) -> Grid:
    """Rows, order and coordinates of the orthogonal layout (see the module notes).

    ``width`` and ``heights`` give each element's column width and label height
    (and ``"pendant NODE"`` those of a node's hanging masses and loads); a
    horizontal group's span is its widest label.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain electrical\\nV1 1 0 1\\nR1 1 2 1\\nC1 2 0 1")
    >>> size = {e.name: 2.0 for e in net.elements}
    >>> g = grid_layout(list(net.nodes), list(net.elements), {}, "0", width=size,
    ...                 heights=size)
    >>> g.order, list(g.flats)  # a rail 1-2 over the ground, R1 along it
    ([['0'], ['1', '2']], [('1', '2')])
    """
    row = levels(nodes, edges, root, one_per_row=one_per_row)
    pieces, flat = _pieces(edges, row)
    order = _order(row, pieces, flat)
    flats: dict[tuple[str, str], list[Element]] = {}
    for members in order:
        for u, v in itertools.pairwise(members):
            group = sorted((e for e in flat if {e.a, e.b} == {u, v}), key=lambda e: e.name)
            if group:
                flats[(u, v)] = group
    grid = Grid(row, order, pieces, flats, {n: v for n, v in pendants.items() if v})
    grid.index()
    span = {k: max(LEAF + 0.5, *(width[e.name] - 0.5 for e in v)) for k, v in flats.items()}
    best = None
    for _ in range(4):  # again with each element's lower end under its upper end
        grid.x.clear()
        grid.pendant_x.clear()
        for r in range(len(order)):
            _place_row(grid, r, width, span)
        jogs = sum(abs(p.x_hi - p.x_lo) > 1e-9 for p in pieces)
        cost = max((x1 for _, x1 in grid.x.values()), default=0.0) + 2.0 * jogs
        if best is None or cost < best[0]:  # keep the pass that draws narrowest, straightest
            best = (cost, [(p.x_lo, p.x_hi) for p in pieces], dict(grid.x),
                    dict(grid.pendant_x))
        if all(p.want == p.x_hi for p in pieces):
            break
        for p in pieces:
            p.want = p.x_hi
    _, xs, grid.x, grid.pendant_x = best
    for p, (lo, hi) in zip(pieces, xs, strict=True):
        p.x_lo, p.x_hi = lo, hi
    _gaps(grid, heights)
    return grid


def _emit_piece(grid: Grid, p: _Piece, canvas, sign: float) -> None:
    g = grid.row[p.lo]
    t0 = grid.t[g]
    tracks, jogs, band = grid.gap[g]
    t1 = t0 + tracks + jogs + band

    def pt(x: float, t: float) -> Point:
        return (x, sign * t)

    first = p.real_lo if p.symbol else p.real_hi
    path = [pt(p.x_lo, t0)]
    if p.jog >= 0:
        tj = t0 + tracks + 0.3 + JOG * p.jog
        path += [pt(p.x_lo, tj), pt(p.x_hi, tj)]
    if not p.symbol:
        path.append(pt(p.x_hi, t1))
        for a, b in itertools.pairwise(path):
            canvas.wire(first, a, b)
        return
    mid = t0 + tracks + jogs + band / 2
    s_lo, s_hi = pt(p.x_hi, mid - LEAF / 2), pt(p.x_hi, mid + LEAF / 2)
    path.append(s_lo)
    for a, b in itertools.pairwise(path):
        canvas.wire(first, a, b)
    canvas.wire(p.real_hi, s_hi, pt(p.x_hi, t1))
    e = p.element
    canvas.two(e, *((s_lo, s_hi) if e.a == p.real_lo else (s_hi, s_lo)))


def _emit_flats(grid: Grid, canvas, sign: float, bars: dict[str, list[float]]) -> None:
    for (u, v), group in grid.flats.items():
        t = grid.t[grid.row[u]]
        x_l, x_r = grid.x[u][1] + 0.3, grid.x[v][0] - 0.3
        bars[u][1] = max(bars[u][1], x_l)
        bars[v][0] = min(bars[v][0], x_r)
        cx = (x_l + x_r) / 2
        for k, e in enumerate(group):
            tk = sign * (t + k * TRACK)
            if k:
                canvas.wire(u, (x_l, sign * t), (x_l, tk))
                canvas.wire(v, (x_r, tk), (x_r, sign * t))
            pl, pr = (cx - LEAF / 2, tk), (cx + LEAF / 2, tk)
            canvas.wire(u, (x_l, tk), pl)
            canvas.wire(v, pr, (x_r, tk))
            canvas.two(e, *((pl, pr) if e.a == u else (pr, pl)))


def _emit_pendants(grid: Grid, canvas, sign: float, block_h: float) -> None:
    for n, hanging in grid.pendants.items():
        g = grid.row[n]
        tracks, jogs, _ = grid.gap[g]
        x, t0 = grid.pendant_x[n], grid.t[g]
        t = t0 + tracks + jogs + 0.25
        masses = [e for e in hanging if e.kind.grounded]
        loads = [e for e in hanging if not e.kind.grounded]
        canvas.wire(n, (x, sign * t0), (x, sign * (t + block_h * len(masses))))
        for i, m in enumerate(masses):
            canvas.mass(m, x, sign * (t + i * block_h))
        t += block_h * len(masses)
        if len(loads) > 1:
            canvas.wire(n, (x, sign * t), (x + 0.7 * (len(loads) - 1), sign * t))
        for i, f in enumerate(loads):
            canvas.load(f, (x + 0.7 * i, sign * t), (0.0, sign))


def emit(grid: Grid, canvas, *, sign: float, block_h: float) -> dict[str, tuple[float, float]]:
    """Draw ``grid`` on ``canvas`` (its ``wire``, ``two``, ``mass`` and ``load``);
    rows at ``y = sign * t``.  Returns each real node's bar ``(x0, x1)``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> class Canvas:
    ...     def __init__(self): self.wires, self.parts = [], []
    ...     def wire(self, node, p, q): self.wires.append(node)
    ...     def two(self, e, pa, pb): self.parts.append(e.name)
    >>> net = parse_netlist(".domain electrical\\nV1 1 0 1\\nR1 1 0 1")
    >>> size = {e.name: 2.0 for e in net.elements}
    >>> g = grid_layout(list(net.nodes), list(net.elements), {}, "0", width=size,
    ...                 heights=size)
    >>> canvas = Canvas()
    >>> sorted(emit(g, canvas, sign=1.0, block_h=0.7)), sorted(canvas.parts)
    (['0', '1'], ['R1', 'V1'])
    """
    bars = {n: list(v) for n, v in grid.x.items()}
    _emit_flats(grid, canvas, sign, bars)
    for p in grid.pieces:
        _emit_piece(grid, p, canvas, sign)
    _emit_pendants(grid, canvas, sign, block_h)
    out = {}
    for n, (x0, x1) in bars.items():
        y = sign * grid.t[grid.row[n]]
        owner = n
        if n.startswith(THROUGH):  # a pass-through point: its wire is the element's
            owner = grid.by_hi[n][0].real_hi
        if x1 > x0 + 1e-9:
            canvas.wire(owner, (x0, y), (x1, y))
        if owner == n:
            out[n] = (x0, x1)
    return out
