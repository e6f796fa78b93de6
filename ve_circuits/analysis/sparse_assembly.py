"""Numeric state space as ``scipy.sparse`` matrices, for networks of thousands of states.

:func:`~ve_circuits.analysis.statespace.numeric_state_space` returns dense
arrays: ``8 n^2`` bytes for ``A`` (3.2 GB at 20,000 states) although a
network's state matrix has a few entries per row.  :func:`sparse_state_space`
runs the same assembly (the same normal tree, states, order, names and
values) and stores ``A``, ``B``, ``C`` and the input shift as CSR matrices
(``D`` and its derivatives stay dense: outputs x inputs).  Memory and time
follow the number of elements, not ``n^2``.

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
    trim_derivatives,
)
from ve_circuits.checks import check_call
from ve_circuits.netlist.parser import Netlist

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
    eqs = assembly_rows(netlist, list(outputs) if outputs is not None
                         else default_outputs(netlist), numeric=True)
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
