"""The curves a course plots, as data: Bode, pole-zero, hysteresis loop, phase portrait.

Each function takes a netlist and one set of parameter values and returns arrays (the CLI's
``bode``, ``pzmap``, ``loop`` and ``phase`` call them once per ``--sweep`` value and
overlay the curves); :func:`plot_family` draws a family on the axes it is given.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ve_circuits.errors import AnalysisError

__all__ = ["Curve", "bode_data", "loop_data", "phase_data", "plot_family", "pzmap_data",
           "sweep_values"]

#: At most this many curves in one sweep (each is a transfer function or a simulation).
MAX_SWEEP = 50


@dataclass(frozen=True)
class Curve:
    """One curve: ``x`` and ``y`` (for a Bode plot ``y`` is the gain in dB and ``extra``
    the phase in degrees; for a pole-zero map ``x``, ``y`` are the poles' real and
    imaginary parts and ``extra`` the zeros); ``note``: what shaped it, to be said beside
    it ('' for nothing)."""

    label: str
    x: np.ndarray
    y: np.ndarray
    extra: np.ndarray | None = None
    note: str = ""


def sweep_values(start: float, stop: float, count: int) -> np.ndarray:
    """``count`` values from ``start`` to ``stop`` (both included), at most :data:`MAX_SWEEP`.

    >>> sweep_values(1, 2, 3).tolist()
    [1.0, 1.5, 2.0]
    """
    if not 1 <= count <= MAX_SWEEP:
        raise ValueError(f"a sweep has 1 to {MAX_SWEEP} values, got {count}")
    return np.linspace(float(start), float(stop), int(count))


def _tf(netlist, source: str, output: str, values: Mapping[str, float]):
    from ve_circuits.analysis.laplace import transfer_function

    tf = transfer_function(netlist.numeric(dict(values)), source, output)
    return (np.array([complex(c).real for c in tf.num_coeffs]),
            np.array([complex(c).real for c in tf.den_coeffs]))


def bode_data(netlist, source: str, output: str, *, values: Mapping[str, float] | None = None,
              w: Sequence[float] | None = None, label: str = "") -> Curve:
    """Gain [dB] and phase [deg] of ``output/source`` over ``w`` [rad/s] (default: two
    decades beyond the poles and zeros).

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> c = bode_data(parse_netlist("M1 a 1\\nK1 a 0 4\\nD1 a 0 1\\nF1 a 0 1"), "F1", "x(a)",
    ...               w=[1e-3])
    >>> round(float(c.y[0]), 2)   # 1/k = 0.25: -12.04 dB
    -12.04
    """
    num, den = _tf(netlist, source, output, values or {})
    if w is None:
        roots = np.concatenate([np.roots(den), np.roots(num) if num.size > 1 else []])
        scale = np.abs(roots[np.abs(roots) > 0])
        lo, hi = (scale.min() / 100, scale.max() * 100) if scale.size else (1e-2, 1e2)
        w = np.logspace(np.log10(lo), np.log10(hi), 600)
    ww = np.asarray(w, dtype=float)
    h = np.polyval(num, 1j * ww) / np.polyval(den, 1j * ww)
    return Curve(label, ww, 20 * np.log10(np.abs(h)), np.degrees(np.unwrap(np.angle(h))))


def pzmap_data(netlist, source: str, output: str, *,
               values: Mapping[str, float] | None = None, label: str = "") -> Curve:
    """Poles (``x`` real, ``y`` imaginary parts) and zeros (``extra``, complex) of the
    transfer function ``output/source``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> c = pzmap_data(parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 1"), "F1", "x(a)")
    >>> sorted(np.round(c.y, 6).tolist())
    [-2.0, 2.0]
    """
    from ve_circuits.analysis.laplace import numeric_factors

    # from the balanced realisation, never polynomial roots: np.roots of s^2 + s + 1e-300
    # gives the pole -1e-300 as 0, and a model beyond floating point is refused
    num, den = _tf(netlist, source, output, values or {})
    factors = numeric_factors(netlist.numeric(dict(values or {})), source, output,
                              degrees=(num.size - 1, den.size - 1))
    poles = np.asarray(factors.poles, dtype=complex)
    zeros = (np.asarray(factors.zeros, dtype=complex) if factors.zeros is not None
             else np.roots(num) if num.size > 1 else np.zeros(0, dtype=complex))
    return Curve(label, poles.real, poles.imag, zeros.astype(complex))


def loop_data(netlist, output: str, source: str, load_path: str | Path, *,
              values: Mapping[str, float] | None = None, label: str = "",
              paper: bool = False) -> Curve:
    """The hysteresis loop of ``output`` against the load of ``source`` in the periodic
    steady state under the load in ``load_path``: SI (m, N), or with ``paper`` the
    paper's reading (load in klbf, displacement in inches magnified 85 times,
    :func:`ve_circuits.figures.paper_loop`; linear networks).  A netlist with friction,
    stops, valves or smooth nonlinear kinds runs on its own engine
    (:func:`~ve_circuits.timedomain.engines.periodic`) over the load's period, sampled in
    1,000 steps; ``note`` names the engine.

    >>> import os, tempfile
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1e-3\\nK1 a 0 1e3\\nY1 a 0 Fs=1\\nF1 a 0 0")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "f.csv")
    ...     _ = open(path, "w").write("t [s],F [N]\\n0,0\\n0.25,3\\n0.75,-3\\n1,0\\n")
    ...     c = loop_data(net, "x(a)", "F1", path)
    >>> round(float(c.x.max()) * 1e3, 1), c.note.split(":")[0]   # (3 - 1) / 1e3 m
    (2.0, 'engine')
    """
    net = netlist.with_values(dict(values)) if values else netlist
    from ve_circuits.timedomain.engines import engine_for

    engine = engine_for(net)
    if paper:
        if engine != "linear":
            raise AnalysisError("the paper's reading (--units paper) is of a linear network; "
                                f"{net.source} runs on the {engine} engine: use --units si")
        from ve_circuits.figures import paper_loop

        loop = paper_loop(net, load_path, output=output)
        return Curve(label, loop.scale * loop.x, loop.load)
    from ve_circuits.timedomain.timeresponse import load_series, periodic_response

    element = net.element(source)
    load = load_series(load_path, periodic=True, unit=element.kind.unit)
    wanted = [output, f"f({element.name})"]
    if engine == "linear":
        r = periodic_response(net, outputs=wanted, inputs={element.name: load})
        return Curve(label, r[output][:-1], r[f"f({element.name})"][:-1])
    from ve_circuits.timedomain.engines import periodic

    period = load.times[-1] - load.times[0]  # (the engines add the series' own corners)
    r = periodic(net, outputs=wanted, period=period, dt=period / 1000,
                 inputs={element.name: load})
    return Curve(label, r[output][:-1], r[f"f({element.name})"][:-1],
                 note=f"engine: {getattr(r, 'engine', engine)}")


def _nonlinear_portrait(netlist, node: str, *, engine: str, t_end: float, dt: float,
                        values: Mapping[str, float] | None, label: str) -> Curve:
    """:func:`phase_data` of a netlist with friction, stops or smooth kinds: its engine's
    run (exact events, or error-controlled), sampled every ``dt``; a node that never
    moves is refused (its portrait is one point).  The event engine refuses a step past
    half a period of its fastest mode itself; for smooth kinds the step is held to the
    time scales of the network linearised about its equilibrium
    (:func:`~ve_circuits.timedomain.linearise.linearised`), as the linear engine's is to its
    own (a hardening spring swings faster at large amplitude: a bound, said in the note)."""
    from ve_circuits.timedomain.engines import transient

    said = ""
    if engine == "smooth":
        said = _smooth_grid_note(netlist, t_end=t_end, dt=dt, values=values)
    wanted = [f"x({node})", f"v({node})"]
    r = transient(netlist, outputs=wanted, t_end=t_end, dt=dt, values=dict(values or {}))
    x, v = r[wanted[0]], r[wanted[1]]
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
        raise AnalysisError(f"the phase portrait of {node} left floating point's range")
    if np.ptp(x) == 0 and np.ptp(v) == 0:
        raise AnalysisError(f"node {node!r} does not move over {t_end:g} s (its portrait "
                            "would be one point): give it a start (.ic) or a source")
    return Curve(label, x, v, note=f"engine: {r.engine}" + (f"; {said}" if said else ""))


def _smooth_grid_note(netlist, *, t_end: float, dt: float,
                      values: Mapping[str, float] | None) -> str:
    """:func:`~ve_circuits.timedomain.timescales.check_time_grid` of the network linearised
    about its equilibrium (refusing a step that skips every mode there), with what it
    was checked against; or why it was not checked."""
    from ve_circuits.timedomain.linearise import linearised
    from ve_circuits.timedomain.timescales import check_time_grid

    try:
        lin, _ = linearised(netlist, values=values)
    except AnalysisError as err:
        return f"the grid was not checked against the network's time scales ({err})"
    note = check_time_grid(lin, t_end=t_end, dt=dt, values=values)
    bound = ("the grid held to the time scales of the network linearised about its "
             "equilibrium (a hardening spring swings faster at large amplitude)")
    return f"{bound}; {note}" if note else bound


def phase_data(netlist, node: str, *, t_end: float, dt: float | None = None,
               values: Mapping[str, float] | None = None, label: str = "") -> Curve:
    """The phase portrait of ``node`` under the netlist's own sources, from its ``.ic``
    start (rest without ``.ic`` lines, as ``simulate`` starts): displacement ``x`` [m]
    against velocity ``y`` [m/s] over ``t_end`` seconds.

    The grid is held to the network's time scales
    (:mod:`ve_circuits.timedomain.timescales`): steps that skip every mode under constant
    sources, or a portrait whose ``x`` or ``v`` never leaves the engines' flush range (a
    span too short, a node that does not move), are an ``AnalysisError``; steps that skip
    only some modes are said in ``note``.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> c = phase_data(parse_netlist("M1 a 1\\nK1 a 0 1\\nF1 a 0 1"), "a", t_end=3.14159)
    >>> round(float(c.x.max()), 3), round(float(c.y.max()), 3)   # x = 1 - cos t, v = sin t
    (2.0, 1.0)
    """
    from ve_circuits.timedomain.engines import engine_for
    from ve_circuits.timedomain.timeresponse import simulate

    if netlist.domain.value != "mechanical":
        raise AnalysisError(f"a phase portrait is of a mechanical node (x against v); "
                            f"{netlist.source} is {netlist.domain.value}")
    if node.strip().lower() in ("0", "gnd"):  # x = v = 0 at every sample: no portrait
        raise AnalysisError(f"node {node!r} is the fixed frame: it does not move, so it has "
                            "no phase portrait; give a node of the network")
    step = dt if dt is not None else t_end / 2000
    engine = engine_for(netlist)
    if engine != "linear":  # exact events or error control: the grid only samples it
        return _nonlinear_portrait(netlist, node, engine=engine, t_end=t_end, dt=step,
                                   values=values, label=label)
    from ve_circuits.timedomain.timescales import check_not_flushed, check_time_grid

    note = check_time_grid(netlist, t_end=t_end, dt=step, values=values,
                           dt_option="--dt" if dt is not None else
                           "the default --t-end/2000; --dt sets it")
    r = simulate(netlist, outputs=[f"x({node})", f"v({node})"], t_end=t_end, dt=step,
                 values=dict(values or {}))
    check_not_flushed(netlist, {n: r[n] for n in r.names}, t_end=t_end, values=values,
                      each=True)
    return Curve(label, r[f"x({node})"], r[f"v({node})"], note=note)


def plot_family(kind: str, curves: Sequence[Curve], *, ax: Any = None, title: str = "",
                x_label: str = "", y_label: str = "") -> Any:
    """Overlay ``curves`` of one ``kind`` (``bode``: ``ax`` a pair; ``pzmap``, ``loop``,
    ``phase``: one axes); returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig = plt.figure(figsize=(7.0, 5.6 if kind == "bode" else 4.8), layout="constrained")
        ax = fig.subplots(2, 1, sharex=True) if kind == "bode" else fig.add_subplot()
    several = len(curves) > 1
    for i, c in enumerate(curves):
        label = c.label if several or c.label else None
        color = f"C{i % 10}"
        if kind == "bode":
            ax[0].semilogx(c.x, c.y, color=color, label=label)
            ax[1].semilogx(c.x, c.extra, color=color, label=label)
        elif kind == "pzmap":
            ax.scatter(c.x, c.y, marker="x", s=50, color=color, label=label)
            if c.extra is not None and c.extra.size:
                ax.scatter(c.extra.real, c.extra.imag, marker="o", s=50, facecolors="none",
                           edgecolors=color)
        else:
            closed = kind == "loop"
            ax.plot(np.append(c.x, c.x[:1]) if closed else c.x,
                    np.append(c.y, c.y[:1]) if closed else c.y, color=color, label=label)
    axes = ax if kind == "bode" else [ax]
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    if kind == "bode":
        ax[0].set_ylabel(y_label or "gain [dB]")
        ax[1].set_ylabel("phase [deg]")
        ax[1].set_xlabel("angular frequency ω [rad/s]")
    else:
        if kind == "pzmap":
            ax.axhline(0, color="0.6", lw=0.8)
            ax.axvline(0, color="0.6", lw=0.8)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
    if any(c.label for c in curves):
        axes[0].legend(fontsize="small")
    if title:
        axes[0].set_title(title)
    return ax
