"""Conserved combinations of states from dependent stores, and their elimination.

The normal tree makes a capacitor in a loop of capacitors, or a spring in a
cut-set of springs, a dependent store.  Two families of dependent stores are
not caught that way, and each leaves a combination of states that never moves
from its value at rest (an uncontrollable pole at ``s = 0``):

- a **cut-set of capacitors** (two in series with a floating middle node, a
  force acting between two free masses): the charges (momenta) across the cut
  add up to zero for ever;
- a **loop of springs** (inductors) that runs through springs of the tree
  (springs meeting at massless nodes): their stretches add up to zero for ever.

:func:`conservation_candidates` finds, from the topology alone, the states that
can take part (in a part of the network a source drives: an undriven part keeps
its states, so that initial conditions can set them).  :func:`eliminate_conserved`
finds the combinations ``W x = 0`` with ``W A = 0`` and ``W B = 0`` among them
(exactly, with sympy, on the symbolic path; by SVD on the numeric one) and
removes one state per combination: the states kept are a subset of the
physical ones (the first in the assembly's order), so they keep their names;
each removed state is a fixed combination of the kept ones, written into the
definition of the last kept state it depends on.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ve_circuits._lazy import lazy_module
from ve_circuits.netlist.elements import Role
from ve_circuits.netlist.parser import Element, Netlist

__all__ = ["Reduction", "conservation_candidates", "conserved_reduction", "eliminate_conserved"]

sp = lazy_module("sympy")  # the symbolic reduction only

#: Relative size below which a numeric singular value or pivot counts as zero.
_TOL = 1e-10


class _Forest:
    """Union-find over node names (path halving): the three partitions below cost a
    pass over the elements each, a few milliseconds at 10,000 elements."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}

    def find(self, x: str) -> str:
        parent = self.parent
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(self, a: str, b: str) -> bool:
        """Join the parts of ``a`` and ``b``; False when they were one already."""
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        self.parent[ra] = rb
        return True


def _driven_nodes(netlist: Netlist) -> set[str]:
    """Nodes joined (off the frame) to a node of a source."""
    forest = _Forest()
    for e in netlist.elements:
        ends = [n for n in e.nodes if n != "0"]
        for p, q in itertools.pairwise(ends):
            forest.union(p, q)
        for n in ends:
            forest.find(n)
    touched = {forest.find(n) for e in netlist.sources for n in e.nodes if n != "0"}
    return {n for n in list(forest.parent) if forest.find(n) in touched}


def _capacitor_cuts(netlist: Netlist, state_elements: Sequence[Element]) -> set[int]:
    """States of capacitors (masses) that bridge parts joined by nothing else."""
    forest = _Forest()
    for e in netlist.elements:
        if e.role is not Role.A_STORE:
            for p, q in itertools.pairwise(e.nodes):
                forest.union(p, q)
    out = set()
    for i, e in enumerate(state_elements):
        if e.role is Role.A_STORE and forest.find(e.a) != forest.find(e.b):
            out.add(i)
    return out


def _spring_loops(netlist: Netlist, state_elements: Sequence[Element], dependent: set[str]
                  ) -> set[int]:
    """States of springs in a part of the spring graph with more independent loops than
    the link springs already made dependent there."""
    springs = [e for e in netlist.elements
               if e.role is Role.T_STORE or (e.kind.is_source and e.kind.integrated)]
    forest = _Forest()
    closing = [e for e in springs if not forest.union(e.a, e.b)]  # one per loop
    excess: dict[str, int] = {}
    for e in closing:
        root = forest.find(e.a)
        excess[root] = excess.get(root, 0) + 1
    for e in springs:
        if e.name in dependent:
            root = forest.find(e.a)
            excess[root] = excess.get(root, 0) - 1
    loose = {root for root, count in excess.items() if count > 0}
    if not loose:
        return set()
    index = {e.name: i for i, e in enumerate(state_elements) if e.role is Role.T_STORE}
    return {index[e.name] for e in springs if e.name in index and forest.find(e.a) in loose}


