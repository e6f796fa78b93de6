"""Rod loading: loads at every taper's top from the wave solution; the modified Goodman diagram.

The Gibbs solution of :mod:`ve_circuits.wells.downhole` holds at every depth,
not only at the pump: for harmonic ``k`` the displacement and load at the top
of taper ``j`` follow from the surface card through the chain matrix of the
tapers above it (``det M = 1``)::

    [U_j, F_j] = M_above^-1 [U_0, F_0] = [[D, -B], [-C, A]] [U_0, F_0]

and the mean load there is the surface card's mean less the buoyant weight of
the rods above (the effective, buoyed tension, as the pump card: the fluid
pressure on the rod's cross-section at the taper is not added).  The top
taper's loads are the measured polished-rod loads themselves.

**Modified Goodman** (API RP 11BR): with the grade's minimum tensile strength
``T``, a service factor ``SF`` and the stresses ``Smax = Fmax / A``,
``Smin = Fmin / A`` at the taper's top, the allowable stress is
``Sa = (T / 4 + 0.5625 Smin) SF`` and the loading ``(Smax - Smin) / (Sa - Smin)``;
above 100 % the taper is overloaded.  A compressive ``Smin`` is outside the
diagram (flagged: buckling, not fatigue, governs).

Examples
--------
>>> from ve_circuits.units import KSI
>>> g = goodman(smax=30 * KSI, smin=10 * KSI, tensile=115 * KSI, service_factor=1.0)
>>> round(g.allowable / KSI, 3), round(g.loading, 4)   # (115/4 + 5.625) ksi; 20 / 24.375
(34.375, 0.8205)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError
from ve_circuits.units import FT, IN, KLBF, KSI, LBF
from ve_circuits.wells.line import string_chain
from ve_circuits.wells.roddata import GRADES
from ve_circuits.wells.rodstring import RodString

__all__ = [
    "DEFAULT_GRADE",
    "DEFAULT_SERVICE_FACTOR",
    "Goodman",
    "RodLoading",
    "TaperLoad",
    "check_grade",
    "check_service_factor",
    "goodman",
    "loads_at_depths",
    "plot_goodman",
    "rod_loading",
]

FloatArray = NDArray[np.float64]
#: Grade taken when neither the rods nor the well name one (said in the report).
DEFAULT_GRADE = "D"
#: Service factor taken when none is given: 1.0, non-corrosive fluid (said).
DEFAULT_SERVICE_FACTOR = 1.0


@dataclass(frozen=True)
class Goodman:
    """One point of the modified Goodman diagram (Pa)."""

    smax: float
    smin: float
    tensile: float
    service_factor: float

    @property
    def allowable(self) -> float:
        """``Sa = (T / 4 + 0.5625 Smin) SF`` [Pa]."""
        return (self.tensile / 4 + 0.5625 * self.smin) * self.service_factor

    @property
    def loading(self) -> float:
        """``(Smax - Smin) / (Sa - Smin)`` (1.0 = 100 %)."""
        denominator = self.allowable - self.smin
        if denominator <= 0:
            return math.inf
        return (self.smax - self.smin) / denominator


def goodman(*, smax: float, smin: float, tensile: float, service_factor: float) -> Goodman:
    """The modified Goodman loading of a stress range (checks its inputs).

    >>> round(goodman(smax=40e6, smin=0.0, tensile=4e8, service_factor=0.9).loading, 4)
    0.4444
    """
    for name, value in (("smax", smax), ("smin", smin), ("tensile", tensile),
                        ("service_factor", service_factor)):
        if not math.isfinite(value):
            raise AnalysisError(f"Goodman: {name} must be finite, got {value!r}")
    if tensile <= 0:
        raise AnalysisError(f"Goodman: the tensile strength must be positive, got {tensile!r}")
    check_service_factor(service_factor)
    return Goodman(smax, smin, tensile, service_factor)


def check_service_factor(value: float) -> float:
    """A Goodman service factor: in (0, 1.5] (1.0 non-corrosive; 0.65-0.9 salt water, H2S).

    >>> check_service_factor(0.9)
    0.9
    """
    if not (math.isfinite(value) and 0 < value <= 1.5):
        raise AnalysisError(f"the Goodman service factor must be in (0, 1.5] (1.0 "
                            f"non-corrosive, 0.65-0.9 salt water or H2S), got {value!r}")
    return value


def check_grade(name: str, *, where: str = "") -> str:
    """A rod grade's key (:data:`~ve_circuits.wells.roddata.GRADES`), any case (``where``:
    a prefix for the refusal, e.g. the taper's).

    >>> check_grade("kd")
    'KD'
    """
    key = str(name).strip().upper()
    if key not in GRADES:
        raise AnalysisError(f"{where}unknown rod grade {name!r} (expected one of "
                            f"{', '.join(GRADES)})")
    return key


@dataclass(frozen=True)
class TaperLoad:
    """Loads, stresses and Goodman loading at the top of one taper (SI)."""

    index: int
    depth: float
    description: str
    area: float
    grade: str
    load: FloatArray
    goodman: Goodman | None  # None: not a steel rod (the steel diagram does not apply)
    #: The load at the taper's bottom over the stroke (the next taper's top, the pump's
    #: for the last), when the card gives it: a fiberglass rod must stay in tension there.
    bottom: FloatArray | None = None
    material: str = "steel"

    @property
    def max_load(self) -> float:
        return float(np.max(self.load))

    @property
    def bottom_min(self) -> float | None:
        """The least load at the taper's bottom [N] (None: not known)."""
        return None if self.bottom is None else float(np.min(self.bottom))

    @property
    def min_load(self) -> float:
        return float(np.min(self.load))

    @property
    def loading(self) -> float:
        return math.nan if self.goodman is None else self.goodman.loading

    @property
    def compressive(self) -> bool:
        return self.min_load < 0


