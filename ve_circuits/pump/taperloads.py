"""The rod loads at each taper's top of a predicted card, and their rod loading.

The predicted card's rods are a ladder of cells (:func:`~ve_circuits.pump.predict.rod_ladder`):
the tension in spring ``i`` (between node ``i`` and node ``i + 1``, node 0 the polished
rod) is ``k_i (u_i - u_(i+1))`` with the node positions ``u`` up positive (the polished
rod's the input).  A taper's top is a node that holds the lower half cell of the taper
above and the upper half cell of its own: its load is the tension in the spring above
it less that lower half cell's weight in the fluid (its inertia, a half cell's, is left
in: the load is a cell's length from the exact top at most).  So over a periodic stroke
the mean load at a taper's top is the mean polished-rod load less the buoyant weight of
the rods above, as the statics say.  The top taper's load is the polished rod's.

The rod loading (:func:`~ve_circuits.wells.rodloading.rod_loading`) takes these loads
instead of Gibbs' solution, and each taper's bottom is the next taper's top (the last's,
the pump load): a fiberglass taper in compression there is a negative verdict.

Examples
--------
One taper: its top's load is the polished rod's:

>>> from ve_circuits.pump.predict import example_well, predict_card
>>> card = predict_card(example_well(), steps=200)
>>> loads = predicted_taper_loads(card)
>>> loads.shape, bool(np.array_equal(loads[0], card.surface_load[:-1]))
((1, 200), True)
"""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.units import G

__all__ = ["predicted_rod_loading", "predicted_taper_loads"]


def predicted_taper_loads(card: object, *, inclination: np.ndarray | None = None
                          ) -> np.ndarray:
    """The load at each taper's top over the card's open period [N], ``(tapers, steps)``.

    ``inclination``: each node's [rad] in a deviated well (the polished rod's first,
    :attr:`~ve_circuits.pump.deviated.DeviatedCard.inclination`): the half cell's weight
    taken off is then its weight along the hole (its drag, as its inertia, left in).

    Raises
    ------
    AnalysisError
        The card's response does not hold the rods' states on its grid (the node
        positions first, as every engine of :func:`~ve_circuits.pump.predict.predict_card`
        and :func:`~ve_circuits.pump.deviated.predict_deviated` keeps them).
    """
    from ve_circuits.pump.predict import rod_ladder

    rods = card.well.rods
    ladder = rod_ladder(rods, damping=0.0)
    n = ladder.masses.size
    x = np.asarray(card.response.x, dtype=float)
    if x.ndim != 2 or x.shape[1] < n or x.shape[0] != np.size(card.surface_load):
        raise AnalysisError(f"this predicted card's response holds {x.shape} states, not "
                            f"the {n} rod nodes' on its {np.size(card.surface_load)} samples: "
                            "no loads below the polished rod")
    u = x[:-1, :n]  # node 1..n positions, the open period
    rho_f = card.well.fluid_density
    out = [np.asarray(card.surface_load, dtype=float)[:-1]]
    seg = rods.segments
    for j in range(1, len(rods.string.sections)):
        b = j * seg  # the taper's top node
        above = ladder.springs[b - 1] * (u[:, b - 2] - u[:, b - 1]) if b >= 2 else \
            ladder.springs[0] * (np.asarray(card.surface_position)[:-1] - u[:, 0])
        # the upper taper's half cell on that node, buoyed by its own material (the node
        # holds the lower taper's half cell too, of another material in a combination)
        upper = rods.string.sections[j - 1]
        half = upper.density * upper.area * upper.length / seg / 2
        along = 1.0 if inclination is None else float(np.cos(inclination[b]))
        out.append(above - G * half * (1 - rho_f / upper.bar_density) * along)
    return np.array(out)


def predicted_rod_loading(card: object, *, grades: Sequence[str] | str | None = None,
                          service_factor: float | None = None,
                          inclination: np.ndarray | None = None):
    """:func:`~ve_circuits.wells.rodloading.rod_loading` of a predicted card: its taper
    tops' loads (:func:`predicted_taper_loads`, ``inclination`` as there), each bottom the
    next top or the pump's load; grades and service factor as there (defaults said in its
    assumptions).

    >>> from ve_circuits.pump.predict import example_well, predict_card
    >>> loading = predicted_rod_loading(predict_card(example_well(), steps=200))
    >>> loading.tapers[0].grade, round(loading.worst.loading, 2), loading.problems()
    ('D', 0.43, ())
    """
    from ve_circuits.wells.rodloading import rod_loading

    view = SimpleNamespace(surface_load=np.asarray(card.surface_load, dtype=float),
                           pump_load=np.asarray(card.pump_load, dtype=float),
                           taper_loads=predicted_taper_loads(card, inclination=inclination))
    return rod_loading(view, card.well.rods.string, grades=grades,
                       service_factor=service_factor)
