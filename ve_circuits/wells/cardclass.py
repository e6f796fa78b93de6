"""The pump condition from the shape of the downhole card: a transparent rule classifier.

The pump card is normalised: position ``s = (x - x_bottom) / Sg`` (0 at the
bottom of the plunger stroke, 1 at the top) and load ``l = (F - lower) / Fo``
(0 on the lower plateau, 1 on the upper; :mod:`ve_circuits.wells.cardanalysis`).
The features (all dimensionless):

``fillage``        the load-off corner's fillage;
``pickup``         upstroke travel to the mid-load (load transfer);
``release``        downstroke travel from l = 0.9 to l = 0.1: the fraction of the
                   stroke spent unloading (a full pump's and a pound's are a few
                   per cent: a corner; a gas compression's a long part of it);
``bulge``          load at the middle of that release, less 0.5 (a convex,
                   gas-compression release is > 0; a straight one ~ 0);
``release_share``  that release over the travel from the top to the load-off corner,
                   ``release / max(1 - fillage, 0.01)``: ~0.9 when the load falls
                   all the way from the top to the corner (a gas compression),
                   well under 0.5 when it is held and then dropped (a pound's
                   corner), above 1 when the corner is the top (an ordinary load
                   transfer);
``steepening``     the load's drop per unit of travel over the last third of the
                   release (l 0.37 -> 0.1) over that on its first third (0.9 ->
                   0.63), capped at 100: 1 on a straight transfer (and on a
                   step, with no travel to measure), > 1 on a
                   concave one (a gas compression: the pressure rises ever
                   faster as the volume shrinks, ``dp/dV = -n p / V``, so the
                   slope grows about as ``p^2``), < 1 on a convex one;
``up_end``         mean load on the upstroke for s in 0.80..0.95;
``up_dip``         the upstroke's mean load at s 0.15..0.30 and 0.70..0.85, less
                   its minimum for s in 0.35..0.65 (slippage mid-barrel);
``down_end``       mean load on the downstroke for s in 0.01..0.08 (a load
                   picked up before the bottom: a leaking standing valve);
``spike_up``       the highest load at s > 0.85 above the upper plateau;
``spike_down``     the lowest load at s < 0.15 below the lower plateau;
``level``          the lower load plateau over the buoyant rod weight (0 on a
                   sound string: the travelling valve is open; a parted string
                   loses the weight below the part);
``fluid_ratio``    ``Fo`` over the buoyant rod weight.

Each class has a score in [0, 1] built from a few of the features with linear
ramps ``ramp(v, a, b)`` (0 below ``a``, 1 above ``b``); the class is the highest
score, "full pump" scores what the others leave, and the confidence is the
winner's share of all scores.  The rules and their ramps are in
:data:`RULES`: nothing is fitted.

Examples
--------
>>> import numpy as np
>>> x = np.r_[np.linspace(0, 2.5, 60), np.linspace(2.5, 0, 60)]
>>> f = np.r_[np.full(60, 9000.0), np.full(30, 9000.0), np.zeros(30)]
>>> c = classify(x, f, buoyant_weight=30000.0)
>>> c.name, round(c.features["fillage"], 2)
('pound', 0.5)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from ve_circuits.wells.cardanalysis import FillageConstruction, fillage_construction

__all__ = ["CLASS_NAMES", "RULES", "CardClass", "card_features", "classify", "classify_card"]

FloatArray = NDArray[np.float64]

#: Classes by key, with their names in words.
CLASS_NAMES: Mapping[str, str] = MappingProxyType({
    "full": "full pump", "pound": "fluid pound (incomplete fillage)",
    "gas": "gas interference", "tv_leak": "travelling-valve leak",
    "sv_leak": "standing-valve leak", "tag_up": "pump tagging up",
    "tag_down": "pump tagging down", "unanchored": "unanchored tubing",
    "worn_barrel": "worn or split barrel", "parted": "parted rods",
})


def ramp(value: float, low: float, high: float) -> float:
    """0 below ``low``, 1 above ``high``, linear between (``low > high``: falling).

    >>> ramp(0.5, 0.0, 1.0), ramp(2.0, 0.0, 1.0), ramp(0.25, 1.0, 0.0)
    (0.5, 1.0, 0.75)
    """
    if not math.isfinite(value):
        return 0.0
    return float(min(1.0, max(0.0, (value - low) / (high - low))))


def _rule(*terms: tuple[str, float, float]) -> Callable[[Mapping[str, float]], float]:
    def score(feat: Mapping[str, float]) -> float:
        return float(np.prod([ramp(feat[name], a, b) for name, a, b in terms]))
    score.terms = terms  # type: ignore[attr-defined]
    return score


#: class -> the score rule: a product of ramps (feature, 0 at, 1 at).
RULES: Mapping[str, Callable[[Mapping[str, float]], float]] = MappingProxyType({
    "parted": _rule(("level", -0.1, -0.15)),
    "tag_down": _rule(("spike_down", 0.15, 0.3), ("down_end", 0.15, 0.05),
                      ("level", -0.15, -0.1)),
    "tag_up": _rule(("spike_up", 0.15, 0.3), ("level", -0.15, -0.1)),
    # a pound: the load-off corner below the top, and sharp (the load held, then dropped
    # within a small share of the travel down to the corner); gas: the load falling all
    # the way from the top to the corner, concave (the drop steepens as the gas
    # compresses); neither needs a late pick-up, which the true gas card does not have
    "pound": _rule(("fillage", 0.98, 0.96), ("release_share", 0.4, 0.25),
                   ("pickup", 0.04, 0.025), ("down_end", 0.3, 0.15), ("level", -0.15, -0.1)),
    "gas": _rule(("fillage", 0.98, 0.96), ("release_share", 0.4, 0.6),
                 ("steepening", 1.8, 2.6), ("down_end", 0.3, 0.15), ("level", -0.15, -0.1)),
    "unanchored": _rule(("pickup", 0.008, 0.012), ("release", 0.012, 0.018),
                        ("bulge", 0.1, 0.05), ("up_end", 0.8, 0.9),
                        ("up_dip", 0.15, 0.05), ("level", -0.15, -0.1)),
    "tv_leak": _rule(("up_end", 0.97, 0.92), ("up_dip", 0.15, 0.05), ("level", -0.15, -0.1)),
    "sv_leak": _rule(("down_end", 0.1, 0.2), ("level", -0.15, -0.1)),
    "worn_barrel": _rule(("up_dip", 0.1, 0.2), ("level", -0.15, -0.1)),
})


@dataclass(frozen=True)
class CardClass:
    """A card's class, its confidence, every class's score and the features.

    ``deciding`` names the features of the winning rule with their values.
    """

    name: str
    confidence: float
    scores: Mapping[str, float]
    features: Mapping[str, float]
    deciding: tuple[tuple[str, float], ...]

    @property
    def words(self) -> str:
        return CLASS_NAMES[self.name]


def _window(s: FloatArray, ld: FloatArray, lo: float, hi: float, how=np.mean) -> float:
    inside = (s >= lo) & (s <= hi)
    return float(how(ld[inside])) if inside.any() else math.nan


def _first_below(s: FloatArray, ld: FloatArray, level: float) -> float:
    """The position where the downstroke's load first falls below ``level`` (else its end)."""
    idx = np.nonzero(ld < level)[0]
    return float(s[idx[0]]) if idx.size else float(s[-1])


