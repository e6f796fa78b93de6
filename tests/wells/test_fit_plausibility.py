"""``fit`` (the paper-model fit): a fitted model that implies an impossible result is no result.

Each rule of ``ve_circuits.wells.plausibility`` that a lumped model's fit can break
(``pump-work``, ``pump-stroke``, ``tensile-strength``, ``peak-load``) has a card that
triggers it and one that does not.  The cards are made here from the models' transfer
functions written out by hand (closed forms below, numpy complex arithmetic), not by the
code under test.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.wells.cards import Card
from ve_circuits.wells.fit import compare_models, fit_card
from ve_circuits.wells.rodstring import rod_string

IN, LBF = 0.0254, 4.4482216152605
T = 6.0
W = 2 * math.pi / T
N = 120
# position harmonics (k, amplitude [m], phase): a two-harmonic card (not one sinusoid)
POSITION = ((1, 0.6, 0.0), (2, 0.05, 0.3))
MEAN_LOAD = 6000.0

KELVIN = parse_netlist(".param m=1 k=4 c0=0.2 k0=4\nM1 top m\nK1 top mid k\n"
                       "K0 mid 0 k0\nD0 mid 0 c0\nF1 top 0 1", source="kelvin")


def two_mass(m2: float) -> object:
    """Polished-rod mass m1, rod spring k, a pump mass m2 held by k2 || c2 to the frame."""
    return parse_netlist(f".param m1=1 k=4 m2={m2} k2=0.5 c2=0.5\nM1 top m1\nK1 top pump k\n"
                         "M2 pump m2\nK2 pump 0 k2\nD2 pump 0 c2\nF1 top 0 1",
                         source=f"two-mass m2={m2}")


def kelvin_h(s: complex) -> tuple[complex, complex]:
    """x_top/F and x_mid/x_top of the Kelvin model (m=1, k=4, c0=0.2, k0=4), by hand:
    the mass on the spring k in series with k0 || c0."""
    m, k, c0, k0 = 1.0, 4.0, 0.2, 4.0
    kk = k * (k0 + c0 * s) / (k + k0 + c0 * s)
    return 1 / (m * s**2 + kk), k / (k + k0 + c0 * s)


def two_mass_h(s: complex, m2: float) -> tuple[complex, complex]:
    """x_top/F and x_pump/x_top of :func:`two_mass`: the pump node is a mass on the spring
    k, held by k2 + c2 s: x_pump = k x_top / (m2 s^2 + c2 s + k + k2)."""
    m1, k, k2, c2 = 1.0, 4.0, 0.5, 0.5
    ratio = k / (m2 * s**2 + c2 * s + k + k2)
    return 1 / (m1 * s**2 + k * (1 - ratio)), ratio


def make_card(h, *, load_factor: float = 1.0, flip: bool = False):
    """A card whose position is ``scale * x_top`` of the model ``h`` under its load.

    The position's harmonics are :data:`POSITION` [m]; the load that drives the model
    to them is ``x_k / (scale H(i k w))`` on a mean of :data:`MEAN_LOAD`, the scale set
    so that the first load harmonic is 1500 lbf.  Returns the card, the pump node's
    position (``ratio x_k``) [m] and the scale.
    """
    top1, _ = h(1j * W)
    scale = POSITION[0][1] / (abs(top1) * 1500 * LBF)
    t = np.arange(N + 1) * T / N
    load = np.full_like(t, MEAN_LOAD * LBF)
    x = np.zeros_like(t)
    xp = np.zeros_like(t)
    for k, amp, phase in POSITION:
        top, ratio = h(1j * k * W)
        z = amp * np.exp(1j * (k * W * t + phase))
        x = x + z.real
        xp = xp + (ratio * z).real
        load = load + (z / (scale * top)).real
    x = x - x.min()
    if flip:
        x = x.max() - x
        scale = -scale
    card = Card(t=t, position=x, load=load * load_factor, period=T,
                position_unit="in", load_unit="lbf")
    return card, xp, scale


RODS = rod_string([("3/4", 1000.0)], units="oilfield", fluid_sg=1.0)


def rule(result, name):
    return next(f for f in result.plausibility.findings if f.rule == name)


def loop_work(x, f):
    return float(np.sum(0.5 * (f[:-1] + f[1:]) * np.diff(x)))


def test_a_model_moving_with_the_card_absorbs_its_work():
    card, _, scale = make_card(kelvin_h)
    r = fit_card(KELVIN, card, free=[], fit_scale=True)
    f = rule(r, "pump-work")
    assert r.values["scale"] == pytest.approx(scale, rel=1e-3)  # first-order hold of the load
    assert f.passed and f.value == pytest.approx(loop_work(card.position, card.load), rel=1e-3)
    assert r.plausible


def test_a_model_that_gives_the_card_work_back_is_no_result():
    # the same card traversed the other way round: its loop work is negative, and the model
    # that reproduces it (scale -0.5) would drive the polished rod
    card, _, scale = make_card(kelvin_h, flip=True)
    assert loop_work(card.position, card.load) < 0 and scale < 0
    r = fit_card(KELVIN, card, free=[], fit_scale=True)
    assert r.values["scale"] == pytest.approx(scale, rel=1e-3)
    assert not rule(r, "pump-work").passed
    assert not r.plausible and not r.believable
    assert "NOT A RESULT -- breaks pump-work" in r.report()
    assert r.to_json()["plausible"] is False


def test_a_pump_node_beyond_the_rods_overtravel_is_no_result():
    # the pump mass near its resonance at the stroke frequency: x_pump/x_top ~ 7 there
    net = two_mass(4.0)
    card, xp, _ = make_card(lambda s: two_mass_h(s, 4.0))
    r = fit_card(net, card, free=[], fit_scale=True, rods=RODS, pump_node="pump")
    f = rule(r, "pump-stroke")
    assert f.value == pytest.approx(np.ptp(xp), rel=1e-3)
    stroke = card.stroke
    # 1000 ft of 3/4 in rods at 10 SPM: w L / a ~ 0.065 (a ~ 16,000 ft/s), so the free
    # stroke is the surface stroke to at most 1/cos(2 w L / a) (the 2nd harmonic's
    # amplification; a taken as low as 15,000 ft/s); the bound is 1.05 of it
    assert 1.05 * stroke <= f.bound <= 1.05 * stroke / math.cos(2 * W * 1000 / 15000)
    assert np.ptp(xp) > 3 * stroke and not f.passed and not r.believable


def test_a_pump_node_within_the_bound_passes():
    net = two_mass(0.1)
    card, xp, _ = make_card(lambda s: two_mass_h(s, 0.1))
    r = fit_card(net, card, free=[], fit_scale=True, rods=RODS, pump_node="pump")
    f = rule(r, "pump-stroke")
    assert f.value == pytest.approx(np.ptp(xp), rel=1e-3)
    assert np.ptp(xp) < card.stroke and f.passed and r.plausible


def test_without_rods_the_pump_stroke_is_said_unbounded():
    card, _, _ = make_card(lambda s: two_mass_h(s, 4.0))
    r = fit_card(two_mass(4.0), card, free=[], fit_scale=True, pump_node="pump")
    f = rule(r, "pump-stroke")
    assert f.passed and math.isinf(f.bound) and "not bounded, no rods given" in f.words


@pytest.mark.parametrize("factor, broken", [(20.0, "tensile-strength"),
                                            (1e-3, "peak-load"), (1.0, None)])
def test_loads_the_rods_cannot_carry(factor, broken):
    # x20: a ~150,000 lbf peak on 3/4 in rods (0.442 in^2: ~340 ksi); x1e-3: klbf read as
    # lbf, a ~8 lbf peak below the ~1,430 lbf buoyant weight of 1000 ft of them
    card, _, _ = make_card(kelvin_h, load_factor=factor)
    r = fit_card(KELVIN, card, free=[], fit_scale=True, rods=RODS)
    failed = [f.rule for f in r.plausibility.failures]
    assert failed == ([broken] if broken else [])
    assert rule(r, "peak-load").value == pytest.approx(card.load.max())
    weight = 1000 * 1.634 * LBF * (1 - 1000 / 7850)  # API 3/4 in with couplings, buoyant
    assert rule(r, "peak-load").bound == pytest.approx(weight, rel=0.01)


def test_an_implausible_model_ranks_below_every_plausible_one():
    # the card is the resonant two-mass model's own: it fits it exactly, and its pump stroke
    # is impossible, so the Kelvin model (which has no pump node) ranks first
    card, _, _ = make_card(lambda s: two_mass_h(s, 4.0))
    cmp = compare_models(card, [("kelvin", KELVIN, []), ("two-mass", two_mass(4.0), [])],
                         rods=RODS, pump_node="pump", n_starts=1)
    names = [row.name for row in cmp.rows]
    assert names == ["kelvin", "two-mass"]
    two = cmp.rows[1].result
    assert two.rms < cmp.rows[0].result.rms  # it fits better, and is still ranked last
    assert any("two-mass NOT PLAUSIBLE" in n for n in cmp.notes)
    assert any("no node 'pump'" in n for n in cmp.notes)


def write_card(path: Path, card) -> Path:
    rows = ["# units: time=s, position=m, load=N", "t,position,load"]
    rows += [f"{t:.9g},{x:.9g},{f:.9g}" for t, x, f in zip(card.t[:-1], card.position[:-1],
                                                          card.load[:-1], strict=True)]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


def cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ve_circuits", *argv], capture_output=True,
                          text=True, timeout=120)


@pytest.mark.slow
def test_cli_exits_1_for_an_implausible_fit_and_2_for_hostile_options(tmp_path):
    net = tmp_path / "two.net"
    net.write_text(".param m1=1 k=4 m2=4 k2=0.5 c2=0.5\nM1 top m1\nK1 top pump k\n"
                   "M2 pump m2\nK2 pump 0 k2\nD2 pump 0 c2\nF1 top 0 1\n", encoding="utf-8")
    rods = tmp_path / "rods.toml"
    rods.write_text('units = "oilfield"\nfluid_sg = 1.0\n[[section]]\nsize = "3/4"\n'
                    'length = 1000\n', encoding="utf-8")
    card = write_card(tmp_path / "card.csv", make_card(lambda s: two_mass_h(s, 4.0),
                                                       )[0])
    base = ["fit", str(net), "--card", str(card), "--scale", "--rods", str(rods)]
    done = cli(*base, "--pump-node", "pump")
    assert done.returncode == 1, done.stderr
    assert "pump-stroke: IMPLAUSIBLE" in done.stdout
    assert "NOT A RESULT -- the fitted model breaks pump-stroke" in done.stderr
    bad = cli(*base, "--pump-node", "x(top)); import os")
    assert bad.returncode == 2 and "pump node 'x(top)); import os'" in bad.stderr
    assert "Traceback" not in bad.stderr
    missing = cli("fit", str(net), "--card", str(card), "--scale", "--rods",
                  str(tmp_path / "none.toml"))
    assert missing.returncode == 2 and "none.toml" in missing.stderr
    assert "Traceback" not in missing.stderr


def test_a_folder_with_a_pump_node_no_model_has_is_refused_before_any_fit(tmp_path):
    import contextlib
    import io

    from ve_circuits.cli.app import main

    folder = tmp_path / "cards"
    folder.mkdir()
    write_card(folder / "a.csv", make_card(kelvin_h)[0])
    net = tmp_path / "kelvin.net"
    net.write_text(".param m=1 k=4 c0=0.2 k0=4\nM1 top m\nK1 top mid k\nK0 mid 0 k0\n"
                   "D0 mid 0 c0\nF1 top 0 1\n", encoding="utf-8")
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(["fit", str(net), "--card", str(folder), "--scale", "--pump-node",
                     "nowhere"])
    assert code == 2 and "pump node 'nowhere'" in err.getvalue()
    with contextlib.redirect_stdout(io.StringIO()) as out, \
            contextlib.redirect_stderr(io.StringIO()):
        code = main(["fit", str(net), "--card", str(folder), "--scale", "--pump-node", "mid",
                     "--jobs", "1"])
    import csv

    (row,) = csv.DictReader(io.StringIO(out.getvalue()))
    assert code in (0, 1) and row["plausible"] == "True" and row["implausible"] == ""
