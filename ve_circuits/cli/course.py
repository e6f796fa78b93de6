"""``bode``, ``pzmap``, ``loop``, ``phase`` (the plots a course uses, with ``--sweep``) and
``examples`` (the shipped netlists copied into a folder).

Each writes CSV (stdout, or ``--csv``) and/or a figure (``--plot``); ``--sweep NAME=a:b:n``
overlays ``n`` curves with the parameter ``NAME`` from ``a`` to ``b``.  The curves are
computed by :mod:`ve_circuits.teaching.curves`; this module only reads options and writes.
"""

from __future__ import annotations

import argparse
import io
import math
import sys

from ve_circuits.cli.common import (
    EXIT_OK,
    UsageError,
    check_span,
    distinct_outputs,
    load,
    output_target,
    parse_param_options,
    positive_number,
    save_figure,
)
from ve_circuits.safeio import write_atomic

__all__ = ["register"]


def _sweep(args: argparse.Namespace) -> list[tuple[str, dict[str, float]]]:
    """(label, values) of each curve: the --param values, and the --sweep one per curve."""
    from ve_circuits.teaching.curves import MAX_SWEEP, sweep_values

    base = parse_param_options(args.param)
    if args.sweep is None:  # an empty --sweep '' is refused below, not taken as none
        return [("", base)]
    name, eq, spec = args.sweep.partition("=")
    parts = spec.split(":")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise UsageError(f"--sweep {args.sweep!r}: expected NAME=START:STOP:COUNT, e.g. "
                         "--sweep k0=2:8:4") from None
    if not eq or not name.strip():
        raise UsageError(f"--sweep {args.sweep!r}: expected NAME=START:STOP:COUNT")
    if not (math.isfinite(start) and math.isfinite(stop)):  # inf became nan in linspace
        raise UsageError(f"--sweep {args.sweep!r}: expected finite START and STOP, e.g. "
                         "--sweep k0=2:8:4")
    if not 1 <= count <= MAX_SWEEP:
        raise UsageError(f"--sweep {args.sweep!r}: 1 to {MAX_SWEEP} values, got {count}")
    return [(f"{name}={v:g}", {**base, name.strip(): float(v)})
            for v in sweep_values(start, stop, count)]


def _checked(netlist, runs) -> None:
    for _, values in runs:
        try:
            netlist.with_values(values)
        except KeyError as err:
            raise UsageError(str(err.args[0])) from None


def _targets(args: argparse.Namespace):
    """(csv, plot) targets, refused before the netlist is read or a curve computed (a
    refusal does not wait on sympy)."""
    csv_path = output_target(args.csv, force=args.force)
    plot_path = output_target(args.plot, force=args.force, plot=True)
    distinct_outputs(csv=csv_path, plot=plot_path)
    return csv_path, plot_path


def _write(args: argparse.Namespace, targets, kind: str, curves, header: str, rows, *,
           title: str, x_label: str = "", y_label: str = "") -> int:
    csv_path, plot_path = targets
    buf = io.StringIO()
    buf.write(header + "\n")
    for row in rows:
        buf.write(",".join(row) + "\n")
    if csv_path is None and plot_path is None:
        sys.stdout.write(buf.getvalue())
    if csv_path is not None:
        write_atomic(csv_path, buf.getvalue(), force=args.force)
        print(f"wrote {csv_path}", file=sys.stderr)
    if plot_path is not None:
        from ve_circuits.teaching.curves import plot_family

        ax = plot_family(kind, curves, title=title, x_label=x_label, y_label=y_label)
        save_figure(ax[0] if kind == "bode" else ax, plot_path, force=args.force)
        print(f"wrote {plot_path}", file=sys.stderr)
    return EXIT_OK


def _g(value: float) -> str:
    return f"{value:.10g}"


