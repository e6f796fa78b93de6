"""Make ``polished_rod_load.csv``: a SYNTHETIC polished-rod (bridle) load for one stroke.

Deterministic (no random numbers); run from anywhere:
``python netlists/data/make_polished_rod_load.py``.

How it is made
--------------
A real dynamometer record is not shipped (the seed paper's load comes from a
commercial software example).  This one is a smooth periodic signal built from
a few Fourier harmonics of the pump phase ``theta = 2 pi t / T``:

* a rounded square wave (odd harmonics 1, 3, 5 with Lanczos smoothing): the
  load is high on the upstroke (rods plus fluid) and low on the downstroke
  (buoyant rods only);
* a rod-string ringing term (harmonics 4 and 6) that gives the typical
  waviness of a measured card;

then mapped affinely so that the minimum is 7,300 lbf and the maximum
12,200 lbf.  Sampling: 30 samples/s over exactly one stroke of 281 intervals,
T = 281/30 = 9.3667 s, i.e. 6.406 strokes/min (about 6.4).  The last row
(t = T) repeats the first value, so the series closes as a periodic load.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

RATE = 30.0  # samples per second
INTERVALS = 281  # T = 281 / 30 s = 9.3667 s -> 6.406 strokes/min
LOW, HIGH = 7300.0, 12200.0  # lbf


def load(theta: np.ndarray) -> np.ndarray:
    """The normalised load shape (arbitrary units) at pump phase ``theta``."""
    square = sum(np.sinc(n / 6.0) * np.sin(n * theta) / n for n in (1, 3, 5))
    ringing = 0.08 * np.sin(4 * theta + 0.6) + 0.04 * np.sin(6 * theta + 1.1)
    return square + ringing + 0.15 * np.cos(theta)


def main() -> Path:
    T = INTERVALS / RATE
    t = np.arange(INTERVALS + 1) / RATE
    shape = load(2 * np.pi * t / T)
    shape[-1] = shape[0]
    lo, hi = shape.min(), shape.max()
    lbf = LOW + (shape - lo) * (HIGH - LOW) / (hi - lo)
    out = Path(__file__).with_name("polished_rod_load.csv")
    header = [
        "# SYNTHETIC polished-rod load for one pump stroke (not a measurement).",
        "# Made by netlists/data/make_polished_rod_load.py: Fourier harmonics of the pump",
        "# phase (rounded square wave + rod ringing), scaled to 7300..12200 lbf.",
        f"# {RATE:g} samples/s, one stroke T = {T:.6g} s ({60 / T:.4g} strokes/min);",
        "# the last row (t = T) repeats the first value: the series closes periodically.",
        "# Units: time in s, load in lbf (ve_circuits converts lbf to N on reading).",
        "t [s],load [lbf]",
    ]
    rows = [f"{a:.6f},{b:.3f}" for a, b in zip(t, lbf, strict=True)]
    out.write_text("\n".join([*header, *rows]) + "\n", encoding="utf-8")
    return out


if __name__ == "__main__":
    print(f"wrote {main()}")
