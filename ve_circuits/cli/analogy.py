"""The ``analog`` and ``spice`` subcommands of ``ve-circuits``.

``cli/app.py`` calls :func:`register` on its subparsers.  Each command returns an
exit status (0 success, 1 ngspice disagrees); bad input raises
:mod:`ve_circuits.errors` exceptions, which ``cli.main`` reports with exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from ve_circuits.analog.bsource import DP_EPS, DP_EPS_RANGE, V_EPS, V_EPS_RANGE
from ve_circuits.cli.common import (
    EXIT_FAIL,
    EXIT_OK,
    UsageError,
    add_param_option,
    bounded_number,
    check_span,
    load,
    output_target,
    parse_param_options,
    positive_number,
    write_output,
)
from ve_circuits.errors import AnalysisError

if TYPE_CHECKING:
    from ve_circuits.netlist.parser import Netlist

__all__ = ["cmd_analog", "cmd_spice", "load_checked", "register"]

_ANALOGIES = ("force-voltage", "force-current")




def _load(args: argparse.Namespace, *, numeric: bool = False):
    # A SPICE file carries no '.domain' card: --electrical reads it as electrical.
    domain = "electrical" if getattr(args, "electrical", False) else None
    netlist = load(args.file, args.param, numeric=numeric, domain=domain)
    check_span(netlist, args.param)
    return netlist


def _read_back(args: argparse.Namespace, *, analogy: str | None):
    """The deck read back (:mod:`ve_circuits.analog.readback`), or None for a plain circuit."""
    from dataclasses import replace

    from ve_circuits.analog.readback import read_back, read_deck

    deck = read_deck(args.file)
    if not deck.needs_read_back:
        return None
    for warning in deck.netlist.warnings:
        print(warning, file=sys.stderr)
    values = parse_param_options(args.param)
    if values:
        try:
            deck = replace(deck, netlist=deck.netlist.with_values(values))
        except KeyError as err:
            raise UsageError(str(err.args[0])) from None
    return read_back(deck, analogy=analogy)


def load_checked(args: argparse.Namespace) -> Netlist:
    """The netlist ``check`` reads: an analogue deck with controlled sources or switches
    is read back into its mechanical and hydraulic netlist (said on stdout)."""
    from ve_circuits.analog.readback import is_electrical_text, parse_deck
    from ve_circuits.netlist.parser import decode_netlist_bytes
    from ve_circuits.safeio import read_input

    path = Path(args.file)
    text = decode_netlist_bytes(read_input(path, what="a netlist file"), str(path))
    if is_electrical_text(text, args.domain) and parse_deck(text, source=str(path)).cards:
        back = _read_back(args, analogy=None)
        plungers = any(n.startswith("plunger") for n in back.notes)
        print(f"{path}: electrical analogue deck "
              f"({back.analogy.value + ' plungers' if plungers else 'no plungers'}); "
              + "; ".join(back.notes) + ". Checked as the netlist it maps back to "
              "('ve-circuits analog --electrical' writes it):")
        return back.netlist
    return load(args.file, args.param, domain=args.domain)


def cmd_analog(args: argparse.Namespace) -> int:
    """Write the electrical analogue (or, with --electrical, the mechanical model)."""
    output_target(args.output, force=args.force)  # refused before sympy is imported
    from ve_circuits.analog.analogy import electrical_analogue, mechanical_analogue

    if args.electrical:
        back = _read_back(args, analogy=args.analogy)
        if back is not None:
            write_output(args.output, back.text, force=args.force)
            return EXIT_OK
    netlist = _load(args)
    from ve_circuits.analog.hydraulic import hydraulic_analogue_text, needs_hydraulic_deck

    if not args.electrical and needs_hydraulic_deck(netlist):
        text = hydraulic_analogue_text(netlist, analogy=args.analogy)
        write_output(args.output, text, force=args.force)
        return EXIT_OK
    make = mechanical_analogue if args.electrical else electrical_analogue
    analogue = make(netlist, analogy=args.analogy)
    write_output(args.output, analogue.text, force=args.force)
    return EXIT_OK


def cmd_spice(args: argparse.Namespace) -> int:
    """Write an ngspice deck; with --run, run it and compare with ve_circuits."""
    output_target(args.output, force=args.force)  # refused before sympy and scipy
    from ve_circuits.analog.spice import DEFAULT_TOLERANCE, cross_check, spice_deck

    netlist = _load(args, numeric=True)
    data_file = (Path(args.output).with_suffix(".data").name
                 if args.output not in (None, "-") else "ve_circuits.data")
    from ve_circuits.analog.behavioural import needs_behavioural_deck
    from ve_circuits.analog.hydraulic import needs_hydraulic_deck

    if needs_behavioural_deck(netlist):  # smooth kinds: B-sources (force-current)
        return _behavioural_spice(args, netlist, data_file)
    if needs_hydraulic_deck(netlist):
        return _hydraulic_spice(args, netlist, data_file)
    deck = spice_deck(netlist, analogy=args.analogy, t_end=args.t_end, dt=args.dt,
                      outputs=args.to, data_file=data_file)
    if not _deck_written(args, deck.text):
        return EXIT_OK
    tolerance = DEFAULT_TOLERANCE if args.tolerance is None else args.tolerance
    check = cross_check(netlist, analogy=args.analogy, t_end=args.t_end, dt=args.dt,
                        outputs=args.to, tolerance=tolerance)
    print(check.report())
    return EXIT_OK if check.agrees else EXIT_FAIL




def _behavioural_spice(args: argparse.Namespace, netlist, data_file: str) -> int:
    """The B-source deck of a netlist with smooth kinds or friction (analog/behavioural.py);
    its approximations (friction smoothed, an orifice's added laminar part) on stderr."""
    from ve_circuits.analog.behavioural import behavioural_cross_check, behavioural_deck
    from ve_circuits.analog.spice import DEFAULT_TOLERANCE

    mechanical = any(e.kind.domain.value == "mechanical" and e.role.name != "GYRATOR"
                     for e in netlist.elements)
    if args.analogy != "force-current" and mechanical:  # a hydraulic part maps the same
        raise AnalysisError("a behavioural deck is written in the force-current analogy "
                            "(velocity = voltage, force = current): give --analogy "
                            "force-current")
    smoothing = {"v_eps": args.v_eps, "dp_eps": args.dp_eps}
    deck = behavioural_deck(netlist, t_end=args.t_end, dt=args.dt, outputs=args.to or (),
                            data_file=data_file, **smoothing)
    for note in deck.notes[2:]:  # the first two (ngspice's integration, the leaks): in the deck
        print(f"approximation: {note}", file=sys.stderr)
    if not _deck_written(args, deck.text):
        return EXIT_OK
    tolerance = DEFAULT_TOLERANCE if args.tolerance is None else args.tolerance
    agrees, report = behavioural_cross_check(netlist, t_end=args.t_end, dt=args.dt,
                                             outputs=deck.outputs, tolerance=tolerance,
                                             **smoothing)
    print(report)
    return EXIT_OK if agrees else EXIT_FAIL


def _deck_written(args: argparse.Namespace, text: str) -> bool:
    """Write the deck where asked (to stdout unless it is to run); True when ngspice is to run
    it (and is there)."""
    from ve_circuits.analog.spice import find_ngspice

    if args.output is not None or not args.run_ngspice:
        write_output(args.output, text, force=args.force)
    if args.run_ngspice and find_ngspice() is None:
        raise AnalysisError("--run needs ngspice, which is not installed (no 'ngspice' on PATH; "
                            "install it, e.g. 'apt-get install ngspice', or set NGSPICE)")
    return bool(args.run_ngspice)


def _hydraulic_spice(args: argparse.Namespace, netlist, data_file: str) -> int:
    """The deck of a netlist with hydraulic elements, plungers or valves (analog/hydraulic.py)."""
    from ve_circuits.analog.hydraulic import hydraulic_cross_check, hydraulic_deck
    from ve_circuits.analysis.statespace import default_outputs
    from ve_circuits.timedomain.netswitches import has_switches

    outputs = args.to or default_outputs(netlist)
    deck = hydraulic_deck(netlist, t_end=args.t_end, dt=args.dt, outputs=outputs,
                          analogy=args.analogy, data_file=data_file)
    if not _deck_written(args, deck.text):
        return EXIT_OK
    valves = has_switches(netlist)
    tolerance = args.tolerance if args.tolerance is not None else (5e-3 if valves else 1e-4)
    check = hydraulic_cross_check(netlist, t_end=args.t_end, dt=args.dt, outputs=outputs,
                                  analogy=args.analogy)
    ok = True
    print(f"ngspice against ve_circuits ({check.t.size} times; tolerance {tolerance:g} of each "
          "output's peak" + ("; valves: ngspice's switches act within one step" if valves
                             else "") + "):")
    for name, dev, peak, rel in zip(check.deck.outputs, check.deviation, check.peak,
                                    check.relative(), strict=True):
        agrees = rel <= tolerance
        ok &= agrees
        print(f"  {name}: max deviation {dev:.3g} of peak {peak:.3g} ({rel:.2g}) "
              f"{'agree' if agrees else 'DIFFER'}")
    for note in check.deck.notes:
        print(f"  approximation: {note}")
    return EXIT_OK if ok else EXIT_FAIL


def _tolerance(text: str) -> float:
    """argparse type: ``--tolerance`` within :data:`ve_circuits.analog.spice.TOLERANCE_RANGE`
    (the deck writer imported only when the option is given)."""
    from ve_circuits.analog.spice import TOLERANCE_RANGE

    return bounded_number(*TOLERANCE_RANGE)(text)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``analog`` and ``spice`` subcommands to ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["analog", "k.net", "--analogy", "force-current"]).analogy
    'force-current'
    """
    p = subparsers.add_parser(
        "analog", help="write the electrical analogue netlist (valid SPICE)",
        description="Write the electrical analogue of a mechanical netlist, with a comment "
        "header saying what maps to what.  force-voltage: mass->L, spring->C=1/k, "
        "dashpot->R=c, force->V (the graph dual; planar networks only).  force-current: "
        "mass->C to ground, spring->L=1/k, dashpot->R=1/c, force->I (same topology).")
    p.add_argument("file")
    p.add_argument("--analogy", required=True, choices=_ANALOGIES)
    p.add_argument("--electrical", action="store_true",
                   help="FILE is an electrical (SPICE) netlist: write its mechanical model "
                   "(an analogue deck of plungers and valves: its mechanical and hydraulic "
                   "netlist)")
    p.add_argument("-o", "--output", metavar="OUT", help="write here (default: stdout)")
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    add_param_option(p)
    p.set_defaults(run=cmd_analog)

    p = subparsers.add_parser(
        "spice", help="write an ngspice deck of the analogue; --run cross-validates",
        description="Write a complete ngspice deck of the electrical analogue: sources from the "
        "netlist's waveforms (constants as steps from rest), .tran from the netlist's .ic start "
        "(IC= on every inductor and capacitor; at rest without .ic lines), and a .control "
        "block writing the outputs' circuit quantities.  --run runs "
        "'ngspice -b', reads the result back in mechanical terms and reports the largest "
        "deviation from ve_circuits' own simulation (exit 1 if beyond the tolerance).")
    p.add_argument("file")
    p.add_argument("--analogy", required=True, choices=_ANALOGIES)
    p.add_argument("--t-end", required=True, type=positive_number, metavar="T",
                   help="simulated time [s]")
    p.add_argument("--dt", required=True, type=positive_number, metavar="DT",
                   help="largest time step [s]")
    p.add_argument("--to", action="append", metavar="OUT",
                   help="mechanical output, e.g. 'x(mid)' or 'f(K1)' (repeatable; default: x of "
                   "every node; a behavioural deck of smooth kinds, friction or stops writes "
                   "v(node), p(node), x(K), x(G), f(K), f(D), f(Y), f(G), q(R), q(C), p(C))")
    p.add_argument("-o", "--output", metavar="DECK",
                   help="write the deck here (default: stdout unless --run); its data file is "
                   "DECK with the suffix .data")
    p.add_argument("--force", action="store_true", help="replace DECK if it exists")
    p.add_argument("--run", dest="run_ngspice", action="store_true",
                   help="run ngspice and compare with ve_circuits' own simulation")
    p.add_argument("--tolerance", type=_tolerance, metavar="REL",
                   help="largest deviation accepted, as a fraction of each output's peak "
                   "(default 1e-4)")
    p.add_argument("--v-eps", type=bounded_number(*V_EPS_RANGE, "m/s"), metavar="M/S",
                   default=V_EPS,
                   help="Coulomb friction in a behavioural deck is smoothed, Fk tanh(w/v_eps): "
                   f"its velocity scale [m/s] (default {V_EPS:g}; stated in the deck)")
    p.add_argument("--dp-eps", type=bounded_number(*DP_EPS_RANGE, "Pa"), metavar="PA",
                   default=DP_EPS,
                   help="an orifice with no laminar part gets lam = 2 sqrt(k dp_eps) in a "
                   f"behavioural deck [Pa] (default {DP_EPS:g}; stated in the deck)")
    add_param_option(p)
    p.set_defaults(run=cmd_spice)

