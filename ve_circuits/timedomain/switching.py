"""Piecewise-linear simulation of networks with one-way elements (valves, contacts).

A network with ``n`` switches (check valves, one-sided springs, a cavity that
can empty) is a different LTI network in each of its ``2^n`` switch states.
In each state ``x' = A x + B u``, ``y = C x + D u`` and every switch has a
*switching function* ``s = S x + T u``: a switch is on (valve open, contact
closed) exactly while ``s > 0``.  Check valves use ``s = dp - p_crack`` in
both states, so their flow ``s / R_open`` is continuous; contacts use the
penetration.

Between grid times the input is linear and each piece is propagated with the
exact first-order-hold kernel (:func:`ve_circuits.timedomain.lti.discretize_foh`),
so there is no step-size error inside a piece however stiff it is.  When a
switching function changes sign over a step, the switching instant is found by
Brent's method on the exact propagated ``s(t)`` to ``time_tol`` seconds; the
state at that instant is carried into the new switch state unchanged (the
state vector is the same physical quantities in every switch state), and the
other switches are re-checked there (one switch may open another).

Limitation: a switching function that goes positive and back within one grid
step is not seen; the grid must resolve the switching function's wiggles (not
the network's fast decays, which the kernel handles exactly).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ve_circuits.numerics.kernels import eigen_form, foh_step, modal_factors, phi12, step_classes
from ve_circuits.timedomain.lti import discretize_foh

__all__ = [
    "SwitchEvent",
    "SwitchedMode",
    "SwitchedResponse",
    "SwitchedSystem",
    "periodic_switched",
    "simulate_switched",
    "tabulate",
]

State = tuple[bool, ...]


@dataclass(frozen=True)
class SwitchedMode:
    """One LTI piece: ``x' = A x + B u``, ``y = C x + D u``, switching ``s = S x + T u``."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    S: np.ndarray
    T: np.ndarray


@dataclass(frozen=True)
class SwitchedSystem:
    """A piecewise-linear system: one :class:`SwitchedMode` per tuple of switch states.

    ``names`` name the switches (``"standing valve"``); ``modes[on]`` with
    ``on`` a tuple of booleans (True: open / in contact).
    """

    names: tuple[str, ...]
    modes: Mapping[State, SwitchedMode]

    @property
    def order(self) -> int:
        return next(iter(self.modes.values())).A.shape[0]


def tabulate(names: tuple[str, ...], build: Callable[[State], SwitchedMode]) -> SwitchedSystem:
    """The system whose mode for switch states ``on`` is ``build(on)`` (all ``2^n`` built)."""
    modes = {on: build(on) for on in itertools.product((False, True), repeat=len(names))}
    return SwitchedSystem(tuple(names), modes)


@dataclass(frozen=True)
class SwitchEvent:
    """Switch ``index`` (named ``name``) turned ``on`` (True) or off at ``time``."""

    time: float
    index: int
    name: str
    on: bool


