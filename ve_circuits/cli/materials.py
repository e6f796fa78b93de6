"""The materials subcommands of ``ve-circuits``: ``material``, ``equivalent``, ``fit-material``.

``cli/app.py`` calls :func:`register` on its subparsers.  Exit status: 0
success; 1 for ``equivalent`` when no parameter map exists (a negative
verdict, with the reason); 2 bad input (``FILE:LINE: error: ...``).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from ve_circuits.cli.common import (
    EXIT_FAIL,
    EXIT_OK,
    UsageError,
    add_param_option,
    add_time_limit,
    check_span,
    distinct_outputs,
    load,
    output_target,
    parse_param_options,
    positive_number,
    random_seed,
    save_figure,
    write_output,
)
from ve_circuits.errors import AnalysisError

__all__ = ["cmd_equivalent", "cmd_fit_material", "cmd_master_curve", "cmd_material", "register"]


def _outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output that cannot be written or ``-o X --plot X``."""
    distinct_outputs(output=output_target(args.output, force=args.force),
                     plot=output_target(args.plot, force=args.force, plot=True))


def _save_figure(fig, path: str, *, force: bool) -> None:
    """Write a figure with the one writer (:func:`ve_circuits.safeio.save_plot`)."""
    target = output_target(path, force=force, plot=True)
    assert target is not None
    print(f"wrote {save_figure(fig, target, force=force, dpi=110)}", file=sys.stderr)


def _geometry(args: argparse.Namespace):
    from ve_circuits.materials.functions import Geometry

    if (args.area is None) != (args.length is None):
        raise AnalysisError("--area and --length go together (the modulus in Pa is "
                            "force/displacement x length/area)")
    return Geometry(args.area, args.length) if args.area is not None else None


def _shown(expr: object) -> object:
    """``expr`` with its floating-point numbers to 12 digits, for the report (sympy's own
    printing of an evaluated root carries 30)."""
    import sympy as sp

    if isinstance(expr, sp.Basic) and expr.atoms(sp.Float):
        return expr.xreplace({f: sp.Float(f, 12) for f in expr.atoms(sp.Float)})
    return expr


def _limit(value: object) -> str:
    """A limit modulus as text: ``unbounded`` where sympy has oo or zoo (a lone dashpot or a
    mass stiffens without limit as omega -> oo), never the symbol."""
    import sympy as sp

    if isinstance(value, sp.Basic) and value.has(sp.oo, -sp.oo, sp.zoo, sp.nan):
        return ("unbounded (no spring in series: the network stiffens without limit)"
                if value in (sp.oo, sp.zoo) else "undefined")
    return str(value)


def _material_text(mat) -> str:
    from ve_circuits.errors import AnalysisError as _Err

    unit = mat.unit
    inverse = "m/N" if unit == "N/m" else f"1/{unit}"
    p, q = mat.operator
    lines = [f"material functions of {mat.source} between {mat.port[0]} and {mat.port[1]}",
             f"  operator: P(s) sigma = Q(s) eps, order (deg P, deg Q) = {mat.order}",
             f"    P(s) = {p}", f"    Q(s) = {q}",
             f"  E(s) = Q/P = {mat.modulus}   [{unit}]"]
    for label, fn in (("G(t)", mat.relaxation), ("J(t)", mat.creep)):
        try:
            lines.append(f"  {label} = {_shown(fn())}   "
                         f"[{unit if label == 'G(t)' else inverse}]")
        except _Err as err:
            lines.append(f"  {label}: {err}")
    e1, e2 = mat.complex_modulus()
    lines += [f"  E'(omega)  = {e1}   [{unit}]", f"  E''(omega) = {e2}   [{unit}]",
              "  tan delta  = unbounded (E' = 0: the network stores no energy, a pure loss)"
              if e1 == 0 else f"  tan delta  = {mat.loss_tangent()}",
              f"  glassy modulus E(oo) = {_limit(mat.glassy_modulus)}   [{unit}]",
              f"  rubbery modulus E(0) = {_limit(mat.rubbery_modulus)}   [{unit}]"]
    for name, fn in (("relaxation", mat.relaxation_spectrum),
                     ("retardation", mat.retardation_spectrum)):
        try:
            spec = fn()
        except _Err as err:
            lines.append(f"  {name} spectrum: {err}")
            continue
        pairs = ", ".join(f"({_shown(tau)}, {_shown(wt)})" for tau, wt in zip(
            spec.times, spec.weights, strict=True)) or "none"
        extra = (f"E_e = {_shown(spec.constant)}, impulse eta = {_shown(spec.linear)}, "
                 f"inertia = {_shown(spec.inertia)}" if name == "relaxation" else
                 f"J_g = {_shown(spec.constant)}, 1/eta_f = {_shown(spec.linear)}")
        lines.append(f"  {name} spectrum (time [s], weight): {pairs}; {extra}")
    if unit == "N/m":
        lines.append("  units: 'modulus' is force/displacement (N/m), viscosities N*s/m; give "
                     "--area and --length for Pa")
    else:
        lines.append("  units: Pa (modulus = force/displacement x length/area)")
    return "\n".join(lines) + "\n"


