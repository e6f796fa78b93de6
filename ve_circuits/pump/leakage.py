"""Plunger leakage (slippage) in field terms, beside the published empirical correlations.

The physics is :mod:`ve_circuits.pump.gap`.  Over a pumping stroke the
travelling valve holds the fluid load only on the upstroke, so the
pressure-driven (Poiseuille) slippage flows for half the cycle while the
plunger drags fluid up the gap (Couette) against it; on the downstroke both
ends of the gap see the same pressure.  :func:`leakage` reports the Poiseuille
rate under the differential pressure (what the correlations quote), its range
from a concentric to a touching (fully eccentric) plunger, and, given the
pumping speed and stroke of a harmonic plunger motion, the volumes per stroke.

Empirical correlations (field units: ``D`` plunger diameter [in], ``dp``
differential pressure [psi], ``C`` *diametral* clearance [in], ``mu``
viscosity [cP], ``L`` plunger length [in]; result in bbl/d):

* ARCO / Hydro-F (Harbison-Fischer), Patterson et al., "Progress Report #3 on
  Fluid Slippage in Down-Hole Rod-Drawn Oil Well Pumps", Southwestern Petroleum
  Short Course, Lubbock, 2000:  ``S = 870 D dp C^1.52 / (mu^0.52 L)``.
  Fitted to test-stand data at a plunger velocity of about 2.6 ft/s, clearances
  up to about 0.012 in (reproduced by the ChevronTexaco/Phillips calculator
  that quotes that report; its table 1.25–2.75 in x 0.003–0.012 in is
  reproduced by this form in tests/test_leakage.py).
* Patterson (ARCO-HF with a pumping-speed term), as presented by Rowlan, McCoy
  and Lea (Echometer / Texas Tech, Sucker Rod Pumping Workshop 2012):
  ``S = 453 (0.14 SPM + 1) D dp C^1.52 / (mu^0.52 L)``.  The public copy of
  that slide is garbled ("453 0.14 SPM 1"); the reading used here is the one
  consistent with ARCO-HF at its stated 2.6 ft/s (a 144 in stroke at 6.6 SPM
  gives ``453 (0.14 * 6.6 + 1) = 871``), but the coefficients could not be
  checked against the original paper: treat it as unverified.

Both are dimensional fits, valid only in the units above and roughly the
tested range (water-like to light oil, 0.001–0.012 in clearance, up to about
3000 psi).  Their clearance exponent 1.52 (not 3) is why they disagree with the
laminar formula at both ends of the clearance range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ve_circuits.pump.gap import LAMINAR_REYNOLDS, AnnularGap, gap_flow
from ve_circuits.pump.units import BBL_PER_DAY, IN, PSI

__all__ = ["Leakage", "StrokeLeakage", "arco_hf", "leakage", "leakage_sweep", "patterson",
           "plot_leakage_sweep"]


def arco_hf(*, diameter_in: float, dp_psi: float, clearance_in: float, viscosity_cp: float,
            length_in: float) -> float:
    """ARCO/Hydro-F slippage [bbl/d] (Patterson et al. 2000; field units, see module notes).

    >>> round(arco_hf(diameter_in=2.0, dp_psi=2351, clearance_in=0.008, viscosity_cp=1.0,
    ...               length_in=48), 1)
    55.4
    """
    return (870.0 * diameter_in * dp_psi * clearance_in**1.52
            / (viscosity_cp**0.52 * length_in))


def patterson(*, diameter_in: float, dp_psi: float, clearance_in: float, viscosity_cp: float,
              length_in: float, spm: float) -> float:
    """Patterson slippage [bbl/d]: ARCO/Hydro-F with a pumping-speed term (unverified form).

    >>> round(patterson(diameter_in=2.0, dp_psi=2351, clearance_in=0.008, viscosity_cp=1.0,
    ...                 length_in=48, spm=6.6), 1)
    55.5
    """
    return (453.0 * (0.14 * spm + 1.0) * diameter_in * dp_psi * clearance_in**1.52
            / (viscosity_cp**0.52 * length_in))


@dataclass(frozen=True)
class StrokeLeakage:
    """Volumes over one stroke of harmonic plunger motion (SI, m^3; rates m^3/s).

    ``poiseuille`` leaks down during the upstroke (half the period, concentric);
    ``couette`` is carried up by the plunger during the upstroke
    (``pi D delta S / 2``); ``net = poiseuille - couette``; ``net_rate`` is the
    cycle average; ``peak_reynolds`` at the fastest point of the upstroke.
    """

    period: float
    stroke: float
    poiseuille: float
    couette: float
    net: float
    net_rate: float
    peak_reynolds: float


@dataclass(frozen=True)
class Leakage:
    """Leakage past a plunger under a differential pressure (SI inside).

    ``rate`` is the concentric Poiseuille rate [m^3/s] and ``rate_eccentric``
    the touching-plunger rate (x2.5); ``reynolds`` and ``regime`` for the
    Poiseuille flow; ``correlations`` maps a name to its rate [m^3/s].
    """

    gap: AnnularGap
    dp: float
    rate: float
    rate_eccentric: float
    reynolds: float
    regime: str
    stroke: StrokeLeakage | None
    correlations: dict[str, float]


def _regime(gap: AnnularGap, reynolds: float) -> str:
    if reynolds < LAMINAR_REYNOLDS:
        text = f"laminar, Re {reynolds:.3g} < {LAMINAR_REYNOLDS:g}"
    else:
        text = f"NOT laminar (formula invalid), Re {reynolds:.3g} >= {LAMINAR_REYNOLDS:g}"
    if not gap.narrow:
        text += f"; gap not narrow (delta/D = {gap.gap / gap.diameter:.3g}: off by ~delta/D)"
    return text


def _over_stroke(gap: AnnularGap, dp: float, rate: float, *, spm: float, stroke: float,
                 density: float) -> StrokeLeakage:
    period = 60.0 / spm
    poiseuille = rate * period / 2
    couette = gap.coupling * stroke
    peak_v = math.pi * stroke / period  # (S/2) * omega
    peak = gap_flow(gap, -dp, peak_v, density=density)
    net = poiseuille - couette
    return StrokeLeakage(period, stroke, poiseuille, couette, net, net / period, peak.reynolds)


def leakage(*, diameter: float, clearance: float, length: float, dp: float, viscosity: float,
            density: float = 1000.0, spm: float | None = None,
            stroke: float | None = None) -> Leakage:
    """Plunger leakage for a diametral ``clearance`` (SI inputs; see the module notes).

    Parameters
    ----------
    diameter, clearance, length : float
        Plunger diameter, diametral clearance (barrel ID - plunger OD), plunger length [m].
    dp : float
        Differential pressure across the plunger on the upstroke [Pa], > 0.
    viscosity : float
        [Pa s].
    density : float
        [kg/m^3], for the Reynolds number only (default water, 1000).
    spm, stroke : float, optional
        Pumping speed [strokes/min] and plunger stroke [m]: both or neither.

    Examples
    --------
    >>> r = leakage(diameter=1.75 * IN, clearance=0.003 * IN, length=48 * IN,
    ...             dp=2500 * PSI, viscosity=1e-3)
    >>> f"{r.rate / BBL_PER_DAY:.2f} to {r.rate_eccentric / BBL_PER_DAY:.1f} bbl/d; {r.regime}"
    '4.94 to 12.4 bbl/d; laminar, Re 130 < 2000'
    """
    if (spm is None) != (stroke is None):
        raise ValueError("leakage over a stroke needs both spm and stroke")
    if not (math.isfinite(dp) and dp > 0):
        raise ValueError(f"differential pressure must be > 0, got {dp!r}")
    gap = AnnularGap(diameter=diameter, gap=clearance / 2, length=length, viscosity=viscosity)
    flow = gap_flow(gap, -dp, 0.0, density=density)
    rate = -flow.poiseuille
    field = dict(diameter_in=diameter / IN, dp_psi=dp / PSI, clearance_in=clearance / IN,
                 viscosity_cp=viscosity / 1e-3, length_in=length / IN)
    correlations = {"ARCO/Hydro-F (Patterson et al. 2000)": arco_hf(**field) * BBL_PER_DAY}
    over = None
    if spm is not None and stroke is not None:
        if not (spm > 0 and stroke > 0):
            raise ValueError("spm and stroke must be > 0")
        correlations["Patterson (with SPM; unverified form)"] = (
            patterson(**field, spm=spm) * BBL_PER_DAY)
        over = _over_stroke(gap, dp, rate, spm=spm, stroke=stroke, density=density)
    return Leakage(gap, dp, rate, rate * 2.5, flow.reynolds, _regime(gap, flow.reynolds), over,
                   correlations)


def leakage_sweep(clearances: np.ndarray, *, diameter: float, length: float, dp: float,
                  viscosity: float, spm: float) -> dict[str, np.ndarray]:
    """Leakage [m^3/s] over diametral ``clearances`` [m]: theory and both correlations.

    Keys: ``"concentric"``, ``"touching"`` (x2.5), ``"ARCO/Hydro-F"``, ``"Patterson"``.

    >>> s = leakage_sweep(np.array([0.003 * IN]), diameter=1.75 * IN, length=48 * IN,
    ...                   dp=2500 * PSI, viscosity=1e-3, spm=6.4)
    >>> [round(float(v[0] / BBL_PER_DAY), 1) for v in s.values()]
    [4.9, 12.4, 11.6, 11.5]
    """
    out: dict[str, list[float]] = {"concentric": [], "touching": [], "ARCO/Hydro-F": [],
                                   "Patterson": []}
    for c in np.asarray(clearances, dtype=float):
        r = leakage(diameter=diameter, clearance=float(c), length=length, dp=dp,
                    viscosity=viscosity, spm=spm, stroke=1.0)
        arco, patt = r.correlations.values()
        for key, value in zip(out, (r.rate, r.rate_eccentric, arco, patt), strict=True):
            out[key].append(value)
    return {k: np.array(v) for k, v in out.items()}


def plot_leakage_sweep(clearances: np.ndarray, sweep: dict[str, np.ndarray], *, ax=None,
                       title: str | None = None):
    """Leakage [bbl/d] against diametral clearance [in] (log scale); returns the axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.5, 4.5))
    c = np.asarray(clearances) / IN
    ax.fill_between(c, sweep["concentric"] / BBL_PER_DAY, sweep["touching"] / BBL_PER_DAY,
                    alpha=0.25, label="laminar gap, concentric to touching (x2.5)")
    ax.plot(c, sweep["concentric"] / BBL_PER_DAY, "k-", lw=1)
    ax.plot(c, sweep["ARCO/Hydro-F"] / BBL_PER_DAY, "--", label="ARCO/Hydro-F (2000)")
    ax.plot(c, sweep["Patterson"] / BBL_PER_DAY, ":", label="Patterson (with SPM; unverified)")
    ax.set_yscale("log")
    ax.set_xlabel("diametral clearance [in]")
    ax.set_ylabel("leakage [bbl/d]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    return ax
