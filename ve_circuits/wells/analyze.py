"""``analyze``: one surface card and its well, from the downhole card to a verdict.

The pipeline: the surface card and the well (:mod:`ve_circuits.wells.wellfile`)
-> Gibbs' downhole card (:mod:`ve_circuits.wells.downhole`) -> the card
analysis (:mod:`ve_circuits.wells.cardanalysis`), the rod loading per taper
(:mod:`ve_circuits.wells.rodloading`) and the card class
(:mod:`ve_circuits.wells.cardclass`).  The report is assembled from separate
section functions (:data:`REPORT_SECTIONS`), so another analysis (the pumping
unit's torque) adds its own section without touching these.

The damping: given, or the well's ``[rods] damping``, or found from the
well's measured production by Gibbs' hydraulic-work criterion (the net lift
taken as the pump depth, said); without any of these the analysis refuses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ve_circuits.errors import AnalysisError
from ve_circuits.units import BBL_PER_DAY, FT, HP, IN, KSI, LBF, PSI
from ve_circuits.wells.cardanalysis import CardAnalysis, analyze_card
from ve_circuits.wells.cardclass import CardClass, classify_card
from ve_circuits.wells.rodloading import RodLoading, rod_loading

__all__ = [
    "REPORT_SECTIONS",
    "WellAnalysis",
    "analyze_report",
    "analyze_well_card",
    "csv_field",
    "refused_row",
    "summary_header",
    "summary_row",
]


@dataclass(frozen=True)
class WellAnalysis:
    """Everything ``analyze`` finds for one card (SI), and the verdict.

    ``problems``: results that break physics or a rod overloaded (a negative
    verdict: exit 1); ``assumptions``: every default taken, in words.
    """

    source: str
    downhole: object
    analysis: CardAnalysis
    loading: RodLoading
    card_class: CardClass
    damping_note: str
    assumptions: tuple[str, ...]
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


def _given_damping(well: object, damping: object) -> tuple[object, str]:
    """The damping given, else the well file's ``[rods] damping`` (None: neither), and
    where it came from."""
    if damping is None and getattr(well, "rod_damping", None):
        from ve_circuits.wells.line import parse_damping

        return parse_damping(well.rod_damping), "the well file's [rods] damping"
    return damping, "given"


def _damping(card: object, well: object, rods: object, damping: object, harmonics: int):
    from ve_circuits.wells.downhole import downhole_card, hydraulic_work, solve_damping

    damping, where = _given_damping(well, damping)
    if damping is not None:
        return downhole_card(card, rods, damping=damping, harmonics=harmonics), where
    measured = getattr(well, "measured_production", None)
    if measured is None:
        raise AnalysisError("the rods' damping is needed: give --damping MODEL:VALUES (e.g. "
                            "viscous:c=0.3), [rods] damping in the well file, or a measured "
                            "production in [production] for Gibbs' hydraulic-work criterion")
    depth = getattr(well, "pump_depth", None) or rods.length
    sg = getattr(well, "fluid_sg", None) or rods.fluid_sg
    work = hydraulic_work(production_bbl_d=measured / BBL_PER_DAY, pump_depth=depth,
                          fluid_sg=sg, period=card.period)
    dh = solve_damping(card, rods, target_work=work, harmonics=harmonics)
    return dh, ("Gibbs' criterion on the measured production (net lift taken as the pump "
                "depth: fluid level at the pump)")


def _deviated(card: object, well: object, rods: object, damping: object, harmonics: int,
              survey: object, friction: float | None):
    """The downhole card of a deviated well (:func:`~ve_circuits.wells.downhole.deviated_card`),
    where its damping came from, and the pump's TVD."""
    from ve_circuits.wells.downhole import deviated_card
    from ve_circuits.wells.survey import tvd_at

    if friction is None:
        raise AnalysisError("a survey needs the rod-tubing friction coefficient (0..1; 0 for "
                            "none): the deviated-well method's drag")
    damping, where = _given_damping(well, damping)
    if damping is None:
        raise AnalysisError("a deviated well's downhole card (finite differences with drag) "
                            "needs a given viscous damping: give --damping viscous:c=C or "
                            "[rods] damping in the well file (Gibbs' hydraulic-work "
                            "criterion on the measured production is not joined to the drag "
                            "march)")
    depth = getattr(well, "pump_depth", None) or rods.length
    if survey.md[-1] < depth * (1 - 1e-9):  # (the march checks the rods' length)
        raise AnalysisError(f"{survey.source}: the survey ends at {survey.md[-1] / FT:,.0f} ft "
                            f"MD, above the pump at {depth / FT:,.0f} ft: it must reach it")
    dh = deviated_card(card, rods, damping=damping, survey=survey, friction=friction,
                       harmonics=harmonics)
    return dh, where, tvd_at(survey, depth)


