"""Whole-process speed side by side (issue 25): start-up, ladders against ngspice, a general
network against an lsim process, and the 20,000-state ladder.

Run: ``python benchmarks/speed.py [--repeats 5] [--big 10000] [--skip-big-spice]
[--reference DIR]`` (``DIR``: a checkout of main, whose ``simulate`` is timed beside, run
from /tmp with ``PYTHONPATH=DIR``)

Every figure is a whole process (``python -m ve_circuits simulate FILE ... --csv OUT``,
``ngspice -b DECK``, ``python -c`` running ``scipy.signal.lsim`` including its import and
writing its CSV), timed in this run, medians of ``--repeats``; the load average is
printed before and after, and the CPU time (user + system of the child) beside the wall
time, since on a shared machine the wall time of a short process is mostly waiting.

* start-up: ``simulate netlists/kelvin.net --t-end 1``, ``downhole`` and ``fit-rods`` of
  ``rodstring_20seg.csv`` against ``python -c pass`` and ``python -c 'import numpy'`` (each
  run from /tmp, so the package comes from its install, as a user's does);
* ladders of 1,000 and 2,000 segments (2,000 and 4,000 states; m = 1 kg, k = 100 N/m,
  c = 0.5 N s/m to the frame; unit step force on n1; x(n1), x(nN) over 100 s at
  dt = 0.01 s) against ``ngspice -b`` on ``spice_deck``'s force-current deck;
* a general network of ~500 states (``benchmarks/unstructured.py``'s random network of
  200 masses: non-classical damping, the dense engine) against an lsim process on the
  same A, B, C, D (saved before timing);
* the ``--big``-segment ladder (20,000 states) in process (``parse_plain`` +
  ``simulate``), its peak RSS (a child process of its own), its error against the
  closed form of the uniform chain's modes, and ``ngspice -b`` on its deck.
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
T_END, DT = 100.0, 0.01
NGSPICE = "/usr/bin/ngspice"


def ladder(n: int) -> str:
    lines = [".param m=1 k=100 c=0.5", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, n)] + [f"K{n} n{n} 0 k"]
    lines += [f"D{i} n{i} 0 c" for i in range(1, n + 1)]
    return "\n".join(lines) + "\n"


def closed_form(n: int, t: np.ndarray) -> np.ndarray:
    """x(n1), x(nN) of the ladder from the uniform free-fixed chain's modes:
    kappa_j = 400 sin^2 th_j, u_j(i) = sqrt(2/(n+1/2)) cos((2i-1) th_j),
    th_j = (2j-1) pi / (2(2n+1)); q'' + 0.5 q' + kappa q = 1 from rest."""
    th = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * (2 * n + 1))
    kappa = 400.0 * np.sin(th) ** 2
    u1 = np.sqrt(2 / (n + 0.5)) * np.cos(th)
    un = np.sqrt(2 / (n + 0.5)) * np.cos((2 * n - 1) * th)
    mu = np.sqrt((0.0625 - kappa).astype(complex))
    out = np.zeros((t.size, 2))
    for lo in range(0, n, 250):
        sl, tt = slice(lo, lo + 250), t[:, None]
        m = mu[sl][None, :]
        q = ((1 - np.exp(-0.25 * tt) * (np.cosh(m * tt) + 0.25 * np.sinh(m * tt) / m))
             / kappa[sl][None, :]).real
        out[:, 0] += q @ (u1[sl] ** 2)
        out[:, 1] += q @ (u1[sl] * un[sl])
    return out


def timed(cmd: list[str], repeats: int, **kw) -> tuple[float, float, subprocess.CompletedProcess]:
    """Median wall and CPU time (user + system of the child) of ``repeats`` runs."""
    walls, cpus, done = [], [], None
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, **kw)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        if done.returncode != 0:
            raise SystemExit(f"{cmd[:4]} failed: {done.stderr[-400:]}")
    return statistics.median(walls), statistics.median(cpus), done


REFERENCE: str | None = None


def reference(cmd: list[str], repeats: int, name: str, ours: tuple[float, float]) -> None:
    """The same command with the reference checkout, if one was given."""
    if REFERENCE is None:
        return
    env = {**os.environ, "PYTHONPATH": REFERENCE}
    wall, cpu, _ = timed(cmd, repeats, env=env, cwd="/tmp")
    show(f"  reference: {name}", wall, cpu,
         f"reference/this: wall {wall / ours[0]:.2f}x, CPU {cpu / ours[1]:.2f}x")


def show(name: str, wall: float, cpu: float, extra: str = "") -> None:
    print(f"  {name:<46} {wall:7.3f} s wall  {cpu:7.3f} s CPU  {extra}", flush=True)


