"""Time responses of a netlist: exact simulation, periodic steady state, measured loads.

:func:`simulate` runs a netlist with numbers for every parameter: the numeric
state space is assembled once in floats (no sympy in the time loop) and the
exact first-order-hold kernel of :mod:`ve_circuits.timedomain.lti` integrates it.  The
inputs are the sources' waveforms (a constant is a step at ``t = 0``), which
Python callers and the command line can replace.  The grid holds every
waveform breakpoint (PWL corners, pulse corners, sample times of a measured
load), so piecewise-linear and sampled inputs are integrated without
truncation error; only a :class:`~ve_circuits.timedomain.waveforms.Sine` is interpolated
linearly between grid times.

Consistent start
----------------
Sources switch on at ``t = 0``: before it they are zero and the network is
at rest (or in the state given by ``initial``).  The states the engine uses
(mass velocities, spring forces) are continuous across the switch-on, so the
response at ``t = 0+`` is the physically right one: under a dead weight
``W0`` applied to a mass ``m`` the velocity and the spring forces start at 0
and the acceleration is ``W0 / m`` at once.  When a source drives a storage
element directly (a velocity source on a mass) the engine's states are
shifted (``NumericStateSpace.input_shift``: physical ``z = x + P1 u``); from
``u(0-) = 0`` the shifted state starts at the physical one, and the outputs
show the jump at ``0+``.

The paper's third-order form of the Maxwell model keeps an ``F'`` term in
its forcing; dropping it (a common shortcut when ``F`` is a step, since
``F' = W0 delta(t)``) and starting from zero acceleration misses the
acceleration ``W0/m`` at ``0+`` and gives a visibly different response (peak
4.618 m instead of 4.638 m at the paper's values, up to 0.23 m apart over
30 s).  This module always starts consistently.

Measured loads
--------------
:func:`load_series` reads a CSV time series (time, value), with units taken
from the header (``s``/``ms``; ``N``/``kN``/``lbf``/``klbf``, converted to SI:
``1 lbf = 4.4482216152605 N``), and :func:`periodic_response` computes the
periodic steady state under one stroke repeated, without start-up transient.
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike, NDArray

from ve_circuits.analysis.statespace import NumericStateSpace, numeric_state_space
from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import Element, Netlist, parse_netlist
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.lti import periodic_steady_state, simulate_lti

__all__ = [
    "LBF",
    "Response",
    "load_series",
    "parse_waveform",
    "periodic_response",
    "simulate",
    "source_waveform",
]

FloatArray = NDArray[np.float64]
#: One pound-force in newtons (exact by definition: 0.45359237 kg * 9.80665 m/s^2).
LBF = 4.4482216152605
_VALUE_UNITS = {"n": 1.0, "kn": 1e3, "lbf": LBF, "klbf": 1e3 * LBF, "kip": 1e3 * LBF,
                "m": 1.0, "mm": 1e-3, "in": 0.0254, "ft": 0.3048, "m/s": 1.0, "v": 1.0,
                "a": 1.0}
_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "min": 60.0}
_UNIT_RE = re.compile(r"(?:\[\s*([^\]]+?)\s*\]|\(\s*([^)]+?)\s*\)|_([A-Za-z/]+))\s*$")
#: Runs with more samples than this are cut into chunks (bounded memory, progress).
CHUNK = 1_000_000

Inputs = Mapping[str, "wf.Waveform | ArrayLike"]


@dataclass(frozen=True)
class Response:
    """A sampled time response.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time grid [s]; includes every input breakpoint.
    y : ndarray, shape (N, p)
        The outputs, one column per name in ``names``.
    names : the output names, normalised (``x(mid)``, ``f(K1)``).
    x : ndarray, shape (N, n)
        The engine's states (see ``system.states``) at the grid times (formed
        on first access when the engine computed the outputs without them).
    u : ndarray, shape (N, m)
        The input samples (linear between grid times).
    system : the :class:`~ve_circuits.analysis.statespace.NumericStateSpace` used.
    netlist : the numeric netlist simulated.
    waveforms : the waveform of every input, by source name (``None`` for
        samples given as an array).
    periodic : True for a periodic steady state (one period, ``x[-1] == x[0]``).
    engine : the time engine that ran (see :func:`ve_circuits.timedomain.lti.simulate_lti`)
        and its error amplification ``cond``.
    """

    t: FloatArray
    y: FloatArray
    names: tuple[str, ...]
    _x: FloatArray | Callable[[], FloatArray]
    u: FloatArray
    system: NumericStateSpace
    netlist: Netlist
    waveforms: Mapping[str, wf.Waveform | None] = field(default_factory=dict)
    periodic: bool = False
    engine: str = ""
    cond: float = 1.0

    @property
    def x(self) -> FloatArray:
        if callable(self._x):
            object.__setattr__(self, "_x", self._x())
        return self._x  # type: ignore[return-value]

    def __getitem__(self, name: str) -> FloatArray:
        """One output by name (case- and space-insensitive): ``response["x(mid)"]``."""
        key = name.replace(" ", "").lower()
        for i, candidate in enumerate(self.names):
            if candidate.lower() == key:
                return self.y[:, i]
        raise KeyError(f"no output {name!r} (outputs: {', '.join(self.names)})")

    @property
    def outputs(self) -> dict[str, FloatArray]:
        """The outputs as a dict of columns, in order."""
        return {n: self.y[:, i] for i, n in enumerate(self.names)}

    @property
    def states(self) -> tuple[str, ...]:
        return self.system.states

    def input(self, name: str) -> FloatArray:
        """The samples of the input named after source ``name``."""
        for j, candidate in enumerate(self.system.inputs):
            if candidate.lower() == name.lower():
                return self.u[:, j]
        raise KeyError(f"no source {name!r} (sources: {', '.join(self.system.inputs)})")


# ---------------------------------------------------------------------------
# waveforms of sources
# ---------------------------------------------------------------------------


def _floats(spec_args: Sequence[sp.Expr], element: Element) -> list[float]:
    out = []
    for arg in spec_args:
        value = sp.sympify(arg)
        if value.free_symbols:
            names = ", ".join(sorted(str(s) for s in value.free_symbols))
            raise element.location.error(f"waveform of {element.name} uses {names}, which has "
                                         "no value", expected="numbers for every parameter")
        out.append(float(value))
    return out


def source_waveform(element: Element, *, t_end: float | None = None, dt: float | None = None,
                    periodic: bool = False) -> wf.Waveform:
    """The waveform of a source element of a numeric netlist.

    A constant (``DC``) is a :class:`~ve_circuits.timedomain.waveforms.Step` at ``t = 0``;
    ``PULSE`` defaults are resolved with ``dt`` and ``t_end`` as in ngspice;
    ``CSV`` files are read with :func:`load_series` (``periodic`` repeats them).

    Examples
    --------
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 4\\nF1 a 0 SIN(0 2 0.5)")
    >>> source_waveform(net.element("F1"))
    Sine(offset=0.0, amplitude=2.0, freq=0.5, delay=0.0, damping=0.0, phase_deg=0.0)
    """
    spec = element.source
    if not element.kind.is_source:
        raise AnalysisError(f"{element.name} is not a source")
    try:
        if spec is None or spec.kind == "DC":
            return wf.Step(_floats([element.value], element)[0])
        if spec.kind == "CSV":
            assert spec.path is not None
            return load_series(spec.path, periodic=periodic)
        args = _floats(spec.args, element)
        if spec.kind == "SIN":
            return wf.Sine(*args)
        if spec.kind == "PULSE":
            pulse = wf.Pulse(*args)
            if None in (pulse.rise, pulse.fall, pulse.width, pulse.period):
                stop = t_end if t_end is not None else 1.0
                pulse = pulse.with_defaults(dt if dt is not None else stop / 1000, stop)
            return pulse
        if spec.kind == "PWL":
            return wf.Pwl(tuple(args[0::2]), tuple(args[1::2]))
    except (TypeError, ValueError) as err:
        if isinstance(err, NetlistError):
            raise
        raise element.location.error(f"waveform of {element.name}: {err}") from None
    raise AnalysisError(f"unknown waveform kind {spec.kind!r}")  # pragma: no cover


def parse_waveform(text: str, netlist: Netlist, source: str, *,
                   values: Mapping[str, object] | None = None,
                   base_dir: str | Path | None = None) -> wf.Waveform:
    """A waveform written as in a netlist (``SIN(0 1 0.5)``, ``PWL(0 0 1 5)``, ``7``).

    The text goes through the netlist parser (a one-line netlist with the
    source's letter and the netlist's parameters), never ``eval``; the
    parameters of ``netlist`` (and ``values``) may be used.  ``CSV(path)``
    paths start at ``base_dir`` (default: the working folder).

    Examples
    --------
    >>> net = parse_netlist(".param W0=10\\nM1 a 1\\nK1 a 0 4\\nF1 a 0 {W0}")
    >>> parse_waveform("PULSE(0 {W0} 0 0.1 0.1 1 4)", net, "F1").v2
    10.0
    """
    try:
        element = netlist.element(source)
    except KeyError:
        names = ", ".join(e.name for e in netlist.sources) or "none"
        raise AnalysisError(f"no source {source!r} in {netlist.source} (sources: {names})") \
            from None
    if not element.kind.is_source:
        raise AnalysisError(f"{element.name} is not a source")
    merged: dict[str, str] = {str(sym): str(val) for sym, val in netlist.defaults.items()}
    merged.update({k: str(v) for k, v in (values or {}).items()})
    params = [f".param {name}={{{value}}}" for name, value in merged.items()]
    letter = element.kind.letter
    text_line = f"{letter}INPUT a 0 {text.strip()}"
    try:
        fragment = parse_netlist("\n".join([*params, text_line]), source=f"--input {source}",
                                 domain=netlist.domain,
                                 base_dir=base_dir if base_dir is not None else Path.cwd())
    except NetlistError as err:
        raise NetlistError(f"bad waveform for {element.name}: {err.message}",
                           source=f"--input {element.name}", expected=err.expected,
                           text=text) from None
    return source_waveform(fragment.numeric().element(f"{letter}INPUT"))


# ---------------------------------------------------------------------------
# measured time series
# ---------------------------------------------------------------------------


def _unit(header: str) -> str | None:
    match = _UNIT_RE.search(header.strip())
    if not match:
        return None
    return next(g for g in match.groups() if g is not None).strip().lower()


def load_series(path: str | Path, *, periodic: bool = False) -> wf.Series:
    """Read a CSV time series (time, value) into a
    :class:`~ve_circuits.timedomain.waveforms.Series`.

    Lines starting with ``#`` are comments.  The first other line may be a
    header; units in it (``t [s]``, ``load [lbf]``, ``load_lbf``,
    ``F (kN)``) convert the columns to SI: time ``s``/``ms``/``min``; value
    ``N``/``kN``/``lbf``/``klbf``/``kip`` (and ``m``/``mm``/``in``/``ft`` for
    displacements).  Without a unit the numbers are taken as SI.  Only the
    first two columns are read.  ``periodic`` repeats the series with period
    ``times[-1] - times[0]``.

    Raises
    ------
    NetlistError
        ``FILE:LINE: error: ...`` for a missing file, a bad number, NaN,
        times that do not increase, fewer than two rows or an unknown unit.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "f.csv")
    ...     _ = open(p, "w").write("t [s],load [lbf]\\n0,1\\n1,2\\n")
    ...     load_series(p).values
    (4.4482216152605, 8.896443230521)
    """
    name = str(path)
    try:
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise NetlistError("no such file", source=name, expected="a CSV file 'time, value'") \
            from None
    except IsADirectoryError:
        raise NetlistError("is a folder, not a CSV file", source=name) from None
    except (OSError, UnicodeDecodeError) as err:
        raise NetlistError(f"cannot read the file: {err}", source=name) from None
    times: list[float] = []
    vals: list[float] = []
    t_scale, v_scale = 1.0, 1.0
    header_seen = False
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f.strip() for f in re.split(r"[,;\t]|\s{2,}", text) if f.strip()]
        if len(fields) == 1:
            fields = text.split()
        try:
            if len(fields) < 2:
                raise ValueError
            t_value, v_value = float(fields[0]), float(fields[1])
        except ValueError:
            if not times and not header_seen:
                header_seen = True
                if len(fields) >= 2:
                    tu, vu = _unit(fields[0]), _unit(fields[1])
                    if tu is not None:
                        if tu not in _TIME_UNITS:
                            raise NetlistError(f"unknown time unit {tu!r} in the header",
                                               source=name, line=number, text=raw,
                                               expected="s, ms or min") from None
                        t_scale = _TIME_UNITS[tu]
                    if vu is not None:
                        if vu not in _VALUE_UNITS:
                            raise NetlistError(f"unknown unit {vu!r} in the header",
                                               source=name, line=number, text=raw,
                                               expected="N, kN, lbf, klbf, kip, m, mm, in "
                                               "or ft") from None
                        v_scale = _VALUE_UNITS[vu]
                continue
            raise NetlistError("bad data row", source=name, line=number, text=raw,
                               expected="'time, value' numbers") from None
        if not (math.isfinite(t_value) and math.isfinite(v_value)):
            raise NetlistError("NaN or infinite number", source=name, line=number, text=raw,
                               expected="finite numbers")
        if times and t_value * t_scale <= times[-1]:
            raise NetlistError(f"time {fields[0]} does not increase (previous row has "
                               f"{times[-1] / t_scale:g})", source=name, line=number, text=raw,
                               expected="strictly increasing times")
        times.append(t_value * t_scale)
        vals.append(v_value * v_scale)
    if len(times) < 2:
        raise NetlistError(f"fewer than two data rows ({len(times)})", source=name,
                           line=len(lines) or None, expected="at least two 'time, value' rows")
    return wf.Series(tuple(times), tuple(vals), periodic=periodic)


# ---------------------------------------------------------------------------
# simulation
# ---------------------------------------------------------------------------


def _system(netlist: Netlist, outputs: Sequence[str] | None,
            values: Mapping[str, object] | None) -> tuple[Netlist, NumericStateSpace]:
    numeric = netlist.numeric(values)
    ss = numeric_state_space(numeric, outputs=outputs)
    if len(ss.D_derivatives) > 1:
        raise AnalysisError("an output needs the second derivative of an input (e.g. the "
                            "acceleration of a node driven by a velocity source); a "
                            "piecewise-linear input has none: ask for another output")
    return numeric, ss


def _waveforms(numeric: Netlist, ss: NumericStateSpace, inputs: Inputs | None, *,
               t_end: float | None, dt: float | None, periodic: bool
               ) -> dict[str, wf.Waveform | FloatArray]:
    given = {k.upper(): v for k, v in (inputs or {}).items()}
    unknown = set(given) - {n.upper() for n in ss.inputs}
    if unknown:
        raise AnalysisError(f"inputs for unknown source(s) {', '.join(sorted(unknown))} "
                            f"(sources: {', '.join(ss.inputs) or 'none'})")
    out: dict[str, wf.Waveform | FloatArray] = {}
    for name in ss.inputs:
        value = given.get(name.upper())
        if value is None:
            out[name] = source_waveform(numeric.element(name), t_end=t_end, dt=dt,
                                        periodic=periodic)
        elif isinstance(value, wf._WAVEFORM_TYPES):
            out[name] = value
        else:
            out[name] = np.asarray(value, dtype=float)
    return out


def _grid(t_end: float, dt: float, waves: Sequence[wf.Waveform], *, t0: float = 0.0
          ) -> FloatArray:
    """Uniform times ``t0 + k dt`` plus every breakpoint (merged when closer than 1e-9 dt)."""
    if not (math.isfinite(t_end) and t_end > t0):
        raise AnalysisError(f"t_end must be a positive time, got {t_end!r}")
    if not (math.isfinite(dt) and 0 < dt <= t_end - t0):
        raise AnalysisError(f"dt must be a positive step no longer than t_end, got {dt!r}")
    steps = math.ceil((t_end - t0) / dt * (1 - 1e-12))
    if steps > 5e8:
        raise AnalysisError(f"(t_end - t0)/dt = {steps:.3g} steps is too many")
    base = t0 + dt * np.arange(steps + 1, dtype=float)
    base[-1] = t_end
    extra = [wf.breakpoints(w, t0, t_end) for w in waves]
    if not any(e.size for e in extra):
        return base
    knots = np.unique(np.concatenate([base, *extra]))
    # Drop points that sit within rounding noise of a uniform time (keep the uniform one).
    tol = 1e-9 * dt
    keep = np.concatenate(([True], np.diff(knots) > tol))
    return knots[keep]


def _samples(waves: Mapping[str, wf.Waveform | FloatArray], names: Sequence[str],
             t: FloatArray) -> FloatArray:
    u = np.zeros((t.size, len(names)))
    for j, name in enumerate(names):
        w = waves[name]
        if isinstance(w, np.ndarray):
            if w.shape != t.shape:
                raise AnalysisError(f"input samples for {name} have shape {w.shape}; they must "
                                    f"match the time grid {t.shape}")
            if not np.all(np.isfinite(w)):
                raise AnalysisError(f"input samples for {name} contain NaN or inf")
            u[:, j] = w
        else:
            u[:, j] = wf.sample(w, t)
    return u


def _initial(ss: NumericStateSpace, initial: Mapping[str, float] | ArrayLike | None
             ) -> FloatArray:
    n = len(ss.states)
    if initial is None:
        return np.zeros(n)
    if isinstance(initial, Mapping):
        x0 = np.zeros(n)
        plain = [s.rstrip("~").lower() for s in ss.states]
        for key, value in initial.items():
            k = key.replace(" ", "").lower()
            if k not in plain:
                raise AnalysisError(f"initial value for {key!r}, which is not a state "
                                    f"(states: {', '.join(s.rstrip('~') for s in ss.states)})")
            x0[plain.index(k)] = float(value)
    else:
        x0 = np.asarray(initial, dtype=float)
        if x0.shape != (n,):
            raise AnalysisError(f"initial state needs {n} values ({', '.join(ss.states)}), "
                                f"got shape {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise AnalysisError("initial values must be finite")
    # Physical state z = x + P1 u + ...; sources are zero before t = 0, so x(0) = z(0-).
    return x0


def simulate(netlist: Netlist, *, outputs: Sequence[str] | None = None,
             t_end: float | None = None, dt: float | None = None,
             t: ArrayLike | None = None, inputs: Inputs | None = None,
             values: Mapping[str, object] | None = None,
             initial: Mapping[str, float] | ArrayLike | None = None,
             progress: Callable[[float], None] | None = None) -> Response:
    """Exact time response of a linear netlist.

    Parameters
    ----------
    netlist : a netlist; every parameter needs a number (``.param`` or ``values``).
    outputs : output names (``x(mid)``, ``v(top)``, ``a(top)``, ``f(K1)``; electrical
        ``v(n)``, ``i(R1)``, ``q(C1)``); default: the velocity/voltage of every node.
    t_end, dt : simulated time and largest step [s]; the grid is ``k dt`` plus
        every waveform breakpoint.  ``dt`` defaults to ``t_end / 1000``.
    t : an explicit strictly increasing grid starting at 0 (instead of t_end/dt;
        breakpoints are then the caller's business).
    inputs : waveforms replacing the sources' own, by source name; with ``t``
        also arrays of samples at ``t``.
    values : parameter values (override the ``.param`` defaults).
    initial : the physical state just before the sources switch on at ``t = 0``
        (by state name, e.g. ``{"f(K1)": 2.0, "v(top)": 0.1}``, or an array in
        the order of ``system.states``); default: at rest.
    progress : called with the fraction done (0..1) for runs cut into chunks.

    Returns
    -------
    Response

    Examples
    --------
    A mass on a spring under a dead weight: ``x = (W/k)(1 - cos(w t))``,
    and the acceleration at ``t = 0+`` is ``W/m``:

    >>> net = parse_netlist(".param m=1 k=4 W=10\\nM1 a m\\nK1 a 0 k\\nF1 a 0 {W}")
    >>> r = simulate(net, outputs=["x(a)", "a(a)"], t_end=1.0, dt=0.25)
    >>> bool(np.allclose(r["x(a)"], 2.5 * (1 - np.cos(2 * r.t)), rtol=1e-12, atol=1e-14))
    True
    >>> float(r["a(a)"][0])
    10.0
    """
    numeric, ss = _system(netlist, outputs, values)
    if t is not None:
        if t_end is not None or dt is not None:
            raise TypeError("pass either t or t_end/dt, not both")
        grid = np.asarray(t, dtype=float)
        if grid.ndim != 1 or grid.size < 1 or not np.all(np.isfinite(grid)):
            raise AnalysisError("t must be a finite 1-D grid")
        if grid.size > 1 and np.any(np.diff(grid) <= 0):
            k = int(np.flatnonzero(np.diff(grid) <= 0)[0])
            raise AnalysisError(f"t must increase strictly (t[{k}] = {grid[k]!r}, "
                                f"t[{k + 1}] = {grid[k + 1]!r})")
        if grid[0] < 0:
            raise AnalysisError("t must start at t >= 0 (sources switch on at t = 0)")
        waves = _waveforms(numeric, ss, inputs, t_end=float(grid[-1]),
                           dt=float(np.min(np.diff(grid))) if grid.size > 1 else 1.0,
                           periodic=False)
    else:
        if t_end is None:
            raise AnalysisError("give t_end (and dt) or a grid t")
        t_end = float(t_end)
        dt = float(dt) if dt is not None else t_end / 1000
        waves = _waveforms(numeric, ss, inputs, t_end=t_end, dt=dt, periodic=False)
        if any(isinstance(w, np.ndarray) for w in waves.values()):
            raise AnalysisError("input samples as arrays need an explicit grid t")
        grid = _grid(t_end, dt, [w for w in waves.values() if not isinstance(w, np.ndarray)])
    u = _samples(waves, ss.inputs, grid)
    x0 = _initial(ss, initial)
    if grid[0] > 0:
        # from t = 0 (where the sources switch on) to the first requested time
        full = np.concatenate(([0.0], grid))
        uf = np.vstack((_samples(waves, ss.inputs, full[:1]), u))
        x, y, engine = _run(ss, full, uf, x0, progress)
        x, y = (lambda x=x: (x() if callable(x) else x)[1:]), y[1:]
    else:
        x, y, engine = _run(ss, grid, u, x0, progress)
    stored = {k: (None if isinstance(w, np.ndarray) else w) for k, w in waves.items()}
    return Response(grid, y, ss.outputs, x, u, ss, numeric, stored, periodic=False,
                    engine=engine[0], cond=engine[1])


def _run(ss: NumericStateSpace, t: FloatArray, u: FloatArray, x0: FloatArray,
         progress: Callable[[float], None] | None
         ) -> tuple[FloatArray | Callable[[], FloatArray], FloatArray, tuple[str, float]]:
    """The exact FOH recurrence, in chunks of :data:`CHUNK` samples for long runs.

    Returns the states (or a callable forming them), the outputs and the
    engine's name and error amplification.
    """
    D1 = ss.D_derivatives[0] if ss.D_derivatives else None
    N = t.size
    if N <= CHUNK:
        r = simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u, x0=x0, D1=D1)
        if progress is not None:
            progress(1.0)
        return r.states_thunk(), r.y, (r.engine, r.cond)
    x = np.empty((N, len(ss.states)))
    y = np.empty((N, len(ss.outputs)))
    start, state = 0, x0
    while start < N - 1:
        stop = min(start + CHUNK, N - 1)
        r = simulate_lti(ss.A, ss.B, ss.C, ss.D, t[start:stop + 1], u[start:stop + 1],
                         x0=state, D1=D1)
        # The chunk's last sample is the next chunk's first: its u' is the next interval's.
        last = stop if stop == N - 1 else stop - 1
        x[start:last + 1] = r.x[: last - start + 1]
        y[start:last + 1] = r.y[: last - start + 1]
        state = r.x[-1]
        start = stop
        if progress is not None:
            progress(stop / (N - 1))
    return x, y, (r.engine, r.cond)


# ---------------------------------------------------------------------------
# periodic steady state
# ---------------------------------------------------------------------------


def _period_of(w: wf.Waveform) -> float | None:
    if isinstance(w, wf.Series):
        return w.period if w.periodic else None
    if isinstance(w, wf.Sine):
        return 1.0 / w.freq if w.freq > 0 and w.damping == 0 and w.delay == 0 else None
    if isinstance(w, wf.Pulse):
        return w.period
    return None


def _check_periodic(name: str, w: wf.Waveform, period: float) -> None:
    if isinstance(w, wf.Step):
        return
    own = _period_of(w)
    if own is None:
        raise AnalysisError(f"the input of {name} ({type(w).__name__}) is not periodic: give a "
                            "periodic Series (load_series(..., periodic=True)), an undamped SIN "
                            "without delay, or a PULSE with a period")
    ratio = period / own
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
        raise AnalysisError(f"the period {period:g} s is not a multiple of the period "
                            f"{own:g} s of {name}'s input")


def periodic_response(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                      period: float | None = None, dt: float | None = None,
                      inputs: Inputs | None = None,
                      values: Mapping[str, object] | None = None) -> Response:
    """Periodic steady state under periodic inputs, over one period ``[0, T]``.

    The periodic initial state solves ``(I - e^{A T}) x0 = x_zs(T)`` (no
    start-up transient is simulated).  CSV sources of the netlist are
    repeated; a given :class:`~ve_circuits.timedomain.waveforms.Series` must be
    ``periodic=True``.  Constant sources stay constant.

    Parameters
    ----------
    period : T [s]; default: the common period of the inputs.
    dt : largest step [s]; default ``T / 1000``.  The grid also holds every
        sample time of a measured load, so those are exact.
    outputs, inputs, values : as in :func:`simulate`.

    Raises
    ------
    AnalysisError
        Inputs that are not periodic (or not with a common period), or a
        network with no unique periodic state: a free mass has a pole at 0
        (its position drifts), e.g. ``x(node)`` of a node held only by dashpots.

    Examples
    --------
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 4\\nD1 a 0 0.5\\nF1 a 0 SIN(0 1 1)")
    >>> r = periodic_response(net, outputs=["x(a)"], dt=1e-3)
    >>> bool(np.allclose(r.x[0], r.x[-1], rtol=0, atol=1e-12))
    True
    """
    numeric, ss = _system(netlist, outputs, values)
    waves = _waveforms(numeric, ss, inputs, t_end=period, dt=dt, periodic=True)
    for w in waves.values():
        if isinstance(w, np.ndarray):
            raise AnalysisError("periodic_response needs waveforms, not sample arrays")
    if period is None:
        periods = [p for w in waves.values() if (p := _period_of(w)) is not None]
        if not periods:
            raise AnalysisError("no periodic input: give the period or a periodic waveform")
        period = max(periods)
    period = float(period)
    for name, w in waves.items():
        _check_periodic(name, w, period)
    step = float(dt) if dt is not None else period / 1000
    grid = _grid(period, step, list(waves.values()))
    u = _samples(waves, ss.inputs, grid)
    u[-1] = u[0]
    D1 = ss.D_derivatives[0] if ss.D_derivatives else None
    try:
        r = periodic_steady_state(ss.A, ss.B, ss.C, ss.D, grid, u, D1=D1)
    except ValueError as err:
        raise AnalysisError(f"no periodic steady state: {err}") from None
    return Response(grid, r.y, ss.outputs, r.states_thunk(), u, ss, numeric, dict(waves),
                    periodic=True, engine=r.engine, cond=r.cond)


def stderr_progress(label: str = "simulating") -> Callable[[float], None] | None:
    """A progress printer for stderr, or None when stderr is not a terminal."""
    stream = sys.stderr
    if not stream.isatty():
        return None

    def show(fraction: float) -> None:
        stream.write(f"\r{label}: {100 * fraction:5.1f}%")
        if fraction >= 1.0:
            stream.write("\n")
        stream.flush()

    return show
