"""The symbolic subcommands of ``ve-circuits``: ``ss``, ``tf`` and ``compare``.

``cli/app.py`` calls :func:`register` on its subparsers.  Exit status: 0 success,
1 ``compare`` found the models not equivalent, 2 bad input (``cli.app.main``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

from ve_circuits.cli.common import (
    EXIT_FAIL,
    EXIT_OK,
    UsageError,
    add_param_option,
    check_span,
    load,
)

__all__ = ["EXACT_NUMERIC_MAX_ORDER", "NESTED_ABOVE_TERMS", "cmd_compare", "cmd_ss", "cmd_tf",
           "register"]


def _symbolic_budget(args: argparse.Namespace, what: str):
    """The ``--time-limit`` budget of a symbolic (not --numeric) ss or tf."""
    from ve_circuits.budget import time_budget

    if args.numeric or not args.time_limit:
        return time_budget(None, what=what, advice="")
    return time_budget(args.time_limit, what=what, advice=(
        "too large to simplify symbolically; use --numeric (the .param values, or --param "
        "N=V for each), or a longer --time-limit"))


def _at(args: argparse.Namespace, netlist):
    """``--at``: the netlist linearised about its equilibrium or the given point, and the
    notes that say so (printed on stdout for text, on stderr for --json/--latex, whose
    documents carry them too: :func:`_with_notes`; ``--steps`` text: by the derivation,
    first); without it, the netlist itself and no notes."""
    if args.at is None:
        return netlist, []
    from ve_circuits.cli.common import parse_pairs
    from ve_circuits.timedomain.linearise import linearised

    given = [] if args.at == ["equilibrium"] else args.at
    pairs = parse_pairs(given, "--at", example="x(K1)=0.01", form="QUANTITY=VALUE")
    numbers = {}
    for name, text in pairs.items():
        try:
            numbers[name] = float(text)
        except ValueError:
            raise UsageError(f"--at {name}={text}: expected a number (SI units)") from None
    linear, notes = linearised(netlist, at=numbers or None)
    if getattr(args, "steps", False) and not args.latex:
        return linear, notes  # the derivation's text states them first
    stream = sys.stderr if (args.json or args.latex) else sys.stdout
    for note in notes:
        print(note, file=stream)
    return linear, notes


def _with_notes(document, notes: Sequence[str], *, latex: bool = False):
    """A --json object (or list of them) with ``"linearised"``: the --at notes; a --latex
    document with them as comment lines first (the network it states is the small-signal
    one, and the file says so wherever it goes)."""
    if not notes:
        return document
    if latex:
        return "".join(f"% {note}\n" for note in notes) + document
    for obj in document if isinstance(document, list) else [document]:
        obj["linearised"] = list(notes)
    return document


def cmd_ss(args: argparse.Namespace) -> int:
    from ve_circuits.analysis.report import state_space_json, state_space_latex, state_space_text
    from ve_circuits.analysis.statespace import state_space

    netlist, notes = _at(args, load(args.file, args.param, numeric=args.numeric))
    if args.numeric:
        check_span(netlist, args.param)
    if args.steps:  # the derivation, ending in the matrices printed below (cli/teach.py)
        from ve_circuits.budget import time_budget
        from ve_circuits.cli.teach import print_steps

        with time_budget(args.time_limit, what="the step-by-step derivation", advice=(
                "too large to derive by hand; use 'ss --numeric', or a longer --time-limit")):
            return print_steps(netlist, args.to, latex=args.latex, json=args.json,
                               notes=tuple(notes))
    if args.numeric and not (args.json or args.latex):
        from ve_circuits.analysis.report import numeric_state_space_text
        from ve_circuits.analysis.statespace import numeric_state_space

        nss = numeric_state_space(netlist, outputs=args.to)
        if len(nss.states) > EXACT_NUMERIC_MAX_ORDER:
            print(numeric_state_space_text(nss))
            return EXIT_OK
    with _symbolic_budget(args, "the symbolic state space"):
        ss = state_space(netlist, outputs=args.to)
    if args.json:
        print(json.dumps(_with_notes(state_space_json(ss), notes), indent=2))
    elif args.latex:
        print(_with_notes(state_space_latex(ss), notes, latex=True))
    else:
        print(state_space_text(ss))
    return EXIT_OK


#: ``tf --numeric`` prints the factored form (no expanded coefficients) above this order.
EXACT_NUMERIC_MAX_ORDER = 60


def _complex_list(values) -> str:
    return ", ".join(f"{complex(v):.6g}" for v in values) or "none"


def _check_finite_roots(factors: Sequence[object]) -> None:
    """NaN or inf in printed poles or zeros is an error, never printed."""
    import numpy as np

    from ve_circuits.errors import NumericalError

    for f in factors:
        for what in ("poles", "zeros"):
            values = getattr(f, what)
            roots = np.asarray(values if values is not None else [], dtype=complex)
            if roots.size and not np.all(np.isfinite(roots)):
                raise NumericalError(f"the {what} of {f.output}/{f.input} are not finite in "
                                     "floating point (coefficients out of range); nothing "
                                     "printed")


def cmd_tf(args: argparse.Namespace) -> int:
    from ve_circuits.analysis.dcgain import dc_gain_text
    from ve_circuits.analysis.laplace import numeric_factors_all, transfer_function
    from ve_circuits.analysis.report import factored_text, tf_json, tf_latex_block, tf_text

    netlist, notes = _at(args, load(args.file, args.param, numeric=args.numeric))
    if args.numeric and not args.expand:
        factors = numeric_factors_all(netlist, args.source, args.to)
        _check_finite_roots(factors)
        if any(f.order > EXACT_NUMERIC_MAX_ORDER for f in factors):
            return _print_factored(factors, as_json=args.json, text=factored_text)
    nested = {} if args.expand or args.numeric else _nested_forms(args, netlist)
    if nested:
        return _print_nested(args, netlist, nested)
    with _symbolic_budget(args, "the symbolic transfer function"):
        results = [transfer_function(netlist, args.source, out) for out in args.to]
    numeric = all(not tf.parameters for tf in results)
    factors = numeric_factors_all(netlist, args.source, [tf.output for tf in results], degrees=[
        (len(tf.num_coeffs) - 1, len(tf.den_coeffs) - 1) for tf in results]) if numeric else []
    _check_finite_roots(factors)
    if args.json:
        objs = []
        for i, tf in enumerate(results):
            obj = tf_json(tf)
            if numeric:
                obj.update(_factors_json(factors[i]))
            obj["dc_gain"] = dc_gain_text(tf)
            objs.append(obj)
        print(json.dumps(_with_notes(objs[0] if len(objs) == 1 else objs, notes), indent=2))
        return EXIT_OK
    for i, tf in enumerate(results):
        if args.latex:  # one align* block: valid for pdflatex and MathJax (no plain lines)
            print(_with_notes(tf_latex_block(tf, poles=factors[i].poles if numeric else None,
                                             zeros=factors[i].zeros if numeric else None),
                              notes if i == 0 else [], latex=True))
            continue
        print(tf_text(tf))
        if numeric:
            print(f"  poles: {_complex_list(factors[i].poles)}")
            print(f"  zeros: {_complex_list(factors[i].zeros)}")
        print(f"  DC gain: {dc_gain_text(tf)}")  # exact, in the parameters too
    return EXIT_OK


#: A symbolic ``tf`` whose expanded form has more terms than this prints the nested
#: (continuant) form of a ladder or chain instead; ``--expand`` forces the expanded one.
NESTED_ABOVE_TERMS = 1000


def _nested_forms(args: argparse.Namespace, netlist) -> dict:
    """The outputs (by position) whose nested form is printed: ladders or chains with
    symbolic parameters and more than :data:`NESTED_ABOVE_TERMS` expanded terms."""
    from ve_circuits.analysis.laplace import ladder_form
    from ve_circuits.analysis.statespace import s

    out = {}
    with _symbolic_budget(args, "the nested transfer function"):
        for i, name in enumerate(args.to):
            form = ladder_form(netlist, args.source, name)
            if form is None:
                continue  # not a ladder or chain: the general route, expanded
            symbols = set().union(*(a.free_symbols for a in (*form.diagonal, *form.couplings)))
            if not symbols - {s}:
                continue  # numbers only: the expanded coefficients are the short form
            size = form.term_bound if form.expanded_terms is None else form.expanded_terms
            if size > NESTED_ABOVE_TERMS:
                out[i] = form
    return out


def _print_nested(args: argparse.Namespace, netlist, nested: dict) -> int:
    """Print every output: the nested form where it is in ``nested``, else expanded."""
    from ve_circuits.analysis.laplace import transfer_function
    from ve_circuits.analysis.report import (
        ladder_json,
        ladder_latex,
        ladder_text,
        tf_json,
        tf_latex_block,
        tf_text,
    )

    objs = []
    for i, name in enumerate(args.to):
        form = nested.get(i)
        if form is None:
            with _symbolic_budget(args, "the symbolic transfer function"):
                tf = transfer_function(netlist, args.source, name)
            obj, text = tf_json(tf), (tf_latex_block(tf) if args.latex else tf_text(tf))
        else:
            obj, text = ladder_json(form), (ladder_latex(form) if args.latex else ladder_text(form))
        objs.append(obj)
        if not args.json:
            print(text)
    if args.json:
        print(json.dumps(objs[0] if len(objs) == 1 else objs, indent=2))
    return EXIT_OK


def _pairs(values) -> list[list[float]] | None:
    return None if values is None else [[float(z.real), float(z.imag)] for z in values]


def _factors_json(f) -> dict:
    return {"poles": _pairs(f.poles), "zeros": _pairs(f.zeros)}


def _print_factored(factors, *, as_json: bool, text) -> int:
    from ve_circuits.analysis.dcgain import dc_gain_text

    if as_json:  # an infinite gain as its text: JSON has no inf
        objs = [{"from": f.input, "to": f.output, "factored": True, "order": f.order,
                 **_factors_json(f), "dc_gain": f.dc_gain if math.isfinite(f.dc_gain)
                 else dc_gain_text(f)} for f in factors]
        print(json.dumps(objs[0] if len(objs) == 1 else objs, indent=2))
        return EXIT_OK
    for f in factors:
        print(text(f))
        print(f"  poles: {_complex_list(f.poles)}")
        zeros = ("not computed (order above the QZ limit; --expand for exact coefficients)"
                 if f.zeros is None else _complex_list(f.zeros))
        print(f"  zeros: {zeros}")
        print(f"  DC gain: {dc_gain_text(f)}")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    from ve_circuits.analysis.handmodel import compare, read_hand_model

    netlist = load(args.netlist, args.param)
    check_span(netlist, args.param)
    hand = read_hand_model(args.handfile)
    result = compare(netlist, hand)
    if args.json:
        print(json.dumps({
            "equivalent": result.equivalent,
            "netlist_tf": {"num": str(result.netlist_tf.num), "den": str(result.netlist_tf.den)},
            "hand_tf": {"num": str(result.hand_tf.num), "den": str(result.hand_tf.den)},
            "netlist_states": list(result.netlist_states),
            "hand_states": list(result.hand_states),
            "transformation": None if result.transformation is None
            else [[str(x) for x in result.transformation.row(i)]
                  for i in range(result.transformation.shape[0])],
            "differences": [{"coefficient": d.where, "netlist": str(d.netlist),
                             "hand": str(d.hand), "difference": str(d.difference)}
                            for d in result.differences],
            "notes": list(result.notes),
        }, indent=2))
    else:
        print(result.report())
    return EXIT_OK if result.equivalent else EXIT_FAIL


def _add_time_limit(parser: argparse.ArgumentParser) -> None:
    from ve_circuits.budget import SYMBOLIC_BUDGET
    from ve_circuits.cli.common import TIME_LIMIT_TEXT, time_limit

    parser.add_argument("--time-limit", type=time_limit, metavar="S",
                        default=SYMBOLIC_BUDGET,
                        help=f"seconds allowed for symbolic algebra, {TIME_LIMIT_TEXT} (default "
                        f"{SYMBOLIC_BUDGET:g}; not used with --numeric)")


def _add_at(p) -> None:
    p.add_argument("--at", action="append", metavar="equilibrium|NAME=VALUE",
                   help="linearise the smooth nonlinear elements: 'equilibrium' (found from the "
                   "netlist, sources at their DC values) or each element's point, e.g. "
                   "'x(K1)=0.01' (repeatable; docs/nonlinear.md)")


def register(sub) -> None:
    """Add the ``ss``, ``tf`` and ``compare`` subcommands."""
    p = sub.add_parser("ss", help="symbolic state space")
    p.add_argument("file")
    p.add_argument("--to", action="append", metavar="OUT",
                   help="output, e.g. 'x(mid)' or 'f(K1)' (repeatable; default: node velocities)")
    add_param_option(p)
    p.add_argument("--numeric", action="store_true", help="use the .param values for all")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true")
    fmt.add_argument("--latex", action="store_true")
    p.add_argument("--steps", action="store_true",
                   help="the derivation step by step: tree, laws, KCL/KVL, elimination, A B C D")
    _add_at(p)
    _add_time_limit(p)
    p.set_defaults(run=cmd_ss)

    p = sub.add_parser("tf", help="exact transfer function")
    p.add_argument("file")
    p.add_argument("--from", dest="source", required=True, metavar="SRC", help="source element")
    p.add_argument("--to", action="append", required=True, metavar="OUT", help="output")
    add_param_option(p)
    p.add_argument("--numeric", action="store_true",
                   help="use the .param values for all (prints poles, zeros, DC gain from the "
                   "eigenvalues of the minimal realisation; above "
                   f"{EXACT_NUMERIC_MAX_ORDER} states the factored form only)")
    p.add_argument("--expand", action="store_true",
                   help="the expanded form at any size: with --numeric the exact coefficients; "
                   "without, the expanded polynomials of a ladder or chain whose nested "
                   f"(continuant) form is printed above {NESTED_ABOVE_TERMS} terms")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true")
    fmt.add_argument("--latex", action="store_true")
    _add_at(p)
    _add_time_limit(p)
    p.set_defaults(run=cmd_tf)

    p = sub.add_parser("compare", help="compare a netlist with a hand-derived model (TOML)")
    p.add_argument("netlist")
    p.add_argument("handfile")
    add_param_option(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_compare)
