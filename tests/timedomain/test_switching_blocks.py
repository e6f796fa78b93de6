"""The switching engine runs the steps between switches as blocks (issue 19: ~80 us of
Python a step made a 1e7-point valve run take > 120 s).  The blocks must give the very
numbers of the step-by-step path, switches included, and a run the time budget cannot
finish is priced from its first steps and refused early."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits import budget
from ve_circuits.errors import ResourceError
from ve_circuits.timedomain import switching
from ve_circuits.timedomain.switching import SwitchedMode, simulate_switched, tabulate

M, K, G = 1.0, 1e4, 9.81


def _ball():
    # a mass falling from 1 m onto a stiff one-sided spring, which it leaves again
    def build(on):
        kk = K if on[0] else 0.0
        A = np.array([[0.0, 1.0], [-kk / M, 0.0]])
        B = np.array([[0.0], [-G]])
        return SwitchedMode(A, B, np.eye(2), np.zeros((2, 1)), np.array([[-1.0, 0.0]]),
                            np.zeros((1, 1)))

    return tabulate(("contact",), build)


@pytest.mark.parametrize("t", [np.linspace(0.0, 3.0, 30_001),  # uniform to 1e-12
                               np.cumsum(np.r_[0.0, np.full(20_000, 1e-4)])])  # rounded steps
def test_blocks_give_the_step_by_step_numbers(t, monkeypatch):
    u = np.ones((t.size, 1))
    x0 = np.array([1.0, 0.0])
    blocks = simulate_switched(_ball(), t, u, x0=x0)
    monkeypatch.setattr(switching, "_quiet_steps", lambda *args: 0)  # every step by _step
    steps = simulate_switched(_ball(), t, u, x0=x0)
    assert np.array_equal(blocks.x, steps.x) and np.array_equal(blocks.on, steps.on)
    assert [e.time for e in blocks.events] == [e.time for e in steps.events]
    # and the physics: the first impact at sqrt(2 h / g), by hand
    assert abs(blocks.events[0].time - math.sqrt(2 / G)) < 1e-8


def test_a_run_the_budget_cannot_finish_is_refused_from_its_first_steps(monkeypatch):
    import time

    t = np.linspace(0.0, 3.0, 60_001)
    monkeypatch.setattr(switching, "_PRICE_AFTER", 2_000)
    with budget.time_budget(30.0, what="x", advice="y"):
        # a step priced at 1 ms: 60,000 of them are a minute, past the 30 s budget
        readings = iter([100.0, 102.0])  # the first 2,000 steps took 2 s (a fake clock)
        monkeypatch.setattr(time, "perf_counter", lambda: next(readings))
        clock = switching._Clock(t.size - 1)
        with pytest.raises(ResourceError, match=r"60,000 steps at 1e\+03 us a step.*would "
                           r"take about 58 s, more than the .* s left of the time budget"):
            clock.tick(2_000)
