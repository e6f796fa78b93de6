"""Source waveforms with SPICE (ngspice) argument order and semantics.

Every waveform is a frozen dataclass of plain floats with

* ``evaluate(t)`` -- vectorised values at an array of times, and
* ``breakpoints(t_start, t_end)`` -- sorted times in ``[t_start, t_end]``
  where the slope changes (or the value jumps), so that a simulation grid
  can include them; between breakpoints a :class:`Pwl`, :class:`Pulse`,
  :class:`Series` or :class:`Step` is exactly linear and the first-order
  hold of :mod:`ve_circuits.timedomain.lti` integrates it exactly.  A :class:`Sine`
  is smooth: only its start time is a breakpoint and the grid step sets the
  interpolation error.

Jumps
-----
Values are right-continuous: at a jump time the value after the jump is
returned.  A strictly increasing grid cannot hold a jump; sampled on a
grid, a jump at a grid time ``t[k]`` is seen as a ramp over
``[t[k-1], t[k]]``.  A :class:`Step` is meant to start at the first grid
time ``t = 0`` from rest (the grid starts at ``t = 0+``, see
:mod:`ve_circuits.timedomain.lti`), which is exact.  Give other jumps a short ramp
(``Pulse`` rise/fall, or two close ``Pwl`` points) to control where the
transition happens.

The parser builds these records from numbers; no netlist text is handled
here.  ngspice defaults that depend on the analysis (``TSTEP``, ``TSTOP``)
are resolved by :meth:`Pulse.with_defaults`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Pulse",
    "Pwl",
    "Series",
    "Sine",
    "Step",
    "Waveform",
    "breakpoints",
    "sample",
    "time_grid",
]

FloatArray = NDArray[np.float64]


def _real(name: str, value: object) -> float:
    """Convert to a finite float with a clear error."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}: {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {out!r}")
    return out


def _times(t: ArrayLike) -> FloatArray:
    arr = np.asarray(t, dtype=float)
    if np.any(np.isnan(arr)):
        raise ValueError("evaluation times contain NaN")
    return arr


def _window(t_start: float, t_end: float) -> tuple[float, float]:
    a = _real("t_start", t_start)
    b = _real("t_end", t_end)
    if b < a:
        raise ValueError(f"t_end must be >= t_start, got t_start={a!r}, t_end={b!r}")
    return a, b


def _in_window(points: FloatArray, a: float, b: float) -> FloatArray:
    pts = points[(points >= a) & (points <= b)]
    return np.unique(pts)


@dataclass(frozen=True)
class Step:
    """Constant applied as a step at ``t = 0`` from rest.

    ``value`` for ``t >= 0`` and 0 before (right-continuous: the value at
    ``t = 0`` is ``value``).  On a grid starting at 0 this is ``u = value``
    at every sample with the system at rest: the jump happens at ``0-``.

    Examples
    --------
    >>> Step(2.0).evaluate([-1.0, 0.0, 1.0]).tolist()
    [0.0, 2.0, 2.0]
    """

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", _real("value", self.value))

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        return np.where(tt >= 0.0, self.value, 0.0)

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """``[0.0]`` if ``0`` is in the window, else empty."""
        a, b = _window(t_start, t_end)
        return _in_window(np.array([0.0]), a, b)


@dataclass(frozen=True)
class Sine:
    """Damped sine, SPICE ``SIN(VO VA FREQ TD THETA PHASE)``.

    ``v(t) = VO + VA sin(phi)`` for ``t < TD`` and
    ``v(t) = VO + VA exp(-THETA (t - TD)) sin(2 pi FREQ (t - TD) + phi)``
    for ``t >= TD``, with ``phi = 2 pi PHASE / 360`` (ngspice: continuous at
    ``TD``).  ngspice defaults ``TD = THETA = PHASE = 0``; ``FREQ`` (ngspice
    default ``1/TSTOP``) is required here.

    Examples
    --------
    >>> Sine(1.0, 2.0, 0.25).evaluate([0.0, 1.0]).round(12).tolist()
    [1.0, 3.0]
    """

    offset: float
    amplitude: float
    freq: float
    delay: float = 0.0
    damping: float = 0.0
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "freq", "delay", "damping", "phase_deg"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        phi = math.radians(self.phase_deg)
        s = np.maximum(tt - self.delay, 0.0)
        osc = np.exp(-self.damping * s) * np.sin(2.0 * math.pi * self.freq * s + phi)
        return self.offset + self.amplitude * np.where(tt < self.delay, math.sin(phi), osc)

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """The start time ``TD`` if it lies in the window (slope kink)."""
        a, b = _window(t_start, t_end)
        return _in_window(np.array([self.delay]), a, b)


