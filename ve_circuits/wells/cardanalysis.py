"""Card analysis: fillage, displacement, pump pressures, fluid level and PRHP from a downhole card.

The numbers a production engineer reads off a pump card, computed from the
downhole card (:class:`~ve_circuits.wells.downhole.DownholeCard`) and the well
(:class:`~ve_circuits.wells.wellfile.WellFile`).  SI inside; every default and
assumption is listed in :attr:`CardAnalysis.assumptions`.

**The fillage construction** (the load-off corner on the downstroke):

1. the *plateaus*: the lower and upper load levels of the pump card are the
   medians of the loads below and above the middle of the load range
   (:meth:`DownholeCard.load_levels`); the *fluid load* ``Fo`` is their
   difference and the *mid-load* their mean;
2. the *top* and *bottom* of the plunger stroke are the extreme pump positions;
   the *gross plunger stroke* ``Sg`` is their difference;
3. the *load-off point* is where the downstroke, followed from the top of the
   stroke, first falls through the mid-load and stays below it (for at least
   2 % of the stroke's samples), its position interpolated linearly: there the
   travelling valve opens (the plunger meets liquid);
4. the *effective plunger stroke* ``Se`` is the travel from the load-off point
   to the bottom of the stroke (the travel with the travelling valve open, the
   liquid delivered per stroke is ``Ap Se``), and **pump fillage** is
   ``Se / Sg``.  A downstroke that never falls through the mid-load gives
   fillage 0 (nothing discharged); the fillage of a card without a fluid load
   (``Fo`` below 2 % of the buoyant rod weight) is not defined (NaN, said).

The upstroke's pick-up point (where the load first rises through the mid-load)
is reported too: the travel to it is the load-transfer travel (rod stretch on
a full pump; longer with gas, unanchored tubing or a leaking standing valve).

**Pressures**: ``Fo = (Pd - Pi) Ap`` with the discharge pressure
``Pd = P_tubing + gradient x depth`` (the tubing full of the well's fluid
to the surface); the intake pressure ``Pi = Pd - Fo / Ap``; the fluid level
above the pump ``(Pi - P_casing) / gradient`` (an annulus column of the same
fluid gradient, without the gas of a gaseous column).  The valves' flow
pressure drops count in the fluid load: the intake pressure reads low by them.  **Displacement**:
``0.1166 D^2 S N`` bbl/d (``D`` plunger in, ``S`` stroke in, ``N`` SPM).
**PRHP**: the surface card's area (shoelace over its samples) times SPM.

Examples
--------
>>> import numpy as np   # a pound at mid-downstroke:
>>> c = fillage_construction(np.r_[np.linspace(0, 1, 20), np.linspace(1, 0, 20)],
...                          np.r_[np.ones(20), np.ones(10), np.zeros(10)])
>>> round(c.fillage, 2)
0.5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError
from ve_circuits.numerics.stats import median
from ve_circuits.units import BBL_PER_DAY, FT, HP, IN, KLBF, LBF, PSI, WATER_DENSITY, G

__all__ = [
    "CardAnalysis",
    "FillageConstruction",
    "analyze_card",
    "displacement_bbl_d",
    "fillage_construction",
    "loop_area",
    "plot_card_analysis",
    "prhp_hp",
]

FloatArray = NDArray[np.float64]
#: A card whose fluid load is below this fraction of the buoyant rod weight has no fillage.
NO_FLUID_LOAD = 0.02
#: The downstroke must stay below the mid-load for this fraction of the samples.
STAY_FRACTION = 0.02
#: Absolute vacuum, gauge [Pa]: an intake below it (less 5 % of Pd for valve drops) is
#: impossible.
VACUUM = -14.696 * PSI


@dataclass(frozen=True)
class FillageConstruction:
    """The corner construction on one pump card (SI; see the module docstring).

    Attributes
    ----------
    lower, upper, mid : the load plateaus and the mid-load [N].
    x_bottom, x_top : the extreme plunger positions [m].
    x_load_off : the downstroke's load-off point [m] (``x_bottom`` if it never falls).
    x_pick_up : the upstroke's pick-up point [m].
    top_index, bottom_index : the samples of the top and bottom of the stroke.
    defined : False when the card has no fluid load to construct on.
    """

    lower: float
    upper: float
    mid: float
    x_bottom: float
    x_top: float
    x_load_off: float
    x_pick_up: float
    top_index: int
    bottom_index: int
    defined: bool = True

    @property
    def gross_stroke(self) -> float:
        """``Sg`` [m]."""
        return self.x_top - self.x_bottom

    @property
    def effective_stroke(self) -> float:
        """``Se``: load-off point to the bottom of the stroke [m] (NaN if not defined)."""
        return self.x_load_off - self.x_bottom if self.defined else math.nan

    @property
    def fillage(self) -> float:
        """``Se / Sg`` (NaN if not defined)."""
        return self.effective_stroke / self.gross_stroke if self.gross_stroke > 0 else math.nan

    @property
    def load_transfer(self) -> float:
        """Upstroke travel from the bottom to the pick-up point [m]."""
        return self.x_pick_up - self.x_bottom


def _crossing(x: FloatArray, f: FloatArray, order: NDArray[np.int64], level: float,
              below: bool) -> float | None:
    """Position where ``f`` along ``order`` first passes ``level`` and stays past it."""
    side = (f[order] < level) if below else (f[order] > level)
    stay = max(2, math.ceil(STAY_FRACTION * x.size))
    n = order.size
    for j in range(n):
        if side[j] and side[j:min(n, j + stay)].all():
            if j == 0:
                return float(x[order[0]])
            a, b = order[j - 1], order[j]
            w = (level - f[a]) / (f[b] - f[a]) if f[b] != f[a] else 1.0
            return float(x[a] + min(max(w, 0.0), 1.0) * (x[b] - x[a]))
    return None


def _path(start: int, stop: int, n: int) -> NDArray[np.int64]:
    """Sample indices from ``start`` to ``stop`` inclusive, cyclically."""
    return (start + np.arange((stop - start) % n + 1)) % n


def fillage_construction(pump_position: FloatArray, pump_load: FloatArray, *,
                         reference_load: float | None = None) -> FillageConstruction:
    """The load-off corner construction on one stroke of a pump card.

    Parameters
    ----------
    pump_position, pump_load : one stroke, open or closed (a repeated last
        sample is dropped), in time order [m], [N].
    reference_load : the buoyant rod weight [N]: a fluid load below 2 % of it
        leaves the fillage undefined (default: always defined).

    Examples
    --------
    A rectangular card (full pump) has fillage 1; one that keeps its load to
    the middle of the downstroke, about 0.5:

    >>> x = np.r_[np.linspace(0, 1, 50), np.linspace(1, 0, 50)]
    >>> round(fillage_construction(x, np.r_[np.ones(50), np.zeros(50)]).fillage, 3)
    1.0
    >>> round(fillage_construction(x, np.r_[np.ones(75), np.zeros(25)]).fillage, 2)
    0.5
    """
    x, f = np.asarray(pump_position, dtype=float), np.asarray(pump_load, dtype=float)
    if x.size > 1 and x[-1] == x[0] and f[-1] == f[0]:
        x, f = x[:-1], f[:-1]
    n = x.size
    mid0 = 0.5 * (f.max() + f.min())
    lower, upper = median(f[f <= mid0]), median(f[f > mid0]) \
        if np.any(f > mid0) else float(mid0)
    mid = 0.5 * (lower + upper)
    top, bottom = int(np.argmax(x)), int(np.argmin(x))
    defined = upper - lower > (NO_FLUID_LOAD * reference_load if reference_load else 0.0)
    off = _crossing(x, f, _path(top, bottom, n), mid, below=True)
    up = _crossing(x, f, _path(bottom, top, n), mid, below=False)
    return FillageConstruction(lower, upper, mid, float(x[bottom]), float(x[top]),
                               float(x[bottom]) if off is None else off,
                               float(x[top]) if up is None else up, top, bottom,
                               bool(defined))


def displacement_bbl_d(plunger_in: float, stroke_in: float, spm: float) -> float:
    """Pump displacement ``0.1166 D^2 S N`` [bbl/d] (``D`` in, ``S`` in, ``N`` SPM).

    The constant is ``pi / 4 x 1440 min/d / 9702 in^3/bbl`` = 0.11657.

    >>> round(displacement_bbl_d(1.75, 100, 8), 1)
    285.6
    """
    return math.pi / 4 * plunger_in**2 * stroke_in * spm * 1440.0 / 9702.0


def loop_area(x: FloatArray, f: FloatArray) -> float:
    """Area of a closed card (shoelace), positive for a clockwise card (work done) [J].

    >>> loop_area(np.array([0, 0, 1, 1.0]), np.array([0, 1, 1, 0.0]))
    1.0
    """
    x, f = np.asarray(x, dtype=float), np.asarray(f, dtype=float)
    return float(-0.5 * np.sum(x * np.roll(f, -1) - np.roll(x, -1) * f))


@dataclass(frozen=True)
class CardAnalysis:
    """The card analysis of one downhole card, SI (``None`` where the well lacks a figure).

    Attributes
    ----------
    construction : the fillage construction on the pump card.
    spm : strokes per minute.
    fillage : pump fillage (0..1, NaN without a fluid load).
    gross_stroke, effective_stroke : plunger strokes [m].
    fluid_load : ``Fo`` [N].
    plunger_diameter, pump_depth, gradient : what was used [m], [m], [Pa/m].
    displacement_gross, displacement_effective : pump displacement [m^3/s].
    volumetric_efficiency : measured production / effective displacement, or None.
    discharge_pressure, intake_pressure : gauge [Pa].
    fluid_level : fluid above the pump [m]; ``fluid_level_depth`` from the surface [m].
    peak_load, min_load : polished-rod loads [N].
    prhp : polished-rod power [W].  pump_power : pump card area x SPM [W].
    assumptions : every default taken, in words.
    problems : results that break physics, in words (a negative verdict if any).
    """

    construction: FillageConstruction
    spm: float
    fluid_load: float
    plunger_diameter: float | None
    pump_depth: float
    gradient: float
    displacement_gross: float | None
    displacement_effective: float | None
    volumetric_efficiency: float | None
    discharge_pressure: float | None
    intake_pressure: float | None
    fluid_level: float | None
    peak_load: float
    min_load: float
    prhp: float
    pump_power: float
    assumptions: tuple[str, ...] = field(default=())
    problems: tuple[str, ...] = field(default=())
    #: A deviated well's pump true vertical depth [m] (the fluid column's height: the
    #: pressures and the fluid level are from it); None: vertical, ``pump_depth``.
    pump_tvd: float | None = None

    @property
    def fillage(self) -> float:
        return self.construction.fillage

    @property
    def gross_stroke(self) -> float:
        return self.construction.gross_stroke

    @property
    def effective_stroke(self) -> float:
        return self.construction.effective_stroke

    @property
    def fluid_level_depth(self) -> float | None:
        """Depth of the fluid level from the surface [m]."""
        if self.fluid_level is None:
            return None
        return (self.pump_depth if self.pump_tvd is None else self.pump_tvd) - self.fluid_level


def _well_figures(well: object, rods: object, tvd: float | None) -> tuple[dict, list[str]]:
    notes: list[str] = []
    depth = getattr(well, "pump_depth", None)
    if depth is None:
        depth = rods.length
        notes.append(f"pump depth {depth / FT:,.0f} ft: the rod string's length (not given)")
    if tvd is not None:
        notes.append(f"the fluid column's height is the pump's TVD {tvd / FT:,.0f} ft (of "
                     f"{depth / FT:,.0f} ft MD): the pressures and the fluid level from it")
    sg = getattr(well, "fluid_sg", None)
    if sg is None:
        sg = rods.fluid_sg
        notes.append(f"fluid specific gravity {sg:.4g}: the rods file's (not given in [fluid])")
    tubing = getattr(well, "tubing_pressure", None)
    if tubing is None:
        tubing = 0.0
        notes.append("tubing-head pressure 0 psi (not given in [pressures])")
    casing = getattr(well, "casing_pressure", None)
    if casing is None:
        casing = 0.0
        notes.append("casing-head pressure 0 psi (not given in [pressures])")
    plunger = getattr(well, "plunger_diameter", None)
    if plunger is None:
        notes.append("no plunger diameter in [pump]: no displacement, pressures or fluid level")
    return {"depth": depth, "vertical": depth if tvd is None else tvd,
            "gradient": sg * WATER_DENSITY * G, "tubing": tubing, "casing": casing,
            "plunger": plunger, "measured": getattr(well, "measured_production", None)}, notes


def _pressures(fo: float, w: dict, problems: list[str]) -> tuple:
    if w["plunger"] is None:
        return None, None, None
    area = math.pi * w["plunger"] ** 2 / 4
    vertical = w["vertical"]  # the fluid column's height: the TVD in a deviated well
    tvd = "" if vertical == w["depth"] else " TVD"
    pd = w["tubing"] + w["gradient"] * vertical
    pi = pd - fo / area
    level = (pi - w["casing"]) / w["gradient"]
    if pi < VACUUM - 0.05 * pd:
        problems.append(
            f"intake pressure {pi / PSI:,.0f} psi is below vacuum (by more than 5 % of the "
            f"discharge pressure for valve drops): the fluid load "
            f"{fo / KLBF:,.2f} klbf exceeds what {vertical / FT:,.0f} ft{tvd} of fluid "
            "over a plunger this size can make (units, pump depth or plunger wrong?)")
    if fo < 0:
        problems.append("negative fluid load: the intake pressure would exceed the discharge")
    if level > vertical * 1.02:
        problems.append(f"fluid level {level / FT:,.0f} ft above the pump is above the "
                        f"surface (pump depth {vertical / FT:,.0f} ft{tvd}): the well would "
                        "flow")
    return pd, pi, level


def _check_floor(c: FillageConstruction, weight: float, problems: list[str]) -> None:
    """A downstroke plateau floating above zero by more than the ``downstroke-plateau``
    rule allows (:func:`~ve_circuits.wells.plausibility.plateau_bound`): the rod weight
    taken off does not fit the card (a plunger moving down with its travelling valve open
    carries about nothing: its weight, less its friction).  Below zero is left to the
    card class: a parted string's card reads so."""
    from ve_circuits.wells.plausibility import plateau_bound

    limit = plateau_bound(weight)
    if c.defined and c.lower > limit:
        problems.append(
            f"the pump card's downstroke plateau sits at {c.lower / LBF:,.0f} lbf, above "
            f"zero by more than {limit / LBF:,.0f} lbf (500 lbf or 15 % of the rod weight "
            "taken off): a plunger moving down with its travelling valve open carries "
            f"about nothing, so the rod weight taken off the card ({weight / LBF:,.0f} lbf) "
            "does not fit it -- check the rods, the fluid's gravity and, in a deviated "
            "well, the survey")


