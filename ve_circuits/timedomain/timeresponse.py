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

import itertools
import math
import re
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import sympy as sp
from numpy.typing import ArrayLike, NDArray

from ve_circuits.analysis.statespace import NumericStateSpace, numeric_state_space
from ve_circuits.errors import AnalysisError, DroppedImpulseWarning, NetlistError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import Element, Netlist, parse_netlist
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.lti import quadratic_integral, simulate_lti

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
#: An input change at a knot larger than this (relative to the input's largest value)
#: is a jump: the run is cut there.
_JUMP_TOL = 1e-11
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
        The engine's states (see ``system.states``) at the grid times.
    u : ndarray, shape (N, m)
        The input samples (linear between grid times).
    system : the :class:`~ve_circuits.analysis.statespace.NumericStateSpace` used.
    netlist : the numeric netlist simulated.
    waveforms : the waveform of every input, by source name (``None`` for
        samples given as an array).
    periodic : True for a periodic steady state (one period, ``x[-1] == x[0]``).
    jumps : ndarray, shape (J,)
        Times in ``(0, t[-1]]`` where an input jumps or a generator starts
        (the run is cut there); ``y`` holds the right limits.
    y_left, x_left : ndarray, shapes (J, p) and (J, n)
        The outputs and states just before each of ``jumps`` (left limits).
    """

    t: FloatArray
    y: FloatArray
    names: tuple[str, ...]
    x: FloatArray
    u: FloatArray
    system: NumericStateSpace
    netlist: Netlist
    waveforms: Mapping[str, wf.Waveform | None] = field(default_factory=dict)
    periodic: bool = False
    jumps: FloatArray = field(default_factory=lambda: np.zeros(0))
    y_left: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    x_left: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    exact: _Exact | None = field(default=None, repr=False, compare=False)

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
        if spec.kind == "EXP":
            return wf.Exp(*args)
        if spec.kind == "SFFM":
            return wf.Sffm(*args)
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


def _initial(ss: NumericStateSpace, numeric: Netlist,
             initial: Mapping[str, float] | ArrayLike | None) -> FloatArray:
    """The engine's state at ``t = 0`` from the ``.ic`` cards and ``initial`` (which wins).

    Sources are zero before ``t = 0``, so a shifted state (``x = z - P u``)
    starts at the physical value ``z(0-)``."""
    n = len(ss.states)
    if initial is not None and not isinstance(initial, Mapping):
        x0 = np.asarray(initial, dtype=float)
        if x0.shape != (n,):
            raise AnalysisError(f"initial state needs {n} values ({', '.join(ss.states)}), "
                                f"got shape {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise AnalysisError("initial values must be finite")
        return x0
    given: dict[str, tuple[float, str]] = {}
    for ic in numeric.initial:
        given[_ic_key(ic.name)] = (_ic_number(ic.value, str(ic.location)), str(ic.location))
    for key, value in (initial or {}).items():
        given[_ic_key(key)] = (_ic_number(value, f"initial {key!r}"), f"initial {key!r}")
    return _initial_states(ss, numeric, given)


def _ic_key(name: str) -> str:
    return name.replace(" ", "").lower()


def _ic_number(value: object, where: str) -> float:
    try:
        # never sympify user text (it would eval it): strings go through float()
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise AnalysisError(f"{where}: the initial value {value!r} is not a number") from None
    if not math.isfinite(number):
        raise AnalysisError(f"{where}: initial values must be finite, got {number!r}")
    return number


def _initial_states(ss: NumericStateSpace, numeric: Netlist,
                    given: Mapping[str, tuple[float, str]]) -> FloatArray:
    """Map ``x(node)``, ``v(node)``, ``f(spring)``, ``x(spring)`` and state names to states.

    Node displacements not given are 0: a spring's force is ``k (x(a) - x(b))``
    unless its force or stretch is given itself."""
    x0 = np.zeros(len(ss.states))
    plain = {s.rstrip("~").lower(): i for i, s in enumerate(ss.states)}
    springs = {e.name.lower(): e for e in numeric.elements if e.role is Role.T_STORE}
    nodes = {nd.lower() for nd in numeric.nodes}
    displacement: dict[str, float] = {}
    set_by_hand: set[int] = set()
    mech = numeric.domain is Domain.MECHANICAL
    for key, (value, where) in given.items():
        kind, _, arg = key.partition("(")
        arg = arg.rstrip(")")
        if key in plain and not (kind == "x" and arg in nodes and mech):
            x0[plain[key]] = value
            set_by_hand.add(plain[key])
        elif mech and kind == "x" and arg in springs:
            name = f"f({arg})"
            if name not in plain:
                raise _not_a_state(where, key, ss, "its stretch is fixed by other springs or a "
                                   "motion source")
            x0[plain[name]] = float(springs[arg].kind.coefficient(springs[arg].value)) * value
            set_by_hand.add(plain[name])
        elif mech and kind == "x" and arg in nodes:
            displacement[arg] = value
        elif kind == "v" and arg in nodes and not mech:
            i, sign = _grounded_capacitor(numeric, plain, arg)
            if i is None and value == 0.0:
                continue  # at rest anyway (the decks ve_circuits writes say v(node)=0)
            if i is None:
                raise _not_a_state(where, key, ss, f"no capacitor state from node {arg} to "
                                   "ground (its voltage follows from the others)")
            x0[i] = sign * value
            set_by_hand.add(i)
        elif kind == "v" and arg in nodes:
            raise _not_a_state(where, key, ss, f"node {arg} has no mass of its own: its "
                               "velocity follows from the forces")
        else:
            raise _not_a_state(where, key, ss, "no such state, node or spring")
    if displacement:
        for name, e in springs.items():
            i = plain.get(f"f({name})")
            if i is None or i in set_by_hand:
                continue
            a, b = e.a.lower(), e.b.lower()
            stretch = displacement.get(a, 0.0) - displacement.get(b, 0.0)
            x0[i] = float(e.kind.coefficient(e.value)) * stretch
        for node, value in displacement.items():
            i = plain.get(f"x({node})")
            if i is not None and i not in set_by_hand:
                x0[i] = value
    return x0


def _grounded_capacitor(numeric: Netlist, plain: Mapping[str, int], node: str
                        ) -> tuple[int | None, float]:
    """The state of a capacitor between ``node`` and ground (SPICE's ``.ic v(node)=``)."""
    for e in numeric.elements:
        i = plain.get(f"v({e.name.lower()})")
        if i is None or e.role is not Role.A_STORE:
            continue
        if (e.a.lower(), e.b) == (node, "0"):
            return i, 1.0
        if (e.b.lower(), e.a) == (node, "0"):
            return i, -1.0
    return None, 1.0


def _not_a_state(where: str, key: str, ss: NumericStateSpace, why: str) -> AnalysisError:
    return AnalysisError(f"{where}: cannot start from {key}: {why} (states: "
                         f"{', '.join(s.rstrip('~') for s in ss.states) or 'none'}; also "
                         "x(node) displacements and x(spring) stretches)")


# ---------------------------------------------------------------------------
# the exact engine: exosystem states, breakpoints and jumps
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plan:
    """The augmented system ``[x; w]`` of the plant and the sources' generators."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    D1: FloatArray | None
    n: int  # plant states; rows n: are the modes' states
    linear: tuple[wf.Waveform, ...]  # piecewise-linear part of every input
    modes: tuple[tuple[int, wf.Mode, slice], ...]  # (input, mode, its rows)


def _plan(ss: NumericStateSpace, waves: Sequence[wf.Waveform]) -> _Plan:
    n, m, p = len(ss.states), len(ss.inputs), len(ss.outputs)
    D1 = ss.D_derivatives[0] if ss.D_derivatives else None
    linear, modes, k = [], [], n
    for j, w in enumerate(waves):
        lin, own = wf.decompose(w)
        linear.append(lin)
        for mode in own:
            size = mode.S.shape[0]
            modes.append((j, mode, slice(k, k + size)))
            k += size
    A = np.zeros((k, k))
    A[:n, :n] = ss.A
    B = np.zeros((k, m))
    B[:n] = ss.B
    C = np.zeros((p, k))
    C[:, :n] = ss.C
    for j, mode, rows in modes:
        A[rows, rows] = mode.S
        A[:n, rows] = np.outer(ss.B[:, j], mode.c)
        C[:, rows] = np.outer(ss.D[:, j], mode.c)
        if D1 is not None:
            C[:, rows] += np.outer(D1[:, j], mode.c @ mode.S)
    return _Plan(A, B, C, ss.D, D1, n, tuple(linear), tuple(modes))


@dataclass(frozen=True)
class _Run:
    t: FloatArray  # every knot of [0, T]
    x: FloatArray  # augmented states at the knots (right limits)
    y: FloatArray  # outputs at the knots (right limits)
    u: FloatArray  # inputs at the knots (right limits, sum of both parts)
    events: FloatArray  # knot times where an input jumps or a generator starts
    x_left: FloatArray  # augmented states just before each event
    y_left: FloatArray  # outputs just before each event
    jump: FloatArray  # (events, m) jump of every input at each event


def _knots(plan: _Plan, T: float, extra: FloatArray) -> FloatArray:
    """0, T, every breakpoint and generator start in [0, T], and the ``extra`` times.

    Breakpoints within rounding of an ``extra`` (output) time are moved onto it."""
    bps = [np.array([0.0, T])] + [wf.breakpoints(w, 0.0, T) for w in plan.linear]
    bps.append(np.array([mode.start for _, mode, _ in plan.modes if mode.start <= T]))
    special = np.unique(np.concatenate(bps))
    tol = 1e-12 * T
    if extra.size > 1 and extra[0] == 0.0 and extra[-1] == T and special.size < 10_000:
        # the common case: the output grid holds every breakpoint already (t_end/dt grids)
        at = np.clip(np.searchsorted(extra, special), 1, extra.size - 1)
        near = np.minimum(np.abs(extra[at] - special), np.abs(extra[at - 1] - special))
        if np.all(near <= tol):
            return extra.copy()
    knots = np.unique(np.concatenate([special, extra]))
    knots = knots[np.concatenate(([True], np.diff(knots) > tol))]
    if extra.size:
        near = np.clip(np.searchsorted(knots, extra), 0, knots.size - 1)
        lower = np.clip(near - 1, 0, knots.size - 1)
        pick = np.where(np.abs(knots[lower] - extra) < np.abs(knots[near] - extra), lower, near)
        knots[pick] = extra
    knots[-1] = T
    return knots


def _linear_values(plan: _Plan, ext: FloatArray, idx: slice, *, side: str = "right"
                   ) -> FloatArray:
    """Right (or left) limits of the linear parts at the knots ``ext[idx]``.

    ``ext`` are all the knots plus one tail point after ``T``.  Away from a
    waveform's breakpoints it is continuous and simply evaluated; at (or
    within rounding of) a breakpoint the limit is taken from inside the
    neighbouring interval, never by evaluating at the corner (rounding could
    put it on the wrong side of a jump)."""
    start, stop, _ = idx.indices(ext.size)
    t = ext[start:stop]
    u = np.zeros((t.size, len(plan.linear)))
    if t.size == 0:
        return u
    tol = 1e-12 * max(float(ext[-1] - ext[0]), 1e-300)
    step = 1 if side == "right" else -1
    for j, w in enumerate(plan.linear):
        col = w.evaluate(t)
        corners = wf.breakpoints(w, float(t[0]) - tol, float(t[-1]) + tol)
        if corners.size:
            at = np.searchsorted(t, corners)
            cand = np.unique(np.concatenate((np.clip(at, 0, t.size - 1),
                                             np.clip(at - 1, 0, t.size - 1))))
            dist = np.min(np.abs(t[cand][:, None] - corners[None, :]), axis=1) \
                if corners.size * cand.size <= 4_000_000 else _nearest(t[cand], corners)
            hit = cand[dist <= tol]
            if hit.size:
                col[hit] = wf.one_sided_limits(w, t[hit], ext[start + hit + step])
        u[:, j] = col
    return u


def _nearest(points: FloatArray, corners: FloatArray) -> FloatArray:
    """Distance from each point to the nearest corner (corners sorted)."""
    at = np.clip(np.searchsorted(corners, points), 1, max(corners.size - 1, 1))
    lo = corners[np.clip(at - 1, 0, corners.size - 1)]
    hi = corners[np.clip(at, 0, corners.size - 1)]
    return np.minimum(np.abs(points - lo), np.abs(points - hi))


def _events(plan: _Plan, ext: FloatArray, *, periodic: bool
            ) -> tuple[FloatArray, FloatArray]:
    """Times in (0, T] where a linear part jumps or a mode starts, and the input jumps."""
    inner = ext[1:-1]
    right = _linear_values(plan, ext, slice(1, ext.size - 1))
    left = _linear_values(plan, ext, slice(1, ext.size - 1), side="left")
    jump = right - left
    starts = np.zeros(inner.size, dtype=bool)
    for j, mode, _ in plan.modes:
        at = _start_index(ext[:-1], mode.start)
        if at is not None and at > 0:
            starts[at - 1] = True
            jump[at - 1, j] += mode.c @ mode.w0
    # A jump is a change beyond the rounding of the limits (which are extrapolated from
    # inside the intervals: ~1e-14 of the waveform's size); a smaller one is not worth a cut.
    scale = np.max(np.abs(right), axis=0, initial=0.0)
    moved = np.any(np.abs(right - left) > _JUMP_TOL * scale, axis=1) | starts
    if periodic:
        moved[-1] = False  # the period boundary: the next period starts there
    return inner[moved], jump[moved]


def _start_index(knots: FloatArray, start: float) -> int | None:
    """The knot a generator starts at (knots may have moved onto output times by rounding)."""
    span = float(knots[-1] - knots[0]) if knots.size > 1 else 1.0
    at = int(np.argmin(np.abs(knots - start)))
    return at if abs(knots[at] - start) <= 2e-12 * max(span, abs(start)) else None


def _kernel(plan: _Plan, t: FloatArray, u: FloatArray, x0: FloatArray,
            report: Callable[[float], None] | None = None) -> tuple[FloatArray, FloatArray]:
    """The exact FOH recurrence, in chunks of :data:`CHUNK` samples for long runs."""
    N = t.size
    if N == 1:
        return x0[None, :].copy(), (x0 @ plan.C.T + u[0] @ plan.D.T)[None, :]
    if N <= CHUNK:
        r = simulate_lti(plan.A, plan.B, plan.C, plan.D, t, u, x0=x0, D1=plan.D1)
        return r.x, r.y
    x = np.empty((N, x0.size))
    y = np.empty((N, plan.C.shape[0]))
    start, state = 0, x0
    while start < N - 1:
        stop = min(start + CHUNK, N - 1)
        r = simulate_lti(plan.A, plan.B, plan.C, plan.D, t[start:stop + 1], u[start:stop + 1],
                         x0=state, D1=plan.D1)
        # The chunk's last sample is the next chunk's first: its u' is the next interval's.
        last = stop if stop == N - 1 else stop - 1
        x[start:last + 1] = r.x[: last - start + 1]
        y[start:last + 1] = r.y[: last - start + 1]
        state = r.x[-1]
        start = stop
        if report is not None:
            report(float(t[stop]))
    return x, y


def _tail(plan: _Plan, T: float, knots: FloatArray) -> float:
    """A time after ``T`` with no breakpoint in between (for the right-sided slope at T)."""
    h = float(knots[-1] - knots[-2]) if knots.size > 1 else max(T, 1.0)
    after = [wf.breakpoints(w, T, T + h) for w in plan.linear]
    # breakpoints within rounding of T are T's own (the knots merged them)
    tol = 1e-12 * max(T, h)
    nxt = float(np.concatenate([a[a > T + tol] for a in after] + [np.array([T + h])]).min())
    # one more step of the same length keeps a uniform grid uniform (one step class)
    return T + h if nxt >= T + h else T + 0.5 * (nxt - T)


def _segments(plan: _Plan, knots: FloatArray, x0: FloatArray, *, periodic: bool,
              progress: Callable[[float], None] | None) -> _Run:
    """Run segment by segment between events; the state carries over (it is continuous)."""
    T = float(knots[-1])
    ext = np.append(knots, _tail(plan, T, knots))
    events, jump = _events(plan, ext, periodic=periodic)
    bounds = np.searchsorted(knots, events)
    cuts = [0, *bounds.tolist(), knots.size - 1]
    k = plan.A.shape[0]
    x = np.empty((knots.size, k))
    y = np.empty((knots.size, plan.C.shape[0]))
    x_left = np.empty((events.size, k))
    y_left = np.empty((events.size, plan.C.shape[0]))
    state = np.zeros(k)
    state[: plan.n] = x0
    first = [_start_index(knots, mode.start) for _, mode, _ in plan.modes]
    for (_, mode, rows), at in zip(plan.modes, first, strict=True):
        if at == 0:
            state[rows] = mode.w0
    for s, (lo, hi) in enumerate(itertools.pairwise(cuts)):
        final = s == len(cuts) - 2
        t = ext[lo:hi + 1]
        u = _linear_values(plan, ext, slice(lo, hi + 1))
        if final and not periodic:
            # one more point after T, so that u'(T) is the right-sided slope
            t = ext[lo:]
            u = np.vstack((u, _linear_values(plan, ext, slice(-1, None), side="left")))
        elif hi > lo:  # the interval before an event (or the period end) sees the left limit
            u[-1] = _linear_values(plan, ext, slice(hi, hi + 1), side="left")[0]
        report = None if progress is None else (lambda time: progress(min(time / T, 1.0)))
        xs, ys = _kernel(plan, t, u, state, report)
        if final:
            x[lo:hi + 1], y[lo:hi + 1] = xs[: hi - lo + 1], ys[: hi - lo + 1]
        else:
            x[lo:hi], y[lo:hi] = xs[:-1], ys[:-1]
            x_left[s], y_left[s] = xs[-1], ys[-1]  # the segment ends at event number s
            state = xs[-1].copy()
            for (_, mode, rows), at in zip(plan.modes, first, strict=True):
                if at == hi:
                    state[rows] += mode.w0
        if progress is not None:
            progress(float(knots[hi]) / T)
    u_total = _linear_values(plan, ext, slice(0, knots.size))
    for (j, mode, _), at in zip(plan.modes, first, strict=True):
        if at is not None:
            u_total[at:, j] += mode.evaluate(np.maximum(knots[at:], mode.start))
    return _Run(knots, x, y, u_total, events, x_left, y_left, jump)


def _warn_impulses(plan: _Plan, ss: NumericStateSpace, run: _Run, u0: FloatArray | None
                   ) -> None:
    """Warn when an input jumps into an output that holds its derivative (a Dirac impulse)."""
    if plan.D1 is None:
        return
    times = list(run.events)
    jumps = list(run.jump)
    if u0 is not None:  # switch-on at t = 0 from rest
        times.insert(0, 0.0)
        jumps.insert(0, u0)
    for time, jump in zip(times, jumps, strict=True):
        for j in np.flatnonzero(jump):
            for i in np.flatnonzero(plan.D1[:, j]):
                warnings.warn(
                    f"{ss.inputs[j]} jumps by {jump[j]:.6g} at t = {time:.6g} s: output "
                    f"{ss.outputs[i]} holds the input's derivative, so it has an impulse "
                    f"{plan.D1[i, j] * jump[j]:.6g} * delta(t - {time:.6g}) that the samples "
                    "do not show (give the source a ramp to see a finite peak)",
                    DroppedImpulseWarning, stacklevel=4)
                return


@dataclass(frozen=True)
class _Exact:
    """What the exact run needs again (energy integrals): the knots and augmented states."""

    waves: tuple[wf.Waveform, ...]
    knots: FloatArray
    x: FloatArray  # augmented states at the knots (right limits)
    events: FloatArray
    pick: NDArray[np.intp]  # the response's times among the knots
    periodic: bool


@dataclass(frozen=True)
class ExactForm:
    """A response's exact run restated for the outputs of another state space ``ss``.

    ``L`` gives those outputs as linear forms of ``[w; u; u']`` with ``w`` the
    augmented state (plant and source generators) and ``u`` the
    piecewise-linear input parts; :meth:`integral` integrates a quadratic
    weight on ``[w; u; u']`` exactly, segment by segment between jumps.
    """

    A: FloatArray
    B: FloatArray
    L: FloatArray
    y: FloatArray  # the outputs at the response's times (right limits)
    segments: tuple[tuple[FloatArray, FloatArray, FloatArray], ...]
    pick: NDArray[np.intp]

    def integral(self, weight: FloatArray) -> FloatArray:
        """``int_{t0}^{t} z^T W z dt`` at the response's times, ``z = [w; u; u']``."""
        total = [np.zeros(1)]
        offset = 0.0
        for t, x, u in self.segments:
            J = quadratic_integral(self.A, self.B, t, u, weight=weight, x=x)
            total.append(offset + J[1:])
            offset += float(J[-1])
        return np.concatenate(total)[self.pick]


def exact_form(response: Response, ss: NumericStateSpace) -> ExactForm:
    """The exact run of ``response`` with the outputs of ``ss`` (same network and states).

    For :mod:`ve_circuits.timedomain.energy`: its integrals must use the
    same augmented system and jump-cut knots as the run, or a sine input
    would be interpolated again.
    """
    ex = response.exact
    if ex is None:
        raise AnalysisError("the response has no exact run (a zero-length simulation)")
    plan = _plan(ss, ex.waves)
    knots = ex.knots
    ext = np.append(knots, _tail(plan, float(knots[-1]), knots))
    D1 = plan.D1 if plan.D1 is not None else np.zeros_like(plan.D)
    bounds = [0, *np.searchsorted(knots, ex.events).tolist(), knots.size - 1]
    slopes = np.zeros((knots.size, len(plan.linear)))
    segments = []
    for lo, hi in itertools.pairwise(bounds):
        t = knots[lo:hi + 1]
        u = _linear_values(plan, ext, slice(lo, hi + 1))
        u[-1] = _linear_values(plan, ext, slice(hi, hi + 1), side="left")[0]
        slopes[lo:hi] = np.diff(u, axis=0) / np.diff(t)[:, None]
        segments.append((t, ex.x[lo:hi + 1], u))
    u_right = _linear_values(plan, ext, slice(0, knots.size))
    if ex.periodic:
        slopes[-1] = slopes[0]
    else:
        tail = _linear_values(plan, ext, slice(-1, None), side="left")[0]
        slopes[-1] = (tail - u_right[-1]) / (ext[-1] - ext[-2])
    y = ex.x @ plan.C.T + u_right @ plan.D.T + slopes @ D1.T
    L = np.hstack((plan.C, plan.D, D1))
    return ExactForm(plan.A, plan.B, L, y[ex.pick], tuple(segments), ex.pick)


def _explicit_grid(t: ArrayLike) -> FloatArray:
    grid = np.asarray(t, dtype=float)
    if grid.ndim != 1 or grid.size < 1 or not np.all(np.isfinite(grid)):
        raise AnalysisError("t must be a finite 1-D grid")
    if grid.size > 1 and np.any(np.diff(grid) <= 0):
        k = int(np.flatnonzero(np.diff(grid) <= 0)[0])
        raise AnalysisError(f"t must increase strictly (t[{k}] = {grid[k]!r}, "
                            f"t[{k + 1}] = {grid[k + 1]!r})")
    if grid[0] < 0:
        raise AnalysisError("t must start at t >= 0 (sources switch on at t = 0)")
    return grid


def _as_waveforms(waves: Mapping[str, wf.Waveform | FloatArray], names: Sequence[str],
                  grid: FloatArray) -> list[wf.Waveform]:
    """Sample arrays at the caller's grid become linearly interpolated series."""
    out = []
    for name in names:
        w = waves[name]
        if isinstance(w, np.ndarray):
            if w.shape != grid.shape:
                raise AnalysisError(f"input samples for {name} have shape {w.shape}; they must "
                                    f"match the time grid {grid.shape}")
            if not np.all(np.isfinite(w)):
                raise AnalysisError(f"input samples for {name} contain NaN or inf")
            w = wf.Series(tuple(grid.tolist()), tuple(w.tolist())) if grid.size > 1 \
                else wf.Pwl((float(grid[0]),), (float(w[0]),))
        out.append(w)
    return out


def simulate(netlist: Netlist, *, outputs: Sequence[str] | None = None,
             t_end: float | None = None, dt: float | None = None,
             t: ArrayLike | None = None, inputs: Inputs | None = None,
             values: Mapping[str, object] | None = None,
             initial: Mapping[str, float] | ArrayLike | None = None,
             progress: Callable[[float], None] | None = None) -> Response:
    """Exact time response of a linear netlist.

    Exact for every waveform: the run is cut at every jump of an input (a
    repeated PWL time, a PULSE edge with zero rise, a sine's delay) and the
    state carries over (it is continuous); between jumps the grid holds
    every breakpoint, so the piecewise-linear part of the inputs is
    integrated exactly by the first-order hold, and the smooth parts (SIN,
    EXP, SFFM) are generated by extra states (their own linear generators).
    Output times need not hit a breakpoint.  Outputs are right-continuous;
    the left limits at the jumps are in ``Response.y_left``.

    Parameters
    ----------
    netlist : a netlist; every parameter needs a number (``.param`` or ``values``).
    outputs : output names (``x(mid)``, ``v(top)``, ``a(top)``, ``f(K1)``; electrical
        ``v(n)``, ``i(R1)``, ``q(C1)``); default: the velocity/voltage of every node.
    t_end, dt : simulated time and largest step [s]; the output grid is ``k dt``
        plus every waveform breakpoint.  ``dt`` defaults to ``t_end / 1000``.
    t : an explicit strictly increasing output grid starting at ``t >= 0``
        (instead of t_end/dt); the run still holds every breakpoint.
    inputs : waveforms replacing the sources' own, by source name; with ``t``
        also arrays of samples at ``t`` (linear between samples).
    values : parameter values (override the ``.param`` defaults).
    initial : the physical state just before the sources switch on at ``t = 0``
        (by state name, e.g. ``{"f(K1)": 2.0, "v(top)": 0.1}``, by displacement
        ``{"x(top)": 0.1}`` (springs stretched accordingly), or an array in
        the order of ``system.states``); default: the netlist's ``.ic``, else rest.
    progress : called with the fraction done (0..1).

    Returns
    -------
    Response

    Warns
    -----
    DroppedImpulseWarning
        An input jumps into an output that holds its derivative (the force of
        a dashpot driven by a displacement step): the output has a Dirac
        impulse the samples cannot show.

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

    An RC circuit under a unit jump at ``t = 1`` (a repeated PWL time), at
    output times that miss it:

    >>> rc = parse_netlist(".domain electrical\\nV1 1 0 PWL(0 0 1 0 1 1 5 1)\\nR1 1 2 1\\nC1 2 0 1")
    >>> r = simulate(rc, outputs=["v(2)"], t=[0.5, 1.0, 1.5])
    >>> bool(np.allclose(r["v(2)"], [0.0, 0.0, 1 - np.exp(-0.5)], rtol=1e-12, atol=1e-15))
    True
    """
    numeric, ss = _system(netlist, outputs, values)
    if t is not None:
        if t_end is not None or dt is not None:
            raise TypeError("pass either t or t_end/dt, not both")
        grid = _explicit_grid(t)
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
    plan_waves = tuple(_as_waveforms(waves, ss.inputs, grid))
    plan = _plan(ss, plan_waves)
    x0 = _initial(ss, numeric, initial)
    T = float(grid[-1])
    if T == 0.0:
        u = _linear_values(plan, np.array([0.0, 1.0]), slice(0, 1))
        y = x0 @ ss.C.T + u @ ss.D.T
        stored = {k: (None if isinstance(w, np.ndarray) else w) for k, w in waves.items()}
        return Response(grid, y[None, :] if y.ndim == 1 else y, ss.outputs, x0[None, :], u, ss,
                        numeric, stored)
    knots = _knots(plan, T, grid)
    run = _segments(plan, knots, x0, periodic=False, progress=progress)
    _warn_impulses(plan, ss, run, run.u[0] if knots[0] == 0.0 else None)
    pick = np.arange(grid.size) if run.t.size == grid.size else np.searchsorted(run.t, grid)
    stored = {k: (None if isinstance(w, np.ndarray) else w) for k, w in waves.items()}
    exact = _Exact(plan_waves, run.t, run.x, run.events, pick, False)
    return Response(grid, run.y[pick], ss.outputs, run.x[pick, :plan.n], run.u[pick], ss,
                    numeric, stored, periodic=False, jumps=run.events,
                    y_left=run.y_left, x_left=run.x_left[:, :plan.n], exact=exact)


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


def _periodic_start(plan: _Plan, knots: FloatArray) -> FloatArray:
    """The plant state at ``t = 0`` of the periodic solution: ``(I - e^{AT}) x0 = x_zs(T)``.

    ``x_zs`` is the response from plant rest with the generators running; they
    are periodic themselves, so superposition gives the closed condition."""
    n = plan.n
    if n == 0:
        return np.zeros(0)
    T = float(knots[-1] - knots[0])
    A = plan.A[:n, :n]
    lam = np.linalg.eigvals(A)
    normA = np.linalg.norm(A, 1)
    marginal = np.abs(lam.real) * T <= 1e-9 * max(1.0, normA * T)
    if np.any(marginal):
        raise AnalysisError(
            "no periodic steady state: A has pole(s) on the imaginary axis "
            f"({', '.join(f'{v:.3g}' for v in lam[marginal])}): I - expm(A T) is singular, "
            "so the periodic solution is not unique or does not exist (e.g. a mass on a "
            "dashpot: its position is defined only up to a constant and drifts under a "
            "force with non-zero mean); remove rigid-body/integrating states")
    if np.any(lam.real > 0):
        raise AnalysisError(
            "no periodic steady state: A is not asymptotically stable (max Re(pole) = "
            f"{lam.real.max():.3g} > 0): no attracting periodic steady state")
    zs = _segments(plan, knots, np.zeros(n), periodic=True, progress=None)
    Phi = sla.expm(A * T)
    return np.linalg.solve(np.eye(n) - Phi, zs.x[-1, :n])


def periodic_response(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                      period: float | None = None, dt: float | None = None,
                      inputs: Inputs | None = None,
                      values: Mapping[str, object] | None = None) -> Response:
    """Periodic steady state under periodic inputs, over one period ``[0, T]``.

    The periodic initial state solves ``(I - e^{A T}) x0 = x_zs(T)`` (no
    start-up transient is simulated); the run is the exact one of
    :func:`simulate` (jumps, breakpoints and sine generators).  CSV sources
    of the netlist are repeated; a given
    :class:`~ve_circuits.timedomain.waveforms.Series` must be
    ``periodic=True``.  Constant sources stay constant.  The last sample is
    the first of the next period (``x[-1] == x[0]``, ``y[-1] == y[0]``).

    Parameters
    ----------
    period : T [s]; default: the common period of the inputs.
    dt : largest output step [s]; default ``T / 1000``.  The grid also holds
        every breakpoint.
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
    plan_waves = tuple(waves[name] for name in ss.inputs)
    plan = _plan(ss, plan_waves)  # type: ignore[arg-type]
    knots = _knots(plan, period, grid)
    x0 = _periodic_start(plan, knots)
    run = _segments(plan, knots, x0, periodic=True, progress=None)
    pick = np.searchsorted(run.t, grid)
    x, y, u = run.x[pick, :plan.n], run.y[pick], run.u[pick]
    x[-1], y[-1], u[-1] = x[0], y[0], u[0]  # the next period's start
    exact = _Exact(plan_waves, run.t, run.x, run.events, pick, True)  # type: ignore[arg-type]
    return Response(grid, y, ss.outputs, x, u, ss, numeric, dict(waves), periodic=True,
                    jumps=run.events, y_left=run.y_left, x_left=run.x_left[:, :plan.n],
                    exact=exact)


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