def analyze_well_card(card: object, well: object, *, rods: object | None = None,
                      damping: object | None = None, harmonics: int = 30,
                      grades: Sequence[str] | str | None = None,
                      service_factor: float | None = None, survey: object | None = None,
                      friction: float | None = None) -> WellAnalysis:
    """Analyse one surface card of a well.

    Parameters
    ----------
    card : the surface card (:func:`~ve_circuits.wells.cards.read_card`).
    well : the well (:func:`~ve_circuits.wells.wellfile.read_well`).
    rods : the rod string (default: the well's).
    damping : a :class:`~ve_circuits.wells.line.Damping` (default: the well's
        ``[rods] damping``, else Gibbs' criterion on the measured production).
    harmonics : of the downhole card (default 30).
    grades, service_factor : for the Goodman loading (defaults: the well's
        ``[rods] grade``, else grade D; SF 1.0) -- said in the assumptions.
    survey, friction : a deviated well's directional survey
        (:func:`~ve_circuits.wells.survey.read_survey`) and rod-tubing friction
        coefficient: the downhole card by :data:`~ve_circuits.wells.downhole.DEVIATED_METHOD`
        (a given viscous damping), the rod loads at the tapers' tops from the same march,
        and the pressures and fluid level from the pump's true vertical depth.

    Examples
    --------
    >>> from pathlib import Path
    >>> import ve_circuits
    >>> from ve_circuits.wells.cards import read_card
    >>> from ve_circuits.wells.wellfile import read_well
    >>> data = Path(ve_circuits.__file__).parents[1] / "netlists" / "data"
    >>> wa = analyze_well_card(read_card(data / "cards" / "rodstring_20seg.csv"),
    ...                        read_well(data / "wells" / "rodstring_20seg.toml"))
    >>> round(wa.analysis.fillage, 2), round(wa.analysis.intake_pressure / PSI), wa.ok
    (0.97, 10, True)
    """
    rods = rods if rods is not None else getattr(well, "rods", None)
    if rods is None:
        raise AnalysisError("the rod string is needed: [rods] in the well file or --rods")
    unbounded = check_load_range(card, rods)
    tvd = None
    if survey is not None:
        dh, where, tvd = _deviated(card, well, rods, damping, harmonics, survey, friction)
    elif friction is not None:
        raise AnalysisError("a friction coefficient without a survey: the drag needs the "
                            "hole (give the survey, or no friction)")
    else:
        dh, where = _damping(card, well, rods, damping, harmonics)
    analysis = analyze_card(dh, well, rods=rods, tvd=tvd)
    if grades is None:
        grades = getattr(well, "rod_grades", None)
        if grades is not None and len(grades) == 1:
            grades = grades[0]
    loading = rod_loading(dh, rods, grades=grades, service_factor=service_factor)
    cls = classify_card(dh, analysis.construction)
    problems = [*analysis.problems, *loading.problems()]
    notes = [*getattr(card, "assumptions", ()), *getattr(well, "assumptions", ()),
             *analysis.assumptions, *loading.assumptions, *([unbounded] if unbounded else [])]
    return WellAnalysis(getattr(card, "source", "<card>"), dh, analysis, loading, cls,
                        f"{dh.damping.describe()} ({where})", tuple(notes), tuple(problems))