def analyze_card(dh: object, well: object, *, rods: object,
                 tvd: float | None = None) -> CardAnalysis:
    """Fillage, displacement, pump pressures, fluid level and PRHP of one downhole card.

    Parameters
    ----------
    dh : the downhole card (:func:`~ve_circuits.wells.downhole.downhole_card`).
    well : the well (:class:`~ve_circuits.wells.wellfile.WellFile`, or any object
        with its attributes; absent ones are defaults, said in ``assumptions``).
    rods : the rod string the card went through (its buoyant weight and length).
    tvd : a deviated well's pump true vertical depth [m]: the height of the fluid
        columns (the discharge pressure, the fluid level); None: the pump depth.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> x = 0.05 + np.r_[np.linspace(0, 2.5, 50), np.linspace(2.5, 0, 50)]
    >>> f = np.r_[np.full(50, 8000.0), np.zeros(50)]
    >>> dh = SimpleNamespace(pump_position=np.r_[x, x[0]], pump_load=np.r_[f, f[0]],
    ...     surface_position=np.r_[x, x[0]], surface_load=np.r_[f, f[0]] + 3e4, period=7.5,
    ...     buoyant_weight=rods.buoyant_weight)
    >>> well = SimpleNamespace(pump_depth=4000 * FT, plunger_diameter=1.5 * IN, fluid_sg=1.0,
    ...                        tubing_pressure=0.0, casing_pressure=0.0)
    >>> a = analyze_card(dh, well, rods=rods)
    >>> round(a.fillage, 3), round(a.intake_pressure / PSI)
    (1.0, 715)
    """
    if tvd is not None and not (math.isfinite(tvd) and tvd > 0):
        raise AnalysisError(f"the pump's true vertical depth must be positive, got "
                            f"{tvd / FT:,.1f} ft" if math.isfinite(tvd) else
                            f"the pump's true vertical depth must be finite, got {tvd!r}")
    w, notes = _well_figures(well, rods, tvd)
    if tvd is not None and tvd > w["depth"] * (1 + 1e-9):
        raise AnalysisError(f"the pump's true vertical depth {tvd / FT:,.1f} ft is below its "
                            f"measured depth {w['depth'] / FT:,.1f} ft: no hole is deeper "
                            "than it is long")
    notes.append("fluid load read as (Pd - Pi) Ap: the valves' and the pump's flow pressure "
                 "drops count in it, so the intake reads low by them")
    c = fillage_construction(dh.pump_position, dh.pump_load,
                             reference_load=dh.buoyant_weight)
    problems: list[str] = []
    if not c.defined:
        notes.append("no fluid load on the pump card (below 2 % of the buoyant rod weight): "
                     "fillage not defined")
    spm = 60.0 / dh.period
    fo = c.upper - c.lower
    _check_floor(c, dh.buoyant_weight, problems)
    pd, pi, level = _pressures(fo, w, problems)
    if pi is not None and pi < VACUUM + 0.02 * pd and c.defined and c.fillage < 0.95:
        notes.append(f"intake pressure {pi / PSI:,.0f} psi: at vacuum and the pump not "
                     "full -- the chamber's pressure (a void, or gas), not the intake's, is "
                     "on this card")
    gross = eff = vol = None
    if w["plunger"] is not None:
        d_in = w["plunger"] / IN
        gross = displacement_bbl_d(d_in, c.gross_stroke / IN, spm) * BBL_PER_DAY
        eff = gross * c.fillage if c.defined else None
        if w["measured"] is not None and eff:
            vol = w["measured"] / eff
            if vol > 1.1:
                problems.append(f"the measured production is {vol:.0%} of the effective pump "
                                "displacement: more than the pump can deliver")
        elif w["measured"] is None:
            notes.append("no measured production: no volumetric efficiency")
    if c.defined and not -0.01 <= c.fillage <= 1.01:
        problems.append(f"fillage {c.fillage:.1%} outside 0..100 %")
    surface = loop_area(dh.surface_position, dh.surface_load)
    pump = loop_area(dh.pump_position, dh.pump_load)
    if surface <= 0:
        problems.append("the surface card's area is not positive: the polished rod does no "
                        "work (position and load out of step, or the card reversed)")
    return CardAnalysis(c, spm, fo, w["plunger"], w["depth"], w["gradient"], gross, eff, vol,
                        pd, pi, level, float(np.max(dh.surface_load)),
                        float(np.min(dh.surface_load)), surface * spm / 60.0,
                        pump * spm / 60.0, tuple(notes), tuple(problems), tvd)


