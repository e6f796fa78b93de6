"""Benchmark the exact-event friction engine (issue 21): events per second.

(a) A 1 kg block on a 1e4 N/m spring with a small Coulomb friction (Fs = Fk = 1e-3 N)
released 0.5 m out: it reverses every pi/100 s, two events per reversal (stick,
then slip the other way at the same instant), and the amplitude falls by only
4e-7 m per cycle, so it keeps reversing for the whole run.  Each run reports the
events located, the wall and CPU time of the one ``simulate_nonlinear`` call (the first
in the process: the modules it imports on first use are in it), events per second and
the largest event-time error against the closed form n pi / w.  ``--belt``: the block
dragged by a belt (stick-slip for ever: finite stick phases, two events a cycle), event
times against the closed form of tests/timedomain/test_friction.py.

(b) ``--deviated N``: the predicted card of the example well (4,000 ft of 7/8 in rods)
in N segments along a build survey (vertical to 1,000 ft, 3 deg/100 ft to 30 deg),
mu = 0.2, stroke after stroke to the periodic steady state
(:func:`ve_circuits.pump.deviated.predict_deviated`); a Coulomb drag on every rod node
with a side load (the vertical top has none: 76 of 100 nodes drag), each stroke's time
printed.  ``--steps`` is the grid, by default the product's own (``predict_deviated``'s and
the command line's: 2,000 steps a stroke).  ``--steps 1000`` is the case the sessions up to
the thirteenth timed: at 100 segments 1,000 steps give 0.79 a period of the rods' fastest
mode, which ``predict`` flags, and the sampled motion's velocity kinks at every step kick
the rods into 30 % more stick/slip events than the motion itself makes (672 a stroke
against 516 at 2,000 steps and 512 at 4,000; the drag is the same to 5 digits).
``--surface``: the same build from the surface, so that every rod node drags.
Each deviated line is followed by its ratio to the oscillator's 10^5 events timed in the
same process.  The sixteenth session took it for what a case takes where the oscillator
takes 1 s; the seventeenth found the two do not slow alike under this VM's contention
(plain floats against numpy on a few hundred states: the ratio of one code 4.2-5.4 when
the oscillator ran fast, 2.6-3.8 when it ran slow), so it is a rough reading only.
``--repeat N``: each case N times, the oscillator timed again after each run, and each
run's ratio taken to the mean of the oscillator's runs just before and after it; then the
least and the median of the times and the ratios (the least is the best reading of what
the code costs on this machine).  ``--warm``: each case run twice in the process.  Only
the process's first run pays the modules it imports on first use (scipy.linalg's import
alone is 0.2-0.5 s), and each line says which it is; every cache of the engine is its
run's own, so a second run builds all its modes again.  Each prints the nodes that drag,
and what the engine's byte-bounded caches kept and dropped, and whether the bound shaped
the run.

(c) ``--stiff``: a 1 kg mass dropped 0.1 m onto a stop (k = 1e6 N/m) with contact damping
d = 1e5 and 1e7 N s/m, 2 s on a 2 ms grid, with the energy balance, against the closed
form of the contact phase (the energy gravity gave the stop). (``solve_ivp``'s Radau as
a reference did not finish either drop within 15 minutes here; the engine before its
exact power integrals took 34 and 33 s, benchmarks/README.md.)

OpenBLAS runs one thread unless ``OPENBLAS_NUM_THREADS`` says otherwise (printed).

    PYTHONPATH=. python benchmarks/nonlinear.py --events 100000 --belt --deviated 100 --surface
"""

from __future__ import annotations

import os

# One BLAS thread unless the caller says otherwise: the engine's products are small (a
# few hundred states), and on a shared 2-core machine a threaded BLAS only contends
# (measured at load 2-3: main's deviated run took 42-122 s threaded, 25-46 s with one thread).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # after the BLAS thread setting, which must precede numpy
import inspect
import math
import sys
import time

import numpy as np

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netfriction import simulate_nonlinear


def run(events: int) -> dict[str, float]:
    m, k, f = 1.0, 1.0e4, 1.0e-3
    w = math.sqrt(k / m)
    half = math.pi / w
    t_end = (events // 2) * half + 0.5 * half
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a 0 Fs={f}\n.ic x(K1)=0.5")
    start, cpu = time.perf_counter(), time.process_time()
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=t_end, dt=half / 3.7,
                           max_events=events + 10)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    times = np.array([e.time for e in r.events if e.after == "stick"])
    n = np.arange(1, times.size + 1)
    return {"events": len(r.events), "wall": wall, "cpu": cpu, "rate": len(r.events) / wall,
            "error": float(np.max(np.abs(times - n * half)))}