def check_load_range(card: object, rods: object) -> str | None:
    """Refuse a card whose loads no rod could carry (a unit read wrong: N as lbf, kgf as N...):
    above what the top taper can carry, or below minus that.

    A steel top taper is bounded by the strongest grade's tensile strength
    (:data:`~ve_circuits.wells.roddata.GRADES`, whatever its own grade: a refusal is for
    loads no steel rod carries); a fiberglass one, which has no steel grade, by the stress
    that stretches it past any glass fibre's break
    (:data:`~ve_circuits.wells.roddata.GLASS_BREAK_STRAIN` times its modulus).  A top
    taper of another material has no bound here: nothing is refused, and the note
    returned says so (None when the card was checked).

    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> check_load_range(SimpleNamespace(load=[5e4, 8e4], source="c.csv"), rods)
    >>> try:
    ...     check_load_range(SimpleNamespace(load=[5e5, 8e5], source="c.csv"), rods)
    ... except AnalysisError as err:
    ...     print(str(err)[:60])
    c.csv: a polished-rod load of 179,847 lbf: more than the 7/8
    >>> glass = rod_string([("1", 2000, "fiberglass"), ("7/8", 2000)], units="oilfield",
    ...                    fluid_sg=1.0)
    >>> check_load_range(SimpleNamespace(load=[5e5, 8e5], source="c.csv"), glass)
    >>> try:  # 0.06 x 7.2e6 psi x 0.7854 in^2 = 339,292 lbf
    ...     check_load_range(SimpleNamespace(load=[5e5, 2e6], source="c.csv"), glass)
    ... except AnalysisError as err:
    ...     print("1 in fiberglass top rod can carry (339,292 lbf stretches it 6 %" in str(err))
    True
    """
    import numpy as np

    from ve_circuits.wells.roddata import GLASS_BREAK_STRAIN, GRADES

    top = rods.sections[0]
    material = getattr(top, "material", "steel")
    if material == "steel":
        strongest = max(g.tensile_strength for g in GRADES.values())
        limit = strongest * top.area
        carry = (f"can carry in any grade ({limit / LBF:,.0f} lbf at {strongest / KSI:.0f} "
                 "ksi)")
    elif material == "fiberglass":
        limit = GLASS_BREAK_STRAIN * top.modulus * top.area
        carry = (f"can carry ({limit / LBF:,.0f} lbf stretches it {GLASS_BREAK_STRAIN * 100:g} "
                 "%, past any glass fibre's break)")
    else:
        return (f"the card's loads are not bounded by the top taper's strength: it is "
                f"{material}, neither steel nor fiberglass (its strength is the maker's)")
    load = np.asarray(card.load, dtype=float)
    worst = float(np.max(np.abs(load)))
    if not worst <= limit:
        raise AnalysisError(
            f"{getattr(card, 'source', '<card>')}: a polished-rod load of {worst / LBF:,.6g} "
            f"lbf: more than the {top.describe().split(',')[0]} top rod {carry}: is the load "
            "unit right (N read as lbf, kgf as N)? give it with --load-unit")
    return None


# -- the report: one function per section ------------------------------------------


def _opt(value: float | None, unit: float, fmt: str, name: str) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value / unit:{fmt}} {name}"


def section_card(wa: WellAnalysis) -> list[str]:
    dh, a = wa.downhole, wa.analysis
    lines = [
        f"analyze {wa.source}: {a.spm:.4g} SPM, {dh.harmonics} harmonics, damping "
        f"{wa.damping_note}",
        f"  polished rod : peak {a.peak_load / LBF:,.0f} lbf, min {a.min_load / LBF:,.0f} lbf "
        f"({a.peak_load / 1e3:,.2f} / {a.min_load / 1e3:,.2f} kN); PRHP "
        f"{a.prhp / HP:.3g} hp ({a.prhp / 1e3:.3g} kW; surface card area x SPM)",
    ]
    if getattr(dh, "drag_work", None) is not None:
        from ve_circuits.wells.downhole import DEVIATED_METHOD

        drag = dh.drag_work
        lines += [
            f"  deviated     : survey {dh.survey}, mu {dh.friction:g}; pump at "
            f"{a.pump_depth / FT:,.0f} ft MD, {a.pump_tvd / FT:,.0f} ft TVD",
            f"  drag/stroke  : {drag:,.0f} J ({drag / (IN * LBF):,.0f} in*lbf; Coulomb drag on "
            f"the tubing, {drag / dh.surface_work:.1%} of the polished rod's work); energy "
            f"balance closes to {dh.energy_residual:.1e}{dh.balance_caveat}",
            f"  downhole card: {DEVIATED_METHOD}",
        ]
    return lines


def section_pump(wa: WellAnalysis) -> list[str]:
    a = wa.analysis
    c = a.construction
    return [
        f"  pump stroke  : gross {a.gross_stroke / IN:.4g} in, effective "
        f"{_opt(a.effective_stroke, IN, '.4g', 'in')} (load-off point to the bottom); "
        f"load transfer {c.load_transfer / IN:.3g} in",
        f"  fillage      : {_opt(a.fillage, 0.01, '.1f', '%')} (downstroke load-off corner: "
        f"first fall through the mid-load {c.mid / LBF:,.0f} lbf)",
        f"  fluid load   : {a.fluid_load / LBF:,.0f} lbf (upper {c.upper / LBF:,.0f} less lower "
        f"{c.lower / LBF:,.0f} lbf plateau); pump card area x SPM "
        f"{a.pump_power / HP:.3g} hp",
        f"  displacement : gross {_opt(a.displacement_gross, BBL_PER_DAY, ',.1f', 'bbl/d')}, "
        f"effective {_opt(a.displacement_effective, BBL_PER_DAY, ',.1f', 'bbl/d')} "
        "(0.1166 D^2 S SPM)" + (f"; volumetric efficiency {a.volumetric_efficiency:.0%}"
                                if a.volumetric_efficiency is not None else ""),
    ]


