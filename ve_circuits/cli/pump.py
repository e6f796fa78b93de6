"""The pump subcommands of ``ve-circuits``: ``leakage`` (and ``predict``).

Quantities are given with their units (``1.75in``, ``2500psi``, ``1cP``,
``6.4`` for SPM); bad input exits 2 with ``ve-circuits: error: ...``.
"""

from __future__ import annotations

import argparse
import math

from ve_circuits.cli.common import (
    EXIT_FAIL,
    EXIT_OK,
    GRADE,
    LEAKAGE,
    PUMP_SIZE,
    SERVICE_FACTOR,
    TV_LEAK,
    WELL_INPUTS,
    UsageError,
    add_survey_options,
    add_time_limit,
    library_check,
    positive_number,
    survey_from,
    whole_number,
)

__all__ = ["cmd_leakage", "cmd_predict", "register"]


def _quantity(dimension: str):
    def parse(text: str) -> float:
        from ve_circuits.units import parse_quantity  # scipy.constants: not for --help

        try:
            return parse_quantity(text, dimension)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    parse.__name__ = dimension  # argparse names the type in its message
    return parse


def _rod_diameter(text: str) -> float:
    """argparse type: ``--rod``, a length within
    :data:`ve_circuits.wells.rodstring.ROD_DIAMETER_RANGE`."""
    from ve_circuits.units import IN
    from ve_circuits.wells.rodstring import ROD_DIAMETER_RANGE

    value = _quantity("length")(text)
    low, high = ROD_DIAMETER_RANGE
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"diameter {value / IN:.4g} in is not a sucker "
                                         f"rod's: expected {low / IN:g} to {high / IN:g} in "
                                         f"(got {text!r})")
    return value


def _gas_fraction(text: str) -> float:
    """argparse type: ``--gas``, checked by :func:`ve_circuits.pump.predict.check_gas_fraction`."""
    from ve_circuits.errors import AnalysisError
    from ve_circuits.pump.predict import check_gas_fraction

    try:
        value = float(text)
        check_gas_fraction(value)
    except ValueError as err:  # AnalysisError is a ValueError too
        why = str(err) if isinstance(err, AnalysisError) else \
            "expected a free-gas fraction in [0, 1)"
        raise argparse.ArgumentTypeError(f"{why} (got {text!r})") from None
    return value


def _both(si: float, dimension: str, unit: str, digits: int = 3) -> str:
    from ve_circuits.units import to_unit

    return f"{to_unit(si, dimension, unit):.{digits}g} {unit} ({si:.3g} m^3/s)"


def _stroke_line(s, label: str) -> str:
    from ve_circuits.units import BBL

    return (f"    {label}: Poiseuille down the gap {s.poiseuille / BBL:.4g} bbl, Couette carried "
            f"up {s.couette / BBL:.4g} bbl, net {s.net / BBL:.4g} bbl per stroke = "
            f"{_both(s.net_rate, 'flow', 'bbl/d')} averaged over the cycle")


def _against(r) -> str:
    from ve_circuits.units import BBL_PER_DAY

    low, high = min(r.correlations.values()), max(r.correlations.values())
    span = (f"{low / BBL_PER_DAY:.3g} to {high / BBL_PER_DAY:.3g} bbl/d" if high > low
            else f"{low / BBL_PER_DAY:.3g} bbl/d")
    what = "spread" if len(r.correlations) > 1 else "value"
    if low <= r.headline <= high:
        text = f"  headline inside the correlations' {what} ({span})"
    else:
        side, ref = ("above", high) if r.headline > high else ("below", low)
        text = (f"  headline {abs(r.headline / ref - 1):.0%} {side} the correlations' {what} "
                f"({span}): they scale as C^1.52 / mu^0.52 (or mu^1), laminar flow as C^3 / mu")
    if not r.regime.startswith("laminar"):
        text += "; and the laminar formula does not hold here"
    if r.stroke is None:
        text += ("\n  (plunger at rest: give --spm and --stroke to compare at the plunger's speed, "
                 "as the correlations were fitted)")
    return text


