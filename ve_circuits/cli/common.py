"""What every ``ve-circuits`` subcommand shares: loading netlists with ``--param``,
``NAME=VALUE`` options, argument types, and writing files without overwriting
a user's file unasked.
"""

from __future__ import annotations

import argparse
import contextvars
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ve_circuits.errors import OutputFileError, VeCircuitsError
from ve_circuits.safeio import check_target, final_plot_path, save_plot, write_atomic

if TYPE_CHECKING:  # the parser needs sympy: imported when a netlist is read, not for --help
    from ve_circuits.netlist.parser import Netlist

__all__ = [
    "EXIT_FAIL",
    "EXIT_OK",
    "EXIT_USAGE",
    "GRADE",
    "INCLUDE_ROOT",
    "LEAKAGE",
    "PUMP_SIZE",
    "SERVICE_FACTOR",
    "TIME_LIMIT_TEXT",
    "TV_LEAK",
    "WELL_INPUTS",
    "UsageError",
    "add_include_root",
    "add_param_option",
    "add_survey_options",
    "add_time_limit",
    "bounded_number",
    "check_span",
    "distinct_outputs",
    "existing_folder",
    "finite_number",
    "friction_coefficient",
    "initial_numbers",
    "library_check",
    "load",
    "output_target",
    "parse_pairs",
    "parse_param_options",
    "positive_number",
    "random_seed",
    "save_figure",
    "survey_from",
    "time_limit",
    "whole_number",
    "write_output",
]

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2


class UsageError(VeCircuitsError, ValueError):
    """Bad command-line arguments (exit 2)."""


def parse_pairs(items: Sequence[str] | None, option: str, *, example: str = "NAME=VALUE",
                form: str = "NAME=VALUE") -> dict[str, str]:
    """``["F1=SIN(0 1 2)"]`` -> ``{"F1": "SIN(0 1 2)"}``; values are parsed later, safely.

    >>> parse_pairs(["m=2", "k = 4k"], "--param")
    {'m': '2', 'k': '4k'}
    """
    out: dict[str, str] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise UsageError(f"{option} {item!r}: expected {form}, e.g. {option} {example}")
        out[name.strip()] = value.strip()
    return out



def initial_numbers(items: Sequence[str] | None) -> dict[str, float]:
    """``--ic NAME=VALUE`` pairs as finite numbers in SI units (the nonlinear engines').

    >>> initial_numbers(["x(K1)=0.1"])
    {'x(K1)': 0.1}
    >>> initial_numbers(["x(K1)=nan"])
    Traceback (most recent call last):
    ...
    ve_circuits.cli.common.UsageError: --ic x(K1)=nan: expected a finite number
    """
    numbers = {}
    for name, text in parse_pairs(items, "--ic", example="x(K1)=0.1",
                                  form="QUANTITY=VALUE").items():
        try:
            numbers[name] = float(text)
        except ValueError:
            raise UsageError(f"--ic {name}={text}: expected a number (SI units)") from None
        if not math.isfinite(numbers[name]):
            raise UsageError(f"--ic {name}={text}: expected a finite number")
    return numbers

def parse_param_options(items: Sequence[str] | None) -> dict[str, str]:
    """The ``--param NAME=VALUE`` options."""
    return parse_pairs(items, "--param", example="m=2")


#: The ``--include-root`` of the command being run (set by ``cli.app.main``), read by
#: :func:`load`: a context variable, so one in-process call does not leak into the next.
INCLUDE_ROOT: contextvars.ContextVar[str | None] = contextvars.ContextVar("include_root",
                                                                          default=None)


def add_include_root(parser: argparse.ArgumentParser) -> None:
    """``--include-root DIR``: includes and CSV files of the netlist must be inside DIR."""
    parser.add_argument("--include-root", metavar="DIR", type=existing_folder,
                        help="for untrusted netlists: refuse .include, .lib and CSV(...) files "
                        "outside DIR (symlinks followed)")


def add_param_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--param", action="append", metavar="NAME=VALUE",
                        help="substitute a number for a parameter (repeatable)")
    add_include_root(parser)


