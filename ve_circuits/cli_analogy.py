"""The ``analog`` and ``spice`` subcommands of ``ve-circuits``.

``cli.py`` calls :func:`register` on its subparsers.  Each command returns an
exit status (0 success, 1 ngspice disagrees); bad input raises
:mod:`ve_circuits.errors` exceptions, which ``cli.main`` reports with exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import AnalysisError

__all__ = ["cmd_analog", "cmd_spice", "register"]

EXIT_OK, EXIT_FAIL = 0, 1
_ANALOGIES = ("force-voltage", "force-current")


def _write(path: str | None, text: str, *, force: bool) -> None:
    """Write ``text`` to ``path`` (stdout when None); never replace a file unasked."""
    if path is None or path == "-":
        sys.stdout.write(text)
        return
    target = Path(path)
    if target.exists() and not force:
        raise AnalysisError(f"{path} exists; not overwriting it (use --force to replace it)")
    try:
        target.write_text(text, encoding="utf-8")
    except OSError as err:
        raise AnalysisError(f"cannot write {path}: {err.strerror}") from None
    print(f"wrote {path}", file=sys.stderr)


def _load(args: argparse.Namespace, *, numeric: bool = False):
    from .cli import load, parse_param_options
    from .netlist import read_netlist

    if not getattr(args, "electrical", False):
        return load(args.file, args.param, numeric=numeric)
    # A SPICE file carries no '.domain' card: read it as electrical explicitly.
    netlist = read_netlist(args.file, domain="electrical")
    for warning in netlist.warnings:
        print(warning, file=sys.stderr)
    values = parse_param_options(args.param)
    try:
        return netlist.with_values(values) if values else netlist
    except KeyError as err:
        raise AnalysisError(str(err.args[0])) from None


def cmd_analog(args: argparse.Namespace) -> int:
    """Write the electrical analogue (or, with --electrical, the mechanical model)."""
    from .analogy import electrical_analogue, mechanical_analogue

    netlist = _load(args)
    make = mechanical_analogue if args.electrical else electrical_analogue
    analogue = make(netlist, analogy=args.analogy)
    _write(args.output, analogue.text, force=args.force)
    return EXIT_OK


def cmd_spice(args: argparse.Namespace) -> int:
    """Write an ngspice deck; with --run, run it and compare with ve_circuits."""
    from .spice import DEFAULT_TOLERANCE, cross_check, find_ngspice, spice_deck

    netlist = _load(args, numeric=True)
    data_file = (Path(args.output).with_suffix(".data").name
                 if args.output not in (None, "-") else "ve_circuits.data")
    deck = spice_deck(netlist, analogy=args.analogy, t_end=args.t_end, dt=args.dt,
                      outputs=args.to, data_file=data_file)
    if args.output is not None or not args.run_ngspice:
        _write(args.output, deck.text, force=args.force)
    if not args.run_ngspice:
        return EXIT_OK
    if find_ngspice() is None:
        raise AnalysisError("--run needs ngspice, which is not installed (no 'ngspice' on PATH; "
                            "install it, e.g. 'apt-get install ngspice', or set NGSPICE)")
    tolerance = DEFAULT_TOLERANCE if args.tolerance is None else args.tolerance
    check = cross_check(netlist, analogy=args.analogy, t_end=args.t_end, dt=args.dt,
                        outputs=args.to, tolerance=tolerance)
    print(check.report())
    return EXIT_OK if check.agrees else EXIT_FAIL


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in seconds, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive time, got {text!r}")
    return value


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
                   help="FILE is an electrical (SPICE) netlist: write its mechanical model")
    p.add_argument("-o", "--output", metavar="OUT", help="write here (default: stdout)")
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    _add_param(p)
    p.set_defaults(run=cmd_analog)

    p = subparsers.add_parser(
        "spice", help="write an ngspice deck of the analogue; --run cross-validates",
        description="Write a complete ngspice deck of the electrical analogue: sources from the "
        "netlist's waveforms (constants as steps from rest), .tran with initial conditions "
        "at rest, and a .control block writing the outputs' circuit quantities.  --run runs "
        "'ngspice -b', reads the result back in mechanical terms and reports the largest "
        "deviation from ve_circuits' own simulation (exit 1 if beyond the tolerance).")
    p.add_argument("file")
    p.add_argument("--analogy", required=True, choices=_ANALOGIES)
    p.add_argument("--t-end", required=True, type=_positive, metavar="T",
                   help="simulated time [s]")
    p.add_argument("--dt", required=True, type=_positive, metavar="DT",
                   help="largest time step [s]")
    p.add_argument("--to", action="append", metavar="OUT",
                   help="mechanical output, e.g. 'x(mid)' or 'f(K1)' (repeatable; default: x of "
                   "every node)")
    p.add_argument("-o", "--output", metavar="DECK",
                   help="write the deck here (default: stdout unless --run); its data file is "
                   "DECK with the suffix .data")
    p.add_argument("--force", action="store_true", help="replace DECK if it exists")
    p.add_argument("--run", dest="run_ngspice", action="store_true",
                   help="run ngspice and compare with ve_circuits' own simulation")
    p.add_argument("--tolerance", type=_positive, metavar="REL",
                   help="largest deviation accepted, as a fraction of each output's peak "
                   "(default 1e-4)")
    _add_param(p)
    p.set_defaults(run=cmd_spice)


def _add_param(p: argparse.ArgumentParser) -> None:
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="substitute a number for a parameter (repeatable)")
