"""Quiet grid steps of a large event system, many at once.

Between events a large network of :mod:`ve_circuits.timedomain.friction` stays in one
mode for many grid steps (a rod string slipping at every node through the middle of a
stroke).  Step by step, each costs the whole search of :meth:`_Run.step` (the modal
start, the propagation, the guards and their tolerances at both ends, the bounds of
every guard over the step): some thirty numpy calls for what is, in the reduced form of
:mod:`ve_circuits.timedomain.reducedmodes`, one linear recurrence.  Here a run of steps
is done at once:

* the held states stay, the ramps add ``h`` times their rates (a cumulative sum, the
  same additions in the same order), the core's modal coordinates follow ``xi' = e xi
  + tau phi1 b0 + tau^2 phi2 b1`` step after step, its inputs ``b0, b1`` of every step
  in one product a block;
* the guards at every step's start and end, their tolerances at the start (the run's
  own ``guards`` and ``tolerance``, on matrices: a guard's rounding band over a piece is
  its start's, as the step-by-step search takes it) and the bounds on their first and second
  derivatives over every step (:func:`~ve_circuits.timedomain.guardsearch.
  derivative_bounds`, as a :class:`~ve_circuits.timedomain.guardsearch.GuardPiece`'s) are
  matrices, one column a step;
* the steps up to the first one where a guard is below its tolerance at an end, or
  where the bounds cannot rule a dip out, are kept (their states, phases and the
  elements' exact work); that step and the rest go through the step-by-step search.

So the run takes exactly the decisions the step-by-step search takes (both prove each
kept step free of any event by the same bounds), on the same numbers to rounding.
Systems with viscous parts or power terms (whose work is an integral along the piece)
and grids that are not uniform are left to the step-by-step loop.
"""

from __future__ import annotations

import numpy as np

from ve_circuits.timedomain.guardsearch import derivative_bounds, dip_flags
from ve_circuits.timedomain.reducedmodes import slow_series

__all__ = ["FIRST_BLOCK", "LAST_BLOCK", "MOST_SKIPPED", "quiet_steps"]

#: Steps tried at once after an event (doubled while all pass, up to the largest).  A run
#: that fails part way has spent its steps after the failing one for nothing: the largest
#: block bounds that waste.  Measured 2026-12-25 (benchmarks/README.md, "Seventeenth
#: session"): the 100-node deviated string's quiet steps took 170-181 ms a stroke with
#: 512 (2,342 steps tried for 1,720 kept), 138-142 ms with 128 and 64.
FIRST_BLOCK, LAST_BLOCK = 8, 128

#: After a run whose first step already needed the search, the next this many tries are
#: left out, doubling while they keep failing at once (a stick wave's steps: each try is
#: a block's products for no step kept); any step kept starts again from none.
MOST_SKIPPED = 4


def quiet_steps(run, phases: tuple[int, ...], z: np.ndarray, h: float, u: np.ndarray,
                slopes: np.ndarray, i: int, count: int, Z: np.ndarray,
                W: np.ndarray) -> int:
    """Steps ``i .. i + count - 1`` (each ``h`` long) of ``run`` from ``z`` in the mode of
    ``phases`` while no guard can cross (module notes); their states go to ``Z[i + 1:]``
    and the elements' work, summed on, to ``W[i + 1:]``.  Returns how many were done (0:
    the first needs the search, or the mode has no reduced form)."""
    red = run._reduced(phases)
    if red is None or count <= 0:
        return 0
    m = u.shape[1]
    NU0 = np.vstack([u[i:i + count].T, slopes[i:i + count].T, np.ones((1, count))])
    DNU = np.vstack([slopes[i:i + count].T, np.zeros((m + 1, count))])
    Zs, Ze, XI, B0, B1, RATE = _propagate(run, red, phases, z, h, NU0, DNU)
    NUe = NU0 + h * DNU
    G0, Ge = run.guards(phases, Zs, NU0), run.guards(phases, Ze, NUe)
    tol0 = run.tolerance(phases, Zs, NU0)  # (a step's band is its start's, as step by step)
    slope, curve = _bounds(red, run.modes(phases), h, XI, B0, B1, RATE, DNU)
    bad = np.any(dip_flags(G0, Ge, slope, curve, h, tol0, tol0), axis=0)
    done = count if not bad.any() else int(np.argmax(bad))
    if done:
        Z[i + 1:i + 1 + done] = Ze[:, :done].T
        work = _work(run, phases, Zs[:, :done], Ze[:, :done])
        W[i + 1:i + 1 + done] = np.cumsum(np.vstack([W[i], work]), axis=0)[1:]
    return done