def add_time_limit(parser: argparse.ArgumentParser, run: Any, *, what: str,
                   advice: str) -> None:
    """Give a long command ``--time-limit S`` (default :data:`budget.LONG_BUDGET`) and run it
    under that budget: past it, exit 2 naming ``what`` and ``advice``, never a hang.

    >>> p = argparse.ArgumentParser()
    >>> add_time_limit(p, lambda args: 0, what="x", advice="y")
    >>> p.parse_args([]).time_limit
    60.0
    """
    from ve_circuits.budget import LONG_BUDGET

    parser.add_argument("--time-limit", type=time_limit, metavar="S", default=LONG_BUDGET,
                        help=f"seconds allowed, {TIME_LIMIT_TEXT} (default {LONG_BUDGET:g}); "
                        "past it the command stops with exit 2")

    parser.set_defaults(run=TimedCommand(run, what, advice))


@dataclass(frozen=True)
class TimedCommand:
    """A command run under its ``--time-limit`` (a class, not a closure: a folder's
    worker processes receive the parsed arguments, ``run`` included, by pickle)."""

    run: Any
    what: str
    advice: str

    def __call__(self, args: argparse.Namespace) -> int:
        from ve_circuits.budget import time_budget

        with time_budget(args.time_limit, what=self.what,
                         advice=f"{self.advice}, or a longer --time-limit"):
            return int(self.run(args))


def load(path: str, params: Sequence[str] | None = None, *, numeric: bool = False,
         domain: str | None = None, plain: bool = False) -> Netlist:
    """Read a netlist, print its warnings, apply ``--param`` (and ``--numeric``).

    ``plain``: a netlist of plain numbers is read without sympy (``parse_plain``: it
    comes back numeric, with no parameters left to set), any other by the full parser.
    """
    from ve_circuits.netlist.parser import read_netlist, read_plain_netlist

    if plain and domain is None:
        netlist = read_plain_netlist(path, include_root=INCLUDE_ROOT.get())
    else:
        netlist = read_netlist(path, domain=domain, include_root=INCLUDE_ROOT.get())
    for warning in netlist.warnings:
        print(warning, file=sys.stderr)
    values = parse_param_options(params)
    try:
        if numeric:
            return netlist.numeric(values)
        return netlist.with_values(values) if values else netlist
    except KeyError as err:
        raise UsageError(str(err.args[0])) from None


def check_span(netlist: Netlist, params: Sequence[str] | None = None, *,
               option: str = "--param") -> None:
    """Refuse, naming ``option``, a model whose numbers span more than floating point holds
    (:func:`ve_circuits.analysis.laplace.check_scales`: the check pzmap and simulate make),
    before a numeric report prints NaN, inf or 300-digit numbers.

    A netlist with a parameter left without a number stays exact (symbolic) and is not
    checked; nor is one the state space does not model (valves, smooth kinds): its own
    command says what it refuses.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a b 1e300\\nK0 b 0 4\\nD0 b 0 0.2\\nF1 a 0 1")
    >>> try:
    ...     check_span(net, ["k=1e300"])
    ... except UsageError as err:
    ...     print(str(err)[:45])
    --param k=1e300: the model's matrix entries s
    """
    from ve_circuits.analysis.laplace import check_scales
    from ve_circuits.errors import NumericalError

    try:
        numeric = netlist.numeric()
        check_scales(numeric)
    except NumericalError as err:
        if not params:
            raise
        raise UsageError(f"{option} {' '.join(params)}: {err}") from None
    except VeCircuitsError:
        return


def output_target(path: str | None, *, force: bool, plot: bool = False) -> Path | None:
    """The file to write (``None`` for stdout: no option, or ``-``); refuses, before any
    work, a file that cannot be written or would be replaced without ``force``
    (:func:`ve_circuits.safeio.check_target`, an ``OutputFileError``: exit 2).

    For a plot (``plot=True``) the name checked and returned is the one it is written
    to: ``out`` becomes ``out.png``, an unknown extension is refused, and ``-`` is
    refused (a plot is not written to the terminal).  :func:`write_output` and
    :func:`save_figure` check again when writing.
    """
    if path is None or (path == "-" and not plot):
        return None
    if path == "-":
        raise OutputFileError("cannot write a plot to stdout ('-'): give a file name such "
                              "as out.png", source="-")
    target = final_plot_path(path) if plot else Path(path)
    return check_target(target, force=force)


