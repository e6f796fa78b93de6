"""Modes of one-mass frictions gathered from per-element rows (timedomain/modelibrary.py)
against the general build that solves the stick constraint (timedomain/friction.py), and
their reduced forms from the linear part's pattern against reduced_form of the mode's
matrices (timedomain/reducedmodes.py); networks without that structure fall back.

The chains are written out here by hand: masses on springs (a ground spring at the
end, a force on the first mass, dashpots to ground in the linear part), states the
positions then the velocities, a Coulomb friction on some masses' velocities, and
optionally a switch that changes the end spring (two linear parts)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.timedomain.friction import (
    EventSystem,
    Nonlinear,
    SwitchTable,
    _Modes,
    simulate_events,
)
from ve_circuits.timedomain.reducedmodes import reduced_form


def _linear(masses, springs, dashpots, end):
    """``A``, ``Bu`` of the chain (states: positions, then velocities; one input force)."""
    n = len(masses)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    for i in range(n):
        k_left = springs[i] if i else end  # mass 0 hangs on the end spring to ground
        k_right = springs[i + 1] if i + 1 < n else 0.0
        A[n + i, i] = -(k_left + k_right) / masses[i]
        if i:
            A[n + i, i - 1] = k_left / masses[i]
        if i + 1 < n:
            A[n + i, i + 1] = k_right / masses[i]
        A[n + i, n + i] = -dashpots[i] / masses[i]
    Bu = np.zeros((2 * n, 1))
    Bu[n, 0] = 1.0 / masses[0]
    return A, Bu


def _system(masses, springs, dashpots, where, fs, fk, *, switch=False, c=0.0, belts=None):
    """The chain with a friction on each mass of ``where`` (and a switch: the end spring
    doubled while it is on, on while the first position is positive; ``belts``: each
    friction's slip is relative to a belt moving at that multiple of the input)."""
    n, q = len(masses), len(where) + int(switch)
    A, Bu = _linear(masses, springs, dashpots, springs[0])
    Bf, Cw = np.zeros((2 * n, q)), np.zeros((q, 2 * n))
    for j, i in enumerate(where):
        Bf[n + i, j] = 1.0 / masses[i]
        Cw[j, n + i] = 1.0
    elements = tuple(Nonlinear(f"Y{i}", "friction", fs=a, fk=b, c=c)
                     for i, a, b in zip(where, fs, fk, strict=True))
    table = None
    if switch:
        S, T = np.zeros((1, 2 * n)), np.zeros((1, 1))
        S[0, 0] = 1.0
        stiff, _ = _linear(masses, springs, dashpots, 2 * springs[0])
        table = SwitchTable({(False,): (A, Bu, S, T), (True,): (stiff, Bu, S, T)})
        elements += (Nonlinear("V", "switch", sides=0),)
    Dw = np.zeros((q, 1))
    if belts is not None:
        Dw[:len(where), 0] = -np.asarray(belts)  # w = v - belt u
    return EventSystem(A, Bu, Bf, Cw, Dw, np.zeros((1, 2 * n)), np.zeros((1, 1)),
                       np.zeros((1, q)), elements, switches=table)


@st.composite
def _chains(draw, first: int = 0, moving: bool = True):
    n = draw(st.integers(2, 7))
    masses = draw(st.lists(st.floats(0.5, 50.0), min_size=n, max_size=n))
    springs = draw(st.lists(st.floats(10.0, 1e6), min_size=n, max_size=n))
    dashpots = draw(st.lists(st.one_of(st.just(0.0), st.floats(0.01, 20.0)), min_size=n,
                             max_size=n))
    where = sorted(draw(st.sets(st.integers(first, n - 1), min_size=1)))
    fk = draw(st.lists(st.floats(0.1, 100.0), min_size=len(where), max_size=len(where)))
    fs = [b * draw(st.floats(1.0, 2.0)) for b in fk]
    switch = draw(st.booleans())
    belts = draw(st.lists(st.sampled_from([0.0, 0.5, -2.0] if moving else [0.0]),
                          min_size=len(where), max_size=len(where)))
    system = _system(masses, springs, dashpots, where, fs, fk, switch=switch, belts=belts)
    tuples = draw(st.lists(st.lists(st.sampled_from([-1, 0, 1]), min_size=len(where),
                                    max_size=len(where)), min_size=1, max_size=6))
    ons = draw(st.lists(st.booleans(), min_size=len(tuples), max_size=len(tuples)))
    phases = [tuple(t) + ((int(on),) if switch else ()) for t, on in zip(tuples, ons,
                                                                          strict=True)]
    return system, phases


def _same(a, b, scale):
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14 * scale)


