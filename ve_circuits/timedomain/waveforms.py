"""Source waveforms with SPICE (ngspice) argument order and semantics.

Every waveform is a frozen dataclass of plain floats with

* ``evaluate(t)`` -- vectorised values at an array of times, and
* ``breakpoints(t_start, t_end)`` -- sorted times in ``[t_start, t_end]``
  where the slope changes (or the value jumps), so that a simulation grid
  can include them; between breakpoints a :class:`Pwl`, :class:`Pulse`,
  :class:`Series` or :class:`Step` is exactly linear and the first-order
  hold of :mod:`ve_circuits.timedomain.lti` integrates it exactly.  A
  :class:`Sine`, :class:`Exp` or :class:`Sffm` is smooth: :func:`decompose`
  splits it into a piecewise-linear part and :class:`Mode` s (linear
  generators ``w' = S w``) that a simulation adds to its state.

Jumps
-----
Values are right-continuous: at a jump time the value after the jump is
returned.  :func:`left_limits` and :func:`right_limits` give the one-sided
limits at knots from inside the neighbouring intervals (never by
evaluating at a corner, where rounding may pick the wrong side);
:func:`ve_circuits.timedomain.timeresponse.simulate` cuts its run at every
jump.  A strictly increasing grid cannot hold a jump: the raw kernel
:func:`ve_circuits.timedomain.lti.simulate_lti` sees a jump at a grid time
``t[k]`` as a ramp over ``[t[k-1], t[k]]``.

The parser builds these records from numbers; no netlist text is handled
here.  ngspice defaults that depend on the analysis (``TSTEP``, ``TSTOP``)
are resolved by :meth:`Pulse.with_defaults`.
"""

from __future__ import annotations

import itertools
import math
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Exp",
    "Mode",
    "Pulse",
    "Pwl",
    "Series",
    "Sffm",
    "Sine",
    "Step",
    "Waveform",
    "breakpoints",
    "decompose",
    "grid_values",
    "jumps",
    "left_limits",
    "one_sided_limits",
    "repeats",
    "right_limits",
    "sample",
    "sided_values",
    "time_grid",
    "value_at",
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
    width = t1 - t0
    frac = np.clip((t - t0) / np.where(width > 0, width, 1.0), 0.0, 1.0)
    frac = np.where(width > 0, frac, 1.0)  # a repeated time: the value after the jump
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


