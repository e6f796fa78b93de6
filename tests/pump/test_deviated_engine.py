"""The deviated-well drag engine against itself on a finer grid, and its caches' bound.

A rod string with a Coulomb drag at every node (timedomain/friction.py, the large-system
loop: held/ramp/modal-core modes, every guard bounded over each grid step) is run to its
periodic steady state on a coarse grid and on one 8 times finer, the polished rod's
motion the same piecewise-linear input on both (the coarse samples of the harmonic
motion, joined by straight lines): a stick/slip dip hidden inside a coarse step shows on
the fine grid, so the two must have the same events at the same instants and the same
card.  The caches of built modes are bounded in bytes; a bound small enough to drop
entries all the time must change the time only, never a number.
"""

from __future__ import annotations

import numpy as np
import pytest

import ve_circuits.pump.deviated as deviated
import ve_circuits.timedomain.friction as friction
from ve_circuits.pump.deviated import predict_deviated
from ve_circuits.pump.predict import bar_rods, example_well, polished_rod_position
from ve_circuits.units import FT, IN
from ve_circuits.wells.survey import Survey

SEG, STEPS, FINE = 8, 120, 8


def _case():
    well = example_well(rods=bar_rods(length=4000 * FT, diameter=0.875 * IN, segments=SEG))
    md = np.arange(0.0, 5001.0, 100.0) * FT  # vertical to 1000 ft, 3 deg/100 ft to 30 deg
    inc = np.radians(np.clip((md / FT - 1000.0) * 0.03, 0.0, 30.0))
    return well, Survey(md, inc, np.full(md.size, np.pi / 4))


def _run(well, survey, steps, monkeypatch):
    """The card and every event of its last stroke (stick/slip and valves)."""
    seen = []
    periodic = friction.periodic_events

    def keep(*args, **kwargs):
        r, periods = periodic(*args, **kwargs)
        seen.append([(e.time, e.name, e.after) for e in r.events])
        return r, periods

    monkeypatch.setattr(friction, "periodic_events", keep)
    d = predict_deviated(well, survey, friction=0.2, steps=steps)
    monkeypatch.setattr(friction, "periodic_events", periodic)
    return d, seen[0]


@pytest.mark.slow
def test_a_coarse_grid_has_the_events_and_card_of_a_grid_8_times_finer(monkeypatch):
    well, survey = _case()
    coarse_t = np.linspace(0.0, well.period, STEPS + 1)
    coarse_x = polished_rod_position(well, coarse_t)
    coarse_x[-1] = coarse_x[0]
    monkeypatch.setattr(deviated, "polished_rod_position",
                        lambda w, t: np.interp(t, coarse_t, coarse_x))
    coarse, a = _run(well, survey, STEPS, monkeypatch)
    fine, b = _run(well, survey, STEPS * FINE, monkeypatch)
    assert sum(e[1].startswith("drag") for e in a) > 20  # stick/slip at the nodes
    assert [e[1:] for e in a] == [e[1:] for e in b]
    gap = np.abs(np.array([e[0] for e in a]) - [e[0] for e in b])
    valve = np.array(["valve" in e[1] for e in a])
    assert np.max(gap[~valve]) < 1e-9  # every stick and slip of every node
    # a valve closes where the pressure across it turns with the plunger's reversal (a
    # tangential crossing: its instant is conditioned as the square root of rounding)
    assert np.max(gap[valve], initial=0.0) < 1e-5
    for name in ("surface_load", "pump_load", "pump_position"):
        x, y = getattr(coarse.card, name), getattr(fine.card, name)[::FINE]
        assert np.max(np.abs(x - y)) < 1e-7 * np.ptp(x), name
    assert coarse.drag_energy == pytest.approx(fine.drag_energy, rel=1e-9)


def test_a_cache_bound_that_drops_modes_all_the_time_changes_no_number(monkeypatch):
    well, survey = _case()
    free, a = _run(well, survey, STEPS, monkeypatch)
    assert all(dropped == rebuilt == 0 for _, dropped, _, rebuilt in free.cache.values())
    # ~8 of its ~30 modes (~2 kB each: their guard rows gathered from the library's when
    # asked), 2 of its forms
    monkeypatch.setattr(friction, "MODE_CACHE_BYTES", 2**14)
    monkeypatch.setattr(friction, "MODULI_CACHE_BYTES", 2**12)
    tight, b = _run(well, survey, STEPS, monkeypatch)
    assert all(dropped > 0 for _, dropped, _, _ in tight.cache.values())
    assert all(used <= limit for (_, _, used, _), limit in
               zip(tight.cache.values(), (2**14, 2**14, 2**12), strict=True))
    assert tight.card.periods == free.card.periods
    assert a == b
    for name in ("surface_load", "pump_load", "pump_position"):
        np.testing.assert_array_equal(getattr(tight.card, name), getattr(free.card, name))
    assert tight.drag_energy == free.drag_energy


def test_each_stroke_is_reported_with_its_change_and_events():
    """``on_stroke`` sees every stroke once, in order: the last one's change is under the
    tolerance (the run stopped there), every earlier one's is not, and the last one's
    events are the card's."""
    well, survey = _case()
    seen = []
    d = predict_deviated(well, survey, friction=0.2, steps=STEPS,
                         on_stroke=lambda k, change, events: seen.append((k, change, events)))
    assert [k for k, _, _ in seen] == list(range(1, d.card.periods + 1))
    assert seen[-1][1] < 1e-7 and all(change >= 1e-7 for _, change, _ in seen[:-1])
    assert seen[-1][2] == d.events > 0
