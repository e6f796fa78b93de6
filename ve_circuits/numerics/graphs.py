"""Connected components of a sparse pattern on numpy alone.

The friction engine splits every stick mode's core into its connected blocks (a stuck
node cuts a rod string in two), once for each mode it meets: a thousand times in a
periodic run of a 100-segment string.  ``scipy.sparse.csgraph`` does it in C, but a
call builds a sparse matrix and validates it (~60 us for 300 states), and the first
call imports ``scipy.sparse`` (~0.1-0.2 s of a command's time).  Here the components
come from minimum-label hooking with pointer jumping, a few whole-array numpy passes:
each edge hooks the root of its larger label onto the smaller one, then every node
follows its label to the root; repeated until no edge joins two labels.  A path of
``n`` nodes takes one hooking round and ``log2 n`` jumps.
"""

from __future__ import annotations

import numpy as np

__all__ = ["component_labels", "components"]


def component_labels(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest node of each node's connected component, for the undirected graph
    on nodes ``0..n-1`` with edges ``(a[i], b[i])``.

    Parameters
    ----------
    n : int
        The number of nodes.
    a, b : ndarray of int
        The edges' ends (each edge once or in both directions; self-loops allowed).

    Returns
    -------
    ndarray of int, shape (n,)
        ``labels[i]``: the least node connected to ``i`` (``i`` itself when alone).

    Examples
    --------
    Two paths, 0-2-4 and 1-3, and a lone node 5:

    >>> component_labels(6, np.array([0, 4, 3]), np.array([2, 2, 1])).tolist()
    [0, 1, 0, 1, 0, 5]
    """
    labels = np.arange(n)
    a, b = np.asarray(a, dtype=np.intp), np.asarray(b, dtype=np.intp)
    if not a.size:
        return labels
    for _ in range(n + 1):  # each round joins at least two labels: at most n rounds
        la, lb = labels[a], labels[b]
        apart = la != lb
        if not apart.any():
            return labels
        la, lb = la[apart], lb[apart]
        low, high = np.minimum(la, lb), np.maximum(la, lb)
        # every label is a root here (the jumps below end on roots): hook each root
        # an edge reaches onto the least label it is joined to this round
        np.minimum.at(labels, high, low)
        while True:  # every node to its root (pointer jumping, log2 of the depth)
            up = labels[labels]
            if np.array_equal(up, labels):
                break
            labels = up
    raise AssertionError("component labels did not settle")  # pragma: no cover


def components(n: int, a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """The node sets of the connected components of the undirected graph on ``0..n-1``
    with edges ``(a[i], b[i])``: each set ascending, the sets in the order of their
    least node.

    Examples
    --------
    >>> [c.tolist() for c in components(6, np.array([0, 4, 3]), np.array([2, 2, 1]))]
    [[0, 2, 4], [1, 3], [5]]
    """
    labels = component_labels(n, a, b)
    order = np.argsort(labels, kind="stable")  # each set's nodes ascending
    cuts = np.flatnonzero(np.diff(labels[order])) + 1
    return np.split(order, cuts) if n else []