def belt(events: int) -> dict[str, float]:
    """The block on a spring dragged by a belt at 0.1 m/s (Fs 10 N, Fk 6 N, k 400 N/m)."""
    m, k, fs, fk, vb = 1.0, 400.0, 10.0, 6.0, 0.1
    w = math.sqrt(k / m)
    t1 = math.asin(vb * k / (w * fk)) / w
    t2 = t1 + (fs / k - fk / k * (1 - math.cos(w * t1))) / vb
    delta = (fs - fk) / k
    slip, stick = (math.pi + 2 * math.atan2(vb / w, delta)) / w, 2 * delta / vb
    cycles = events // 2
    net = parse_netlist(f"M1 a {m}\nK1 a 0 {k}\nY1 a belt Fs={fs} Fk={fk}\nV1 belt 0 {vb}")
    start, cpu = time.perf_counter(), time.process_time()
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=t2 + cycles * (slip + stick) - 0.01,
                           dt=slip / 4.3, max_events=events + 10)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    got = np.array([e.time for e in r.events])
    expected = np.concatenate([[t1, t2], t2 + np.repeat(np.arange(1, cycles), 2)
                               * (slip + stick) - np.tile([stick, 0.0], cycles - 1)])
    count = min(got.size, expected.size)
    return {"events": len(r.events), "wall": wall, "cpu": cpu, "rate": len(r.events) / wall,
            "error": float(np.max(np.abs(got[:count] - expected[:count])))}


def deviated(segments: int, *, kickoff: float = 1000.0, steps: int) -> dict[str, float]:
    """The example well in ``segments`` segments along a build from ``kickoff`` [ft], on
    ``steps`` grid steps a stroke; the wall time of each stroke too."""
    from ve_circuits.pump.deviated import predict_deviated
    from ve_circuits.pump.predict import bar_rods, example_well, fastest_rod_period, rod_ladder
    from ve_circuits.units import FT, IN
    from ve_circuits.wells.survey import Survey

    well = example_well(rods=bar_rods(length=4000 * FT, diameter=0.875 * IN,
                                      segments=segments))
    md = np.arange(0.0, 5001.0, 100.0) * FT
    inc = np.radians(np.clip((md / FT - kickoff) * 0.03, 0.0, 30.0))
    laps = []

    def lap(stroke: int, change: float, events: int) -> None:
        laps.append(time.perf_counter())

    start, cpu = time.perf_counter(), time.process_time()
    d = predict_deviated(well, Survey(md, inc, np.full(md.size, np.pi / 4)), friction=0.2,
                         steps=steps, on_stroke=lap)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    fastest = fastest_rod_period(rod_ladder(well.rods, damping=0.0))
    return {"events": d.events, "strokes": d.card.periods, "wall": wall, "cpu": cpu,
            "drag": d.drag_energy, "cache": d.cache,
            "dragging": int(np.count_nonzero(d.side_load[1:] > 0)),
            "laps": np.diff([start, *laps]), "per_mode": fastest / (well.period / steps)}


def _kept(cache: dict) -> str:
    """What the engine's byte-bounded caches kept, and whether the bound shaped the run."""
    from ve_circuits.timedomain.friction import MODE_CACHE_BYTES, MODULI_CACHE_BYTES

    parts = [f"{name} {built} built, {dropped} dropped for room ({rebuilt} of them asked for "
             f"again and rebuilt), {used / 2**20:.0f} MiB"
             for name, (built, dropped, used, rebuilt) in cache.items()]
    rebuilt = sum(c[3] for c in cache.values())
    dropped = sum(c[1] for c in cache.values())
    return (f"  engine caches (bounds {MODE_CACHE_BYTES / 2**20:.0f} MiB each for modes and "
            f"forms, {MODULI_CACHE_BYTES / 2**20:.0f} MiB moduli; BLAS threads "
            f"{os.environ.get('OPENBLAS_NUM_THREADS', 'default')}): " + "; ".join(parts)
            + ("; the bound shaped the time by the rebuilds (the same numbers)" if rebuilt
               else "; the bound dropped entries never asked for again: it did not shape the "
               "time" if dropped else "; the bound did not bind"))


