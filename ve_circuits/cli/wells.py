"""``ve-circuits rodstring``, ``downhole`` and ``fit-rods``: rod strings from rod data.

Output files are written by :mod:`ve_circuits.safeio` (atomically, never replacing a
file unless ``--force``; ``--csv -`` is stdout).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ve_circuits.cli.common import (
    EXIT_OK,
    LEAKAGE,
    WELL_INPUTS,
    UsageError,
    add_card_options,
    add_survey_options,
    add_time_limit,
    distinct_outputs,
    finite_number,
    library_check,
    output_target,
    positive_number,
    save_figure,
    survey_from,
    whole_number,
    write_output,
)
from ve_circuits.cli.folders import add_folder_options
from ve_circuits.errors import AnalysisError
from ve_circuits.units import BBL_PER_DAY, CP, FT, IN, PSI

__all__ = ["register"]


def rods_summary(rods) -> str:
    """The taper in oilfield and SI units: weights, travel time, first frequency, stretch."""
    from ve_circuits.units import LBF as lbf
    from ve_circuits.units import PSI
    from ve_circuits.wells.line import first_natural_frequency

    first = first_natural_frequency(rods.sections, rods.travel_time())
    lines = [f"{rods.source}: {len(rods.sections)} section(s), "
             f"{rods.length / FT:,.6g} ft ({rods.length:,.6g} m), fluid sg {rods.fluid_sg:g}"]
    for i, sec in enumerate(rods.sections, 1):
        lines.append(f"  {i}. {sec.describe()}: E {sec.modulus / PSI / 1e6:.4g}e6 "
                     f"psi, {sec.weight_per_length / (lbf / FT):.4g} lb/ft "
                     f"({sec.weight_source}), wave speed "
                     f"{sec.wave_speed / FT:,.0f} ft/s ({sec.wave_speed:,.0f} m/s)")
    stretch = rods.static_stretch(1000 * lbf)
    lines += [
        f"  weight {rods.weight_in_air / lbf:,.6g} lbf in air, {rods.buoyant_weight / lbf:,.6g}"
        f" lbf buoyant ({rods.weight_in_air:,.6g} N, {rods.buoyant_weight:,.6g} N)",
        f"  wave travel time top to pump {rods.travel_time():.4g} s; first natural frequency "
        f"(top fixed, pump free) {first:.4g} Hz",
        f"  static stretch {stretch / IN:.4g} in per 1000 lbf at the pump "
        f"({stretch * 1000 / (1000 * lbf):.4g} mm/N)",
    ]
    return "\n".join(lines) + "\n"


def cmd_rodstring(args: argparse.Namespace) -> int:
    from ve_circuits.wells.line import parse_damping
    from ve_circuits.wells.rodstring import read_rods, rodstring_netlist

    output_target(args.output, force=args.force)  # refuse before any work or output
    rods = read_rods(args.rods, bare_steel=args.bare_steel)
    damping = parse_damping(args.damping)
    text = rodstring_netlist(rods, segments=args.segments, damping=damping, name=args.name)
    print(rods_summary(rods), end="", file=sys.stderr if args.output in (None, "-")
          else sys.stdout)
    write_output(args.output, text, force=args.force)
    return EXIT_OK


def _read_card(args: argparse.Namespace):
    """The card and its rods (``--rods``, else the card file's taper), the assumptions on
    stderr; refused if the card cannot be these rods' card."""
    from ve_circuits.cli.unit import card_kinematics
    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.downhole import check_card_for_rods

    card = read_card(args.card, position_unit=args.position_unit, load_unit=args.load_unit,
                     spm=args.spm, columns=args.columns,
                     kinematics=card_kinematics(_kinematics_option(args)))
    ignored = [n for n in getattr(card, "notes", ()) if n.startswith("keys not read")]
    for note in (*getattr(card, "assumptions", ()), *ignored):
        print(f"{args.card}: note: {note}", file=sys.stderr)
    meta = card.metadata
    if meta is not None and "spm" in meta.origin and args.spm is None:
        print(f"{args.card}: note: {meta.values['spm']:g} SPM from the card file "
              f"({meta.origin['spm']})", file=sys.stderr)
    rods = _rods(args, meta)
    check_card_for_rods(card, rods)
    return card, rods


def _rods(args: argparse.Namespace, meta):
    """``--rods``, else the taper the card file gives (said on stderr)."""
    from ve_circuits.wells.rodstring import read_rods, rod_string

    if args.rods:
        if meta is not None and meta.rods:
            print(f"{args.card}: note: the card file's rod taper ({meta.origin['rods']}) not "
                  f"used: --rods {args.rods} given", file=sys.stderr)
        return read_rods(args.rods, bare_steel=args.bare_steel)
    if meta is None or not meta.rods:
        raise AnalysisError(f"{args.card}: no rods: give --rods RODS.toml (the card file "
                            "names no rod taper)")
    sg = meta.values.get("fluid_sg")
    rods = rod_string(meta.rods, units=meta.rods_units, fluid_sg=sg if sg else 1.0,
                      source=f"{args.card} ({meta.origin['rods']})",
                      bare_steel=args.bare_steel)
    print(f"{args.card}: note: rods from the card file ({meta.origin['rods']}): "
          + "; ".join(sec.describe() for sec in rods.sections)
          + (f"; fluid sg {sg:g} ({meta.origin['fluid_sg']})" if sg else
             "; fluid sg not given: 1.0 taken"), file=sys.stderr)
    return rods


def _deviated(args: argparse.Namespace, card, rods, deviated):
    """The downhole card of a deviated well (--survey, --friction): finite differences with
    Coulomb drag, a given viscous damping."""
    from ve_circuits.wells.downhole import deviated_card, viscous_from_factor
    from ve_circuits.wells.line import Damping, parse_damping

    if args.production or args.segments or args.downstroke_damping is not None or (
            args.damping and args.damping.strip().lower() == "ej"):
        raise AnalysisError("--survey runs the finite-difference march with drag and a given "
                            "damping (--damping viscous:c=... or --damping-factor); "
                            "--production, --segments, --downstroke-damping and --damping ej "
                            "are not joined to it yet")
    if args.damping_factor:
        damping = Damping("viscous", c=viscous_from_factor(args.damping_factor, rods))
    elif args.damping:
        damping = parse_damping(args.damping)
    else:
        raise AnalysisError("the damping is needed: give --damping viscous:c=C or "
                            "--damping-factor D")
    survey, mu = deviated
    return deviated_card(card, rods, damping=damping, survey=survey, friction=mu,
                         harmonics=args.harmonics)


def _downhole(args: argparse.Namespace, card, rods):
    from ve_circuits.wells.downhole import downhole_card, hydraulic_work, solve_damping
    from ve_circuits.wells.line import parse_damping

    deviated = survey_from(args)
    if deviated is not None:
        return _deviated(args, card, rods, deviated)
    if args.method == "fd" and args.segments:
        raise AnalysisError("--segments is for Gibbs' lumped ladder; --method fd marches the "
                            "wave equation itself (drop one)")
    method = "fd" if args.method == "fd" else "lumped" if args.segments else "exact"
    common = {"harmonics": args.harmonics, "method": method, "segments": args.segments}
    if args.downstroke_damping is not None:
        if method != "fd" or args.production:
            raise AnalysisError("--downstroke-damping is for --method fd with a given "
                                "damping (--damping viscous:c=... or --damping-factor)")
        common["downstroke_c"] = args.downstroke_damping
    if args.damping and args.damping.strip().lower() == "ej":
        if args.damping_factor:
            raise AnalysisError("--damping ej finds the damping itself: drop --damping-factor")
        return _ej(args, card, rods, common)
    given = [o for o, v in (("--damping", args.damping), ("--production", args.production),
                            ("--damping-factor", args.damping_factor)) if v]
    if len(given) > 1:
        raise AnalysisError(f"give one of --damping, --damping-factor or --production (the "
                            f"damping from the hydraulic work), not {' and '.join(given)}")
    if args.damping:
        return downhole_card(card, rods, damping=parse_damping(args.damping), **common)
    if args.damping_factor:
        from ve_circuits.wells.downhole import viscous_from_factor
        from ve_circuits.wells.line import Damping

        c = viscous_from_factor(args.damping_factor, rods)
        return downhole_card(card, rods, damping=Damping("viscous", c=c),
                             criterion=f"from the damping factor D = {args.damping_factor:g}: "
                             "c = pi a D / (2 L)", **common)
    if args.production:
        depth = args.pump_depth * FT if args.pump_depth else rods.length
        sg = args.fluid_sg if args.fluid_sg is not None else rods.fluid_sg
        work = hydraulic_work(production_bbl_d=args.production, pump_depth=depth,
                              fluid_sg=sg, period=card.period)
        return solve_damping(card, rods, target_work=work, **common)
    raise AnalysisError("the damping is needed: give --damping MODEL:VALUES (e.g. "
                        "viscous:c=0.4) or --production BBL/D to find the viscous damping "
                        "by Gibbs' hydraulic-work criterion")


def _ej(args: argparse.Namespace, card, rods, common: dict):
    """``--damping ej``: the Everitt-Jennings iteration (its report lines on stdout after
    the card's); returns the downhole card at the iteration's damping."""
    from ve_circuits.pump.ejdamping import Slippage, ej_damping
    from ve_circuits.units import IN, WATER_DENSITY

    if common.get("downstroke_c") is not None or args.method == "fd":
        raise AnalysisError("--damping ej iterates Gibbs' viscous damping: drop --method fd "
                            "and --downstroke-damping")
    well = _well(args, card)
    missing = [o for o, v in (("--production BBL/D", args.production),
                              ("--plunger IN", well.get("plunger_diameter")),
                              ("--clearance IN", args.clearance),
                              ("--viscosity CP", args.viscosity)) if not v]
    if missing:
        raise AnalysisError("--damping ej (the Everitt-Jennings iteration) needs "
                            + ", ".join(missing) + " (the slippage the leakage model "
                            "takes out of the pump's work)")
    depth = well.get("pump_depth", rods.length)
    sg = args.fluid_sg if args.fluid_sg is not None else rods.fluid_sg
    length = (args.plunger_length if args.plunger_length else 48.0) * IN
    if not args.plunger_length:
        print(f"{args.card}: note: plunger length not given (--plunger-length): 48 in taken",
              file=sys.stderr)
    slip = Slippage(well["plunger_diameter"], args.clearance * IN, length,
                    args.viscosity * 1e-3, sg * WATER_DENSITY,
                    place=args.plunger_place or "touching")
    u = 0.05 if args.production_uncertainty is None else args.production_uncertainty
    result = ej_damping(card, rods, production_bbl_d=args.production, net_lift=depth,
                        fluid_sg=sg, slippage=slip, uncertainty=u,
                        **common)
    args.ej_result = result
    return result.card


def _ej_for_fit(args: argparse.Namespace, card, rods, fits) -> None:
    """fit-rods --production with the pump's gap: the iteration beside criterion and fit."""
    from ve_circuits.pump.ejdamping import ej_agreement

    if not (args.clearance and args.viscosity):
        print("  damping: no Everitt-Jennings iteration (give --clearance and --viscosity, "
              "and --plunger, to take the slippage out)")
        return
    for name in ("downstroke_damping", "damping_factor"):
        setattr(args, name, getattr(args, name, None))
    args.method, args.fluid_sg = "gibbs", getattr(args, "fluid_sg", None)
    try:
        _ej(args, card, rods, {"harmonics": args.harmonics, "method": "exact",
                               "segments": None})
    except AnalysisError as err:  # the fit stands; the iteration's refusal is said
        print(f"  damping: no Everitt-Jennings damping: {err}")
        return
    viscous = next((f for f in fits if f.damping.model == "viscous" and f.plausible), None)
    est = None
    if viscous is not None and viscous.fit.assessment is not None:
        est = next(e for e in viscous.fit.assessment.estimates if e.name == "c")
    interval = None if est is None else (est.value, est.ci_low, est.ci_high)
    print(ej_agreement(args.ej_result, interval, used="the fit"))


def _card_csv(dh) -> str:
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS

    px = POSITION_UNITS[dh.position_unit.lower()]
    pf = LOAD_UNITS[dh.load_unit.lower()]
    pu, lu = dh.position_unit, dh.load_unit
    rows = [f"# downhole card of {dh.source}: {dh.damping.describe()}, {dh.method}, "
            f"{dh.harmonics} harmonics",
            f"# units: time=s, position={pu}, load={lu}; pump load = effective plunger load "
            "(buoyant rod weight taken off); pump position from the bottom of its stroke",
            "t,surface_position,surface_load,pump_position,pump_load"]
    for i in range(dh.t.size):
        rows.append(f"{dh.t[i]:.6f},{dh.surface_position[i] / px:.6g},"
                    f"{dh.surface_load[i] / pf:.6g},{dh.pump_position[i] / px:.6g},"
                    f"{dh.pump_load[i] / pf:.6g}")
    return "\n".join(rows) + "\n"


#: A pump depth (given, or the card file's) farther than this from the rods' length is
#: said: the rods hang from the polished rod to the pump, so the two name one depth
DEPTH_MISMATCH = 0.01


def _well(args: argparse.Namespace, card=None, rods=None) -> dict:
    """The pump and well the plausibility rules need (SI): the command line's, else the
    card file's (said on stderr); with ``rods``, a pump depth the rods do not reach (or
    pass) by more than :data:`DEPTH_MISMATCH` is said too."""
    from ve_circuits.units import IN, PSI, WATER_DENSITY

    out: dict = {}
    if getattr(args, "pump_depth", None):
        out["pump_depth"] = args.pump_depth * FT
    if getattr(args, "fluid_sg", None) is not None:
        out["fluid_density"] = args.fluid_sg * WATER_DENSITY
    if args.plunger:
        out["plunger_diameter"] = args.plunger * IN
    if args.tubing_pressure is not None:
        out["tubing_pressure"] = args.tubing_pressure * PSI
    meta = getattr(card, "metadata", None)
    for name, say in (("pump_depth", lambda v: f"pump depth {v / FT:,.0f} ft"),
                      ("plunger_diameter", lambda v: f"plunger {v / IN:.4g} in"),
                      ("tubing_pressure", lambda v: f"tubing pressure {v / PSI:,.0f} psi")):
        if meta is not None and name in meta.values and name not in out:
            out[name] = meta.values[name]
            print(f"{args.card}: note: {say(out[name])} from the card file "
                  f"({meta.origin[name]})", file=sys.stderr)
    depth = out.get("pump_depth")
    if rods is not None and depth and abs(depth - rods.length) > DEPTH_MISMATCH * rods.length:
        print(f"{args.card}: note: the rods reach {rods.length / FT:,.0f} ft but the pump is "
              f"at {depth / FT:,.0f} ft ({'--pump-depth' if args.pump_depth else 'the card file'}"
              "): the card is solved on the rods, the plausibility's fluid column taken at "
              "the pump depth; the rods hang to the pump, so check that both are this well's",
              file=sys.stderr)
    return out


def _verdict_exit(verdict, *, file=None) -> int:
    """Print the plausibility verdict; exit 1 when it is negative (not a result)."""
    from ve_circuits.cli.common import EXIT_FAIL

    print("plausibility (docs/wells.md):", file=file)
    print(verdict.report(), file=file)
    return EXIT_OK if verdict.plausible else EXIT_FAIL


def _folder_row(task: tuple[str, argparse.Namespace]) -> tuple[str, str, int]:
    """One card of a folder: its summary row and exit status (worker process)."""
    import contextlib
    import io

    from ve_circuits.errors import VeCircuitsError
    from ve_circuits.wells.plausibility import check_downhole

    path, args = task
    args = argparse.Namespace(**{**vars(args), "card": path, "plot": None, "csv": None})
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            card, rods = _read_card(args)
            if args.command == "fit-rods":
                fits = _fits(args, card, rods)
                dh, verdict = fits[0].downhole, fits[0].verdict
                what = fits[0].damping.describe()
            else:
                dh = _downhole(args, card, rods)
                verdict = check_downhole(dh, rods, **_well(args, card, rods))
                what = dh.damping.describe()
        except (VeCircuitsError, OSError) as err:
            return f"{Path(path).name}\trefused: {err}", 2
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS

    px, pf = POSITION_UNITS[dh.position_unit.lower()], LOAD_UNITS[dh.load_unit.lower()]
    d = "" if dh.damping_factor is None else f"{dh.damping_factor:.3g}"
    broken = ", ".join(f.rule for f in verdict.failures)
    row = "\t".join([Path(path).name, f"{60 / dh.period:.4g}",
                     f"{dh.pump_stroke / px:.4g} {dh.position_unit}",
                     f"{dh.fluid_load / pf:,.5g} {dh.load_unit}", what, d,
                     "plausible" if verdict.plausible else f"NOT A RESULT ({broken})"])
    return row, (EXIT_OK if verdict.plausible else 1)


def _folder(args: argparse.Namespace) -> int:
    """``downhole`` or ``fit-rods`` on every card of a folder: one summary row per card,
    on the local cores (``--jobs``) or a Dask cluster (``--scheduler``), a progress bar
    on stderr; the exit status the worst card's."""
    from ve_circuits.cli.folders import run_items
    from ve_circuits.cli.progress import Progress
    from ve_circuits.wells.cards import card_files

    if args.plot or getattr(args, "csv", None):
        raise AnalysisError("--plot and --csv are for one card; give a card, not a folder")
    paths = [str(p) for p in card_files(args.card)]
    if not paths:
        raise AnalysisError(f"{args.card}: no card files (.csv .txt .dat .json .mat)")
    progress = Progress(len(paths), show=None, what=args.command)
    done, where = run_items(_folder_row, [(p, args) for p in paths], jobs=args.jobs,
                            scheduler=args.scheduler, progress=progress)
    print("card\tSPM\tpump stroke\tfluid load\tdamping\tD\tverdict")
    worst = EXIT_OK
    for row, code in done:
        print(row)
        worst = max(worst, code)
    print(f"{args.command}: {len(paths)} cards on {where}", file=sys.stderr)
    return worst


def cmd_downhole(args: argparse.Namespace) -> int:
    from ve_circuits.wells.downhole import downhole_report
    from ve_circuits.wells.plausibility import check_downhole

    ej = bool(args.damping) and args.damping.strip().lower() == "ej"
    _refuse_unused_slippage(args, used=ej, why="no --damping ej")
    if Path(args.card).is_dir():
        return _folder(args)
    if args.scheduler:
        raise AnalysisError("--scheduler runs a folder of cards; give a folder")
    plot = output_target(args.plot, force=args.force, plot=True)
    csv = output_target(args.csv, force=args.force)
    distinct_outputs(csv=csv, plot=plot)
    card, rods = _read_card(args)
    dh = _downhole(args, card, rods)
    # with --csv - the CSV is stdout: the report goes to stderr, out of the data
    report = sys.stderr if args.csv == "-" else sys.stdout
    print(downhole_report(dh), file=report)
    if getattr(args, "ej_result", None) is not None:
        from ve_circuits.pump.ejdamping import ej_report

        print(ej_report(args.ej_result), file=report)
    code = _verdict_exit(check_downhole(dh, rods, **_well(args, card, rods)), file=report)
    if args.csv is not None:  # a file, or stdout for '-'
        write_output(args.csv, _card_csv(dh), force=args.force)
    if plot is not None:
        from ve_circuits.wells.downhole import plot_downhole

        _save_plot(plot, lambda: plot_downhole(dh), force=args.force)
    return code


def _save_plot(target: Path, draw, *, force: bool) -> None:
    """Draw (``draw()`` returns the axes) and write the figure atomically, Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    print(f"wrote {save_figure(draw(), target, force=force)}", file=sys.stderr)


def _fit_options(args: argparse.Namespace) -> dict:
    return {"harmonics": args.harmonics, "method": "lumped" if args.segments else "exact",
            "segments": args.segments, "starts": args.starts}


def _fits(args: argparse.Namespace, card, rods) -> list:
    """The models fitted and ranked (plausible ones first, by AIC)."""
    from ve_circuits.wells.rodfit import compare_damping

    models = ("viscous", "kelvin-voigt", "maxwell", "sls") if args.model == "all" \
        else (args.model,)
    return compare_damping(card, rods, models=models, pump=args.pump, well=_well(args, card),
                           **_fit_options(args))


def cmd_fit_rods(args: argparse.Namespace) -> int:
    from ve_circuits.cli.common import EXIT_FAIL
    from ve_circuits.wells.rodfit import fit_rod_damping, pump_sensitivity, rodfit_report

    _refuse_unused_slippage(args, used=bool(args.production and args.clearance
                                            and args.viscosity),
                            why="the iteration needs --production, --clearance and "
                            "--viscosity")
    if Path(args.card).is_dir():
        return _folder(args)
    if args.scheduler:
        raise AnalysisError("--scheduler runs a folder of cards; give a folder")
    plot = output_target(args.plot, force=args.force, plot=True)  # refuse before any work
    card, rods = _read_card(args)
    fits = _fits(args, card, rods)
    options = _fit_options(args)
    print(rodfit_report(fits))
    other = "linear" if args.pump == "quadratic" else "quadratic"
    alt = fit_rod_damping(card, rods, model=fits[0].damping.model, pump=other, **options)
    print(pump_sensitivity(fits[0], alt))
    if args.production:
        from ve_circuits.wells.downhole import hydraulic_work, solve_damping
        from ve_circuits.wells.rodfit import damping_agreement

        depth = args.pump_depth * FT if args.pump_depth else rods.length
        work = hydraulic_work(production_bbl_d=args.production, pump_depth=depth,
                              fluid_sg=rods.fluid_sg, period=card.period)
        print(damping_agreement(fits, solve_damping(card, rods, target_work=work,
                                                    harmonics=args.harmonics)))
        _ej_for_fit(args, card, rods, fits)
    if plot is not None:
        from ve_circuits.wells.rodfit import plot_rodfit

        _save_plot(plot, lambda: plot_rodfit(fits[0]), force=args.force)
    best = fits[0].fit.assessment
    if not fits[0].plausible:
        return EXIT_FAIL  # no plausible model: said in the report
    return EXIT_OK if best is not None and best.identifiable else EXIT_FAIL


def _kinematics_option(args: argparse.Namespace) -> str | None:
    unit = getattr(args, "unit", None)
    if unit is not None and not unit.strip():
        raise UsageError("--unit: expected a well file (WELL.toml with a [unit] table), got ''")
    if unit is not None and args.kinematics is not None:
        raise UsageError("give --unit or --kinematics, not both")
    return f"unit:{unit}" if unit is not None else args.kinematics


def _bare_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--bare-steel", action="store_true",
                   help="weigh API-size steel rods as bare bar (490 lb/ft^3, wave speed "
                   "16,982 ft/s) instead of the API weights with couplings (the default; "
                   "docs/wells.md)")


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}") from None
    if not (math.isfinite(value) and 0 <= value < 1):
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}")
    return value


def _well_input(name: str, size: float, first=positive_number):
    """A pump depth, fluid gravity, tubing pressure, production or plunger diameter in
    field units (``size`` in SI), bounded by
    :func:`ve_circuits.wells.wellinputs.check_well_inputs`.

    >>> _well_input("fluid_sg", 1.0)("0.9")
    0.9
    """
    return library_check(WELL_INPUTS, first, name=name, size=size)


def _gap_input(name: str, size: float):
    """A clearance, plunger length or viscosity for the slippage, bounded by
    :func:`ve_circuits.pump.leakage.check_leakage_inputs`."""
    return library_check(LEAKAGE, positive_number, name=name, size=size)


#: The options only the Everitt-Jennings iteration reads (its slippage).
SLIPPAGE_OPTIONS = ("clearance", "plunger_length", "viscosity", "plunger_place",
                    "production_uncertainty")


def _refuse_unused_slippage(args: argparse.Namespace, *, used: bool, why: str) -> None:
    """Refuse the slippage options when the Everitt-Jennings iteration does not run: they
    would change nothing of the result (an option taken silently)."""
    given = [f"--{o.replace('_', '-')}" for o in SLIPPAGE_OPTIONS
             if getattr(args, o, None) is not None]
    if given and not used:
        raise UsageError(f"{', '.join(given)}: not used here ({why}): the slippage options "
                         "are for the Everitt-Jennings iteration (downhole --damping ej; "
                         "fit-rods --production with --clearance and --viscosity); drop them")


def _slippage_options(p: argparse.ArgumentParser) -> None:
    """The pump's gap for the Everitt-Jennings iteration (docs/wells.md)."""
    p.add_argument("--clearance", type=_gap_input("clearance", IN), metavar="IN",
                   help="the pump's diametral clearance [in] (the Everitt-Jennings "
                   "iteration: downhole --damping ej, fit-rods --production)")
    p.add_argument("--plunger-length", type=_gap_input("length", IN), metavar="IN",
                   help="plunger length [in] for the slippage (6 to 240; default 48, said)")
    p.add_argument("--viscosity", type=_gap_input("viscosity", CP), metavar="CP",
                   help="fluid viscosity at the pump [cP] for the slippage")
    p.add_argument("--plunger-place", choices=("touching", "concentric"),
                   help="the plunger against the barrel wall (the expected state; default) "
                   "or concentric (the least slippage)")
    p.add_argument("--production-uncertainty", type=_fraction, metavar="U",
                   help="relative uncertainty of --production (default 0.05): the energy "
                   "dampings' intervals, to say whether criterion, iteration and fit agree")


def _pump_options(p: argparse.ArgumentParser) -> None:
    """The pump and tubing the plausibility rules bound the result by."""
    p.add_argument("--plunger", type=_well_input("plunger_diameter", IN), metavar="IN",
                   help="plunger diameter [in], 0.1 to 8 (bounds the fluid load; default: the "
                   "largest rod pump, 3.75 in)")
    p.add_argument("--tubing-pressure", type=_well_input("tubing_pressure", PSI, finite_number),
                   metavar="PSI", help="tubing head pressure [psi, gauge], -14.7 to 10,000 "
                   "(bounds the fluid load; default 0, said)")


def _card_options(p: argparse.ArgumentParser) -> None:
    add_card_options(p, spm_help="strokes per minute if the card does not declare them"
                     " (the downhole card depends on the period: an assumed SPM is said on stderr)")
    p.add_argument("--unit", metavar="WELL.toml", help="time a card sampled by position with "
                   "the pumping unit of this well file's [unit] (its linkage, not the "
                   "harmonic guess; same as --kinematics unit:WELL.toml)")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``rodstring``, ``downhole`` and ``fit-rods`` to ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["downhole", "c.csv", "--rods", "r.toml",
    ...                           "--damping", "viscous:0.4"])
    >>> args.harmonics, args.segments
    (30, None)
    """
    p = sub.add_parser("rodstring", help="rod string from rod data (TOML taper) as a netlist "
                       ".subckt with ports top and pump",
                       description="Write the lumped rod string (SEGMENTS mass-spring cells per "
                       "section, with the damping model's dashpots) as a netlist subcircuit; "
                       "print the taper's weights, wave travel time, first natural frequency "
                       "and static stretch.  See docs/wells.md for the rods file.")
    p.add_argument("rods", metavar="RODS", help="rods file (TOML)")
    _bare_option(p)
    p.add_argument("--segments", type=whole_number, required=True, metavar="N",
                   help="lumped segments per section")
    p.add_argument("--damping", required=True, metavar="MODEL:VALUES",
                   help="none | viscous:c=1/s | kelvin-voigt:tau=s | maxwell:tau=s | "
                   "sls:ratio=R,tau=s")
    p.add_argument("--name", default="rodstring", help="subcircuit name (default rodstring)")
    p.add_argument("-o", "--output", metavar="OUT.net", help="write here (default stdout)")
    p.add_argument("--force", action="store_true", help="replace an existing output file")
    p.set_defaults(run=cmd_rodstring)

    p = sub.add_parser("downhole", help="the downhole (pump) card from a surface card "
                       "(Gibbs' method)",
                       description="Push the surface card through the rod string's inverse "
                       "chain matrix, harmonic by harmonic (exact damped wave equation, or the "
                       "lumped ladder with --segments).  The damping is given (--damping) or "
                       "found by Gibbs' criterion: the pump card's area equals the hydraulic "
                       "work of --production at --pump-depth (net lift; fluid level at the "
                       "pump) and --fluid-sg.")
    p.add_argument("card", metavar="CARD", help="surface card file, or a folder of them (one "
                   "summary row per card)")
    add_folder_options(p)
    p.add_argument("--rods", metavar="RODS", help="rods file (TOML; default: the taper a "
                   "field JSON card names)")
    _bare_option(p)
    p.add_argument("--damping", metavar="MODEL:VALUES",
                   help="e.g. viscous:c=0.4 (1/s), kelvin-voigt:tau=0.01 (s); or ej: the "
                   "Everitt-Jennings iteration (with --production, --plunger, --clearance, "
                   "--viscosity: the slippage taken out of the pump's work)")
    p.add_argument("--damping-factor", type=positive_number, metavar="D",
                   help="viscous damping by the field's dimensionless factor D (c = pi a D / "
                   "(2 L); typical 0.05-0.3)")
    p.add_argument("--production", type=_well_input("production", BBL_PER_DAY),
                   metavar="BBL/D",
                   help="find the viscous damping from this production (bbl/d)")
    p.add_argument("--pump-depth", type=_well_input("pump_depth", FT), metavar="FT",
                   help="net lift for the hydraulic work (default: the rod string's length)")
    p.add_argument("--fluid-sg", type=_well_input("fluid_sg", 1.0), metavar="SG",
                   help="fluid specific gravity for the hydraulic work (default: the rods "
                   "file's)")
    p.add_argument("--harmonics", type=whole_number, default=30, metavar="K",
                   help="harmonics of the stroke used (default 30)")
    p.add_argument("--segments", type=whole_number, metavar="N",
                   help="use the lumped ladder of N segments per section (default: the exact "
                   "line)")
    _slippage_options(p)
    p.add_argument("--downstroke-damping", type=positive_number, metavar="C",
                   help="with --method fd: viscous c [1/s] on the downstroke (the given "
                   "damping then holds on the upstroke)")
    p.add_argument("--method", choices=("gibbs", "fd"), default="gibbs",
                   help="gibbs: harmonic by harmonic (default); fd: Everitt-Jennings finite "
                   "differences in depth (viscous damping; a cross-check of Gibbs)")
    add_survey_options(p)
    _card_options(p)
    _pump_options(p)
    p.add_argument("--plot", metavar="OUT.png", help="surface and pump cards together")
    p.add_argument("--csv", metavar="OUT.csv", help="write the surface and pump cards "
                   "(- for stdout; the report then goes to stderr)")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    add_time_limit(p, cmd_downhole, what="the downhole card",
                   advice="fewer --harmonics or --segments")

    _register_fit_rods(sub)


def _register_fit_rods(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fit-rods", help="fit the rod-string damping to a surface card "
                       "(position in, load out, rod data known)",
                       description="Fit the damping model of the known rod string with the "
                       "polished-rod position as the input and the polished-rod load as the "
                       "output (periodic steady state per harmonic), the pump a full-pump "
                       "trapezoid (fluid load and load-transfer times, fitted too).  Values "
                       "with uncertainty and identifiability; with --model all, the models "
                       "ranked by AIC among the plausible ones (a model implying an "
                       "impossible pump card ranks last).  Exit 1 if the best model is not "
                       "identifiable or no model is plausible.")
    p.add_argument("card", metavar="CARD", help="surface card file, or a folder of them (one "
                   "summary row per card)")
    add_folder_options(p)
    p.add_argument("--rods", metavar="RODS", help="rods file (TOML; default: the taper a "
                   "field JSON card names)")
    _bare_option(p)
    p.add_argument("--model", default="all",
                   choices=("viscous", "kelvin-voigt", "maxwell", "sls", "all"),
                   help="damping model to fit (default all: compare by AIC)")
    p.add_argument("--harmonics", type=whole_number, default=30, metavar="K",
                   help="harmonics of the stroke compared (default 30)")
    p.add_argument("--segments", type=whole_number, metavar="N",
                   help="the lumped ladder of N segments per section (default: exact line)")
    p.add_argument("--pump", choices=("quadratic", "linear"), default="quadratic",
                   help="shape of the pump's load transfers: quadratic in time (load "
                   "proportional to plunger travel from its reversal; default) or linear; "
                   "the other shape is fitted too and the difference reported")
    p.add_argument("--starts", type=whole_number, default=1, metavar="N",
                   help="number of starts (default 1)")
    p.add_argument("--pump-depth", type=_well_input("pump_depth", FT), metavar="FT",
                   help="pump depth for the plausibility rules and --production (default: "
                   "the rods' length)")
    p.add_argument("--production", type=_well_input("production", BBL_PER_DAY),
                   metavar="BBL/D",
                   help="also find the viscous damping by Gibbs' criterion and say whether it "
                   "agrees with the fit within the fit's interval")
    _pump_options(p)
    _slippage_options(p)
    _card_options(p)
    p.add_argument("--plot", metavar="OUT.png", help="the best model's fit: surface card "
                   "measured and fitted, pump card (Gibbs, fitted damping) and fitted pump load")
    p.add_argument("--force", action="store_true", help="replace an existing plot")
    add_time_limit(p, cmd_fit_rods, what="the rod fit",
                   advice="fewer --starts, --harmonics or models")
