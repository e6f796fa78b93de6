"""Rod-string ladders at scale: ve_circuits against scipy lsim and ngspice, side by side.

Run: ``PYTHONPATH=. python benchmarks/ladder_scale.py [--sizes 100 1000 2000] [--repeats 3]
[--damping frame|kv] [--no-lsim] [--no-ngspice] [--kernel-sizes 5000 10000]
[--process-sizes 1000 2000 5000 10000] [--reference-max 2000]
[--periodic-start-sizes 1000 3000] [--dense-start-max 1000]``

An N-segment ladder (N masses m = 1 kg, N springs k = 100 N/m, the top mass
driven by a unit step force, the bottom spring to the frame) with

* ``frame``: a dashpot c = 0.5 N s/m from every mass to the frame (viscous
  damping in proportion to mass), or
* ``kv``: a dashpot c = 0.005 N s/m across every spring (Kelvin-Voigt,
  in proportion to stiffness);

2N states, 10^4 output steps (dt = 0.01 s, 100 s), outputs x(n1) and x(nN).

For each N, in the same run:

* ``simulate``: ve_circuits' netlist-level ``simulate`` (parse + assemble +
  run), and the kernel alone (``simulate_lti`` on the assembled matrices);
* ``lsim``: scipy.signal.lsim(interp=True) on the same matrices and input
  (the same exact first-order hold);
* ``ngspice -b``: the force-current analogue deck of ``ve-circuits spice``.

Accuracy: every result against the closed-form modal solution (eigenvectors
of the symmetric K/M from numpy.linalg.eigh, written here), max error relative
to the largest displacement.  The engine that ran is printed.  Then the kernel
alone on bigger ladders built as scipy.sparse matrices (no netlist assembly),
with the peak memory of the process (``ru_maxrss``).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time
from collections.abc import Callable

import numpy as np
import scipy.sparse as sps
from scipy.signal import lsim

from ve_circuits.analog.spice import find_ngspice, run_ngspice, spice_deck
from ve_circuits.budget import MEMORY_BUDGET
from ve_circuits.errors import ResourceError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.lti import periodic_steady_state, simulate_lti
from ve_circuits.timedomain.timeresponse import simulate

M, K, C_FRAME, C_KV = 1.0, 100.0, 0.5, 0.005
DT, T_END = 0.01, 100.0


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def ladder(N: int, damping: str) -> str:
    lines = [f".param m={M} k={K} c={C_FRAME if damping == 'frame' else C_KV}", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    if damping == "frame":
        lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    else:
        lines += [f"D{i} n{i} n{i + 1} c" for i in range(1, N)] + [f"D{N} n{N} 0 c"]
    return "\n".join(lines)


def stiffness(N: int) -> np.ndarray:
    """K of the chain: top mass free, bottom spring to the frame."""
    Km = np.zeros((N, N))
    for i in range(N - 1):  # spring i+1 between masses i and i+1
        Km[i, i] += K
        Km[i + 1, i + 1] += K
        Km[i, i + 1] -= K
        Km[i + 1, i] -= K
    Km[N - 1, N - 1] += K
    return Km


def closed_form(N: int, damping: str, t: np.ndarray) -> np.ndarray:
    """x(n1), x(nN) for a unit step force on mass 1 from rest, by modes (classical damping)."""
    w2, Phi = np.linalg.eigh(stiffness(N) / M)
    d = np.full(N, C_FRAME / M) if damping == "frame" else (C_KV / K) * w2
    a = d / 2
    wd = np.sqrt((w2 - a**2).astype(complex))
    f = Phi[0] / M
    out = np.zeros((t.size, 2))
    for s in range(0, N, 200):  # blocks of modes: bounded temporaries
        sl = slice(s, s + 200)
        tt = t[:, None]
        q = (f[sl] / w2[sl]) * (1 - np.exp(-a[sl] * tt) * (np.cos(wd[sl] * tt)
                                                           + a[sl] / wd[sl] * np.sin(wd[sl] * tt)))
        out += q.real @ Phi[[0, N - 1], sl].T
    return out


def rel(a: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(a - ref)) / np.max(np.abs(ref)))


def run_spice(N: int, damping: str) -> tuple[float, float, np.ndarray, np.ndarray] | None:
    """Time ``ngspice -b`` on the deck (with reading its data back) once."""
    if find_ngspice() is None:
        return None
    net = parse_netlist(ladder(N, damping))
    deck = spice_deck(net, analogy="force-current", t_end=T_END, dt=DT,
                      outputs=["x(n1)", f"x(n{N})"])
    t0 = time.perf_counter()
    result = run_ngspice(deck)
    elapsed = time.perf_counter() - t0
    return elapsed, deck.rise, result.t, result.y


def bench_size(N: int, damping: str, repeats: int, *, do_lsim: bool, do_spice: bool) -> None:
    text = ladder(N, damping)
    outputs = ["x(n1)", f"x(n{N})"]
    reps = repeats if N <= 1000 else max(1, repeats // 2)
    t_sim, r = median_time(lambda: simulate(parse_netlist(text), outputs=outputs, t_end=T_END,
                                            dt=DT), reps)
    ss = r.system  # type: ignore[attr-defined]
    t = r.t  # type: ignore[attr-defined]
    u = r.u  # type: ignore[attr-defined]
    t_ker, rk = median_time(lambda: simulate_lti(ss.A, ss.B, ss.C, ss.D, t, u), reps)
    ref = closed_form(N, damping, t)
    line = (f"  N = {N:5d} ({2 * N:5d} states)  simulate {t_sim:7.3f} s (kernel {t_ker:6.3f} s, "
            f"engine {r.engine}, cond {r.cond:.3g})  err {rel(r.y, ref):.1e}")  # type: ignore
    print(line, flush=True)
    if do_lsim:
        # lsim wants dense matrices (simulate keeps a model of 2,000+ stores sparse)
        dense = [m.toarray() if hasattr(m, "toarray") else m for m in (ss.A, ss.B, ss.C, ss.D)]
        t_l, out = median_time(lambda: lsim(tuple(dense), u[:, 0], t, interp=True), 1)
        print(f"      lsim(interp)  {t_l:7.3f} s  err {rel(out[1], ref):.1e}   "  # type: ignore
              f"simulate is {t_l / t_sim:5.1f}x faster (kernel {t_l / t_ker:5.1f}x)", flush=True)
    if do_spice:
        res = run_spice(N, damping)
        if res is None:
            print("      ngspice: not installed")
        else:
            t_s, rise, ts, ys = res
            keep = ts >= rise
            ref_s = closed_form(N, damping, ts[keep])
            print(f"      ngspice -b    {t_s:7.3f} s  err {rel(ys[keep], ref_s):.1e} "
                  f"({ts.size} points)   simulate is {t_s / t_sim:5.1f}x faster "
                  f"(kernel {t_s / t_ker:5.1f}x)", flush=True)
    del rk


def sparse_ladder(N: int, damping: str) -> tuple[sps.csr_matrix, np.ndarray, np.ndarray]:
    """The same ladder's A, B, C in states [v_1..v_N, f_1..f_N], built sparse."""
    G = sps.diags([np.ones(N), -np.ones(N - 1)], [0, -1], shape=(N, N), format="csr")
    # v_i' = (f_{i-1} - f_i - damping + F) / m ; f_i' = k (v_i - v_{i+1})
    Kd = sps.identity(N) * K
    Cd = sps.identity(N) * C_FRAME if damping == "frame" else (G @ G.T) * C_KV
    A = sps.bmat([[-Cd / M, -G / M], [Kd @ G.T, None]], format="csr")
    B = np.zeros((2 * N, 1))
    B[0, 0] = 1.0 / M
    C = np.zeros((2, 2 * N))
    C[0, N:] = 1.0 / K  # x(n1) = sum of spring stretches
    C[1, 2 * N - 1] = 1.0 / K
    return A, B, C