def cmd_leakage(args: argparse.Namespace) -> int:
    """Print plunger leakage in bbl/d and m^3/s with the empirical correlations."""
    from ve_circuits.pump.leakage import leakage
    from ve_circuits.units import CP, IN, PSI

    try:
        r = leakage(diameter=args.plunger, clearance=args.clearance, length=args.length,
                    dp=args.dp, viscosity=args.viscosity, density=args.density,
                    spm=args.spm, stroke=args.stroke)
    except ValueError as err:
        raise UsageError(str(err)) from None
    g = r.gap
    print(f"leakage past a {g.diameter / IN:.4g} in plunger, {2 * g.gap / IN:.4g} in diametral "
          f"clearance (radial gap {g.gap / IN:.4g} in), {g.length / IN:.4g} in long, "
          f"dp {r.dp / PSI:.5g} psi, viscosity {g.viscosity / CP:.4g} cP")
    print(f"  headline: {_both(r.headline, 'flow', 'bbl/d')} while the pressure acts -- {r.basis}")
    print("    (a plunger in a parallel barrel has no centring force: it lies against the wall)")
    print(f"  range at rest, Poiseuille: concentric {_both(r.rate, 'flow', 'bbl/d')} to touching "
          f"(x2.5) {_both(r.rate_eccentric, 'flow', 'bbl/d')}")
    print(f"  regime: {r.regime} at the widest point of the touching gap (concentric Re "
          f"{r.reynolds:.3g}; hydraulic diameter 2 h, density {args.density:g} kg/m^3)")
    if r.stroke is not None and r.stroke_touching is not None:
        print(f"  over one stroke ({args.spm:g} SPM, {r.stroke.stroke / IN:.4g} in, harmonic "
              "motion; dp on the upstroke only):")
        print(_stroke_line(r.stroke_touching, "touching"))
        print(_stroke_line(r.stroke, "concentric"))
    print("  empirical correlations (field-unit fits; see docs/pump.md for sources and ranges):")
    for name, rate in r.correlations.items():
        print(f"    {name}: {_both(rate, 'flow', 'bbl/d')}")
    print(_against(r))
    if not r.regime.startswith("laminar"):  # the rates above are the laminar formula's
        print(f"  NOT A RESULT: the gap's flow is not laminar ({r.regime}): the Poiseuille "
              "rates above do not hold for it (the correlations were fitted to laminar "
              "test-stand leakage too)")
        return EXIT_FAIL
    return EXIT_OK


def _motion_name(well) -> str:
    return well.motion if isinstance(well.motion, str) else "pumping-unit"


def _well_from(args: argparse.Namespace):
    from ve_circuits.pump.predict import bar_rods, example_well, resized_well

    well = example_well()
    if args.rods is not None:
        changes = _tapered_from(args)
    else:  # the example's bare bar, resized
        rods = well.rods
        changes = {"rods": bar_rods(
            length=rods.length if args.depth is None else args.depth,
            diameter=rods.diameter if args.rod is None else args.rod,
            segments=rods.segments if args.segments is None else args.segments)}
    for option, field in (("plunger", "plunger_diameter"), ("clearance", "clearance"),
                          ("spm", "spm"), ("stroke", "stroke"), ("intake", "intake_pressure"),
                          ("gas", "gas_fraction"), ("gas_n", "gas_exponent"),
                          ("tv_leak", "tv_leak_resistance"),
                          ("viscosity", "viscosity"), ("motion", "motion")):
        value = getattr(args, option)
        if value is not None:
            changes[field] = value
    if getattr(args, "unit", None) is not None:
        from ve_circuits.cli.unit import predict_unit

        if not args.unit.strip():
            raise UsageError("--unit: expected a well file (WELL.toml with a [unit] table), "
                             "got ''")
        if args.motion is not None:
            raise UsageError("--unit gives the motion: drop --motion")
        _, linkage = predict_unit(args.unit, args.stroke)
        changes.update(linkage)  # the linkage's stroke (resized_well sizes the chamber)
    out = resized_well(well, **changes)  # a new stroke or plunger resizes the chamber
    if getattr(args, "gas_n", None) is not None and not out.gas_fraction > 0:
        raise UsageError(f"--gas-n {args.gas_n:g}: the exponent of the free gas, and this "
                         "well has none; give --gas (its fraction of the chamber at intake)")
    return out