def conservation_candidates(netlist: Netlist, state_elements: Sequence[Element],
                            dependent_springs: Sequence[str], n_states: int) -> list[int]:
    """The states that can take part in a conserved combination (sorted indices).

    ``state_elements`` are the elements of the first states (in order); the
    states after them are integrators of displacement outputs, candidates too
    when any other state is.  ``dependent_springs`` are the link springs already
    made dependent (closing a loop of link springs).  Empty when the topology
    has neither family: the usual case, decided in time linear in the elements.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain electrical\\nV1 1 0 1\\nR1 1 a 1\\nC1 a b 1\\nC2 b 0 2")
    >>> caps = [e for e in net.elements if e.name.startswith("C")]
    >>> conservation_candidates(net, caps, [], 2)
    [0, 1]
    """
    found = _capacitor_cuts(netlist, state_elements)
    found |= _spring_loops(netlist, state_elements, set(dependent_springs))
    if found:  # an undriven part keeps its states (initial conditions can set them)
        driven = _driven_nodes(netlist)
        found = {i for i in found if state_elements[i].a in driven
                 or state_elements[i].b in driven}
    if found:
        found |= set(range(len(state_elements), n_states))
    return sorted(found)


def _numeric_relations(M: np.ndarray) -> np.ndarray:
    """Rows ``w`` with ``w M = 0`` (a basis), rows scaled to unit size first."""
    size = np.max(np.abs(M), axis=1, initial=0.0)
    size[size == 0] = 1.0
    U, sv, _ = np.linalg.svd(M / size[:, None])
    top = sv[0] if sv.size and sv[0] > 0 else 1.0
    rank = int(np.sum(sv > _TOL * top * max(M.shape)))
    return (U[:, rank:] / size[:, None]).T


