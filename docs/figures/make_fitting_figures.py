"""Make the figures of docs/fitting.md (run from the repository root)::

    python docs/figures/make_fitting_figures.py

* ``fit_crank_card.png`` -- the Kelvin and generalized fits to the simulated
  crank card (``netlists/data/cards/formats/crank_card.json``), by the CLI.
* ``by_position_kinematics.png`` -- the card sampled by position: its time from
  the harmonic default and from the true crank kinematics, against the
  simulation's own time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
IN, LBF = 0.0254, 4.4482216152605


def main() -> None:
    sys.path.insert(0, str(ROOT))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ve_circuits.cli.app import main as cli
    from ve_circuits.wells.cards import read_card

    formats = ROOT / "netlists" / "data" / "cards" / "formats"
    cli(["fit", str(ROOT / "netlists" / "kelvin.net"), "--card", str(formats / "crank_card.json"),
         "--fit", "m,c0,k0", "--scale", "--compare",
         str(ROOT / "netlists" / "generalized.net") + ":m,k1,c1,k2,c2",
         "--plot", str(HERE / "fit_crank_card.png"), "--force"])
    truth = read_card(ROOT / "netlists" / "data" / "cards" / "rodstring_20seg.csv")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    by_pos = read_card(formats / "crank_by_position.csv")
    ax1.plot(by_pos.position / IN, by_pos.load / LBF, ".-", ms=3, lw=0.8, color="k")
    ax1.set_xlabel("polished-rod position [in]")
    ax1.set_ylabel("polished-rod load [lbf]")
    ax1.set_title("crank_by_position.csv: 200 samples evenly in position")
    ax2.plot(truth.t, truth.position / IN, color="0.6", lw=4, label="simulation (true time)")
    for kin, style in (("crank:50,0.3", "-"), (None, "--")):
        card = read_card(formats / "crank_by_position.csv", kinematics=kin)
        ax2.plot(card.t, card.position / IN, style, lw=1.4,
                 label=f"time from {kin or 'harmonic (default)'}")
    ax2.set_xlabel("time [s] (6.4 strokes/min)")
    ax2.set_ylabel("polished-rod position [in]")
    ax2.set_title("time for a card sampled by position")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(HERE / "by_position_kinematics.png", dpi=110)
    err = {kin: float(np.max(np.abs(np.interp(c.t, truth.t, truth.position) - c.position))) / IN
           for kin, c in ((k, read_card(formats / "crank_by_position.csv", kinematics=k))
                          for k in ("crank:50,0.3", None))}
    print(f"wrote 2 figures; position error at the assigned times: crank {err['crank:50,0.3']:.4f}"
          f" in, harmonic {err[None]:.2f} in")


if __name__ == "__main__":
    main()
