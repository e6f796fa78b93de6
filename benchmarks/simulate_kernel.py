"""Scratch benchmark of the LTI time-response kernel (ve_circuits.timedomain.lti).

Run: ``python benchmarks/simulate_kernel.py [--repeats 3] [--quick]``

(a) 3-state Kelvin-like system, 10^6 samples: simulate_lti vs
    scipy.signal.lsim(interp=True) (the same exact first-order hold).
(b) chain of N mass-spring-dashpot segments (2N states), 10^4 steps, unit
    step force on the first mass.  Reference: closed-form modal solution
    from the symmetric eigenproblem of K/M (dashpots c/m are uniform, so
    the damped modes are the undamped ones); for N <= 100 also lsim with a
    random PWL force.

Timings are medians over the repeats; the machine may be shared, so
compare ratios printed in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy.signal import lsim

from ve_circuits.timedomain.lti import simulate_lti


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def kelvin3() -> tuple[np.ndarray, ...]:
    m, k, c0, k0 = 1.0, 4.0, 0.2, 4.0
    A = np.array([[0, -1 / m, -1 / m], [k, 0, 0], [k0, 0, -k0 / c0]])
    B = np.array([[1 / m], [0.0], [0.0]])
    return A, B, np.eye(3), np.zeros((3, 1))


def chain(N: int, m: float = 1.0, c: float = 0.5, k: float = 100.0) -> tuple[np.ndarray, ...]:
    """States [x_1..x_N, v_1..v_N]; springs between neighbours, ends to the frame."""
    K = 2 * k * np.eye(N) - k * np.eye(N, k=1) - k * np.eye(N, k=-1)
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K / m, -(c / m) * np.eye(N)]])
    B = np.zeros((2 * N, 1))
    B[N, 0] = 1.0 / m
    return A, B, K


def chain_step_reference(K: np.ndarray, t: np.ndarray, m: float, c: float) -> np.ndarray:
    """Displacements for a unit step force on mass 0, from rest (closed form)."""
    w2, Phi = np.linalg.eigh(K / m)
    f = Phi[0] / m
    a = c / (2 * m)
    wd = np.sqrt((w2 - a**2).astype(complex))  # imaginary for overdamped modes
    tt = t[:, None]
    q = f / w2 * (1 - np.exp(-a * tt) * (np.cos(wd * tt) + a / wd * np.sin(wd * tt)))
    return q.real @ Phi.T


def bench_3state(repeats: int, n_samples: int) -> None:
    A, B, C, D = kelvin3()
    t = np.linspace(0.0, 1000.0, n_samples)
    u = np.sin(1.3 * t) + 0.5 * np.sign(np.sin(0.21 * t))
    t_ours, r = median_time(lambda: simulate_lti(A, B, C, D, t, u), repeats)
    t_lsim, ref = median_time(lambda: lsim((A, B, C, D), u, t, interp=True), max(1, repeats // 2))
    x_ref = ref[2]  # type: ignore[index]
    err = np.max(np.abs(r.x - x_ref)) / np.max(np.abs(x_ref))  # type: ignore[attr-defined]
    print(f"(a) 3-state, {n_samples:.0e} samples")
    print(f"    simulate_lti : {t_ours:8.3f} s  {n_samples / t_ours:12.3e} samples/s")
    print(f"    lsim(interp) : {t_lsim:8.3f} s  {n_samples / t_lsim:12.3e} samples/s")
    print(f"    speed-up     : {t_lsim / t_ours:8.1f} x   max rel diff vs lsim {err:.2e}")


def bench_chain(repeats: int, sizes: list[int], n_steps: int) -> None:
    m, c, k = 1.0, 0.5, 100.0
    dt = 1e-3
    t = np.arange(n_steps + 1) * dt
    print(f"(b) mass-spring-dashpot chain, {n_steps:.0e} steps, dt = {dt:g}")
    print("    N   states   time[s]   steps/s     max rel err (closed form)  vs lsim")
    for N in sizes:
        A, B, K = chain(N, m, c, k)
        n = 2 * N
        # outputs: displacements of the first and last mass (all states are
        # computed and returned in r.x anyway)
        C = np.zeros((2, n))
        C[0, 0] = C[1, N - 1] = 1.0
        D = np.zeros((2, 1))
        u = np.ones_like(t)
        reps = repeats if N < 1000 else max(1, min(repeats, 3))
        elapsed, r = median_time(
            lambda A=A, B=B, C=C, D=D, u=u: simulate_lti(A, B, C, D, t, u), reps
        )
        x_ref = chain_step_reference(K, t, m, c)
        err = np.max(np.abs(r.x[:, :N] - x_ref)) / np.max(np.abs(x_ref))  # type: ignore[attr-defined]
        lsim_note = "-"
        if N <= 100:
            rng = np.random.default_rng(0)
            ur = np.repeat(rng.normal(size=n_steps // 100 + 1), 100)[: t.size]
            t_l, ref = median_time(lambda A=A, B=B, C=C, D=D, ur=ur: lsim((A, B, C, D), ur, t), 1)
            ours = simulate_lti(A, B, C, D, t, ur)
            xl = ref[2]  # type: ignore[index]
            e2 = np.max(np.abs(ours.x - xl)) / np.max(np.abs(xl))
            lsim_note = f"{e2:.1e} (lsim {t_l:.2f} s)"
        print(
            f"  {N:5d}  {n:6d}  {elapsed:8.3f}  {n_steps / elapsed:10.3e}  {err:14.2e}"
            f"             {lsim_note}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="10^5 samples, N <= 100")
    args = parser.parse_args()
    if args.quick:
        bench_3state(args.repeats, 10**5)
        bench_chain(args.repeats, [10, 100], 10**4)
    else:
        bench_3state(args.repeats, 10**6)
        bench_chain(args.repeats, [10, 100, 1000], 10**4)


if __name__ == "__main__":
    main()
