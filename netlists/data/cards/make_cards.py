"""Make the example dynamometer cards in this folder (deterministic).

Run from the repository root::

    python netlists/data/cards/make_cards.py

``rodstring_20seg.csv`` -- a richer model than any fitted here
    A 4000 ft string of 7/8 in steel rods, lumped into 20 segments (each a
    mass on a spring to the next, with a dashpot to the frame for the fluid
    friction along the rods), hanging from the polished rod.  The polished
    rod follows a crank-like motion (slider crank, crank radius 50 in,
    crank/connecting-rod ratio 0.3: a 100 in stroke) at 6.4 strokes/min.
    At the bottom a 1.75 in pump plunger carries the fluid load through its
    valves: the load on the plunger rises with upward plunger travel while
    both valves are shut (fluid compressibility, 1.3e5 N/m), stays at the
    full fluid load (the pressure of the 4000 ft fluid column on the
    plunger) while the standing valve is open, falls with downward travel
    when the motion reverses and is zero while the travelling valve is open.
    That is a nonlinear, hysteretic boundary condition; the string has 40
    states plus the pump.  Simulated with the ve_circuits.pump piecewise-linear
    engine (exact first-order-hold pieces, valve switching instants located to
    1e-9 s) on a 1/600 s grid to periodic steady state; the last stroke is
    recorded at 30 samples/s.  It replaced a hand-written Runge-Kutta loop
    (step 1/600 s, 12 strokes, g = 9.81) that made the committed CSV; with the same
    ladder the two agreed to 11 lbf (0.16 % of the load range).  The engine now
    lumps the rods as the rod-string generator does (half a segment at each end,
    where the RK4 loop had a whole one at the pump): the mean load still agrees to
    0.1 % and the range to 2 %, the ringing after the load transfer shifts by up to
    6 % of the range; against a finite-difference solution of the wave equation
    (tests/pump/test_rod_wave.py) the engine is 1.6 % of the range off at worst, the
    CSV 5.9 %.  The CSV (a fixed data set for the fitting examples) was not remade.
    The recorded load is the polished-rod load: the buoyant weight of the
    rods plus the force of the top spring.  No noise is added.

``kelvin_known.csv`` -- for recovery
    The Kelvin model of ``netlists/kelvin.net`` (k = 4 fixed) with the known
    values m = 0.5, c0 = 2, k0 = 3 driven by the load of the rod-string
    card, periodic steady state of ``x(top)`` (computed with ve_circuits),
    scaled by 1.4e-4 and shifted to start near 0 in, plus Gaussian noise of
    0.3 in (seed 20240605).  Fitting ``--fit m,c0,k0 --scale`` should give
    these values back within the reported confidence intervals.

Both cards are written in inches and pounds-force with the strokes per
minute in the header.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]

IN, LBF, FT = 0.0254, 4.4482216152605, 0.3048

# ---- the rod string ---------------------------------------------------------
SPM = 6.4
PERIOD = 60.0 / SPM  # 9.375 s
SEGMENTS = 20
LENGTH = 4000 * FT
ROD_DIAMETER = 0.875 * IN
E_STEEL, RHO_STEEL, RHO_FLUID = 2.05e11, 7850.0, 900.0
PLUNGER_DIAMETER = 1.75 * IN
CRANK, RATIO = 50 * IN, 0.3  # crank radius (half the stroke), crank / connecting rod
FRICTION = 0.4  # fluid friction per unit rod mass [1/s]
PUMP_STIFFNESS = 1.3e5  # fluid compressibility seen by the plunger [N/m]
STEP = 1.0 / 600.0
SAMPLE_RATE = 30.0
KELVIN_SCALE = 1.4e-4  # gives a stroke of about 100 in


def _well():
    """The rod string and pump above as a ``ve_circuits.pump.predict.PumpWell``.

    The old pump (a load that follows the plunger with stiffness PUMP_STIFFNESS
    while both valves are shut, clamped between 0 and the fluid load) is the
    pump chamber of the engine with compliance ``A_p^2 / PUMP_STIFFNESS``, zero
    intake pressure, zero valve opening pressure and valves that are nearly
    ideal (open resistance 1e6 Pa s/m^3: 1.3 kPa at the peak plunger flow).
    The old pump had no barrel gap; a 0.001 in clearance with 1 cP fluid leaks
    2e-7 m^3/s under the full load and drags 13 N s/m (11 N at the peak speed).
    (A much tighter gap is not "no gap": its shear drag grows like 1/clearance.)
    """
    from ve_circuits.pump.predict import PumpWell, bar_rods

    area = math.pi * PLUNGER_DIAMETER**2 / 4
    bulk = 1.5e9
    return PumpWell(
        rods=bar_rods(length=LENGTH, diameter=ROD_DIAMETER, segments=SEGMENTS,
                      modulus=E_STEEL, density=RHO_STEEL),
        plunger_diameter=PLUNGER_DIAMETER, plunger_length=48 * IN, clearance=0.001 * IN,
        viscosity=1e-3, fluid_density=RHO_FLUID, head_pressure=0.0, intake_pressure=0.0,
        chamber_volume=area**2 / PUMP_STIFFNESS * bulk, bulk_modulus=bulk, gas_fraction=0.0,
        inflow_resistance=1e6, valve_resistance=1e6, valve_opening=0.0,
        tv_leak_resistance=math.inf, damping=FRICTION, spm=SPM, stroke=2 * CRANK,
        motion="crank", crank_ratio=RATIO,
    )


def rod_string_card() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One steady-state stroke at SAMPLE_RATE: time [s], polished-rod position [m], load [N].

    Simulated by ``ve_circuits.pump`` (exact piecewise-linear engine, switching
    instants located to 1e-9 s) on a 1/600 s grid, to periodic steady state.
    """
    sys.path.insert(0, str(ROOT))
    from ve_circuits.pump import predict

    steps = round(PERIOD / STEP)
    card = predict.predict_card(_well(), steps=steps, tol=1e-9)
    per_sample = round(1 / (SAMPLE_RATE * STEP))
    n_samples = math.floor(PERIOD * SAMPLE_RATE - 1e-9) + 1  # samples in [0, T)
    keep = slice(0, n_samples * per_sample, per_sample)
    return card.t[keep], card.surface_position[keep], card.surface_load[keep]


