"""BLAS threads in the command line: its default (one thread) against as many as the cores.

Run: ``python benchmarks/threads.py [--repeats 3]``

Each command runs as a fresh process, alternately with no thread variable set (the
command line then takes one BLAS thread: ``ve_circuits.cli.app.one_blas_thread``) and
with ``OPENBLAS_NUM_THREADS`` = the core count (what OpenBLAS takes by itself when
nothing is set, i.e. the command line before that default); medians of wall time, the
ratio, and the machine's load (the contention of spinning threads with other busy
processes is the point: state the load with the figures).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ve_circuits.cli.app import THREAD_VARIABLES

ROOT = Path(__file__).resolve().parents[1]


def _ladder(path: Path, n: int) -> Path:
    """A chain of ``n`` masses and springs with dashpots to the frame, driven at its top."""
    lines = ["F1 n1 0 SIN(0 1 1)"] + [f"M{i} n{i} 2" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} 300" for i in range(1, n)] + [f"K{n} n{n} 0 300"]
    lines += [f"D{i} n{i} 0 0.5" for i in range(1, n + 1)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _run(argv: list[str], threads: str | None, cwd: Path) -> float:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    if threads is not None:
        env["OPENBLAS_NUM_THREADS"] = threads
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ve_circuits", *argv], check=True,
                   capture_output=True, env=env, cwd=cwd)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cores = str(os.cpu_count() or 1)
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        big = _ladder(here / "ladder400.net", 400)
        cases = [
            ("predict --segments 100", ["predict", "--segments", "100"]),
            ("predict (20 segments, crank motion)", ["predict", "--motion", "crank"]),
            ("simulate a 400-mass ladder, 2 s", ["simulate", str(big), "--t-end", "2",
                                                 "--to", "x(n400)"]),
            ("fit-material prony, 3 arms", ["fit-material", str(
                ROOT / "netlists" / "materials" / "relaxation_6decades.csv"),
                "--model", "prony", "--arms", "3"]),
        ]
        print(f"load {os.getloadavg()[0]:.2f}, {cores} cores, medians of {args.repeats}")
        print(f"  {'command':<40} {'1 thread':>9} {cores + ' threads':>10} {'ratio':>6}")
        for name, argv in cases:
            one, many = [], []
            for _ in range(args.repeats):  # alternately: the same minutes for both
                one.append(_run(argv, None, here))
                many.append(_run(argv, cores, here))
            a, b = statistics.median(one), statistics.median(many)
            print(f"  {name:<40} {a:8.2f}s {b:9.2f}s {b / a:6.2f}")
        print(f"load {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
