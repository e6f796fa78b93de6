"""Make the figures of docs/wells.md (deterministic).  Run from the repository root::

    MPLBACKEND=Agg python docs/figures/make_wells_figures.py
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ve_circuits.wells.cards import read_card
from ve_circuits.wells.downhole import downhole_card, plot_downhole
from ve_circuits.wells.line import Damping, string_chain
from ve_circuits.wells.rodstring import read_rods

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
IN, LBF = 0.0254, 4.4482216152605


def example_card() -> None:
    card = read_card(ROOT / "netlists/data/cards/rodstring_20seg.csv")
    rods = read_rods(ROOT / "netlists/data/rods/rodstring_20seg.toml")
    dh = downhole_card(card, rods, damping=Damping("viscous", c=0.4), harmonics=30)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_downhole(dh, ax=ax, title="rodstring_20seg.csv: 4000 ft of 7/8 in steel, "
                  "viscous c = 0.4 1/s")
    fig.tight_layout()
    fig.savefig(HERE / "wells_example_card.png", dpi=110)
    plt.close(fig)


def recovery() -> None:
    rods = read_rods(ROOT / "netlists/data/rods/taper_86.toml")
    damping = Damping("viscous", c=0.3)
    period, n = 60 / 7.0, 300
    t = np.arange(n) * period / n
    ph = t / period

    def rc(u):
        return 0.5 - 0.5 * np.cos(np.pi * np.clip(u, 0, 1))

    stroke, fo, dwell = 80 * IN, 8000 * LBF, 0.12
    xp = np.where(ph < 0.5, stroke * rc((ph - dwell) / (0.5 - dwell)),
                  stroke * (1 - rc((ph - 0.5 - dwell) / (0.5 - dwell))))
    fp = np.where(ph < 0.5, fo * rc(ph / dwell), fo * (1 - rc((ph - 0.5) / dwell)))
    m = string_chain(2j * np.pi * np.arange(1, n // 2 + 1) / period, rods.sections, damping)
    X, F = np.fft.rfft(xp), np.fft.rfft(fp)
    X0, F0 = X.copy(), F.copy()
    X0[1:] = m[:, 0, 0] * X[1:] + m[:, 0, 1] * F[1:]
    F0[1:] = m[:, 1, 0] * X[1:] + m[:, 1, 1] * F[1:]
    F0[0] += n * rods.buoyant_weight
    xs, fs = np.fft.irfft(X0, n), np.fft.irfft(F0, n)
    xs = xs - xs.min()  # polished-rod position from the bottom of its stroke
    card = SimpleNamespace(t=np.append(t, period), position=np.append(xs, xs[0]),
                           load=np.append(fs, fs[0]), period=period, position_unit="in",
                           load_unit="lbf", source="forward simulation")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    dh = downhole_card(card, rods, damping=damping, harmonics=30)
    plot_downhole(dh, ax=ax, title="3-taper string (taper_86.toml), 7 SPM: chosen full-pump "
                  "card and its recovery")
    for k, style in ((8, "C2--"),):
        low = downhole_card(card, rods, damping=damping, harmonics=k)
        ax.plot(low.pump_position / IN, low.pump_load / LBF, style, lw=1,
                label=f"pump, {k} harmonics")
    shift = xs.min() - xp.min()
    ax.plot(np.append(xp, xp[0]) / IN + shift / IN, np.append(fp, fp[0]) / LBF, "k:", lw=1.5,
            label="pump card chosen (forward input)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "wells_recovery.png", dpi=110)
    plt.close(fig)


def rodfit() -> None:
    from ve_circuits.wells.rodfit import fit_rod_damping, plot_rodfit

    card = read_card(ROOT / "netlists/data/cards/formats/crank_card_semicolon.csv")
    rods = read_rods(ROOT / "netlists/data/rods/rodstring_20seg.toml")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_rodfit(fit_rod_damping(card, rods, model="viscous"), ax=ax)
    fig.tight_layout()
    fig.savefig(HERE / "wells_rodfit.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    example_card()
    recovery()
    rodfit()
