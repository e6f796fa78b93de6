"""Labelled cards of every pump condition, and the card classifier's confusion matrix on them.

Run from the repository root (about 3 minutes on 2 cores)::

    PYTHONPATH=. python benchmarks/card_classes.py --jobs 2 > /tmp/confusion.md
    PYTHONPATH=. python benchmarks/card_classes.py --grid holdout > /tmp/holdout.md

Each case is a *surface* card; ``analyze`` sees only it (and the rods, the
damping and the well), runs Gibbs' downhole card and classifies the pump card.

How each class is made (the tuning grid: 3 depths with their tapers x 2 plungers
x 3 speeds = 18 wells, two severities per class, 360 cards; the held-out grid:
2 other depths and tapers x 2 other plungers x 2 other speeds = 8 wells, 160 cards):

* with :func:`ve_circuits.pump.predict.predict_card` (rods, plunger, gap, two
  valves, chamber, simulated to steady state):
  ``full`` (default well); ``pound`` (an intake-limited chamber: the inflow
  resistance that fills 55 % or 75 % of the swept volume per upstroke);
  ``gas`` (free gas in the inflow, 30 % or 50 % of its volume at the intake
  pressure: the gas chamber, ``p V^n = const`` with n = 1 and the wells' 10 %
  dead volume, :mod:`ve_circuits.pump.gaschamber`: the true gas-interference
  card, a delayed standing-valve opening and a gradual, concave unloading);
  ``tv_leak`` (a shut travelling valve that leaks 100 % or 140 % of the mean
  plunger displacement rate at the fluid load); ``unanchored`` (the tubing's
  stretch ``Ap^2 L / (E At)`` as the chamber's compliance -- the same linear
  equation; the tubing's mass ignored; 2 7/8 in tubing, and 2x that stretch);
  ``parted`` (the rods parted at 55 % or 75 % of the depth: the string above
  the part, with a negligible plunger, analysed as the whole string).
* quasi-static pump cards: a pump-load history built on the plunger motion of the
  well's full predicted card (its Gibbs downhole card), and the surface card that
  makes exactly this pump card, ``[U0, F0] = M [U_pump, F_pump]`` through the
  exact damped line (:func:`surface_from_pump`, 60 harmonics; the polished rod's
  motion is then what that pump card needs, close to the unit's):
  ``sv_leak`` (a leaking standing valve, incompressible liquid: the
  travelling valve opens only while the plunger outruns the leak,
  ``F = Fo max(0, 1 - |v| / v*)``, ``v*`` 50 % or 80 % of the peak plunger
  speed); ``worn_barrel`` (slippage in the middle 40 % of the barrel: the
  upstroke load dips by 35 % or 60 % of ``Fo``, a sin^2 bump);
  ``tag_down`` / ``tag_up`` (the plunger hits the bottom / top of the pump over
  the last 3 % of its stroke: a contact load growing linearly to 50 % or 100 %
  of ``Fo``).
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from ve_circuits.pump.predict import TaperedRods, example_well, predict_card
from ve_circuits.units import FT, IN, PSI, G
from ve_circuits.wells.downhole import downhole_card
from ve_circuits.wells.line import Damping, string_chain
from ve_circuits.wells.rodstring import rod_string

CLASSES = ("full", "pound", "gas", "tv_leak", "sv_leak", "tag_up", "tag_down", "unanchored",
           "worn_barrel", "parted")
TAPERS = {3000: [("7/8", 3000)], 4500: [("1", 1200), ("7/8", 1400), ("3/4", 1900)],
          6000: [("7/8", 2500), ("3/4", 3500)],
          # held out: wells the rules' ramps were not set on
          3800: [("7/8", 1600), ("3/4", 2200)],
          5200: [("1", 1300), ("7/8", 1600), ("3/4", 2300)]}
#: the classes made by predict_card; the others are constructed pump cards
PREDICTED = ("full", "pound", "gas", "tv_leak", "unanchored", "parted")
FLUID = 950.0  # kg/m^3
TUBING_AREA = 1.812 * IN**2  # 2 7/8 in tubing wall
STEEL_E = 30.5e6 * PSI


def grid(which: str = "tuning") -> list[tuple[int, float, float]]:
    """The tuning grid (18 wells: the cards the rules' ramps were set by looking at) or
    the held-out grid (8 wells of other depths, tapers, plungers and speeds)."""
    if which == "holdout":
        return [(d, p, s) for d in (3800, 5200) for p in (1.75, 2.25) for s in (6.5, 9.5)]
    return [(d, p, s) for d in (3000, 4500, 6000) for p in (1.5, 2.0)
            for s in (5.0, 8.0, 11.0)]


def base_well(depth: int, plunger: float, spm: float):
    string = rod_string(TAPERS[depth], units="oilfield", fluid_sg=FLUID / 999.0)
    rods = TaperedRods(string, segments=max(4, 16 // len(string.sections)))
    area = math.pi * (plunger * IN) ** 2 / 4
    pd = FLUID * G * depth * FT + 100 * PSI
    return example_well(rods=rods, plunger_diameter=plunger * IN, fluid_density=FLUID,
                        head_pressure=100 * PSI, intake_pressure=0.25 * pd, spm=spm,
                        chamber_volume=1.1 * area * 100 * IN, damping=0.3), string


def _predicted(well, string, label: str, severity: int):
    """The predict well of a predict-made class."""
    area, stroke = well.plunger_area, well.stroke
    if label == "pound":
        fill = (0.55, 0.75)[severity]
        head = well.intake_pressure + 101325.0 - well.valve_opening
        resistance = head * well.period / 2 / (fill * area * stroke)
        return replace(well, inflow_resistance=resistance), string
    if label == "tv_leak":
        beta = (1.0, 1.4)[severity]
        fo = well.discharge_pressure - well.intake_pressure
        rate = area * 2 * stroke / well.period
        return replace(well, tv_leak_resistance=fo / (beta * rate)), string
    if label == "unanchored":
        stretch = (1.0, 2.0)[severity] * area**2 * string.length / (STEEL_E * TUBING_AREA)
        return replace(well, bulk_modulus=well.chamber_volume / stretch), string
    if label == "gas":
        # free gas in the inflow at the intake pressure; the chamber is the gas chamber
        # (p V^n = const, n = 1) with the wells' 10 % dead volume (docs/pump.md)
        return replace(well, gas_fraction=(0.3, 0.5)[severity]), string
    if label == "parted":
        part = (0.55, 0.75)[severity] * string.length
        top, sections = 0.0, []
        for sec in string.sections:
            take = min(sec.length, part - top)
            if take > 0:
                sections.append(replace(sec, length=take))
            top += sec.length
        short = replace(string, sections=tuple(sections))
        rods = TaperedRods(short, segments=well.rods.segments)
        return replace(well, rods=rods, plunger_diameter=0.1 * IN, chamber_volume=1e-4,
                       intake_pressure=0.9 * (well.head_pressure + FLUID * G * part)), string
    return well, string


def _constructed_load(label: str, severity: int, x, v, f0, fo, well) -> np.ndarray:
    """A pump-load history of a constructed class on the plunger motion ``x``, ``v``."""
    s = (x - x.min()) / np.ptp(x)
    up = v > 0
    if label == "sv_leak":
        vstar = (0.5, 0.8)[severity] * np.abs(v).max()
        return np.where(up, f0, np.maximum(f0, fo * np.clip(1 - np.abs(v) / vstar, 0, 1)))
    if label == "worn_barrel":
        beta = (0.35, 0.6)[severity]
        bump = np.where((s > 0.3) & (s < 0.7), np.sin(np.pi * (s - 0.3) / 0.4) ** 2, 0.0)
        return np.where(up, f0 - beta * fo * bump, f0)
    if label in ("tag_down", "tag_up"):
        beta, d = (0.5, 1.0)[severity], 0.03
        if label == "tag_down":
            return f0 - beta * fo * np.clip((d - s) / d, 0, 1)
        return f0 + beta * fo * np.clip((s - 1 + d) / d, 0, 1) * up
    raise ValueError(label)


def _predict(well):
    """predict_card on 400 steps a stroke, 1200 if the valves chatter on the coarse grid."""
    try:
        return predict_card(well, steps=400)
    except ValueError:
        return predict_card(well, steps=1200)


def case(depth: int, plunger: float, spm: float, label: str, severity: int):
    """One labelled surface card: ``(card, rods, damping, well figures, truth)``."""
    well, string = base_well(depth, plunger, spm)
    damping = Damping("viscous", c=well.damping)
    truth = {}
    if label in PREDICTED:
        pwell, _ = _predicted(well, string, label, severity)
        pc = _predict(pwell)
        card = SimpleNamespace(t=pc.t, position=pc.surface_position, load=pc.surface_load,
                               period=pwell.period, source=f"{label}-{depth}-{plunger}-{spm}")
        if label == "pound":
            truth["fillage"] = valve_fillage(pc)
    else:
        pc = _predict(well)
        card = SimpleNamespace(t=pc.t, position=pc.surface_position, load=pc.surface_load,
                               period=well.period, source="base")
        dh = downhole_card(card, string, damping=damping)
        t = dh.t[:-1]
        x, f0 = dh.pump_position[:-1], dh.pump_load[:-1]
        fo = (well.discharge_pressure - well.intake_pressure) * well.plunger_area
        f = _constructed_load(label, severity, x, np.gradient(x, t), f0, fo, well)
        xs, load = surface_from_pump(x, f, rods=string, damping=damping, period=well.period)
        card = SimpleNamespace(t=np.append(t, well.period), position=np.append(xs, xs[0]),
                               load=np.append(load, load[0]), period=well.period,
                               source=f"{label}-{depth}-{plunger}-{spm}")
    figures = SimpleNamespace(pump_depth=string.length, plunger_diameter=plunger * IN,
                              fluid_sg=FLUID / 999.0, tubing_pressure=100 * PSI,
                              casing_pressure=0.0, measured_production=None)
    return card, string, damping, figures, truth


def surface_from_pump(x, f, *, rods, damping, period, harmonics: int = 60):
    """The surface card of a pump card (plunger position and load, one open stroke on a
    uniform grid): ``[U0, F0] = M [U_pump, F_pump]`` harmonic by harmonic, the chain
    matrix of the exact damped line; the mean load plus the buoyant rod weight."""
    n = x.size
    k = min(harmonics, (n - 1) // 2)
    omega = 2 * np.pi * np.arange(1, k + 1) / period
    m = string_chain(1j * omega, rods.sections, damping)
    ux, fx = np.fft.rfft(x) / n, np.fft.rfft(f) / n
    su, sf = np.zeros_like(ux), np.zeros_like(fx)
    su[0], sf[0] = ux[0], fx[0] + rods.buoyant_weight
    su[1:k + 1] = m[:, 0, 0] * ux[1:k + 1] + m[:, 0, 1] * fx[1:k + 1]
    sf[1:k + 1] = m[:, 1, 0] * ux[1:k + 1] + m[:, 1, 1] * fx[1:k + 1]
    xs = np.fft.irfft(su * n, n)
    return xs - xs.min(), np.fft.irfft(sf * n, n)


def valve_fillage(pc) -> float:
    """The fillage by construction of an intake-limited predicted card: the plunger
    position where the simulated travelling valve opens on the downstroke (its located
    switch event, the first after the top of the stroke), from the bottom of the
    plunger's travel, over its gross stroke.  (Not where the void collapses: on a deep
    fast well the plunger rebounds after the collapse and the standing valve keeps
    filling the chamber; the valve opens later.)"""
    t, x = pc.t, pc.pump_position
    top = t[int(np.argmax(x))]
    opens = sorted(e.time for e in pc.response.events
                   if e.index == 1 and e.on and top <= e.time <= t[-1])
    if not opens:
        raise ValueError("the travelling valve never opens on the downstroke")
    return float((np.interp(opens[0], t, x) - x.min()) / np.ptp(x))


def _one(args):
    from ve_circuits.wells.cardanalysis import analyze_card
    from ve_circuits.wells.cardclass import classify_card

    depth, plunger, spm, label, severity = args
    try:
        card, rods, damping, figures, truth = case(depth, plunger, spm, label, severity)
    except ValueError as err:  # predict refused or chattered: counted, never dropped silently
        return label, None, 0.0, None, math.nan, f"{label}-{depth}-{plunger}-{spm}", \
            {"error": str(err)[:200]}
    dh = downhole_card(card, rods, damping=damping)
    a = analyze_card(dh, figures, rods=rods)
    result = classify_card(dh, a.construction)
    return label, result.name, result.confidence, truth.get("fillage"), a.fillage, \
        card.source, dict(result.features)


def run(jobs: int = 2, which: str = "tuning"):
    items = [(d, p, s, label, sev) for d, p, s in grid(which) for label in CLASSES
             for sev in (0, 1)]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(_one, items, chunksize=4))


def confusion_markdown(rows) -> str:
    index = {c: i for i, c in enumerate(CLASSES)}
    m = np.zeros((len(CLASSES), len(CLASSES)), dtype=int)
    for truth, got, *_ in rows:
        m[index[truth], index.get(got, 0)] += 1
    correct = int(np.trace(m))
    lines = [f"{correct} of {len(rows)} cards classified correctly "
             f"({correct / len(rows):.1%}); rows: the true class, columns: the class given.", "",
             "| true \\ given | " + " | ".join(CLASSES) + " |",
             "|---|" + "---|" * len(CLASSES)]
    for c in CLASSES:
        lines.append(f"| {c} | " + " | ".join(str(v) for v in m[index[c]]) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--grid", choices=("tuning", "holdout"), default="tuning")
    args = p.parse_args(argv)
    rows = run(args.jobs, args.grid)
    failed = [r for r in rows if r[1] is None]
    rows = [r for r in rows if r[1] is not None]
    print(confusion_markdown(rows))
    for *_, source, info in failed:
        print(f"- not generated: {source}: {info['error']}")
    print()
    for truth, got, conf, _, _, source, feats in rows:
        if truth != got:
            print(f"- {source}: {truth} given as {got} ({conf:.0%}): "
                  + ", ".join(f"{k} {v:.3g}" for k, v in feats.items()), file=sys.stderr)
    fills = [(t, f) for _, _, _, t, f, *_ in rows if t is not None]
    for _, _, _, t, f, source, _ in rows:
        if t is not None:
            print(f"  fillage {source}: reported {f:.2%}, valve opens at {t:.2%}",
                  file=sys.stderr)
    worst = max(abs(f - t) for t, f in fills)
    print(f"fillage of {len(fills)} intake-limited cards: worst |reported - travelling-valve "
          f"opening| = {worst:.2%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
