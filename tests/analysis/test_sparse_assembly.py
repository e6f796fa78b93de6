"""The sparse numeric assembly (``sparse_state_space``) against the dense one and by hand.

- random networks of every mechanical element kind (masses in links, springs
  in the tree, all four source kinds driving stores directly: shifted and
  removed states, input derivatives): the same states, order, definitions and
  matrices as :func:`numeric_state_space` (dense), to 1e-14 relative;
- the rod-string ladder's matrices written out by hand, in CSR (in test_assembly.py, beside
  the dense assembler's, from the shared ``ladder`` fixture of conftest.py);
- the time response of a 4,000-segment ladder goes through the sparse path
  (no dense ``n x n`` matrix) and agrees with the modal closed form;
- a dense step that would exceed the memory budget is refused before it runs.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sps
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.sparse_assembly import sparse_state_space
from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.errors import VeCircuitsError
from ve_circuits.netlist.parser import parse_netlist


@st.composite
def networks(draw):
    """A random mechanical network with 1-6 nodes: masses on some nodes, springs and
    dashpots anywhere, one to three sources of any kind (F, V, S, A)."""
    n = draw(st.integers(1, 6))
    nodes = [f"n{i}" for i in range(1, n + 1)]
    value = st.integers(1, 9)
    lines = [f"M{i} {node} {draw(value)}" for i, node in enumerate(nodes, 1)
             if i == 1 or draw(st.booleans())]
    if draw(st.booleans()):  # two masses on one node: one of them is in a link
        lines.append(f"M9 n1 {draw(value)}")
    for j in range(draw(st.integers(1, 8))):
        a = draw(st.sampled_from(nodes))
        b = draw(st.sampled_from([x for x in [*nodes, "0"] if x != a]))
        lines.append(f"{draw(st.sampled_from('KKD'))}{j} {a} {b} {draw(value)}")
    for j in range(draw(st.integers(1, 3))):
        a = draw(st.sampled_from(nodes))
        lines.append(f"{draw(st.sampled_from('FVSA'))}{j + 1} {a} 0 {draw(value)}")
    return "\n".join(lines), nodes


def _same(dense: np.ndarray, sparse) -> None:
    assert sps.issparse(sparse)
    got = sparse.toarray()
    assert got.shape == dense.shape
    scale = max(1.0, float(np.max(np.abs(dense), initial=0.0)))
    # (rounding noise of the input shift, ~1e-16, may be stored in one and 0 in the other)
    assert np.max(np.abs(got - dense), initial=0.0) <= 1e-14 * scale


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks())
def test_sparse_assembly_equals_the_dense_one(case):
    text, nodes = case
    net = parse_netlist(text)
    outputs = [f"{q}({node})" for node in nodes for q in "xva"]
    outputs += [f"f({e.name})" for e in net.elements if e.name[0] in "KDF"]
    try:
        dense = numeric_state_space(net, outputs=outputs)
    except VeCircuitsError as err:
        with pytest.raises(type(err)):  # the sparse path refuses the same networks
            sparse_state_space(net, outputs=outputs)
        assume(False)
        return
    sparse = sparse_state_space(net, outputs=outputs)
    assert (sparse.states, sparse.inputs, sparse.outputs, sparse.state_definitions) == (
        dense.states, dense.inputs, dense.outputs, dense.state_definitions)
    for a, b in ((dense.A, sparse.A), (dense.B, sparse.B), (dense.C, sparse.C)):
        _same(a, b)
    np.testing.assert_allclose(sparse.D, dense.D, rtol=1e-14, atol=1e-14)
    assert len(sparse.D_derivatives) == len(dense.D_derivatives)
    for a, b in zip(dense.D_derivatives, sparse.D_derivatives, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-14, atol=1e-14)
    assert len(sparse.input_shift) == len(dense.input_shift)
    for a, b in zip(dense.input_shift, sparse.input_shift, strict=True):
        _same(a, b)


def _frame_ladder(N: int, source: str) -> str:
    lines = [".param m=1 k=100 c=0.5", f"F1 n1 0 {source}"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    return "\n".join(lines)


def _step_closed_form(N: int, t: np.ndarray) -> np.ndarray:
    """x(n1), x(nN) of the frame-damped ladder under a unit step force on n1, from rest,
    mode by mode (numpy's eigh of K / m; each mode a damped oscillator, or overdamped)."""
    m, k, c = 1.0, 100.0, 0.5
    K = np.zeros((N, N))
    for i in range(N - 1):
        K[i:i + 2, i:i + 2] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    K[N - 1, N - 1] += k
    w2, phi = np.linalg.eigh(K / m)
    w = np.sqrt(w2)
    zeta = c / (2 * m * w)
    wd = w * np.sqrt(1 - zeta**2 + 0j)  # imaginary for the overdamped lowest modes
    decay = np.exp(-np.outer(t, zeta * w))
    q = (phi[0] / (m * w2))[None, :] * (1 - decay * (np.cos(np.outer(t, wd))
                                                    + (zeta * w / wd) * np.sin(np.outer(t, wd))))
    return (q @ phi[[0, N - 1]].T).real


def test_simulate_keeps_a_large_model_sparse_to_the_engine(monkeypatch):
    """From SPARSE_FROM stores ``simulate`` assembles sparse and the classical engine runs
    on the CSR matrix; outputs match the closed form and the dense route to 1e-10."""
    import ve_circuits.timedomain.timeresponse as tr

    N = 80
    net = parse_netlist(_frame_ladder(N, "1"))
    outputs = ["x(n1)", f"x(n{N})"]
    monkeypatch.setattr(tr, "SPARSE_FROM", 2 * N)  # exactly the number of stores
    r = tr.simulate(net, outputs=outputs, t_end=20.0, dt=0.01)
    assert sps.issparse(r.system.A) and r.engine == "classical"
    ref = _step_closed_form(N, r.t)
    scale = float(np.abs(ref).max())
    assert np.abs(r.y - ref).max() <= 1e-10 * scale
    monkeypatch.setattr(tr, "SPARSE_FROM", 2 * N + 1)
    dense = tr.simulate(net, outputs=outputs, t_end=20.0, dt=0.01)
    assert isinstance(dense.system.A, np.ndarray)
    assert np.abs(r.y - dense.y).max() <= 1e-12 * scale


@pytest.mark.parametrize("source", ["SIN(0 1 0.7)", "PULSE(0 1 0.5 0 0 1 3)"])
def test_sparse_route_with_generators_and_jumps_equals_the_dense_route(monkeypatch, source):
    """A sine (generator states: the classical engine with its exosystem) and a pulse (the run
    cut at every edge, the state carried over): sparse and dense routes agree."""
    import ve_circuits.timedomain.timeresponse as tr

    N = 40
    net = parse_netlist(_frame_ladder(N, source))
    runs = []
    for start in (0, 10**9):
        monkeypatch.setattr(tr, "SPARSE_FROM", start)
        runs.append(tr.simulate(net, outputs=["x(n1)", f"v(n{N})"], t_end=8.0, dt=0.01))
    sparse, dense = runs
    assert sps.issparse(sparse.system.A) and not sps.issparse(dense.system.A)
    assert sparse.engine == dense.engine == "classical"
    scale = float(np.abs(dense.y).max())
    assert np.abs(sparse.y - dense.y).max() <= 1e-12 * scale
    assert np.abs(sparse.x - dense.x).max() <= 1e-12 * float(np.abs(dense.x).max())


def test_a_dense_step_beyond_the_memory_budget_is_refused_before_it_runs(monkeypatch, tmp_path):
    """The states of a sparse run are formed only on request, and refused (ResourceError,
    naming the size and the limit) when they would exceed the budget; so is the dense
    periodic start of a large plant."""
    import ve_circuits.budget as budget
    import ve_circuits.timedomain.timeresponse as tr
    from ve_circuits.errors import ResourceError

    N = 40
    net = parse_netlist(_frame_ladder(N, "1"))
    monkeypatch.setattr(tr, "SPARSE_FROM", 0)
    r = tr.simulate(net, outputs=["x(n1)"], t_end=10.0, dt=0.01)
    monkeypatch.setattr(budget, "MEMORY_BUDGET", 1e5)  # 100 kB: the outputs fit, states not
    # 80 states at 1001 times and the tail point: 8 * 80 * 1002 bytes, and the complex
    # modal basis 16 * 80 * 40: 692,480 bytes = 676 KiB
    with pytest.raises(ResourceError, match=r"80 states at 1002 times .* needs 676 KiB, "
                       r"more than the memory budget of 97\.7 KiB"):
        r.x  # noqa: B018
    pulse = parse_netlist(_frame_ladder(N, "PULSE(0 1 0 0 0 1 2)"))
    monkeypatch.setattr(tr, "_KRYLOV_SPARSE", False)  # the dense start (before GMRES)
    monkeypatch.setattr(tr, "_KRYLOV_MIN", 10**9)
    with pytest.raises(ResourceError, match=r"periodic start .* 80 states"):
        tr.periodic_response(pulse, outputs=["x(n1)"], dt=0.01)
    monkeypatch.setattr(tr, "_KRYLOV_SPARSE", True)  # the GMRES start needs no n x n
    assert "GMRES" in tr.periodic_response(pulse, outputs=["x(n1)"], dt=0.01).start


@pytest.mark.slow
def test_blocked_tridiagonal_eigenvectors_are_orthonormal_eigenvectors():
    """The blocked eigenvectors (twisted factorisations refined by Rayleigh-Ritz) of a
    uniform chain, whose top and bottom eigenvalues crowd together (gaps ~ 1/n^2), against
    numpy's dense eigh: same eigenvalues, orthonormal to 1e-11, residual at rounding level,
    and the same vectors up to sign."""
    from ve_circuits.numerics.banded import TridiagonalVectors

    n = 600
    a = np.full(n, 200.0)
    a[0] = 100.0
    b = np.full(n - 1, -100.0)
    T = np.diag(a) + np.diag(b, 1) + np.diag(b, -1)
    w, V = np.linalg.eigh(T)
    kappa = sla.eigvalsh_tridiagonal(a, b, lapack_driver="sterf")
    np.testing.assert_allclose(kappa, w, rtol=0, atol=1e-11)
    Z = TridiagonalVectors(a, b, kappa, None).full()
    # windows whose gaps leave eps ||T|| / gap above 1e-11 are refined; the rest stay as
    # orthogonal as that (LAPACK's dstevd: ~1e-14)
    assert np.abs(Z.T @ Z - np.eye(n)).max() <= 1e-11
    assert np.abs(T @ Z - Z * kappa[None, :]).max() <= 1e-11 * 400
    sign = np.sign(np.sum(Z * V, axis=0))
    assert np.abs(Z * sign[None, :] - V).max() <= 1e-10
    X = np.random.default_rng(3).standard_normal((n, 3))
    P = TridiagonalVectors(a, b, kappa, None).project([X])[0]
    np.testing.assert_allclose(P * sign[:, None], V.T @ X, rtol=0, atol=1e-10)


@pytest.mark.parametrize("damping", ["frame", "kv"])
def test_classical_engine_with_blocked_vectors_matches_the_closed_form(monkeypatch, damping,
                                                                    ladder):
    """With the blocked route forced (as from BLOCKED_FROM modes), the classical engine's
    response of a ladder equals the closed form and the route with all vectors at once."""
    import ve_circuits.numerics.banded as banded
    from ve_circuits.timedomain.lti import simulate_lti

    N = 300
    net = parse_netlist(ladder(N, 0.7 if damping == "frame" else 0.01, damping == "kv"))
    ss = sparse_state_space(net, outputs=["x(n1)", f"x(n{N})"])
    t = np.arange(2001) * 0.01
    u = np.ones(t.size)
    full = simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u)
    monkeypatch.setattr(banded, "BLOCKED_FROM", 10)
    blocked = simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u)
    assert full.engine == blocked.engine == "classical"
    dense = simulate_lti(ss.A.toarray(), ss.B.toarray(), ss.C.toarray(), ss.D, t, u,
                         method="dense")
    scale = float(np.abs(dense.y).max())
    assert np.abs(blocked.y - dense.y).max() <= 1e-10 * scale
    assert np.abs(blocked.y - full.y).max() <= 1e-10 * scale
    assert np.abs(blocked.x - dense.x).max() <= 1e-10 * float(np.abs(dense.x).max())


