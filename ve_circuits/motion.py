"""Polished-rod motion: the one module that says how the polished rod moves over a stroke.

Every motion is a fraction of the stroke over the stroke's *phase*: ``q(p)`` with
``p`` in ``[0, 1)`` from the bottom of the stroke (``q = 0``) and ``q = 1`` at the
top, and its exact derivatives ``dq/dp``, ``d2q/dp2``.  With a stroke ``S`` and
a period ``T`` at constant crank speed the polished rod is at
``x(t) = S q(t / T)``, moves at ``v = S q'(t/T) / T`` and accelerates at
``a = S q''(t/T) / T^2``.

* :class:`HarmonicMotion` -- ``q = (1 - cos 2 pi p) / 2``.
* :class:`SliderCrankMotion` -- a crank of radius ``R = S / 2`` and a connecting rod
  ``L = R / ratio`` driving a slider in line with the crank centre:
  ``x = R (1 - cos th) + L (1 - sqrt(1 - (ratio sin th)^2))``, ``th = 2 pi p``.
* :class:`TabulatedMotion` -- a polished-rod position over one stroke from a file
  (``t,position`` or one column uniform in time), as a periodic cubic spline.
* The pumping unit's four-bar linkage -- :class:`ve_circuits.unit.LinkageMotion`,
  which follows the same protocol (:class:`Motion`).

``pump.predict`` drives its rod string with :func:`rod_kinematics`; the card
reader times a card sampled by position with :func:`phase_of_position`;
``pump.handcalc`` takes :func:`motion_function`.

Examples
--------
>>> m = HarmonicMotion()
>>> x, v, a = rod_kinematics(m, np.array([0.0, 2.5]), stroke=2.0, period=10.0)
>>> [round(float(u), 12) for u in x], round(float(a[0]), 12) == round((2 * np.pi / 10) ** 2, 12)
([0.0, 1.0], True)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ve_circuits.errors import NetlistError
from ve_circuits.numerics.stats import median

__all__ = [
    "KINEMATICS_SAMPLES",
    "HarmonicMotion",
    "KinematicsError",
    "Motion",
    "SliderCrankMotion",
    "TabulatedMotion",
    "kinematics_curve",
    "motion_from_spec",
    "motion_function",
    "phase_of_position",
    "rod_kinematics",
]

FloatArray = NDArray[np.float64]
#: Samples of the normalised curve used to invert a motion (then refined by Newton).
KINEMATICS_SAMPLES = 4001
#: Largest kinematics file read (bytes).
MAX_KINEMATICS_BYTES = 64 * 2**20


class KinematicsError(NetlistError):
    """A kinematics specification or file that cannot be used (names the file)."""


@runtime_checkable
class Motion(Protocol):
    """What every polished-rod motion gives: the fraction of the stroke over the phase."""

    description: str

    def fraction(self, phase: ArrayLike) -> FloatArray:
        """``q(p)``: position as a fraction of the stroke, 0 at the bottom (``p = 0``)."""
        ...

    def derivatives(self, phase: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(dq/dp, d2q/dp2)``, exact."""
        ...


@dataclass(frozen=True)
class HarmonicMotion:
    """``q = (1 - cos 2 pi p) / 2``: a crank with an infinitely long connecting rod.

    >>> bool(np.isclose(HarmonicMotion().derivatives(0.25)[0], np.pi))
    True
    """

    description: str = "harmonic kinematics: polished rod x = S/2 (1 - cos 2 pi t/T)"

    def fraction(self, phase: ArrayLike) -> FloatArray:
        return 0.5 * (1 - np.cos(2 * np.pi * np.asarray(phase, dtype=float)))

    def derivatives(self, phase: ArrayLike) -> tuple[FloatArray, FloatArray]:
        th = 2 * np.pi * np.asarray(phase, dtype=float)
        return np.pi * np.sin(th), 2 * np.pi**2 * np.cos(th)


@dataclass(frozen=True)
class SliderCrankMotion:
    """An in-line slider crank of crank / connecting-rod ratio ``ratio`` (0 <= ratio < 1).

    The stroke is twice the crank radius; ``ratio = 0`` is harmonic.

    >>> m = SliderCrankMotion(0.3)
    >>> float(m.fraction(0.5)), bool(m.fraction(0.25) > 0.5)
    (1.0, True)
    """

    ratio: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ratio) and 0 <= self.ratio < 1):
            raise ValueError(f"crank ratio must be in [0, 1), got {self.ratio!r}")

    @property
    def description(self) -> str:
        return (f"slider-crank kinematics (crank/rod ratio {self.ratio:g}, constant crank "
                "speed)")

    def fraction(self, phase: ArrayLike) -> FloatArray:
        th = 2 * np.pi * np.asarray(phase, dtype=float)
        r = self.ratio
        x = 0.5 * (1 - np.cos(th))
        if r > 0:
            x = x + 0.5 / r * (1 - np.sqrt(1 - (r * np.sin(th)) ** 2))
        return x

    def derivatives(self, phase: ArrayLike) -> tuple[FloatArray, FloatArray]:
        th = 2 * np.pi * np.asarray(phase, dtype=float)
        w = 2 * np.pi
        r, sin, cos = self.ratio, np.sin(th), np.cos(th)
        dx, d2x = 0.5 * sin, 0.5 * cos
        if r > 0:
            q = np.sqrt(1 - (r * sin) ** 2)
            rod = 0.5 / r
            dx = dx + rod * r**2 * sin * cos / q
            d2x = d2x + rod * (r**2 * (cos**2 - sin**2) / q + r**4 * sin**2 * cos**2 / q**3)
        return w * dx, w**2 * d2x