def cmd_material(args: argparse.Namespace) -> int:
    """Material functions of a network between two port nodes."""
    _outputs(args)  # before sympy is imported
    from ve_circuits.materials.functions import check_material_size, material_functions

    netlist = load(args.netlist, args.param, numeric=args.numeric)
    check_material_size(netlist, limit=args.max_elements)
    check_span(netlist, args.param)
    mat = material_functions(netlist, args.port, geometry=_geometry(args))
    if args.plot and mat.symbols:  # refused before the report is written: how to give numbers
        names = ", ".join(sorted(map(str, mat.symbols)))
        raise AnalysisError(f"--plot needs numbers for {names}: add --numeric (the .param "
                            "values) or --param NAME=VALUE")
    if args.json:
        import sympy as sp

        e1, e2 = mat.complex_modulus()
        obj = {"source": mat.source, "port": list(mat.port), "unit": mat.unit,
               "P": str(mat.operator[0]), "Q": str(mat.operator[1]), "order": list(mat.order),
               "E(s)": str(mat.modulus), "E'": str(e1), "E''": str(e2),
               "glassy": _limit(mat.glassy_modulus), "rubbery": _limit(mat.rubbery_modulus)}
        for key, fn in (("G(t)", mat.relaxation), ("J(t)", mat.creep)):
            try:
                obj[key] = str(sp.sympify(fn()))
            except AnalysisError as err:
                obj[key] = None
                obj[f"{key} error"] = str(err)
        write_output(args.output, json.dumps(obj, indent=2) + "\n", force=args.force)
    else:
        write_output(args.output, _material_text(mat), force=args.force)
    if args.plot:
        from ve_circuits.materials.plots import material_figure

        _save_figure(material_figure(mat), args.plot, force=args.force)
    return EXIT_OK


def cmd_equivalent(args: argparse.Namespace) -> int:
    """The parameters of B that make it equivalent to A (exit 1 when none exist)."""
    from ve_circuits.materials.convert import ConversionError, equivalent
    from ve_circuits.materials.functions import check_material_size

    library = args.b.upper().startswith(("GMAXWELL", "GKELVIN")) and not Path(args.b).exists()
    if library and not re.fullmatch(r"(GMAXWELLF?|GKELVIN)[1-9][0-9]*", args.b.upper()):
        # bad input (exit 2), not the negative verdict "not equivalent" (exit 1)
        raise UsageError(f"B {args.b!r}: a library chain is GMAXWELLn, GMAXWELLFn (no spring "
                         "alone: a fluid) or GKELVINn with n a whole number >= 1 (e.g. "
                         "GKELVIN2), or give a netlist file")
    if library and args.port_b is not None:  # a library chain's ports are its own
        raise UsageError(f"--port-b {args.port_b!r} not used: the library chain {args.b} is "
                         "driven at its own ports a,0 (give a netlist file for B to choose)")
    a = load(args.a, args.param)
    check_material_size(a, limit=args.max_elements)
    b = args.b if library else load(args.b)
    try:
        eq = equivalent(a, b, port_a=args.port_a, port_b=args.port_b or "a,0")
    except ConversionError as err:
        print(f"ve-circuits: {err}", file=sys.stderr)
        return EXIT_FAIL
    text = eq.report()
    try:
        values = {sym: v for sym, v in a.defaults.items()}
        nums = eq.numbers(values)
        text += "\n  with the values of " + a.source + ": " + ", ".join(
            f"{k} = {v:.6g}" for k, v in nums.items())
    except ConversionError:
        pass
    if args.json:
        text = json.dumps({"a": eq.a, "b": eq.b, "method": eq.method,
                           "mapping": {k: str(v) for k, v in eq.mapping.items()}}, indent=2)
    write_output(None, text + "\n", force=False)
    return EXIT_OK