def bench_kernel_large(sizes: list[int], damping: str) -> None:
    t = np.arange(round(T_END / DT) + 1) * DT
    u = np.ones(t.size)
    for N in sizes:
        A, B, C = sparse_ladder(N, damping)
        t0 = time.perf_counter()
        r = simulate_lti(A, B, C, np.zeros((2, 1)), t, u)
        elapsed = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        check = ""
        if N <= 4000:
            check = f"  err {rel(r.y, closed_form(N, damping, t)):.1e}"
        print(f"  N = {N:6d} ({2 * N:6d} states, sparse A)  kernel {elapsed:7.3f} s  engine "
              f"{r.engine}  peak RSS so far {peak:7.0f} MiB{check}", flush=True)


def bench_periodic(sizes: list[int], damping: str) -> None:
    """One period (T = 10 s, 1000 samples) of the steady state under a sine force."""
    T = 10.0
    t = np.linspace(0.0, T, 1001)
    u = np.sin(2 * np.pi * t / T)
    for N in sizes:
        A, B, C = sparse_ladder(N, damping)
        D = np.zeros((2, 1))
        elapsed, r = median_time(lambda A=A, B=B, C=C, D=D: periodic_steady_state(
            A, B, C, D, t, u), 3)
        check = ""
        if N <= 200:
            t_d, ref = median_time(lambda A=A, B=B, C=C, D=D: periodic_steady_state(
                A.toarray(), B, C, D, t, u, method="dense"), 1)
            check = f"  vs dense engine ({t_d:.3f} s, expm of A T): {rel(r.y, ref.y):.1e}"  # type: ignore
        print(f"  N = {N:6d} ({2 * N:6d} states)  periodic_steady_state {elapsed:7.3f} s  "
              f"engine {r.engine}{check}", flush=True)  # type: ignore[attr-defined]