@dataclass(frozen=True)
class RodLoading:
    """Rod loading of a string: one :class:`TaperLoad` per taper, top down."""

    tapers: tuple[TaperLoad, ...]
    service_factor: float
    assumptions: tuple[str, ...]

    @property
    def worst(self) -> TaperLoad:
        """The most loaded taper (of those with a Goodman loading; else the top one)."""
        rated = [t for t in self.tapers if t.goodman is not None]
        return max(rated, key=lambda t: t.loading) if rated else self.tapers[0]

    @property
    def overloaded(self) -> tuple[TaperLoad, ...]:
        return tuple(t for t in self.tapers if t.loading > 1.0)

    @property
    def compressed_fiberglass(self) -> tuple[TaperLoad, ...]:
        """Fiberglass tapers whose bottom goes into compression over the stroke (the
        makers' rule: fiberglass rods stay in tension; sinker bars below keep them so)."""
        return tuple(t for t in self.tapers if t.material == "fiberglass"
                     and t.bottom_min is not None and t.bottom_min < 0)

    def problems(self) -> tuple[str, ...]:
        """The negative verdicts, in words: a taper over its Goodman allowable, a
        fiberglass taper in compression at its bottom."""
        out = [(f"taper {t.index} ({t.description}) is loaded to {t.loading:.0%} of its "
                f"modified Goodman allowable (grade {t.grade}, SF {self.service_factor:g}): "
                "over 100 %") if math.isfinite(t.loading) else
               (f"taper {t.index} ({t.description}): its least stress "
                f"{t.goodman.smin / KSI:.1f} ksi is at or above its modified Goodman "
                f"allowable {t.goodman.allowable / KSI:.1f} ksi (grade {t.grade}, SF "
                f"{self.service_factor:g}): no range of stress is left")
               for t in self.overloaded]
        out += [f"taper {t.index} ({t.description}) goes into compression at its bottom "
                f"(least load {t.bottom_min / LBF:,.0f} lbf): fiberglass rods must stay in "
                "tension -- more sinker bars below, or a slower or shorter stroke"
                for t in self.compressed_fiberglass]
        return tuple(out)

    def lines(self, *, source: str) -> list[str]:
        """The report's lines (oilfield units), the loads' ``source`` said."""
        out = [f"  rod loading  : modified Goodman, SF {self.service_factor:g} "
               f"(loads at each taper's top {source})"]
        for t in self.tapers:
            g = t.goodman
            if g is None:  # (a fiberglass taper: its bottom's least load, what limits it)
                bottom = "" if t.bottom_min is None else \
                    f"; least at its bottom {t.bottom_min / KLBF:.2f} klbf"
                out.append(f"    taper {t.index} {t.description} at {t.depth / FT:,.0f} ft: "
                           f"{t.max_load / KLBF:.2f}/{t.min_load / KLBF:.2f} klbf{bottom}; not "
                           "steel: no modified Goodman loading"
                           + ("  IN COMPRESSION" if t in self.compressed_fiberglass else ""))
                continue
            flag = "  OVERLOADED" if t.loading > 1 else ""
            flag += "  (compressive minimum: buckling, not fatigue)" if t.compressive else ""
            out.append(
                f"    taper {t.index} {t.description} at {t.depth / FT:,.0f} ft, grade "
                f"{t.grade}: {t.max_load / KLBF:.2f}/{t.min_load / KLBF:.2f} klbf, Smax "
                f"{g.smax / KSI:.1f} Smin {g.smin / KSI:.1f} Sa {g.allowable / KSI:.1f} ksi: "
                f"{_percent(t)}{flag}")
        return out