@dataclass(frozen=True)
class Pulse:
    """Trapezoidal pulse train, SPICE ``PULSE(V1 V2 TD TR TF PW PER)``.

    ``V1`` before ``TD``; then each period: linear rise to ``V2`` over
    ``TR``, ``V2`` for ``PW``, linear fall to ``V1`` over ``TF``, ``V1``
    until the period ends; repeats every ``PER``.

    ngspice defaults when omitted (``None`` here): ``TD = 0``,
    ``TR = TF = TSTEP``, ``PW = PER = TSTOP``; ngspice also replaces an
    explicit zero ``TR``/``TF`` by ``TSTEP``.  :meth:`with_defaults` applies
    these rules; evaluating a pulse with ``None`` fields raises.  An
    unresolved zero rise or fall is an ideal jump (right-continuous).

    If ``TR + PW + TF > PER`` the pulse is cut at the period end, as in
    ngspice (this happens with the defaults ``PW = PER = TSTOP``).

    Raises
    ------
    ValueError
        Negative times or ``PER <= 0``.

    Examples
    --------
    >>> p = Pulse(0.0, 1.0, delay=1.0, rise=1.0, fall=1.0, width=1.0, period=5.0)
    >>> p.evaluate([0.0, 1.5, 2.5, 3.5, 4.5, 6.5]).tolist()
    [0.0, 0.5, 1.0, 0.5, 0.0, 0.5]
    >>> p.breakpoints(0.0, 7.0).tolist()
    [1.0, 2.0, 3.0, 4.0, 6.0, 7.0]
    """

    v1: float
    v2: float
    delay: float = 0.0
    rise: float | None = None
    fall: float | None = None
    width: float | None = None
    period: float | None = None

    def __post_init__(self) -> None:
        for name in ("v1", "v2", "delay"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in ("rise", "fall", "width", "period"):
            value = getattr(self, name)
            if value is not None:
                v = _real(name, value)
                if v < 0:
                    raise ValueError(f"{name} must be >= 0, got {v!r}")
                object.__setattr__(self, name, v)
        if self.period is not None and self.period <= 0:
            raise ValueError(f"period must be > 0, got {self.period!r}")

    def with_defaults(self, tstep: float, tstop: float) -> Pulse:
        """Pulse with ngspice defaults resolved for ``.tran TSTEP TSTOP``.

        Omitted or zero rise/fall become ``tstep``; omitted width and period
        become ``tstop``.

        Examples
        --------
        >>> Pulse(0.0, 1.0, rise=0.0).with_defaults(0.1, 10.0)
        Pulse(v1=0.0, v2=1.0, delay=0.0, rise=0.1, fall=0.1, width=10.0, period=10.0)
        """
        step = _real("tstep", tstep)
        stop = _real("tstop", tstop)
        if step <= 0 or stop <= 0:
            raise ValueError(f"tstep and tstop must be > 0, got {step!r}, {stop!r}")
        return Pulse(
            self.v1,
            self.v2,
            self.delay,
            self.rise if self.rise else step,
            self.fall if self.fall else step,
            stop if self.width is None else self.width,
            stop if self.period is None else self.period,
        )

    def _resolved(self) -> tuple[float, float, float, float]:
        if None in (self.rise, self.fall, self.width, self.period):
            raise ValueError(
                "Pulse has unresolved ngspice defaults (None rise/fall/width/period); "
                "call with_defaults(tstep, tstop) first"
            )
        return self.rise, self.fall, self.width, self.period  # type: ignore[return-value]

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tr, tf, pw, per = self._resolved()
        tt = _times(t)
        s = tt - self.delay
        phase = np.where(s < 0, -1.0, np.mod(np.maximum(s, 0.0), per))
        dv = self.v2 - self.v1
        out = np.full(tt.shape, self.v1)
        if tr > 0:
            rising = (phase >= 0) & (phase < tr)
            out = np.where(rising, self.v1 + dv * phase / tr, out)
        high = (phase >= tr) & (phase < tr + pw)
        out = np.where(high, self.v2, out)
        if tf > 0:
            falling = (phase >= tr + pw) & (phase < tr + pw + tf)
            out = np.where(falling, self.v2 - dv * (phase - tr - pw) / tf, out)
        return out

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """Corner times of every period in the window."""
        tr, tf, pw, per = self._resolved()
        a, b = _window(t_start, t_end)
        if b < self.delay:
            return np.zeros(0)
        k0 = max(0, math.floor((a - self.delay) / per) - 1)
        k1 = math.ceil((b - self.delay) / per) + 1
        starts = self.delay + per * np.arange(k0, k1 + 1, dtype=float)
        corners = np.array([0.0, tr, tr + pw, tr + pw + tf])
        corners = corners[corners < per]  # a cut pulse has no later corners
        return _in_window((starts[:, None] + corners[None, :]).ravel(), a, b)


def _table(
    name: str, times: ArrayLike, values: ArrayLike, *, strict: bool
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    tt = np.asarray(times, dtype=float)
    vv = np.asarray(values, dtype=float)
    if tt.ndim != 1 or vv.ndim != 1:
        raise ValueError(f"{name}: times and values must be 1-D, got shapes {tt.shape}, {vv.shape}")
    if tt.size != vv.size:
        raise ValueError(f"{name}: got {tt.size} times but {vv.size} values")
    if tt.size == 0:
        raise ValueError(f"{name}: need at least one point")
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(vv))):
        raise ValueError(f"{name}: times and values must be finite")
    d = np.diff(tt)
    bad = np.flatnonzero(d <= 0 if strict else d < 0)
    if bad.size:
        k = int(bad[0])
        order = "strictly increasing" if strict else "non-decreasing"
        raise ValueError(
            f"{name}: times must be {order}; "
            f"times[{k}] = {float(tt[k])!r}, times[{k + 1}] = {float(tt[k + 1])!r}"
        )
    return tuple(tt.tolist()), tuple(vv.tolist())


