"""Numeric state space as ``scipy.sparse`` matrices, for networks of thousands of states.

:func:`~ve_circuits.analysis.statespace.numeric_state_space` returns dense
arrays: ``8 n^2`` bytes for ``A`` (3.2 GB at 20,000 states) although a
network's state matrix has a few entries per row.  :func:`sparse_state_space`
runs the same assembly (the same normal tree, states, order, names and
values) and stores ``A``, ``B``, ``C`` and the input shift as CSR matrices
(``D`` and its derivatives stay dense: outputs x inputs).  Memory and time
follow the number of elements, not ``n^2``.

A grounded-mass network (a mass on every node; springs, dashpots and force
sources; no spring loop and no conserved momentum: a rod-string ladder) skips
the normal-tree algebra: its states are the node velocities (masses in order)
and the spring forces (springs in order), and ``A``, ``B`` and ``C`` come from
the elements' node indices and values as arrays, one COO build each -- the
same states, names and values as the general path (tests/analysis/
test_direct_assembly.py checks them against the dense assembly).

Examples
--------
>>> from ve_circuits.netlist.parser import parse_netlist
>>> net = parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 1")
>>> ss = sparse_state_space(net, outputs=["x(a)"])
>>> ss.states, ss.A.toarray().tolist(), ss.C.toarray().tolist()
(('v(a)', 'f(K1)'), [[0.0, -1.0], [4.0, 0.0]], [[0.0, 0.25]])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ve_circuits._gc import paused_gc
from ve_circuits._lazy import lazy_module
from ve_circuits.analysis.conserved import conservation_candidates, conserved_reduction
from ve_circuits.analysis.statespace import (
    Lin,
    NumericStateSpace,
    assembly_rows,
    default_outputs,
    derivative_name,
    state_label,
    trim_derivatives,
)
from ve_circuits.checks import check_call
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.outputs import Output, parse_output
from ve_circuits.netlist.parser import FRAME, Element, Netlist
from ve_circuits.netlist.plain import value_float
from ve_circuits.netlist.topology import UnionFind

__all__ = ["sparse_state_space"]

sp = lazy_module("sympy")  # only for the text of a refused input derivative
sps = lazy_module("scipy.sparse")


def _csr(lins: list[Lin], kind: str, order: int | None, width: int) -> sps.csr_matrix:
    """Coefficients of the states (``kind="z"``) or of input derivative ``order`` (``"u"``)."""
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    for i, lin in enumerate(lins):
        for key, value in lin.items():
            if key[0] == kind == "z" or (key[0] == kind == "u" and key[2] == order):
                rows.append(i)
                cols.append(key[1])
                vals.append(float(value))
    # duplicates (none are expected: one key per entry) are summed by the conversion
    return sps.csr_matrix((np.array(vals, dtype=float), (np.array(rows, dtype=np.intp),
                                                          np.array(cols, dtype=np.intp))),
                          shape=(len(lins), width))


def _shift(A: sps.csr_matrix, Bk: list[sps.csr_matrix], C: sps.csr_matrix,
           Dk: list[np.ndarray], m: int):
    """Remove input derivatives from the state equation: ``z = w + sum_k P_k u^(k-1)``
    (the sparse counterpart of the dense assembly's shift, same values)."""
    top = len(Bk) - 1
    n = A.shape[0]
    flags: list[list] = [[] for _ in range(n)]
    if not any(Bk[k].nnz for k in range(1, top + 1)):
        return Bk[0], Dk, flags, []
    P: list = [None] * (top + 2)
    P[top + 1] = sps.csr_matrix((n, m))
    for k in range(top, 0, -1):
        P[k] = (Bk[k] + A @ P[k + 1]).tocsr()
    B0 = (Bk[0] + A @ P[1]).tocsr()
    Dk = [Dk[k] + (C @ P[k + 1]).toarray() for k in range(top + 1)] + Dk[top + 1:]
    for k in range(1, top + 1):
        coo = P[k].tocoo()
        for i, j, value in sorted(zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist(),
                                      strict=True)):
            if value != 0:
                flags[i].append((k, j, value))
    for terms in flags:
        terms.sort()
    return B0, Dk, flags, P[1:top + 1]


