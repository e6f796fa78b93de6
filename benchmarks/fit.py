"""Benchmark: fitting dynamometer cards.

Run from the repository root::

    PYTHONPATH=. python benchmarks/fit.py [--repeats 5] [--cards 16]

(a) time to fit one card: netlists/kelvin.net, ``--fit m,c0,k0 --scale``
    (three netlist parameters in log space + scale + origin by variable
    projection), on both shipped cards; median over the repeats.  Target:
    under 1 s.
(b) cards per second over a folder: ``--cards`` copies of the shipped Kelvin
    card with fresh noise, fitted one after the other in this process, and
    through ``ve-circuits fit --card DIR`` (a process pool over all cores,
    start-up included).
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
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ve_circuits.netlist.parser import read_netlist  # noqa: E402
from ve_circuits.wells.cards import read_card, write_card  # noqa: E402
from ve_circuits.wells.fit import PeriodicModel, fit_card  # noqa: E402

CARDS = ROOT / "netlists" / "data" / "cards"


def one_card(repeats: int) -> None:
    net = read_netlist(ROOT / "netlists" / "kelvin.net")
    for name in ("kelvin_known.csv", "rodstring_20seg.csv"):
        card = read_card(CARDS / name)
        times, res = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = fit_card(net, card, free=["m", "c0", "k0"])
            times.append(time.perf_counter() - t0)
        assert res is not None
        t0 = time.perf_counter()
        PeriodicModel(net, ["m", "c0", "k0"])
        compile_s = time.perf_counter() - t0
        print(f"(a) {name}: median {statistics.median(times):.3f} s (min {min(times):.3f}) "
              f"per fit, {res.evaluations} periodic responses, {res.iterations} Jacobians, "
              f"NRMSE {res.nrmse:.4g}; of which compiling the model {compile_s:.3f} s")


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
        print(f"(b) {n_cards} cards, one process: {seq:.2f} s = {n_cards / seq:.2f} cards/s")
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
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cards", type=int, default=16)
    args = parser.parse_args()
    one_card(args.repeats)
    folder(args.cards)


if __name__ == "__main__":
    main()