def _interp(tp: FloatArray, vp: FloatArray, t: FloatArray) -> FloatArray:
    """Right-continuous linear interpolation, constant outside ``tp``.

    ``searchsorted(side='right')`` picks, at a repeated time, the last
    point: the value after the jump.
    """
    idx = np.searchsorted(tp, t, side="right")
    hi = np.clip(idx, 1, tp.size - 1) if tp.size > 1 else np.zeros_like(idx)
    lo = hi - 1 if tp.size > 1 else hi
    out = np.empty(t.shape)
    if tp.size == 1:
        out[...] = vp[0]
        return out
    t0, t1 = tp[lo], tp[hi]
    frac = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    out = vp[lo] + (vp[hi] - vp[lo]) * frac
    out = np.where(idx == 0, vp[0], out)
    return np.where(idx >= tp.size, vp[-1], out)


@dataclass(frozen=True)
class Pwl:
    """Piecewise-linear source, SPICE ``PWL(T1 V1 T2 V2 ...)``.

    ``V1`` before ``T1``, linear between points, the last value after the
    last point.  Times must be non-decreasing; a repeated time is a jump
    (right-continuous).  ngspice's ``r=``/``td=`` options are not modelled
    (shift ``times`` instead).

    Examples
    --------
    >>> Pwl((0.0, 1.0, 2.0), (0.0, 2.0, 0.0)).evaluate([-1.0, 0.5, 1.5, 3.0]).tolist()
    [0.0, 1.0, 1.0, 0.0]
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        tt, vv = _table("Pwl", self.times, self.values, strict=False)
        object.__setattr__(self, "times", tt)
        object.__setattr__(self, "values", vv)

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        return _interp(np.asarray(self.times), np.asarray(self.values), tt)

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """The PWL corner times in the window."""
        a, b = _window(t_start, t_end)
        return _in_window(np.asarray(self.times), a, b)


@dataclass(frozen=True)
class Series:
    """Sampled time series (e.g. from CSV), linearly interpolated.

    Not periodic: first value before the first time, last value after the
    last time.  ``periodic=True``: repeated with period
    ``T = times[-1] - times[0]``; the sample at ``times[-1]`` is then the
    start of the next period, so if ``values[-1] != values[0]`` there is a
    jump at every period boundary (right-continuous: ``values[0]``).

    Examples
    --------
    >>> s = Series((0.0, 1.0, 2.0), (0.0, 1.0, 0.0), periodic=True)
    >>> s.evaluate([0.5, 2.5, 3.0]).tolist()
    [0.5, 0.5, 1.0]
    """

    times: tuple[float, ...]
    values: tuple[float, ...]
    periodic: bool = field(default=False, kw_only=True)

    def __post_init__(self) -> None:
        tt, vv = _table("Series", self.times, self.values, strict=True)
        if self.periodic and len(tt) < 2:
            raise ValueError("Series: a periodic series needs at least 2 samples")
        if not isinstance(self.periodic, bool):
            raise TypeError(f"periodic must be bool, got {type(self.periodic).__name__}")
        object.__setattr__(self, "times", tt)
        object.__setattr__(self, "values", vv)

    @property
    def period(self) -> float:
        """``times[-1] - times[0]`` (the repeat period when periodic)."""
        return self.times[-1] - self.times[0]

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        tp = np.asarray(self.times)
        vp = np.asarray(self.values)
        if self.periodic:
            tt = tp[0] + np.mod(tt - tp[0], self.period)
            # mod can round up to exactly T; that is the next period's start.
            tt = np.where(tt >= tp[-1], tp[0], tt)
        return _interp(tp, vp, tt)

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """Sample times (and their periodic repeats) in the window."""
        a, b = _window(t_start, t_end)
        tp = np.asarray(self.times)
        if not self.periodic:
            return _in_window(tp, a, b)
        T = self.period
        k0 = math.floor((a - tp[0]) / T) - 1
        k1 = math.ceil((b - tp[0]) / T) + 1
        shifts = T * np.arange(k0, k1 + 1, dtype=float)
        return _in_window((shifts[:, None] + tp[None, :-1]).ravel(), a, b)


Waveform = Step | Sine | Pulse | Pwl | Series
_WAVEFORM_TYPES = (Step, Sine, Pulse, Pwl, Series)


def _check(waveform: object) -> None:
    if not isinstance(waveform, _WAVEFORM_TYPES):
        raise TypeError(
            f"waveform must be Step, Sine, Pulse, Pwl or Series, got {type(waveform).__name__}"
        )


def sample(waveform: Waveform, t: ArrayLike) -> FloatArray:
    """Evaluate ``waveform`` at times ``t`` (same shape as ``t``).

    Examples
    --------
    >>> sample(Step(1.5), [0.0, 1.0]).tolist()
    [1.5, 1.5]
    """
    _check(waveform)
    return waveform.evaluate(t)


def breakpoints(waveform: Waveform, t_start: float, t_end: float) -> FloatArray:
    """Sorted breakpoints of ``waveform`` in ``[t_start, t_end]``.

    Examples
    --------
    >>> breakpoints(Pwl((0.0, 1.0, 5.0), (0.0, 1.0, 1.0)), 0.5, 10.0).tolist()
    [1.0, 5.0]
    """
    _check(waveform)
    return waveform.breakpoints(t_start, t_end)


def time_grid(
    t_start: float, t_end: float, max_step: float, *, waveforms: tuple[Waveform, ...] = ()
) -> FloatArray:
    """Grid on ``[t_start, t_end]`` with steps ``<= max_step`` and all breakpoints.

    Every interval between consecutive breakpoints (including the window
    ends) is split uniformly into ``ceil(length / max_step)`` steps, so a
    PWL input is linear on every step and long stretches stay uniform.

    Examples
    --------
    >>> time_grid(0.0, 1.0, 0.3, waveforms=(Pwl((0.0, 0.5), (0.0, 1.0)),)).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    a, b = _window(t_start, t_end)
    h = _real("max_step", max_step)
    if h <= 0:
        raise ValueError(f"max_step must be > 0, got {h!r}")
    if b == a:
        return np.array([a])
    pts = [np.array([a, b])]
    for w in waveforms:
        pts.append(breakpoints(w, a, b))
    knots = np.unique(np.concatenate(pts))
    # Merge knots closer than rounding noise (avoids zero-length steps).
    tol = 64 * np.finfo(float).eps * max(abs(a), abs(b))
    knots = knots[np.concatenate(([True], np.diff(knots) > tol))]
    knots[-1] = b
    pieces = []
    for lo, hi in itertools.pairwise(knots):
        k = max(1, math.ceil((hi - lo) / h * (1 - 1e-12)))
        pieces.append(np.linspace(lo, hi, k + 1)[:-1])
    pieces.append(np.array([b]))
    return np.concatenate(pieces)
