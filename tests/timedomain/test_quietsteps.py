"""Quiet grid steps many at once (timedomain/quietsteps.py) against the step-by-step
search of timedomain/friction.py: the same events, states and work on chains of masses
with Coulomb friction (large systems: the reduced forms), driven through stick and slip,
with a dip and back inside one step among the quiet ones.

The chain is written out here: masses on springs, a ground spring at the top, a force
on the first mass, a dashpot to ground on the last; states the positions, then the
velocities; a friction to ground on some masses."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ve_circuits.timedomain.friction as friction
from ve_circuits.timedomain.friction import EventSystem, Nonlinear, simulate_events


def _chain(masses, springs, where, forces, *, end_damping=50.0, rate=0.0) -> EventSystem:
    n, q = len(masses), len(where)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    for i in range(n):
        left, right = springs[i], springs[i + 1] if i + 1 < n else 0.0
        A[n + i, i] = -(left + right) / masses[i]
        if i:
            A[n + i, i - 1] = left / masses[i]
        if i + 1 < n:
            A[n + i, i + 1] = right / masses[i]
        A[n + i, n + i] = -rate  # a dashpot to ground in proportion to the mass
    A[2 * n - 1, 2 * n - 1] -= end_damping / masses[-1]
    Bu = np.zeros((2 * n, 1))
    Bu[n, 0] = 1.0 / masses[0]
    Bf, Cw = np.zeros((2 * n, q)), np.zeros((q, 2 * n))
    for j, i in enumerate(where):
        Bf[n + i, j] = 1.0 / masses[i]
        Cw[j, n + i] = 1.0
    elements = tuple(Nonlinear(f"Y{i}", "friction", fs=f, fk=f)
                     for i, f in zip(where, forces, strict=True))
    return EventSystem(A, Bu, Bf, Cw, np.zeros((q, 1)), np.eye(2 * n), np.zeros((2 * n, 1)),
                       np.zeros((2 * n, q)), elements)


def _both(monkeypatch, record, system, t, u):
    """The run with quiet steps (and how many it took at once), and without (``record``:
    the ``record_returns`` fixture's recorder)."""
    real = friction.quiet_steps
    taken = record(monkeypatch, friction, "quiet_steps")
    fast = simulate_events(system, t, u, z0=np.zeros(system.A.shape[0] + len(system.elements)))
    monkeypatch.setattr(friction, "quiet_steps", lambda *a, **k: 0)
    slow = simulate_events(system, t, u, z0=np.zeros(system.A.shape[0] + len(system.elements)))
    monkeypatch.setattr(friction, "quiet_steps", real)
    return fast, slow, sum(taken)


def _same(fast, slow) -> None:
    assert [(e.name, e.before, e.after) for e in fast.events] == \
        [(e.name, e.before, e.after) for e in slow.events]
    np.testing.assert_allclose([e.time for e in fast.events], [e.time for e in slow.events],
                               rtol=0, atol=1e-9)
    scale = np.abs(slow.z).max(axis=0) + 1e-300
    assert np.max(np.abs(fast.z - slow.z) / scale) < 1e-9
    np.testing.assert_allclose(fast.dissipated, slow.dissipated, rtol=1e-9,
                               atol=1e-12 * np.abs(slow.dissipated).max())


def test_a_driven_chain_gives_the_step_by_step_events_states_and_work(
        monkeypatch, record_returns):
    n = 9  # 18 states and the stretches: past _REDUCED_STATES, the reduced forms
    system = _chain([20.0] * n, [4e5] * n, [2, 4, 6, 8], [150.0, 120.0, 90.0, 60.0])
    t = np.linspace(0.0, 2.0, 801)
    u = (2500.0 * np.sin(2 * np.pi * 1.5 * t))[:, None]
    fast, slow, taken = _both(monkeypatch, record_returns, system, t, u)
    assert len(slow.events) > 20 and taken > 300  # stick and slip, and long quiet runs
    _same(fast, slow)


def test_a_dip_and_back_inside_one_step_among_quiet_ones_is_not_lost(
        monkeypatch, record_returns):
    # a light mass on a soft spring rings at 100 rad/s (2 rad a step of 0.02 s), damped,
    # kicked by steps of the drive: its velocity passes zero and comes back inside single
    # steps (the same sign at both ends: the step-end guards alone would see nothing)
    # between stretches of quiet steps
    system = _chain([1.0] + [30.0] * 8, [1e4] + [2e5] * 8, [0], [3.0], rate=10.0)
    t = np.linspace(0.0, 4.0, 201)
    u = (100.0 * (1 + 0.5 * np.sin(2 * np.pi * 0.25 * t)) + 100.0 * (t > 1.0)
         - 100.0 * (t > 2.5))[:, None]
    fast, slow, taken = _both(monkeypatch, record_returns, system, t, u)
    w, h = slow.w[:, 0], t[1]
    inside = [e for e in slow.events
              if np.sign(w[int(e.time // h)]) == np.sign(w[int(e.time // h) + 1]) != 0]
    assert len(inside) >= 10 and taken >= 40
    _same(fast, slow)


def test_a_chain_with_a_two_sided_stop_and_no_inputs_gives_the_step_by_step_run(
        monkeypatch, record_returns):
    # a stop's contact energy is the work of its steps too; and a system without inputs
    n = 9
    base = _chain([10.0] * n, [2e5] * n, [1, 4], [30.0, 20.0], rate=0.5)
    Bf = np.hstack([base.Bf, np.zeros((2 * n, 1))])
    Cw = np.vstack([base.Cw, np.zeros((1, 2 * n))])
    Bf[n + 6, 2], Cw[2, n + 6] = 0.1, 1.0
    stop = Nonlinear("G6", "stop", k=5e5, gap=0.002, sides=2)
    system = EventSystem(base.A, base.Bu, Bf, Cw, np.zeros((3, 1)), base.Cy, base.Dyu,
                         np.zeros((2 * n, 3)), (*base.elements, stop))
    t = np.linspace(0.0, 3.0, 601)
    fast, slow, taken = _both(monkeypatch, record_returns, system, t,
                              (2000.0 * np.sin(2 * np.pi * t))[:, None])
    assert sum(e.name == "G6" for e in slow.events) > 20 and taken > 100
    _same(fast, slow)
    free = EventSystem(base.A, np.zeros((2 * n, 0)), base.Bf, base.Cw, np.zeros((2, 0)),
                       base.Cy, np.zeros((2 * n, 0)), base.Dyf, base.elements)
    z0 = np.zeros(2 * n + 2)
    z0[0] = 0.01  # released from a stretch
    runs = []
    for patch in (False, True):
        if patch:
            monkeypatch.setattr(friction, "quiet_steps", lambda *a, **k: 0)
        runs.append(simulate_events(free, t, np.zeros((t.size, 0)), z0=z0))
    assert len(runs[1].events) > 50
    _same(*runs)


# (the recorder is stateless: each example patches through its own _Patch)
@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**32 - 1))
def test_property_random_chains_give_the_step_by_step_run(record_returns, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 12))
    where = sorted(rng.choice(n, size=int(rng.integers(1, n)), replace=False).tolist())
    system = _chain(rng.uniform(5, 50, n).tolist(), rng.uniform(1e4, 1e6, n).tolist(), where,
                    rng.uniform(5, 300, len(where)).tolist())
    t = np.linspace(0.0, 1.0, 301)
    u = (rng.uniform(200, 3000) * np.sin(2 * np.pi * rng.uniform(0.5, 4) * t))[:, None]
    with _Patch() as patch:
        fast, slow, _ = _both(patch, record_returns, system, t, u)
    _same(fast, slow)


class _Patch:
    """pytest's monkeypatch for a hypothesis example (a fixture is not reset between them)."""

    def __enter__(self):
        from _pytest.monkeypatch import MonkeyPatch

        self.patch = MonkeyPatch()
        return self.patch

    def __exit__(self, *exc):
        self.patch.undo()
        return False


def test_tries_that_keep_no_step_are_left_out_doubling_and_blocks_stay_bounded(monkeypatch):
    """The loop's schedule of quiet tries (friction._loop): after a try whose first step
    already needs the search, the next 1, 2, 4, then at most MOST_SKIPPED tries are left
    out (steps with nothing flagged that go through the search without a try); any step
    kept starts again from none; no try is longer than LAST_BLOCK.  Read from the calls
    themselves on the driven chain (stick waves and long quiet runs)."""
    from ve_circuits.timedomain.quietsteps import LAST_BLOCK, MOST_SKIPPED

    calls, flagged = [], []
    real, step = friction.quiet_steps, friction._Run.step

    def spy(run, phases, z, h, u, slopes, i, count, Z, W):
        done = real(run, phases, z, h, u, slopes, i, count, Z, W)
        calls.append((i, count, done))
        return done

    def stepping(self, phases, z, t0, h, nu0, dnu):
        got = step(self, phases, z, t0, h, nu0, dnu)
        flagged.append((round(t0 / h), self.flagged))
        return got

    monkeypatch.setattr(friction, "quiet_steps", spy)
    monkeypatch.setattr(friction._Run, "step", stepping)
    n = 9
    system = _chain([20.0] * n, [4e5] * n, [2, 4, 6, 8], [150.0, 120.0, 90.0, 60.0])
    t = np.linspace(0.0, 2.0, 801)
    u = (2500.0 * np.sin(2 * np.pi * 1.5 * t))[:, None]
    simulate_events(system, t, u, z0=np.zeros(2 * n + 4))
    assert max(count for _, count, _ in calls) <= LAST_BLOCK
    unflagged = {i for i, f in flagged if not f}
    failed_runs = 0
    skip = 0
    for (i, _, done), (j, _, _) in pairwise(calls):
        if done:
            skip = 0
            continue
        skip = min(2 * skip, MOST_SKIPPED) if skip else 1
        failed_runs += skip > 1
        # the steps after i that had nothing flagged, before the next try: the ones left out
        left_out = [k for k in range(i, j) if k in unflagged]
        assert len(left_out) >= skip, (i, j, skip, left_out)
    assert failed_runs >= 1  # the case meets tries that fail one after another
