"""Sources that jump after t = 0 in the ngspice decks, and the cross-checks at the jumps.

A PULSE with TR or TF 0 and a PWL with a repeated time are jumps in ve_circuits.  SPICE
reads a TR or TF of 0 as TSTEP, and ngspice steps over the second of two PWL points at
one time (it integrated the jump inside a step): the cross-checks of such netlists said
NO by 1e-2 and by 1e-4, deviations that did not shrink with the step.  The decks now
write each jump as a ramp of 1e-3 of ngspice's maximum step, and the samples on that
ramp (where the exact response has jumped and ngspice's has not) are left out.

The independent program is ngspice; what the deck must contain is checked by hand.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.analog.analogy import jump_note, source_jumps, source_text, spice_reading
from ve_circuits.analog.spice import at_jumps, cross_check, find_ngspice, spice_deck
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.sources import input_jumps

ROOT = Path(__file__).resolve().parents[2]
needs_ngspice = pytest.mark.skipif(
    find_ngspice() is None and os.environ.get("REQUIRE_NGSPICE") != "1",
    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a failure)")

# A mass on a spring, shaken through a second spring by a velocity that jumps 0 -> 2 m/s
# at 0.1 s and back at 0.3 s: as a PULSE with TR = TF = 0, and as a PWL.
BODY = "M1 a 1\nK1 a 0 100\nD1 a 0 1\nK2 p a 50\n"
PULSE = BODY + "V1 p 0 PULSE(0 2 0.1 0 0 0.2 1)\n"
PWL = BODY + "V1 p 0 PWL(0 0 0.1 0 0.1 2 0.3 2 0.3 0)\n"


def _element(text: str, name: str = "V1"):
    return parse_netlist(text).element(name)


def _numbers(text: str) -> list[float]:
    """The numbers of a written ``KIND(a b c ...)``."""
    return [float(x) for x in text[text.index("(") + 1:-1].split()]


def _comments(text: str) -> str:
    """A deck's comment lines as one line of words."""
    return " ".join(line[1:].strip() for line in text.splitlines() if line[:1] == "*")


# -- what the decks write ---------------------------------------------------------------


def test_a_zero_rise_and_fall_become_ramps_and_the_fall_starts_where_the_netlists_does():
    got = source_text(_element(PULSE), numeric=True, jumps_as=1e-6)
    v1, v2, td, tr, tf, pw, per = (float(x) for x in got[len("PULSE("):-1].split())
    assert (v1, v2, td, tr, tf, per) == (0.0, 2.0, 0.1, 1e-6, 1e-6, 1.0)
    assert td + tr + pw == pytest.approx(0.3, abs=1e-15)  # the fall begins at 0.3 s
    # a PULSE with its rise given keeps it; omitted ones stay omitted (TSTEP in both)
    assert source_text(_element("V1 p 0 PULSE(0 2 0.1 1m 0 0.2 1)"), numeric=True,
                       jumps_as=1e-6) == "PULSE(0 2 0.1 0.001 1e-06 0.2 1)"
    assert source_text(_element("V1 p 0 PULSE(0 2 0.1)"), numeric=True,
                       jumps_as=1e-6) == "PULSE(0 2 0.1)"


def test_a_repeated_pwl_time_is_spread_over_the_ramp():
    assert _numbers(source_text(_element(PWL), numeric=True, jumps_as=1e-6)) == \
        pytest.approx([0, 0, 0.1, 0, 0.1 + 1e-6, 2, 0.3, 2, 0.3 + 1e-6, 0], rel=1e-15)
    # three points at one time: spread evenly; a next point nearer than the ramp: half way
    three = _element("V1 p 0 PWL(0 0 1 0 1 5 1 7 1.0000002 8)")
    assert _numbers(source_text(three, numeric=True, jumps_as=1e-6)) == \
        pytest.approx([0, 0, 1, 0, 1 + 0.5e-7, 5, 1 + 1e-7, 7, 1.0000002, 8], rel=1e-15)


def test_the_analogue_itself_keeps_the_netlists_waveform_and_says_what_spice_reads():
    from ve_circuits.analog.analogy import electrical_analogue

    text = electrical_analogue(parse_netlist(PULSE), analogy="force-current").text
    assert "PULSE(0 2 0.1 0 0 0.2 1)" in text
    assert "SPICE reads a TR or TF of 0 as TSTEP" in _comments(text)
    smooth = electrical_analogue(parse_netlist(BODY + "V1 p 0 SIN(0 1 1)\n"),
                                 analogy="force-current").text
    assert "TSTEP" not in smooth


def test_the_deck_states_its_ramps():
    deck = spice_deck(parse_netlist(PWL), analogy="force-current", t_end=1.0, dt=1e-3,
                      outputs=["v(a)"])
    header = _comments(deck.text)
    assert "VV1's jumps" in header and "ramps of 1e-06 s" in header
    line = next(x for x in deck.text.splitlines() if x.startswith("VV1 p 0 PWL("))
    assert _numbers(line) == pytest.approx([0, 0, 0.1, 0, 0.1 + 1e-6, 2, 0.3, 2, 0.3 + 1e-6,
                                            0], rel=1e-15)