def _tapered_from(args: argparse.Namespace) -> dict:
    """The rods (and the fluid) of a ``--rods`` file, for :func:`_well_from`."""
    from ve_circuits.pump.predict import TaperedRods
    from ve_circuits.wells.rodstring import WATER, read_rods

    if args.depth is not None or args.rod is not None:
        raise UsageError("--rods gives the string: drop --depth and --rod")
    string = read_rods(args.rods, bare_steel=args.bare_steel)
    if not string.fluid_sg > 0:
        raise UsageError(f"{args.rods}: fluid_sg must be > 0 for a predicted card (the "
                         f"fluid column loads the plunger), got {string.fluid_sg:g}")
    n = len(string.sections)
    segments = args.segments if args.segments is not None else max(1, math.ceil(20 / n))
    return {"rods": TaperedRods(string, segments=segments),
            "fluid_density": string.fluid_sg * WATER}


def _short_rods(rods) -> str:
    """The rods in a figure title's width."""
    from ve_circuits.units import FT, IN

    sections = rods.string.sections
    if len(sections) == 1:
        return f"{rods.length / FT:.0f} ft of {rods.diameter / IN:.4g} in rods"
    tapers = ", ".join(f"{sec.diameter / IN:.4g} in x {sec.length / FT:.0f} ft"
                       for sec in sections)
    return f"{rods.length / FT:.0f} ft of rods ({tapers})"


def _describe_rods(rods) -> str:
    from ve_circuits.units import FT, IN, LBF

    sections = rods.string.sections
    weights = ", ".join(f"{sec.weight_per_length / (LBF / FT):.4g} lb/ft"
                        + ("" if sec.weight_source.startswith("API") else
                           f" ({sec.weight_source})") for sec in sections)
    api = any(sec.weight_source.startswith("API") for sec in sections)
    weights = f" weighing {weights}" + (" (API, with couplings)" if api else "")
    if len(sections) == 1:
        return (f"{rods.length / FT:.0f} ft of {rods.diameter / IN:.4g} in rods "
                f"({rods.segments} segments){weights}")
    tapers = "; ".join(sec.describe() for sec in sections)
    return (f"{rods.length / FT:.0f} ft of rods ({tapers}; {rods.segments} segments "
            f"per taper){weights}")


def _print_hand(well, card, h) -> None:
    """The loads and the plunger stroke beside the hand estimates ``h``."""
    from ve_circuits.units import IN, LBF

    harmonic = "" if well.motion == "harmonic" else " for harmonic motion"

    def lbf(value: float) -> str:
        return "none (see the notes below)" if math.isnan(value) else f"{value / LBF:.0f} lbf"

    print(f"  peak polished-rod load {card.surface_load.max() / LBF:.0f} lbf "
          f"(hand: Mills rigid rods{harmonic} {h.pprl / LBF:.0f} lbf, "
          f"with the rod-wave term {lbf(h.wave_pprl)})")
    print(f"  min polished-rod load  {card.surface_load.min() / LBF:.0f} lbf "
          f"(hand: Mills rigid rods{harmonic} {h.mprl / LBF:.0f} lbf, "
          f"with the rod-wave term {lbf(h.wave_mprl)})")
    print(f"  plunger stroke {card.pump_position.max() / IN:.1f} in (hand: stroke - rod stretch "
          f"{h.rod_stretch / IN:.2f} in + overtravel {h.overtravel / IN:.2f} in = "
          + (f"{h.plunger_stroke / IN:.1f} in" if h.plunger_stroke > 0 else
             "none: the stretch exceeds stroke plus overtravel")
          + f"), max pump load {card.pump_load.max() / LBF:.0f} lbf")


