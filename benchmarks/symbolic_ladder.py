"""Symbolic speed: exact transfer functions and state spaces of growing networks.

Prints, in one run, ve_circuits against lcapy (the best-known Python tool) on the
same circuits:

1. The N-segment lumped rod string (each segment a mass with a dashpot to the
   frame and a spring to the next node, the last spring to the frame, force at
   node 1), fully symbolic (3N parameters): time to the exact transfer function
   from the force to the last node's velocity, and the number of terms of the
   expanded denominator.  lcapy runs the mobility analogue (C = m to ground,
   R = 1/c to ground, L = 1/k in series, current source) for N <= 4.
2. The symbolic state space (A, B, C, D) of a chain of N cells, each a mass
   joined to the previous node by a spring in parallel with a dashpot, driven
   by a velocity source; lcapy's ``Circuit.ss`` is tried for N = 2 with a time
   limit.

Run it in the benchmark environment (lcapy is only a benchmark dependency)::

    python3 -m venv .venv-bench && .venv-bench/bin/pip install -q -e '.[bench]'
    .venv-bench/bin/python benchmarks/symbolic_ladder.py

Timings are medians over repeats with sympy's cache cleared before each run;
machines are noisy, so compare the ratios printed side by side.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

import sympy as sp
from sympy.core.cache import clear_cache

from ve_circuits import parse_netlist, state_space, transfer_function


def ladder_netlist(n: int) -> str:
    lines = []
    for i in range(1, n + 1):
        nxt = f"n{i + 1}" if i < n else "0"
        lines += [f"M{i} n{i} m{i}", f"D{i} n{i} 0 c{i}", f"K{i} n{i} {nxt} k{i}"]
    lines.append("F1 n1 0 1")
    return "\n".join(lines)


def chain_netlist(n: int) -> str:
    lines = ["V1 n0 0 U"]
    for i in range(1, n + 1):
        lines += [f"K{i} n{i - 1} n{i} k{i}", f"D{i} n{i - 1} n{i} c{i}", f"M{i} n{i} m{i}"]
    return "\n".join(lines)


def _median_time(func, repeats: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeats):
        clear_cache()
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def ours_ladder(n: int):
    net = parse_netlist(ladder_netlist(n))
    return transfer_function(net, "F1", f"v(n{n})")


def lcapy_ladder(n: int):
    from lcapy import Circuit

    cct = Circuit()
    cct.add("I1 0 n1")
    for i in range(1, n + 1):
        nxt = f"n{i + 1}" if i < n else "0"
        cct.add(f"C{i} n{i} 0 m{i}")
        cct.add(f"R{i} n{i} 0 {{1/c{i}}}")
        cct.add(f"L{i} n{i} {nxt} {{1/k{i}}}")
    return cct.transimpedance("n1", 0, f"n{n}", 0).sympy


def _lcapy_chain_ss(n: int, queue) -> None:
    from lcapy import Circuit

    cct = Circuit()
    cct.add("V1 n0 0 U")
    for i in range(1, n + 1):
        cct.add(f"L{i} n{i - 1} n{i} {{1/k{i}}}")
        cct.add(f"R{i} n{i - 1} n{i} {{1/c{i}}}")
        cct.add(f"C{i} n{i} 0 m{i}")
    start = time.perf_counter()
    ss = cct.ss
    _ = ss.A, ss.B, ss.C, ss.D
    queue.put(time.perf_counter() - start)


def _terms(coeffs: tuple[sp.Expr, ...]) -> int:
    """Terms of the expanded polynomial, counted per coefficient of s (already expanded
    unless small enough to be shown factored)."""
    return sum(len(sp.Add.make_args(c if c.is_Add else sp.expand(c))) for c in coeffs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--min-n", type=int, default=2, help="smallest ladder (default 2)")
    parser.add_argument("--max-n", type=int, default=8, help="largest ladder (default 8)")
    parser.add_argument("--lcapy-timeout", type=float, default=60.0,
                        help="seconds allowed for lcapy's state space (default 60)")
    args = parser.parse_args()
    try:
        import lcapy

        lcapy_version = lcapy.__version__
    except ImportError:
        lcapy_version = None
    print(f"sympy {sp.__version__}; lcapy {lcapy_version or 'not installed'}")
    print("\n1. Rod-string ladder, exact transfer function force -> v(last node), 3N symbols")
    print(f"{'N':>3} {'ve_circuits s':>14} {'lcapy s':>10} {'lcapy/ours':>11} {'den terms':>10}")
    for n in range(args.min_n, args.max_n + 1):
        repeats = 5 if n <= 5 else (3 if n <= 6 else 1)
        ours, tf = _median_time(lambda n=n: ours_ladder(n), repeats)
        terms = _terms(tf.den_coeffs)
        theirs = ratio = ""
        if lcapy_version and n <= 4:
            t_lcapy, expr = _median_time(lambda n=n: lcapy_ladder(n), 3 if n <= 3 else 1)
            # lcapy's symbols carry assumptions (positive=True): compare by name
            expr = expr.xreplace({x: sp.Symbol(x.name) for x in expr.free_symbols})
            same = sp.cancel(sp.together(expr - tf.expr)) == 0 or \
                sp.cancel(sp.together(expr + tf.expr)) == 0
            theirs = f"{t_lcapy:.3f}" + ("" if same else " (differs!)")
            ratio = f"{t_lcapy / ours:.1f}x"
        print(f"{n:>3} {ours:>14.3f} {theirs:>10} {ratio:>11} {terms:>10}")
    print("\n2. Chain of N (mass + spring || dashpot) cells driven by a velocity source: "
          "symbolic A, B, C, D")
    print(f"{'N':>3} {'ve_circuits s':>14} {'states':>7} {'lcapy':>24}")
    for n in (2, 5, 10, 20):
        net = parse_netlist(chain_netlist(n))
        ours, ss = _median_time(
            lambda net=net, n=n: state_space(net, outputs=[f"v(n{n})", "f(V1)"]),
            3 if n <= 10 else 1)
        theirs = ""
        if lcapy_version and n == 2:
            queue: mp.Queue = mp.Queue()
            proc = mp.Process(target=_lcapy_chain_ss, args=(n, queue))
            proc.start()
            proc.join(args.lcapy_timeout)
            if proc.is_alive():
                proc.terminate()
                proc.join()
                theirs = f"did not finish in {args.lcapy_timeout:.0f} s"
            else:
                theirs = f"{queue.get():.3f} s"
        print(f"{n:>3} {ours:>14.3f} {ss.order:>7} {theirs:>24}")


if __name__ == "__main__":
    main()