def test_which_sources_jump():
    assert source_jumps(_element(PULSE)) and source_jumps(_element(PWL))
    assert not source_jumps(_element("V1 p 0 PULSE(0 2 0.1 1m 1m 0.2 1)"))
    assert not source_jumps(_element("V1 p 0 PWL(0 0 0.1 2)"))
    assert input_jumps(parse_netlist(PULSE), t_end=2.5, dt=1e-3) == pytest.approx(
        (0.1, 0.3, 1.1, 1.3, 2.1, 2.3), abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 20), st.integers(-3, 3)), min_size=2, max_size=8))
def test_the_jumps_of_a_pwl_are_its_repeated_times_whose_values_differ(points):
    """Hand rule: a PWL jumps exactly at a time given twice with two values (between its
    first and last instants, inside the window)."""
    points = sorted(points, key=lambda p: p[0])
    times = [float(t) for t, _ in points]
    values = [float(v) for _, v in points]
    expected = sorted({times[i] for i in range(len(times) - 1)
                       if times[i] == times[i + 1] and values[i] != values[i + 1]
                       and 0.0 < times[i] < 21.0
                       and values[times.index(times[i])] != values[
                           len(times) - 1 - times[::-1].index(times[i])]})
    got = wf.jumps(wf.Pwl(tuple(times), tuple(values)), 0.0, 21.0).tolist()
    assert got == expected


def test_samples_on_a_ramp_are_the_ones_left_out():
    t = np.array([0.0999, 0.1 - 2e-6, 0.1, 0.1 + 1.5e-6, 0.1 + 3e-6, 0.3, 0.5])
    assert at_jumps(t, [0.1, 0.3], 1e-6).tolist() == [False, False, True, True, False, True,
                                                       False]
    assert not at_jumps(t, [], 1e-6).any()


# -- ngspice against the exact engine ---------------------------------------------------


@needs_ngspice
@pytest.mark.parametrize("text", [PULSE, PWL], ids=["pulse", "pwl"])
def test_a_jumping_source_agrees_with_ngspice_and_the_gap_falls_as_the_step_squared(text):
    """Trapezoidal ngspice: its error falls ~100x when the step falls 10x (seen: 8.8e-5
    then 1.3e-6); before, the PULSE case deviated by 1.2e-2 and the PWL one by 1.3e-4
    then 2.8e-4 (it grew with the finer step)."""
    net = parse_netlist(text)
    outputs = ["v(p)", "v(a)", "f(K2)"]
    coarse = cross_check(net, analogy="force-current", t_end=1.0, dt=1e-3, outputs=outputs)
    fine = cross_check(net, analogy="force-current", t_end=1.0, dt=1e-4, outputs=outputs)
    assert coarse.agrees, coarse.report()
    assert fine.agrees, fine.report()
    assert max(fine.relative) < max(coarse.relative) / 30
    assert max(fine.relative) < 1e-5
    assert coarse.relative[0] < 1e-12  # v(p) itself: the source, away from its ramps
    assert coarse.skipped > 0 and "at the inputs' jumps left out" in coarse.report()


@needs_ngspice
def test_the_msl_brake_onsets_velocity_source_agrees_with_ngspice():
    """netlists/msl/brake_onset.net: VN steps 0 -> 2000 m/s at 0.1 s and back at 0.101 s
    (a PWL with repeated times).  Its velocity was OUTSIDE by 100 % of its range (the
    sample at the jump) and the braked mass by 1.8e-5 (now 1.4e-6: ngspice's Gear steps);
    the friction force stays OUTSIDE, as the tanh smoothing the deck states makes it."""
    from ve_circuits.analog.behavioural import behavioural_cross_check

    net = parse_netlist((ROOT / "netlists" / "msl" / "brake_onset.net").read_text())
    agrees, report = behavioural_cross_check(net, t_end=2.0, dt=1e-3,
                                             outputs=["v(a)", "v(p)"], tolerance=1e-5)
    assert agrees, report
    assert "samples left out: 2 at the inputs' jumps" in report
    assert "VN's jumps" in report


@needs_ngspice
def test_a_hydraulic_pressure_step_agrees_with_ngspice():
    """A pressure stepping to 1 bar at 0.1 s (a PWL jump) into a resistance and a
    compliance (tau = R C = 0.1 s): the closed form p(b) = 1e5 (1 - exp(-(t - 0.1) / 0.1))
    checks the engine; the deck, through ngspice, agrees with both."""
    from ve_circuits.analog.hydraulic import hydraulic_cross_check

    net = parse_netlist(".domain hydraulic\nP1 a 0 PWL(0 0 0.1 0 0.1 1e5)\nR1 a b 1e9\n"
                        "C1 b 0 1e-10\n")
    check = hydraulic_cross_check(net, t_end=1.0, dt=1e-3, outputs=["p(b)", "q(R1)"])
    t = check.t
    closed = np.where(t >= 0.1, 1e5 * (1 - np.exp(-np.maximum(t - 0.1, 0.0) / 0.1)), 0.0)
    assert np.max(np.abs(check.reference[:, 0] - closed)) < 1e-9 * 1e5
    assert max(check.relative()) < 1e-4, check.relative()
    assert not np.any(np.isclose(t, 0.1, atol=1e-9))  # the sample at the jump: left out


