"""The ``simulate`` subcommand of ``ve-circuits``.

``cli/app.py`` calls :func:`register` on its subparsers.  Bad input raises
:mod:`ve_circuits.errors` exceptions, which ``cli.main`` reports with exit 2.
"""

from __future__ import annotations

import argparse
import io
import sys
import warnings
from typing import TYPE_CHECKING

from ve_circuits.cli.common import (
    EXIT_FAIL,
    EXIT_OK,
    UsageError,
    add_include_root,
    add_time_limit,
    distinct_outputs,
    load,
    output_target,
    parse_pairs,
    parse_param_options,
    positive_number,
    save_figure,
)
from ve_circuits.errors import AnalysisError, DroppedImpulseWarning, NetlistError
from ve_circuits.safeio import write_atomic

if TYPE_CHECKING:
    import numpy as np

    from ve_circuits.netlist.parser import Netlist
    from ve_circuits.units import UnitSystem

__all__ = ["cmd_simulate", "register"]

# Runs longer than this (samples) say what they do on stderr even without a terminal.
_LONG_RUN = 2_000_000


def _csv_text(names: tuple[str, ...], t: np.ndarray, y: np.ndarray,
              units: dict[str, str] | None = None) -> str:
    """The CSV; with ``units`` (``--units``) every column says its unit: ``x(top) [in]``."""
    import numpy as np

    columns = ("t", *names) if units is None else (
        "t [s]", *(f"{n} [{units[n]}]" for n in names))
    header = ",".join(f'"{n}"' if "," in n else n for n in columns)
    buf = io.StringIO()
    buf.write(header + "\n")
    np.savetxt(buf, np.column_stack((t, y)), delimiter=",", fmt="%.12g")
    return buf.getvalue()


