"""The chain block's structured products (timedomain/blockforms.py) equal the dense ones.

A classically damped chain's eigen form is kept as ``Phi``, ``Phinv`` and elementwise
factors; its ``W x``, ``Re(V xi)`` and ``G V`` are computed from them.  Here the dense
``V`` and ``W`` are checked against the block's matrix itself (``A V = V diag(lam)``, ``V W
= I``), and the structured products against plain products with them; the condition
number against the definition written out on the dense matrices (scipy's balancing,
unit columns, 1-norms).
"""

from __future__ import annotations

import numpy as np
import pytest


def _chain(build, rng, n: int, alpha: float, sinks: str) -> np.ndarray:
    """``build`` (the ``damped_chain`` fixture) with sinks: ``"none"``; ``"stretch"`` (each
    mass's stretch, ``e' = v``); ``"weighted"`` (a random coefficient on each, and only
    some masses); ``"mixed"`` (sinks reading a position and a velocity, and two reading
    the same velocity)."""
    def rows(rng, n):
        if sinks == "stretch":
            return [{n + i: 1.0} for i in range(n)]
        if sinks == "weighted":
            return [{n + i: rng.uniform(0.5, 2.0)} for i in range(n) if rng.random() < 0.6]
        if sinks == "mixed":
            j = int(rng.integers(n))
            return [{j: rng.uniform(1, 3), n + j: 1.0}, {n + j: -2.0}, {n + (j + 1) % n: 1.0}]
        return []

    return build(rng, n, alpha, sinks=rows)


def _dense_cond(A: np.ndarray, V: np.ndarray, W: np.ndarray) -> float:
    """``cond_1`` of ``V`` in ``A``'s balanced coordinates, each column of unit length."""
    import scipy.linalg as sla

    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    Vb, Wb = V / scale[:, None], W * scale[None, :]
    norms = np.linalg.norm(Vb, axis=0)
    Vb, Wb = Vb / norms[None, :], Wb * norms[:, None]
    return float(np.linalg.norm(Vb, 1) * np.linalg.norm(Wb, 1))


def test_property_the_structured_products_are_the_dense_ones(monkeypatch, damped_chain):
    from hypothesis import given, settings
    from hypothesis import strategies as st

    import ve_circuits.timedomain.blockforms as bf

    monkeypatch.setattr(bf, "CHAIN_MIN_STATES", 0)  # the structure at every size

    @settings(max_examples=40, deadline=None)
    @given(st.integers(0, 2**32 - 1), st.integers(2, 30), st.floats(0.01, 5.0),
           st.sampled_from(["none", "stretch", "weighted", "mixed"]))
    def check(seed, n, alpha, sinks):
        rng = np.random.default_rng(seed)
        A = _chain(damped_chain, rng, n, alpha, sinks)
        form = bf.chain_form(A, 1e12)
        assert isinstance(form, bf.ChainBlock)
        V, W, lam = form.V, form.W, form.lam
        size = A.shape[0]
        assert V.shape == W.shape == (size, size)
        np.testing.assert_allclose(V @ W, np.eye(size), atol=1e-10)
        np.testing.assert_allclose(A @ V, V * lam[None, :],
                                   atol=1e-11 * np.abs(A).max() * np.abs(V).max())
        dense = form.dense()
        x, X = rng.normal(size=size), rng.normal(size=(size, 3))
        for v in (x, X):
            for f in (form, dense):
                got = f.modal(v)
                assert got.shape == v.shape and got.dtype == complex
                np.testing.assert_allclose(got, W @ v, rtol=0,
                                           atol=1e-12 * np.abs(W @ v).max())
                into = np.empty(v.shape, complex)
                assert f.modal(v, out=into) is into and np.array_equal(into, got)
        xi = W @ X + 1j * rng.normal(size=(size, 3))
        for c in (xi[:, 0], xi, xi[:, 1:]):  # a vector (strided), columns, a column slice
            want = (V @ c).real
            for f in (form, dense):
                got = f.states(c)
                assert got.shape == want.shape
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(V).max()
                                           * np.abs(c).max() * size)
                into = np.empty(want.shape)
                assert f.states(c, out=into) is into and np.array_equal(into, got)
        G = rng.normal(size=(4, size)) * (rng.random((4, size)) < 0.3)
        for f in (form, dense):
            cr, ci = f.rows(G)
            np.testing.assert_allclose(cr + 1j * ci, G @ V, rtol=0,
                                       atol=1e-13 * np.abs(V).max() * size)
        np.testing.assert_array_equal(dense.V, V)
        np.testing.assert_array_equal(dense.W, W)
        assert bf.balanced_cond(A, form) == pytest.approx(_dense_cond(A, V, W), rel=1e-9)

    check()


