"""Everitt-Jennings finite-difference downhole cards against Gibbs' method (an independent
method: harmonic by harmonic, exact chain matrices) and against a pump card chosen by hand."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.wells.cards import read_card
from ve_circuits.wells.downhole import downhole_card, surface_card
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodstring import read_rods, rod_string


def fd_downhole_card(card, rods, **kw):
    return downhole_card(card, rods, method="fd", **kw)

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "netlists" / "data"
CARD = read_card(DATA / "cards" / "rodstring_20seg.csv")


@pytest.mark.parametrize("rods_file", ["rodstring_20seg.toml", "taper_86.toml"])
@pytest.mark.parametrize("c", [1e-4, 0.4, 1.0])
def test_fd_agrees_with_gibbs_to_1_percent_of_the_load_range(rods_file, c):
    rods = read_rods(DATA / "rods" / rods_file)
    damping = Damping("viscous", c=c)
    gibbs = downhole_card(CARD, rods, damping=damping)
    fd = fd_downhole_card(CARD, rods, damping=damping)
    span = np.ptp(gibbs.pump_load)
    assert np.max(np.abs(fd.pump_load - gibbs.pump_load)) < 0.01 * span
    assert np.max(np.abs(fd.pump_position - gibbs.pump_position)) < 0.01 * gibbs.pump_stroke
    assert fd.pump_work == pytest.approx(gibbs.pump_work, rel=0.01)


def test_fd_recovers_a_pump_card_chosen_by_hand():
    """A smooth pump card (load Fo (1 - cos)/2 shifted from the motion) under 4,500 ft of
    rods: the surface card made by the forward problem, fd takes it back."""
    rods = rod_string([("7/8", 2000), ("3/4", 2500)], units="oilfield", fluid_sg=1.0)
    period, n = 7.5, 256
    t = np.arange(n) * period / n
    x = 1.1 * (1 - np.cos(2 * np.pi * t / period))
    fp = 2e4 * 0.5 * (1 - np.cos(2 * np.pi * t / period - 0.6))
    load, pump_x = surface_card(t, x, fp, period=period, rods=rods,
                                damping=Damping("viscous", c=0.3), harmonics=12)
    card = SimpleNamespace(t=np.append(t, period), position=np.append(x, x[0]),
                           load=np.append(load, load[0]), period=period)
    fd = fd_downhole_card(card, rods, damping=Damping("viscous", c=0.3), harmonics=12)
    assert np.max(np.abs(fd.pump_load[:-1] - fp)) < 0.005 * 2e4
    moved = pump_x - pump_x.min()
    assert np.max(np.abs(fd.pump_position[:-1] - fd.pump_position.min() - moved)) \
        < 0.005 * np.ptp(moved)


def test_fd_takes_viscous_damping_only():
    rods = read_rods(DATA / "rods" / "rodstring_20seg.toml")
    with pytest.raises(AnalysisError, match="viscous"):
        fd_downhole_card(CARD, rods, damping=Damping("maxwell", tau=1.0))


def test_downhole_method_fd_on_the_command_line():
    proc = subprocess.run([sys.executable, "-m", "ve_circuits", "downhole",
                           str(DATA / "cards" / "rodstring_20seg.csv"), "--rods",
                           str(DATA / "rods" / "rodstring_20seg.toml"), "--damping",
                           "viscous:c=0.4", "--method", "fd"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Everitt-Jennings finite differences" in proc.stdout
    assert "damping factor D = " in proc.stdout


def test_separate_upstroke_and_downstroke_damping():
    """Equal dampings are the one damping; a lighter downstroke damping dissipates less
    than the heavier one throughout and more than none (the damping work grows with c)."""
    rods = read_rods(DATA / "rods" / "rodstring_20seg.toml")
    one = fd_downhole_card(CARD, rods, damping=Damping("viscous", c=0.4))
    same = fd_downhole_card(CARD, rods, damping=Damping("viscous", c=0.4), downstroke_c=0.4)
    np.testing.assert_allclose(same.pump_load, one.pump_load, rtol=0, atol=1e-9)
    light = fd_downhole_card(CARD, rods, damping=Damping("viscous", c=0.4), downstroke_c=0.1)
    least = fd_downhole_card(CARD, rods, damping=Damping("viscous", c=0.1))
    assert least.damping_work < light.damping_work < one.damping_work
    with pytest.raises(AnalysisError, match="finite-difference"):
        downhole_card(CARD, rods, damping=Damping("viscous", c=0.4), downstroke_c=0.1)