def _free(A: sps.csr_matrix, B: sps.csr_matrix, shifted: list) -> np.ndarray:
    """The states to keep (as the dense assembly's minimal-realisation step): a shifted
    state whose rows of ``A`` (among the kept states) and ``B`` are zero stays 0."""
    n = A.shape[0]
    keep = np.ones(n, dtype=bool)
    candidates = np.array([bool(f) for f in shifted], dtype=bool)
    if not candidates.any():
        return keep
    absA = abs(A).tocsr()
    b_zero = np.asarray(abs(B).sum(axis=1)).ravel() == 0 if B.shape[1] else np.ones(n, bool)
    while True:
        touched = absA @ keep.astype(float) != 0
        drop = keep & candidates & b_zero & ~touched
        if not drop.any():
            return keep
        keep &= ~drop


def _definitions(names: list[tuple[str, str]], shifted: list, inputs: list[str]
                 ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """State names and meanings; a shifted state is named ``name~`` with its definition."""
    states, definitions = [], []
    for (name, meaning), terms in zip(names, shifted, strict=True):
        if terms:
            text = " + ".join(f"({sp.sympify(c)})*{derivative_name(inputs[j], k - 1)}"
                              for k, j, c in terms)
            states.append(f"{name}~")
            definitions.append(f"{name} - [{text}], where {name} is the {meaning}")
        else:
            states.append(name)
            definitions.append(meaning)
    return tuple(states), tuple(definitions)


# ---------------------------------------------------------------------------
# grounded-mass networks (a mass on every node): the matrices straight from the elements
# ---------------------------------------------------------------------------

_DIRECT_LETTERS = {"M": Role.A_STORE, "K": Role.T_STORE, "D": Role.DISSIPATOR,
                   "F": Role.T_SOURCE}


@dataclass(frozen=True)
class _Parts:
    """A network of masses (one on every node), springs, dashpots and force sources as
    arrays: node indices (``-1`` the frame; a node's index is its mass's state) and values.
    """

    masses: list[Element]
    springs: list[Element]
    dashpots: list[Element]
    inputs: list[Element]
    m: np.ndarray
    k: np.ndarray
    c: np.ndarray
    ends: dict[str, np.ndarray]  # "K", "D", "F": (2, count) node indices
    index: dict[str, int]
    named: dict[str, tuple[str, int]]  # a spring's or dashpot's name -> ("K" or "D", its number)


def _direct_parts(netlist: Netlist) -> _Parts | None:
    """The arrays of a grounded-mass network, or None for any other (the general path)."""
    if netlist.domain is not Domain.MECHANICAL:
        return None
    groups: dict[str, list[Element]] = {"M": [], "K": [], "D": [], "F": []}
    for e in netlist.elements:
        kind = e.kind
        if (kind.prefix or _DIRECT_LETTERS.get(kind.letter) is not e.role
                or kind.domain is not Domain.MECHANICAL or (kind.is_source and e.source is None)):
            return None
        groups[kind.letter].append(e)
    masses = groups["M"]
    index = {e.a: i for i, e in enumerate(masses)}
    if (len(index) != len(masses) or FRAME in index or any(e.b != FRAME for e in masses)
            or len(index) != len(netlist.nodes) - (FRAME in netlist.nodes)):
        return None  # two masses on a node (a dependent store), or a node with none
    values = {key: np.array([value_float(e.value) for e in groups[key]], dtype=float)
              for key in "MKD"}
    if np.any(values["D"] == 0) or not all(np.all(np.isfinite(v)) for v in values.values()):
        return None  # a zero dashpot is left out of the network: the general path
    index[FRAME] = -1
    ends = {key: np.array([[index[e.a] for e in groups[key]], [index[e.b] for e in groups[key]]],
                          dtype=np.intp).reshape(2, -1) for key in "KDF"}
    named = {e.name: (key, j) for key in "KD" for j, e in enumerate(groups[key])}
    return _Parts(masses, groups["K"], groups["D"], groups["F"], values["M"], values["K"],
                  values["D"], ends, index, named)


def _direct_matrices(parts: _Parts) -> tuple[sps.csr_matrix, sps.csr_matrix]:
    """``A`` and ``B`` of a grounded-mass network in one COO build each: states ``v`` of
    the nodes (masses in order), then ``f = k (x_a - x_b)`` of the springs (in order);
    ``m_i v_i' = sum of the forces on node i``, ``f' = k (v_a - v_b)``."""
    nm, nk = parts.m.size, parts.k.size
    ka, kb = parts.ends["K"]
    da, db = parts.ends["D"]
    fa, fb = parts.ends["F"]
    springs = nm + np.arange(nk)
    rows, cols, vals = [], [], []

    def put(r, c, v, keep):  # entries off the frame only
        rows.append(r[keep])
        cols.append(c[keep])
        vals.append(np.broadcast_to(v, r.shape)[keep])

    inv_m = np.concatenate((1.0 / parts.m, [0.0]))  # index -1: the frame
    put(ka, springs, -inv_m[ka], ka >= 0)  # a spring pulls node a back by f ...
    put(kb, springs, inv_m[kb], kb >= 0)  # ... and node b on by f
    put(springs, ka, parts.k, ka >= 0)
    put(springs, kb, -parts.k, kb >= 0)
    for p, q in ((da, db), (db, da)):  # the dashpot's force c (v_p - v_q) on node p
        put(p, p, -parts.c * inv_m[p], p >= 0)
        put(p, q, parts.c * inv_m[p], (p >= 0) & (q >= 0))
    n = nm + nk
    A = sps.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    j = np.arange(fa.size)
    keep_a, keep_b = fa >= 0, fb >= 0  # a force source pushes node a, pulls node b
    B = sps.coo_matrix((np.concatenate((inv_m[fa][keep_a], -inv_m[fb][keep_b])),
                        (np.concatenate((fa[keep_a], fb[keep_b])),
                         np.concatenate((j[keep_a], j[keep_b])))), shape=(n, fa.size)).tocsr()
    return A, B


def _spring_forest(parts: _Parts) -> dict[int, tuple[int, int, float]] | None:
    """For every node joined to the frame by springs, ``(parent, spring, sign)`` with
    ``x(node) - x(parent) = sign f_spring / k_spring`` (a spanning tree from the frame);
    None when the springs close a loop (the general path finds the conserved stretch)."""
    ka, kb = parts.ends["K"]
    forest = UnionFind()
    adjacency: dict[int, list[tuple[int, int, float]]] = {}
    for j, (a, b) in enumerate(zip(ka.tolist(), kb.tolist(), strict=True)):
        if forest[a] == forest[b]:
            return None
        forest.union(a, b)
        adjacency.setdefault(a, []).append((b, j, -1.0))  # x(b) - x(a) = -f / k
        adjacency.setdefault(b, []).append((a, j, 1.0))
    parent: dict[int, tuple[int, int, float]] = {-1: (-1, -1, 0.0)}
    stack = [-1]
    while stack:
        here = stack.pop()
        for there, j, sign in adjacency.get(here, []):
            if there not in parent:
                parent[there] = (here, j, sign)
                stack.append(there)
    return parent


def _direct_output(out: Output, parts: _Parts, A: sps.csr_matrix, B: sps.csr_matrix,
                   parent: dict) -> tuple[dict[int, float], np.ndarray] | None:
    """The row of ``C`` (column -> value) and of ``D`` of one output, or None (not one this
    path writes)."""
    row: dict[int, float] = {}
    d = np.zeros(B.shape[1])

    def add(col: int, value: float) -> None:
        row[col] = row.get(col, 0.0) + value

    if out.variable == "through":
        key, j = parts.named.get(out.element, ("", -1))
        if out.order != 0 or not key:
            return None
        if key == "K":
            return {parts.m.size + j: 1.0}, d
        for node, sign in zip(parts.ends["D"][:, j].tolist(), (1.0, -1.0), strict=True):
            if node >= 0:  # c (v_a - v_b)
                add(node, sign * parts.c[j])
        return row, d
    a, b = parts.index.get(out.a), parts.index.get(out.b)
    if a is None or b is None:
        return None
    if out.order in (0, 1):
        for node, sign in ((a, 1.0), (b, -1.0)):
            if node >= 0 and out.order == 0:
                add(node, sign)
            elif node >= 0:  # the acceleration: that node's row of A and B
                lo, hi = A.indptr[node], A.indptr[node + 1]
                for col, value in zip(A.indices[lo:hi].tolist(), A.data[lo:hi].tolist(),
                                      strict=True):
                    add(col, sign * value)
                d += sign * B.getrow(node).toarray().ravel()
        return row, d
    if a not in parent or b not in parent:
        return None  # no spring path: the general path integrates the velocity
    for node, sign in ((a, 1.0), (b, -1.0)):
        while node != -1:
            node, j, s = parent[node]
            add(parts.m.size + j, sign * s / parts.k[j])
    return row, d


def _direct_state_space(netlist: Netlist, outputs: list[str]) -> NumericStateSpace | None:
    """:func:`sparse_state_space` of a grounded-mass network (a mass on every node; springs,
    dashpots and force sources; no spring loop, no conserved momentum), with the general
    assembly's states, order, names and values; None for any other network or output."""
    parts = _direct_parts(netlist)
    if parts is None:
        return None
    parsed = [parse_output(o, netlist) for o in outputs]  # its errors, as the general path's
    stores = parts.masses + parts.springs
    if conservation_candidates(netlist, stores, [], len(stores)):
        return None
    parent = _spring_forest(parts)
    if parent is None:  # a loop of springs (undriven): one of them is no state
        return None
    A, B = _direct_matrices(parts)
    rows = [_direct_output(out, parts, A, B, parent) for out in parsed]
    if any(r is None for r in rows):
        return None
    p, (n, m) = len(rows), B.shape
    C = sps.coo_matrix(([v for r in rows for v in r[0].values()],
                        ([i for i, r in enumerate(rows) for _ in r[0]],
                         [c for r in rows for c in r[0]])), shape=(p, n)).tocsr()
    C.eliminate_zeros()  # (a path's springs common to both ends: +s/k - s/k)
    D = np.array([r[1] for r in rows]).reshape(p, m)
    names = [state_label(netlist, e) for e in stores]
    return NumericStateSpace(A, B, C, D, (), tuple(nm for nm, _ in names),
                             tuple(e.name for e in parts.inputs), tuple(o.name for o in parsed),
                             tuple(meaning for _, meaning in names), ())


@paused_gc
def sparse_state_space(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                       values: Mapping[str, object] | None = None) -> NumericStateSpace:
    """Numeric state space with ``A``, ``B``, ``C`` and ``input_shift`` as CSR matrices.

    The same states, order, names and values as
    :func:`~ve_circuits.analysis.statespace.numeric_state_space` (which
    returns them dense); ``D`` and ``D_derivatives`` are dense arrays.

    Raises
    ------
    TypeError
        ``netlist`` is not a Netlist, ``values`` not a mapping, ``outputs`` not names.
    NetlistError
        A parameter has no number (at the element's line).
    TopologyError
        The network cannot determine its motion.
    AnalysisError
        An unknown or malformed output name.
    """
    outputs = check_call("sparse_state_space", netlist, outputs, values)
    netlist = netlist.numeric(values)
    outputs = list(outputs) if outputs is not None else default_outputs(netlist)
    direct = _direct_state_space(netlist, outputs)
    if direct is not None:
        return direct
    eqs = assembly_rows(netlist, outputs, numeric=True)
    rows, out_rows = eqs.rows, eqs.out_rows
    n, m, p = len(rows), len(eqs.asm.inputs), len(out_rows)
    top = max((k[2] for lin in (*rows, *out_rows) for k in lin if k[0] == "u"), default=0)
    A = _csr(rows, "z", None, n)
    Bk = [_csr(rows, "u", k, m) for k in range(top + 1)]
    C = _csr(out_rows, "z", None, n)
    Dk = [_csr(out_rows, "u", k, m).toarray() for k in range(top + 2)]
    B, Dk, shifted, P = _shift(A, Bk, C, Dk, m)
    keep = _free(A, B, shifted)
    names = eqs.names
    asm = eqs.asm
    # link springs on tree springs are algebraic, as in the dense assembly (their rows and
    # columns are substituted out already; the state itself is dropped here)
    keep[list(asm.z_dependent)] = False
    candidates = conservation_candidates(asm.netlist, asm.state_elements,
                                         list(asm.spring_paths), n)
    if not keep.all():
        idx = np.flatnonzero(keep)
        A, B, C = A[idx][:, idx], B[idx], C[:, idx]
        P = [Pk[idx] for Pk in P]
        shifted = [shifted[i] for i in idx]
        names = [names[i] for i in idx]
        chosen = set(candidates)
        candidates = [j for j, i in enumerate(idx.tolist()) if i in chosen]
    red = conserved_reduction(A, B, names, candidates, numeric=True)  # as the dense one
    if red is not None:
        A, B, C = (A[red.kept] @ red.T).tocsr(), B[red.kept], (C @ red.T).tocsr()
        P = [Pk[red.kept] for Pk in P]
        shifted, names = [shifted[i] for i in red.kept], red.names
    top_shift = max((k for terms in shifted for k, _, _ in terms), default=0)
    inputs = [e.name for e in eqs.asm.inputs]
    states, definitions = _definitions(names, shifted, inputs)
    Ds = trim_derivatives([np.asarray(d, dtype=float).reshape(p, m) for d in Dk])
    return NumericStateSpace(A.tocsr(), B.tocsr(), C.tocsr(), Ds[0], tuple(Ds[1:]), states,
                             tuple(inputs), tuple(o.name for o in eqs.parsed), definitions,
                             tuple(Pk.tocsr() for Pk in P[:top_shift]))
