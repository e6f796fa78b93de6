"""The ``demo`` subcommand of ``ve-circuits``: the seed paper's models, end to end.

``cli/app.py`` calls :func:`register` on its subparsers.
"""

from __future__ import annotations

import argparse
import sys

from ve_circuits.cli.common import EXIT_OK

__all__ = ["cmd_demo", "register"]


def cmd_demo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ve_circuits.demo import run_demo
    from ve_circuits.figures import prepare_folder

    if not args.no_figures:  # the folder checked before the work, not after it
        prepare_folder(args.figures)
    run_demo(latex=args.latex, out=sys.stdout,
             figures=None if args.no_figures else Path(args.figures))
    return EXIT_OK


def register(sub) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser("demo", help="the seed paper's Kelvin and Maxwell models, end to end")
    p.add_argument("--latex", action="store_true", help="equations as LaTeX")
    p.add_argument("--figures", metavar="DIR", default="demo-output",
                   help="folder for the PNG figures (default demo-output; created, and reused "
                   "only if it holds nothing but the demo's own figures)")
    p.add_argument("--no-figures", action="store_true", help="text only")
    p.set_defaults(run=cmd_demo)