def cmd_bode(args: argparse.Namespace) -> int:
    targets = _targets(args)
    from ve_circuits.teaching.curves import bode_data

    netlist = load(args.file)
    runs = _sweep(args)
    _checked(netlist, runs)
    named = args.param or ([args.sweep] if args.sweep else None)
    for _, values in runs:
        check_span(netlist.with_values(values), named,
                   option="--param" if args.param else "--sweep")
    curves = [bode_data(netlist, args.source, args.to, values=v, label=label)
              for label, v in runs]
    rows = [(c.label, _g(w), _g(g), _g(p)) for c in curves
            for w, g, p in zip(c.x, c.y, c.extra, strict=True)]
    return _write(args, targets, "bode", curves, "curve,w [rad/s],gain [dB],phase [deg]", rows,
                  title=f"{netlist.title}: {args.to}/{args.source}",
                  y_label=f"gain [dB re 1 {_unit(args.to)}/{_unit(args.source, netlist)}]")


def cmd_pzmap(args: argparse.Namespace) -> int:
    targets = _targets(args)
    from ve_circuits.teaching.curves import pzmap_data

    netlist = load(args.file)
    runs = _sweep(args)
    _checked(netlist, runs)
    curves = [pzmap_data(netlist, args.source, args.to, values=v, label=label)
              for label, v in runs]
    rows = [(c.label, "pole", _g(r), _g(i)) for c in curves for r, i in zip(c.x, c.y,
                                                                             strict=True)]
    rows += [(c.label, "zero", _g(z.real), _g(z.imag)) for c in curves for z in c.extra]
    return _write(args, targets, "pzmap", curves, "curve,kind,real [1/s],imag [rad/s]", rows,
                  title=f"{netlist.title}: poles (x) and zeros (o) of {args.to}/{args.source}",
                  x_label="real part σ [1/s]", y_label="imaginary part ω [rad/s]")


def cmd_loop(args: argparse.Namespace) -> int:
    targets = _targets(args)
    from ve_circuits.teaching.curves import loop_data

    netlist = load(args.file)
    runs = _sweep(args)
    _checked(netlist, runs)
    source, _, path = args.input_csv.partition("=")
    if not path or not netlist.has_element(source) or not netlist.element(source).kind.is_source:
        names = ", ".join(e.name for e in netlist.sources) or "none"
        raise UsageError(f"--input-csv {args.input_csv!r}: expected SRC=PATH with SRC a source "
                         f"of {netlist.source} (sources: {names})")
    curves = [loop_data(netlist, args.to, source, path, values=v, label=label,
                        paper=args.units == "paper") for label, v in runs]
    x_unit, f_unit = ("85 × in", "klbf") if args.units == "paper" else ("m", "N")
    rows = [(c.label, _g(x), _g(f)) for c in curves for x, f in zip(c.x, c.y, strict=True)]
    note = ", the paper's reading (k in klbf/in ...)" if args.units == "paper" else ""
    return _write(args, targets, "loop", curves,
                  f"curve,{args.to} [{x_unit}],f({source}) [{f_unit}]", rows,
                  title=f"{netlist.title}: periodic loop{note}",
                  x_label=f"{args.to} [{x_unit}]", y_label=f"load f({source}) [{f_unit}]")


def cmd_phase(args: argparse.Namespace) -> int:
    targets = _targets(args)
    from ve_circuits.teaching.curves import phase_data

    netlist = load(args.file)
    runs = _sweep(args)
    _checked(netlist, runs)
    for _, values in runs:  # numbers beyond floating point: refused naming the option
        check_span(netlist.with_values(values), args.param or ([args.sweep] if args.sweep
                                                               else None),
                   option="--param" if args.param else "--sweep")
    curves = [phase_data(netlist, args.node, t_end=args.t_end, dt=args.dt, values=v,
                         label=label) for label, v in runs]
    for c in curves:
        if c.note:
            print(f"ve-circuits: note{f' ({c.label})' if c.label else ''}: {c.note}",
                  file=sys.stderr)
    rows = [(c.label, _g(x), _g(v)) for c in curves for x, v in zip(c.x, c.y, strict=True)]
    return _write(args, targets, "phase", curves,
                  f"curve,x({args.node}) [m],v({args.node}) [m/s]", rows,
                  title=f"{netlist.title}: phase portrait of {args.node} "
                  f"{'from its .ic start' if netlist.initial else 'from rest'}, "
                  f"{args.t_end:g} s", x_label=f"displacement x({args.node}) [m]",
                  y_label=f"velocity v({args.node}) [m/s]")


