"""Benchmark: fitting dynamometer cards (issue 13 item 4: 8 starts < 1 s on a 300-sample card).

Run from the repository root::

    PYTHONPATH=. python benchmarks/fit.py [--repeats 3] [--cards 16]

(a) one card, netlists/kelvin.net ``--fit m,c0,k0 --scale`` with 8 starts (the
    default), on three cards: ``kelvin_known.csv`` (282 samples, Kelvin +
    noise), ``rodstring_20seg.csv`` (282 samples of a 20-segment rod string)
    and the same rod-string card resampled to 300 uniform samples.  Side by
    side, in the same process, the reference: the engine and optimiser of the
    previous release (periodic response by a zero-state ``simulate_lti`` run
    plus an eigen-form correction; central-difference Jacobians; every start
    run to convergence).  Medians over the repeats; the two must reach the same
    NRMSE.  Target: < 1 s.
(b) cards per second over a folder: ``--cards`` copies of the Kelvin card with
    fresh noise, fitted in this process and through ``ve-circuits fit --card
    DIR`` (a process pool over all cores, start-up included).
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import sys
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import ve_circuits.wells.fit as fitmod  # noqa: E402
from ve_circuits import fitting  # noqa: E402
from ve_circuits.netlist.parser import read_netlist  # noqa: E402
from ve_circuits.timedomain.lti import periodic_steady_state, simulate_lti  # noqa: E402
from ve_circuits.wells.cards import read_card, write_card  # noqa: E402
from ve_circuits.wells.fit import PeriodicModel, fit_card  # noqa: E402

CARDS = ROOT / "netlists" / "data" / "cards"


class ReferenceModel(PeriodicModel):
    """The previous release's periodic response (zero-state run + eigen-form correction)."""

    def evaluate(self, params, t, load):
        A, B, C, D, D1 = self.matrices(params)
        g0 = float(D[0, 0] - (C @ np.linalg.solve(A, B))[0, 0])
        lam, V = np.linalg.eig(A)
        T = float(t[-1] - t[0])
        W = np.linalg.inv(V)
        if np.linalg.cond(V, 1) > 1e6 or np.any(lam.real * T >= -1e-9):
            return periodic_steady_state(A, B, C, D, t, load, D1=D1).y[:, 0], g0
        zs = simulate_lti(A, B, C, D, t, load, D1=D1, method="modal")
        q = (W @ zs.x[-1]) / (1.0 - np.exp(lam * T))
        free = (np.exp(np.outer(t - t[0], lam)) * (C @ V)[0]) @ q
        return zs.y[:, 0] + free.real, g0


def reference_minimise(residual, starts, lo, hi, **_):
    """Central differences, every start to convergence (the previous optimiser)."""
    return fitting.minimise(residual, starts, lo, hi, jacobian=fitting.central_jacobian(residual),
                            early_exit=False)


def resampled(card, n: int):
    t = np.arange(n) * card.period / n
    x = np.interp(t, card.t, card.position)
    f = np.interp(t, card.t, card.load)
    return replace(card, t=np.append(t, card.period), position=np.append(x, x[0]),
                   load=np.append(f, f[0]), source=f"{card.source} resampled to {n}")


def timed(fn, repeats: int):
    """Median wall and CPU seconds (on a shared machine the CPU time of this
    single-threaded process is the better estimate of a quiet machine's wall time)."""
    times, cpu, res = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return (statistics.median(times), statistics.median(cpu)), res


def one_card(repeats: int) -> None:
    net = read_netlist(ROOT / "netlists" / "kelvin.net")
    rod = read_card(CARDS / "rodstring_20seg.csv")
    cards = [("kelvin_known.csv (282)", read_card(CARDS / "kelvin_known.csv")),
             ("rodstring_20seg.csv (282)", rod), ("rodstring resampled (300)", resampled(rod, 300))]
    free = ["m", "c0", "k0"]
    print(f"(a) one card, Kelvin --fit m,c0,k0 --scale, 8 starts; median of {repeats}; load "
          f"average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; ratio of CPU times")
    print(f"    {'card':<27} {'ve_circuits wall/CPU':>21} {'responses':>9} "
          f"{'reference wall/CPU':>19} {'responses':>9} {'ratio':>6}  NRMSE (new / reference)")
    for name, card in cards:
        model = PeriodicModel(net, free)
        new_s, new = timed(lambda card=card, model=model: fit_card(net, card, free=free,
                                                                   n_starts=8, model=model),
                           repeats)
        ref_model = ReferenceModel(net, free)
        saved = fitmod.minimise
        fitmod.minimise = reference_minimise
        try:
            ref_s, ref = timed(lambda card=card, m=ref_model: fit_card(net, card, free=free,
                                                                       n_starts=8, model=m),
                               repeats)
        finally:
            fitmod.minimise = saved
        print(f"    {name:<27} {new_s[0]:>9.3f} / {new_s[1]:.3f} s {new.evaluations:>9} "
              f"{ref_s[0]:>8.3f} / {ref_s[1]:.3f} s {ref.evaluations:>9} "
              f"{ref_s[1] / new_s[1]:>5.1f}x  {new.nrmse:.6g} / {ref.nrmse:.6g}")
    t0 = time.perf_counter()
    PeriodicModel(net, free)
    print(f"    (the model is compiled once per card outside the timing: "
          f"{time.perf_counter() - t0:.3f} s)")


def folder(n_cards: int) -> None:
    base = read_card(CARDS / "kelvin_known.csv")
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(n_cards):
            pos = base.position[:-1] + rng.normal(0, 0.1 * 0.0254, base.n_samples)
            write_card(Path(tmp) / f"card{i:03d}.csv", base.t[:-1], pos, base.load[:-1],
                       spm=base.spm)
        net = read_netlist(ROOT / "netlists" / "kelvin.net")
        model = PeriodicModel(net, ["m", "c0", "k0"])
        t0 = time.perf_counter()
        for path in sorted(Path(tmp).glob("*.csv")):
            fit_card(net, read_card(path), free=["m", "c0", "k0"], model=model)
        seq = time.perf_counter() - t0
        print(f"(b) {n_cards} cards, one process, 8 starts each: {seq:.2f} s = "
              f"{n_cards / seq:.2f} cards/s")
        from ve_circuits.cli.fit import register

        parser = argparse.ArgumentParser(prog="ve-circuits")
        register(parser.add_subparsers(dest="command"))
        args = parser.parse_args(["fit", str(ROOT / "netlists" / "kelvin.net"), "--card", tmp,
                                  "--fit", "m,c0,k0", "--scale"])
        t0 = time.perf_counter()
        with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
            args.run(args)
        par = time.perf_counter() - t0
        print(f"(b) {n_cards} cards, 've-circuits fit --card DIR' on {os.cpu_count()} cores: "
              f"{par:.2f} s = {n_cards / par:.2f} cards/s (pool start-up included)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cards", type=int, default=16)
    args = parser.parse_args()
    one_card(args.repeats)
    folder(args.cards)


if __name__ == "__main__":
    main()
