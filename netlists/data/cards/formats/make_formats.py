"""Export one simulated crank-driven card in every format ``ve_circuits`` reads.

Run from the repository root (deterministic, no third-party data)::

    python netlists/data/cards/formats/make_formats.py

The card is ``netlists/data/cards/rodstring_20seg.csv``, made by
``netlists/data/cards/make_cards.py``: 4000 ft of 7/8 in steel rods in 20
lumped segments driven by a slider crank (crank radius 50 in, crank /
connecting-rod ratio 0.3: a 100 in stroke) at 6.4 strokes/min, a pump with
valves at the bottom; 282 samples at 30 samples/s.  Written here as

* ``crank_card.csv`` -- comma separated, ``t,position,load``, in / lbf, spm;
* ``crank_card_semicolon.csv`` -- semicolons and decimal commas, mm / kgf;
* ``crank_card_whitespace.txt`` -- space separated, m / daN, no spm (the
  time column gives the period: the file closes itself with a last row at
  ``t0 + T`` repeating the first);
* ``crank_card.json`` -- the documented JSON card (time, position, load,
  spm, units);
* ``crank_card.mat`` -- MATLAB 5 vectors ``X`` [in], ``F`` [lbf], ``t`` [s]
  and ``spm`` (MAT files carry no units: the reader assumes in / lbf and
  says so, or give them as options);
* ``crank_by_position.csv`` -- 200 samples evenly in position (100 up, 100
  down) as many controllers store them, no time: read it with
  ``--kinematics crank:50,0.3`` (the true motion) or the harmonic default;
* ``crank_headerless.txt`` -- headerless, two columns *load position*
  (``--columns load,position``), the same 200 samples, no units (assumed
  in / lbf and said).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import scipy.io

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
IN, LBF, KGF, DAN = 0.0254, 4.4482216152605, 9.80665, 10.0
NOTE = ("simulated crank-driven card (rodstring_20seg.csv of make_cards.py), exported by "
        "netlists/data/cards/formats/make_formats.py")


def by_position(t: np.ndarray, x: np.ndarray, f: np.ndarray, period: float, per_leg: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """Samples evenly in position on the upstroke and the downstroke (load interpolated)."""
    tc, xc, fc = np.append(t, period), np.append(x, x[0]), np.append(f, f[0])
    top = int(np.argmax(xc))
    levels = np.linspace(xc.min(), xc.max(), per_leg + 1)
    t_up = np.interp(levels[:-1], xc[:top + 1], tc[:top + 1])
    t_down = np.interp(-levels[::-1][:-1], -xc[top:], tc[top:])
    times = np.concatenate([t_up, t_down])
    return np.interp(times, tc, xc), np.interp(times, tc, fc)


def main() -> None:
    sys.path.insert(0, str(ROOT))
    from ve_circuits.wells.cards import read_card

    card = read_card(ROOT / "netlists" / "data" / "cards" / "rodstring_20seg.csv")
    t, x, f = card.t[:-1], card.position[:-1], card.load[:-1]
    spm = card.spm
    rows = [f"{ti:.6f},{xi / IN:.6f},{fi / LBF:.3f}" for ti, xi, fi in zip(t, x, f, strict=True)]
    (HERE / "crank_card.csv").write_text(
        f"# {NOTE}\n# units: time=s, position=in, load=lbf\n# spm: {spm:.10g}\n"
        "t,position,load\n" + "\n".join(rows) + "\n", encoding="utf-8")
    rows = [f"{ti:.6f};{xi * 1000:.4f};{fi / KGF:.3f}".replace(".", ",")
            for ti, xi, fi in zip(t, x, f, strict=True)]
    (HERE / "crank_card_semicolon.csv").write_text(
        f"# {NOTE}\n# spm: {spm:.10g}\nt;position [mm];load [kgf]\n" + "\n".join(rows) + "\n",
        encoding="utf-8")
    # no spm: the time column must give the period, so the file closes itself (a last row
    # at t0 + T repeating the first); the 282 samples at 1/30 s do not tile T = 9.375 s
    # (t[-1] + dt = 9.4 s would be read as 6.383 SPM)
    rows = [f"{ti:10.6f} {xi:12.8f} {fi / DAN:12.4f}" for ti, xi, fi in
            zip((*t, card.period), (*x, x[0]), (*f, f[0]), strict=True)]
    (HERE / "crank_card_whitespace.txt").write_text(
        f"# {NOTE}\n# units: time=s, position=m, load=daN\ntime position load\n"
        + "\n".join(rows) + "\n", encoding="utf-8")
    obj = {"time": [round(v, 6) for v in t], "position": [round(v / IN, 6) for v in x],
           "load": [round(v / LBF, 3) for v in f], "spm": spm,
           "units": {"time": "s", "position": "in", "load": "lbf"}, "notes": [NOTE]}
    (HERE / "crank_card.json").write_text(json.dumps(obj, indent=1) + "\n", encoding="utf-8")
    scipy.io.savemat(HERE / "crank_card.mat", {"X": x / IN, "F": f / LBF, "t": t, "spm": spm},
                     do_compression=True, oned_as="column")
    xp, fp = by_position(t, x, f, card.period, 100)
    rows = [f"{xi / IN:.6f},{fi / LBF:.3f}" for xi, fi in zip(xp, fp, strict=True)]
    (HERE / "crank_by_position.csv").write_text(
        f"# {NOTE}; 200 samples evenly in position (100 up, 100 down), no time\n"
        f"# units: position=in, load=lbf\n# spm: {spm:.10g}\nposition,load\n"
        + "\n".join(rows) + "\n", encoding="utf-8")
    rows = [f"{fi / LBF:.3f} {xi / IN:.6f}" for xi, fi in zip(xp, fp, strict=True)]
    (HERE / "crank_headerless.txt").write_text(
        f"# {NOTE}; columns: load position; no units\n# spm: {spm:.10g}\n" + "\n".join(rows)
        + "\n", encoding="utf-8")
    print(f"wrote 7 files in {HERE.relative_to(ROOT)} ({t.size} samples by time, "
          f"{xp.size} by position)")


if __name__ == "__main__":
    main()
