"""Design sweep: every (SPM, stroke, plunger) setting through the well's rods and pumping unit.

Each setting is one predicted card (:func:`ve_circuits.pump.predict.predict_card`) with
the rods driven by the unit's linkage (:class:`~ve_circuits.unit.kinematics.LinkageMotion`,
the crank radius set to give the stroke), then its torque at the **optimal**
counterbalance (the design would set it; the unit's counterweight capacity is not
checked) and its power.  Reported per setting:

* **production**: the volume the standing valve lets in per stroke times the SPM
  (the model's own fillage and slippage; gross fluid at pump conditions);
* **rod loading per taper**: the load at each taper's top is the polished-rod load less
  the buoyant weight of the tapers above (quasi-static transfer: their inertia and
  damping not subtracted, which errs on the safe side at the top taper only), as
  the **modified Goodman** loading ``(S_max - S_min) / (S_a - S_min)`` with
  ``S_a = T/4 + 0.5625 S_min`` (service factor 1, API RP 11BR; the one definition,
  :func:`ve_circuits.wells.rodloading.goodman`, that ``analyze`` reports), ``T`` the
  grade's minimum tensile strength (:data:`ve_circuits.wells.roddata.GRADES`);
* **gearbox loading** at the optimal counterbalance, **structure loading** (peak
  polished-rod load over the rating), **energy a day** (motor input at the run time).

A setting is **feasible** when every loading is at most 100 %, its stroke is within
the unit's longest, and the polished-rod load stays positive; the feasible ones are
ranked by production, then by energy per barrel.

Examples
--------
>>> design_grid([6.0, 8.0], [0.0254 * 64], [0.0254 * 1.5])[1].spm
8.0
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.unit.geometry import PumpingUnit, UnitError
from ve_circuits.unit.kinematics import LinkageMotion, unit_stroke
from ve_circuits.units import BBL_PER_DAY, FT, IN, PSI, WATER_DENSITY, G
from ve_circuits.wells.rodloading import goodman

__all__ = [
    "DesignProblem",
    "DesignResult",
    "DesignSetting",
    "design_grid",
    "design_problem",
    "evaluate_setting",
    "plot_design",
    "predicted_torque",
    "rank_designs",
    "run_design",
    "unit_for_stroke",
]

#: Fluid over the pump assumed when the intake pressure is not given [m] (and said).
ASSUMED_SUBMERGENCE = 100 * FT
@dataclass(frozen=True)
class DesignSetting:
    """One setting: SPM, polished-rod stroke [m], plunger diameter [m]."""

    spm: float
    stroke: float
    plunger: float


@dataclass(frozen=True)
class DesignProblem:
    """What every setting shares (SI; picklable for worker processes)."""

    rods: object  # ve_circuits.wells.rodstring.RodString
    unit: PumpingUnit
    max_stroke: float
    fluid_density: float
    head_pressure: float
    intake_pressure: float
    tensile_strength: float
    run_time: float
    segments: int
    steps: int


@dataclass(frozen=True)
class DesignResult:
    """One setting's predicted performance (SI; loadings as fractions)."""

    setting: DesignSetting
    production: float
    pprl: float
    mprl: float
    rod_loading: tuple[float, ...]
    gearbox_loading: float | None
    optimal_counterbalance: float
    structure_loading: float | None
    energy_per_day: float
    polished_rod_power: float
    feasible: bool
    reasons: tuple[str, ...]

    @property
    def energy_per_barrel(self) -> float:
        """J per barrel of production (inf with none)."""
        per_day = self.production / BBL_PER_DAY
        return self.energy_per_day / per_day if per_day > 0 else math.inf


def design_grid(spm: Sequence[float], strokes: Sequence[float], plungers: Sequence[float]
                ) -> list[DesignSetting]:
    """Every combination, SPM fastest-varying last (plunger, stroke, spm order)."""
    return [DesignSetting(float(n), float(s), float(d)) for d in plungers for s in strokes
            for n in spm]


