"""The periodic steady state of a netlist with smooth nonlinear elements (``simulate
--periodic``): shooting.

The state after one period from ``z``, ``phi(z)``, is one run of the smooth engine.  The
periodic state solves ``phi(z) = z``; Newton's method on it, from the state one period
after the initial one, with the Jacobian ``dphi/dz - I`` by forward differences (one run
per state, step ``1e-6`` of each state's size over the period), and each step halved
until the residual falls.  It stops when every state returns to within ``tol`` of its
range over the period.  Refused, with the reason: sources that do not repeat with the
period; a singular ``dphi/dz - I`` (a lossless network, or a free mode such as a mass
with no spring: no isolated periodic state); no convergence; more than
:data:`MAX_SHOOTING_STATES` states (each Newton step costs a run per state).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import Netlist
from ve_circuits.timedomain.periodicity import state_scale

__all__ = ["MAX_SHOOTING_STATES", "periodic_smooth"]

MAX_SHOOTING_STATES = 40  #: more states are refused (a Newton step is a run per state)
_FD_STEP = 1e-6


def _waves(numeric: Netlist, inputs, period: float, dt: float) -> dict:
    """The sources' waveforms (``inputs`` replacing theirs; a ``CSV(...)`` source read
    repeated), refused when one does not repeat with ``period`` (on a grid and one
    period on)."""
    from ve_circuits.timedomain.sources import refuse_unrepeating, source_waves

    waves = source_waves(numeric, [e.name for e in numeric.sources], inputs, t_end=period,
                         dt=dt, periodic=True)
    grid = np.linspace(0.0, period, 257)[1:]  # from just after 0: a DC step starts at 0
    refuse_unrepeating(list(waves.items()), period, grid)
    return waves


def periodic_smooth(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                    period: float, dt: float | None = None,
                    values: Mapping[str, object] | None = None, tol: float = 1e-8,
                    max_newton: int = 12, inputs: Mapping[str, object] | None = None):
    """The periodic steady state over one period ``[0, T]`` (shooting; module docstring).

    Returns a :class:`~ve_circuits.timedomain.netsmooth.SmoothResponse` whose ``engine``
    says how the state was found (Newton steps, runs, the closing residual); its last
    sample is the first of the next period.  ``inputs``: waveforms replacing the
    sources' own, as :func:`~ve_circuits.timedomain.netsmooth.simulate_smooth` takes them.

    Raises
    ------
    AnalysisError
        As ``simulate_smooth``; sources that do not repeat; no isolated periodic state; no
        convergence in ``max_newton`` steps; too many states.

    Examples
    --------
    A gas chamber filled by a pulsing flow and drained by a leak: its volume returns
    after one period.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nQ1 a 0 SIN(1e-5 1e-5 1)\\n"
    ...                     "C1 a V=1e-3 p0=0\\nR1 a 0 1e9")
    >>> r = periodic_smooth(net, outputs=["p(a)"], period=1.0, dt=1e-2)
    >>> bool(abs(r.z[-1] - r.z[0]).max() < 1e-9 * r.z.max()), "Floquet" in r.engine
    (True, True)
    """
    from ve_circuits.timedomain.netsmooth import simulate_smooth

    period = float(period)
    if not (np.isfinite(period) and period > 0):
        raise AnalysisError(f"the period must be a positive time, got {period:g} s")
    numeric = netlist.numeric(values)
    step = float(dt) if dt is not None else period / 1000
    waves = _waves(numeric, inputs, period, step)
    first = simulate_smooth(numeric, outputs=[], t_end=period, dt=step, inputs=waves)
    n = first.z.shape[1]
    if n > MAX_SHOOTING_STATES:
        raise AnalysisError(f"--periodic of smooth kinds: {n} states (at most "
                            f"{MAX_SHOOTING_STATES}: each Newton step is a run per state)")
    scale = state_scale(first.z)
    period_map = _one_period(numeric, first.t, waves)
    free, expand = _over_free_states(numeric, first.z[-1], waves, period, step)
    scale = scale[free]

    def phi(y: np.ndarray) -> np.ndarray:  # the period map over the free states
        return period_map(expand(y))[free]

    y, runs, jac = expand(first.z[-1][free])[free], 2, None
    f = phi(y) - y
    for k in range(max_newton + 1):
        if np.max(np.abs(f) / scale) <= tol:
            break
        if k == max_newton:
            raise AnalysisError(f"no periodic steady state: Newton's method on the state "
                                f"after one period did not converge in {max_newton} steps "
                                f"(residual {np.max(np.abs(f) / scale):.3g} of the range)")
        jac = _jacobian(phi, y, f, scale)
        y, f, used = _newton_step(phi, jac, y, f, scale)
        runs += used + free.size
    if jac is None:
        jac = _jacobian(phi, y, f, scale)
        runs += free.size
    z = expand(y)
    multiplier = float(np.max(np.abs(np.linalg.eigvals(jac + np.eye(free.size)))))
    if multiplier >= 1 - 1e-6:
        raise AnalysisError(
            f"the periodic solution found is not a steady state: a Floquet multiplier of "
            f"size {multiplier:.6g} (>= 1), so the response from rest does not settle onto it "
            "(an undamped or unstable network, or a quantity the network conserves, such as "
            "the liquid shut in between a plunger and a gas chamber, which the start sets); "
            "add damping or a leak, or simulate the transient without --periodic")
    start = _with_displacements(numeric, outputs, first.states, z, period, step, waves)
    final = simulate_smooth(numeric, outputs=outputs, t_end=period, dt=step, z0=start,
                            inputs=waves)
    said = (f"; periodic steady state by shooting: Newton on z(T) = z(0), {k} steps, {runs} "
            f"runs of one period, the state returns to {np.max(np.abs(f) / scale):.2g} of "
            f"its range; largest Floquet multiplier {multiplier:.3g} (attracting)")
    return replace(final, engine=final.engine + said)


def _with_displacements(numeric: Netlist, outputs, states: tuple[str, ...], z: np.ndarray,
                        period: float, step: float, waves: dict) -> np.ndarray:
    """The periodic state ``z`` (of ``states``) with the states that ``outputs`` add: a
    node's displacement ``x(node)``, the integral of its velocity, which no period fixes.
    Its value is the one the springs give it: a node tied to the frame by springs is,
    from rest, a fixed linear combination of the stretch states (each spring's force over
    its stiffness, a nonlinear spring's own stretch), found on a run from rest and
    checked there to 1e-9 of its range; a node with no such tie (its displacement drifts
    with the start) is refused.

    Raises
    ------
    AnalysisError
        A displacement the states do not fix.
    """
    from ve_circuits.timedomain.netsmooth import simulate_smooth, smooth_system

    if set(smooth_system(numeric, outputs=outputs).states) <= set(states):
        return z  # no output adds a state: no run from rest is needed
    run = simulate_smooth(numeric, outputs=outputs, t_end=period, dt=step, inputs=waves)
    extra = [k for k, name in enumerate(run.states) if name not in states]
    kept = [run.states.index(name) for name in states]
    X = run.z[:, kept]
    out = np.empty(len(run.states))
    out[kept] = z
    for k in extra:
        x = run.z[:, k]
        coef, *_ = np.linalg.lstsq(X, x, rcond=None)
        miss = float(np.max(np.abs(X @ coef - x), initial=0.0))
        if not miss <= 1e-9 * max(float(np.ptp(x)), float(np.max(np.abs(x), initial=0.0)),
                                  1e-300):
            raise AnalysisError(
                f"--periodic: {run.states[k]} is the integral of the node's velocity from "
                "the start, and no spring ties the node to the frame, so a periodic state "
                "does not fix it; ask for a spring's stretch x(K) or the velocity instead")
        out[k] = float(z @ coef)
    return out


def _over_free_states(numeric: Netlist, z0: np.ndarray, waves: dict, period: float,
                      step: float):
    """The period map on the states that are free: ``(free, expand)``, the indices of the
    free states and ``expand(y)``, the whole state with the free states ``y`` and each
    nonlinear spring that closes a loop of springs at the stretch its loop gives it
    (:func:`~ve_circuits.timedomain.netsmooth.settle_loops`).  Such a stretch is no state
    of its own: the loop's residual is conserved by the motion, a Floquet multiplier of 1
    that made the shooting refuse every network with one (until the fifteenth session)."""
    from ve_circuits.timedomain.netsmooth import input_function, settle_loops, smooth_system

    net = smooth_system(numeric, outputs=[])
    u0 = input_function(numeric, net.inputs, waves, t_end=period, dt=step)(0.0)
    template, dependent = settle_loops(numeric, net, z0, u0=u0)
    free = np.flatnonzero(np.isin(np.arange(z0.size), dependent, invert=True))

    def expand(y: np.ndarray) -> np.ndarray:
        z = template.copy()
        z[free] = y
        return settle_loops(numeric, net, z, u0=u0)[0]

    return free, expand


def _one_period(numeric: Netlist, t: np.ndarray, waves: dict):
    """``z -> phi(z)``: the smooth engine over one period from ``z`` (its system built
    once; ``waves``: every source's waveform)."""
    from ve_circuits.timedomain.netsmooth import input_function, smooth_system
    from ve_circuits.timedomain.smooth import simulate_smooth_system

    net = smooth_system(numeric, outputs=[])
    period, step = float(t[-1]), float(t[1] - t[0])
    u = input_function(numeric, net.inputs, waves, t_end=period, dt=step)
    ends = np.array([0.0, period])

    def phi(z: np.ndarray) -> np.ndarray:
        return simulate_smooth_system(net.system, ends, u, z0=z).z[-1]

    return phi


def _jacobian(phi, z: np.ndarray, f: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``d(phi(z) - z)/dz`` by forward differences, one run per state."""
    n = z.size
    jac = np.empty((n, n))
    for j in range(n):
        h = _FD_STEP * max(abs(z[j]), scale[j])
        probe = z.copy()
        probe[j] += h
        jac[:, j] = (phi(probe) - probe - f) / h
    return jac


def _newton_step(phi, jac: np.ndarray, z: np.ndarray, f: np.ndarray, scale: np.ndarray):
    """One Newton step on ``phi(z) - z``, halved until the residual falls; returns the new
    state, its residual and the runs it took."""
    if np.linalg.cond(jac / scale[:, None] * scale[None, :]) > 1e10:
        raise AnalysisError("no isolated periodic steady state: the state after one period "
                            "does not fix the start (a lossless network, or a free mode such "
                            "as a mass with no spring or a position that drifts)")
    delta = np.linalg.solve(jac, -f)
    norm = float(np.max(np.abs(f) / scale))
    for runs in range(1, 9):
        trial = z + delta
        try:
            g = phi(trial) - trial
        except AnalysisError:  # a step too far (a gas chamber filled): shorten it
            g = None
        if g is not None and float(np.max(np.abs(g) / scale)) < norm:
            return trial, g, runs
        delta /= 2
    raise AnalysisError("no periodic steady state: Newton's step on the state after one "
                        "period does not reduce its residual (halved 8 times)")