def prhp_hp(analysis: CardAnalysis) -> float:
    """Polished-rod horsepower [hp] (550 ft lbf/s).

    >>> from types import SimpleNamespace
    >>> round(prhp_hp(SimpleNamespace(prhp=7456.9987)), 4)
    10.0
    """
    return analysis.prhp / HP


def plot_card_analysis(dh: object, construction: FillageConstruction, *, ax=None,
                       title: str | None = None):
    """Surface and pump cards (in, klbf) with the fillage construction drawn; returns the axes.

    Drawn: the two load plateaus and the mid-load on the pump card, the
    load-off point (travelling valve opens) and the pick-up point, and the
    effective plunger stroke as an arrow from the load-off point to the bottom.
    """
    from ve_circuits.units import KLBF

    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.5, 5))
    c = construction
    ax.plot(np.asarray(dh.surface_position) / IN, np.asarray(dh.surface_load) / KLBF,
            color="C0", lw=1.5, label="surface card (polished rod)")
    ax.plot(np.asarray(dh.pump_position) / IN, np.asarray(dh.pump_load) / KLBF, color="C3",
            lw=1.5, label="pump card (finite differences with drag)"
            if getattr(dh, "drag_work", None) is not None else "pump card (Gibbs)")
    x0, x1 = c.x_bottom / IN, c.x_top / IN
    for level, style, name in ((c.upper, "-", "upper plateau"), (c.lower, "-", "lower plateau"),
                               (c.mid, "--", "mid-load")):
        ax.plot([x0, x1], [level / KLBF] * 2, color="0.35", lw=0.9, ls=style)
        ax.annotate(name, (x1, level / KLBF), fontsize=7, color="0.35",
                    xytext=(3, -3 if name == "mid-load" else 2), textcoords="offset points")
    if c.defined:
        y = c.mid / KLBF
        ax.plot([c.x_load_off / IN], [y], "v", color="k", ms=8,
                label=f"load-off point: fillage {c.fillage:.1%}")
        ax.plot([c.x_pick_up / IN], [y], "^", color="0.4", ms=7, label="pick-up point")
        ax.annotate("", xy=(x0, y * 0.8 + 0.2 * c.lower / KLBF),
                    xytext=(c.x_load_off / IN, y * 0.8 + 0.2 * c.lower / KLBF),
                    arrowprops={"arrowstyle": "<->", "color": "k", "lw": 1})
        ax.annotate(f"effective stroke {c.effective_stroke / IN:.1f} in of "
                    f"{c.gross_stroke / IN:.1f} in", ((x0 + c.x_load_off / IN) / 2,
                                                     y * 0.8 + 0.2 * c.lower / KLBF),
                    xytext=(0, 4), textcoords="offset points", ha="center", fontsize=8)
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("position [in] (polished rod; plunger from the bottom of its stroke)")
    ax.set_ylabel("load [klbf] (pump: effective plunger load)")
    ax.set_title(title or "surface and pump cards, fillage construction", fontsize=10)
    ax.grid(True, alpha=0.3)
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.25 * (high - low))
    ax.legend(loc="upper center", ncol=2, fontsize=8)
    return ax