def _release(s: FloatArray, ld: FloatArray) -> tuple[float, float]:
    """Downstroke travel from l = 0.9 to l = 0.1, and the load at its middle less 0.5."""
    hi, lo = _first_below(s, ld, 0.9), _first_below(s, ld, 0.1)
    travel = max(hi - lo, 0.0)
    if travel <= 0:
        return 0.0, 0.0
    middle = 0.5 * (hi + lo)
    inside = (s <= hi) & (s >= lo)
    j = np.nonzero(inside)[0]
    mid_load = float(np.interp(middle, s[j][::-1], ld[j][::-1])) if j.size > 1 else 0.5
    return travel, mid_load - 0.5


def _steepening(s: FloatArray, ld: FloatArray) -> float:
    """The downstroke's (``s`` falling from the top) drop per travel over the last third
    of the release over that on its first third (crossings of l = 0.9, 0.633, 0.367,
    0.1), capped at 100."""
    a, b, c, d = (_first_below(s, ld, v) for v in (0.9, 0.9 - 0.8 / 3, 0.1 + 0.8 / 3, 0.1))
    first, last = max(a - b, 0.0), max(c - d, 0.0)
    if first <= 0:
        return 1.0 if last <= 0 else 0.0  # no travel to measure: a step, called straight
    return float(min(first / max(last, 1e-12), 100.0))


