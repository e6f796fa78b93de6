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
    states plus the pump.  Integrated with classical Runge-Kutta (step 1/600
    s) for 12 strokes from rest; the last stroke is recorded at 30 samples/s.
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
G = 9.81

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
STROKES = 12
KELVIN_SCALE = 1.4e-4  # gives a stroke of about 100 in


def polished_rod(t: np.ndarray | float) -> np.ndarray | float:
    """Slider-crank position [m] from the bottom of the stroke, and its velocity."""
    theta = 2 * math.pi * np.asarray(t) / PERIOD
    rod = CRANK / RATIO
    x = CRANK * (1 - np.cos(theta)) + rod * (1 - np.sqrt(1 - (RATIO * np.sin(theta)) ** 2))
    return x


def rod_string_card() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    area = math.pi * ROD_DIAMETER**2 / 4
    seg = LENGTH / SEGMENTS
    m = RHO_STEEL * area * seg
    k = E_STEEL * area / seg
    c = FRICTION * m
    buoyant_weight = (RHO_STEEL - RHO_FLUID) * area * LENGTH * G
    fluid_load = RHO_FLUID * G * LENGTH * math.pi * PLUNGER_DIAMETER**2 / 4

    # displacements u_1..u_n (upward, from static equilibrium), velocities, pump load
    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        u, v, fp = z[:SEGMENTS], z[SEGMENTS:2 * SEGMENTS], z[-1]
        u0 = polished_rod(t)
        left = np.concatenate(([u0], u[:-1]))
        right = np.concatenate((u[1:], [u[-1]]))
        spring = k * (left - u) - k * (u - right)
        a = (spring - c * v) / m
        a[-1] -= fp / m
        vp = v[-1]
        moving = (0 < fp < fluid_load) or (fp <= 0 and vp > 0) or (fp >= fluid_load and vp < 0)
        dfp = PUMP_STIFFNESS * vp if moving else 0.0
        return np.concatenate((v, a, [dfp]))

    z = np.zeros(2 * SEGMENTS + 1)
    per_stroke = round(PERIOD / STEP)
    per_sample = round(1 / (SAMPLE_RATE * STEP))
    n_samples = math.floor(PERIOD * SAMPLE_RATE - 1e-9) + 1  # samples in [0, T)
    t_rec, load_rec, pos_rec = [], [], []
    last = {}
    for stroke in range(STROKES):
        for i in range(per_stroke):
            t = (stroke * per_stroke + i) * STEP
            if stroke >= STROKES - 2 and i % per_sample == 0 and i // per_sample < n_samples:
                load = buoyant_weight + k * (polished_rod(t) - z[0])
                last.setdefault(stroke, []).append((t - stroke * PERIOD, polished_rod(t), load))
            k1 = rhs(t, z)
            k2 = rhs(t + STEP / 2, z + STEP / 2 * k1)
            k3 = rhs(t + STEP / 2, z + STEP / 2 * k2)
            k4 = rhs(t + STEP, z + STEP * k3)
            z = z + STEP / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            z[-1] = min(max(z[-1], 0.0), fluid_load)
    prev = np.array(last[STROKES - 2])
    rec = np.array(last[STROKES - 1])
    change = np.max(np.abs(rec[:, 2] - prev[:, 2])) / np.ptp(rec[:, 2])
    if change > 1e-4:
        raise SystemExit(f"not in steady state: the load changed by {change:.2g} of its range")
    t_rec, pos_rec, load_rec = rec[:, 0], rec[:, 1], rec[:, 2]
    return t_rec, pos_rec, load_rec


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
