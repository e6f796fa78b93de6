"""The hostile-input audit of the core commands (round 9): each family refused with exit 2,
the option named with what it expects, no traceback, no "internal error", no NaN printed."""

from __future__ import annotations

import pytest

from ve_circuits import budget
from ve_circuits.errors import NumericalError, ResourceError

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
        with pytest.raises(ResourceError, match=r"outside 0\.001 s to 1e\+06 s"), \
                budget.time_budget(seconds, what="x", advice="y"):
            pass
    assert budget.remaining_time() is None  # nothing left armed


def test_an_alarm_firing_at_once_is_a_resource_error_never_an_escape():
    import time

    for _ in range(20):  # the shortest budget, spent by the body: always ResourceError
        with pytest.raises(ResourceError, match=r"within 0\.001 s"), \
                budget.time_budget(1e-3, what="x", advice="y"):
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


SPAN = "more than the 1e+100 floating point can simulate reliably"
CARD = "netlists/data/cards/kelvin_known.csv"


def test_a_parameter_span_is_refused_by_every_numeric_report(cli_batch, h):
    # Kelvin: a 1e300 N/m spring beside a 1 kg mass and a 4 N/m spring: A holds k/m = 1e300
    # and 1, a span no balancing of states removes (before: nan rows, 300-digit numbers)
    net = h.ROOT / K
    cases = []
    for k in ("1e300", "1e-300"):
        cases += [["bode", net, "--from", "F1", "--to", "x(mid)", f"--param=k={k}"],
                  ["ss", net, "--numeric", f"--param=k={k}"],
                  ["material", net, "--port", "top,0", "--numeric", f"--param=k={k}"],
                  ["compare", net, h.ROOT / "netlists/paper/kelvin_hand.toml", f"--param=k={k}"],
                  ["analog", net, "--analogy", "force-current", f"--param=k={k}"],
                  ["spice", net, "--analogy", "force-current", "--t-end", "1", "--dt", "0.01",
                   f"--param=k={k}"]]
    for done in cli_batch(cases):
        h.refused(done, "--param k=1e", SPAN)
        assert done.out == "", done.out[-500:]  # nothing printed as a result


def test_a_balanced_extreme_model_still_reports():
    # a 1e300 kg mass on a 1e-300 N/m spring: balanced, A is [[0, 1], [-1, 0]] times
    # 1e-300 (poles +-1e-300 j), floating point holds it: not refused
    from ve_circuits.analysis.laplace import check_scales
    from ve_circuits.netlist.parser import parse_netlist

    check_scales(parse_netlist("M1 a 1e300\nK1 a 0 1e-300\nF1 a 0 1\n"))
    # two sources 1e120 apart: each input is scaled on its own, as numeric_factors does
    check_scales(parse_netlist("M1 a 1\nK1 a b 1\nM2 b 1\nD1 b 0 1\nF1 a 0 1e-60\n"
                               "F2 b 0 1e60\n"))
    with pytest.raises(NumericalError, match="span"):  # the paper's Kelvin, k = 1e300
        check_scales(parse_netlist("M1 a 1\nK1 a b 1e300\nK0 b 0 4\nD0 b 0 0.2\nF1 a 0 1\n"))


def test_fit_refuses_spans_and_absurd_static_loads(cli_batch, h):
    base = ["fit", h.ROOT / K, "--card", h.ROOT / CARD, "--fit", "k0,c0", "--scale",
            "--starts", "1"]
    span, static = cli_batch([[*base, "--param=k=1e300"], [*base, "--static-load=1e300"]])
    h.refused(span, "--param k=1e300", SPAN)
    h.refused(static, "--static-load", "expected at most 1000 times the card's largest load")
    for done in cli_batch([[*base, "--param=k=1e-300"], [*base, "--start=k0=1e-300"]]):
        h.refused(done, "=1e-300", SPAN)
        assert "--param" in done.err or "--start" in done.err


def test_fit_material_refuses_bad_param_values(cli_batch, h):
    base = ["fit-material", h.ROOT / DMA, "--model", "zener"]
    bad_form, inf, unknown = cli_batch([[*base, "--param=nan"], [*base, "--param=E1=inf"],
                                        [*base, "--param=zz=3"]])
    h.refused(bad_form, "--param", "expected NAME=VALUE")
    h.refused(inf, "E1", "values must be finite numbers")
    h.refused(unknown, "--param", "no parameter 'zz'", "E0, E1, eta1")


def test_include_root_compare_and_confidence_are_checked_as_options(cli_batch, h):
    net = h.ROOT / K
    card = ["--card", h.ROOT / CARD]
    missing = h.ROOT / "no-such-folder"
    runs = cli_batch([["check", net, "--include-root", missing],
                      ["ss", net, "--include-root", missing],
                      ["fit-material", h.ROOT / DMA, "--model", "zener", "--include-root", net],
                      ["fit", net, *card, "--compare="],
                      ["fit", net, *card, "--confidence=1e-300"],
                      ["fit", net, *card, "--confidence=0.99999"]])
    for done in runs[:2]:
        h.refused(done, "--include-root", "expected a folder", "does not exist")
    h.refused(runs[2], "--include-root", "expected a folder", "is not a folder")
    h.refused(runs[3], "--compare", "expected a netlist file, got empty text")
    for done in runs[4:]:
        h.refused(done, "--confidence", "expected a number from 0.5 to 0.9999")
