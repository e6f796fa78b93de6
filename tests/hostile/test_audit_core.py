"""The hostile-input audit of the core commands (round 9): each family refused with exit 2,
the option named with what it expects, no traceback, no "internal error", no NaN printed."""

from __future__ import annotations

import pytest

from ve_circuits import budget
from ve_circuits.errors import ResourceError

K = "netlists/kelvin.net"
DMA = "netlists/materials/dma_sls.csv"


def test_time_limit_bounds_both_ends_for_several_commands(cli_batch, h):
    cases = []
    for value in ("1e300", "1e-300", "0.0001", "2e6"):
        cases += [["simulate", h.ROOT / K, f"--time-limit={value}"],
                  ["tf", h.ROOT / K, "--from", "F1", "--to", "x(mid)", f"--time-limit={value}"],
                  ["draw", h.ROOT / K, "-o", "k.png", f"--time-limit={value}"]]
    for done in cli_batch(cases):
        h.refused(done, "--time-limit", "expected seconds from 0.001 to 1e6")


def test_time_budget_refuses_a_value_the_platform_cannot_hold():
    for seconds in (1e300, 1e-300, float("nan")):
        with pytest.raises(ResourceError, match="outside 0.001 s to 1e"):
            with budget.time_budget(seconds, what="x", advice="y"):
                pass
    assert budget.remaining_time() is None  # nothing left armed


def test_an_alarm_firing_at_once_is_a_resource_error_never_an_escape():
    import time

    for _ in range(20):  # the shortest budget, spent by the body: always ResourceError
        with pytest.raises(ResourceError, match="within 0.001 s"):
            with budget.time_budget(1e-3, what="x", advice="y"):
                time.sleep(0.05)
    with budget.time_budget(1e-3, what="x", advice="y"):
        pass  # a body that ends first: no alarm after it
    time.sleep(0.01)
    assert budget.remaining_time() is None


def test_a_negative_seed_is_a_usage_error(cli_batch, h):
    for done in cli_batch([["fit-material", h.ROOT / DMA, "--model", "zener", "--seed=-1"],
                           ["fit", h.ROOT / K, "--card",
                            h.ROOT / "netlists/data/cards/kelvin_known.csv", "--seed=-1"]]):
        h.refused(done, "--seed", "expected a whole number >= 0")