def simulate_cmd(net: str, out: str, outputs: list[str], t_end: float, dt: float) -> list[str]:
    cmd = [sys.executable, "-m", "ve_circuits", "simulate", net, "--t-end", str(t_end),
           "--dt", str(dt), "--csv", out, "--force", "--verbose"]
    for o in outputs:
        cmd += ["--to", o]
    return cmd


def spice_file(text: str, outputs: list[str], tmp: str, name: str) -> str:
    from ve_circuits.analog.spice import spice_deck
    from ve_circuits.netlist.parser import parse_netlist

    deck = spice_deck(parse_netlist(text), analogy="force-current", t_end=T_END, dt=DT,
                      outputs=outputs)
    path = os.path.join(tmp, name)
    Path(path).write_text(deck.text, encoding="utf-8")
    return path


def bench_startup(tmp: str, repeats: int) -> None:
    print("start-up (whole process; targets: simulate < 0.6 s, downhole < 0.3 s, "
          "fit-rods < 1 s):")
    data = ROOT / "netlists" / "data"
    card = [str(data / "cards" / "rodstring_20seg.csv"), "--rods",
            str(data / "rods" / "rodstring_20seg.toml")]
    cli = [sys.executable, "-m", "ve_circuits"]
    for name, cmd in [("python -c pass", [sys.executable, "-c", "pass"]),
                      ("python -c 'import numpy'", [sys.executable, "-c", "import numpy"]),
                      ("simulate kelvin.net --t-end 1", simulate_cmd(
                          str(ROOT / "netlists" / "kelvin.net"), os.path.join(tmp, "k.csv"),
                          [], 1.0, 0.001)),
                      ("downhole rodstring_20seg.csv (viscous 0.4)",
                       [*cli, "downhole", *card, "--damping", "viscous:c=0.4"]),
                      ("fit-rods rodstring_20seg.csv (4 models)",
                       [*cli, "fit-rods", *card, "--model", "all"])]:
        wall, cpu, _ = timed(cmd, repeats, cwd="/tmp")
        show(name, wall, cpu)
        if name.startswith(("simulate", "downhole", "fit-rods")):
            reference(cmd, repeats, name, (wall, cpu))


def bench_ladders(sizes: list[int], tmp: str, repeats: int) -> None:
    print("ladders, whole process (simulate vs ngspice -b):")
    for n in sizes:
        net = os.path.join(tmp, f"ladder{n}.net")
        Path(net).write_text(ladder(n), encoding="utf-8")
        outs = ["x(n1)", f"x(n{n})"]
        csv = os.path.join(tmp, f"l{n}.csv")
        wall, cpu, done = timed(simulate_cmd(net, csv, outs, T_END, DT), repeats)
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        ref = closed_form(n, data[:, 0])
        err = np.max(np.abs(data[:, 1:] - ref)) / np.max(np.abs(ref))
        engine = next((ln for ln in done.stderr.splitlines() if ln.startswith("engine")), "")
        show(f"simulate N = {n} ({2 * n} states)", wall, cpu,
             f"err {err:.1e} (CSV, 12 digits)  {engine.split('(')[0].strip()}")
        reference(simulate_cmd(net, csv + ".ref", outs, T_END, DT), repeats, f"N = {n}",
                  (wall, cpu))
        deck = spice_file(ladder(n), outs, tmp, f"ladder{n}.cir")
        s_wall, s_cpu, _ = timed([NGSPICE, "-b", deck], max(1, repeats // 2), cwd=tmp)
        show(f"ngspice -b N = {n}", s_wall, s_cpu,
             f"ratio ngspice/simulate: wall {s_wall / wall:.1f}x, CPU {s_cpu / cpu:.1f}x")


LSIM = """
import sys, numpy as np
from scipy.signal import lsim
d = np.load(sys.argv[1])
t = np.arange(int(round(d["t_end"] / d["dt"])) + 1) * float(d["dt"])
u = np.ones((t.size, d["B"].shape[1]))
_, y, _ = lsim((d["A"], d["B"], d["C"], d["D"]), u, t, interp=True)
np.savetxt(sys.argv[2], np.column_stack((t, y)), delimiter=",", fmt="%.12g")
"""


def bench_general(masses: int, tmp: str, repeats: int) -> None:
    from unstructured import random_network

    from ve_circuits.analysis.statespace import numeric_state_space
    from ve_circuits.netlist.parser import parse_netlist

    text, outs = random_network(masses, seed=masses)
    ss = numeric_state_space(parse_netlist(text), outputs=outs)
    n = len(ss.states)
    print(f"general network ({masses} masses, {n} states, t = 0..20 s, dt = 0.01 s):")
    net = os.path.join(tmp, "general.net")
    Path(net).write_text(text, encoding="utf-8")
    csv = os.path.join(tmp, "g.csv")
    wall, cpu, done = timed(simulate_cmd(net, csv, outs, 20.0, 0.01), repeats)
    engine = next((ln for ln in done.stderr.splitlines() if ln.startswith("engine")), "")
    show("simulate", wall, cpu, engine.split("(")[0].strip())
    reference(simulate_cmd(net, csv + ".ref", outs, 20.0, 0.01), repeats, "simulate",
              (wall, cpu))
    npz = os.path.join(tmp, "general.npz")
    np.savez(npz, A=ss.A, B=ss.B, C=ss.C, D=ss.D, t_end=20.0, dt=0.01)
    lcsv = os.path.join(tmp, "lsim.csv")
    l_wall, l_cpu, _ = timed([sys.executable, "-c", LSIM, npz, lcsv], repeats)
    ours = np.loadtxt(csv, delimiter=",", skiprows=1)[:, 1:]
    theirs = np.loadtxt(lcsv, delimiter=",")[:, 1:]
    diff = np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))
    show("python -c lsim(interp=True) (import included)", l_wall, l_cpu,
         f"ratio lsim/simulate: wall {l_wall / wall:.2f}x, CPU {l_cpu / cpu:.2f}x; "
         f"outputs differ by {diff:.1e}")


