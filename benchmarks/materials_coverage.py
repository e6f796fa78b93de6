"""Do the Prony fit's 95 % intervals cover the truth 95 % of the time?  And its speed.

Fits a three-arm generalized Maxwell model to many noisy copies (1 % multiplicative
noise, seeded) of one six-decade relaxation curve, and counts how often each true value
lies inside its reported 95 % interval, and how often all seven do at once.  Then times
the arm-count search (``arms="auto"``: 1..6 arms) and counts how often BIC picks the true
number for curves with 1..5 arms.

    PYTHONPATH=. python benchmarks/materials_coverage.py [--curves 40]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ve_circuits.materials.data import MaterialData
from ve_circuits.materials.fit import fit_prony

T = np.logspace(-3, 3, 61)


def curve(arms, einf=5e5):
    return einf + sum(e * np.exp(-T / tau) for e, tau in arms)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--curves", type=int, default=40)
    n = parser.parse_args().curves
    arms = ((1e6, 1e-2), (2e6, 1.0), (1.5e6, 1e2))
    truth = {"Einf": 5e5}
    for i, (e, tau) in enumerate(arms, start=1):
        truth[f"E{i}"], truth[f"tau{i}"] = e, tau
    cover = dict.fromkeys(truth, 0)
    joint = 0
    z = []
    t0 = time.perf_counter()
    for seed in range(n):
        y = curve(arms) * np.exp(0.01 * np.random.default_rng(seed).standard_normal(T.size))
        fit = fit_prony(MaterialData("relaxation", T, y, None), arms=3)
        est = {e.name: e for e in fit.fit.assessment.estimates}
        inside = {k: est[k].ci_low <= v <= est[k].ci_high for k, v in truth.items()}
        for k, ok in inside.items():
            cover[k] += ok
        joint += all(inside.values())
        z += [(np.log(est[k].value / v)) / est[k].log_stderr for k, v in truth.items()]
    dt = (time.perf_counter() - t0) / n
    print(f"3-arm fits of {n} noisy curves ({dt * 1e3:.0f} ms each):")
    print("  per-parameter coverage of the 95 % interval: "
          + ", ".join(f"{k} {100 * c / n:.0f} %" for k, c in cover.items()))
    print(f"  all seven inside at once: {100 * joint / n:.0f} % (0.95^7 = 70 % if independent)")
    print(f"  std of (estimate - truth)/stderr in log: {np.std(z):.2f} (1 if calibrated)")

    picks = {}
    t0 = time.perf_counter()
    runs = 0
    for true_n in range(1, 6):
        taus = np.logspace(-2, 2, true_n) if true_n > 1 else np.array([1.0])
        right = 0
        for seed in range(4):
            y = curve([(1e6, tau) for tau in taus])
            y = y * np.exp(0.01 * np.random.default_rng(100 + seed).standard_normal(T.size))
            right += fit_prony(MaterialData("relaxation", T, y, None)).arms == true_n
            runs += 1
        picks[true_n] = right
    dt = (time.perf_counter() - t0) / runs
    print(f"arms='auto' (1..6 arms, BIC), {dt:.2f} s per curve; right count picked:")
    for true_n, right in picks.items():
        spacing = 4 / (true_n - 1) if true_n > 1 else float("nan")
        print(f"  {true_n} true arms ({spacing:.2g} decades apart): {right}/4")


if __name__ == "__main__":
    main()