def section_pressures(wa: WellAnalysis) -> list[str]:
    a = wa.analysis
    depth = a.fluid_level_depth
    tvd = getattr(a, "pump_tvd", None)
    where = (f"pump at {a.pump_depth / FT:,.0f} ft" if tvd is None else
             f"TVD; pump at {tvd / FT:,.0f} ft TVD, {a.pump_depth / FT:,.0f} ft MD")
    return [
        f"  pressures    : discharge {_opt(a.discharge_pressure, PSI, ',.0f', 'psi')}, intake "
        f"{_opt(a.intake_pressure, PSI, ',.0f', 'psi')} (gauge; Fo = (Pd - Pi) Ap, "
        f"gradient {a.gradient / (PSI / FT):.4g} psi/ft"
        + ("" if tvd is None else " over the TVD") + ")",
        f"  fluid level  : {_opt(a.fluid_level, FT, ',.0f', 'ft')} above the pump"
        + ("" if depth is None else f", {depth / FT:,.0f} ft from the surface ({where})"),
    ]


def section_rods(wa: WellAnalysis) -> list[str]:
    march = getattr(wa.downhole, "taper_loads", None) is not None
    return wa.loading.lines(source="from the finite-difference march with drag" if march
                            else "from the wave solution")


def section_class(wa: WellAnalysis) -> list[str]:
    c = wa.card_class
    ranked = sorted(c.scores.items(), key=lambda kv: -kv[1])[1:3]
    return [
        f"  card class   : {c.words} (confidence {c.confidence:.0%}"
        + ("; low: the shape fits several classes" if c.confidence < 0.5 else "")
        + "); decided by "
        + ", ".join(f"{k} {v:.3g}" for k, v in c.deciding)
        + "; next: " + ", ".join(f"{k} {v:.2f}" for k, v in ranked),
    ]


def section_verdict(wa: WellAnalysis) -> list[str]:
    lines = [f"  assumed      : {note}" for note in wa.assumptions]
    if wa.problems:
        lines += [f"  NOT PLAUSIBLE: {p}" for p in wa.problems]
    else:
        lines.append("  verdict      : plausible; no rod over its Goodman allowable")
    return lines


#: The report's sections, in order (each takes a :class:`WellAnalysis`, returns lines).
REPORT_SECTIONS: tuple[Callable[[WellAnalysis], list[str]], ...] = (
    section_card, section_pump, section_pressures, section_rods, section_class,
    section_verdict)


def analyze_report(wa: WellAnalysis, *,
                   sections: Sequence[Callable[[WellAnalysis], list[str]]] = REPORT_SECTIONS
                   ) -> str:
    """The report of one card: the sections' lines joined (oilfield units, SI beside)."""
    return "\n".join(line for section in sections for line in section(wa))


#: Columns of the one-row-per-card summary, with their units.
SUMMARY = ("card", "class", "confidence", "fillage_pct", "displacement_bbl_d", "intake_psi",
           "discharge_psi", "fluid_level_ft", "peak_lbf", "min_lbf", "prhp_hp",
           "goodman_max_pct", "drag_j", "pump_tvd_ft", "verdict")


def summary_header() -> str:
    return ",".join(SUMMARY)


def summary_row(wa: WellAnalysis) -> str:
    """One CSV row (columns :data:`SUMMARY`; empty where a figure is not defined: the drag
    per stroke and the pump's TVD are a deviated well's)."""
    a = wa.analysis

    def num(value: float | None, unit: float, fmt: str) -> str:
        return "" if value is None or not math.isfinite(value) else f"{value / unit:{fmt}}"

    worst = wa.loading.worst.loading
    verdict = "plausible" if wa.ok else "not plausible: " + "; ".join(wa.problems)
    return ",".join([
        csv_field(wa.source), wa.card_class.name, f"{wa.card_class.confidence:.2f}",
        num(a.fillage, 0.01, ".1f"), num(a.displacement_effective, BBL_PER_DAY, ".1f"),
        num(a.intake_pressure, PSI, ".0f"), num(a.discharge_pressure, PSI, ".0f"),
        num(a.fluid_level, FT, ".0f"), num(a.peak_load, LBF, ".0f"),
        num(a.min_load, LBF, ".0f"), num(a.prhp, HP, ".3g"), num(worst, 0.01, ".0f"),
        num(getattr(wa.downhole, "drag_work", None), 1.0, ".0f"),
        num(getattr(a, "pump_tvd", None), FT, ".0f"), csv_field(verdict)])


def refused_row(source: str, reason: str) -> str:
    """The summary row of a card that could not be analysed: its name, the figures empty,
    the refusal in the verdict column.

    >>> refused_row("a.csv", "refused: no such file").count(",") == len(SUMMARY) - 1
    True
    """
    return csv_field(source) + "," * (len(SUMMARY) - 1) + csv_field(reason)


def csv_field(text: str) -> str:
    """A CSV field: quoted (quotes doubled) if it holds a comma, a quote or a newline.

    >>> print(csv_field("a,b"), csv_field("plain"))
    "a,b" plain
    """
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\n') else text