def test_property_the_gathered_mode_is_the_solved_one():
    @settings(max_examples=40, deadline=None)
    @given(_chains())
    def check(case):
        system, tuples = case
        modes = _Modes(system)
        assert modes.one is not None
        for phases in tuples:
            fast, general = modes._build(phases), modes._build(phases, general=True)
            # the scale of the terms a stuck row cancels (the gathered rows are exact
            # zeros there, the solved ones rounding of them)
            Z0 = modes.switched(phases)[0] if modes.switch_of else modes.Z0
            scale = max(np.abs(general.Am).max(), np.abs(Z0).max())
            for name in ("Am", "Bm", "Fz", "Fnu", "Gz", "Gnu"):
                _same(getattr(fast, name), getattr(general, name), scale)
            assert fast.targets == general.targets
            lean = modes._build(phases, am=False).Am is None  # only when the form needs none
            assert lean == (modes.library(phases).pattern is not None)
            modes.forms = {}  # a large run's: Fz made when asked, not kept
            made = modes._build(phases)
            assert callable(made.forces) and callable(made.guard_rows)
            assert made.nbytes < fast.nbytes
            _same(made.Fz, general.Fz, scale)
            _same(made.Gz, general.Gz, scale)
            # the guards' rounding sizes from the library's moduli, row by row, are the
            # mode's own: |Gz| |z| + |Gnu| |nu| for a state and input drawn here
            z = np.linspace(-1.0, 2.0, general.Gz.shape[1])
            nu = np.linspace(0.5, -3.0, general.Gnu.shape[1])
            cols, aGz, aGnu, mz, _ = modes.library(phases).moduli
            own = np.abs(general.Gz) @ np.abs(z) + np.abs(general.Gnu) @ np.abs(nu)
            got = (aGz @ np.abs(z)[cols] + aGnu @ np.abs(nu))[made.rows]
            np.testing.assert_allclose(got, own, rtol=1e-12, atol=1e-12 * scale)
            np.testing.assert_allclose(mz[made.rows], np.abs(general.Gz).max(axis=1),
                                       rtol=1e-12, atol=1e-12 * scale)
            modes.forms = None

    check()


def test_property_the_form_from_the_pattern_is_the_form_of_the_matrices():
    @settings(max_examples=40, deadline=None)
    # the force on a mass without friction (some B not rounding), no belts (a stuck mass
    # on a moving belt is not held: its row of Bm is the belt's acceleration)
    @given(_chains(first=1, moving=False))
    def check(case):
        system, tuples = case
        modes = _Modes(system)
        for phases in tuples:
            lib = modes.library(phases)
            assert lib.pattern is not None  # no entry near the rounding threshold here
            mode = modes._build(phases, general=True)
            mine = lib.reduced(phases, mode.Bm, {})
            theirs = reduced_form(mode.Am, mode.Bm, modes.m, cache={})
            assert (mine is None) == (theirs is None)
            if mine is None:
                continue
            for name in ("held", "ramp", "core"):
                assert getattr(mine, name).tolist() == getattr(theirs, name).tolist()
            assert [sl for sl, _ in mine.blocks] == [sl for sl, _ in theirs.blocks]
            np.testing.assert_array_equal(mine.lam, theirs.lam)
            for name in ("A_rh", "B_r", "A_ch", "A_cr", "B_c", "hc", "rc"):
                _same(getattr(mine, name), getattr(theirs, name), 1.0)