@dataclass(frozen=True)
class TabulatedMotion:
    """A polished-rod motion from samples over one stroke: a periodic cubic spline.

    ``phase`` from 0 (the bottom) to 1 inclusive, ``q`` from 0 to 1 with
    ``q[-1] == q[0]``.
    """

    phase: FloatArray
    q: FloatArray
    description: str = "tabulated polished-rod kinematics"

    def _spline(self):
        from scipy.interpolate import CubicSpline

        return CubicSpline(self.phase, self.q, bc_type="periodic")

    def fraction(self, phase: ArrayLike) -> FloatArray:
        return self._spline()(np.mod(np.asarray(phase, dtype=float), 1.0))

    def derivatives(self, phase: ArrayLike) -> tuple[FloatArray, FloatArray]:
        s, p = self._spline(), np.mod(np.asarray(phase, dtype=float), 1.0)
        return s(p, 1), s(p, 2)


def rod_kinematics(motion: Motion, t: ArrayLike, *, stroke: float, period: float
                   ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Polished-rod position [m] above the bottom, velocity [m/s], acceleration [m/s^2].

    At constant crank speed: ``t = 0`` at the bottom of the stroke.

    >>> x, v, a = rod_kinematics(SliderCrankMotion(0.25), [0.0], stroke=1.0, period=1.0)
    >>> round(float(a[0]), 9) == round(0.5 * (2 * np.pi) ** 2 * 1.25, 9)
    True
    """
    p = np.asarray(t, dtype=float) / period
    d1, d2 = motion.derivatives(p)
    return stroke * motion.fraction(p), stroke * d1 / period, stroke * d2 / period**2


def motion_function(motion: Motion, *, stroke: float, period: float
                    ) -> Callable[[float], tuple[float, float, float]]:
    """``t -> (x, v, a)`` for one time (the form :mod:`ve_circuits.pump.handcalc` takes).

    >>> f = motion_function(HarmonicMotion(), stroke=2.0, period=4.0)
    >>> [round(u, 12) for u in f(1.0)]
    [1.0, 1.570796326795, 0.0]
    """

    def at(t: float) -> tuple[float, float, float]:
        x, v, a = rod_kinematics(motion, np.array([t]), stroke=stroke, period=period)
        return float(x[0]), float(v[0]), float(a[0])

    return at


def kinematics_curve(spec: str | Motion, *, source: str = "<card>",
                     samples: int = KINEMATICS_SAMPLES) -> tuple[FloatArray, FloatArray, str]:
    """The motion over one stroke, normalised, on a grid: ``(phase, q, description)``.

    ``spec``: a :class:`Motion`, or text for :func:`motion_from_spec`.

    >>> phase, q, text = kinematics_curve("harmonic")
    >>> float(q[0]), float(q[len(q) // 2]), text.split(":")[0]
    (0.0, 1.0, 'harmonic kinematics')
    """
    motion = spec if isinstance(spec, Motion) else motion_from_spec(spec, source=source)
    phase = np.linspace(0.0, 1.0, samples)
    q = np.asarray(motion.fraction(phase), dtype=float)
    if isinstance(motion, SliderCrankMotion):
        q = q / np.max(q)
    return phase, q, motion.description


def motion_from_spec(spec: str, *, source: str = "<card>") -> Motion:
    """``"harmonic"``, ``"crank:R,ratio"`` or the name of a kinematics file.

    Raises :class:`KinematicsError` naming the card (or the file) and what was expected.

    >>> motion_from_spec("crank:50,0.3").ratio
    0.3
    """
    spec = spec.strip()
    if spec == "harmonic":
        return HarmonicMotion()
    if spec.startswith("crank:"):
        try:
            radius, ratio = (float(v) for v in spec[6:].split(","))
        except ValueError:
            raise KinematicsError(f"kinematics {spec!r}: expected crank:R,ratio (crank radius "
                                  "in the card's position unit, crank / connecting-rod "
                                  "length), e.g. crank:50,0.3", source=source) from None
        if not (radius > 0 and 0 <= ratio < 1):
            raise KinematicsError(f"kinematics {spec!r}: need R > 0 and 0 <= ratio < 1",
                                  source=source)
        return SliderCrankMotion(ratio)
    return _motion_file(Path(spec))


def _motion_file(path: Path) -> TabulatedMotion:
    from ve_circuits.safeio import read_input

    def refused(message: str, **where: str) -> KinematicsError:
        return KinematicsError(f"kinematics: not 'harmonic', 'crank:R,ratio' or a readable "
                               f"file ({message})", **where)

    data = read_input(path, what="a kinematics file", limit=MAX_KINEMATICS_BYTES,
                      error=refused)
    try:
        rows = [ln for ln in data.decode("utf-8-sig").splitlines()
                if ln.strip() and not ln.lstrip().startswith("#")]
    except UnicodeDecodeError as err:
        raise refused(str(err), source=str(path)) from None
    table = _numbers(rows, path)
    x = table[:, -1]
    t = table[:, 0] if table.shape[1] == 2 else np.arange(x.size, dtype=float)
    _check_stroke(t, x, path)
    period = t[-1] - t[0] + (0 if x[-1] == x[0] else median(np.diff(t)))
    t = np.append(t - t[0], period) if x[-1] != x[0] else t - t[0]
    x = np.append(x, x[0]) if x[-1] != x[0] else x
    k = int(np.argmin(x[:-1]))
    ph = ((t - t[k]) / period) % 1.0
    order = np.argsort(ph[:-1], kind="stable")
    ph, x = np.append(ph[:-1][order], 1.0), np.append(x[:-1][order], x[k])
    q = (x - x.min()) / np.ptp(x)
    return TabulatedMotion(ph, q, f"polished-rod kinematics from {path}")


def _check_stroke(t: FloatArray, x: FloatArray, path: Path) -> None:
    """A kinematics file's own faults, named as its (not the card's): time that does not
    increase, a position that turns more than twice in one stroke."""
    if np.any(np.diff(t) <= 0):
        row = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 2
        raise KinematicsError(f"kinematics file: time does not increase at data row {row}",
                              source=str(path), expected="one stroke in time order")
    steps = np.sign(np.diff(x))
    steps = steps[steps != 0]
    turns = int(np.count_nonzero(steps[1:] != steps[:-1]))
    if turns > 2:
        raise KinematicsError(f"kinematics file: the position turns {turns} times; one stroke "
                              "rises once and falls once", source=str(path),
                              expected="polished-rod position over one stroke")


def _numbers(rows: list[str], path: Path) -> FloatArray:
    def split(line: str) -> list[str]:
        for sep in (",", ";", "\t"):
            if sep in line:
                return [f.strip() for f in line.split(sep)]
        return line.split()

    def number(text: str) -> bool:
        try:
            return math.isfinite(float(text))
        except ValueError:
            return False

    if rows and not all(number(f) for f in split(rows[0])):
        rows = rows[1:]  # a header
    try:
        table = np.array([[float(f) for f in split(r)] for r in rows])
    except ValueError:
        raise KinematicsError("kinematics file: rows must be numbers (t,position or "
                              "position)", source=str(path)) from None
    if table.ndim != 2 or table.shape[0] < 8 or table.shape[1] not in (1, 2) \
            or not np.all(np.isfinite(table)) or np.ptp(table[:, -1]) <= 0:
        raise KinematicsError("kinematics file: at least 8 rows of finite t,position (or "
                              "position alone, uniform in time over one stroke) that move",
                              source=str(path))
    return table


def phase_of_position(motion: Motion, q: ArrayLike, *, rising: ArrayLike,
                      samples: int = KINEMATICS_SAMPLES) -> FloatArray:
    """The phase at which ``motion`` is at the fractions ``q``, on the up or down branch.

    ``rising`` (booleans, one per sample): on the upstroke (phase from the bottom to
    the top) or the downstroke.  The grid inverse is refined by safeguarded Newton
    steps on the exact derivative, so a smooth motion is inverted to rounding.

    >>> m = HarmonicMotion()
    >>> p = phase_of_position(m, [0.5, 0.5], rising=[True, False])
    >>> [round(float(u), 12) for u in p]
    [0.25, 0.75]
    """
    q = np.asarray(q, dtype=float)
    rising = np.asarray(rising, dtype=bool)
    phase = np.linspace(0.0, 1.0, samples)
    curve = np.asarray(motion.fraction(phase), dtype=float)
    top = int(np.argmax(curve))
    curve = (curve - curve[0]) / (curve[top] - curve[0])
    up_q, up_ph = np.maximum.accumulate(curve[:top + 1]), phase[:top + 1]
    down_q, down_ph = np.minimum.accumulate(curve[top:]), phase[top:]
    out = np.where(rising, np.interp(q, up_q, up_ph), np.interp(-q, -down_q, down_ph))
    return _newton(motion, q, out, rising, phase[top])


def _newton(motion: Motion, q: FloatArray, ph: FloatArray, rising: FloatArray,
            top: float) -> FloatArray:
    low = np.where(rising, 0.0, top)
    high = np.where(rising, top, 1.0)
    scale = float(motion.fraction(top) - motion.fraction(0.0))
    base = float(motion.fraction(0.0))
    for _ in range(6):
        d1, _ = motion.derivatives(ph)
        f = (np.asarray(motion.fraction(ph)) - base) / scale - q
        step = np.where(np.abs(d1) > 1e-6, f * scale / np.where(d1 == 0, 1.0, d1), 0.0)
        ph = np.clip(ph - step, low, high)
    return ph
