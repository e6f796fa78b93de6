"""Guards bounded over a grid step (timedomain/reducedmodes.py, the large-system friction loop).

A guard of a large network along one piece is ``Re(sum c d e^(lam tau)) + P(tau)``; a dip
below zero that starts and ends inside one grid step must be found, not skipped.  The
closed forms here are written out by hand; the engine check compares a coarse grid with a
16x finer one (the inputs are exact on both: a triangle velocity with its corners on the
coarse grid), so every event the coarse grid's steps hide shows as a difference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.timedomain.guardsearch import GuardPiece, earliest_dip


def _cosine_piece(omega: float, tau0: float, level: float, h: float) -> GuardPiece:
    """g(tau) = level - cos(omega (tau - tau0)) as one oscillating mode pair."""
    # -cos(w (t - t0)) = Re(-e^(-i w t0) e^(i w t)): one complex mode is enough for Re
    return GuardPiece(np.array([[-np.exp(-1j * omega * tau0)]]), np.ones(1, complex),
                      np.array([1j * omega]), np.array([[level, 0, 0, 0, 0, 0, 0]]), h)


def test_a_dip_inside_a_step_is_found_where_the_closed_form_says():
    from scipy.optimize import brentq

    omega, tau0, level, h = 800.0, 0.004, 0.95, 0.0094  # a 7.9 ms oscillation, a 9.4 ms step
    p = _cosine_piece(omega, tau0, level, h)

    def g(tau):
        return float(p(tau, 0))

    assert g(0.0) > 0 and g(h) > 0  # both ends of the step say nothing
    dip = earliest_dip(g, p, 0, 0.0, h, g(0.0), g(h), 1e-12, h / 64)
    assert dip is not None
    root = brentq(g, dip[0], dip[1], xtol=1e-15)
    assert root == pytest.approx(tau0 - math.acos(level) / omega, abs=1e-13)  # by hand


def test_a_guard_that_stays_positive_is_ruled_out_without_sampling():
    calls = []
    p = _cosine_piece(800.0, 0.004, 1.05, 0.0094)  # 1.05 - cos >= 0.05 everywhere

    def g(tau):
        calls.append(tau)
        return float(p(tau, 0))

    assert earliest_dip(g, p, 0, 0.0, 0.0094, g(0.0), g(0.0094), 1e-12, 0.0094 / 64) is None
    assert len(calls) - 2 < 64  # the bounds ruled most of the step out, not 64 samples


def test_property_the_bounds_hold_and_no_dip_deeper_than_the_graze_is_missed():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=40, deadline=None)
    @given(st.lists(st.tuples(st.floats(-3, 0), st.floats(-900, 900), st.floats(-1, 1),
                              st.floats(-1, 1)), min_size=1, max_size=5),
           st.floats(-0.5, 2.0), st.floats(-20, 20))
    def check(modes, level, slope):
        h = 0.01
        lam = np.array([complex(a, b) for a, b, _, _ in modes])
        c = np.array([[complex(x, y) for _, _, x, y in modes]])
        p = GuardPiece(c, np.ones(lam.size, complex), lam,
                       np.array([[level, slope, 0, 0, 0, 0, 0]]), h)
        fine = np.linspace(0.0, h, 2001)
        values = (c[0] @ np.exp(np.outer(lam, fine))).real + level + slope * fine  # by hand
        # the derivative bounds hold on the fine grid (finite differences)
        d1 = np.abs(np.diff(values)) / np.diff(fine)
        assert np.all(d1 <= p.slope[0] * (1 + 1e-9) + 1e-9)

        def g(tau):
            return float(p(tau, 0))

        tol, width = 1e-9, h / 64
        if values[0] < -tol:
            return
        dip = earliest_dip(g, p, 0, 0.0, h, values[0], values[-1], tol, width)
        graze = p.curve[0] * width * width / 8 + tol
        if dip is None:
            assert values.min() >= -graze  # nothing deeper than a graze was missed
        else:
            assert g(dip[1]) < -tol <= g(dip[0])
            before = values[fine <= dip[0]]
            assert before.min() >= -graze  # nothing deeper earlier

    check()


def _chain(n: int):
    from ve_circuits.netlist.parser import parse_netlist

    lines = ["V1 n0 0 PWL(0 0 0.2 0.3 0.6 -0.3 1.0 0.3)"]
    for i in range(1, n + 1):
        lines += [f"K{i} n{i - 1} n{i} 2e6", f"M{i} n{i} 20", f"Y{i} n{i} 0 Fs=200"]
    lines.append(f"D1 n{n} 0 500")
    return parse_netlist("\n".join(lines))


def test_a_chain_with_friction_at_every_node_has_its_events_on_a_coarse_grid():
    """8 masses of 20 kg on 2e6 N/m springs (fastest mode ~630 rad/s: a 10 ms period)
    with 200 N of Coulomb friction at every node: a 20 ms grid hides stick/slip dips
    inside its steps, a 1.25 ms grid resolves them; the events must agree."""
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    runs = [simulate_nonlinear(_chain(8), outputs=["x(n8)"], t_end=0.8, dt=dt)
            for dt in (0.02, 0.02 / 16)]
    coarse, fine = ([(e.time, e.name, e.after) for e in r.events] for r in runs)
    assert len(coarse) > 20
    assert [e[1:] for e in coarse] == [e[1:] for e in fine]
    assert np.max(np.abs(np.array([e[0] for e in coarse]) - [e[0] for e in fine])) < 1e-9


def test_the_energy_balance_of_the_chain_closes_on_the_coarse_grid():
    """The same chain pushed by a force (the balance covers force sources): the work of
    the force, the frictions' and the dashpot's dissipation and the stored energy close
    on the 20 ms grid, its events those of the 1.25 ms grid (main: 39 of 53 events and a
    balance off by 7e-5; the force's work by one 6-point rule over two periods of the
    fastest mode: 3e-5)."""
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.netfriction import simulate_nonlinear

    lines = ["F1 n1 0 PWL(0 0 0.2 3000 0.6 -3000 1.0 3000)", "K0 n1 0 2e6"]
    for i in range(1, 9):
        if i > 1:
            lines.append(f"K{i} n{i - 1} n{i} 2e6")
        lines += [f"M{i} n{i} 20", f"Y{i} n{i} 0 Fs=200"]
    lines.append("D1 n8 0 500")
    runs = [simulate_nonlinear(parse_netlist("\n".join(lines)), outputs=["x(n8)"], t_end=0.8,
                               dt=dt, energy=True) for dt in (0.02, 0.02 / 16)]
    coarse, fine = ([(e.time, e.name, e.after) for e in r.events] for r in runs)
    assert len(coarse) > 40
    assert [e[1:] for e in coarse] == [e[1:] for e in fine]
    assert runs[0].energy.relative < 1e-9
    assert runs[0].energy.work["F1"][-1] > 0 and runs[0].energy.taken["Y1"][-1] > 0


# --- the all-rows search (first_root) and its parts -----------------------------------------

def _small_form():
    """Six states: a held velocity (0), the position it ramps (1), and two damped
    oscillators (2-3 at 300 rad/s, 4-5 at 900 rad/s: two core blocks), the first fed by
    the held state and the input, the second by the ramp and the constant input."""
    from ve_circuits.timedomain.reducedmodes import reduced_form

    A = np.zeros((6, 6))
    A[1, 0] = 1.0
    for (i, j), w in (((2, 3), 300.0), ((4, 5), 900.0)):
        A[i, j], A[j, i], A[j, j] = -w, w, -0.02 * w
    A[2, 0], A[4, 1] = 0.5, 2.0
    B = np.zeros((6, 3))  # nu = [u, du/dt, 1]
    B[3, 0], B[5, 2] = 1.0, 0.3
    form = reduced_form(A, B, 1, cache={})
    assert (form.held.tolist(), form.ramp.tolist(), len(form.blocks)) == ([0], [1], 2)
    return A, B, form


def _exact_states(A, B, z0, nu0, dnu, taus):
    """z(tau) by Van Loan's block exponential of [[A, B, 0], [0, 0, I], [0, 0, 0]]: an
    independent propagation (no modal form); on a uniform grid from 0, step by step (one
    exponential: z(t + dt) from z(t) and nu(t))."""
    import scipy.linalg as sla

    n, p = B.shape
    M = np.zeros((n + 2 * p, n + 2 * p))
    M[:n, :n], M[:n, n:n + p], M[n:n + p, n + p:] = A, B, np.eye(p)
    taus = np.asarray(taus, dtype=float)
    if taus.size > 2 and taus[0] == 0.0 and np.allclose(np.diff(taus), taus[1]):
        E = sla.expm(M * taus[1])[:n]
        out = [z0]
        for t in taus[:-1]:
            out.append(E[:, :n] @ out[-1] + E[:, n:n + p] @ (nu0 + t * dnu) + E[:, n + p:] @ dnu)
        return np.array(out)
    out = []
    for tau in taus:
        E = sla.expm(M * tau)[:n]
        out.append(E[:, :n] @ z0 + E[:, n:n + p] @ nu0 + E[:, n + p:] @ dnu)
    return np.array(out)


def test_the_modal_input_matrices_give_the_start_of_a_piece_to_rounding():
    A, B, form = _small_form()
    rng = np.random.default_rng(3)
    z, nu0, dnu = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    z[0] = 0.7  # the held velocity
    plain = form.start(z, nu0, dnu)
    for columns in (8, 0):  # W [A_ch, A_cr, B_c] kept, and W B_c only
        inputs = form.modal_inputs(columns=columns)
        assert inputs[2] == (columns > 0)
        kept = form.start(z, nu0, dnu, inputs=inputs)
        for a, b in zip(plain, kept, strict=True):
            assert np.allclose(a, b, rtol=1e-13, atol=1e-13)
    # and the propagation from it is the block exponential's (independent)
    tau = 0.004
    exact = _exact_states(A, B, z, nu0, dnu, [tau])[0]
    assert np.allclose(form.propagate(z, nu0, dnu, tau, start=kept), exact, rtol=1e-11,
                       atol=1e-12)


def _reference_first(piece, rows, a, ga, g_end, tol, h, width):
    """The search first_root's contract states, written out row by row: a row from 0 is
    looked at its samples ``j width`` (its first one below ``-tol`` brackets its earliest
    dip at that resolution; a graze between two samples is no event), the earliest bracket
    wins, the earliest root in it; then each row from a later start by earliest_dip from it
    to the earliest root so far; roots by Brent's method.  (Until the sixteenth session the
    rows from 0 were bisected too, cut at the earliest root so far: the bisection then fell
    on other points than the samples, and a graze narrower than their spacing, no event at
    that resolution, was found by one and not the other, on one seed in some thousands.
    Seeds 1612142 and 27391 are such cases, pinned below.)"""
    from scipy.optimize import brentq

    best = None
    samples = round(h / width)
    fresh = [i for i in range(len(rows)) if a[i] == 0]
    first = {}
    for i in fresh:  # each row's first sample below -tol, evaluated one by one
        r = int(rows[i])
        for k in range(1, samples + 1):
            g = float(g_end[i]) if k == samples else float(piece(k * width, r))
            if g < -tol[i]:
                first[i] = k
                break
    if first:
        k = min(first.values())
        for i in (i for i in fresh if first.get(i) == k):
            r = int(rows[i])
            lo, hi = (k - 1) * width, min(k * width, h)
            glo = float(ga[i]) if k == 1 else float(piece(lo, r))
            g = lambda tau, r=r: float(piece(tau, r))  # noqa: E731
            root = lo if glo <= 0 else brentq(g, lo, hi, xtol=1e-14,
                                              rtol=4 * np.finfo(float).eps)
            if best is None or root < best[0]:
                best = (root, r)
    for i in (i for i in range(len(rows)) if a[i] != 0):
        r = rows[i]
        end = h if best is None else best[0]
        if a[i] >= end:
            continue
        g = lambda tau, r=int(r): float(piece(tau, r))  # noqa: E731
        gb = g_end[i] if end == h else g(end)
        dip = earliest_dip(g, piece, int(r), a[i], end, ga[i], gb, tol[i], width)
        if dip is None:
            continue
        lo, hi, glo, _ = dip
        root = lo if glo <= 0 else brentq(g, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps)
        if best is None or root < best[0]:
            best = (root, int(r))
    return best


def test_property_all_rows_at_once_find_what_the_row_by_row_bisection_finds():
    from hypothesis import example, given, settings
    from hypothesis import strategies as st

    from ve_circuits.timedomain.guardsearch import first_root

    @settings(max_examples=60, deadline=None)
    @given(st.integers(0, 2**32 - 1), st.integers(1, 7), st.floats(0.002, 0.02))
    @example(1612142, 7, 0.015625)  # grazes between the old oracle's points
    @example(27391, 2, 0.01628663132342821)
    def check(seed, count, h):
        rng = np.random.default_rng(seed)
        modes = 4
        lam = rng.uniform(-40, 0, modes) + 1j * rng.uniform(-1500, 1500, modes)
        c = rng.normal(size=(count, modes)) + 1j * rng.normal(size=(count, modes))
        poly = np.zeros((count, 7))
        poly[:, 0] = rng.uniform(-0.5, 3.0, count)  # some rows dip, some never do
        poly[:, 1] = rng.uniform(-200, 200, count)
        p = GuardPiece(c, np.ones(modes, complex), lam, poly, h)
        rows = np.arange(count)
        g0, g_end = p(0.0), p(h)
        keep = g0 > 1e-9
        if not keep.any():
            return
        rows = rows[keep]
        a = np.where(rng.random(rows.size) < 0.3, h * 2.0 ** -rng.integers(1, 12, rows.size),
                     0.0)  # some rows from a later start (a guard just entered)
        ga = np.array([float(p(x, r)) for x, r in zip(a, rows, strict=True)])
        ok = (ga > 0) | (a == 0)
        rows, a, ga = rows[ok], a[ok], np.where(a[ok] == 0, g0[rows[ok]], ga[ok])
        if not rows.size:
            return
        tol = np.full(rows.size, 1e-9)
        ref = _reference_first(p, rows, a, ga, g_end[rows], tol, h, h / 64)
        got = first_root(p, rows, a, ga, g_end[rows], tol, h, 1e-14)
        if ref is None:
            assert got is None
        else:
            assert got is not None and got[1] == ref[1]
            assert abs(got[0] - ref[0]) < 1e-12

    check()


def test_property_the_search_finds_a_dip_and_back_inside_a_step_on_the_propagated_state():
    """A guard on an oscillator that goes below zero and back up inside one step: the
    search along the piece's closed form finds its first root where an independent
    search finds it (the block exponential's states sampled finely, then Brent's method
    on them), unless the dip is no deeper than the bound lets a graze be."""
    from hypothesis import assume, example, given, settings
    from hypothesis import strategies as st
    from scipy.optimize import brentq

    from ve_circuits.timedomain.guardsearch import first_root

    A, B, form = _small_form()
    h = 0.01  # ~1/2 period of the 300 rad/s mode, ~1.4 of the 900 rad/s one
    inside: list[bool] = []

    @settings(max_examples=40, deadline=None)
    @given(st.integers(0, 2**32 - 1), st.floats(0.02, 0.6))
    # a graze of 5.6e-4 under the bound (2.9e-3) inside the step, then that guard's deep
    # dip at its end: the other guard's root between them is the first event (the test
    # took the row's deepest value for its first dip's depth until the fifteenth session)
    @example(seed=152256, depth=0.24114256846980997)
    def check(seed, depth):
        rng = np.random.default_rng(seed)
        z, nu0, dnu = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
        nu0[2], dnu[2] = 1.0, 0.0  # the constant input
        Gz = np.zeros((2, 6))
        Gz[0, [2, 4]] = rng.normal(size=2)  # two guards, each reading both blocks
        Gz[1, [3, 5]] = rng.normal(size=2)
        fine = np.linspace(0.0, h, 2001)
        states = _exact_states(A, B, z, nu0, dnu, fine)
        wave = states @ Gz.T
        # each guard's level: its dip reaches `depth` of its swing below zero
        level = -wave.min(axis=0) - depth * np.ptp(wave, axis=0)
        Gnu = np.zeros((2, 3))
        Gnu[:, 2] = level
        values = wave + level
        assume(np.all(values[0] > 1e-6))  # both guards start above zero
        inside.append(bool(np.all(values[-1] > 0)))  # ... and end above it: a dip inside
        piece = form.guard_piece(z, nu0, dnu, Gz, Gnu, h)
        tol = np.full(2, 1e-10)
        got = first_root(piece, np.arange(2), np.zeros(2), values[0], values[-1], tol, h,
                         1e-13)
        graze = piece.curve * (h / 64) ** 2 / 8 + tol
        dips = []  # (root, row, depth): each excursion below zero, from the fine samples
        for r in range(2):
            exact = lambda tau, r=r: float(  # noqa: E731
                Gz[r] @ _exact_states(A, B, z, nu0, dnu, [tau])[0] + Gnu[r] @ nu0)
            below = np.flatnonzero(values[:, r] < 0)
            for run in np.split(below, np.flatnonzero(np.diff(below) > 1) + 1):
                if run.size:
                    k = run[0]
                    dips.append((brentq(exact, fine[k - 1], fine[k], xtol=1e-15), r,
                                 -float(values[run, r].min())))
        if not dips:
            assert got is None or values[:, got[1]].min() > -graze[got[1]]
            return
        deep = [d for d in dips if d[2] > 10 * graze[d[1]]]  # deeper than any graze
        if deep:
            # found: the first deep dip, or an earlier crossing (a shallower graze the
            # samples happened to see), and what it found is the root of a dip of its row
            first = min(deep)
            assert got is not None and got[0] <= first[0] + 1e-9
            assert min(abs(got[0] - d[0]) for d in dips if d[1] == got[1]) < 1e-9

    check()
    assert sum(inside) >= 3  # the examples had dips that start and end inside the step


def test_newton_on_the_closed_form_lands_on_the_root_in_a_few_steps():
    calls = []
    p = _cosine_piece(800.0, 0.004, 0.95, 0.0094)
    real = p.value_slope

    def counted(tau, r):
        calls.append(tau)
        return real(tau, r)

    p.value_slope = counted
    lo, hi = 0.0035, 0.0037  # g(lo) > 0 > g(hi): the first crossing, by hand below
    root = p.root(0, lo, hi, float(p(lo, 0)), float(p(hi, 0)), 1e-14)
    assert root == pytest.approx(0.004 - math.acos(0.95) / 800.0, abs=1e-14)
    assert len(calls) <= 6


def test_the_piece_from_the_held_and_ramp_columns_is_the_piece_of_the_propagated_state():
    """guard_piece from the guards' held and ramp columns (what the loop keeps) and from
    the whole rows: the same piece, and both the guards of the independently propagated
    state at every instant, the end of the piece too (the loop reads the guards at a
    step's end from the piece, not from a propagated state)."""
    A, B, form = _small_form()
    rng = np.random.default_rng(5)
    z, nu0, dnu = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    Gz, Gnu = rng.normal(size=(4, 6)), rng.normal(size=(4, 3))
    h = 0.006
    taus = (0.0, 0.001, h)
    exact = _exact_states(A, B, z, nu0, dnu, taus)  # (independent: the block exponential)
    whole = form.guard_piece(z, nu0, dnu, Gz, Gnu, h)
    kept = form.guard_piece(z, nu0, dnu, Gz, Gnu, h,
                            columns=(np.ascontiguousarray(Gz[:, form.held]),
                                     np.ascontiguousarray(Gz[:, form.ramp])))
    assert np.allclose(kept.slope, whole.slope) and np.allclose(kept.curve, whole.curve)
    for tau, state in zip(taus, exact, strict=True):
        want = Gz @ state + Gnu @ (nu0 + tau * dnu)
        assert np.allclose(whole(tau), want, rtol=1e-10, atol=1e-11)
        assert np.allclose(kept(tau), whole(tau), rtol=1e-13, atol=1e-13)


def _stretches(rng, n):
    """Each mass's stretch, the integral of its velocity (the ``damped_chain`` fixture's
    sinks)."""
    return [{n + i: 1.0} for i in range(n)]


def test_property_a_damped_chain_takes_a_symmetric_eigenproblem_of_half_its_size(damped_chain):
    """A rod string between stuck nodes (frame dashpots in proportion to the masses, the
    frictions' stretches as sinks) is diagonalised from LAPACK's eigh of its stiffness
    alone: its parts still satisfy A V = V diag(lam), V W = I, and the propagation is
    scipy's matrix exponential."""
    import scipy.linalg as sla
    from hypothesis import given, settings
    from hypothesis import strategies as st

    import ve_circuits.timedomain.blockforms as bf

    @settings(max_examples=25, deadline=None)
    @given(st.integers(0, 2**32 - 1), st.integers(2, 14), st.floats(0.01, 5.0),
           st.booleans())
    def check(seed, n, alpha, stretches):
        A = damped_chain(np.random.default_rng(seed), n, alpha,
                         sinks=_stretches if stretches else None)
        got = bf.chain_form(A, 1e6)
        assert got is not bf.NOT_CHAIN and got is not None
        lam, V, W = got.lam, got.V, got.W
        np.testing.assert_allclose(V @ W, np.eye(A.shape[0]), atol=1e-11)
        np.testing.assert_allclose(A @ V, V * lam[None, :], atol=1e-11 * np.abs(A).max())
        for tau in (1e-4, 0.02):
            exact = sla.expm(A * tau)
            np.testing.assert_allclose(((V * np.exp(lam * tau)) @ W).real, exact,
                                       atol=1e-10 * np.abs(exact).max())

    check()


def test_the_chain_form_skips_the_general_eigenproblem(monkeypatch, damped_chain):
    import ve_circuits.timedomain.blockforms as bf
    import ve_circuits.timedomain.reducedmodes as rm

    calls = []
    real = rm.eigen_form
    monkeypatch.setattr(rm, "eigen_form", lambda M: calls.append(M.shape) or real(M))
    A = damped_chain(np.random.default_rng(1), 30, 0.64, sinks=_stretches)
    assert rm._block_form(A, {}, 1e6) is not None and calls == []
    # a plunger's drag on the last mass: not a classical chain, the general form
    A = damped_chain(np.random.default_rng(1), 30, 0.64, sinks=_stretches, extra=3.0)
    assert bf.chain_form(A, 1e6) is bf.NOT_CHAIN
    assert rm._block_form(A, {}, 1e6) is not None and calls == [(90, 90)]


def test_a_chain_at_critical_damping_has_no_trusted_eigen_form():
    import ve_circuits.timedomain.blockforms as bf
    import ve_circuits.timedomain.reducedmodes as rm

    # two unit masses, springs 4, 4, 4 to the frame on both sides: mu = 4 and 12; frame
    # damping alpha = 4 is critical for the first mode (a Jordan block): neither the
    # chain form nor the general one gives eigenvectors to trust
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    A[2:, :2] = -np.array([[8.0, -4.0], [-4.0, 8.0]])
    A[2:, 2:] = -4.0 * np.eye(2)
    assert bf.chain_form(A, 1e6) in (None, bf.NOT_CHAIN)
    assert rm._block_form(A, {}, 1e6) is None
    A[2:, 2:] = -1.0 * np.eye(2)  # underdamped: the chain form
    assert bf.chain_form(A, 1e6) not in (None, bf.NOT_CHAIN)


def test_a_sink_no_guard_reads_is_left_out_and_the_piece_is_the_propagated_guard():
    """A friction's stretch (e' = v, read by no state) is a mode at 0 of the core: a guard
    that does not read it has no slow term (slow_rows leaves it out), one that reads it
    has; either way the piece is the guard on the independently propagated state."""
    from ve_circuits.timedomain.reducedmodes import reduced_form, slow_rows

    A = np.array([[-0.4, -900.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    B = np.array([[1.0, 0.0, 0.3], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # nu = [u, du/dt, 1]
    form = reduced_form(A, B, 1, cache={})
    assert form.core.size == 3 and np.count_nonzero(form.lam == 0) == 1
    h = 0.01
    fast = np.abs(form.lam) * h >= 1e-3
    rng = np.random.default_rng(7)
    z, nu0, dnu = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    taus = np.linspace(0.0, h, 9)
    exact = _exact_states(A, B, z, nu0, dnu, taus)
    for Gz, reads in ((np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]), False),
                      (np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), True)):
        Gnu = rng.normal(size=(2, 3))
        for memo in (False, True, True):  # (the second memo call: the kept columns)
            piece = form.guard_piece(z, nu0, dnu, Gz, Gnu, h, memo=memo)
            for tau, state in zip(taus, exact, strict=True):
                want = Gz @ state + Gnu @ (nu0 + tau * dnu)
                assert np.allclose(piece(tau), want, rtol=1e-11, atol=1e-11)
        # the sink's columns: zero unless a row reads the stretch
        sink = np.flatnonzero(~fast)
        cols = np.zeros((2, sink.size))
        cols[0] = 1.0 if reads else 0.0
        assert slow_rows(fast, cols, np.zeros_like(cols))[0].size == int(reads)
        form.memo.clear()


def test_the_piece_from_padded_rows_is_the_piece_from_dense_rows():
    """guard_piece with ``Gz`` given also as padded rows (a few entries each): the guards
    on the propagated state and the bounds of the dense rows' piece."""
    from ve_circuits.timedomain.guardsearch import padded_dot

    A, B, form = _small_form()
    rng = np.random.default_rng(11)
    z, nu0, dnu = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    Gz = np.zeros((3, 6))
    Gz[0, [0, 2]], Gz[1, [1, 4, 5]], Gz[2, 3] = rng.normal(size=2), rng.normal(size=3), 2.0
    Gnu = rng.normal(size=(3, 3))
    idx = np.argsort(Gz == 0, axis=1, kind="stable")[:, :3].T
    val = np.take_along_axis(Gz, idx.T, axis=1).T
    assert np.allclose(padded_dot(idx, val, z), Gz @ z, rtol=1e-15, atol=1e-15)
    h = 0.006
    taus = (0.0, 0.002, h)
    exact = _exact_states(A, B, z, nu0, dnu, taus)  # (independent: the block exponential)
    dense = form.guard_piece(z, nu0, dnu, Gz, Gnu, h)
    got = form.guard_piece(z, nu0, dnu, Gz, Gnu, h, padded=(idx, val))
    for tau, state in zip(taus, exact, strict=True):
        want = Gz @ state + Gnu @ (nu0 + tau * dnu)
        assert np.allclose(got(tau), want, rtol=1e-11, atol=1e-11)
    assert np.allclose(got.slope, dense.slope) and np.allclose(got.curve, dense.curve)


@pytest.mark.parametrize("root", [0.0011, 0.0024, 0.0026, 0.007, 0.0099])
def test_the_sampled_search_finds_a_root_early_or_late_in_the_step(root):
    """0.5 + cos(omega tau) first crosses zero at omega tau = 2 pi / 3: a root in the
    first quarter of the step (the samples made first) or after it (the rest, from the
    shifted exponentials), found where the closed form puts it."""
    from ve_circuits.timedomain.guardsearch import first_root

    h = 0.01
    omega = 2 * math.pi / 3 / root
    p = GuardPiece(np.array([[1.0 + 0j]]), np.ones(1, complex), np.array([1j * omega]),
                   np.array([[0.5, 0, 0, 0, 0, 0, 0]]), h)
    got = first_root(p, np.arange(1), np.zeros(1), p(0.0), p(h), np.full(1, 1e-12), h,
                     1e-14)
    assert got is not None and got[1] == 0 and abs(got[0] - root) < 1e-12