def kelvin_card(t: np.ndarray, load: np.ndarray) -> np.ndarray:
    sys.path.insert(0, str(ROOT))
    from ve_circuits.analysis.statespace import numeric_state_space
    from ve_circuits.netlist.parser import read_netlist
    from ve_circuits.timedomain.lti import periodic_steady_state

    net = read_netlist(ROOT / "netlists" / "kelvin.net")
    ss = numeric_state_space(net, outputs=["x(top)"], values={"m": 0.5, "c0": 2, "k0": 3})
    tc = np.append(t, PERIOD)
    uc = np.append(load, load[0])
    x = periodic_steady_state(ss.A, ss.B, ss.C, ss.D, tc, uc).y[:-1, 0]
    pos = KELVIN_SCALE * x
    pos = pos - pos.min() + 0.5 * IN
    rng = np.random.default_rng(20240605)
    return pos + rng.normal(0.0, 0.3 * IN, pos.size)


def main() -> None:
    sys.path.insert(0, str(ROOT))
    from ve_circuits.wells.cards import write_card

    t, pos, load = rod_string_card()
    write_card(HERE / "rodstring_20seg.csv", t, pos, load, spm=SPM, notes=(
        "ve_circuits example dynamometer card (synthetic, no noise)",
        "made by netlists/data/cards/make_cards.py: 4000 ft of 7/8 in steel rods in 20 lumped",
        "segments with fluid friction, slider-crank polished-rod motion (100 in stroke),",
        "1.75 in pump plunger with valve switching and fluid compressibility at the bottom;",
        "steady state, one stroke at 30 samples/s; load = polished-rod load",
    ))
    kpos = kelvin_card(t, load)
    write_card(HERE / "kelvin_known.csv", t, kpos, load, spm=SPM, notes=(
        "ve_circuits example dynamometer card for recovery (synthetic)",
        "made by netlists/data/cards/make_cards.py: the load of rodstring_20seg.csv drives",
        "netlists/kelvin.net with k = 4, m = 0.5, c0 = 2, k0 = 3 (periodic steady state of",
        "x(top)); position = 1.4e-4 * x(top) + offset, plus Gaussian noise 0.3 in (seed 20240605)",
    ))
    print(f"loads {load.min() / LBF:.0f} to {load.max() / LBF:.0f} lbf, stroke "
          f"{np.ptp(pos) / IN:.1f} in, {t.size} samples")


if __name__ == "__main__":
    main()