def distinct_outputs(**targets: Path | None) -> None:
    """Refuse two outputs on one file (``--csv X --plot X`` would keep only one).

    >>> distinct_outputs(csv=Path("a.csv"), plot=Path("a.png"), table=None)
    >>> try:
    ...     distinct_outputs(csv=Path("a.png"), plot=Path("./a.png"))
    ... except UsageError as err:
    ...     print(err)
    --csv and --plot both name a.png: give each output its own file
    """
    seen: dict[Path, str] = {}
    for option, target in targets.items():
        if target is None:
            continue
        key = target.resolve()
        if key in seen:
            raise UsageError(f"--{seen[key]} and --{option} both name {target}: give each "
                             "output its own file")
        seen[key] = option


def write_output(path: str | Path | None, text: str, *, force: bool) -> None:
    """Write ``text`` to ``path`` (stdout for ``None`` or ``-``) atomically; never
    replace a file unasked.  Every OS error is an :class:`OutputFileError` (exit 2)."""
    target = output_target(None if path is None else str(path), force=force)
    if target is None:
        sys.stdout.write(text)
        return
    write_atomic(target, text, force=force)
    print(f"wrote {target}", file=sys.stderr)


def save_figure(fig: Any, path: str | Path, *, force: bool, dpi: int = 120) -> Path:
    """Save a matplotlib figure (or the figure of an axes) atomically and close it;
    returns the name written (:func:`ve_circuits.safeio.save_plot`: the format follows
    the name, ``.png`` is added to a name without an extension)."""
    import matplotlib.pyplot as plt

    figure = fig if hasattr(fig, "savefig") else fig.figure
    try:
        return save_plot(figure, path, force=force, dpi=dpi)
    finally:
        plt.close(figure)