def test_a_stuck_mass_is_held_by_the_force_that_balances_its_springs():
    """Two 2 kg masses on 100 N/m springs (ground - m0 - m1), the first stuck: its force
    row is minus its spring forces, ``f = 200 x0 - 100 x1`` (by hand), and its velocity
    row of ``Am`` is zero; the second slipping forwards is pushed by ``-Fk / m``."""
    system = _system([2.0, 2.0], [100.0, 100.0], [0.0, 0.0], [0, 1], [3.0, 3.0], [2.0, 2.0])
    mode = _Modes(system)._build((0, 1))
    np.testing.assert_allclose(mode.Fz[0], [200.0, -100.0, 0, 0, 0, 0], atol=1e-12)
    assert not np.any(mode.Am[2]) and mode.Bm[3, -1] == -2.0 / 2.0
    assert mode.targets == ((0, -1), (0, 1), (1, 0))
    np.testing.assert_allclose(mode.Gnu[:2, -1], [3.0, 3.0])  # |f| <= Fs both ways


@pytest.mark.parametrize("change", ["viscous", "stop", "shared mass", "across two masses"])
def test_other_structures_are_built_by_the_general_solve(change):
    base = _system([1.0, 2.0, 3.0], [50.0, 60.0, 70.0], [0.1, 0.1, 0.1], [0, 1], [2.0, 2.0],
                   [1.0, 1.0], c=0.5 if change == "viscous" else 0.0)
    Bf, Cw, elements = base.Bf.copy(), base.Cw.copy(), base.elements
    if change == "stop":
        Bf, Cw = np.hstack([Bf, Bf[:, :1]]), np.vstack([Cw, Cw[:1]])
        elements += (Nonlinear("G", "stop", k=1e4, gap=0.01),)
    elif change == "shared mass":
        Bf[:, 1], Cw[1] = Bf[:, 0], Cw[0]
    elif change == "across two masses":
        Cw[1, 3 + 2] = -1.0  # w = v1 - v2
        Bf[3 + 2, 1] = -1.0 / 3.0
    q = len(elements)
    system = EventSystem(base.A, base.Bu, Bf, Cw, np.zeros((q, 1)), base.Cy, base.Dyu,
                         np.zeros((1, q)), elements)
    modes = _Modes(system)
    phases = (0, 1) + (0,) * (q - 2)  # one stuck (two on one mass: a singular constraint)
    assert modes.one is None and modes.library(phases) is None
    general = modes._build(phases, general=True)
    np.testing.assert_array_equal(modes._build(phases).Fz, general.Fz)


def test_a_pattern_whose_entries_a_mode_could_round_away_is_refused():
    """A spring 1e-15 of the others: some mode's rounding threshold would drop it, so
    the split is taken from each mode's matrices (reduced_form), not the pattern."""
    system = _system([1.0, 1.0, 1.0], [1e6, 1e6, 1e-9], [0.0] * 3, [0, 1], [2.0] * 2,
                     [1.0] * 2)
    modes = _Modes(system)
    assert modes.one is not None and modes.library((0, 0)).pattern is None


def test_a_stuck_mass_without_a_belt_is_held_exactly():
    """The input force on a friction's mass alone, every friction stuck: in closed form
    the constraint leaves the stuck masses' rows zero (``N0 + b (-(cw N0) / (cw b))``),
    so the mode holds both masses and has no input at all.  The general solve leaves
    rounding there instead (with 1.27 kg, ``b + b (-(b / b))`` is 2^-52 b in floats), and
    a threshold relative to ``Bm``'s own largest entry would keep it: the gathered mode
    has the exact zeros, and the pattern gives every mode's split."""
    system = _system([1.27, 2.0], [50.0, 60.0], [0.0, 0.0], [0, 1], [2.0, 2.0], [1.0, 1.0])
    modes = _Modes(system)
    lib = modes.library((0, 0))
    assert not lib.res_z.any() and not lib.res_nu.any() and lib.pattern is not None
    general = modes._build((0, 0), general=True)
    assert 0 < np.abs(general.Bm).max() < 1e-15  # the rounding the closed form removes
    fast = modes._build((0, 0))
    # states: positions 0, 1, velocities 2, 3, the frictions' stretches 4, 5
    assert not fast.Bm.any() and not fast.Am[2:4].any()  # both velocities held, no input
    red = lib.reduced((0, 0), fast.Bm, {})
    # the positions and stretches ramp from the held velocities (zero: they stay)
    assert red.held.tolist() == [2, 3] and red.ramp.tolist() == [0, 1, 4, 5]
    assert red.core.size == 0