def _propagate(run, red, phases: tuple[int, ...], z: np.ndarray, h: float, NU0: np.ndarray,
               DNU: np.ndarray) -> tuple[np.ndarray, ...]:
    """The states at every step's start and end, the core's modal coordinates at the
    starts (and the last end), its modal inputs and the ramps' rates, step by step."""
    count = NU0.shape[1]
    zh = z[red.held]
    RATE = red.A_rh @ zh[:, None] + red.B_r @ NU0
    # the ramps: the same sums zr + h rate, in order, as step by step
    ZR = np.cumsum(np.hstack([z[red.ramp][:, None], h * RATE]), axis=1)
    Zs = np.empty((z.size, count))
    Ze = np.empty((z.size, count))
    Ze[red.held] = zh[:, None]
    Ze[red.ramp] = ZR[:, 1:]
    if red.core.size:
        F0 = red.A_ch @ zh[red.hc, None] + red.A_cr @ ZR[red.rc, :-1] + red.B_c @ NU0
        F1 = red.A_cr @ RATE[red.rc] + red.B_c @ DNU
        xi0, B0, B1 = red._modal((z[red.core], F0, F1))
        e, q1, q2 = red.kernels(h, run.phis.setdefault(phases, {}))
        XI = np.empty((red.core.size, count + 1), complex)
        XI[:, 0] = xi0
        for j in range(count):  # the recurrence of the exact step, as step by step
            XI[:, j + 1] = e * XI[:, j] + q1 * B0[:, j] + q2 * B1[:, j]
        Ze[red.core] = red.core_of(XI[:, 1:])
    else:
        XI = B0 = B1 = np.zeros((0, count + 1), complex)
    Zs[:, 0] = z
    Zs[:, 1:] = Ze[:, :-1]
    return Zs, Ze, XI, B0, B1, RATE


def _bounds(red, mode, h: float, XI: np.ndarray, B0: np.ndarray, B1: np.ndarray,
            RATE: np.ndarray, DNU: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on ``|g'|`` and ``|g''|`` of every guard over every step: the polynomial and
    modal terms of :meth:`ReducedForm.guard_piece` (its constant terms, which no bound
    needs, left out), a column a step."""
    count = DNU.shape[1]
    Gz = mode.Gz  # (gathered when asked, a large network's mode: once)
    poly = np.zeros((Gz.shape[0], count, 7))
    poly[:, :, 1] = Gz[:, red.ramp] @ RATE + mode.Gnu @ DNU
    if not red.core.size:
        return derivative_bounds(poly, np.zeros((poly.shape[0], 0)), np.zeros((0, count)),
                                 np.zeros(0, complex), h)
    lam = red.lam
    fast = np.abs(lam) * h >= 1e-3
    absc, cr, ci, slow, sr, si = red._modal_rows(Gz, fast, True)
    lf = lam[fast][:, None]
    beta = -B1[fast] / lf
    alpha = (beta - B0[fast]) / lf
    poly[:, :, 1] += cr @ beta.real - ci @ beta.imag
    if slow.size:  # the slow modes a guard reads (a friction's stretch: none)
        series = slow_series(lam[slow][:, None], XI[slow, :count], B0[slow], B1[slow])
        for k in range(1, 7):
            poly[:, :, k] += sr @ series[k].real - si @ series[k].imag
    return derivative_bounds(poly, absc, XI[fast, :count] - alpha, lam[fast], h)


def _work(run, phases: tuple[int, ...], Zs: np.ndarray, Ze: np.ndarray) -> np.ndarray:
    """The elements' exact work over every step (:meth:`_Run._exact_work`), a row a step."""
    return np.array([run._exact_work(phases, Zs[:, j], Ze[:, j])
                     for j in range(Zs.shape[1])])
