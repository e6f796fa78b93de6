"""How many periods the iterating engines run to a periodic steady state, and what their
refusal says when that is not enough.

Until the sixteenth session a lightly damped network with friction, stops or valves was
refused after 200 periods ("no periodic steady state", with its last change), the same
words as for a network that has no periodic state at all, and the command line could not
give it more.  Now the refusal says which of the two it is, and how many periods the first
would need; ``--max-periods`` (``max_periods=``) gives them, bounded.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netfriction import periodic_nonlinear
from ve_circuits.timedomain.netswitches import periodic_switches

#: m = 1 kg, k = 100 N/m, c = 0.05 N s/m driven by 1 N at 1 Hz; a stop 0.5 m away that the
#: steady motion (0.0165 m) never reaches: the event engine runs it, no event in a period
LIGHT = ("F1 a 0 SIN(0 1 1)\nM1 a 0 1\nK1 a 0 100\nD1 a 0 0.05\nG1 a 0 k=1e5 gap=0.5\n")


def test_a_lightly_damped_network_is_told_how_many_periods_it_needs():
    """Its free motion decays by exp(-c T / (2 m)) = exp(-0.025) = 0.9753 a period (hand
    algebra): the refusal's factor is that one, and the count it gives follows from it."""
    with pytest.raises(AnalysisError) as err:
        periodic_nonlinear(parse_netlist(LIGHT), outputs=["x(a)"], period=1.0, dt=0.01)
    text = str(err.value)
    assert "no periodic steady state after 200 periods" in text
    factor = float(text.split("falls by ")[1].split(" a period")[0])
    assert factor == pytest.approx(math.exp(-0.025), abs=2e-3)  # (fitted over 50 periods)
    last = float(text.split("last change ")[1].split(" ")[0])
    more = int(text.split("about ")[1].split(" more")[0])
    # (from the printed factor and change, 3 digits each)
    assert more == pytest.approx(math.log(1e-8 / last) / math.log(factor), rel=0.03)
    assert "simulate --periodic --max-periods N" in text


def test_given_the_periods_it_reaches_the_driven_oscillators_closed_form():
    """The stop never touched: the periodic motion is the linear oscillator's forced one,
    x = F0 Im(e^(i w t) / (k - m w^2 + i c w)) (hand algebra).  The event engine takes a
    SIN as its samples on the grid, linear between (docs/nonlinear.md): an error of order
    (w dt)^2 / 8 = 4.9e-4 of the force at dt = 0.01 s, and 4x less at half the step."""
    w = 2 * math.pi
    errors = []
    for dt in (0.01, 0.005):
        r = periodic_nonlinear(parse_netlist(LIGHT), outputs=["x(a)"], period=1.0, dt=dt,
                               max_periods=1500)
        closed = np.imag(np.exp(1j * w * r.t) / (100 - w * w + 1j * 0.05 * w))
        errors.append(np.max(np.abs(r["x(a)"] - closed)) / np.max(np.abs(closed)))
    assert errors[0] < (w * 0.01) ** 2 / 8
    assert errors[1] == pytest.approx(errors[0] / 4, rel=0.1)  # the sampling's O(dt^2)
    assert not r.events  # the stop never reached


def test_a_network_that_never_settles_is_told_so():
    """2 N against 1 N of friction: 1 m/s^2 for ever, no periodic state at all."""
    net = parse_netlist("M1 a 1\nY1 a 0 Fs=1\nF1 a 0 2")
    with pytest.raises(AnalysisError, match=r"after 200 periods .*the change did not fall "
                       r"over the last 50 periods \(a drift"):
        periodic_nonlinear(net, outputs=["x(a)"], period=1.0, dt=0.1)


@pytest.mark.parametrize("bad", [0, -1, 100_001, 2.5, True])
def test_the_periods_are_bounded_before_any_is_run(bad):
    with pytest.raises(AnalysisError, match="max_periods must be a whole number of periods "
                       "from 1 to 100000"):
        periodic_nonlinear(parse_netlist(LIGHT), outputs=["x(a)"], period=1.0, dt=0.01,
                           max_periods=bad)
    valve = parse_netlist(".domain hydraulic\nP1 a 0 SIN(0 10 1)\nV1 a b Ron=1\nC1 b 0 0.5\n"
                          "R1 b 0 4\n")
    with pytest.raises(AnalysisError, match="max_periods must be"):
        periodic_switches(valve, outputs=["p(b)"], period=1.0, dt=0.01, max_periods=bad)


def test_the_command_line_gives_the_periods_and_refuses_them_where_none_are_run(tmp_path,
                                                                             cli):
    path = tmp_path / "light.net"
    path.write_text(LIGHT)
    base = ["simulate", str(path), "--t-end", "1", "--dt", "0.01", "--to", "x(a)"]
    done = cli(*base, "--periodic")
    assert done.returncode == 2 and "--max-periods" in done.stderr
    done = cli(*base, "--periodic", "--max-periods", "1500")
    assert done.returncode == 0, done.stderr
    assert "periodic steady state after" in done.stderr
    for extra, words in ((["--max-periods", "20"], "only with --periodic"),
                         (["--periodic", "--max-periods", "0"], "from 1 to 100000"),
                         (["--periodic", "--max-periods", "x"], "invalid int value")):
        done = cli(*base, *extra)
        assert done.returncode == 2 and words in done.stderr, done.stderr
        assert "Traceback" not in done.stderr
    linear = tmp_path / "linear.net"
    linear.write_text(LIGHT.replace("G1 a 0 k=1e5 gap=0.5\n", ""))
    done = cli("simulate", str(linear), "--t-end", "1", "--periodic", "--max-periods", "50")
    assert done.returncode == 2 and "solves for the periodic state directly" in done.stderr