def test_the_sinks_one_entry_rows_are_kept_as_entries():
    from ve_circuits.timedomain.blockforms import SinkRows

    M = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    rows = SinkRows(M)
    assert rows.dense is None and np.array_equal(rows.matrix(), M)
    x, G = np.array([1.0, 2.0, 4.0]), np.array([[1.0, 2.0, 5.0]])
    assert rows.apply(x).tolist() == [12.0, 0.0, -1.0]
    assert rows.apply(np.column_stack([x, 2 * x])).tolist() == [[12, 24], [0, 0], [-1, -2]]
    assert rows.left(G).tolist() == [[-5.0, 0.0, 3.0]]
    M[1, 2] = 1.0  # the column read twice: the dense rows
    rows = SinkRows(M)
    assert rows.dense is not None and rows.apply(x).tolist() == [12.0, 4.0, -1.0]
    assert rows.left(G).tolist() == [[-5.0, 0.0, 5.0]]


def test_a_chain_block_is_sixteen_times_smaller_than_its_dense_form(damped_chain):
    """100 masses with their stretches (300 states): ``Phi`` and ``Phinv`` (2 x 100^2
    floats) and a few vectors against ``V`` and ``W`` (4 x 300^2 floats)."""
    from ve_circuits.timedomain.blockforms import ChainBlock, chain_form

    A = _chain(damped_chain, np.random.default_rng(3), 100, 0.64, "stretch")
    form = chain_form(A, 1e6)
    assert isinstance(form, ChainBlock)
    assert form.nbytes < 2 * 100**2 * 8 + 20 * 300 * 8
    assert form.dense().nbytes > 4 * 300**2 * 8
    assert form.nbytes * 16 < form.dense().nbytes