def _timed_start(run: Callable[[], object]) -> tuple[float, float, object]:
    """``run()`` (a periodic_response) with its periodic start timed on its own:
    (total s, start s, response); the per-mode route has no separate start (nan)."""
    from ve_circuits.timedomain import timeresponse as tr

    orig, spent = tr._periodic_start, [float("nan")]

    def timed(plan, knots):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = orig(plan, knots)
        spent[0] = time.perf_counter() - t0
        return out

    tr._periodic_start = timed
    try:
        t0 = time.perf_counter()
        r = run()
        return time.perf_counter() - t0, spent[0], r
    finally:
        tr._periodic_start = orig


def _rod_motion(N: int, pump: bool) -> tuple[str, object]:
    """A sampled polished-rod motion (30 samples/s over T = 9.375 s, 6.4 SPM, stroke 2.54 m)
    imposed at the top of the N-segment ladder (frame damping), and with ``pump`` a pump
    load that switches on and off (a PULSE with zero rise: two jumps per stroke)."""
    from ve_circuits.timedomain import waveforms as wf

    T = 9.375
    tt = np.linspace(0.0, T, 282)
    x = 1.27 * (1 - np.cos(2 * np.pi * tt / T)) + 0.1 * np.sin(4 * np.pi * tt / T)
    lines = [f".param m={M} k={K} c={C_FRAME}", "S1 n1 0 0"]
    if pump:
        lines.append(f"F2 n{N} 0 PULSE(0 -30 1 0 0 4 {T})")
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    return "\n".join(lines), wf.Series(tuple(tt), tuple(x), periodic=True)


