"""The ``fit`` subcommand of ``ve-circuits``: fit a netlist to dynamometer cards.

``cli.py`` calls :func:`register` on its subparsers.  Exit status: 0 success;
2 bad input (a bad card, an unknown parameter: ``FILE:LINE: error: ...``);
with a folder of cards, 2 if any card failed (its row carries the error).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import io
import json
import math
import os
import sys
from pathlib import Path

from ve_circuits.cli.common import (
    EXIT_OK,
    EXIT_USAGE,
    distinct_outputs,
    finite_number,
    output_target,
    parse_pairs,
    positive_number,
    save_figure,
    whole_number,
    write_output,
)
from ve_circuits.errors import AnalysisError, VeCircuitsError

__all__ = ["cmd_fit", "register"]



def _names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]




def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise AnalysisError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise AnalysisError(f"{what}: {text!r} is not finite")
    return value


def _bounds(items: list[str] | None) -> dict[str, tuple[float, float]]:
    out = {}
    for name, text in parse_pairs(items, "--bounds", example="m=0.1:10").items():
        low, sep, high = text.partition(":")
        if not sep:
            raise AnalysisError(f"--bounds {name}={text}: expected NAME=LOW:HIGH, e.g. m=0.1:10")
        out[name] = (_number(low, f"--bounds {name}"),
                     math.inf if high.strip() in ("inf", "") else _number(high, f"--bounds {name}"))
    return out


def _options(args: argparse.Namespace) -> dict[str, object]:
    """Everything a worker needs, as plain data (picklable)."""
    return {
        "netlist": args.netlist, "params": parse_pairs(args.param, "--param", example="m=2"),
        "free": _names(args.fit), "scale": args.scale, "scale_value": args.scale_value,
        "origin": not args.no_origin, "origin_value": args.origin_value,
        "fit_static": args.fit_static_load, "static_value": args.static_load,
        "output": args.to, "input": args.input,
        "start": parse_pairs(args.start, "--start", example="m=2"),
        "bounds": _bounds(args.bounds), "starts": args.starts, "seed": args.seed,
        "confidence": args.confidence, "errors": args.errors,
        "position_unit": args.position_unit, "load_unit": args.load_unit, "spm": args.spm,
        "compare": [_compare_spec(c, _names(args.fit)) for c in args.compare or []],
    }


def _compare_spec(text: str, default: list[str]) -> tuple[str, list[str]]:
    path, sep, params = text.rpartition(":")
    if sep and "/" not in params and "\\" not in params and path:
        return path, _names(params)
    return text, list(default)


def _fit_one(card_path: str, opts: dict[str, object]):
    """Fit one card (in a worker process or here); returns (result or comparison, card)."""
    from ve_circuits.netlist.parser import read_netlist
    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.fit import compare_models, fit_card

    card = read_card(card_path, position_unit=opts["position_unit"],
                     load_unit=opts["load_unit"], spm=opts["spm"])
    net = read_netlist(opts["netlist"])
    static = float(opts["static_value"]) * card.load_factor
    origin = float(opts["origin_value"]) * card.position_factor
    values = {k: _number(v, f"--param {k}") for k, v in opts["params"].items()}
    if values:
        try:
            net = net.with_values(values)
        except KeyError as err:
            raise AnalysisError(str(err.args[0])) from None
    common = {"fit_scale": opts["scale"], "scale": opts["scale_value"],
              "fit_origin": opts["origin"], "origin": origin,
              "fit_static_load": opts["fit_static"], "static_load": static,
              "seed": opts["seed"], "confidence": opts["confidence"], "errors": opts["errors"]}
    if opts["compare"]:
        models = [(Path(opts["netlist"]).stem, net, opts["free"])]
        for path, free in opts["compare"]:
            models.append((Path(path).stem, read_netlist(path), free))
        return compare_models(card, models, n_starts=max(opts["starts"], 4), **common), card
    start = {k: _number(v, f"--start {k}") for k, v in opts["start"].items()}
    result = fit_card(net, card, free=opts["free"], output=opts["output"],
                      source=opts["input"], start=start, bounds=opts["bounds"],
                      n_starts=opts["starts"], **common)
    return result, card


def _row(path: str, result) -> dict[str, object]:
    row: dict[str, object] = {"card": path, "error": ""}
    row.update({"nrmse": result.nrmse, "r2": result.r2, "aic": result.aic,
                "identifiable": result.identifiable, "iterations": result.iterations,
                "seconds": round(result.seconds, 4)})
    for p in result.parameters:
        if p.free:
            row[p.name] = p.value
            row[f"{p.name}_stderr"] = p.stderr if math.isfinite(p.stderr) else ""
    row["verdict"] = " ".join(result.verdict.split())
    return row


def _worker(path: str, opts: dict[str, object]) -> dict[str, object]:
    try:
        result, _ = _fit_one(path, opts)
    except (VeCircuitsError, ValueError) as err:
        return {"card": path, "error": " ".join(str(err).split())}
    if not hasattr(result, "parameters"):  # a comparison: one row, best model
        result = result.rows[0].result
    return _row(path, result)




def _table(rows: list[dict[str, object]], *, as_json: bool) -> str:
    if as_json:
        return json.dumps(rows, indent=2) + "\n"
    fields: list[str] = []
    for row in rows:
        for key in row:
            if key not in fields:
                fields.append(key)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()




def cmd_fit(args: argparse.Namespace) -> int:
    """Fit one card (report, JSON, plot) or a folder of cards (one table)."""
    opts = _options(args)
    if not opts["free"] and not args.scale:
        print("ve-circuits: note: nothing free but the offsets (give --fit NAMES or --scale)",
              file=sys.stderr)
    card_path = Path(args.card)
    if card_path.is_dir():
        if args.plot:
            raise AnalysisError("--plot draws one card; give a card file, not a folder")
        paths = sorted(str(p) for p in card_path.glob("*.csv"))
        if not paths:
            raise AnalysisError(f"no *.csv cards in {card_path}")
        output_target(args.table, force=args.force)  # refuse early, before any fitting
        # Fail early (exit 2) on a netlist or option problem rather than once per card.
        from ve_circuits.netlist.parser import read_netlist
        from ve_circuits.wells.fit import PeriodicModel

        PeriodicModel(read_netlist(args.netlist), opts["free"], output=args.to,
                      source=args.input)
        workers = max(1, min(args.jobs or os.cpu_count() or 1, len(paths)))
        if workers == 1:
            rows = [_worker(p, opts) for p in paths]
        else:
            with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
                rows = list(pool.map(_worker, paths, [opts] * len(paths)))
        write_output(args.table, _table(rows, as_json=args.json), force=args.force)
        failed = [r for r in rows if r.get("error")]
        print(f"fitted {len(rows) - len(failed)} of {len(rows)} cards with {workers} "
              f"worker{'s' if workers > 1 else ''}", file=sys.stderr)
        return EXIT_USAGE if failed else EXIT_OK

    distinct_outputs(table=output_target(args.table, force=args.force),
                     plot=output_target(args.plot, force=args.force, plot=True))
    result, card = _fit_one(str(card_path), opts)
    comparison = None
    if hasattr(result, "rows"):
        comparison, result = result, result.rows[0].result
    if args.json:
        obj = comparison.to_json() if comparison is not None else result.to_json()
        text = json.dumps(obj, indent=2, allow_nan=False) + "\n"
    else:
        text = (comparison.table() + "\n\n" + "\n\n".join(r.result.report()
                                                          for r in comparison.rows)
                if comparison is not None else result.report()) + "\n"
    write_output(args.table, text, force=args.force)
    if args.plot:
        from ve_circuits.wells.fit_plots import fit_figure

        fitted = ([(r.name, r.result.position, r.result.residuals) for r in comparison.rows]
                  if comparison is not None
                  else [(Path(args.netlist).stem, result.position, result.residuals)])
        plot_path = save_figure(fit_figure(card, fitted), args.plot, force=args.force, dpi=110)
        print(f"wrote {plot_path}", file=sys.stderr)
    return EXIT_OK


def _probability(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}")
    return value








def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fit`` subcommand to ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["fit", "k.net", "--card", "c.csv", "--fit", "m,c0", "--scale"])
    >>> args.fit, args.scale, args.no_origin
    ('m,c0', True, False)
    """
    p = subparsers.add_parser(
        "fit", help="fit netlist parameters (and the scale factor) to dynamometer cards",
        description="Fit scale * x_top(t; load(t) - F_static) + x0 to a card's position, the "
        "model driven by the card's load (periodic steady state over the stroke).  Free "
        "netlist parameters are fitted in log space; scale, x0 and F_static by linear least "
        "squares inside (variable projection).  Prints values, standard errors, confidence "
        "intervals, correlations, NRMSE, R^2 and an identifiability verdict.  With a folder "
        "of cards, fits every *.csv in parallel and writes one table.")
    p.add_argument("netlist", metavar="NETLIST")
    p.add_argument("--card", required=True, metavar="CARD",
                   help="card CSV file, or a folder of *.csv cards")
    p.add_argument("--fit", default="", metavar="NAMES",
                   help="comma-separated netlist parameters to fit, e.g. m,c0,k0")
    p.add_argument("--scale", action="store_true", help="fit the displacement scale factor")
    p.add_argument("--scale-value", type=finite_number, default=1.0, metavar="S",
                   help="the scale factor when not fitted (default 1)")
    p.add_argument("--no-origin", action="store_true",
                   help="do not fit the position origin x0 (keep --origin)")
    p.add_argument("--origin", dest="origin_value", type=finite_number, default=0.0, metavar="X0",
                   help="position origin in the card's position unit when not fitted (default 0)")
    p.add_argument("--fit-static-load", action="store_true",
                   help="fit the static load F_static (identifiable only with --no-origin)")
    p.add_argument("--static-load", type=finite_number, default=0.0, metavar="F",
                   help="static load in the card's load unit when not fitted (default 0)")
    p.add_argument("--to", default="x(top)", metavar="OUT",
                   help="the model's position output (default x(top))")
    p.add_argument("--input", metavar="SRC", help="force source the load drives (default F1)")
    p.add_argument("--start", action="append", metavar="NAME=VALUE",
                   help="start value of a free parameter (default: its .param value)")
    p.add_argument("--bounds", action="append", metavar="NAME=LOW:HIGH",
                   help="bounds of a free parameter (default start/1e4 to start*1e4)")
    p.add_argument("--starts", type=whole_number, default=1, metavar="N",
                   help="number of starts (multi-start; default 1, 4 with --compare)")
    p.add_argument("--seed", type=int, default=0, help="seed of the multi-start draws")
    p.add_argument("--confidence", type=_probability, default=0.95, metavar="P",
                   help="confidence level of the intervals (default 0.95)")
    p.add_argument("--errors", choices=("ar1", "white"), default="ar1",
                   help="noise model of the standard errors (default ar1: inflated for "
                   "correlated residuals)")
    p.add_argument("--compare", action="append", metavar="NETLIST[:NAMES]",
                   help="also fit this netlist (its free parameters after ':', default the "
                   "--fit list) and compare the models (repeatable)")
    p.add_argument("--position-unit", metavar="UNIT",
                   help="position unit if the card does not declare it (m, mm, in, ft ...)")
    p.add_argument("--load-unit", metavar="UNIT",
                   help="load unit if the card does not declare it (N, kN, lbf, klbf)")
    p.add_argument("--spm", type=positive_number, metavar="SPM",
                   help="strokes per minute if the card does not declare them")
    p.add_argument("--plot", metavar="OUT.png", help="draw the measured and fitted card and "
                   "the residuals")
    p.add_argument("--json", action="store_true", help="JSON instead of text (or CSV table)")
    p.add_argument("--table", metavar="OUT", help="write the report or table here (default "
                   "stdout)")
    p.add_argument("--force", action="store_true", help="replace OUT files that exist")
    p.add_argument("--jobs", type=whole_number, metavar="N",
                   help="worker processes for a folder (default: all cores)")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="substitute a number for a fixed parameter (repeatable)")
    p.set_defaults(run=cmd_fit)