def rod(segments: int) -> dict[str, float]:
    """A chain of ``segments`` masses (20 kg) and springs (2e6 N/m) driven at the top
    by a velocity SIN(0 0.3 0.1), a Coulomb friction of 200 N at every node and a
    dashpot at the bottom: one 10 s stroke from rest (not the periodic steady state)."""
    lines = ["V1 n0 0 SIN(0 0.3 0.1)"]
    for i in range(1, segments + 1):
        lines += [f"K{i} n{i - 1} n{i} 2e6", f"M{i} n{i} 20", f"Y{i} n{i} 0 Fs=200"]
    lines.append(f"D1 n{segments} 0 500")
    net = parse_netlist("\n".join(lines))
    start = time.perf_counter()
    r = simulate_nonlinear(net, outputs=[f"x(n{segments})"], t_end=10.0, dt=0.01)
    return {"events": len(r.events), "wall": time.perf_counter() - start}


def _stop_closed_form(d: float, m=1.0, k=1e6, h=0.1, T=2.0, g=9.81) -> float:
    """The energy into the stop at ``T``: ``m g (h + p) - m p'^2 / 2`` from the contact
    phase's ``m p'' + d p' + k p = m g`` (overdamped), ``p(0) = 0``, ``p'(0) = v0``."""
    t0 = math.sqrt(2 * h / g)
    root = math.sqrt(d * d - 4 * m * k)
    r1, r2 = (-d + root) / (2 * m), (-d - root) / (2 * m)
    pe = m * g / k
    a = (g * t0 + r2 * pe) / (r1 - r2)
    b = -pe - a
    t = T - t0
    p = pe + a * math.exp(r1 * t) + b * math.exp(r2 * t)
    v = r1 * a * math.exp(r1 * t) + r2 * b * math.exp(r2 * t)
    return m * g * (h + p) - 0.5 * m * v * v


def stiff(d: float) -> dict[str, float]:
    """The drop onto a damped stop (module notes) by the engine, and the closed form."""
    m, k, h, g, T = 1.0, 1e6, 0.1, 9.81, 2.0
    net = parse_netlist(f"M1 a {m}\nF1 a 0 {-m * g}\nG1 a 0 k={k:g} d={d:g} gap={h}")
    start = time.perf_counter()
    r = simulate_nonlinear(net, outputs=["x(a)"], t_end=T, dt=0.002, energy=True)
    return {"wall": time.perf_counter() - start, "events": len(r.events),
            "energy": r.energy.taken["G1"][-1], "closes": abs(r.energy.relative),
            "closed": _stop_closed_form(d)}


