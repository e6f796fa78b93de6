"""Time-response benchmarks of ve_circuits.timedomain.timeresponse (netlist level).

Run: ``python benchmarks/simulate.py [--repeats 3] [--quick]``

(a) netlists/kelvin.net under the dead weight on a 10^6-sample grid: our
    simulate() against scipy.signal.lsim (same system, same FOH input),
    both measured against the closed-form step response (residues of
    x(mid)/F = k / (m c0 s^3 + m (k + k0) s^2 + k c0 s + k k0)).
(b) the same model and input as an ngspice deck (force-current analogue),
    whole-process times: ``ngspice -b deck`` against ``python`` reading the
    netlist, simulating and writing the CSV; accuracy against the closed form.
(c) an N-segment rod-string ladder (N masses, N springs: 2N states;
    dashpots to the frame), 10^4 steps, N = 10, 100, 1000.

Timings are medians over the repeats.  The machine may be shared (OpenBLAS
contention from other jobs): compare the ratios printed in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.signal import lsim, residue

from ve_circuits.analog.spice import find_ngspice, spice_deck
from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.netlist.parser import parse_netlist, read_netlist
from ve_circuits.timedomain.timeresponse import simulate

ROOT = Path(__file__).resolve().parent.parent
KELVIN = ROOT / "netlists" / "kelvin.net"
m, k, c0, k0, W0 = 1.0, 4.0, 0.2, 4.0, 10.0


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def kelvin_exact(t: np.ndarray) -> np.ndarray:
    den = [m * c0, m * (k + k0), k * c0, k * k0]
    r, p, _ = residue([k * W0], np.polymul(den, [1.0, 0.0]))
    out = np.zeros(t.size)
    for ri, pi in zip(r, p, strict=True):  # chunked: no (N, 4) complex temporaries
        out += np.real(ri * np.exp(pi * t))
    return out


def bench_lsim(repeats: int, n: int) -> None:
    net = read_netlist(KELVIN)
    t = np.linspace(0.0, 1000.0, n)
    exact = kelvin_exact(t)
    ours_t, r = median_time(lambda: simulate(net, outputs=["x(mid)"], t=t), repeats)
    ss = numeric_state_space(net.numeric(), outputs=["x(mid)"])
    u = np.full(n, W0)
    lsim_t, ref = median_time(lambda: lsim(ss.to_scipy(), u, t, interp=True), repeats)
    peak = np.max(np.abs(exact))
    e_ours = np.max(np.abs(r["x(mid)"] - exact)) / peak  # type: ignore[index]
    e_lsim = np.max(np.abs(ref[1] - exact)) / peak  # type: ignore[index]
    print(f"(a) kelvin.net, x(mid) under the dead weight, {n:.0e} samples (dt = 1e-3 s)")
    print(f"    ve_circuits simulate : {ours_t:7.3f} s  {n / ours_t:10.3e} samples/s  "
          f"max rel error vs closed form {e_ours:.1e}")
    print(f"    scipy lsim(interp)   : {lsim_t:7.3f} s  {n / lsim_t:10.3e} samples/s  "
          f"max rel error vs closed form {e_lsim:.1e}")
    print(f"    speed-up             : {lsim_t / ours_t:7.1f} x")


_OURS = """
import sys, numpy as np
from ve_circuits.netlist.parser import read_netlist
from ve_circuits.timedomain.timeresponse import simulate
r = simulate(read_netlist(sys.argv[1]), outputs=["x(mid)"], t_end=float(sys.argv[2]),
             dt=float(sys.argv[3]))
np.savetxt(sys.argv[4], np.column_stack((r.t, r.y)), delimiter=",", fmt="%.12g",
           header="t,x(mid)", comments="")
"""


def bench_ngspice(repeats: int, n: int) -> None:
    exe = find_ngspice()
    if exe is None:
        print("(b) ngspice: not installed (apt-get install ngspice); skipped")
        return
    t_end, dt = n * 1e-3, 1e-3
    net = read_netlist(KELVIN)
    deck = spice_deck(net, analogy="force-current", t_end=t_end, dt=dt, outputs=["x(mid)"])
    with tempfile.TemporaryDirectory() as folder:
        f = Path(folder)
        (f / "deck.cir").write_text(deck.text)
        script = f / "ours.py"
        script.write_text(_OURS)

        def spice() -> None:
            subprocess.run([exe, "-b", "deck.cir"], cwd=f, check=True, capture_output=True)

        def ours() -> None:
            subprocess.run([sys.executable, str(script), str(KELVIN), str(t_end), str(dt),
                            str(f / "ours.csv")], check=True, capture_output=True,
                           env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})

        spice_t, _ = median_time(spice, repeats)
        ours_t, _ = median_time(ours, repeats)
        table = np.loadtxt(f / deck.data_file, skiprows=1, ndmin=2)
        mine = np.loadtxt(f / "ours.csv", delimiter=",", skiprows=1)
    # the deck's mechanical column is x(mid) (last column); compare after the step's ramp
    ts, xs = table[:, 0], table[:, -1]
    keep = ts >= deck.rise
    peak = np.max(np.abs(kelvin_exact(mine[:, 0])))
    e_spice = np.max(np.abs(xs[keep] - kelvin_exact(ts[keep]))) / peak
    e_ours = np.max(np.abs(mine[:, 1] - kelvin_exact(mine[:, 0]))) / peak
    print(f"(b) same model and input as an ngspice deck, {n:.0e} steps, whole process "
          "(start, read, simulate, write)")
    print(f"    ngspice -b           : {spice_t:7.3f} s  {ts.size} points  max rel error "
          f"{e_spice:.1e}")
    print(f"    python ve_circuits   : {ours_t:7.3f} s  {mine.shape[0]} points  max rel error "
          f"{e_ours:.1e}")
    print(f"    ratio ngspice/ours   : {spice_t / ours_t:7.2f}")


def ladder(N: int) -> str:
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    return "\n".join(lines)


def bench_ladder(repeats: int, sizes: list[int]) -> None:
    print("(c) rod-string ladder: N masses and N springs (2N states), dashpots to the frame, "
          "10^4 steps (parse + assemble + simulate)")
    previous = None
    for N in sizes:
        text = ladder(N)

        def run(text: str = text, N: int = N) -> object:
            return simulate(parse_netlist(text), outputs=[f"x(n{N})", "x(n1)"], t_end=100.0,
                            dt=0.01)

        elapsed, _ = median_time(run, repeats if N < 1000 else max(1, repeats // 2))
        growth = "" if previous is None else f"  x{elapsed / previous:6.1f} for 10x N"
        print(f"    N = {N:5d} ({2 * N:5d} states): {elapsed:7.3f} s{growth}")
        previous = elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="10^5 samples, N <= 100")
    args = parser.parse_args()
    n = 10**5 if args.quick else 10**6
    print("ve_circuits time-response benchmarks (medians over "
          f"{args.repeats} repeats; same-run ratios)")
    bench_lsim(args.repeats, n)
    bench_ngspice(args.repeats, n)
    bench_ladder(args.repeats, [10, 100] if args.quick else [10, 100, 1000])


if __name__ == "__main__":
    main()
