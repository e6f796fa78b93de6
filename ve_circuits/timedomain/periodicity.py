"""When a period run again and again does not settle: what the changes say.

The engines that reach a periodic steady state by running the period from where it ended
(the event engine, the valve engines) stop after a number of periods.  A network that
has a periodic state but is lightly damped gets there slowly (its change falls by a
factor close to 1 a period), one that has none does not get there at all (a drift: the
change does not fall).  :func:`no_steady_state` tells the two apart from the changes
the run saw, and says how many periods the first would need.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ve_circuits.errors import AnalysisError

__all__ = ["MAX_PERIODS_LIMIT", "check_max_periods", "no_steady_state", "period_change",
           "state_scale"]

#: The most periods a caller may ask for (``--max-periods``): each is a run of the period,
#: and the event budget counts every period's events besides.
MAX_PERIODS_LIMIT = 100_000

#: How many of the last changes the factor a period is fitted over (a lightly damped
#: mode's change is modulated by where its phase falls at each period's end: over a few
#: periods the ratio of two changes swings 0.6-1.6 about the decay; a fit of the log over
#: tens of periods finds the decay itself).
_WINDOW = 50


def state_scale(X: np.ndarray) -> np.ndarray:
    """Each state's range over a period, ``X`` its samples (a row a time): ``ptp``, at
    least 1e-12 of the state's largest size (a state that stays put is measured against
    itself), plus 1e-300 (one that stays at zero).

    >>> state_scale(np.array([[0.0, 5.0, 0.0], [2.0, 5.0, 0.0]])).tolist()
    [2.0, 5e-12, 1e-300]
    """
    return np.maximum(np.ptp(X, axis=0), 1e-12 * np.abs(X).max(axis=0)) + 1e-300


def period_change(X: np.ndarray) -> float:
    """How far a period's end is from its start, ``X`` its samples: the largest change of
    a state as a fraction of its range (:func:`state_scale`); 0 for no states.  What every
    engine that runs the period again compares with its ``tol``.

    >>> period_change(np.array([[0.0, 1.0], [4.0, 1.0], [1.0, 1.0]]))
    0.25
    """
    return float(np.max(np.abs(X[-1] - X[0]) / state_scale(X), initial=0.0))


def no_steady_state(changes: Sequence[float], tol: float, *, what: str = "",
                    advice: str = "max_periods= in Python") -> AnalysisError:
    """The refusal after ``len(changes)`` periods whose state changed by ``changes``
    (each a fraction of the state's range over its period) without falling below ``tol``.

    The factor a period is fitted to the log of the last changes (at most 51).  Below
    0.999 the network is settling, only slowly: the message says how many more periods
    would reach ``tol`` at that rate.  Otherwise it says the change did not fall (a drift,
    or a cycle of another period).  ``what``: words after the count (``" of 1 s"``);
    ``advice``: how the caller gives more periods (the command line's flag, a keyword).

    >>> msg = str(no_steady_state([0.1 * 0.95 ** k for k in range(200)], 1e-8))
    >>> msg[msg.index("the change"):msg.index(" (a lightly")]
    'the change falls by 0.95 a period, so about 116 more periods would reach 1e-08'
    >>> msg = str(no_steady_state([0.5] * 200, 1e-8))
    >>> msg[msg.index("(last"):msg.index(" (a drift")]
    "(last change 0.5 of the state's range): the change did not fall over the last 50 periods"
    """
    count, last = len(changes), float(changes[-1]) if changes else math.inf
    head = (f"no periodic steady state after {count} periods{what} (last change {last:.3g} "
            "of the state's range)")
    window = [float(c) for c in changes[-(_WINDOW + 1):]]
    factor = math.nan
    if len(window) >= 3 and all(math.isfinite(c) and c > 0 for c in window):
        slope = np.polyfit(np.arange(len(window)), np.log(window), 1)[0]
        factor = math.exp(float(slope))
    if math.isfinite(factor) and factor < 0.999 and last > tol:
        more = math.ceil(math.log(tol / last) / math.log(factor))
        return AnalysisError(
            f"{head}: the change falls by {factor:.3g} a period, so about {more} more periods "
            f"would reach {tol:g} (a lightly damped network: give it more, {advice})")
    return AnalysisError(
        f"{head}: the change did not fall over the last {max(len(window) - 1, 0)} periods (a "
        "drift, or a cycle of another period: the network does not settle into one cycle of "
        "this period)")


def check_max_periods(max_periods: object) -> int:
    """``max_periods`` as a count of periods, refused outside 1 .. :data:`MAX_PERIODS_LIMIT`
    (bounded before any period is run).

    >>> check_max_periods(500)
    500
    >>> try:
    ...     check_max_periods(0)
    ... except AnalysisError as err:
    ...     print(str(err)[-31:])
    periods from 1 to 100000, got 0
    """
    if isinstance(max_periods, bool) or not isinstance(max_periods, int) or not (
            1 <= max_periods <= MAX_PERIODS_LIMIT):
        raise AnalysisError(f"max_periods must be a whole number of periods from 1 to "
                            f"{MAX_PERIODS_LIMIT}, got {max_periods!r}")
    return max_periods