def _numeric_echelon(W: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """Reduced echelon form of ``W`` with pivots taken from the last column backwards."""
    W = W.copy()
    pivots: list[int] = []
    row = 0
    scale = np.max(np.abs(W), initial=0.0)
    for col in reversed(range(W.shape[1])):
        if row == W.shape[0]:
            break
        best = row + int(np.argmax(np.abs(W[row:, col])))
        if abs(W[best, col]) <= _TOL * scale:
            continue
        W[[row, best]] = W[[best, row]]
        W[row] /= W[row, col]
        for other in range(W.shape[0]):
            if other != row and W[other, col] != 0:
                W[other] -= W[other, col] * W[row]
        W[row, col] = 1.0
        W[np.abs(W) <= _TOL * scale * 1e-2] = 0.0
        pivots.append(col)
        row += 1
    return W[:row], pivots


def _symbolic_echelon(M: sp.Matrix) -> tuple[sp.Matrix, list[int]]:
    """Exact rows ``w`` with ``w M = 0`` in reduced echelon form, pivots from the end."""
    nonzero = [j for j in range(M.shape[1]) if any(sp.cancel(x) != 0 for x in M[:, j])]
    if not nonzero:
        return sp.eye(M.shape[0]), list(range(M.shape[0]))
    Mt = M.extract(list(range(M.shape[0])), nonzero).T
    null = Mt.nullspace(simplify=True, iszerofunc=lambda x: sp.cancel(x) == 0)
    if not null:
        return sp.zeros(0, M.shape[0]), []
    c = M.shape[0]
    W = sp.Matrix.hstack(*null).T
    flipped = W.extract(list(range(W.shape[0])), list(reversed(range(c))))
    R, cols = flipped.rref(iszerofunc=lambda x: sp.cancel(x) == 0, simplify=True)
    R = R.applyfunc(sp.cancel)
    out = R.extract(list(range(len(cols))), list(reversed(range(c))))
    return out, [c - 1 - j for j in cols]


def _text(value: object) -> str:
    """A coefficient as text, the same from a float and from the exact number:
    a simple fraction when it is one (to 1e-12), else 12 significant digits."""
    expr = sp.sympify(value)
    if expr.free_symbols:
        return sp.sstr(expr)
    number = float(expr)
    fraction = Fraction(number).limit_denominator(10_000)
    if abs(float(fraction) - number) <= 1e-12 * abs(number):
        return str(fraction)
    return f"{number:.12g}"


@dataclass(frozen=True)
class Reduction:
    """The states kept, the map ``x = T x_kept`` and the kept states' (name, meaning)."""

    kept: list[int]
    T: object  # ndarray, sympy Matrix, or CSR matrix when A is sparse
    names: list[tuple[str, str]]


def conserved_reduction(A, B, names: list, candidates: Sequence[int], *,
                        numeric: bool) -> Reduction | None:
    """The elimination of one state per conserved combination among ``candidates``.

    ``A`` and ``B`` may be ``scipy.sparse`` (the sparse assembly): only the
    candidates' rows are made dense, and ``T`` is then CSR.  None when no
    combination is conserved.  Exact on the symbolic path.
    """
    idx = list(candidates)
    if not idx:
        return None
    n = A.shape[0]
    sparse = hasattr(A, "tocsr")  # scipy.sparse, imported only then (check stays light)
    if sparse:
        import scipy.sparse as sps

        M = sps.hstack([A.tocsr()[idx], sps.csr_matrix(B)[idx]]).toarray()
        W, pivots = _numeric_echelon(_numeric_relations(M))
    elif numeric:
        M = np.hstack([A[idx, :], B[idx, :]])
        W, pivots = _numeric_echelon(_numeric_relations(M))
    else:
        M = sp.Matrix.hstack(A.extract(idx, list(range(n))),
                             B.extract(idx, list(range(B.shape[1]))))
        W, pivots = _symbolic_echelon(M)
    if not pivots:
        return None
    removed = {idx[p]: row for row, p in enumerate(pivots)}
    kept = [i for i in range(n) if i not in removed]
    position = {i: j for j, i in enumerate(kept)}
    entries = {(i, position[i]): 1 for i in kept}
    notes: dict[int, list[str]] = {}
    for state, row in removed.items():
        terms = []
        for col, other in enumerate(idx):
            if other in removed or W[row, col] == 0:
                continue
            entries[state, position[other]] = -W[row, col]
            terms.append((other, -W[row, col]))
        last = max((other for other, _ in terms), default=None)
        text = " + ".join(f"({_text(v)})*{names[o][0]}" for o, v in terms) or "0"
        if last is not None:
            notes.setdefault(last, []).append(f"{names[state][0]} = {text}")
    T = _map_matrix(entries, (n, len(kept)), sparse=sparse, numeric=numeric)
    names2 = []
    for i in kept:
        name, meaning = names[i]
        if i in notes:
            meaning = (f"{meaning}; it fixes {', '.join(notes[i])} (a combination "
                       "conserved at its value from rest)")
        names2.append((name, meaning))
    return Reduction(kept, T, names2)


def _map_matrix(entries: dict, shape: tuple[int, int], *, sparse: bool, numeric: bool):
    if sparse:
        import scipy.sparse as sps

        (rows, cols), vals = zip(*entries.keys(), strict=True), list(entries.values())
        return sps.csr_matrix((np.array(vals, dtype=float), (np.array(rows), np.array(cols))),
                              shape=shape)
    T = np.zeros(shape) if numeric else sp.zeros(*shape)
    for (i, j), v in entries.items():
        T[i, j] = v
    return T


def eliminate_conserved(A, B, C, shifted: list, names: list, candidates: Sequence[int], *,
                        numeric: bool):
    """Remove one state per conserved combination among ``candidates``.

    Returns ``A, B, C, shifted, names`` of the smaller model (unchanged when
    there is none).  With ``x_p = -sum_r W[p, r] x_r`` for each removed state
    ``p``: ``A_r = A[kept, :] T``, ``B_r = B[kept, :]``, ``C_r = C T``, where
    ``T`` maps the kept states to all of them (:func:`conserved_reduction`).
    """
    red = conserved_reduction(A, B, names, candidates, numeric=numeric)
    if red is None:
        return A, B, C, shifted, names
    kept, T, n = red.kept, red.T, A.shape[0]
    if numeric:
        A2, B2, C2 = A[kept, :] @ T, B[kept, :], C @ T
    else:
        A2 = (A.extract(kept, list(range(n))) * T).applyfunc(sp.cancel)
        B2 = B.extract(kept, list(range(B.shape[1])))
        C2 = (C * T).applyfunc(sp.cancel) if C.shape[0] else sp.zeros(0, len(kept))
    return A2, B2, C2, [shifted[i] for i in kept], red.names
