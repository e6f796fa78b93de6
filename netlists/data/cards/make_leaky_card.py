"""Make ``leaky.csv`` here and its rods, ``netlists/data/rods/leaky.toml`` (deterministic).

Run from the repository root::

    python netlists/data/cards/make_leaky_card.py [--check]

``leaky.csv`` -- a surface card with known rod damping and plunger slippage
    The surface card of ``ve_circuits.pump.predict``'s example well (``example_well()``)
    with 4,000 ft of 7/8 in API rods in 20 segments, viscous rod damping ``nu = 0.4`` 1/s,
    a 1.75 in plunger with a 0.010 in diametral, concentric gap at 1 cP (about 40 of
    about 185 bbl/d slip), and the well's other pump losses made small (inflow and valve
    resistances / 20, travelling-valve cracking 0.5 psi), 1,000 steps a stroke: the
    card tests/pump/test_ejdamping.py checks the Everitt-Jennings damping iteration on,
    and docs/wells.md's ``downhole --damping ej`` example.  Columns ``t, position,
    load`` in s, m, N (one stroke, the closing sample left out).  No noise.

``../rods/leaky.toml`` -- those rods (oilfield units, the fluid's specific gravity).

The script prints the production (the standing valve's inflow) and the net lift the
example's ``--production`` and ``--pump-depth`` take.  ``--check`` compares the files with
what it would write instead of writing them (exit 1 if they differ).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CARD = HERE / "leaky.csv"
RODS = HERE.parent / "rods" / "leaky.toml"
IN, PSI, FT = 0.0254, 6894.757293168361, 0.3048
CLEARANCE_IN, NU, CP = 0.010, 0.4, 1e-3


def make() -> tuple[str, str, float, float]:
    """The card's text, the rods' text, the production [bbl/d] and the net lift [ft]."""
    from ve_circuits.pump.predict import TaperedRods, example_well, predict_card
    from ve_circuits.wells.downhole import BBL, G
    from ve_circuits.wells.rodstring import WATER, rod_string

    sg = 900 / WATER
    string = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=sg)
    base = example_well()
    well = example_well(rods=TaperedRods(string, segments=20), clearance=CLEARANCE_IN * IN,
                        viscosity=CP, damping=NU,
                        inflow_resistance=base.inflow_resistance / 20,
                        valve_resistance=base.valve_resistance / 20, valve_opening=0.5 * PSI)
    pc = predict_card(well, steps=1000)
    production = float(np.trapezoid(pc.response.y[:, 4], pc.t)) / well.period * 86400 / BBL
    lift = (well.discharge_pressure - well.intake_pressure) / (well.fluid_density * G) / FT
    rows = ["# made by netlists/data/cards/make_leaky_card.py (see its docstring): predict's",
            f"# example well, 4000 ft of 7/8 in rods, nu = {NU} 1/s, {CLEARANCE_IN} in concentric"
            f" gap at 1 cP; production {production:.1f} bbl/d, net lift {lift:.0f} ft",
            "# units: time=s, position=m, load=N", "t,position,load"]
    rows += [f"{t:.9g},{x:.9g},{f:.9g}" for t, x, f in
             zip(pc.t[:-1], pc.surface_position[:-1], pc.surface_load[:-1], strict=True)]
    rods = ("# The rods of netlists/data/cards/leaky.csv (made by make_leaky_card.py).\n"
            f'units = "oilfield"\nfluid_sg = {sg:.6f}\n[[section]]\nsize = "7/8"\n'
            "length = 4000\n")
    return "\n".join(rows) + "\n", rods, production, lift


def main(argv: list[str]) -> int:
    card, rods, production, lift = make()
    print(f"production {production:.2f} bbl/d, net lift {lift:.1f} ft")
    if "--check" in argv:
        same = CARD.read_text() == card and RODS.read_text() == rods
        print("the files are what this script writes" if same else "the files differ")
        return 0 if same else 1
    CARD.write_text(card, encoding="utf-8")
    RODS.write_text(rods, encoding="utf-8")
    print(f"wrote {CARD.name} and {RODS.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
