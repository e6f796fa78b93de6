"""The pump subcommands of ``ve-circuits``: ``leakage`` (and ``predict``).

Quantities are given with their units (``1.75in``, ``2500psi``, ``1cP``,
``6.4`` for SPM); bad input exits 2 with ``ve-circuits: error: ...``.
"""

from __future__ import annotations

import argparse

from ve_circuits.cli.common import EXIT_OK, UsageError, positive_number

__all__ = ["cmd_leakage", "register"]


def _quantity(dimension: str):
    from ve_circuits.pump.units import parse_quantity

    def parse(text: str) -> float:
        try:
            return parse_quantity(text, dimension)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    parse.__name__ = dimension  # argparse names the type in its message
    return parse


def _both(si: float, dimension: str, unit: str, digits: int = 3) -> str:
    from ve_circuits.pump.units import to_unit

    return f"{to_unit(si, dimension, unit):.{digits}g} {unit} ({si:.3g} m^3/s)"


def cmd_leakage(args: argparse.Namespace) -> int:
    """Print plunger leakage in bbl/d and m^3/s with the empirical correlations."""
    from ve_circuits.pump.leakage import leakage
    from ve_circuits.pump.units import BBL, IN, PSI

    try:
        r = leakage(diameter=args.plunger, clearance=args.clearance, length=args.length,
                    dp=args.dp, viscosity=args.viscosity, density=args.density,
                    spm=args.spm, stroke=args.stroke)
    except ValueError as err:
        raise UsageError(str(err)) from None
    g = r.gap
    print(f"leakage past a {g.diameter / IN:.4g} in plunger, {2 * g.gap / IN:.4g} in diametral "
          f"clearance (radial gap {g.gap / IN:.4g} in), {g.length / IN:.4g} in long, "
          f"dp {r.dp / PSI:.5g} psi, viscosity {g.viscosity / 1e-3:.4g} cP")
    print(f"  Poiseuille, concentric plunger:       {_both(r.rate, 'flow', 'bbl/d')}")
    print(f"  Poiseuille, touching plunger (x2.5):  {_both(r.rate_eccentric, 'flow', 'bbl/d')}")
    print(f"  regime: {r.regime} (gap hydraulic diameter 2 delta, density "
          f"{args.density:g} kg/m^3)")
    if r.stroke is not None:
        s = r.stroke
        print(f"  over one stroke ({args.spm:g} SPM, {s.stroke / IN:.4g} in, harmonic motion, "
              "concentric; dp on the upstroke only):")
        print(f"    Poiseuille down the gap {s.poiseuille / BBL:.4g} bbl, Couette carried up "
              f"{s.couette / BBL:.4g} bbl, net {s.net / BBL:.4g} bbl per stroke = "
              f"{_both(s.net_rate, 'flow', 'bbl/d')}; peak Re {s.peak_reynolds:.3g}")
    print("  empirical correlations (field-unit fits; see docs/pump.md for sources and ranges):")
    for name, rate in r.correlations.items():
        print(f"    {name}: {_both(rate, 'flow', 'bbl/d')}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``leakage`` subcommand to the ``ve-circuits`` subparsers."""
    p = sub.add_parser("leakage", help="plunger leakage (slippage) in bbl/d and m^3/s")
    p.add_argument("--plunger", required=True, type=_quantity("length"), metavar="D",
                   help="plunger diameter, e.g. 1.75in")
    p.add_argument("--clearance", required=True, type=_quantity("length"), metavar="C",
                   help="diametral clearance (barrel ID - plunger OD), e.g. 0.003in")
    p.add_argument("--length", required=True, type=_quantity("length"), metavar="L",
                   help="plunger length, e.g. 48in")
    p.add_argument("--dp", required=True, type=_quantity("pressure"), metavar="DP",
                   help="differential pressure across the plunger, e.g. 2500psi")
    p.add_argument("--viscosity", required=True, type=_quantity("viscosity"), metavar="MU",
                   help="fluid viscosity, e.g. 1cP")
    p.add_argument("--density", type=_quantity("density"), default=1000.0, metavar="RHO",
                   help="fluid density for the Reynolds number (default 1000kg/m3)")
    p.add_argument("--spm", type=positive_number, help="strokes per minute (with --stroke)")
    p.add_argument("--stroke", type=_quantity("length"), help="plunger stroke, e.g. 100in")
    p.set_defaults(run=cmd_leakage)