def _longest_stroke(unit: PumpingUnit) -> float:
    found = re.search(r"-(\d{2,3})\s*(?:\(|$)", unit.designation or "")
    if found:
        return int(found.group(1)) * IN
    return unit.stroke if unit.stroke is not None else unit_stroke(unit).stroke


def design_problem(well, unit: PumpingUnit, *, intake_pressure: float | None = None,
                   grade: str = "D", segments: int = 4, steps: int = 300
                   ) -> tuple[DesignProblem, tuple[str, ...]]:
    """The shared inputs from a :class:`~ve_circuits.wells.wellfile.WellFile`, and the
    assumptions made (in words).

    Raises
    ------
    AnalysisError
        The well file lacks what a prediction needs (rods, fluid), or an unknown grade.
    """
    from ve_circuits.wells.roddata import GRADES

    if well.rods is None or well.fluid_sg is None:
        raise AnalysisError(f"{well.source}: design needs [rods] and [fluid]")
    if grade not in GRADES:
        raise AnalysisError(f"rod grade {grade!r}: one of {', '.join(GRADES)}")
    rho = well.fluid_sg * WATER_DENSITY
    notes = [f"rods of grade {grade} throughout (tensile strength "
             f"{GRADES[grade].tensile_strength / PSI / 1e3:.0f} ksi, "
             f"{GRADES[grade].source})",
             "counterbalance set to the optimum for each setting (counterweight capacity "
             "not checked)",
             f"{segments} lumped segments per taper, {steps} time steps per stroke"]
    casing = well.casing_pressure or 0.0
    if intake_pressure is None:
        intake_pressure = casing + rho * G * ASSUMED_SUBMERGENCE
        notes.append(f"pump intake pressure {intake_pressure / PSI:.0f} psi: casing "
                     f"{casing / PSI:.0f} psi + {ASSUMED_SUBMERGENCE / FT:.0f} ft of fluid "
                     "over the pump (assumed; give --intake)")
    run_time = well.run_time if well.run_time is not None else 24.0
    if well.run_time is None:
        notes.append("run time 24 h a day (not in the well file)")
    return DesignProblem(rods=well.rods, unit=unit, max_stroke=_longest_stroke(unit),
                         fluid_density=rho, head_pressure=well.tubing_pressure or 0.0,
                         intake_pressure=intake_pressure,
                         tensile_strength=GRADES[grade].tensile_strength,
                         run_time=run_time, segments=segments, steps=steps), tuple(notes)


#: The shortest crank radius a setting's stroke is searched down to, as a fraction of the
#: unit's (a shorter stroke is not a setting of this unit: refused, said).
SHORTEST_CRANK = 0.2


def _shortest_stroke(unit: PumpingUnit) -> float:
    return unit_stroke(replace(unit, R=SHORTEST_CRANK * unit.R, stroke=None)).stroke


def unit_for_stroke(unit: PumpingUnit, stroke: float) -> PumpingUnit:
    """The unit with the crank radius whose exact stroke is ``stroke`` (Brent on ``R``)."""
    from scipy.optimize import brentq

    def miss(radius: float) -> float:
        return unit_stroke(replace(unit, R=radius, stroke=None)).stroke - stroke

    low, high = SHORTEST_CRANK * unit.R, unit.R
    if miss(low) > 0:
        raise UnitError(f"no crank radius gives a {stroke / IN:.4g} in stroke: the shortest "
                        f"searched is {(miss(low) + stroke) / IN:.4g} in (crank radius "
                        f"{SHORTEST_CRANK:g} x the unit's)", source=unit.source)
    while miss(high) < 0:
        high *= 1.15
        if high > unit.K:
            raise UnitError(f"no crank radius gives a {stroke / IN:.4g} in stroke",
                            source=unit.source)
    radius = brentq(miss, low, high, xtol=1e-12 * unit.R)
    return replace(unit, R=radius, stroke=stroke)