@pytest.mark.parametrize("structured", [True, False])
def test_a_reduced_mode_with_a_chain_block_propagates_as_the_exponential(structured,
                                                                         monkeypatch,
                                                                         damped_chain):
    """A stuck mass beside a 12-mass chain with its stretches (a core block of 36 states,
    fed by the held velocity and the input), the block structured or dense: the modal
    propagation and a guard along it against Van Loan's block exponential of the whole
    mode."""
    import scipy.linalg as sla

    import ve_circuits.timedomain.blockforms as bf
    from ve_circuits.timedomain.reducedmodes import reduced_form

    monkeypatch.setattr(bf, "CHAIN_MIN_STATES", 0 if structured else 10**9)

    rng = np.random.default_rng(7)
    chain = _chain(damped_chain, rng, 12, 0.5, "stretch")
    n = chain.shape[0]
    A = np.zeros((n + 2, n + 2))
    A[2:, 2:] = chain
    A[1, 0] = 1.0  # held velocity 0, its position 1 ramps
    vel = 2 + int(np.flatnonzero(np.abs(np.diag(chain)) > 0)[0])  # a chain velocity
    A[vel, 0] = 3.0
    B = np.zeros((n + 2, 3))
    B[vel, 0], B[vel, 2] = 1e-2, 0.5
    form = reduced_form(A, B, 1, cache={})
    assert (form.held.tolist(), form.ramp.tolist()) == ([0], [1])
    assert [type(f) for _, f in form.blocks] == [bf.ChainBlock if structured else bf.DenseBlock]
    V, W, core = form.V, form.W, form.core  # assembled from the block
    np.testing.assert_allclose(V @ W, np.eye(core.size), atol=1e-10)
    np.testing.assert_allclose(A[np.ix_(core, core)] @ V, V * form.lam[None, :],
                               atol=1e-11 * np.abs(A).max() * np.abs(V).max())
    z, nu0, dnu = rng.normal(size=n + 2), rng.normal(size=3), rng.normal(size=3)
    dnu[2] = 0.0
    M = np.zeros((n + 8, n + 8))
    M[:n + 2, :n + 2], M[:n + 2, n + 2:n + 5], M[n + 2:n + 5, n + 5:] = A, B, np.eye(3)
    for tau in (1e-4, 3e-3):
        E = sla.expm(M * tau)[:n + 2]
        want = E[:, :n + 2] @ z + E[:, n + 2:n + 5] @ nu0 + E[:, n + 5:] @ dnu
        got = form.propagate(z, nu0, dnu, tau)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())
        gz = rng.normal(size=n + 2)
        g = form.guard(z, nu0, dnu, gz, np.zeros(3), 3e-3)
        assert g(tau) == pytest.approx(gz @ want, rel=1e-8, abs=1e-9 * np.abs(want).max())


def test_property_a_chain_is_symmetrised_as_the_tree_search_does_it():
    """A tridiagonal ``K`` (a chain in node order) takes the path's running products:
    ``d_i^2 K_ij = d_j^2 K_ji`` on every link (the law), the very floats of the tree
    search written out below; a far link (a ring) is not a path (the general search,
    the law again); a link whose mirror has the other sign is not symmetrisable."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    import ve_circuits.timedomain.blockforms as bf

    @settings(max_examples=40, deadline=None)
    @given(st.integers(0, 2**32 - 1), st.integers(2, 60))
    def check(seed, n):
        rng = np.random.default_rng(seed)
        K = np.diag(rng.uniform(1, 5, n)) + np.diag(-rng.uniform(0.1, 3, n - 1), 1) + \
            np.diag(-rng.uniform(0.1, 3, n - 1), -1)
        assert bf._path_symmetriser(K) is not False
        d = bf._symmetriser(K)
        np.testing.assert_allclose(d[:-1] ** 2 * np.diag(K, 1), d[1:] ** 2 * np.diag(K, -1),
                                   rtol=1e-13)
        assert np.array_equal(d, _tree_search(K))
        if n > 2:  # masses on a ring of springs: M^-1 K_s, symmetrisable on every link
            S = np.diag(rng.uniform(1, 5, n)) + np.diag(-np.ones(n - 1), 1) + \
                np.diag(-np.ones(n - 1), -1)
            S[0, -1] = S[-1, 0] = -0.5
            ring = S / rng.uniform(1, 10, n)[:, None]
            assert bf._path_symmetriser(ring) is False
            d = bf._symmetriser(ring)
            i, j = np.nonzero(ring)
            np.testing.assert_allclose(d[i] ** 2 * ring[i, j], d[j] ** 2 * ring[j, i],
                                       rtol=1e-12)
        flipped = K.copy()
        flipped[0, 1] = -flipped[0, 1]
        assert bf._symmetriser(flipped) is None

    check()


def _tree_search(K: np.ndarray) -> np.ndarray:
    """``d`` by the spanning-tree search from state 0, written out (the reference)."""
    n = K.shape[0]
    d2, todo = np.zeros(n), [0]
    d2[0] = 1.0
    while todo:
        i = todo.pop()
        for j in range(n):
            if j != i and K[i, j] != 0 and d2[j] == 0:
                d2[j] = d2[i] * K[i, j] / K[j, i]
                todo.append(j)
    return np.sqrt(d2)