def _unit_system(text: str) -> UnitSystem:
    """``--units``: a named system or FORCE/LENGTH; a bad name is a usage error (exit 2)
    that lists what is accepted."""
    from ve_circuits.units import unit_system

    try:
        return unit_system(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _series(path: str, element, args: argparse.Namespace, *, periodic: bool):
    """A CSV series for a source, in SI or (``--units``) in the chosen system."""
    from ve_circuits.timedomain.series import load_series, load_series_in

    if args.units is None or args.units.name == "si":
        return load_series(path, periodic=periodic, unit=element.kind.unit)
    return load_series_in(path, args.units, unit=element.kind.unit, periodic=periodic)


def _check_units(args: argparse.Namespace, netlist: Netlist) -> None:
    """``--units`` other than SI: only for a mechanical network (its numbers are read in the
    system, and a hydraulic or electrical value has no unit there), without ``--energy``."""
    if args.units is None or args.units.name == "si":
        return
    foreign = [e.name for e in netlist.elements
               if e.kind.domain.value != "mechanical" or e.kind.prefix]
    if netlist.domain.value != "mechanical" or foreign:
        what = ", ".join(foreign[:5]) or f"a {netlist.domain.value} netlist"
        raise UsageError(f"--units {args.units.name}: only for a mechanical network (masses, "
                         f"springs, dashpots, inerters, friction, stops, mechanical sources); "
                         f"{netlist.source} has {what}, whose values are SI only: use --units si")
    if args.energy:
        raise UsageError(f"--units {args.units.name} with --energy: the energy report is in "
                         "joules; use --units si for it")


def _inputs(args: argparse.Namespace, netlist: Netlist, values: dict[str, float]
            ) -> dict[str, object]:
    """The waveforms of --input and --input-csv (and repeated CSV sources), by source; with
    ``--units`` every CSV series, the netlist's own too, in the chosen system."""
    from ve_circuits.timedomain.timeresponse import parse_waveform

    inputs: dict[str, object] = {}
    for src, text in parse_pairs(args.input, "--input", example="F1='SIN(0 1 0.5)'",
                                 form="SRC=VALUE").items():
        inputs[src] = parse_waveform(text, netlist, src, values=values)
    periodic = args.periodic or args.repeat
    for src, path in parse_pairs(args.input_csv, "--input-csv", example="F1=load.csv",
                                 form="SRC=VALUE").items():
        if not netlist.has_element(src) or not netlist.element(src).kind.is_source:
            names = ", ".join(e.name for e in netlist.sources) or "none"
            raise AnalysisError(f"--input-csv {src}=...: no source {src!r} in {netlist.source} "
                                f"(sources: {names})")
        element = netlist.element(src)
        inputs[element.name] = _series(path, element, args, periodic=periodic)
    if args.repeat or (args.units is not None and args.units.name != "si"):
        # CSV sources of the netlist itself repeat too, and are read in the system.
        numeric = netlist.numeric(values)  # --param values, applied once here
        for e in numeric.sources:
            if e.name not in inputs and e.source is not None and e.source.kind == "CSV":
                assert e.source.path is not None
                inputs[e.name] = _series(e.source.path, e, args, periodic=periodic)
    return inputs


def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate a netlist and write the outputs as CSV (and a plot)."""
    import numpy as np

    from ve_circuits.cli.progress import fraction_progress
    from ve_circuits.timedomain.timeresponse import periodic_response, simulate

    # The --param values are applied once, by simulate(values=...): loading with them
    # too removed the parameters, and simulate then failed on "no parameter 'k'".
    values = parse_param_options(args.param)
    netlist = _load(args, values)
    _check_units(args, netlist)
    try:
        netlist.with_values(values)  # unknown names and bad values: exit 2 here
    except KeyError as err:
        raise UsageError(str(err.args[0])) from None
    csv_path = output_target(args.csv, force=args.force)
    plot_path = output_target(args.plot, force=args.force, plot=True)
    distinct_outputs(csv=csv_path, plot=plot_path)
    inputs = _inputs(args, netlist, values)
    # simulate and periodic_response count the grid before allocating it and refuse a
    # model or result floating point cannot give (NaN/inf, 1e-150 N/m springs): exit 2.
    if args.max_periods is not None and not args.periodic:
        raise AnalysisError("--max-periods counts the periods run to a periodic steady state: "
                            "only with --periodic")
    if _not_linear(netlist):
        response = _simulate_valves(args, netlist, inputs, values)
    elif args.max_periods is not None:
        raise AnalysisError("--max-periods: the linear engine solves for the periodic state "
                            "directly (no periods are run again); only for a netlist with "
                            "friction, stops or valves")
    elif args.periodic:
        response = periodic_response(netlist, outputs=args.to, period=args.t_end, dt=args.dt,
                                     inputs=inputs, values=values)
    else:
        if args.t_end is None:
            raise AnalysisError("--t-end is needed (the simulated time in s), unless --periodic")
        dt = args.dt if args.dt is not None else args.t_end / 1000
        samples = args.t_end / dt
        show = fraction_progress()
        from ve_circuits.timedomain.gridsize import MAX_GRID_POINTS

        if show is None and _LONG_RUN < samples <= MAX_GRID_POINTS:  # else refused below
            print(f"simulating {samples:.3g} time steps ...", file=sys.stderr)
        initial = parse_pairs(args.ic, "--ic", example="x(top)=0.1", form="QUANTITY=VALUE")
        with np.errstate(all="ignore"), warnings.catch_warnings(record=True) as caught:
            # a NaN or inf is refused below, with its time
            warnings.simplefilter("always", DroppedImpulseWarning)
            response = simulate(netlist, outputs=args.to, t_end=args.t_end, dt=dt,
                                inputs=inputs, values=values, progress=show,
                                initial=initial or None)
        for w in caught:
            print(f"ve-circuits: warning: {w.message}", file=sys.stderr)
        from ve_circuits.timedomain.timescales import check_not_flushed

        # --t-end 1e-300: every state under the engines' 1e-150 flush, v printed as 0
        check_not_flushed(netlist, dict(zip(response.names, response.y.T, strict=True)),
                          t_end=args.t_end, values=values)
    if args.verbose:
        n = len(response.system.states)
        bound = response.cond * max(n, 1) * 2.220446049250313e-16  # cond * n * eps
        print(f"engine: {response.engine} ({n} states, {response.t.size} samples; error "
              f"amplification {response.cond:.3g}: about {bound:.1g} relative)", file=sys.stderr)
        if response.start:
            print(f"periodic start: {response.start}", file=sys.stderr)
    _write_outputs(args, response, csv_path, plot_path)
    if args.energy:
        from ve_circuits.timedomain.energy import energy_balance

        print(energy_balance(response).report(), file=sys.stderr)
    return EXIT_FAIL if getattr(args, "verdict_failed", False) else EXIT_OK




def _write_outputs(args: argparse.Namespace, response, csv_path, plot_path) -> None:
    """The CSV (stdout or ``--csv``) and the ``--plot``, with ``--units``' units."""
    units = _output_units(args, response)
    text = _csv_text(response.names, response.t, response.y, units)
    if csv_path is None and (plot_path is None or args.csv == "-"):  # --csv -: stdout
        sys.stdout.write(text)
    if csv_path is not None:
        write_atomic(csv_path, text, force=args.force)
        print(f"wrote {csv_path} ({response.t.size} rows: t, {', '.join(response.names)})",
              file=sys.stderr)
    if plot_path is not None:
        from ve_circuits import plots

        periodic = getattr(response, "periodic", False) or bool(args.periodic)
        what = "periodic steady state" if periodic else "time response"
        net = response.netlist
        electrical = net.domain.value == "electrical"
        several = len({plots.output_quantity(n, net, electrical=electrical)[1]
                       for n in response.names}) > 1
        if units is not None and args.units.name != "si":
            what += f", in {args.units.force}, {args.units.length} and s"
        if several:  # one panel per unit: a flow next to a pressure would be a flat line
            fig = plots.plot_response_by_unit(response, title=f"{net.title}: {what}",
                                              units=units)[0].figure
        else:
            fig = plots.plot_response(response, title=f"{net.title}: {what}",
                                      units=units).figure
        save_figure(fig, plot_path, force=args.force)
        print(f"wrote {plot_path}", file=sys.stderr)


def _output_units(args: argparse.Namespace, response) -> dict[str, str] | None:
    """With ``--units``: each output's unit in the chosen system (``x(top)`` -> ``in``)."""
    if args.units is None:
        return None
    from ve_circuits import plots

    net = response.netlist
    electrical = net.domain.value == "electrical"
    return {n: args.units.label(plots.output_quantity(n, net, electrical=electrical)[1])
            for n in response.names}


def _load(args: argparse.Namespace, values: dict[str, float]) -> Netlist:
    """The netlist; plain numbers with nothing to set (an --input waveform may name the
    netlist's parameters) are read without sympy (start-up, tests/cli/test_startup.py)."""
    return load(args.file, plain=not values and not args.energy and not args.input)


def _not_linear(netlist: Netlist) -> bool:
    """Valves, friction, stops or smooth kinds: not the LTI engine
    (:func:`~ve_circuits.timedomain.engines.engine_for`)."""
    from ve_circuits.timedomain.engines import engine_for

    return engine_for(netlist) != "linear"


def _simulate_valves(args: argparse.Namespace, netlist: Netlist, inputs: dict[str, object],
                     values: dict[str, float]):
    """The valve route: the piecewise-linear engine (timedomain/netswitches.py), from the
    netlist's start (``.ic``, ``--ic``; rest without them) or to the periodic steady state
    (``--periodic``, period ``--t-end``)."""
    from ve_circuits.cli.common import initial_numbers
    from ve_circuits.cli.nonlinear import simulate_nonlinear_cli
    from ve_circuits.cli.smooth import simulate_smooth_cli
    from ve_circuits.timedomain.engines import engine_for
    from ve_circuits.timedomain.netswitches import periodic_switches, simulate_switches

    engine = engine_for(netlist)
    if engine == "smooth" and args.max_periods is not None:
        raise AnalysisError("--max-periods: the smooth engine finds the periodic state by "
                            "shooting (Newton's method on one period), not by running periods "
                            "again; only for a netlist with friction, stops or valves")
    if engine == "smooth":  # smooth nonlinear laws: the implicit engine
        return simulate_smooth_cli(args, netlist, inputs, values)
    if engine == "events":  # friction, stops: the exact-event engine
        return simulate_nonlinear_cli(args, netlist, inputs, values)
    refused = [flag for flag, given in (("--repeat", args.repeat), ("--energy", args.energy))
               if given]
    if refused:
        raise AnalysisError(f"{' and '.join(refused)}: not available for a netlist with check "
                            "valves (the piecewise-linear engine runs over --t-end from the "
                            "netlist's start, or to its periodic steady state with --periodic)")
    if args.t_end is None:
        raise AnalysisError("--t-end is needed (the simulated time in s; with --periodic, the "
                            "period)")
    initial = initial_numbers(args.ic) or None  # over the netlist's .ic lines
    try:
        if args.periodic:
            more = {} if args.max_periods is None else {"max_periods": args.max_periods}
            response = periodic_switches(netlist, outputs=args.to, period=args.t_end, dt=args.dt,
                                         inputs=inputs, values=values, initial=initial, **more)
        else:
            response = simulate_switches(netlist, outputs=args.to, t_end=args.t_end, dt=args.dt,
                                         inputs=inputs, values=values, initial=initial)
    except ValueError as err:  # chattering, no consistent valve state
        if isinstance(err, AnalysisError | NetlistError):
            raise
        raise AnalysisError(str(err)) from None
    print(f"valves: {len(response.events)} switches (instants located to 1e-09 s)",
          file=sys.stderr)
    return response


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand to ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["simulate", "k.net", "--to", "x(mid)", "--t-end", "30"]).t_end
    30.0
    """
    p = subparsers.add_parser(
        "simulate", help="exact time response (CSV, plot); --periodic: periodic steady state",
        description="Simulate a netlist with numbers for every parameter.  Sources apply their "
        "waveforms (a constant is a step at t = 0 from rest); the response is exact for every "
        "waveform (cut at jumps, every breakpoint a knot, SIN/EXP/SFFM generated). "
        "Writes a CSV with the header 't,<output>,...' (to stdout unless --csv/--plot).")
    p.add_argument("file")
    p.add_argument("--to", action="append", metavar="OUT",
                   help="output, e.g. 'x(mid)', 'v(top)', 'a(top)', 'f(K1)' (repeatable; "
                   "default: the velocity of every node)")
    p.add_argument("--t-end", type=positive_number, metavar="T",
                   help="simulated time [s] (with --periodic: the period, default the inputs')")
    p.add_argument("--dt", type=positive_number, metavar="DT",
                   help="largest time step [s] (default T/1000); breakpoints are added")
    p.add_argument("--input", action="append", metavar="SRC=WAVEFORM",
                   help="replace a source's waveform, e.g. F1='SIN(0 1 0.5)' or F1='PWL(0 0 1 "
                   "5)' or F1=7 (netlist syntax; repeatable)")
    p.add_argument("--input-csv", action="append", metavar="SRC=PATH",
                   help="drive a source with a CSV time series 'time, value' (units from the "
                   "header, converted to SI: s, ms, min; any unit of the source's quantity, "
                   "e.g. N, lbf, klbf; m, in, ft; m/s, ft/s; Pa, bar, psi; m^3/s, bbl/d)")
    p.add_argument("--units", type=_unit_system, metavar="SYSTEM",
                   help="the unit system of every bare number -- the netlist's values, "
                   "--input, --ic, a CSV value column without a unit -- and of the outputs "
                   "(CSV header and plot axes then say each unit): si (N, m), paper (klbf, "
                   "in: the seed paper's reading, k in klbf/in, m in klbf*s^2/in), field "
                   "(lbf, in) or FORCE/LENGTH (e.g. kN/mm); seconds always.  Mechanical "
                   "networks only.  Without it: SI and the header 't,<output>,...'")
    p.add_argument("--ic", action="append", metavar="QUANTITY=VALUE",
                   help="initial condition at t = 0- (overrides the netlist's .ic): x(node)= "
                   "displacement [m] (springs stretched to match), v(node)= velocity of a "
                   "mass, f(K1)= spring force [N], x(K1)= spring stretch [m]; hydraulic: "
                   "p(node)= a compliance's pressure [Pa], q(L1)= an inertance's flow "
                   "[m^3/s]; or a state name (repeatable)")
    p.add_argument("--periodic", action="store_true",
                   help="periodic steady state over one period (CSV inputs repeated, the "
                   "netlist's own CSV(...) sources too; no start-up transient)")
    p.add_argument("--max-periods", type=int, default=None, metavar="N",
                   help="with --periodic and friction, stops or valves: the most periods run "
                   "from the start to reach the steady state (default 200, at most 100000; "
                   "a lightly damped network may need more: the refusal says how many)")
    p.add_argument("--repeat", action="store_true",
                   help="repeat CSV inputs periodically over --t-end (the transient from the "
                   "netlist's start: rest, or its .ic and --ic)")
    p.add_argument("--csv", metavar="OUT.csv", help="write the outputs here (- for stdout)")
    p.add_argument("--plot", metavar="OUT.png", help="plot the outputs over time here")
    p.add_argument("--energy", action="store_true",
                   help="print the energy balance (work, stored, dissipated) on stderr")
    p.add_argument("--force", action="store_true", help="replace --csv/--plot files")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="substitute a number for a parameter (repeatable)")
    add_include_root(p)
    p.add_argument("--verbose", action="store_true",
                   help="say on stderr which time engine ran (modal, dense, classical) and "
                   "its error amplification; with --periodic also how the periodic start "
                   "was found (dense expm, sparse solves, or GMRES and its residual)")
    add_time_limit(p, cmd_simulate, what="the simulation",
                   advice="a larger --dt, a shorter --t-end or fewer valve switches")