def _deviated_cases(args: argparse.Namespace, reference: float) -> None:
    """The deviated well's cases (``--deviated``, ``--surface``, ``--warm``, ``--repeat``),
    each printed with its ratio to the oscillator's 10^5 events (``reference`` s)."""
    cases = (1000.0, 0.0) if args.surface else (1000.0,)
    runs = [k for k in cases for _ in range(max(args.repeat, 2 if args.warm else 1))]
    seen: dict[float, list[tuple[float, float]]] = {}
    for n, kickoff in enumerate(runs):
        # only the process's first run pays the imports (scipy.linalg: ~0.2-0.5 s)
        how = (" (the process's first: its first-use imports in it)" if n == 0 else
               " (imports done)")
        out = deviated(args.deviated, kickoff=kickoff, steps=args.steps)
        before = reference
        if args.repeat > 1:  # the oscillator again: the mean of the runs around this one
            again = run(args.events)
            reference = again["wall"] * 1e5 / max(again["events"], 1)
            bracket = 0.5 * (before + reference)
            seen.setdefault(kickoff, []).append((out["wall"], out["wall"] / bracket))
        laps = ", ".join(f"{x:.2f}" for x in out["laps"])
        print(f"deviated well{how}, {args.deviated} segments, build from {kickoff:.0f} ft, "
              f"drag at {out['dragging']} of {args.deviated} nodes, {args.steps} steps a "
              f"stroke ({out['per_mode']:.2f} a period of the rods' fastest mode): "
              f"periodic steady state after {out['strokes']} strokes ({laps} s each), "
              f"{out['events']} events in the last stroke, {out['wall']:.2f} s wall, "
              f"{out['cpu']:.2f} s CPU; drag {out['drag']:.0f} J per stroke")
        # (a rough reading of the machine's speed in the same minutes: module notes)
        if args.repeat > 1:
            print(f"  ratio to the oscillator's 10^5 events just before and after it "
                  f"({before:.2f} and {reference:.2f} s): {seen[kickoff][-1][1]:.2f}")
        else:
            print(f"  ratio to the oscillator's 10^5 events in this process: "
                  f"{out['wall'] / reference:.2f} (a rough reading: module notes)")
        print(_kept(out["cache"]))
    for kickoff, got in seen.items():
        walls, ratios = (np.array(x) for x in zip(*got, strict=True))
        first = " (the process's first run, with its imports, among them)" if \
            kickoff == runs[0] else ""
        print(f"build from {kickoff:.0f} ft, {len(got)} runs: wall least "
              f"{walls.min():.2f} s, median {np.median(walls):.2f} s; ratio least "
              f"{ratios.min():.2f}, median {np.median(ratios):.2f}{first}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=20000)
    parser.add_argument("--rod", type=int, default=0, metavar="N",
                        help="also run an N-segment rod chain with friction at every node")
    parser.add_argument("--belt", action="store_true", help="also the belt-driven stick-slip")
    parser.add_argument("--stiff", action="store_true",
                        help="also the drop onto a heavily damped stop (energy exact)")
    parser.add_argument("--deviated", type=int, default=0, metavar="N",
                        help="also the example well in N segments in a deviated hole")
    parser.add_argument("--surface", action="store_true",
                        help="with --deviated: also the build from the surface (every node "
                        "drags)")
    parser.add_argument("--warm", action="store_true",
                        help="with --deviated: time each case a second time in the same "
                        "process too (its imports done; the engine's caches are each run's "
                        "own)")
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help="with --deviated: run each case N times, the oscillator timed "
                        "again after each run (a run's ratio is to the mean of the "
                        "oscillator's runs just before and after it), then the least and "
                        "the median of the times and ratios")
    parser.add_argument("--steps", type=int, default=None,
                        help="with --deviated: grid steps a stroke (default: predict's own, "
                        "2000; the sessions up to the thirteenth timed 1000; the rods' fastest "
                        "mode needs 2 a period, about 2,530 at 100 segments)")
    args = parser.parse_args()
    if args.steps is None:  # the product's own grid: predict_deviated's default
        from ve_circuits.pump.deviated import predict_deviated

        args.steps = inspect.signature(predict_deviated).parameters["steps"].default
    if sys.flags.dont_write_bytecode:  # the timed calls import modules on first use
        print("PYTHONDONTWRITEBYTECODE is set: modules without a current .pyc are compiled "
              "inside the timed calls (a user's install has them; run compileall first)",
              flush=True)
    out = run(args.events)
    reference = out["wall"] * 1e5 / max(out["events"], 1)  # the oscillator's 10^5 events
    print(f"friction oscillator: {out['events']} events in {out['wall']:.2f} s wall, "
          f"{out['cpu']:.2f} s CPU ({out['rate']:.0f} events/s); event times within "
          f"{out['error']:.2g} s of n pi/w")
    if args.belt:
        out = belt(args.events)
        print(f"belt stick-slip: {out['events']} events in {out['wall']:.2f} s wall, "
              f"{out['cpu']:.2f} s CPU ({out['rate']:.0f} events/s); event times within "
              f"{out['error']:.2g} s of the closed form")
    if args.deviated:
        if not 1 <= args.repeat <= 20:
            parser.error("--repeat takes 1 to 20 runs")
        _deviated_cases(args, reference)
    if args.stiff:
        for d in (1e5, 1e7):
            out = stiff(d)
            print(f"drop onto a stop, d = {d:g} N s/m: engine {out['wall']:.2f} s, energy "
                  f"into the stop {out['energy']:.12g} J (closed form {out['closed']:.12g}, "
                  f"{abs(out['energy'] / out['closed'] - 1):.1e} off; balance closes to "
                  f"{out['closes']:.1e})")
    if args.rod:
        out = rod(args.rod)
        print(f"rod chain, {args.rod} segments, friction at every node, one stroke: "
              f"{out['events']} events in {out['wall']:.2f} s")


if __name__ == "__main__":
    main()
