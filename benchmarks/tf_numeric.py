"""`ve-circuits tf --numeric` / `ss --numeric` on long damped rod ladders, whole process.

Run: ``PYTHONPATH=. python benchmarks/tf_numeric.py [--sizes 500 1000] [--check-eig]``

For each N: the time of ``tf --numeric --json`` (force at the top, x at the bottom and
at the top) and of ``ss --numeric``, as subprocesses; with ``--check-eig`` the printed
poles are compared with ``numpy.linalg.eigvals`` of the assembled A (dense
nonsymmetric eigensolver, independent of the banded route), relative to |pole|.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.ladder_scale import ladder
from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.netlist.parser import parse_netlist


def timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=600)
    return time.perf_counter() - t0, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000])
    parser.add_argument("--damping", choices=["frame", "kv"], default="frame")
    parser.add_argument("--check-eig", action="store_true")
    args = parser.parse_args()
    exe = [sys.executable, "-m", "ve_circuits"]
    with tempfile.TemporaryDirectory() as folder:
        for N in args.sizes:
            path = Path(folder) / f"rod{N}.net"
            path.write_text(ladder(N, args.damping))
            t_tf, out = timed([*exe, "tf", str(path), "--from", "F1", "--to", f"x(n{N})",
                               "--to", "x(n1)", "--numeric", "--json"])
            objs = json.loads(out)
            poles = np.array([complex(*p) for p in objs[0]["poles"]])
            zeros = objs[0]["zeros"]
            t_ss, _ = timed([*exe, "ss", str(path), "--to", f"x(n{N})", "--numeric"])
            nz = "none" if zeros == [] else "not computed" if zeros is None else len(zeros)
            line = (f"  N = {N:5d} ({2 * N} states): tf --numeric {t_tf:6.2f} s ({poles.size} "
                    f"poles, zeros {nz}, max Re(pole) {poles.real.max():.3g}); "
                    f"ss --numeric {t_ss:6.2f} s")
            if args.check_eig:
                A = numeric_state_space(parse_netlist(ladder(N, args.damping)),
                                        outputs=[f"x(n{N})"]).A
                t0 = time.perf_counter()
                lam = np.linalg.eigvals(A)
                t_eig = time.perf_counter() - t0
                err = max(np.min(np.abs(poles - w)) / abs(w) for w in lam)
                err2 = max(np.min(np.abs(lam - p)) / abs(p) for p in poles)
                line += f"; vs eigvals(A) ({t_eig:.1f} s): {max(err, err2):.1e} relative"
            print(line, flush=True)


if __name__ == "__main__":
    main()