BIG = """
import resource, sys, time
import numpy as np
t0 = time.perf_counter(); c0 = time.process_time()
from ve_circuits.netlist.parser import parse_plain
from ve_circuits.timedomain.timeresponse import simulate
text = open(sys.argv[1]).read()
n = int(sys.argv[2])
r = simulate(parse_plain(text), outputs=["x(n1)", f"x(n{n})"], t_end=100.0, dt=0.01)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
np.save(sys.argv[3], np.column_stack((r.t, r.y)))
# the peak of this program's own memory: VmHWM is reset at exec, while ru_maxrss keeps the
# forking parent's peak (a benchmark that had grown to 284 MiB read as this run's)
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")]
peak = int(hwm[0].split()[1]) / 1024 if hwm else \
    resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(wall, cpu, peak, r.engine)
"""


def bench_big(n: int, tmp: str, spice: bool) -> None:
    print(f"ladder of {n} segments ({2 * n} states), in process (parse_plain + simulate, "
          "imports included), a process of its own for its peak RSS:")
    net = os.path.join(tmp, f"big{n}.net")
    Path(net).write_text(ladder(n), encoding="utf-8")
    out = os.path.join(tmp, "big.npy")
    done = subprocess.run([sys.executable, "-c", BIG, net, str(n), out], capture_output=True,
                          text=True, check=True)
    wall, cpu, rss, engine = done.stdout.split()
    data = np.load(out)
    ref = closed_form(n, data[:, 0])
    err = np.max(np.abs(data[:, 1:] - ref)) / np.max(np.abs(ref))
    show("parse_plain + simulate", float(wall), float(cpu),
         f"peak RSS {float(rss):.0f} MiB  engine {engine}  err {err:.1e} vs closed form")
    if spice:
        deck = spice_file(ladder(n), ["x(n1)", f"x(n{n})"], tmp, f"big{n}.cir")
        s_wall, s_cpu, _ = timed([NGSPICE, "-b", deck], 1, cwd=tmp)
        show("ngspice -b (whole process)", s_wall, s_cpu,
             f"ratio ngspice/ours: wall {s_wall / float(wall):.1f}x, CPU "
             f"{s_cpu / float(cpu):.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="*", default=[1000, 2000])
    parser.add_argument("--masses", type=int, default=200)
    parser.add_argument("--big", type=int, default=10000)
    parser.add_argument("--skip-big-spice", action="store_true")
    parser.add_argument("--only", choices=["startup", "ladders", "general", "big"], nargs="*")
    parser.add_argument("--reference", help="a checkout of main to time beside")
    args = parser.parse_args()
    global REFERENCE
    REFERENCE = args.reference
    only = set(args.only or ["startup", "ladders", "general", "big"])
    bytecode = "unset" if not os.environ.get("PYTHONDONTWRITEBYTECODE") else "set"
    print(f"load average {os.getloadavg()}; {os.cpu_count()} cores; "
          f"PYTHONDONTWRITEBYTECODE {bytecode} (run compileall first if set)", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        if "startup" in only:
            bench_startup(tmp, args.repeats)
        if "ladders" in only:
            bench_ladders(args.sizes, tmp, args.repeats)
        if "general" in only:
            bench_general(args.masses, tmp, args.repeats)
        if "big" in only and args.big:
            bench_big(args.big, tmp, not args.skip_big_spice)
    print(f"load average at the end {os.getloadavg()}")


if __name__ == "__main__":
    main()