def card_features(x: FloatArray, f: FloatArray, *, buoyant_weight: float,
                  construction: FillageConstruction | None = None) -> dict[str, float]:
    """The features of one pump card (see the module docstring); one stroke, time order."""
    x, f = np.asarray(x, dtype=float), np.asarray(f, dtype=float)
    if x.size > 1 and x[-1] == x[0] and f[-1] == f[0]:
        x, f = x[:-1], f[:-1]
    c = construction or fillage_construction(x, f, reference_load=buoyant_weight)
    n = x.size
    fo = max(c.upper - c.lower, 1e-12)
    s = (x - c.x_bottom) / max(c.gross_stroke, 1e-12)
    ld = (f - c.lower) / fo
    up = (c.bottom_index + np.arange((c.top_index - c.bottom_index) % n + 1)) % n
    down = (c.top_index + np.arange((c.bottom_index - c.top_index) % n + 1)) % n
    release, bulge = _release(s[down], ld[down])
    sides = np.nanmean([_window(s[up], ld[up], 0.15, 0.30), _window(s[up], ld[up], 0.70, 0.85)])
    fillage = c.fillage if c.defined else math.nan
    return {
        "fillage": fillage,
        "pickup": c.load_transfer / max(c.gross_stroke, 1e-12),
        "release": release,
        "bulge": bulge,
        "release_share": release / max(1.0 - fillage, 0.01) if math.isfinite(fillage)
        else math.nan,
        "steepening": _steepening(s[down], ld[down]),
        "up_end": _window(s[up], ld[up], 0.80, 0.95),
        "up_dip": float(sides - _window(s[up], ld[up], 0.35, 0.65, np.min)),
        "down_end": _window(s[down], ld[down], 0.01, 0.08),
        "spike_up": float(np.max(np.where(s > 0.85, ld, -np.inf)) - 1.0),
        "spike_down": float(-np.min(np.where(s < 0.15, ld, np.inf))),
        "level": float(c.lower / buoyant_weight),
        "fluid_ratio": float(fo / buoyant_weight),
    }


def classify(x: FloatArray, f: FloatArray, *, buoyant_weight: float,
             construction: FillageConstruction | None = None) -> CardClass:
    """The class of one pump card (position [m], effective load [N], one stroke)."""
    feat = card_features(x, f, buoyant_weight=buoyant_weight, construction=construction)
    scores = {name: rule(feat) for name, rule in RULES.items()}
    scores["full"] = max(0.0, 1.0 - max(scores.values()))
    name = max(scores, key=lambda k: scores[k])
    total = sum(scores.values())
    confidence = scores[name] / total if total > 0 else 0.0
    terms = getattr(RULES.get(name), "terms", ())
    keys = [t[0] for t in terms] if terms else ["fillage", "pickup", "up_end", "down_end"]
    return CardClass(name, confidence, MappingProxyType(scores), MappingProxyType(feat),
                     tuple((k, feat[k]) for k in keys))


def classify_card(dh: object, construction: FillageConstruction | None = None) -> CardClass:
    """The class of a :class:`~ve_circuits.wells.downhole.DownholeCard`'s pump card."""
    return classify(dh.pump_position, dh.pump_load, buoyant_weight=dh.buoyant_weight,
                    construction=construction)