def _number(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_number(text: str) -> float:
    """argparse type: a finite number > 0 (a time, a step, a tolerance)."""
    value = _number(text, "a positive number")
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


#: The accepted range of ``--time-limit``, as the help and the refusal say it.
TIME_LIMIT_TEXT = "0.001 to 1e6"


def time_limit(text: str) -> float:
    """argparse type: seconds of a ``--time-limit``, within :data:`budget.TIME_LIMIT_RANGE`.

    >>> time_limit("2.5")
    2.5
    >>> time_limit("1e300")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: expected seconds from 0.001 to 1e6, got '1e300'
    """
    from ve_circuits.budget import TIME_LIMIT_RANGE

    value = _number(text, f"seconds from {TIME_LIMIT_TEXT}")
    low, high = TIME_LIMIT_RANGE
    if not (low <= value <= high):
        raise argparse.ArgumentTypeError(f"expected seconds from {TIME_LIMIT_TEXT}, got {text!r}")
    return value


#: The library checks the command options are held to (:func:`library_check`).
GRADE = "ve_circuits.wells.rodloading:check_grade"
SERVICE_FACTOR = "ve_circuits.wells.rodloading:check_service_factor"
WELL_INPUTS = "ve_circuits.wells.wellinputs:check_well_inputs"
LEAKAGE = "ve_circuits.pump.leakage:check_leakage_inputs"
PUMP_SIZE = "ve_circuits.pump.predict:check_pump_size"
TV_LEAK = "ve_circuits.pump.predict:check_tv_leak"


def library_check(check: str, first: Callable[[str], Any] = str, *, name: str | None = None,
                  size: float = 1.0, echo: bool = True):
    """argparse type: ``first`` of the text, then the library's ``check`` (``"module:function"``,
    imported when the option is given, not for ``--help``) on it: ``check(value)``, or with
    ``name`` ``check(name=value * size)`` (``size``: the option's field unit in SI).  Its
    refusal is a usage error naming the option, said before anything is read or computed
    (``echo``: the text given appended).  Returns the check's result when it gives one (a
    grade's key), else the value.

    >>> library_check(GRADE, echo=False)("kd")
    'KD'
    >>> library_check(WELL_INPUTS, float, name="fluid_sg")("0.9")
    0.9
    """
    module, _, function = check.partition(":")

    def parse(text: str):
        from importlib import import_module

        from ve_circuits.errors import AnalysisError

        checked = getattr(import_module(module), function)
        value = first(text)
        try:
            got = checked(value) if name is None else checked(**{name: value * size})
        except AnalysisError as err:
            raise argparse.ArgumentTypeError(f"{err} (got {text!r})" if echo else str(err)
                                             ) from None
        return value if got is None else got
    parse.__name__ = (name or function.removeprefix("check_")).replace("_", " ")
    return parse


def bounded_number(low: float, high: float, unit: str = ""):
    """argparse type: a number in ``[low, high]`` (``unit`` shown in the refusal).

    >>> bounded_number(1e-9, 0.5)("1e-4")
    0.0001
    """
    def parse(text: str) -> float:
        value = _number(text, "a number")
        if not low <= value <= high:  # (nan is not)
            raise argparse.ArgumentTypeError(
                f"expected {low:g} to {high:g}{' ' + unit if unit else ''}, got {text!r}")
        return value
    parse.__name__ = "number"
    return parse


def friction_coefficient(text: str) -> float:
    """argparse type: a Coulomb friction coefficient, a finite number in 0..1."""
    value = _number(text, "a friction coefficient")
    if not (math.isfinite(value) and 0 <= value <= 1):
        raise argparse.ArgumentTypeError(f"expected a friction coefficient in 0..1 (rods on "
                                         f"tubing 0.05-0.4), got {text!r}")
    return value


def add_survey_options(parser: argparse.ArgumentParser) -> None:
    """``--survey FILE`` and ``--friction MU``: a deviated well (docs/wells.md)."""
    parser.add_argument("--survey", metavar="SURVEY.csv",
                        help="directional survey (MD, Inc, Azi with units in the header): a "
                        "deviated well, Coulomb drag of the rods on the tubing (with --friction)")
    parser.add_argument("--friction", type=friction_coefficient, metavar="MU",
                        help="rod-tubing friction coefficient for --survey (0..1; 0.05-0.4 "
                        "typical)")


def survey_from(args: argparse.Namespace):
    """The survey of ``--survey`` and the coefficient of ``--friction`` (both or neither),
    or None."""
    survey, mu = getattr(args, "survey", None), getattr(args, "friction", None)
    if survey is None and mu is None:
        return None
    if survey is None or mu is None:
        raise UsageError("--survey and --friction go together: the deviated-well method needs "
                         "the hole and the rod-tubing friction coefficient (0 for none)")
    from ve_circuits.wells.survey import read_survey

    return read_survey(survey), mu


def finite_number(text: str) -> float:
    """argparse type: any finite number."""
    value = _number(text, "a number")
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _whole(text: str, least: int, wanted: str) -> int:
    """``text`` as a whole number at least ``least`` (``wanted``: the refusal's words)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
    return value


def whole_number(text: str) -> int:
    """argparse type: a whole number >= 1."""
    return _whole(text, 1, "at least 1")


def random_seed(text: str) -> int:
    """argparse type: a random seed, a whole number >= 0 (numpy refuses negative ones).

    >>> random_seed("7")
    7
    >>> random_seed("-1")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: expected a whole number >= 0, got '-1'
    """
    return _whole(text, 0, "a whole number >= 0")


def existing_folder(text: str) -> str:
    """argparse type: a folder that exists (a misspelt ``--include-root`` would otherwise
    be taken as a root holding nothing).

    >>> existing_folder(".")
    '.'
    """
    if not Path(text).is_dir():
        what = "is not a folder" if Path(text).exists() else "does not exist"
        raise argparse.ArgumentTypeError(f"expected a folder, got {text!r}: it {what}")
    return text


def add_card_options(p: argparse.ArgumentParser, *, spm_help: str) -> None:
    """How card files are read (``fit``, ``downhole``, ``fit-rods``): units, strokes per
    minute, the column order of headerless files, the kinematics of cards by position."""
    p.add_argument("--position-unit", metavar="UNIT",
                   help="position unit if the card does not declare it (m, mm, in, ft ...)")
    p.add_argument("--load-unit", metavar="UNIT",
                   help="load unit if the card does not declare it (N, kN, lbf, klbf)")
    p.add_argument("--spm", type=positive_number, metavar="SPM", help=spm_help)
    p.add_argument("--columns", metavar="A,B[,C]",
                   help="column order of headerless text cards: position,load or "
                   "load,position or t,position,load (files with a header keep theirs)")
    p.add_argument("--kinematics", metavar="KIND",
                   help="time for cards sampled by position (no time column): harmonic "
                   "(the default, said in the report), crank:R,ratio (crank radius in the "
                   "card's position unit, crank/rod length), unit:WELL.toml (the pumping "
                   "unit's linkage from the well file's [unit]), or a file of polished-rod "
                   "position over one stroke")