@dataclass(frozen=True)
class SwitchedResponse:
    """States ``x`` (N, n), outputs ``y`` (N, p) and switch states ``on`` (N, k) on grid ``t``."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    on: np.ndarray
    events: tuple[SwitchEvent, ...]


# Partial steps (root finding, the rest of a step after a switch) use the
# eigen form of the same exact FOH solution when the eigenvectors are this well
# conditioned (error ~ cond(V) ulps); otherwise the Van Loan exponential.
_EIGEN_COND_LIMIT = 1e6


def _balanced_eigen_form(A: np.ndarray):
    """``(lam, V, V^-1, kappa)`` of ``A`` from its diagonally balanced form.

    A rod string's states mix newtons and metres per second (stiffnesses of
    1e6 N/m): the eigenvectors of ``A`` itself are badly scaled (cond_1 past
    1e6 at 80 segments, so every partial step fell back to an exponential of the
    whole mode), those of ``T^-1 A T`` are not (cond ~1e3); ``kappa`` is the
    balanced one, the error of the eigen form in the balanced coordinates.
    """
    import scipy.linalg as sla

    Ab, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    form = eigen_form(Ab)
    if form is None:
        return None
    lam, Vb, Wb, kappa = form
    return lam, scale[:, None] * Vb, Wb / scale[None, :], kappa


class _Stepper:
    """Exact propagation of one mode over a (partial) step, with cached full steps."""

    def __init__(self, system: SwitchedSystem, time_tol: float) -> None:
        self.system = system
        self.time_tol = time_tol
        self.cache: dict[tuple[State, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.eigen: dict[State, tuple[np.ndarray, ...] | None] = {}
        self.forms: dict[State, tuple | None] = {}

    def propagate(self, on: State, x: np.ndarray, u0: np.ndarray, u1: np.ndarray,
                  h: float) -> np.ndarray:
        key = (on, h)
        if key not in self.cache:
            mode = self.system.modes[on]
            self.cache[key] = tuple(discretize_foh(mode.A, mode.B, h))
        Ad, B0, B1 = self.cache[key]
        return Ad @ x + B0 @ u0 + B1 @ u1

    def _eigen(self, on: State) -> tuple[np.ndarray, ...] | None:
        if on not in self.eigen:
            mode = self.system.modes[on]
            form = _balanced_eigen_form(mode.A) if mode.A.size else None
            self.forms[on] = form
            if form is None or form[3] > _EIGEN_COND_LIMIT:
                self.eigen[on] = None
            else:
                lam, V, W, _ = form
                self.eigen[on] = (lam, V, W, W @ mode.B)
        return self.eigen[on]

    def _foh_once(self, on: State, h: float):
        """The FOH matrices of a partial step when the eigen form is not trusted at every
        length: as :func:`discretize_foh` decides, but from the decomposition computed once
        for this mode (it used to be recomputed, with its inverse, for every partial step:
        3 eigen decompositions and inverses of a 160-state mode per switch)."""
        mode = self.system.modes[on]
        form = self.forms.get(on)
        modal = modal_factors(mode.A, h, eigen=form) if form is not None else None
        return foh_step(mode.A, mode.B, h, modal)

    def propagate_once(self, on: State, x: np.ndarray, u0: np.ndarray, u1: np.ndarray,
                       h: float) -> np.ndarray:
        if h <= 0:
            return x
        form = self._eigen(on)
        if form is None:
            Ad, B0, B1 = self._foh_once(on, h)
            return Ad @ x + B0 @ u0 + B1 @ u1
        lam, V, W, WB = form
        z = lam * h
        p1, p2 = phi12(z)
        xi = np.exp(z) * (W @ x) + h * (p1 - p2) * (WB @ u0) + h * p2 * (WB @ u1)
        return (V @ xi).real


def _violation(mode: SwitchedMode, on: State, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """> 0 where a switch must flip: ``s > 0`` while off, ``s <= 0`` while on."""
    s = mode.S @ x + mode.T @ u
    sign = np.where(np.array(on, dtype=bool), -1.0, 1.0)
    v = sign * s
    # an on switch at exactly s = 0 turns off; an off switch at s = 0 stays off
    return np.where(np.array(on, dtype=bool) & (s == 0), np.inf, v)


def consistent_state(system: SwitchedSystem, on: State, x: np.ndarray, u: np.ndarray,
                     *, where: float) -> State:
    """Flip violated switches one at a time until none is violated (at most ``2^n`` flips)."""
    seen = {on}
    for _ in range(2 ** len(on) + 1):
        v = _violation(system.modes[on], on, x, u)
        if not np.any(v > 0):
            return on
        k = int(np.argmax(v))
        on = tuple(not o if i == k else o for i, o in enumerate(on))
        if on in seen:
            break
        seen.add(on)
    raise ValueError(f"no consistent switch state at t = {where:.9g} s: the switches "
                     f"{', '.join(system.names)} keep flipping each other (check the valve "
                     "directions and opening pressures)")


def _first_crossing(stepper: _Stepper, on: State, x: np.ndarray, u0: np.ndarray,
                    u1: np.ndarray, h: float, v_end: np.ndarray) -> tuple[float, np.ndarray]:
    """Earliest ``tau`` in ``(0, h]`` where a violated switch crosses, and the switches there."""
    from scipy.optimize import brentq  # here: every netlist reaches this module (has_valves)

    mode = stepper.system.modes[on]
    sign = np.where(np.array(on, dtype=bool), -1.0, 1.0)

    def s_at(tau: float, k: int) -> float:
        ut = u0 + (u1 - u0) * (tau / h)
        xt = stepper.propagate_once(on, x, u0, ut, tau)
        return float(sign[k] * (mode.S[k] @ xt + mode.T[k] @ ut))

    best = h
    for k in np.flatnonzero(v_end > 0):
        lo_value = float(sign[k] * (mode.S[k] @ x + mode.T[k] @ u0))
        if lo_value > 0:  # already violated at the start: flip at once
            return 0.0, np.array([k])
        if math.isinf(v_end[k]):
            continue
        if s_at(h, int(k)) <= 0:  # marginal: the two exact forms differ in the last bits
            continue
        root = brentq(s_at, 0.0, h, args=(int(k),), xtol=stepper.time_tol,
                      rtol=4 * np.finfo(float).eps)
        best = min(best, root)
    tau = min(h, best + stepper.time_tol)  # just past the crossing: the new state holds there
    return tau, np.flatnonzero(v_end > 0)


def _check(system: SwitchedSystem, t: np.ndarray, u: np.ndarray, x0: np.ndarray) -> None:
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
        raise ValueError("t must be a finite, strictly increasing grid of at least 2 samples")
    m = next(iter(system.modes.values())).B.shape[1]
    if u.shape != (t.size, m) or not np.all(np.isfinite(u)):
        raise ValueError(f"u must be finite with shape (len(t), {m}), got {u.shape}")
    if x0.shape != (system.order,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be finite with shape ({system.order},)")


def simulate_switched(system: SwitchedSystem, t: np.ndarray, u: np.ndarray, *, x0: np.ndarray,
                      time_tol: float = 1e-9, max_switches_per_step: int = 64,
                      on0: State | None = None) -> SwitchedResponse:
    """Simulate a piecewise-linear system on grid ``t`` with inputs ``u`` linear between samples.

    Parameters
    ----------
    system : SwitchedSystem
    t : ndarray, shape (N,)
        Strictly increasing output grid [s].
    u : ndarray, shape (N, m)
        Input samples (linear in between).
    x0 : ndarray, shape (n,)
        State at ``t[0]``.
    time_tol : float
        Switching instants are located to this many seconds (Brent's method).
    max_switches_per_step : int
        More switches than this inside one step is reported as chattering.
    on0 : tuple of bool, optional
        Initial switch states; by default the consistent state reached from all off.

    Examples
    --------
    A mass falling under gravity from 1 m onto a stiff one-sided spring bounces back:

    >>> m, k, g = 1.0, 1e4, 9.81
    >>> def build(on):
    ...     kk = k if on[0] else 0.0
    ...     A = np.array([[0.0, 1.0], [-kk / m, 0.0]]); B = np.array([[0.0], [-g]])
    ...     return SwitchedMode(A, B, np.eye(2), np.zeros((2, 1)), np.array([[-1.0, 0.0]]),
    ...                         np.zeros((1, 1)))
    >>> ball = tabulate(("contact",), build)
    >>> t = np.linspace(0.0, 1.0, 201)
    >>> r = simulate_switched(ball, t, np.ones((201, 1)), x0=np.array([1.0, 0.0]))
    >>> print(f"{r.events[0].time:.6f}", f"{math.sqrt(2 / g):.6f}")
    0.451524 0.451524
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    x = np.asarray(x0, dtype=float).copy()
    _check(system, t, u, x)
    if not (time_tol > 0):
        raise ValueError("time_tol must be > 0")
    return _run(_Stepper(system, time_tol), t, u, x, on0, max_switches_per_step)


def _run(stepper: _Stepper, t: np.ndarray, u: np.ndarray, x: np.ndarray, on0: State | None,
         limit: int) -> SwitchedResponse:
    system = stepper.system
    on = consistent_state(system, on0 or (False,) * len(system.names), x, u[0], where=t[0])
    X = np.empty((t.size, x.size))
    ON = np.empty((t.size, len(on)), dtype=bool)
    X[0], ON[0] = x, on
    # a run that carries on from given switch states (after an input's jump): what the
    # jump switched at t[0] is an event too
    events: list[SwitchEvent] = [SwitchEvent(float(t[0]), k, system.names[k], b)
                                 for k, (a, b) in enumerate(zip(on0 or on, on, strict=True))
                                 if a != b]
    ends = t[1:].copy()
    steps = np.diff(t)
    if np.ptp(steps) <= 1e-12 * steps.mean():  # a uniform grid: one kernel per switch state
        steps[:] = steps.mean()
    else:
        # steps equal but for the rounding of long grids' times (1e7 steps of 1e-6 s take
        # hundreds of values 1e-8 apart): one kernel per class of equal steps, as the LTI
        # engines do (each value was an exponential of its own)
        reps, key = step_classes(t)
        steps = np.full(steps.size, reps[0]) if key is None else reps[key]
    clock = _Clock(t.size - 1)
    i, block = 0, _BLOCK_MIN
    while i < t.size - 1:
        # runs of steps with no switch, the switching functions checked at once
        done = _quiet_steps(stepper, on, x, steps[i:i + block], u[i:i + block + 1], X[i + 1:])
        ON[i + 1:i + 1 + done] = on
        if done:
            x = X[i + done].copy()
            i += done
            clock.tick(i)
        block = min(2 * block, _BLOCK_MAX) if done == block else _BLOCK_MIN
        if i == t.size - 1:
            break
        x, on = _step(stepper, on, x, ends[i] - steps[i], steps[i], u[i], u[i + 1], events,
                      limit)
        X[i + 1], ON[i + 1] = x, on
        i += 1
        clock.tick(i)
    Y = np.empty((t.size, next(iter(system.modes.values())).C.shape[0]))
    codes = ON @ (1 << np.arange(ON.shape[1]))  # each row's switch states as one integer
    for code in np.unique(codes).tolist():  # (a set of row tuples: ~5 s at 1e7 rows)
        rows = np.flatnonzero(codes == code)
        mode = system.modes[tuple(bool(b) for b in ON[rows[0]])]
        Y[rows] = X[rows] @ mode.C.T + u[rows] @ mode.D.T
    return SwitchedResponse(t, X, Y, ON, tuple(events))


# Steps run at once between switches: from _BLOCK_MIN after a switch, doubling to _BLOCK_MAX.
_BLOCK_MIN, _BLOCK_MAX = 16, 4096
# A switching function within this many ulps of its scale of zero is left to _step's own test.
_SIGN_MARGIN = 64 * np.finfo(float).eps


def _quiet_steps(stepper: _Stepper, on: State, x: np.ndarray, hs: np.ndarray, u: np.ndarray,
                 out: np.ndarray) -> int:
    """Run full steps of mode ``on`` from ``x`` while no switch is due; their count.

    Each step is :meth:`_Stepper.propagate`'s own ``Ad x + B0 u0 + B1 u1`` (the same
    numbers as step by step); then the switching functions at all the step ends are
    evaluated at once, and the steps up to the first that would switch, or whose switching
    function is within rounding of 0, are kept in ``out`` (the rest go through
    :func:`_step`).  Python's cost per step falls from the step-by-step tests (~80 us) to
    the three products.
    """
    k = u.shape[0] - 1
    if k <= 0:
        return 0
    mode = stepper.system.modes[on]
    lengths, which = np.unique(hs, return_inverse=True)  # few: rounding of the grid's times
    for h in lengths.tolist():
        if (on, h) not in stepper.cache:
            stepper.cache[(on, h)] = tuple(discretize_foh(mode.A, mode.B, h))
    mats = [stepper.cache[(on, h)] for h in lengths.tolist()]
    xs = out[:k]
    xk = x
    if xs.shape[1] == 0:  # no states (a valve between sources and resistances)
        pass
    elif u.shape[1] == 1:
        # one input: B0 @ u[j] is one product per entry, the same numbers formed for all j
        # at once (and so for B1); the sum keeps _Stepper.propagate's order
        Ads = [m[0] for m in mats]
        f0 = u[:-1] * np.stack([m[1][:, 0] for m in mats])[which]
        f1 = u[1:] * np.stack([m[2][:, 0] for m in mats])[which]
        for j, w in enumerate(which.tolist()):
            xk = Ads[w] @ xk + f0[j] + f1[j]
            xs[j] = xk
    else:
        for j, w in enumerate(which.tolist()):
            Ad, B0, B1 = mats[w]
            xk = Ad @ xk + B0 @ u[j] + B1 @ u[j + 1]
            xs[j] = xk
    mode = stepper.system.modes[on]
    s = xs @ mode.S.T + u[1:] @ mode.T.T
    scale = np.abs(xs) @ np.abs(mode.S).T + np.abs(u[1:]) @ np.abs(mode.T).T
    same = np.all(((s > 0) == np.array(on, dtype=bool)) & (np.abs(s) > _SIGN_MARGIN * scale),
                  axis=1)
    return k if same.all() else int(np.argmin(same))


class _Clock:
    """Prices a run from its first steps (:func:`ve_circuits.budget.check_time`): a run the
    time budget cannot finish stops early, naming its estimate, not at the deadline."""

    def __init__(self, total: int) -> None:
        import time

        self.total, self.start, self.checked = total, time.perf_counter(), False

    def tick(self, done: int) -> None:
        if self.checked or done < min(self.total, _PRICE_AFTER):
            return
        import time

        from ve_circuits.budget import check_time

        self.checked = True
        spent = time.perf_counter() - self.start
        estimate = spent * self.total / max(done, 1)
        check_time(estimate - spent, what=(
            f"the switching simulation ({self.total:,} steps at {1e6 * spent / done:.3g} us "
            f"a step, measured on its first {done:,})"),
            advice="a larger --dt, a shorter --t-end, or a longer --time-limit")


# Steps after which a run is priced (the first blocks, switches included, as they come).
_PRICE_AFTER = 20_000


def _step(stepper: _Stepper, on: State, x: np.ndarray, t0: float, h: float, u0: np.ndarray,
          u1: np.ndarray, events: list[SwitchEvent], limit: int) -> tuple[np.ndarray, State]:
    """Advance one grid step of length ``h``, switching as the switching functions demand."""
    system = stepper.system
    t1, full = t0 + h, True
    for _ in range(limit):
        x_end = (stepper.propagate if full else stepper.propagate_once)(on, x, u0, u1, h)
        mode = system.modes[on]
        if tuple((mode.S @ x_end + mode.T @ u1 > 0).tolist()) == on:  # nothing to switch
            return x_end, on
        v_end = _violation(mode, on, x_end, u1)
        tau, _ = _first_crossing(stepper, on, x, u0, u1, h, v_end)
        ut = u0 + (u1 - u0) * (tau / h)
        x = stepper.propagate_once(on, x, u0, ut, tau) if tau > 0 else x
        new = consistent_state(system, on, x, ut, where=t0 + tau)
        when = t0 + tau
        for k, (a, b) in enumerate(zip(on, new, strict=True)):
            if a != b:
                events.append(SwitchEvent(when, k, system.names[k], b))
        on, t0, u0, h, full = new, when, ut, t1 - when, False
        if h <= 0:
            return x, on
    raise ValueError(f"more than {limit} switches between t = {t0:.9g} s and {t1:.9g} s "
                     "(chattering): refine the grid or give the valves an open resistance")


def periodic_switched(system: SwitchedSystem, t: np.ndarray, u: np.ndarray, *,
                      x0: np.ndarray, tol: float = 1e-8, max_periods: int = 200,
                      time_tol: float = 1e-9,
                      advice: str = "max_periods= in Python") -> tuple[SwitchedResponse, int]:
    """Periodic steady state by repeating the period ``t[0]..t[-1]`` until the state repeats.

    ``u`` must be periodic (``u[-1] == u[0]``).  Converged when the state at
    the end of a period differs from its start by less than ``tol`` times the
    state's range over the period (each state scaled on its own).  Returns the
    last period's response and the number of periods run.  ``advice``: how the caller
    gives more periods, in the refusal
    (:func:`~ve_circuits.timedomain.periodicity.no_steady_state`).
    """
    u = np.asarray(u, dtype=float)
    if not np.allclose(u[-1], u[0], rtol=1e-12, atol=1e-12 * (np.abs(u).max() + 1)):
        raise ValueError("periodic steady state needs u[-1] == u[0]")
    t = np.asarray(t, dtype=float)
    x = np.asarray(x0, dtype=float)
    _check(system, t, u, x)
    stepper = _Stepper(system, time_tol)
    from ve_circuits.timedomain.periodicity import check_max_periods, period_change

    max_periods = check_max_periods(max_periods)
    on, changes = None, []
    for period in range(1, max_periods + 1):
        r = _run(stepper, t, u, x, on, 64)
        change = period_change(r.x)
        x, on = r.x[-1], tuple(bool(b) for b in r.on[-1])
        changes.append(change)
        if change < tol:
            return r, period
    from ve_circuits.timedomain.periodicity import no_steady_state

    raise no_steady_state(changes, tol, advice=advice)