def bench_periodic_start(sizes: list[int], dense_max: int) -> None:
    """``periodic_response`` under a sampled polished-rod motion, by each route of the
    periodic start: the default one, GMRES with the march as the product (forced for the
    motion alone, where the per-mode closed form is the default), and the dense
    ``expm(A T)`` up to ``dense_max`` segments; outputs f(K1) and x(nN), dt = 0.01 s."""
    from ve_circuits.timedomain import timeresponse as tr
    from ve_circuits.timedomain.timeresponse import periodic_response

    def run(text: str, motion: object, N: int, **force: int) -> tuple[float, float, object]:
        saved = {k: getattr(tr, k) for k in force}
        for k, v in force.items():
            setattr(tr, k, v)
        try:
            return _timed_start(lambda: periodic_response(
                parse_netlist(text), outputs=["f(K1)", f"x(n{N})"], inputs={"S1": motion},
                dt=0.01))
        finally:
            for k, v in saved.items():
                setattr(tr, k, v)

    big = 10**9
    dense = {"_PERIODIC_MODAL_MIN": big, "_KRYLOV_MIN": big, "_KRYLOV_SPARSE": False}
    for N in sizes:
        for pump in (False, True):
            text, motion = _rod_motion(N, pump)
            label = "motion + pump PULSE" if pump else "motion alone"
            rows = [("default", {})]
            if not pump:
                rows.append(("GMRES (forced)", {"_PERIODIC_MODAL_MIN": big}))
            # run where it is cheap enough, or where its budget check refuses it at once
            if dense_max >= N or 80.0 * (2 * N) ** 2 > MEMORY_BUDGET:
                rows.append(("dense expm", dense))
            done: dict[str, tuple[float, float, object]] = {}
            for name, force in rows:
                t0 = time.perf_counter()
                try:
                    total, start, r = run(text, motion, N, **force)
                except ResourceError as err:
                    print(f"  N = {N:5d} ({2 * N:5d} states) {label:19s} {name:15s} refused "
                          f"after {time.perf_counter() - t0:.1f} s: {err}", flush=True)
                    continue
                ref = done.get("default")
                err = "" if ref is None else f"  vs default {rel(r.y, ref[2].y):.1e}"  # type: ignore[attr-defined]
                done[name] = (total, start, r)
                peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
                print(f"  N = {N:5d} ({2 * N:5d} states) {label:19s} {name:15s} total "
                      f"{total:7.2f} s  start {start:7.2f} s{err}  peak RSS "
                      f"{peak:5.0f} MiB\n      start: {r.start}", flush=True)  # type: ignore[attr-defined]
            gm = done.get("GMRES (forced)", done["default"]) if "default" in done else None
            if gm is not None and "dense expm" in done and "GMRES" in gm[2].start:  # type: ignore[attr-defined]
                d = done["dense expm"]
                print(f"      dense / GMRES: start {d[1] / gm[1]:.1f}x, total "
                      f"{d[0] / gm[0]:.1f}x", flush=True)


def _time_v(report: str) -> tuple[float, float]:
    """Wall time [s] and peak RSS [MiB] from ``/usr/bin/time -v``'s report."""
    wall = rss = float("nan")
    for line in report.splitlines():
        if "Elapsed (wall clock)" in line:
            parts = [float(x) for x in line.rsplit(" ", 1)[1].split(":")]
            wall = sum(v * 60 ** i for i, v in enumerate(reversed(parts)))
        elif "Maximum resident set size" in line:
            rss = float(line.rsplit(" ", 1)[1]) / 1024
    return wall, rss


def _process(N: int, damping: str, tmp: str, reference_max: int, checkout: str | None
             ) -> str:
    """One whole-process run (this checkout, or ``checkout`` run from /tmp)."""
    import subprocess
    import sys

    net, out = os.path.join(tmp, f"ladder{N}.net"), os.path.join(tmp, f"out{N}.csv")
    with open(net, "w") as fh:
        fh.write(ladder(N, damping) + "\n")
    cmd = ["/usr/bin/time", "-v", sys.executable, "-m", "ve_circuits", "simulate", net,
           "--to", "x(n1)", "--to", f"x(n{N})", "--t-end", str(T_END), "--dt", str(DT),
           "--csv", out, "--force", "--verbose"]
    env = {**os.environ, "PYTHONPATH": checkout} if checkout else None
    done = subprocess.run(cmd, capture_output=True, text=True, env=env,
                          cwd="/tmp" if checkout else None)
    wall, rss = _time_v(done.stderr)
    engine = next((ln for ln in done.stderr.splitlines() if ln.startswith("engine")), "?")
    check = ""
    if done.returncode == 0 and reference_max >= N:
        data = np.loadtxt(out, delimiter=",", skiprows=1)
        check = f"  err {rel(data[:, 1:], closed_form(N, damping, data[:, 0])):.1e}"
    return (f"{wall:7.2f} s  peak RSS {rss:7.0f} MiB  exit {done.returncode}  "
            f"{engine}{check}")