def _well(problem: DesignProblem, setting: DesignSetting, unit: PumpingUnit):
    from ve_circuits.pump.predict import TaperedRods, example_well

    area = math.pi * setting.plunger**2 / 4
    return example_well(
        rods=TaperedRods(problem.rods, segments=problem.segments),
        plunger_diameter=setting.plunger, fluid_density=problem.fluid_density,
        head_pressure=problem.head_pressure, intake_pressure=problem.intake_pressure,
        chamber_volume=1.2 * area * setting.stroke, spm=setting.spm, stroke=setting.stroke,
        motion=LinkageMotion(unit))


def _rod_loading(problem: DesignProblem, load: np.ndarray) -> tuple[float, ...]:
    out, above = [], 0.0
    buoyancy = 1 - problem.fluid_density / problem.rods.sections[0].density
    for sec in problem.rods.sections:
        top = load - above
        s_max, s_min = float(np.max(top)) / sec.area, float(np.min(top)) / sec.area
        out.append(goodman(smax=s_max, smin=s_min, tensile=problem.tensile_strength,
                           service_factor=1.0).loading)
        above += sec.mass * G * buoyancy
    return tuple(out)


def predicted_torque(card, unit: PumpingUnit, *, run_time: float = 24.0,
                     counterbalance: float | None = None):
    """Torque and power of a predicted card (:class:`ve_circuits.pump.predict.PredictedCard`)
    driven by ``unit``'s linkage: ``(TorqueAnalysis, PowerAnalysis)`` from the same run.

    The card starts at the bottom of the stroke (its motion's phase 0), so no alignment.
    """
    from types import SimpleNamespace

    from ve_circuits.unit.power import power_analysis
    from ve_circuits.unit.torque import torque_analysis

    view = SimpleNamespace(t=card.t, position=card.surface_position, load=card.surface_load,
                           period=card.well.period, stroke=float(np.ptp(card.surface_position)),
                           assumptions=())
    torque = torque_analysis(view, unit, timed=True, from_bottom=True,
                             counterbalance=counterbalance)
    work = float(np.sum(0.5 * (card.surface_load[1:] + card.surface_load[:-1])
                        * np.diff(card.surface_position)))
    return torque, power_analysis(torque, card_work=work, run_time=run_time)


def evaluate_setting(problem: DesignProblem, setting: DesignSetting) -> DesignResult:
    """One setting through the rods and the unit (see the module)."""
    from ve_circuits.pump.predict import predict_card

    reasons = []
    if setting.stroke > problem.max_stroke * (1 + 1e-9):
        return _refused(setting, f"stroke beyond the unit's longest "
                                 f"({problem.max_stroke / IN:.0f} in)")
    shortest = _shortest_stroke(problem.unit)
    if setting.stroke < shortest:
        return _refused(setting, f"stroke below the unit's shortest ({shortest / IN:.0f} in at "
                                 f"{SHORTEST_CRANK:g} x its crank radius)")
    unit = unit_for_stroke(problem.unit, setting.stroke)
    card = predict_card(_well(problem, setting, unit), steps=problem.steps)
    inflow = float(np.trapezoid(card.response.y[:, 4], card.t))
    production = inflow * setting.spm / 60.0
    torque, power = predicted_torque(card, unit, run_time=problem.run_time)
    rods = _rod_loading(problem, card.surface_load)
    gearbox, structure = torque.optimal_gearbox_loading, torque.structure_loading
    for name, value in [*((f"taper {k + 1} rods", v) for k, v in enumerate(rods)),
                        ("gearbox", gearbox), ("structure", structure)]:
        if value is not None and value > 1:
            reasons.append(f"{name} at {100 * value:.0f} %")
    if card.surface_load.min() <= 0:
        reasons.append("polished-rod load not positive")
    return DesignResult(setting, production, float(card.surface_load.max()),
                        float(card.surface_load.min()), rods, gearbox, torque.optimal,
                        structure, power.energy_per_day, power.polished_rod,
                        not reasons, tuple(reasons))