def _percent(t: TaperLoad) -> str:
    """A taper's Goodman loading in words: a percentage, or, with its least stress at or
    above the allowable (no range left), that it is above it."""
    if math.isfinite(t.loading):
        return f"{t.loading:.0%}"
    return "beyond it (Smin at or above Sa)"


def loads_at_depths(dh: object, rods: RodString, depths: Sequence[float]) -> FloatArray:
    """Rod load over the stroke at each depth [N], shape ``(len(depths), n)``.

    ``dh`` is a :class:`~ve_circuits.wells.downhole.DownholeCard` (its uniform
    surface card, harmonics and damping); a depth is measured along the string
    from the polished rod [m], 0 to the pump.  At the pump depth this is the
    pump card.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.line import Damping
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> dh = SimpleNamespace(surface_position=np.zeros(33), harmonics=4, period=6.0,
    ...                      surface_load=np.full(33, 1e4 + rods.buoyant_weight),
    ...                      damping=Damping("viscous", c=0.3))
    >>> top, pump = loads_at_depths(dh, rods, [0.0, rods.length])[:, 0]
    >>> round(pump), bool(abs(top - pump - rods.buoyant_weight) < 1e-6)  # static: rods weigh
    (10000, True)
    """
    x = np.asarray(dh.surface_position, dtype=float)[:-1]
    f = np.asarray(dh.surface_load, dtype=float)[:-1]
    n, k = x.size, int(dh.harmonics)
    omega = 2 * math.pi * np.arange(1, k + 1) / dh.period
    ux, fx = np.fft.rfft(x) / n, np.fft.rfft(f) / n
    out = np.empty((len(depths), n))
    for row, depth in enumerate(depths):
        above = _sections_above(rods, float(depth))
        spec = np.zeros(n // 2 + 1, dtype=complex)
        spec[0] = fx[0] - RodString(above, rods.fluid_sg).buoyant_weight if above else fx[0]
        if above:
            m = string_chain(1j * omega, above, dh.damping)
            spec[1:k + 1] = -m[:, 1, 0] * ux[1:k + 1] + m[:, 0, 0] * fx[1:k + 1]
        else:
            spec[1:k + 1] = fx[1:k + 1]
        out[row] = np.fft.irfft(spec * n, n)
    return out


def _sections_above(rods: RodString, depth: float) -> tuple:
    if not 0 <= depth <= rods.length * (1 + 1e-12):
        raise AnalysisError(f"depth {depth / FT:,.1f} ft is not on the string "
                            f"(0 to {rods.length / FT:,.1f} ft)")
    out, top = [], 0.0
    from dataclasses import replace

    for sec in rods.sections:
        if depth <= top + 1e-9:
            break
        take = min(sec.length, depth - top)
        out.append(sec if take >= sec.length else replace(sec, length=take))
        top += sec.length
    return tuple(out)


def _grades(rods: RodString, grades: Sequence[str] | str | None) -> tuple[list[str], list[str]]:
    n = len(rods.sections)
    notes: list[str] = []
    if isinstance(grades, str):
        grades = [grades] * n
    if grades is not None and len(grades) != n:
        raise AnalysisError(f"{len(grades)} rod grades for {n} tapers: give one grade, or "
                            "one per taper")
    out = []
    for i, sec in enumerate(rods.sections):
        name = getattr(sec, "grade", None) or (grades[i] if grades is not None else None)
        if name is None:
            name = DEFAULT_GRADE
            if getattr(sec, "material", "steel") == "steel":  # (a grade is a steel's)
                notes.append(f"taper {i + 1}: grade {DEFAULT_GRADE} assumed ("
                             f"{GRADES[DEFAULT_GRADE].tensile_strength / KSI:.0f} ksi; not "
                             "given)")
        out.append(check_grade(name, where=f"taper {i + 1}: "))
    return out, notes


def rod_loading(dh: object, rods: RodString, *, grades: Sequence[str] | str | None = None,
                service_factor: float | None = None) -> RodLoading:
    """Loads at the top of every taper and their modified Goodman loading.

    ``grades``: one grade for every taper or one per taper (a section's own
    ``grade``, when the rods file gives one, comes first); default
    :data:`DEFAULT_GRADE`.  ``service_factor``: default 1.0 (non-corrosive).
    Both defaults are listed in :attr:`RodLoading.assumptions`.  The top
    taper's loads are the measured polished-rod loads.
    """
    names, notes = _grades(rods, grades)
    if service_factor is None:
        service_factor = DEFAULT_SERVICE_FACTOR
        notes.append(f"service factor {DEFAULT_SERVICE_FACTOR:g} (non-corrosive; not given)")
    tops = np.cumsum([0.0] + [s.length for s in rods.sections[:-1]])
    given = getattr(dh, "taper_loads", None)
    if given is not None:  # the card's own (the drag march's, or a predicted ladder's)
        loads = np.array(given, dtype=float)
        if loads.shape != (len(rods.sections), np.size(dh.surface_load) - 1):
            raise AnalysisError(f"the downhole card's taper loads are {loads.shape}, not one "
                                f"row a taper of {len(rods.sections)} on the card's grid")
    else:
        loads = loads_at_depths(dh, rods, tops)
    loads[0] = np.asarray(dh.surface_load, dtype=float)[:-1]
    tapers = []
    for i, (sec, depth) in enumerate(zip(rods.sections, tops, strict=True)):
        load = loads[i]
        g = None
        if getattr(sec, "material", "steel") == "steel":
            g = goodman(smax=float(load.max()) / sec.area, smin=float(load.min()) / sec.area,
                        tensile=GRADES[names[i]].tensile_strength,
                        service_factor=service_factor)
        else:
            notes.append(f"taper {i + 1}: {sec.material} rods: the modified Goodman diagram "
                         "is for steel; its loading is not computed (use the maker's diagram)")
        desc = sec.describe() if hasattr(sec, "describe") else f"{sec.diameter / IN:.4g} in"
        bottom = loads[i + 1] if i + 1 < len(loads) else _pump_load(dh)
        tapers.append(TaperLoad(i + 1, float(depth), desc, sec.area, names[i], load, g,
                                bottom, getattr(sec, "material", "steel")))
    return RodLoading(tuple(tapers), service_factor, tuple(notes))


def _pump_load(dh: object) -> FloatArray | None:
    """The card's pump load over one open period, when it has one."""
    pump = getattr(dh, "pump_load", None)
    return None if pump is None else np.asarray(pump, dtype=float)[:-1]


def plot_goodman(loading: RodLoading, *, ax=None, title: str | None = None):
    """The modified Goodman diagram (ksi) with each taper's stress range; returns the axes.

    For each grade in use: the allowable line ``Sa(Smin)`` from ``Smin = 0`` to
    where it meets ``Smax = Smin``; each taper a vertical bar from ``Smin`` to
    ``Smax`` at its ``Smin`` (red if over 100 %), a circle at its allowable ``Sa``,
    labelled with its loading.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.5, 5))
    sf = loading.service_factor
    top = 0.0
    rated = [t for t in loading.tapers if t.goodman is not None]
    for name in dict.fromkeys(t.grade for t in rated):
        tensile = GRADES[name].tensile_strength / KSI
        end = tensile / 4 * sf / (1 - 0.5625 * sf) if 0.5625 * sf < 1 else tensile
        smin = np.linspace(0.0, end, 50)
        ax.plot(smin, (tensile / 4 + 0.5625 * smin) * sf, lw=1.5,
                label=f"grade {name} allowable Sa (T = {tensile:.0f} ksi, SF {sf:g})")
        top = max(top, end)
    for i, t in enumerate(rated):
        lo, hi = t.goodman.smin / KSI, t.goodman.smax / KSI
        sa = t.goodman.allowable / KSI
        color = "C3" if t.loading > 1 else "C2"
        ax.plot([lo, lo], [lo, hi], color=color, lw=4, solid_capstyle="butt")
        ax.plot([lo], [sa], "o", color=color, ms=5, mfc="white")
        ax.annotate(f"taper {t.index}: {_percent(t)} (Smax {hi:.1f}, Sa {sa:.1f} ksi)",
                    (lo, hi), textcoords="offset points", xytext=(8, 14 * i - 4), fontsize=8,
                    arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.6})
        top = max(top, hi, lo)
    ax.plot([0, top * 1.1], [0, top * 1.1], color="0.5", lw=0.8, ls="--", label="Smax = Smin")
    ax.set_xlim(min(0.0, *(t.goodman.smin / KSI for t in rated)), max(top, 1.0) * 1.1)
    ax.set_ylim(0, max(top, 1.0) * 1.15)
    ax.set_xlabel("minimum stress Smin [ksi]")
    ax.set_ylabel("maximum stress Smax [ksi]")
    ax.set_title(title or "modified Goodman diagram (bars: stress range at each taper's top)",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return ax


def _klbf(value: float) -> str:
    return f"{value / KLBF:,.2f} klbf"