def _model(args: argparse.Namespace):
    """The network for ``--model``: a library name or a netlist file (``None`` for prony)."""
    from ve_circuits.materials.library import model_netlist
    from ve_circuits.netlist.parser import parse_netlist

    name = args.model
    if name.lower() == "prony":
        return None
    if Path(name).suffix in (".net", ".cir", ".sp") or Path(name).is_file():
        return load(name, args.param)
    try:
        text = model_netlist(name)
    except ValueError as err:
        raise AnalysisError(f"--model {name}: {err}; or 'prony', or a netlist file") from None
    network = parse_netlist(text, source=f"ve:models.lib {name.upper()}")
    values = parse_param_options(args.param)  # as for a netlist file: checked, then fixed
    if not values:
        return network
    try:
        return network.with_values(values)
    except KeyError as err:
        raise UsageError(f"--param: {err.args[0]}") from None


def cmd_fit_material(args: argparse.Namespace) -> int:
    """Fit a model to creep, relaxation or DMA data."""
    from ve_circuits.materials.data import read_material_data

    data = read_material_data(args.data)
    if (args.export is None) != (args.export_file is None):
        raise AnalysisError("--export FORMAT and --export-file PATH go together")
    distinct_outputs(output=output_target(args.output, force=args.force),
                     plot=output_target(args.plot, force=args.force, plot=True),
                     export=output_target(args.export_file, force=args.force))
    # the fit (sympy, scipy.optimize) is imported once the data and outputs are accepted
    from ve_circuits.materials.fit import fit_network, fit_prony

    network = _model(args)
    if network is None:
        arms: int | str = "auto" if args.arms == "auto" else _arms(args.arms)
        fit = fit_prony(data, arms=arms, seed=args.seed, fluid=args.fluid,
                        max_count=args.max_arms)
    else:
        if args.arms != "auto" or args.fluid or args.export:
            raise AnalysisError("--arms, --fluid and --export are for --model prony")
        free = [n.strip() for n in args.fit.split(",") if n.strip()] if args.fit else None
        label = network.title if not network.source.startswith("ve:") else \
            network.source.removeprefix("ve:models.lib ")
        fit = fit_network(data, network, free=free, port=args.port, seed=args.seed,
                          label=label)
    shift = _file_shift(data, args.export)
    text = json.dumps(fit.to_json(), indent=2, allow_nan=False) if args.json else fit.report()
    if shift is not None and not args.json:
        text += (f"\nshift function (from the file's comments): {shift.kind}, T_ref = "
                 f"{shift.reference:g} C, " + ", ".join(
                     f"{n} = {v:.6g}" for n, v in zip(shift.names, shift.values, strict=True)) +
                 ("; written with --export" if args.export not in (None, "netlist") else ""))
    write_output(args.output, text + "\n", force=args.force)
    if args.export:
        wlf = (shift.reference, *shift.values) if shift is not None else None
        write_output(args.export_file, _export_text(fit, args.export, shift=wlf),
                     force=args.force)
    if args.plot:
        from ve_circuits.materials.plots import fit_figure

        _save_figure(fit_figure(fit), args.plot, force=args.force)
    return EXIT_OK


def _file_shift(data, fmt: str | None):
    """The shift function a master-curve file carries (``master-curve --out``), or None; an
    FE export of one that is not WLF is refused (the blocks are written with WLF only)."""
    from ve_circuits.materials.tts import read_shift

    try:
        shift = read_shift(data.notes)
    except AnalysisError as err:
        raise AnalysisError(f"{data.source}: {err}") from None
    if shift is not None and fmt not in (None, "netlist") and shift.kind != "WLF":
        raise AnalysisError(
            f"{data.source}: its shift function is {shift.kind}; --export {fmt} writes a WLF "
            "shift only (Abaqus *TRS, ANSYS TB,SHIFT, LS-DYNA comment): rebuild the master "
            "curve with --shift wlf")
    return shift