def bench_process(sizes: list[int], damping: str, reference_max: int,
                  checkout: str | None = None, checkout_max: int = 0) -> None:
    """``ve-circuits simulate`` on the N-segment netlist as a whole process under
    ``/usr/bin/time -v`` (wall time, peak RSS of the process), the engine from ``--verbose``,
    the error of the CSV (12 significant digits) against the closed form up to
    ``reference_max`` segments (numpy's dense eigh of the N x N stiffness)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for N in sizes:
            mine = _process(N, damping, tmp, reference_max, None)
            print(f"  N = {N:6d} ({2 * N:6d} states)  this {mine}", flush=True)
            if checkout and checkout_max >= N:
                print(f"  {'':24s}  main {_process(N, damping, tmp, reference_max, checkout)}",
                      flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 2000])
    parser.add_argument("--kernel-sizes", type=int, nargs="*", default=[5000, 10000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--damping", choices=["frame", "kv"], default="frame")
    parser.add_argument("--no-lsim", action="store_true")
    parser.add_argument("--no-ngspice", action="store_true")
    parser.add_argument("--periodic-sizes", type=int, nargs="*", default=[200, 2000])
    parser.add_argument("--periodic-start-sizes", type=int, nargs="*", default=[],
                        help="ladder sizes for the periodic start under a sampled polished-rod "
                        "motion, by each route (e.g. 1000 3000)")
    parser.add_argument("--dense-start-max", type=int, default=1000,
                        help="largest N run by the dense expm(A T) start in "
                        "--periodic-start-sizes")
    parser.add_argument("--process-sizes", type=int, nargs="*", default=[],
                        help="netlist sizes for whole-process `ve-circuits simulate` runs under "
                        "/usr/bin/time -v (e.g. 1000 2000 5000 10000)")
    parser.add_argument("--reference-max", type=int, default=2000,
                        help="largest N checked against the closed form in --process-sizes")
    parser.add_argument("--checkout", default=None,
                        help="a checkout of main run side by side in --process-sizes")
    parser.add_argument("--checkout-max", type=int, default=5000,
                        help="largest N run with --checkout (its dense A is 32 N^2 bytes)")
    args = parser.parse_args()
    print(f"rod-string ladder, {args.damping} damping, 10^4 steps (dt = {DT} s); medians of "
          f"{args.repeats} (1 for lsim and ngspice); errors vs the closed-form modal solution; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for N in args.sizes:
        bench_size(N, args.damping, args.repeats, do_lsim=not args.no_lsim,
                   do_spice=not args.no_ngspice)
    if args.periodic_sizes:
        print("periodic steady state, per-mode closed form (sparse A)")
        bench_periodic(args.periodic_sizes, args.damping)
    if args.periodic_start_sizes:
        print("periodic start under a sampled polished-rod motion, by route")
        bench_periodic_start(args.periodic_start_sizes, args.dense_start_max)
    if args.kernel_sizes:
        print("kernel alone on sparse A (no netlist assembly)")
        bench_kernel_large(args.kernel_sizes, args.damping)
    if args.process_sizes:
        print("whole process: ve-circuits simulate FILE --verbose under /usr/bin/time -v")
        bench_process(args.process_sizes, args.damping, args.reference_max, args.checkout,
                      args.checkout_max)


if __name__ == "__main__":
    main()