def test_sparse_unstructured_model_beyond_the_dense_budget_is_refused(monkeypatch, ladder):
    """A sparse A without the classical structure (a dashpot from the top mass to the far
    bottom one) goes to the dense engines: within the budget they run and match lsim's
    exact first-order hold; beyond it they are refused, naming the size and the limit."""
    from scipy.signal import lsim

    import ve_circuits.budget as budget
    from ve_circuits.errors import ResourceError
    from ve_circuits.timedomain.lti import simulate_lti

    N = 40
    net = parse_netlist(ladder(N, 0.7, False) + f"\nDFAR n1 n{N} 2")
    ss = sparse_state_space(net, outputs=[f"x(n{N})"])
    t = np.arange(501) * 0.01
    u = np.ones(t.size)
    r = simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u)
    assert r.engine in ("modal", "dense")
    _, y_ref, _ = lsim((ss.A.toarray(), ss.B.toarray(), ss.C.toarray(), ss.D), u, t,
                       interp=True)
    assert np.abs(r.y[:, 0] - y_ref).max() <= 1e-10 * float(np.abs(y_ref).max())
    monkeypatch.setattr(budget, "MEMORY_BUDGET", 1e5)
    # the dense engine's peak, 11 dense 80 x 80 matrices and the states and outputs at 501
    # times: 8 * (11 * 6400 + 2 * 501 * 80) = 1,204,480 bytes = 1.15 MiB
    with pytest.raises(ResourceError, match=r"dense time engine on 80 states .* needs "
                       r"1\.15 MiB, more than the memory budget of 97\.7 KiB"):
        simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u)


def test_parallel_springs_to_a_free_massless_node_are_no_state_in_either_assembly():
    # Found by the property above: seven springs in parallel from the mass at n1 to n2,
    # where nothing else is.  Their common stretch carries no force (n2 has no mass and
    # no other element), so by hand the state is v(n1), v(n4) and the integrators of the
    # displacements asked for; the sparse path kept f(K1) as a seventh (uncontrollable)
    # state where the dense one, since the tree-spring rule, did not.
    springs = "\n".join(f"K{i} n1 n2 1" for i in range(7))
    net = parse_netlist(f"M1 n1 1\nM4 n4 1\n{springs}\nK7 n3 n4 1\nF1 n3 0 1")
    outputs = [f"x({n})" for n in ("n1", "n2", "n3", "n4")]
    dense = numeric_state_space(net, outputs=outputs)
    sparse = sparse_state_space(net, outputs=outputs)
    expected = ("v(n1)", "v(n4)", "x(n1)", "x(n2)", "x(n3)", "x(n4)")
    assert dense.states == expected
    assert sparse.states == expected