@dataclass(frozen=True)
class Exp:
    """Two-exponential pulse, SPICE ``EXP(V1 V2 TD1 TAU1 TD2 TAU2)``.

    ``V1`` before ``TD1``; ``V1 + (V2 - V1)(1 - e^{-(t-TD1)/TAU1})`` from
    ``TD1``; from ``TD2`` on ``(V1 - V2)(1 - e^{-(t-TD2)/TAU2})`` is added
    (ngspice's definition).  All six arguments are required here (ngspice's
    defaults depend on ``TSTEP``).  Simulated exactly: each exponential is a
    one-state linear generator (see :func:`decompose`).

    Raises
    ------
    ValueError
        ``TD1 < 0``, ``TAU1 <= 0``, ``TAU2 <= 0`` or ``TD2 < TD1``.

    Examples
    --------
    >>> w = Exp(0.0, 1.0, 1.0, 0.5, 3.0, 1.0)
    >>> [round(v, 12) for v in w.evaluate([0.0, 1.0, 3.0]).tolist()]
    [0.0, 0.0, 0.981684361111]
    """

    v1: float
    v2: float
    td1: float
    tau1: float
    td2: float
    tau2: float

    def __post_init__(self) -> None:
        for name in ("v1", "v2", "td1", "tau1", "td2", "tau2"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        if self.td1 < 0:
            raise ValueError(f"td1 must be >= 0, got {self.td1!r}")
        if self.tau1 <= 0 or self.tau2 <= 0:
            raise ValueError(f"tau1 and tau2 must be > 0, got {self.tau1!r}, {self.tau2!r}")
        if self.td2 < self.td1:
            raise ValueError(f"td2 must be >= td1, got td1={self.td1!r}, td2={self.td2!r}")

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        dv = self.v2 - self.v1
        rise = np.where(tt >= self.td1, 1.0 - np.exp(-np.maximum(tt - self.td1, 0) / self.tau1),
                        0.0)
        fall = np.where(tt >= self.td2, 1.0 - np.exp(-np.maximum(tt - self.td2, 0) / self.tau2),
                        0.0)
        return self.v1 + dv * rise - dv * fall

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """``TD1`` and ``TD2`` in the window (slope kinks)."""
        a, b = _window(t_start, t_end)
        return _in_window(np.array([self.td1, self.td2]), a, b)


#: Jacobi-Anger terms are kept while this bound on the dropped tail holds (relative to VA).
SFFM_TAIL = 1e-15
#: At most this many Jacobi-Anger terms (2 states each); a larger MDI is refused.
SFFM_MAX_TERMS = 201


@dataclass(frozen=True)
class Sffm:
    """Single-frequency FM, SPICE ``SFFM(VO VA FC MDI FS)``.

    ``v(t) = VO + VA sin(2 pi FC t + MDI sin(2 pi FS t))`` (ngspice's
    definition, phases zero).  ``FC`` and ``FS`` are required (ngspice
    defaults them to ``1/TSTOP``).  Simulated through the Jacobi-Anger
    expansion ``sin(a + m sin b) = sum_n J_n(m) sin(a + n b)``: a finite sum
    of sines, each a two-state linear generator, truncated where the dropped
    tail is below :data:`SFFM_TAIL` ``* |VA|`` (the bound
    ``|J_n(m)| <= (m/2)^|n| / |n|!`` is summed, not estimated).

    Raises
    ------
    ValueError
        Negative ``FC``, ``FS`` or ``MDI``, or an ``MDI`` needing more than
        :data:`SFFM_MAX_TERMS` terms.

    Examples
    --------
    >>> w = Sffm(0.0, 1.0, 1.0, 0.0, 1.0)
    >>> round(float(w.evaluate(0.25)), 12)
    1.0
    """

    offset: float
    amplitude: float
    carrier: float
    index: float
    signal: float

    def __post_init__(self) -> None:
        for name in ("offset", "amplitude", "carrier", "index", "signal"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in ("carrier", "index", "signal"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        self.terms()  # refuses an index that needs too many terms

    def terms(self) -> int:
        """``N``: the expansion keeps ``n = -N..N`` (bounded tail, see the class notes)."""
        m = self.index
        if m == 0 or self.signal == 0:
            return 0
        n, tail = 0, math.inf
        while tail > SFFM_TAIL:
            n += 1
            if 2 * n + 1 > SFFM_MAX_TERMS:
                raise ValueError(f"SFFM modulation index {m:g} needs more than "
                                 f"{SFFM_MAX_TERMS} Jacobi-Anger terms "
                                 "(indices up to 53 are accepted)")
            if n + 1 <= m:
                continue
            # tail bound 2 * sum_{k>n} (m/2)^k / k!, a geometric majorant from k = n + 1
            first = math.exp((n + 1) * math.log(m / 2) - math.lgamma(n + 2)) if m > 0 else 0.0
            ratio = (m / 2) / (n + 2)
            tail = 2 * first / (1 - ratio) if ratio < 1 else math.inf
        return n

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape)."""
        tt = _times(t)
        arg = 2 * math.pi * self.carrier * tt + self.index * np.sin(2 * math.pi * self.signal * tt)
        return self.offset + self.amplitude * np.sin(arg)

    def breakpoints(self, t_start: float, t_end: float) -> FloatArray:
        """``[0.0]`` if in the window (it switches on at ``t = 0``)."""
        a, b = _window(t_start, t_end)
        return _in_window(np.array([0.0]), a, b)


@dataclass(frozen=True)
class Mode:
    """A smooth part of a waveform: ``c . w(t)`` for ``t >= start``, 0 before.

    ``w' = S w`` with ``w(start) = w0`` (the source's own linear generator,
    an *exosystem*).  :func:`decompose` splits a waveform into a
    piecewise-linear part and modes; a simulation adds ``w`` to the state.
    """

    start: float
    S: FloatArray
    c: FloatArray
    w0: FloatArray

    def evaluate(self, t: ArrayLike) -> FloatArray:
        """``c . expm(S (t - start)) w0`` for ``t >= start`` (closed forms), else 0."""
        tt = _times(t)
        tau = np.maximum(tt - self.start, 0.0)
        if self.S.shape == (1, 1):
            val = self.c[0] * self.w0[0] * np.exp(self.S[0, 0] * tau)
        else:  # [[-d, w], [-w, -d]]: a damped rotation
            d, om = -self.S[0, 0], self.S[0, 1]
            cs, sn = np.cos(om * tau), np.sin(om * tau)
            w1 = np.exp(-d * tau) * (cs * self.w0[0] + sn * self.w0[1])
            w2 = np.exp(-d * tau) * (-sn * self.w0[0] + cs * self.w0[1])
            val = self.c[0] * w1 + self.c[1] * w2
        return np.where(tt >= self.start, val, 0.0)


def _rotation(damping: float, omega: float) -> FloatArray:
    return np.array([[-damping, omega], [-omega, -damping]])


def _sine_modes(w: Sine) -> tuple[Pwl, tuple[Mode, ...]]:
    phi = math.radians(w.phase_deg)
    before = w.offset + w.amplitude * math.sin(phi)
    linear = Pwl((w.delay, w.delay), (before, w.offset))
    if w.amplitude == 0:
        return Pwl((0.0,), (w.offset,)), ()
    # w = A e^{-d tau} [sin(om tau + phi), cos(om tau + phi)]
    om = 2 * math.pi * w.freq
    w0 = w.amplitude * np.array([math.sin(phi), math.cos(phi)])
    return linear, (Mode(w.delay, _rotation(w.damping, om), np.array([1.0, 0.0]), w0),)


def _exp_modes(w: Exp) -> tuple[Pwl, tuple[Mode, ...]]:
    dv = w.v2 - w.v1
    linear = Pwl((w.td1, w.td1, w.td2, w.td2), (w.v1, w.v2, w.v2, w.v1))
    if dv == 0:
        return Pwl((0.0,), (w.v1,)), ()
    one = np.array([1.0])
    return linear, (Mode(w.td1, np.array([[-1.0 / w.tau1]]), one, np.array([-dv])),
                    Mode(w.td2, np.array([[-1.0 / w.tau2]]), one, np.array([dv])))


def _sffm_modes(w: Sffm) -> tuple[Pwl, tuple[Mode, ...]]:
    from scipy.special import jv

    if w.amplitude == 0:
        return Pwl((0.0,), (w.offset,)), ()
    N = w.terms()
    modes = []
    for n in range(-N, N + 1):
        weight = float(jv(n, w.index)) if N else 1.0
        if weight == 0.0:
            continue
        om = 2 * math.pi * (w.carrier + n * w.signal)
        # amplitude * J_n(m) * sin(om t): w = [sin, cos] * amplitude * J_n, from t = 0
        modes.append(Mode(0.0, _rotation(0.0, om), np.array([1.0, 0.0]),
                          np.array([0.0, w.amplitude * weight])))
    return Pwl((0.0,), (w.offset,)), tuple(modes)


def decompose(waveform: Waveform) -> tuple[Waveform, tuple[Mode, ...]]:
    """Split a waveform into a piecewise-linear part and smooth :class:`Mode` s.

    ``waveform(t) == linear(t) + sum(mode(t))`` for ``t >= 0``.  The linear
    part is integrated exactly by the first-order hold on a grid holding its
    breakpoints; each mode is a linear generator added to the state, so a
    sine, an exponential or an FM source is simulated without interpolation
    error.  Piecewise-linear waveforms come back unchanged with no modes.

    Examples
    --------
    >>> lin, modes = decompose(Sine(1.0, 2.0, 0.5))
    >>> t = np.linspace(0.0, 3.0, 7)
    >>> bool(np.allclose(lin.evaluate(t) + modes[0].evaluate(t), Sine(1.0, 2.0, 0.5).evaluate(t)))
    True
    """
    _check(waveform)
    if isinstance(waveform, Sine):
        return _sine_modes(waveform)
    if isinstance(waveform, Exp):
        return _exp_modes(waveform)
    if isinstance(waveform, Sffm):
        return _sffm_modes(waveform)
    return waveform, ()


def left_limits(waveform: Waveform, t: ArrayLike, knots: ArrayLike) -> FloatArray:
    """Left limits ``w(t-)`` of a piecewise-linear waveform at times ``t > knots[0]``.

    ``knots`` are sorted times holding every breakpoint of ``waveform``
    between ``knots[0]`` and ``max(t)`` (e.g. :func:`breakpoints` plus the
    window start).  On the open interval before ``t`` the waveform is linear,
    so the limit is the linear extrapolation of two interior values (exact up
    to rounding).

    Examples
    --------
    >>> left_limits(Pwl((1.0, 1.0), (0.0, 5.0)), [1.0], [0.0, 1.0]).tolist()
    [0.0]
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    kk = np.asarray(knots, dtype=float)
    idx = np.searchsorted(kk, tt, side="left") - 1
    if np.any(idx < 0):
        raise ValueError("left_limits: every t must be after knots[0]")
    return one_sided_limits(waveform, tt, kk[idx])


def right_limits(waveform: Waveform, t: ArrayLike, knots: ArrayLike) -> FloatArray:
    """Right limits ``w(t+)`` at times ``t < knots[-1]``, as :func:`left_limits` does.

    Evaluating exactly at a breakpoint is at the mercy of rounding (a pulse's
    phase ``mod(t - TD, PER)`` may land just before its edge); the limit from
    the open interval after ``t`` is not.

    Examples
    --------
    >>> p = Pulse(0.0, 1.0, 0.0, 0.0, 0.0, 0.3, 0.5)
    >>> right_limits(p, [2.3], [2.3, 2.5]).tolist()
    [0.0]
    """
    tt = np.atleast_1d(np.asarray(t, dtype=float))
    kk = np.asarray(knots, dtype=float)
    idx = np.searchsorted(kk, tt, side="right")
    if np.any(idx >= kk.size):
        raise ValueError("right_limits: every t must be before knots[-1]")
    return one_sided_limits(waveform, tt, kk[idx])


def one_sided_limits(waveform: Waveform, t: FloatArray, other: FloatArray) -> FloatArray:
    """Limits at ``t`` from the side of ``other`` (the neighbouring knots, no breakpoint
    strictly between): the linear piece on that open interval, taken to ``t``.

    Examples
    --------
    >>> one_sided_limits(Pwl((1.0, 1.0), (0.0, 5.0)), np.array([1.0]), np.array([2.0])).tolist()
    [5.0]
    """
    p = t + 0.5 * (other - t)  # midpoint
    q = t + 0.75 * (other - t)
    fp, fq = waveform.evaluate(p), waveform.evaluate(q)
    return fp + (fp - fq) * 2.0


def sided_values(waveform: Waveform, t: FloatArray, beyond: FloatArray, *,
                 tol: float) -> FloatArray:
    """Values at the sorted times ``t``; where a breakpoint lies within ``tol`` of ``t[i]``
    and the waveform jumps there, the limit from the side of ``beyond[i]`` (the next grid
    time for right limits, the previous one for left), never the value evaluated at the
    corner: rounding can put a pulse's phase ``mod(t - TD, PER)`` just before its edge
    (``0.7 - 0.2`` is below 0.5).  Where it is continuous (the limit within 1e-12 of the
    largest value), the value evaluated there.

    Examples
    --------
    >>> p = Pulse(0.0, 5.0, 0.2, 0.0, 0.0, 0.5, 1.5)  # falls at 0.2 + 0.5
    >>> t = np.array([0.699, 0.7, 0.701])
    >>> p.evaluate(t).tolist(), sided_values(p, t, t + 1e-3, tol=1e-12).tolist()
    ([5.0, 5.0, 0.0], [5.0, 0.0, 0.0])
    """
    col = waveform.evaluate(t)
    corners = breakpoints(waveform, float(t[0]) - tol, float(t[-1]) + tol)
    if corners.size:
        at = np.searchsorted(t, corners)
        cand = np.unique(np.concatenate((np.clip(at, 0, t.size - 1),
                                         np.clip(at - 1, 0, t.size - 1))))
        dist = np.min(np.abs(t[cand][:, None] - corners[None, :]), axis=1) \
            if corners.size * cand.size <= 4_000_000 else _nearest(t[cand], corners)
        hit = cand[dist <= tol]
        if hit.size:
            limit = one_sided_limits(waveform, t[hit], beyond[hit])
            # where it is continuous, the value itself (a corner's 0 stays 0, not the
            # extrapolation's 1e-18); where it jumps, the limit
            scale = 1e-12 * max(float(np.max(np.abs(col))), float(np.max(np.abs(limit))),
                                1e-300)
            col[hit] = np.where(np.abs(limit - col[hit]) > scale, limit, col[hit])
    return col


def grid_values(waveform: Waveform, grid: ArrayLike) -> FloatArray:
    """The right-continuous values of ``waveform`` on a sorted time grid: for a
    piecewise-linear waveform (a step, PULSE, PWL, series), at a grid time within rounding
    (1e-12 of the grid's span) of a breakpoint, the limit from the interval after it
    (:func:`sided_values`; past the last time, one more step of the grid's last).  A SIN,
    EXP or SFFM has no jump (its breakpoints are kinks) and is evaluated: the limits'
    linear extrapolation would not be its value.

    Examples
    --------
    >>> grid_values(Pulse(0.0, 5.0, 0.2, 0.0, 0.0, 0.5, 1.5), [0.2, 0.7, 1.0]).tolist()
    [5.0, 0.0, 0.0]
    >>> grid_values(Sine(0.0, 1.0, 1.0), [0.0, 0.25]).tolist()  # evaluated
    [0.0, 1.0]
    """
    t = np.atleast_1d(np.asarray(grid, dtype=float))
    if t.size < 2 or isinstance(waveform, (Sine, Exp, Sffm)):
        return waveform.evaluate(t)
    span = float(t[-1] - t[0])
    beyond = np.append(t[1:], t[-1] + max(float(t[-1] - t[-2]), span * 1e-6, 1e-300))
    return sided_values(waveform, t, beyond, tol=1e-12 * max(span, 1e-300))


def repeats(waveform: Waveform, period: float, grid: ArrayLike, *, rel: float = 1e-9
            ) -> bool:
    """Whether ``waveform`` takes the same values on ``grid`` and one ``period`` on (to
    ``rel`` of its largest), each read as a right limit (:func:`grid_values`: at a pulse's
    corner the evaluated value can round to the other side of its edge, and one grid
    read so and the other not would differ by the whole jump).

    Examples
    --------
    >>> p = Pulse(-1.0, 1.0, 0.2, 0.0, 0.0, 0.5, 1.0)
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> repeats(p, 1.0, t), repeats(p, 0.9, t)
    (True, False)
    """
    t = np.atleast_1d(np.asarray(grid, dtype=float))
    now, later = grid_values(waveform, t), grid_values(waveform, t + period)
    scale = max(float(np.max(np.abs(now), initial=0.0)), 1e-300)
    return not np.max(np.abs(later - now), initial=0.0) > rel * scale


def _nearest(points: FloatArray, corners: FloatArray) -> FloatArray:
    """Distance from each point to the nearest corner (corners sorted)."""
    at = np.clip(np.searchsorted(corners, points), 1, max(corners.size - 1, 1))
    lo = corners[np.clip(at - 1, 0, corners.size - 1)]
    hi = corners[np.clip(at, 0, corners.size - 1)]
    return np.minimum(np.abs(points - lo), np.abs(points - hi))


Waveform = Step | Sine | Pulse | Pwl | Series | Exp | Sffm
#: The waveform classes, for isinstance checks.
WAVEFORM_TYPES = (Step, Sine, Pulse, Pwl, Series, Exp, Sffm)


def _check(waveform: object) -> None:
    if not isinstance(waveform, WAVEFORM_TYPES):
        raise TypeError(
            "waveform must be Step, Sine, Pulse, Pwl, Series, Exp or Sffm, got "
            f"{type(waveform).__name__}"
        )


def value_at(waveform: Waveform, t: float) -> float:
    """``waveform`` at one finite time ``t``: the same number as ``sample(waveform, [t])[0]``,
    bit for bit, without the arrays (a PWL's or a series' interpolation in plain floats,
    :func:`_interp`'s steps one by one; every other kind, and a time that is not finite,
    through ``evaluate``).  An implicit integrator asks for its inputs one time at a
    time, tens of thousands of times a run: ``evaluate`` on one time is ~15 numpy calls.

    Examples
    --------
    >>> w = Series((0.0, 1.0, 2.0), (0.0, 1.0, 0.0), periodic=True)
    >>> value_at(w, 2.5), float(sample(w, [2.5])[0])
    (0.5, 0.5)
    """
    _check(waveform)
    if not isinstance(waveform, (Pwl, Series)) or not math.isfinite(t):
        return float(waveform.evaluate(np.array([float(t)]))[0])
    tp, vp, t = waveform.times, waveform.values, float(t)
    if isinstance(waveform, Series) and waveform.periodic:
        t = tp[0] + (t - tp[0]) % waveform.period  # np.mod's floored remainder
        if t >= tp[-1]:  # (rounded up to exactly T: the next period's start)
            t = tp[0]
    n = len(tp)
    if n == 1:
        return vp[0]
    idx = bisect_right(tp, t)  # searchsorted(side="right")
    if idx == 0:
        return vp[0]
    if idx >= n:
        return vp[-1]
    t0, t1 = tp[idx - 1], tp[idx]
    width = t1 - t0
    frac = min(max((t - t0) / width, 0.0), 1.0) if width > 0 else 1.0
    return vp[idx - 1] + (vp[idx] - vp[idx - 1]) * frac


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


def jumps(waveform: Waveform, t_start: float, t_end: float) -> FloatArray:
    """The breakpoints of ``waveform`` strictly inside ``(t_start, t_end)`` where its value
    jumps: its left and right limits differ by more than 1e-12 of the largest limit there
    (the limits are extrapolations, exact to rounding).

    Examples
    --------
    >>> jumps(Pwl((0.0, 1.0, 1.0, 2.0), (0.0, 0.0, 5.0, 6.0)), 0.0, 3.0).tolist()
    [1.0]
    >>> jumps(Pulse(0.0, 1.0, 0.5, 0.0, 0.1, 0.2, 1.0), 0.0, 2.0).tolist()  # TR 0, TF 0.1
    [0.5, 1.5]
    """
    a, b = _window(t_start, t_end)
    points = np.unique(breakpoints(waveform, a, b))
    inside = points[(points > a) & (points < b)]
    if not inside.size:
        return inside
    knots = np.unique(np.concatenate([[a], points, [b]]))
    left = left_limits(waveform, inside, knots)
    right = right_limits(waveform, inside, knots)
    scale = max(float(np.abs(left).max()), float(np.abs(right).max()), 1e-300)
    return inside[np.abs(right - left) > 1e-12 * scale]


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