def _export_text(fit, fmt: str, *, shift=None) -> str:
    """The fitted series in an FE program's syntax (creep fits converted to relaxation)."""
    from ve_circuits.materials.export import write_prony
    from ve_circuits.materials.interconvert import Kelvin, relaxation_of

    if fmt == "netlist":
        return fit.netlist()
    v, n = fit.values, fit.arms
    if fit.data.kind == "creep":
        prony = relaxation_of(Kelvin(1 / v["E0"], tuple(1 / v[f"E{i}"] for i in range(1, n + 1)),
                                     tuple(v[f"lambda{i}"] for i in range(1, n + 1))))
        einf, moduli, times = prony.einf, prony.moduli, prony.times
    else:
        einf = v.get("Einf", 0.0)
        moduli = tuple(v[f"E{i}"] for i in range(1, n + 1))
        times = tuple(v[f"tau{i}"] for i in range(1, n + 1))
    return write_prony(fmt, einf, moduli, times, shift=shift,
                       title=f"{fit.model} of {fit.data.source}")


def cmd_master_curve(args: argparse.Namespace) -> int:
    """Shift multi-temperature sweeps onto a master curve; fit the shift function."""
    from ve_circuits.materials.tts import (
        fit_shift,
        master_curve_text,
        nearest_reference,
        read_sweeps,
        shift_factors,
    )

    distinct_outputs(output=output_target(args.output, force=args.force),
                     out=output_target(args.out, force=args.force),
                     plot=output_target(args.plot, force=args.force, plot=True))
    domain, sweeps = read_sweeps(args.sweeps)
    try:
        reference = nearest_reference(sweeps, args.tref)
        shifts = shift_factors(sweeps, reference=reference, domain=domain)
        fit = fit_shift(shifts, args.shift, degree=args.degree)
    except AnalysisError as err:
        raise AnalysisError(f"{args.sweeps}: {err}") from None
    if args.json:
        text = json.dumps(_master_json(args, shifts, fit), indent=2, allow_nan=False) + "\n"
    else:
        text = _master_text(args, sweeps, shifts, fit)
    write_output(args.output, text, force=args.force)
    if args.out:
        write_output(args.out, master_curve_text(sweeps, shifts, fit, source=args.sweeps),
                     force=args.force)
    if args.plot:
        from ve_circuits.materials.plots import master_curve_figure

        _save_figure(master_curve_figure(sweeps, shifts, fit), args.plot, force=args.force)
    return EXIT_OK


def _master_text(args: argparse.Namespace, sweeps, shifts, fit) -> str:
    what = "relaxation G(t)" if shifts.domain == "time" else "storage and loss E'(w), E''(w)"
    lines = [f"master curve of {args.sweeps}: {len(sweeps)} {what} sweeps, "
             f"{shifts.temperatures.min():g} to {shifts.temperatures.max():g} C",
             f"reference temperature {shifts.reference:.6g} C (the sweep nearest --tref "
             f"{args.tref:g} C)",
             "T [C]        log10 a_T    std. error   (a_T > 1 below the reference: slower)"]
    for temp, la, se in zip(shifts.temperatures, shifts.log_at, shifts.stderr, strict=True):
        lines.append(f"{temp:9.4g}   {la:10.4f}   {se:10.3g}")
    span = float(shifts.log_at.max() - shifts.log_at.min())
    lines.append(f"span of the shifts: {span:.3g} decades")
    form = {"WLF": "log10 a_T = -C1 (T - T_ref)/(C2 + T - T_ref)",
            "Arrhenius": "log10 a_T = Ea/(R ln 10) (1/T - 1/T_ref), T in K",
            "polynomial": "log10 a_T = sum c_k (T - T_ref)^k"}[fit.kind]
    units = {"C2": "C", "Ea": "J/mol"}
    lines.append(f"{fit.kind} shift function, {form}, T_ref = {fit.reference:.6g} C:")
    for name, value, se in zip(fit.names, fit.values, fit.stderr, strict=True):
        unit = units.get(name, f"C^-{name[1:]}" if name.startswith("c") else "")
        lines.append(f"  {name:4s} = {value:12.6g} +- {se:.3g} {unit}".rstrip())
    lines.append(f"  chi-square per degree of freedom {fit.misfit:.3g}")
    if fit.note:
        lines.append(f"  Note: {fit.note}.")
    lines.append("(standard errors: each shift's from its overlap fit, added in quadrature from "
                 "the reference; the correlation of the summed shifts is not carried)")
    return "\n".join(lines) + "\n"