def _print_deviated_hand(well, card, dh) -> None:
    """The loads beside Mills' rigid-rod estimate along the hole with the drag ``dh``
    (:func:`ve_circuits.pump.deviated.deviated_hand_estimate`)."""
    from ve_circuits.units import IN, LBF

    harmonic = "" if well.motion == "harmonic" else ", for harmonic motion"
    print(f"  peak polished-rod load {card.surface_load.max() / LBF:.0f} lbf (hand, deviated: "
          f"Mills rigid rods{harmonic} {dh.pprl / LBF:.0f} lbf = buoyant weight along the hole "
          f"{dh.rod_weight / LBF:.0f} + fluid load at the pump's TVD {dh.fluid_load / LBF:.0f}"
          f" + inertia {dh.inertia / LBF:.0f} + drag mu*N {dh.drag / LBF:.0f} lbf)")
    print(f"  min polished-rod load  {card.surface_load.min() / LBF:.0f} lbf (hand, deviated: "
          f"Mills rigid rods {dh.mprl / LBF:.0f} lbf = {dh.rod_weight / LBF:.0f} - "
          f"{dh.inertia / LBF:.0f} - {dh.drag / LBF:.0f} lbf)")
    print(f"  plunger stroke {card.pump_position.max() / IN:.1f} in, max pump load "
          f"{card.pump_load.max() / LBF:.0f} lbf (the rod-wave load term, the plunger "
          "stroke's stretch and overtravel and API RP 11L are vertical-well forms without "
          "drag: not given here)")


def _print_grid(well, steps: int) -> None:
    """The grid the polished-rod motion is sampled on, beside the rods' fastest mode."""
    from ve_circuits.pump.predict import fastest_rod_period, rod_ladder

    step = well.period / steps
    fastest = fastest_rod_period(rod_ladder(well.rods, damping=0.0))
    print(f"  grid: {steps} steps per stroke ({step * 1e3:.3g} ms each), the polished-rod "
          f"motion linear between them; the rods' fastest mode has a period of "
          f"{fastest * 1e3:.3g} ms ({fastest / step:.2g} steps)"
          + ("" if fastest >= 2 * step else ": the grid does not resolve it (under 2 steps "
             "a period), the sampled motion's velocity steps kick it -- compare the card with "
             "--steps doubled"))


def _print_energy(card) -> None:
    from ve_circuits.pump.predict import HP, card_energy
    from ve_circuits.units import IN, LBF

    energy = card_energy(card)
    print(f"  polished-rod power {energy.surface_power / HP:.2f} hp (surface card area "
          f"{energy.surface_work / (IN * LBF):,.0f} in*lbf per stroke); to the pump "
          f"{energy.pump_power / HP:.2f} hp; lost in the rods' damping "
          f"{energy.rod_dissipation / energy.period / HP:.2f} hp")


def _print_deviated(dev) -> None:
    from ve_circuits.pump.deviated import METHOD_NO_DRAG
    from ve_circuits.units import FT, IN, LBF

    at = int(dev.side_load.argmax())
    print(f"  {dev.method}")
    loads = (f"side load on the {dev.side_load.size} rod nodes {dev.side_load.sum() / LBF:,.0f}"
             f" lbf in all, largest {dev.side_load[at] / LBF:,.0f} lbf at "
             f"{dev.depths[at] / FT:,.0f} ft MD") if dev.side_load[at] > 0 else (
        f"no side load on any of the {dev.side_load.size} rod nodes (a straight vertical hole)")
    print(f"    friction coefficient {dev.friction:g}; pump TVD {dev.tvd / FT:,.0f} ft; {loads}")
    if dev.method == METHOD_NO_DRAG:  # the switching engine ran: no stick/slip events
        print("    no drag (friction 0, or no side load on any node), so no stick/slip "
              "events; the valves as in plain predict")
        return
    print(f"    drag energy per stroke {dev.drag_energy / (IN * LBF):,.0f} in*lbf "
          f"({dev.drag_energy:,.0f} J); {dev.events} stick/slip and valve events in the last "
          "stroke")


