"""Long commands stop on their budget (issue 19): ``--time-limit`` holds for simulate with
valves, ``ss --steps``, draw, predict, fit and fit-rods (default 60 s, under the 120 s the
issue allows), and sizes are counted before the work."""

from __future__ import annotations

import argparse

import pytest

VALVES = "netlists/valves/rectifier.net"


def _chain(n: int, *, symbolic: bool) -> str:
    m, k = ("m{i}", "k{i}") if symbolic else ("1", "1")
    lines = []
    for i in range(n):
        lines += [f"M{i} n{i} {m.format(i=i)}", f"K{i} n{i} n{i + 1} {k.format(i=i)}"]
    return "\n".join([*lines, f"K{n} n{n} 0 1", "F1 n0 0 1"]) + "\n"


@pytest.mark.slow
def test_a_valve_simulation_stops_at_its_time_limit(cli, h):
    # 1e7 steps of a switching network: far more than 2 s.  Priced from its first 20,000
    # steps (it would take about ...) or, if the start-up ate the 2 s, stopped at the limit.
    done = cli("simulate", h.ROOT / VALVES, "--t-end", "10", "--dt", "1e-6", "--to", "q(V1)",
               "--time-limit", "2")
    h.refused(done, "--time-limit")
    assert "within 2 s" in done.err or "would take about" in done.err, done.err
    assert done.out == ""


@pytest.mark.slow
def test_a_long_valve_run_is_priced_before_it_is_spent(cli, put, h):
    # a valve switching twice every 50 steps (a 20 kHz pressure on a leaky chamber) over 1e6
    # steps: milliseconds a switch, tens of seconds in all.  Priced from its first 20,000
    # steps and refused at once, naming the estimate and the options, not stopped at the
    # deadline.  (A 30 s limit was within 10 % of the estimate on a quick machine, 31-34 s
    # against 28.8 s left, and one run in three finished: 10 s leaves a 3x margin.)
    net = put("chatter.net", ".domain hydraulic\nP1 a 0 SIN(0 1e5 2e4)\nV1 a b Ron=1e8\n"
              "R1 b 0 1e9\nC1 b 1e-13\n")
    done = cli("simulate", net.name, "--t-end", "1", "--dt", "1e-6", "--to", "q(V1)",
               "--time-limit", "10")
    h.refused(done, "1,000,000 steps", "would take about", "--dt", "--time-limit")
    assert done.seconds < 10


@pytest.mark.slow
def test_ss_steps_stops_at_its_time_limit(cli, put, h):
    net = put("chain40.net", _chain(40, symbolic=True))
    h.refused(cli("ss", net.name, "--steps", "--time-limit", "1"), "within 1 s", "--numeric")


def test_draw_counts_its_symbols_first(cli, put, h):
    net = put("chain3000.net", _chain(3000, symbolic=False))
    done = cli("draw", net.name, "-o", "big.png")
    h.refused(done, "6,002", "budget")


@pytest.mark.parametrize("command", ["simulate", "draw", "predict", "fit", "fit-rods",
                                     "downhole", "analyze", "master-curve"])
def test_every_long_command_has_a_time_limit_under_two_minutes(command):
    from ve_circuits.budget import LONG_BUDGET
    from ve_circuits.cli.app import main

    assert LONG_BUDGET < 120
    # the option is there, with the budget as its default (argparse's own help output)
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        main([command, "--help"])
    assert "--time-limit" in out.getvalue()


def test_the_time_limit_is_the_budget_by_default():
    from ve_circuits.budget import LONG_BUDGET
    from ve_circuits.cli.common import add_time_limit

    parser = argparse.ArgumentParser()
    add_time_limit(parser, lambda args: 0, what="x", advice="y")
    assert parser.parse_args([]).time_limit == LONG_BUDGET


@pytest.mark.slow
def test_periodic_on_an_undamped_oscillator_advises_damping(cli, put, h):
    net = put("osc.net", "M1 a 1\nK1 a 0 1\nF1 a 0 SIN(0 1 1)\n")
    done = cli("simulate", net.name, "--periodic", "--t-end", "1")
    h.refused(done, "undamped", "dashpot")
    assert "rigid-body" not in done.err



def test_analyze_and_master_curve_stop_at_their_time_limit(cli, put, h):
    # (1e-3 s: the least --time-limit accepts, budget.TIME_LIMIT_RANGE)
    # both were unbounded in time (a folder of up to 100,000 cards; many sweeps): a limit
    # far below one card's analysis must stop the command with exit 2 and name the option
    card = h.ROOT / "netlists" / "data" / "cards" / "rodstring_20seg.csv"
    well = h.ROOT / "netlists" / "data" / "wells" / "rodstring_20seg.toml"
    h.refused(cli("analyze", card, "--well", well, "--time-limit", "1e-3"), "did not finish",
              "--time-limit")
    sweeps = "\n".join(["temperature [C],time [s],modulus [Pa]"] + [
        f"{T},{10.0 ** k:.6g},{1e9 / (1 + 10.0 ** k * 10 ** (-(T - 20) / 10)):.6g}"
        for T in (0, 20, 40, 60) for k in range(-2, 3)])
    sweep = put("sweeps.csv", sweeps + "\n")
    shift = ("--shift", "poly", "--degree", "1")  # log10 a_T is linear in T here
    assert cli("master-curve", sweep.name, "--tref", "20", *shift).status == 0  # a good file
    h.refused(cli("master-curve", sweep.name, "--tref", "20", *shift, "--time-limit", "1e-3"),
              "did not finish", "--time-limit")