def _master_json(args: argparse.Namespace, shifts, fit) -> dict:
    return {"source": args.sweeps, "domain": shifts.domain, "reference_C": shifts.reference,
            "temperatures_C": shifts.temperatures.tolist(), "log10_aT": shifts.log_at.tolist(),
            "stderr": shifts.stderr.tolist(),
            "shift": {"kind": fit.kind, "names": list(fit.names), "values": list(fit.values),
                      "stderr": list(fit.stderr), "chi2_per_dof": fit.misfit,
                      "note": fit.note}}


def _temperature(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a temperature in C, got {text!r}") from None
    if not math.isfinite(value) or not -273.15 < value < 1e4:
        raise argparse.ArgumentTypeError(f"expected a temperature above -273.15 C, got {text}")
    return value


def _degree(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 6:
        raise argparse.ArgumentTypeError(f"expected 1..6, got {value}")
    return value


def _max_elements(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 100000:
        raise argparse.ArgumentTypeError(f"expected 1..100000, got {value}")
    return value


def _max_arms(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 2000:
        raise argparse.ArgumentTypeError(f"expected 1..2000 (the arm budget), got {value}")
    return value


def _arms(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise AnalysisError(f"--arms {text!r}: expected a whole number or 'auto'") from None
    if value < 1:
        raise AnalysisError(f"--arms {text!r}: expected at least 1")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``material``, ``equivalent``, ``fit-material`` and ``master-curve`` to
    ``ve-circuits``' subparsers.

    >>> parser = argparse.ArgumentParser(prog="ve-circuits")
    >>> register(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["fit-material", "d.csv", "--model", "zener"])
    >>> args.model, args.arms, args.port
    ('zener', 'auto', 'a,0')
    """
    p = subparsers.add_parser(
        "material", help="material functions of a network: operator, G(t), J(t), E*, spectra",
        description="Exact material functions of the network between two port nodes: the "
        "operator P(s) sigma = Q(s) eps, relaxation modulus G(t), creep compliance J(t), "
        "E'(omega), E''(omega), tan delta, spectra and limits. 'Modulus' is force/displacement "
        "(N/m) unless --area and --length are given (then Pa).")
    p.add_argument("netlist", metavar="FILE")
    p.add_argument("--port", required=True, metavar="A,B", help="the two port nodes, e.g. a,0")
    add_param_option(p)
    p.add_argument("--numeric", action="store_true", help="use the .param numbers")
    p.add_argument("--area", type=positive_number, metavar="M2", help="specimen area [m^2]")
    p.add_argument("--length", type=positive_number, metavar="M", help="specimen length [m]")
    p.add_argument("--json", action="store_true")
    p.add_argument("-o", "--output", metavar="OUT", help="write the report here (default stdout)")
    p.add_argument("--plot", metavar="OUT.png", help="J, G, E', E'', tan delta (numeric only)")
    p.add_argument("--max-elements", type=_max_elements, default=120, metavar="N",
                   help="budget: springs, dashpots and masses in the network (default 120)")
    p.add_argument("--force", action="store_true", help="overwrite output files")
    p.set_defaults(run=cmd_material)

    p = subparsers.add_parser(
        "equivalent", help="parameters making network B equivalent to network A",
        description="Solve for B's parameters so that B has A's material functions (same "
        "operator). B is a netlist or a library chain GMAXWELLn / GKELVINn (partial "
        "fractions). Exit 1, with the reason, when no map exists.")
    p.add_argument("a", metavar="A.net")
    p.add_argument("b", metavar="B.net|GMAXWELLn|GKELVINn")
    p.add_argument("--port-a", default="a,0", metavar="A,B", help="ports of A (default a,0)")
    p.add_argument("--port-b", metavar="A,B", help="ports of B when it is a netlist file "
                   "(default a,0; a library chain has its own)")
    p.add_argument("--max-elements", type=_max_elements, default=120, metavar="N",
                   help="budget: springs, dashpots and masses in the network (default 120)")
    add_param_option(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_equivalent)

    p = subparsers.add_parser(
        "fit-material", help="fit a model to creep, relaxation or DMA data (CSV with units)",
        description="Fit a library model (spring, dashpot, kelvin, maxwell, zener, pth, "
        "burgers, gmaxwellN, gkelvinN), a netlist, or a Prony series (--model prony, arms by "
        "BIC) to material data; values, intervals, identifiability verdict.")
    p.add_argument("data", metavar="DATA.csv")
    p.add_argument("--model", required=True, metavar="NAME|FILE.net|prony")
    p.add_argument("--arms", default="auto", metavar="N|auto", help="Prony arms (default auto)")
    p.add_argument("--fluid", action="store_true",
                   help="Prony series without an equilibrium modulus (relaxation, DMA)")
    p.add_argument("--max-arms", type=_max_arms, default=200, metavar="N",
                   help="the arm budget: more arms are refused, an automatic choice it stops "
                   "is said to be capped (default 200)")
    p.add_argument("--export", choices=["abaqus", "ansys", "lsdyna", "csv", "netlist"],
                   help="write the Prony series for an FE program (normalised g_i, tau_i) or "
                   "as a netlist; needs --export-file")
    p.add_argument("--export-file", metavar="PATH", help="where --export writes")
    p.add_argument("--fit", metavar="P1,P2", help="parameters to fit (default all)")
    p.add_argument("--port", default="a,0", metavar="A,B", help="model port (default a,0)")
    add_param_option(p)
    p.add_argument("--seed", type=random_seed, default=0, help="random starts seed (default 0)")
    p.add_argument("--json", action="store_true")
    p.add_argument("-o", "--output", metavar="OUT", help="write the report here (default stdout)")
    p.add_argument("--plot", metavar="OUT.png", help="data and fitted model")
    p.add_argument("--force", action="store_true", help="overwrite output files")
    p.set_defaults(run=cmd_fit_material)
    _register_master_curve(subparsers)


def _register_master_curve(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "master-curve", help="shift sweeps at several temperatures onto a master curve (TTS)",
        description="Time-temperature superposition: read relaxation or DMA sweeps at several "
        "temperatures (one CSV with a 'temperature [C]' column, optionally 'set', or a folder "
        "of CSV files each with a '# T = ... C' comment), find each sweep's shift factor "
        "log10 a_T with its standard error, fit a shift function (WLF, Arrhenius or "
        "polynomial) with uncertainty, and write the shifted master curve (SI units, the "
        "shift function in a comment: fit-material --export writes it).")
    p.add_argument("sweeps", metavar="SWEEPS.csv|FOLDER")
    p.add_argument("--tref", type=_temperature, required=True, metavar="T",
                   help="reference temperature [C]: the sweep within 1 C of it")
    p.add_argument("--shift", choices=["wlf", "arrhenius", "poly"], default="wlf",
                   help="shift function to fit (default wlf)")
    p.add_argument("--degree", type=_degree, default=3, metavar="N",
                   help="degree of --shift poly (1..6, default 3)")
    p.add_argument("--out", metavar="MASTER.csv",
                   help="write the shifted master curve (a fit-material data file)")
    p.add_argument("--json", action="store_true")
    p.add_argument("-o", "--output", metavar="OUT", help="write the report here (default stdout)")
    p.add_argument("--plot", metavar="OUT.png", help="raw and shifted sweeps, log10 a_T(T)")
    p.add_argument("--force", action="store_true", help="overwrite output files")
    add_time_limit(p, cmd_master_curve, what="the master curve",
                   advice="fewer sweeps or points, or a polynomial shift of lower --degree")