def cmd_predict(args: argparse.Namespace) -> int:
    """Predict the surface and pump cards of a well; print loads beside the hand estimates."""
    from ve_circuits.cli.common import output_target
    from ve_circuits.pump.predict import check_predicted, predict_card, well_hand_estimate
    from ve_circuits.units import IN, LBF

    plot_path = output_target(args.plot, force=args.force, plot=True)
    deviated = survey_from(args)
    try:
        well = _graded(_well_from(args), args.grade)
        if deviated is None:
            card = predict_card(well, steps=args.steps)
        else:
            from ve_circuits.pump.deviated import predict_deviated

            dev = predict_deviated(well, deviated[0], friction=deviated[1], steps=args.steps)
            card = dev.card
        tapered = len(well.rods.string.sections) > 1
        # the vertical hand forms are not this well's in a deviated hole: its own above
        h = None if tapered or deviated is not None else well_hand_estimate(well)
    except ValueError as err:
        raise UsageError(str(err)) from None
    print(f"predicted card: {_describe_rods(well.rods)}, {well.plunger_diameter / IN:.4g} in "
          f"pump, {well.spm:g} SPM, {well.stroke / IN:.4g} in {_motion_name(well)} stroke, fluid "
          f"{well.fluid_density:g} kg/m^3")
    print(f"  periodic steady state after {card.periods} strokes, "
          f"{len(card.response.events)} valve/void switches per stroke")
    print(f"  engine: {card.engine}")
    _print_grid(well, args.steps)
    if deviated is not None:
        _print_deviated_hand(well, card, dev.hand)
    elif h is None:
        print(f"  peak polished-rod load {card.surface_load.max() / LBF:.0f} lbf, min "
              f"{card.surface_load.min() / LBF:.0f} lbf, plunger stroke "
              f"{card.pump_position.max() / IN:.1f} in (no hand estimates: they are for a "
              "single-taper string)")
    else:
        _print_hand(well, card, h)
    _print_energy(card)
    if deviated is not None:
        _print_deviated(dev)
    if h is not None:
        print(f"  API RP 11L groups: N/No {h.n_over_no:.3g}, Fo/Skr {h.fo_over_skr:.3g} "
              f"(chart loads not computed, docs/pump.md); {h.notes}")
    loading = _print_rod_loading(card, None if deviated is None else dev.inclination, args)
    verdict = check_predicted(card, deviated=dev if deviated is not None else None)
    print("  plausibility (docs/wells.md):")
    print(verdict.report(indent="    "))
    code = EXIT_OK if verdict.plausible and not loading.problems() else EXIT_FAIL
    if card.surface_load.min() < 0:
        code = EXIT_FAIL
        print(f"  NOT A RESULT: the polished-rod load goes negative (min "
              f"{card.surface_load.min() / LBF:.0f} lbf): the rods would be pushed into "
              "compression and the carrier bar leave the polished-rod clamp, which this linear "
              "rod model does not describe; the loads above are not this well's (slower "
              "pumping, or a shorter stroke)")
    overloaded = False
    if getattr(args, "unit", None) is not None:
        from ve_circuits.cli.unit import predict_unit_text

        text, overloaded = predict_unit_text(card, well.motion.unit)
        print(text, end="")
    if plot_path is not None:
        _plot_predicted(plot_path, well, card, None if deviated is None else
                        (deviated[0].source, dev), force=args.force)
    return EXIT_FAIL if overloaded else code


def _graded(well, grade: str | None):
    """The well with ``--grade`` on each steel section that has no grade of its own (the
    rods file's comes first): the Goodman loading and the tensile-strength rule both read
    it."""
    if grade is None:
        return well
    from dataclasses import replace

    string = well.rods.string
    sections = tuple(replace(sec, grade=grade) if sec.grade is None and sec.material == "steel"
                     else sec for sec in string.sections)
    return replace(well, rods=replace(well.rods, string=replace(string, sections=sections)))


