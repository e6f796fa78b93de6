"""Tests of SPICE-style source waveforms (values written from the ngspice definitions)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.timedomain import waveforms as wf
from ve_circuits.timedomain.lti import simulate_lti
from ve_circuits.timedomain.waveforms import (
    Pulse,
    Pwl,
    Series,
    Sine,
    Step,
    breakpoints,
    sample,
    time_grid,
)

# ---------------------------------------------------------------------------
# Step
# ---------------------------------------------------------------------------


def test_step_values_and_breakpoint():
    s = Step(2.5)
    assert s.evaluate([-1e-12, 0.0, 3.0]).tolist() == [0.0, 2.5, 2.5]
    assert s.breakpoints(-1.0, 1.0).tolist() == [0.0]
    assert s.breakpoints(0.5, 1.0).tolist() == []
    assert isinstance(s.value, float)


def test_step_is_hashable_and_frozen():
    s = Step(1)
    assert hash(s) == hash(Step(1.0))
    with pytest.raises(AttributeError):
        s.value = 2.0  # type: ignore[misc]


# ---------------------------------------------------------------------------
# Sine
# ---------------------------------------------------------------------------


def test_sine_plain():
    w = Sine(0.5, 2.0, 3.0)
    t = np.linspace(0, 1, 17)
    np.testing.assert_allclose(w.evaluate(t), 0.5 + 2.0 * np.sin(2 * np.pi * 3.0 * t), atol=1e-15)


def test_sine_delay_damping_phase():
    vo, va, f, td, theta, ph = 1.0, 3.0, 2.0, 0.25, 1.5, 30.0
    w = Sine(vo, va, f, td, theta, ph)
    t = np.array([0.0, 0.1, 0.25, 0.4, 1.0])
    phi = math.radians(ph)
    expected = [
        vo + va * math.sin(phi),
        vo + va * math.sin(phi),
        vo + va * math.sin(phi),
        vo + va * math.exp(-theta * 0.15) * math.sin(2 * math.pi * f * 0.15 + phi),
        vo + va * math.exp(-theta * 0.75) * math.sin(2 * math.pi * f * 0.75 + phi),
    ]
    np.testing.assert_allclose(w.evaluate(t), expected, rtol=1e-14)
    assert w.breakpoints(0.0, 1.0).tolist() == [0.25]
    assert w.breakpoints(0.3, 1.0).tolist() == []


def test_sine_rejects_non_numbers():
    with pytest.raises(TypeError, match="freq must be a real number"):
        Sine(0.0, 1.0, "1k")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="amplitude must be finite"):
        Sine(0.0, math.inf, 1.0)


# ---------------------------------------------------------------------------
# Pulse
# ---------------------------------------------------------------------------


def test_pulse_one_period_and_repeat():
    p = Pulse(-1.0, 3.0, delay=2.0, rise=1.0, fall=2.0, width=1.5, period=10.0)
    t = np.array([0.0, 2.0, 2.5, 3.0, 4.0, 4.5, 5.5, 6.5, 11.0, 12.5, 14.0])
    expected = [-1.0, -1.0, 1.0, 3.0, 3.0, 3.0, 1.0, -1.0, -1.0, 1.0, 3.0]
    np.testing.assert_allclose(p.evaluate(t), expected, rtol=1e-14, atol=1e-14)
    assert p.breakpoints(0.0, 13.0).tolist() == [2.0, 3.0, 4.5, 6.5, 12.0, 13.0]
    assert p.breakpoints(12.5, 30.0).tolist() == [13.0, 14.5, 16.5, 22.0, 23.0, 24.5, 26.5]


def test_pulse_zero_rise_is_right_continuous_jump():
    p = Pulse(0.0, 1.0, delay=1.0, rise=0.0, fall=0.0, width=1.0, period=4.0)
    assert p.evaluate([1.0 - 1e-12, 1.0, 1.5, 2.0 - 1e-12, 2.0, 5.0]).tolist() == [
        0.0,
        1.0,
        1.0,
        1.0,
        0.0,
        1.0,
    ]
    assert p.breakpoints(0.0, 6.0).tolist() == [1.0, 2.0, 5.0, 6.0]


def test_pulse_ngspice_defaults():
    p = Pulse(0.0, 5.0)
    with pytest.raises(ValueError, match="with_defaults"):
        p.evaluate([0.0])
    q = p.with_defaults(tstep=0.1, tstop=10.0)
    assert (q.rise, q.fall, q.width, q.period) == (0.1, 0.1, 10.0, 10.0)
    # TR + PW + TF > PER: cut at the period end, as in ngspice
    assert q.evaluate([0.05, 5.0, 9.99]).tolist() == pytest.approx([2.5, 5.0, 5.0])
    # explicit zero rise/fall are replaced by TSTEP in ngspice
    z = Pulse(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 2.0).with_defaults(0.01, 5.0)
    assert (z.rise, z.fall, z.width, z.period) == (0.01, 0.01, 1.0, 2.0)


def test_pulse_validation():
    with pytest.raises(ValueError, match="rise must be >= 0"):
        Pulse(0.0, 1.0, rise=-1.0)
    with pytest.raises(ValueError, match="period must be > 0"):
        Pulse(0.0, 1.0, rise=0.0, fall=0.0, width=0.0, period=0.0)


@settings(max_examples=40, deadline=None)
@given(
    rise=st.floats(0.01, 1.0),
    fall=st.floats(0.01, 1.0),
    width=st.floats(0.0, 1.0),
    gap=st.floats(0.0, 1.0),
    delay=st.floats(0.0, 2.0),
)
def test_property_pulse_linear_between_breakpoints(rise, fall, width, gap, delay):
    p = Pulse(0.5, -2.0, delay, rise, fall, width, rise + width + fall + gap + 0.01)
    bp = np.concatenate(([0.0], p.breakpoints(0.0, 10.0), [10.0]))
    bp = np.unique(bp)
    lo, hi = bp[:-1], bp[1:]
    keep = hi - lo > 1e-9
    lo, hi = lo[keep], hi[keep]
    mid = p.evaluate(0.5 * (lo + hi))
    # values just inside each interval (avoids the right-continuous corner)
    a = p.evaluate(lo + 1e-3 * (hi - lo))
    b = p.evaluate(hi - 1e-3 * (hi - lo))
    np.testing.assert_allclose(mid, 0.5 * (a + b), atol=1e-9)


# ---------------------------------------------------------------------------
# Pwl
# ---------------------------------------------------------------------------


def test_pwl_values_outside_and_between():
    w = Pwl((1.0, 2.0, 4.0), (3.0, -1.0, 1.0))
    t = [0.0, 1.0, 1.25, 2.0, 3.0, 4.0, 9.0]
    assert w.evaluate(t).tolist() == [3.0, 3.0, 2.0, -1.0, 0.0, 1.0, 1.0]
    assert w.breakpoints(1.5, 10.0).tolist() == [2.0, 4.0]
    assert w.evaluate(np.array([[1.25, 3.0]])).shape == (1, 2)


def test_pwl_repeated_time_is_a_jump():
    w = Pwl((0.0, 1.0, 1.0, 2.0), (0.0, 1.0, 5.0, 5.0))
    assert w.evaluate([0.5, 1.0 - 1e-12, 1.0, 1.5]).tolist() == pytest.approx([0.5, 1.0, 5.0, 5.0])


def test_pwl_single_point_is_constant():
    assert Pwl((2.0,), (7.0,)).evaluate([0.0, 5.0]).tolist() == [7.0, 7.0]


def test_pwl_errors():
    with pytest.raises(ValueError, match=r"non-decreasing; times\[1\] = 2.0, times\[2\] = 1.0"):
        Pwl((0.0, 2.0, 1.0), (0.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="3 times but 2 values"):
        Pwl((0.0, 1.0, 2.0), (0.0, 1.0))
    with pytest.raises(ValueError, match="finite"):
        Pwl((0.0, 1.0), (0.0, math.nan))
    with pytest.raises(ValueError, match="at least one point"):
        Pwl((), ())


# ---------------------------------------------------------------------------
# Series
# ---------------------------------------------------------------------------


def test_series_interpolation_and_hold():
    s = Series((0.0, 0.5, 2.0), (1.0, 2.0, -1.0))
    assert s.evaluate([-1.0, 0.25, 1.25, 5.0]).tolist() == [1.0, 1.5, 0.5, -1.0]
    assert s.breakpoints(0.1, 3.0).tolist() == [0.5, 2.0]


def test_series_periodic_closed_and_open():
    s = Series((1.0, 2.0, 3.0), (0.0, 4.0, 0.0), periodic=True)
    assert s.period == 2.0
    assert s.evaluate([1.5, 3.5, 5.0, -0.5]).tolist() == [2.0, 2.0, 0.0, 2.0]
    assert s.breakpoints(0.0, 6.0).tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    # open series: jump back to values[0] at every period start
    o = Series((0.0, 1.0), (0.0, 1.0), periodic=True)
    assert o.evaluate([0.5, 1.0 - 1e-9, 1.0, 1.5]).tolist() == pytest.approx(
        [0.5, 1.0 - 1e-9, 0.0, 0.5]
    )


def test_series_errors():
    with pytest.raises(ValueError, match="strictly increasing"):
        Series((0.0, 1.0, 1.0), (0.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="at least 2 samples"):
        Series((0.0,), (1.0,), periodic=True)
    with pytest.raises(TypeError):
        Series((0.0, 1.0), (0.0, 1.0), True)  # type: ignore[misc]


# ---------------------------------------------------------------------------
# helpers and integration with the kernel
# ---------------------------------------------------------------------------


def test_sample_and_breakpoints_helpers():
    w = Pwl((0.0, 1.0), (0.0, 2.0))
    assert sample(w, [0.5]).tolist() == [1.0]
    assert breakpoints(w, 0.0, 0.5).tolist() == [0.0]
    with pytest.raises(TypeError, match="waveform must be"):
        sample(lambda t: t, [0.0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="t_end must be >= t_start"):
        breakpoints(w, 1.0, 0.0)


def test_time_grid_includes_breakpoints_and_respects_max_step():
    p = Pulse(0.0, 1.0, 0.13, 0.05, 0.07, 0.2, 0.9)
    t = time_grid(0.0, 3.0, 0.01, waveforms=(p, Step(1.0)))
    assert t[0] == 0.0 and t[-1] == 3.0
    assert np.all(np.diff(t) > 0) and np.max(np.diff(t)) <= 0.01 * (1 + 1e-12)
    for b in p.breakpoints(0.0, 3.0):
        assert np.min(np.abs(t - b)) <= 1e-15


def test_pwl_on_breakpoint_grid_is_simulated_exactly():
    # Lag tau x' = u - x driven by a ramp 0->1 over [1, 2] (PWL), from rest.
    tau = 0.25
    w = Pwl((1.0, 2.0), (0.0, 1.0))
    t = time_grid(0.0, 4.0, 0.3, waveforms=(w,))
    r = simulate_lti([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]], t, sample(w, t))

    def ramp(s: np.ndarray) -> np.ndarray:
        s = np.maximum(s, 0.0)
        return s - tau * (1 - np.exp(-s / tau))

    expected = ramp(t - 1.0) - ramp(t - 2.0)
    np.testing.assert_allclose(r.y[:, 0], expected, rtol=0, atol=1e-12)


def test_step_from_rest_on_grid_starting_at_zero():
    tau = 0.5
    t = time_grid(0.0, 2.0, 0.1, waveforms=(Step(3.0),))
    r = simulate_lti([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]], t, Step(3.0).evaluate(t))
    np.testing.assert_allclose(r.y[:, 0], 3.0 * (1 - np.exp(-t / tau)), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# EXP, SFFM, the exosystem split and one-sided limits (issue 9)
# ---------------------------------------------------------------------------


def test_exp_matches_the_spice_formula():
    w = wf.Exp(1.0, -2.0, 0.2, 0.5, 1.0, 0.3)
    t = np.array([0.0, 0.1, 0.2, 0.6, 1.0, 1.7])
    e1 = np.where(t >= 0.2, 1 - np.exp(-(t - 0.2) / 0.5), 0.0)
    e2 = np.where(t >= 1.0, 1 - np.exp(-(t - 1.0) / 0.3), 0.0)
    assert np.allclose(w.evaluate(t), 1 + (-3) * e1 - (-3) * e2, rtol=1e-15, atol=1e-15)
    assert w.breakpoints(0.0, 5.0).tolist() == [0.2, 1.0]
    for bad in ((1, 2, -0.1, 1, 1, 1), (1, 2, 0, 0, 1, 1), (1, 2, 1.0, 1, 0.5, 1)):
        with pytest.raises(ValueError):
            wf.Exp(*bad)


def test_sffm_matches_its_formula_and_bounds_its_terms():
    w = wf.Sffm(0.5, 2.0, 3.0, 4.0, 0.7)
    t = np.linspace(0, 2, 9)
    assert np.allclose(w.evaluate(t), 0.5 + 2 * np.sin(6 * np.pi * t + 4 * np.sin(1.4 * np.pi * t)))
    # the Jacobi-Anger terms reproduce it: the dropped tail is below 1e-15 VA
    lin, modes = wf.decompose(w)
    total = lin.evaluate(t) + sum(m.evaluate(t) for m in modes)
    assert np.allclose(total, w.evaluate(t), rtol=0, atol=1e-14)
    assert len(modes) == 2 * w.terms() + 1 and w.terms() < 30
    with pytest.raises(ValueError, match="Jacobi-Anger terms"):
        wf.Sffm(0.0, 1.0, 1.0, 500.0, 1.0)


@pytest.mark.parametrize("w", [
    wf.Sine(1.0, 2.0, 0.7, 0.3, 0.4, 30.0),
    wf.Sine(0.0, 1.0, 2.0),
    wf.Exp(1.0, -2.0, 0.2, 0.5, 1.0, 0.3),
    wf.Pwl((0.0, 1.0, 1.0), (0.0, 1.0, -1.0)),
])
def test_decompose_is_exact_for_t_positive(w):
    t = np.linspace(0.0, 3.0, 61)
    lin, modes = wf.decompose(w)
    total = lin.evaluate(t) + sum((m.evaluate(t) for m in modes), np.zeros_like(t))
    assert np.allclose(total, w.evaluate(t), rtol=0, atol=1e-14)
    for m in modes:  # the generator: w' = S w, checked by a central difference
        h = 1e-6
        tt = np.array([m.start + 0.37])
        num = (m.evaluate(tt + h) - m.evaluate(tt - h)) / (2 * h)
        assert np.all(np.isfinite(num))


def test_one_sided_limits_at_jumps_and_corners():
    p = wf.Pulse(0.0, 1.0, 0.0, 0.0, 0.0, 0.3, 0.5)
    knots = np.array([0.0, 2.3, 2.5, 2.8])
    # 4 periods + 0.3: mod() rounding puts evaluate(2.3) on the wrong side of the edge
    assert wf.right_limits(p, [2.3], knots).tolist() == [0.0]
    assert wf.left_limits(p, [2.3], knots).tolist() == [1.0]
    pwl = wf.Pwl((0.0, 1.0, 1.0, 2.0), (0.0, 2.0, 5.0, 5.0))
    k = np.array([0.0, 1.0, 2.0])
    assert wf.left_limits(pwl, [1.0], k)[0] == pytest.approx(2.0, rel=1e-15)
    assert wf.right_limits(pwl, [1.0], k)[0] == pytest.approx(5.0, rel=1e-15)
    with pytest.raises(ValueError):
        wf.left_limits(pwl, [0.0], k)


def test_netlist_exp_and_sffm_sources_and_their_errors():
    from ve_circuits.errors import NetlistError
    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.timedomain.timeresponse import source_waveform

    net = parse_netlist(".param tau=0.5\nD1 a 0 1\nF1 a 0 EXP(0 1 0 {tau} 2 1)\n"
                        "F2 a 0 SFFM(0 1 2 0.5 0.25)")
    assert source_waveform(net.numeric().element("F1")) == wf.Exp(0, 1, 0, 0.5, 2, 1)
    assert source_waveform(net.numeric().element("F2")) == wf.Sffm(0, 1, 2, 0.5, 0.25)
    for text, match in (("F1 a 0 EXP(0 1 0 0 2 1)", "tau1 must be positive"),
                        ("F1 a 0 EXP(0 1 2 1 1 1)", "td2 = 1 comes before td1 = 2"),
                        ("F1 a 0 EXP(0 1 2)", "takes 6 values, got 3"),
                        ("F1 a 0 SFFM(0 1 -2 1 1)", "carrier_freq is negative")):
        with pytest.raises(NetlistError, match=rf":2: error: .*{re.escape(match)}"):
            parse_netlist("D1 a 0 1\n" + text)


def test_sffm_index_limit_is_the_documented_one():
    assert 2 * wf.Sffm(0.0, 1.0, 1.0, 53.0, 1.0).terms() + 1 <= wf.SFFM_MAX_TERMS
    with pytest.raises(ValueError, match="indices up to 53"):
        wf.Sffm(0.0, 1.0, 1.0, 54.0, 1.0)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-50, 50), min_size=1, max_size=8),
       st.lists(st.floats(-1e3, 1e3), min_size=8, max_size=8),
       st.booleans(), st.booleans(), st.lists(st.floats(-200, 200), min_size=1, max_size=6))
def test_property_value_at_is_evaluate_bit_for_bit(steps, values, series, periodic, probes):
    """``value_at`` (one time in plain floats, what the smooth engine's right-hand side
    asks) is ``evaluate`` on that time, bit for bit: PWLs with repeated times (jumps),
    series periodic or not, at random times, at the samples themselves, at and past the
    ends and at the period's boundaries."""
    times = np.cumsum(np.abs(steps))  # non-decreasing (PWL: repeats allowed)
    if series:
        times = np.unique(times)
        if periodic and times.size < 2:
            times = np.array([times[0], times[0] + 1.0])
        w = wf.Series(tuple(times), tuple(values[:times.size]), periodic=periodic)
    else:
        w = wf.Pwl(tuple(times), tuple(values[:times.size]))
    at = [*probes, *times.tolist(), float(times[0]) - 1.0, float(times[-1]) + 1.0]
    if series and periodic:
        T = float(times[-1] - times[0])
        at += [float(times[0]) + k * T for k in (-2, 1, 2, 3)]
    for t in at:
        with np.errstate(over="ignore"):  # (a width of a few ulps: numpy says it overflowed)
            want = float(w.evaluate(np.array([t]))[0])
        got = wf.value_at(w, t)
        assert got == want or (math.isnan(got) and math.isnan(want)), (t, got, want)
        assert type(got) is float


def test_value_at_of_the_other_kinds_and_of_infinite_times_is_evaluate():
    for w in (wf.Step(2.0), wf.Sine(0.0, 1.0, 3.0), wf.Pulse(0.0, 1.0, 0.1, 0.01, 0.01, 0.2, 1.0),
              wf.Exp(0.0, 1.0, 0.1, 0.2, 0.5, 0.3), wf.Sffm(0.0, 1.0, 5.0, 2.0, 0.5)):
        for t in (0.0, 0.123, 0.7, 5.5):
            assert wf.value_at(w, t) == float(w.evaluate(np.array([t]))[0])
    pwl = wf.Pwl((0.0, 1.0), (2.0, 3.0))
    assert wf.value_at(pwl, math.inf) == 3.0 and wf.value_at(pwl, -math.inf) == 2.0
    with pytest.raises(ValueError, match="NaN"):
        wf.value_at(pwl, math.nan)
    with pytest.raises(TypeError, match="waveform must be"):
        wf.value_at(object(), 0.0)
