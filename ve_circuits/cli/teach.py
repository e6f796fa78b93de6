"""``ve-circuits draw`` (schematics) and the ``ss --steps`` derivation printout.

``draw FILE [-o OUT.svg|png] [--analogy force-voltage|force-current] [--force]``
lays the netlist (or its electrical analogue) out and writes the drawing; the
file is written atomically (a temporary file renamed into place) and an
existing file is replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ve_circuits.cli.common import (
    EXIT_OK,
    UsageError,
    add_param_option,
    add_time_limit,
    load,
    output_target,
)
from ve_circuits.errors import OutputFileError
from ve_circuits.safeio import save_plot

__all__ = ["print_steps", "register"]

_SUFFIXES = (".png", ".svg", ".pdf")


def _default_name(file: str, analogy: str | None) -> str:
    stem = Path(file).stem
    return f"{stem}_{analogy}.png" if analogy else f"{stem}.png"


def cmd_draw(args: argparse.Namespace) -> int:
    target = output_target(args.output or _default_name(args.file, args.analogy),
                           force=args.force, plot=True)  # no extension: .png added
    if target.suffix.lower() not in _SUFFIXES:
        raise OutputFileError(f"cannot write {target}: {target.suffix!r} is not a plot format "
                              f"draw writes (use one of {', '.join(_SUFFIXES)})",
                              source=str(target))
    from ve_circuits.drawing import layout, render  # after the refusals: it imports sympy
    from ve_circuits.drawing.render import new_axes

    name = str(target)
    netlist = load(args.file, args.param)
    if args.analogy:
        from ve_circuits.analog.analogy import electrical_analogue

        netlist = electrical_analogue(netlist, analogy=args.analogy).electrical
    drawing = layout(netlist)
    ax = render(drawing, ax=new_axes(drawing))
    save_plot(ax.figure, target, force=args.force, dpi=130)
    print(f"wrote {name} ({drawing.arrangement} layout, {len(drawing.symbols)} symbols)",
          file=sys.stderr)
    for note in drawing.notes:  # what was left out or still overlaps is said, not hidden
        if "overlap" in note or "left out" in note:
            print(f"warning: {note}", file=sys.stderr)
    return EXIT_OK


def print_steps(netlist, outputs, *, latex: bool, json: bool = False,
                notes: tuple[str, ...] = ()) -> int:
    """Print the step-by-step derivation (``ss FILE --steps [--latex]``); ``notes``: the
    ``--at`` linearisation's, which the derivation states first."""
    from ve_circuits.analysis.steps import derive

    if json:
        raise UsageError("--steps prints text or LaTeX (--latex), not --json")

    steps = derive(netlist, outputs=outputs, linearised=notes)
    print(steps.latex(document=True) if latex else steps.text())
    return EXIT_OK


def register(sub) -> None:
    """Add the ``draw`` subcommand."""
    p = sub.add_parser("draw", help="draw the network (or its electrical analogue) as a "
                       "schematic (PNG, SVG or PDF)")
    p.add_argument("file")
    p.add_argument("-o", "--output", metavar="OUT.png|svg",
                   help="the file to write (default: FILE's name with .png, in this folder)")
    p.add_argument("--analogy", choices=["force-voltage", "force-current"],
                   help="draw the electrical analogue instead")
    add_param_option(p)
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    add_time_limit(p, cmd_draw, what="the drawing", advice="a smaller network")