def _print_rod_loading(card, inclination, args: argparse.Namespace):
    """The rod loading at each taper's top (modified Goodman; a fiberglass taper's bottom),
    its assumptions and negative verdicts; returns it."""
    from ve_circuits.pump.taperloads import predicted_rod_loading

    try:
        loading = predicted_rod_loading(card, inclination=inclination,
                                        service_factor=args.service_factor)
    except ValueError as err:  # (a rods file's grade that is not a grade)
        raise UsageError(str(err)) from None
    for line in loading.lines(source="from the rod ladder, within a cell of it"):
        print(line)
    for note in loading.assumptions:
        print(f"    assumed: {note}")
    for problem in loading.problems():
        print(f"    NOT WITHIN THE RODS' LIMITS: {problem}")
    return loading


def _plot_predicted(plot_path, well, card, hole, *, force: bool) -> None:
    """The surface and pump cards to ``plot_path``, titled with the well (and for a
    deviated one, ``hole = (survey file, DeviatedCard)``, the survey, TVD, friction and
    drag)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ve_circuits.cli.common import save_figure
    from ve_circuits.pump.predict import plot_cards
    from ve_circuits.units import IN

    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_cards(card, ax=ax)
    deviated = ""
    if hole is not None:
        from ve_circuits.wells.survey import hole_label

        source, dev = hole
        deviated = "\n" + hole_label(source, dev.tvd, dev.friction, dev.drag_energy)
    ax.set_title(f"Predicted cards: {_short_rods(well.rods)}\n"
                 f"{well.plunger_diameter / IN:.4g} in pump, {well.spm:g} SPM, "
                 f"{well.stroke / IN:.4g} in {_motion_name(well)} stroke{deviated}",
                 fontsize=9)
    # atomic (a unique temporary file, removed on any failure or Ctrl-C), and an
    # unwritable folder is "cannot write", exit 2
    print(f"wrote {save_figure(fig, plot_path, force=force, dpi=110)}")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``leakage`` and ``predict`` subcommands to the ``ve-circuits`` subparsers."""
    p = sub.add_parser("leakage", help="plunger leakage (slippage) in bbl/d and m^3/s")
    p.add_argument("--plunger", required=True,
                   type=library_check(LEAKAGE, _quantity("length"), name="diameter"),
                   metavar="D", help="plunger diameter, e.g. 1.75in (0.1 to 8 in)")
    p.add_argument("--clearance", required=True,
                   type=library_check(LEAKAGE, _quantity("length"), name="clearance"), metavar="C",
                   help="diametral clearance (barrel ID - plunger OD), e.g. 0.003in "
                   "(0.00001 to 0.5 in)")
    p.add_argument("--length", required=True,
                   type=library_check(LEAKAGE, _quantity("length"), name="length"),
                   metavar="L", help="plunger length, e.g. 48in (6 to 240 in)")
    p.add_argument("--dp", required=True, type=_quantity("pressure"), metavar="DP",
                   help="differential pressure across the plunger, e.g. 2500psi")
    p.add_argument("--viscosity", required=True,
                   type=library_check(LEAKAGE, _quantity("viscosity"), name="viscosity"),
                   metavar="MU",
                   help="fluid viscosity, e.g. 1cP (0.001 to 1e7 cP)")
    p.add_argument("--density", type=_quantity("density"), default=1000.0, metavar="RHO",
                   help="fluid density for the Reynolds number (default 1000kg/m3)")
    p.add_argument("--spm", type=positive_number, help="strokes per minute (with --stroke)")
    p.add_argument("--stroke", type=_quantity("length"), help="plunger stroke, e.g. 100in")
    p.set_defaults(run=cmd_leakage)

    p = sub.add_parser("predict", help="predicted surface and pump cards of a sucker-rod well",
                       description="Options not given keep the example well's values "
                       "(docs/pump.md): 4000ft of 0.875in rods in 20 segments, 1.75in pump, "
                       "0.003in clearance, 5cP, 500psi intake, 6.4 SPM, 100in harmonic.")
    p.add_argument("--depth",
                   type=library_check(WELL_INPUTS, _quantity("length"), name="pump_depth"),
                   help="rod length = pump depth, e.g. 4000ft (10 to 49,212 ft)")
    p.add_argument("--rod", type=_rod_diameter, help="rod diameter, e.g. 0.875in or "
                   "7/8in (bare steel bar, as the example well; --rods for API weights with "
                   "couplings)")
    p.add_argument("--rods", metavar="RODS.toml",
                   help="a tapered string from a rods file (as for rodstring and downhole; "
                   "its fluid_sg sets the fluid); instead of --depth and --rod")
    p.add_argument("--bare-steel", action="store_true",
                   help="with --rods: weigh API-size steel rods as bare bar instead of the API "
                   "weights with couplings (the default)")
    p.add_argument("--segments", type=whole_number,
                   help="lumped rod segments (with --rods: per taper, default 20 in all)")
    p.add_argument("--plunger", type=library_check(LEAKAGE, _quantity("length"), name="diameter"),
                   help="plunger diameter, e.g. 1.75in (0.1 to 8 in)")
    p.add_argument("--clearance",
                   type=library_check(LEAKAGE, _quantity("length"), name="clearance"),
                   help="diametral clearance (0.00001 to 0.5 in)")
    p.add_argument("--viscosity",
                   type=library_check(LEAKAGE, _quantity("viscosity"), name="viscosity"),
                   help="e.g. 5cP (0.001 to 1e7 cP)")
    p.add_argument("--spm", type=positive_number, help="strokes per minute")
    p.add_argument("--stroke", type=library_check(PUMP_SIZE, _quantity("length"), name="stroke"),
                   help="polished-rod stroke, e.g. 100in (1 to 1,200 in)")
    p.add_argument("--motion", choices=("harmonic", "crank"))
    p.add_argument("--unit", metavar="WELL.toml", help="drive the rods by the pumping unit of "
                   "this well file's [unit] (its stroke, or --stroke by the crank radius); the "
                   "gearbox torque and power from the same run (docs/unit.md)")
    p.add_argument("--intake", type=_quantity("pressure"), help="pump intake pressure (gauge)")
    p.add_argument("--gas", type=_gas_fraction, help="free-gas volume fraction of the inflow "
                   "at the intake pressure, 0 or 0.001 to under 1: the chamber is then a gas "
                   "chamber p V^n = const with the dead volume (docs/pump.md)")
    p.add_argument("--gas-n", type=float, metavar="N", help="polytropic exponent of the free "
                   "gas, 1 (isothermal, the default) to 1.67 (1.4 adiabatic air)")
    p.add_argument("--tv-leak", metavar="PA_S_PER_M3",
                   type=library_check(TV_LEAK, positive_number, name="tv_leak_resistance"),
                   help="travelling-valve resistance when shut (leaking valve), at least the "
                   "open valve's 2e8")
    p.add_argument("--steps", type=int, default=2000, help="grid steps per stroke (2000)")
    p.add_argument("--grade", type=library_check(GRADE, echo=False), metavar="GRADE",
                   help="rod grade for the modified Goodman loading of every steel taper: C, "
                   "K, D, KD, HS (default: the rods file's, else D, said)")
    p.add_argument("--service-factor",
                   type=library_check(SERVICE_FACTOR, positive_number, echo=False),
                   metavar="SF", help="Goodman service factor, (0, 1.5] (default 1.0, "
                   "non-corrosive, said)")
    add_survey_options(p)
    p.add_argument("--plot", metavar="PNG", help="write the surface and pump cards")
    p.add_argument("--force", action="store_true", help="replace an existing --plot file")
    add_time_limit(p, cmd_predict, what="the prediction", advice="fewer --steps or --segments")