def cmd_examples(args: argparse.Namespace) -> int:
    """Copy the shipped netlists and data into a folder (from a wheel or a checkout)."""
    from pathlib import Path

    from ve_circuits.demo import netlists_dir

    source, target = netlists_dir(), Path(args.folder)
    files = sorted(p for p in source.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    if len(files) > 1000:  # bounded before anything is written
        raise UsageError(f"{source} holds {len(files)} files; refusing to copy more than 1000")
    if target.exists() and not target.is_dir():
        raise UsageError(f"cannot write {target}: it is not a folder")
    clashes = [target / p.relative_to(source) for p in files
               if (target / p.relative_to(source)).exists()]
    if clashes and not args.force:
        raise UsageError(f"{clashes[0]} exists ({len(clashes)} of the {len(files)} files do); "
                         "not overwriting (use --force to replace them)")
    for p in files:
        out = target / p.relative_to(source)
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(out, p.read_bytes(), force=args.force)
    print(f"copied {len(files)} example files from {source} to {target}", file=sys.stderr)
    return EXIT_OK


def _unit(name: str, netlist=None) -> str:
    from ve_circuits import plots

    if netlist is not None and netlist.has_element(name):
        return netlist.element(name).kind.unit
    return plots.output_unit(name)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="substitute a number for a parameter (repeatable)")
    p.add_argument("--sweep", metavar="NAME=A:B:N",
                   help="overlay N curves with parameter NAME from A to B (at most 50)")
    p.add_argument("--csv", metavar="OUT.csv", help="write the curves here (long format)")
    p.add_argument("--plot", metavar="OUT.png", help="plot the curves here")
    p.add_argument("--force", action="store_true", help="replace --csv/--plot files")


def register(sub) -> None:
    """Add ``bode``, ``pzmap``, ``loop``, ``phase`` and ``examples`` to ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> parser.parse_args(["bode", "k.net", "--from", "F1", "--to", "x(mid)"]).to
    'x(mid)'
    """
    for name, run, what in (("bode", cmd_bode, "Bode plot (gain and phase) of OUT/SRC"),
                            ("pzmap", cmd_pzmap, "poles and zeros of OUT/SRC")):
        p = sub.add_parser(name, help=what)
        p.add_argument("file")
        p.add_argument("--from", dest="source", required=True, metavar="SRC")
        p.add_argument("--to", required=True, metavar="OUT")
        _common(p)
        p.set_defaults(run=run)
    p = sub.add_parser("loop", help="hysteresis loop of OUT against a periodic load")
    p.add_argument("file")
    p.add_argument("--to", required=True, metavar="OUT", help="e.g. 'x(top)'")
    p.add_argument("--input-csv", required=True, metavar="SRC=PATH",
                   help="the periodic load of source SRC (one period, units in its header)")
    p.add_argument("--units", choices=("si", "paper"), default="si",
                   help="si: m and N; paper: the seed paper's reading (load in klbf, "
                   "displacement in inches x85)")
    _common(p)
    p.set_defaults(run=cmd_loop)
    p = sub.add_parser("examples", help="copy the shipped example netlists and data into DIR")
    p.add_argument("folder", metavar="DIR", help="created if missing")
    p.add_argument("--force", action="store_true", help="replace files that exist")
    p.set_defaults(run=cmd_examples)
    p = sub.add_parser("phase", help="phase portrait (x against v) of a mechanical node from "
                       "the netlist's .ic start (rest without one)")
    p.add_argument("file")
    p.add_argument("--node", required=True, help="the node, e.g. top")
    p.add_argument("--t-end", type=positive_number, required=True, metavar="T",
                   help="simulated time [s]")
    p.add_argument("--dt", type=positive_number, metavar="DT", help="time step [s] (T/2000)")
    _common(p)
    p.set_defaults(run=cmd_phase)