@needs_ngspice
def test_the_command_line_says_within_for_the_jumping_source(tmp_path):
    path = tmp_path / "pulse.net"
    path.write_text(PULSE, encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "spice", str(path),
                           "--analogy", "force-current", "--t-end", "1", "--dt", "1e-3",
                           "--to", "v(p),v(a)", "--run", "-o", str(tmp_path / "d.cir")],
                          capture_output=True, text=True, timeout=300, check=False,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stdout + done.stderr
    assert "agreement: yes" in done.stdout + done.stderr


def test_the_hydraulic_analogue_keeps_the_jump_and_says_what_spice_reads():
    from ve_circuits.analog.hydraulic import hydraulic_analogue_text, hydraulic_deck

    net = parse_netlist(".domain hydraulic\nP1 a 0 PWL(0 0 0.1 0 0.1 1e5)\nR1 a b 1e9\n"
                        "C1 b 0 1e-10\n")
    text = hydraulic_analogue_text(net)
    assert "v_p1 a 0 PWL(0 0 0.1 0 0.1 100000)" in text.splitlines()
    assert "Source P1 jumps" in _comments(text) and "TSTEP" in _comments(text)
    deck = hydraulic_deck(net, t_end=1.0, dt=1e-3, outputs=["p(b)"])
    line = next(x for x in deck.text.splitlines() if x.startswith("v_p1 a 0 PWL("))
    assert _numbers(line) == pytest.approx([0, 0, 0.1, 0, 0.1 + 1e-6, 1e5], rel=1e-15)
    assert "P1's jumps" in _comments(deck.text)


def test_narrow_and_empty_pulses_keep_their_area():
    """A pulse narrower than the ramp gets ramps of its width (area PW (V2 - V1) kept);
    one of no width never leaves V1, as the engine reads it."""
    narrow = _numbers(source_text(_element("V1 p 0 PULSE(0 2 0.1 0 0 1e-7 1)"),
                                  numeric=True, jumps_as=1e-6))
    v1, v2, _, tr, tf, pw, _ = narrow
    assert (v2 - v1) * (tr / 2 + pw + tf / 2) == pytest.approx(2 * 1e-7, rel=1e-12)
    empty = _element("V1 p 0 PULSE(0 2 0.1 0 0 0 1)")
    assert _numbers(source_text(empty, numeric=True, jumps_as=1e-6))[:2] == [0.0, 0.0]
    assert not input_jumps(parse_netlist(BODY + "V1 p 0 PULSE(0 2 0.1 0 0 0 1)\n"),
                           t_end=1.0, dt=1e-3)


@pytest.mark.parametrize("source", [
    "V1 p 0 PULSE(0 2 0.1 0 0 0 1)",  # no width, no edges: never leaves V1
    "V1 p 0 PULSE(2 2 0.1 0 0 0.2 1)",  # one level: nothing to jump between
    "V1 p 0 PWL(0 0 0.1 2 0.1 5 0.1 2 0.3 0)",  # back to 2 at the same instant
])
def test_a_source_that_does_not_jump_gets_no_note_of_ramps(source):
    """The deck's note names the sources whose jumps it writes as ramps: only those the
    engine reads as jumps (waveforms.jumps finds none in these, by its hand rule)."""
    net = parse_netlist(BODY + source + "\n")
    assert not source_jumps(net.element("V1"))
    assert not input_jumps(net, t_end=1.0, dt=1e-3)
    assert jump_note(net, 1e-6) is None and spice_reading(net) == []


@needs_ngspice
def test_a_picosecond_pulse_train_is_refused_before_ngspice_runs(tmp_path):
    """PER = 1e-12 s over 1 s: 4e12 breakpoints.  Refused at once, the grid counted before
    ngspice runs: with the ramps written into it, the deck keeps ngspice busy for its whole
    600 s budget (the run before this order was mended did not finish in 120 s)."""
    path = tmp_path / "train.net"
    path.write_text(BODY + "V1 p 0 PULSE(0 1 0.1 0 0 0.2 1e-12)\n", encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "spice", str(path),
                           "--analogy", "force-current", "--t-end", "1", "--dt", "1e-3",
                           "--run", "-o", str(tmp_path / "d.cir")],
                          capture_output=True, text=True, timeout=60, check=False,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 2, done.stdout + done.stderr
    assert "4e+12 input breakpoints" in done.stderr and "Traceback" not in done.stderr