def _refused(setting: DesignSetting, why: str) -> DesignResult:
    nan = math.nan
    return DesignResult(setting, nan, nan, nan, (), None, nan, None, nan, nan, False, (why,))


def run_design(problem: DesignProblem, settings: Sequence[DesignSetting], *, jobs: int = 1,
               scheduler: str | None = None,
               progress: Callable[[int, int], None] | None = None) -> list[DesignResult]:
    """Evaluate every setting: in this process (``jobs=1``), on local cores, or on Dask.

    ``progress(done, total)`` is called as settings finish (for a progress bar).
    Results come back in the settings' order.
    """
    import concurrent.futures

    total = len(settings)
    tick = progress or (lambda done, n: None)
    if scheduler is not None:
        return _run_dask(problem, settings, scheduler, tick)
    if jobs <= 1:
        out = []
        for k, s in enumerate(settings):
            out.append(evaluate_setting(problem, s))
            tick(k + 1, total)
        return out
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(evaluate_setting, problem, s) for s in settings]
        for k, _ in enumerate(concurrent.futures.as_completed(futures)):
            tick(k + 1, total)
        return [f.result() for f in futures]


def _run_dask(problem: DesignProblem, settings: Sequence[DesignSetting], address: str,
              tick: Callable[[int, int], None]) -> list[DesignResult]:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise AnalysisError("--scheduler needs Dask: pip install 've-circuits[dask]'") from None
    try:
        client = Client(address, timeout="3s")
    except (OSError, TimeoutError, ValueError) as err:
        raise AnalysisError(f"--scheduler {address}: cannot reach the Dask scheduler "
                            f"({err})") from None
    try:
        futures = client.map(evaluate_setting, [problem] * len(settings), list(settings),
                             pure=False)
        for k, _ in enumerate(as_completed(futures)):
            tick(k + 1, len(settings))
        return client.gather(futures)
    finally:
        client.close()


def rank_designs(results: Sequence[DesignResult]) -> list[DesignResult]:
    """The feasible results, most production first, then least energy per barrel."""
    return sorted((r for r in results if r.feasible),
                  key=lambda r: (-r.production, r.energy_per_barrel))


def plot_design(results: Sequence[DesignResult], *, ax=None):
    """Production [bbl/d] over SPM per plunger and stroke: filled markers feasible.

    Returns the axes.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.5, 4.8))
    markers = "osD^vP*X"
    plungers = sorted({r.setting.plunger for r in results})
    strokes = sorted({r.setting.stroke for r in results})
    colors = [f"C{k}" for k in range(10)]
    for i, d in enumerate(plungers):
        for j, s in enumerate(strokes):
            rows = [r for r in results if r.setting.plunger == d and r.setting.stroke == s
                    and math.isfinite(r.production)]
            if not rows:
                continue
            x = np.array([r.setting.spm for r in rows])
            y = np.array([r.production / BBL_PER_DAY for r in rows])
            ok = np.array([r.feasible for r in rows])
            style = {"marker": markers[i % len(markers)], "color": colors[j % 10]}
            ax.plot(x, y, lw=0.8, alpha=0.5, color=style["color"])
            ax.scatter(x[ok], y[ok], label=f'{d / IN:g} in pump, {s / IN:g} in stroke',
                       **style)
            ax.scatter(x[~ok], y[~ok], facecolors="none", edgecolors=style["color"],
                       marker=style["marker"])
    skipped = sorted({r.setting.stroke / IN for r in results if not math.isfinite(r.production)})
    if skipped:
        ax.text(0.99, 0.01, "not run (beyond the unit's longest stroke): "
                + ", ".join(f"{s:g}" for s in skipped) + " in", transform=ax.transAxes,
                ha="right", va="bottom", fontsize=7)
    ax.set_xlabel("pumping speed [SPM]")
    ax.set_ylabel("predicted production [bbl/d]")
    ax.set_title("design sweep: filled = within rod (Goodman), gearbox and structure "
                 "ratings; hollow = not", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return ax
