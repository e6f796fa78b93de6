"""Make the figures and the tables of docs/pump.md (deterministic; ~1 min).

Run from the repository root: ``python docs/figures/make_pump_figures.py``
(refuses to overwrite existing figures unless ``--force``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ve_circuits.pump.leakage import leakage, leakage_sweep, plot_leakage_sweep
from ve_circuits.pump.predict import (
    bar_rods,
    example_well,
    plot_cards,
    predict_card,
    well_hand_estimate,
)
from ve_circuits.units import BBL_PER_DAY, FT, IN, LBF, PSI

HERE = Path(__file__).resolve().parent


def _save(fig, name, force):
    path = HERE / name
    if path.exists() and not force:
        raise SystemExit(f"{path} exists (use --force)")
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    print("wrote", path)


def leakage_figure(force):
    c = np.linspace(0.001, 0.012, 60) * IN
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, mu in zip(axes, (1e-3, 10e-3), strict=True):
        sweep = leakage_sweep(c, diameter=1.75 * IN, length=48 * IN, dp=2500 * PSI,
                              viscosity=mu, spm=6.4, stroke=100 * IN)
        plot_leakage_sweep(c, sweep, ax=ax, title=f"1.75 in plunger, 48 in, 2500 psi, "
                           f"{mu * 1e3:g} cP, 6.4 SPM, 100 in")
    fig.tight_layout()
    _save(fig, "pump_leakage_vs_clearance.png", force)


TABLE_ROWS = [(1.25, 0.002, 500, 1, 5), (1.25, 0.003, 1500, 1, 10), (1.75, 0.003, 2500, 1, 6.4),
              (1.75, 0.003, 2500, 3, 6.4), (1.75, 0.004, 2500, 1, 6.4), (1.75, 0.005, 2500, 10, 10),
              (2.25, 0.005, 3000, 1, 15), (2.75, 0.002, 3000, 10, 5), (2.75, 0.005, 1500, 3, 10),
              (2.75, 0.007, 3000, 0.5, 15), (2.25, 0.004, 1000, 20, 8)]


def table():
    print("| plunger [in] | clearance [in] | dp [psi] | mu [cP] | SPM | concentric at rest | "
          "touching at rest | **headline** | ARCO/Hydro-F | Patterson (slide) | "
          "Patterson (workbook) | headline vs spread | Re (widest) | regime |")
    print("|" + "---|" * 14)
    for d, c, dp, mu, spm in TABLE_ROWS:
        r = leakage(diameter=d * IN, clearance=c * IN, length=48 * IN, dp=dp * PSI,
                    viscosity=mu * 1e-3, spm=spm, stroke=100 * IN)
        corr = [v / BBL_PER_DAY for v in r.correlations.values()]
        head = r.headline / BBL_PER_DAY
        lo, hi = min(corr), max(corr)
        where = "inside" if lo <= head <= hi else (
            f"{head / hi:.2g}x max" if head > hi else f"{head / lo:.2g}x min")
        print(f"| {d} | {c} | {dp} | {mu} | {spm} | {r.rate / BBL_PER_DAY:.3g} | "
              f"{r.rate_eccentric / BBL_PER_DAY:.3g} | **{head:.3g}** | "
              + " | ".join(f"{v:.3g}" for v in corr)
              + f" | {where} | {r.reynolds_widest:.3g} | "
              f"{'laminar' if r.reynolds_widest < 2000 else 'NOT laminar'} |")


CASES = {
    "full pump": {},
    "fluid pound: intake 500 -> 10 psi": {"intake_pressure": 10 * PSI},
    "gas interference: 20 % free gas, isothermal gas chamber": {"gas_fraction": 0.2},
    "leaking travelling valve: R_leak 1e10 Pa s/m^3": {"tv_leak_resistance": 1e10},
}


def cards_figure(force):
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5), sharex=True, sharey=True)
    for ax, (name, change) in zip(axes.flat, CASES.items(), strict=True):
        card = predict_card(example_well(**change), steps=2000)
        plot_cards(card, ax=ax)
        ax.set_title(f"{name} ({len(card.response.events)} switches/stroke)", fontsize=10)
        if change.get("gas_fraction"):  # mark where the valves open on the pump card
            for e in card.response.events:
                if e.on:
                    x = np.interp(e.time, card.t, card.pump_position) / IN
                    f = np.interp(e.time, card.t, card.pump_load) / (1000 * LBF)
                    what = "SV opens" if e.name == "standing valve" else "TV opens"
                    ax.annotate(f"{what} at {x:.1f} in", (x, f), xytext=(x + 6, f + 0.6),
                                fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.8})
    fig.suptitle("Predicted cards: 4,000 ft of 7/8 in rods (20 segments), 1.75 in pump, "
                 "6.4 SPM, 100 in harmonic stroke", fontsize=11)
    fig.tight_layout()
    _save(fig, "pump_cards.png", force)


def hand_figure(force):
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), sharey=True)
    for ax, spm in zip(axes, (1.0, 6.4, 10.0), strict=True):
        well = example_well(spm=spm)
        card = predict_card(well, steps=2000)
        h = well_hand_estimate(well)
        plot_cards(card, ax=ax, label="model")
        for value, name, style, colour in (
                (h.pprl, "Mills PPRL", "--", "k"), (h.mprl, "Mills MPRL", ":", "k"),
                (h.wave_pprl, "rod-wave PPRL", "--", "C2"),
                (h.wave_mprl, "rod-wave MPRL", ":", "C2")):
            ax.axhline(value / (1000 * LBF), color=colour, ls=style, lw=1, label=name)
        ax.axvline(h.plunger_stroke / IN, color="C3", lw=1, label="hand plunger stroke")
        peak, low = card.surface_load.max() / LBF, card.surface_load.min() / LBF
        ax.set_title(f"{spm:g} SPM (N/No {h.n_over_no:.3g}) [lbf]: PPRL {peak:,.0f}, Mills "
                     f"{h.pprl / LBF:,.0f}, rod-wave {h.wave_pprl / LBF:,.0f}\n"
                     f"MPRL {low:,.0f}, Mills {h.mprl / LBF:,.0f}, "
                     f"rod-wave {h.wave_mprl / LBF:,.0f}", fontsize=9)
    for ax in axes:
        ax.get_legend().remove()
    handles, labels = axes[0].get_legend_handles_labels()
    labels[-1] = "hand plunger stroke (elastic rods)"
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.suptitle("Typical well (4,000 ft of 7/8 in rods, 1.75 in pump, 100 in harmonic) "
                 "against the hand estimates", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    _save(fig, "pump_hand_estimates.png", force)


def wave_table():
    """Each hand estimate against the model over depth and speed (docs/pump.md)."""
    area = math.pi * (1.75 * IN) ** 2 / 4
    print("| depth [ft] | SPM | N/No | Mills peak / min | rod-wave peak / min |")
    print("|---|---|---|---|---|")
    for depth in (2000, 4000, 6000, 8000):
        for spm in (2, 4, 6.4, 8, 10, 12):
            well = example_well(spm=spm, chamber_volume=1.2 * area * 100 * IN,
                                rods=bar_rods(length=depth * FT, diameter=0.875 * IN,
                                             segments=20))
            card = predict_card(well, steps=1000)
            h = well_hand_estimate(well)
            peak, low = card.surface_load.max(), card.surface_load.min()
            print(f"| {depth} | {spm:g} | {h.n_over_no:.3f} | {h.pprl / peak - 1:+.1%} / "
                  f"{h.mprl / low - 1:+.1%} | {h.wave_pprl / peak - 1:+.1%} / "
                  f"{h.wave_mprl / low - 1:+.1%} |")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--force", action="store_true")
    parser.add_argument("--only", choices=("leakage", "cards", "hand", "wave"),
                        help="make only these")
    args = parser.parse_args()
    if args.only in (None, "leakage"):
        table()
        leakage_figure(args.force)
    if args.only in (None, "cards"):
        cards_figure(args.force)
    if args.only in (None, "hand"):
        hand_figure(args.force)
    if args.only in (None, "wave"):
        wave_table()


if __name__ == "__main__":
    main()