def test_a_mass_stuck_to_a_belt_moves_with_it():
    """A friction whose slip is relative to a belt at twice the input's rate: stuck, the
    mass's acceleration is the belt's, ``v' = 2 du/dt`` (by hand: ``w = v - 2 u`` held at
    zero), exactly; the rest of its rows zero."""
    system = _system([3.0, 2.0], [50.0, 60.0], [0.0, 0.0], [0], [2.0], [1.0], belts=[2.0])
    lib = _Modes(system).library((0,))
    m = system.Bu.shape[1]
    assert not lib.res_z.any()
    expected = np.zeros_like(lib.res_nu)
    expected[0, m:2 * m] = 2.0  # the du/dt column(s) of nu = [u, du/dt, 1]
    np.testing.assert_array_equal(lib.res_nu, expected)
    general = _Modes(system)._build((0,), general=True)
    np.testing.assert_allclose(general.Bm[2], expected[0], rtol=0, atol=1e-15)


def test_the_engine_gives_the_general_builds_events_on_a_chain(monkeypatch):
    """Eight masses with friction at every node (48 states: the reduced forms), driven
    through stick and slip: the gathered modes give the general build's events."""
    import ve_circuits.timedomain.friction as friction

    n = 8
    system = _system([20.0] * n, [2e6] * n, [0.0] * (n - 1) + [500.0], list(range(n)),
                     [200.0] * n, [200.0] * n)
    t = np.linspace(0.0, 0.4, 41)
    u = (3000.0 * np.sin(2 * np.pi * 5 * t))[:, None]
    z0 = np.zeros(3 * n)
    assert _Modes(system).library((0,) * n).pattern is not None  # the forms from the rows
    runs = []
    for fast in (True, False):
        if not fast:
            monkeypatch.setattr(friction, "one_mass_frictions", lambda *a: None)
        runs.append(simulate_events(system, t, u, z0=z0))
    (a, b) = runs
    assert len(a.events) > 20
    assert [(e.name, e.after) for e in a.events] == [(e.name, e.after) for e in b.events]
    np.testing.assert_allclose([e.time for e in a.events], [e.time for e in b.events],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.z, b.z, rtol=0, atol=1e-12 * np.abs(b.z).max())


def test_property_the_padded_guards_and_tolerances_are_the_dense_ones():
    """A gathered mode's guards and their tolerances from its library's padded rows (a few
    entries each) are the dense formulas' on the solved mode, for a state and for a matrix
    of states (each column the vector's own, to the bit)."""
    from ve_circuits.timedomain.friction import _Run

    @settings(max_examples=30, deadline=None)
    @given(_chains(), st.integers(0, 2**32 - 1))
    def check(case, seed):
        system, tuples = case
        run = _Run(system, time_tol=1e-12, max_events=100, zeno_count=1000, zeno_span=1e-9)
        run.modes.forms = {}  # a large run's modes: gathered, rows of the library's
        rng = np.random.default_rng(seed)
        for phases in tuples:
            general = run.modes._build(phases, general=True)
            if run.modes(phases).rows is None:
                continue
            Z = rng.normal(size=(general.Gz.shape[1], 3)) * 10.0 ** rng.integers(-3, 4, 3)
            NU = rng.normal(size=(general.Gnu.shape[1], 3))
            aG, aN = np.abs(general.Gz), np.abs(general.Gnu)
            want = 1e-10 * (aG @ np.abs(Z) + aN @ np.abs(NU)) + 1e-13 * (
                np.outer(aG.max(axis=1, initial=0.0), np.abs(Z).max(axis=0))
                + np.outer(aN.max(axis=1, initial=0.0), np.abs(NU).max(axis=0))) + 1e-300
            got = run.tolerance(phases, Z, NU)
            assert run._moduli(phases)[0].ndim == 2  # (the padded rows' columns)
            np.testing.assert_allclose(got, want, rtol=1e-12)
            # and the guards themselves from the padded rows: the dense product's
            guards = run.guards(phases, Z, NU)
            scale = np.abs(general.Gz) @ np.abs(Z) + np.abs(general.Gnu) @ np.abs(NU)
            assert np.all(np.abs(guards - (general.Gz @ Z + general.Gnu @ NU)) <= 1e-14 * scale)
            for j in range(3):
                assert np.array_equal(run.tolerance(phases, Z[:, j], NU[:, j]), got[:, j])
                assert np.array_equal(run.guards(phases, Z[:, j], NU[:, j]), guards[:, j])

    check()
