"""Benchmark: the fits as users wait for them -- whole process and in process (issue 25).

Run from the repository root::

    python benchmarks/fits.py [--old /tmp/fits-old] [--repeats 3] [--parallel]

``--old`` is a checkout of the previous code (``git worktree add --detach
/tmp/fits-old main``); both trees run with this interpreter, side by side in
one run, alternating.  Cases:

(a) ``ve-circuits fit-rods rodstring_20seg.csv --rods rodstring_20seg.toml
    --model all`` (282 samples; the four damping models and the other pump shape:
    five fits);
(b) ``ve-circuits fit kelvin.net --card CARD --fit m,c0,k0 --scale`` with the
    default 8 starts, on ``rodstring_20seg.csv`` resampled uniformly to 456
    samples (written to a temporary folder: the shipped cards have 282, 282, 400
    and 200 samples) and on ``kelvin_known.csv`` (282).

*Whole process*: the command as a subprocess (``python -m ve_circuits``), wall
and CPU (children's user + system) time, median of ``--repeats``.  Bytecode is
compiled first (``compileall``) for both trees: this machine sets
``PYTHONDONTWRITEBYTECODE``, without which every process would compile every
module from source, which an installed package never does.  *In process*: the
same command through ``ve_circuits.cli.app.main`` in one process, after a first
run (imports done, caches warm), median of ``--repeats``.  The load average is
printed before and after: on the shared 2-core machine wall times under load are
several times a quiet machine's; the CPU time of these single-threaded runs is
the better estimate of a quiet wall time.

``--parallel``: the four damping models of (a) in one process serially and over a
process pool of 2 (fork), the pool's start included.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CARDS = "netlists/data/cards"
RODS = "netlists/data/rods/rodstring_20seg.toml"

IN_PROCESS = """
import io, sys, time, statistics
from contextlib import redirect_stdout
from ve_circuits.cli.app import main
argv = sys.argv[2:]
repeats = int(sys.argv[1])
def run():
    with redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except SystemExit:
            pass
run()
wall, cpu = [], []
for _ in range(repeats):
    t0, c0 = time.perf_counter(), time.process_time()
    run()
    wall.append(time.perf_counter() - t0)
    cpu.append(time.process_time() - c0)
print(statistics.median(wall), statistics.median(cpu))
"""


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def whole_process(tree: Path, argv: list[str], repeats: int) -> tuple[float, float, int]:
    """Median wall and CPU seconds of the command as a fresh process, and its exit code."""
    walls, cpus, code = [], [], 0
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "ve_circuits", *argv], cwd=tree,
                              env=_env(tree), capture_output=True, text=True)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        code = proc.returncode
        if code not in (0, 1):
            raise SystemExit(f"{tree}: {' '.join(argv)} failed ({code}): {proc.stderr[-2000:]}")
    return statistics.median(walls), statistics.median(cpus), code


def in_process(tree: Path, argv: list[str], repeats: int) -> tuple[float, float]:
    out = subprocess.run([sys.executable, "-c", IN_PROCESS, str(repeats), *argv], cwd=tree,
                         env=_env(tree), capture_output=True, text=True, check=True)
    wall, cpu = out.stdout.split()[-2:]
    return float(wall), float(cpu)


def card_456(folder: Path) -> Path:
    """``rodstring_20seg.csv`` resampled uniformly to 456 samples."""
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from ve_circuits.wells.cards import read_card, write_card

    card = read_card(ROOT / CARDS / "rodstring_20seg.csv")
    t = np.arange(456) * card.period / 456
    path = folder / "rodstring_456.csv"
    write_card(path, t, np.interp(t, card.t, card.position), np.interp(t, card.t, card.load),
               spm=card.spm, notes=("rodstring_20seg.csv resampled uniformly to 456 samples",))
    return path


def _load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def compare(trees: list[tuple[str, Path]], repeats: int, folder: Path) -> None:
    card = card_456(folder)
    cases = [
        ("fit-rods --model all (282 samples)",
         ["fit-rods", f"{CARDS}/rodstring_20seg.csv", "--rods", RODS, "--model", "all"]),
        ("fit kelvin, 8 starts, 456 samples",
         ["fit", "netlists/kelvin.net", "--card", str(card), "--fit", "m,c0,k0", "--scale"]),
        ("fit kelvin, 8 starts, kelvin_known (282)",
         ["fit", "netlists/kelvin.net", "--card", f"{CARDS}/kelvin_known.csv",
          "--fit", "m,c0,k0", "--scale"]),
    ]
    for _, tree in trees:
        subprocess.run([sys.executable, "-m", "compileall", "-q", "ve_circuits"], cwd=tree,
                       env=_env(tree), check=True, capture_output=True)
    print(f"load average at the start {_load()} (1/5/15 min) on {os.cpu_count()} cores; "
          f"medians of {repeats}; bytecode compiled for both trees")
    print(f"  {'case':<42} {'tree':<5} {'whole process wall / CPU':>26} "
          f"{'in process wall / CPU':>24}")
    for name, argv in cases:
        for label, tree in trees:
            w, c, code = whole_process(tree, argv, repeats)
            iw, ic = in_process(tree, argv, repeats)
            print(f"  {name:<42} {label:<5} {w:>11.3f} / {c:.3f} s (exit {code}) "
                  f"{iw:>10.3f} / {ic:.3f} s")
    print(f"load average at the end {_load()}")


def parallel(repeats: int) -> None:
    """The four damping models serially and over a pool of 2 processes."""
    sys.path.insert(0, str(ROOT))
    import multiprocessing as mp

    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.rodfit import fit_rod_damping
    from ve_circuits.wells.rodstring import read_rods

    card = read_card(ROOT / CARDS / "rodstring_20seg.csv")
    rods = read_rods(ROOT / RODS)
    models = ["viscous", "kelvin-voigt", "maxwell", "sls"]
    global _ONE

    def _one(model: str) -> float:
        return fit_rod_damping(card, rods, model=model).fit.cost

    _ONE = _one
    _one(models[0])  # warm
    serial, pooled = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        a = [_one(m) for m in models]
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with mp.get_context("fork").Pool(2) as pool:
            b = pool.map(_call, models)
        pooled.append(time.perf_counter() - t0)
        assert a == b
    print(f"(p) four damping models, load {_load()}: serial {statistics.median(serial):.3f} s, "
          f"pool of 2 (fork, start included) {statistics.median(pooled):.3f} s")


_ONE = None


def _call(model: str) -> float:
    return _ONE(model)  # type: ignore[misc]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", type=Path, help="a checkout of the previous code")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parallel", action="store_true")
    args = parser.parse_args()
    trees = [("new", ROOT)] + ([("old", args.old.resolve())] if args.old else [])
    with tempfile.TemporaryDirectory() as tmp:
        compare(trees, args.repeats, Path(tmp))
    if args.parallel:
        parallel(args.repeats)


if __name__ == "__main__":
    main()
