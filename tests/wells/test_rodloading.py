"""Rod loading per taper and the modified Goodman diagram.

Expected values: the Goodman formula written out by hand, statics (the weight
of the rods above a depth), and an independent model -- the predicted card's
lumped rod ladder, whose spring forces at a taper boundary are simulated, not
computed from the surface card.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.errors import AnalysisError
from ve_circuits.units import FT, KSI
from ve_circuits.wells.line import Damping
from ve_circuits.wells.rodloading import goodman, loads_at_depths, plot_goodman, rod_loading
from ve_circuits.wells.rodstring import rod_string

TAPER = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield",
                   fluid_sg=1.0)


@settings(max_examples=50, deadline=None)
@given(st.floats(0, 40), st.floats(0, 30), st.sampled_from([90.0, 115.0, 140.0]),
       st.floats(0.5, 1.0))
def test_goodman_is_the_api_formula(smin, span, tensile, sf):
    smax = smin + span
    g = goodman(smax=smax * KSI, smin=smin * KSI, tensile=tensile * KSI, service_factor=sf)
    sa = (tensile / 4 + 0.5625 * smin) * sf
    assert g.allowable / KSI == pytest.approx(sa, rel=1e-12)
    if sa > smin:
        assert g.loading == pytest.approx((smax - smin) / (sa - smin), rel=1e-9)
    else:
        assert g.loading == math.inf


def test_goodman_refuses_nonsense():
    with pytest.raises(AnalysisError):
        goodman(smax=math.nan, smin=0.0, tensile=1e8, service_factor=1.0)
    with pytest.raises(AnalysisError):
        goodman(smax=1.0, smin=0.0, tensile=1e8, service_factor=0.0)


def test_static_load_at_each_depth_is_the_surface_load_less_the_rods_above():
    n = 64
    w0 = 60_000.0
    dh = SimpleNamespace(surface_position=np.zeros(n + 1), surface_load=np.full(n + 1, w0),
                         harmonics=10, period=7.5, damping=Damping("viscous", c=0.3))
    depths = [0.0, 1200 * FT, 2000 * FT, 2600 * FT, 4500 * FT]
    loads = loads_at_depths(dh, TAPER, depths)
    g, rho_f = 9.80665, 999.0
    for depth, row in zip(depths, loads, strict=True):
        above, top = 0.0, 0.0
        for sec in TAPER.sections:  # buoyed weight of the rods above ``depth``, by hand:
            # their mass with couplings, buoyed on the volume of the steel it is
            take = min(max(depth - top, 0.0), sec.length)
            mass = sec.density * math.pi / 4 * sec.diameter**2 * take
            above += (mass - rho_f * mass / sec.bar_density) * g
            top += sec.length
        assert np.allclose(row, w0 - above, rtol=1e-9)
    with pytest.raises(AnalysisError):
        loads_at_depths(dh, TAPER, [5000 * FT])


def test_loads_at_a_taper_top_match_the_simulated_ladder():
    from ve_circuits.pump.predict import TaperedRods, example_well, predict_card, rod_ladder
    from ve_circuits.wells.downhole import downhole_card

    string = rod_string([("7/8", 2000), ("3/4", 2000)], units="oilfield", fluid_sg=900 / 999)
    seg = 12
    well = example_well(rods=TaperedRods(string, segments=seg), damping=0.3)
    pc = predict_card(well, steps=600)
    card = SimpleNamespace(t=pc.t, position=pc.surface_position, load=pc.surface_load,
                           period=well.period)
    dh = downhole_card(card, string, damping=Damping("viscous", c=0.3))
    ours = loads_at_depths(dh, string, [2000 * FT])[0]
    # the ladder's own springs: spring i joins node i-1 and node i (node 0 the polished rod);
    # the taper boundary is node `seg`: the mean of the springs above and below it
    lad = rod_ladder(well.rods, damping=0.3)
    n = lad.masses.size
    u = np.column_stack((pc.surface_position, pc.response.x[:, :n]))
    tension = lad.springs * (u[:, :-1] - u[:, 1:])
    boundary = 0.5 * (tension[:, seg - 1] + tension[:, seg])
    sim = np.interp(dh.t, pc.t, boundary)[:-1]
    span = np.ptp(sim)
    peak, low = abs(ours.max() - sim.max()) / span, abs(ours.min() - sim.min()) / span
    rms = np.sqrt(np.mean((ours - sim) ** 2)) / span
    assert max(peak, low, rms) < 0.02
    # docs/wells.md states the three numbers: they are these, to the digits it gives
    root = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
    doc = " ".join((root / "docs" / "wells.md").read_text(encoding="utf-8").split())
    said = re.search(r"peak ([\d.]+) %, minimum ([\d.]+) %, RMS ([\d.]+) % of the load range "
                     r"\(the test asks (\d+) %", doc)
    assert said, "docs/wells.md's sentence on the taper-boundary loads changed"
    for text, value in zip(said.groups()[:3], (peak, low, rms), strict=True):
        digits = len(text.partition(".")[2])
        assert abs(100 * value - float(text)) <= 10.0 ** -digits, (text, 100 * value)
    assert float(said.group(4)) == 2


def _dh(loads: float, span: float) -> SimpleNamespace:
    n = 128
    t = np.arange(n + 1) * 7.5 / n
    x = 1.27 * (1 - np.cos(2 * np.pi * t / 7.5))
    f = loads + span * np.sin(2 * np.pi * t / 7.5)
    return SimpleNamespace(surface_position=x, surface_load=f, harmonics=20, period=7.5,
                           damping=Damping("viscous", c=0.3))


def test_rod_loading_per_taper_with_defaults_said_and_overload_flagged():
    rl = rod_loading(_dh(70_000.0, 20_000.0), TAPER)
    assert [t.grade for t in rl.tapers] == ["D"] * 3
    assert any("grade D assumed" in a for a in rl.assumptions)
    assert any("service factor 1" in a for a in rl.assumptions)
    top = rl.tapers[0]
    area = math.pi / 4 * 0.0254**2
    # the top taper's loads are the measured polished-rod loads: 90 and 50 klbf-ish by hand
    assert top.goodman.smax == pytest.approx(90_000.0 / area, rel=1e-3)
    assert top.goodman.smin == pytest.approx(50_000.0 / area, rel=1e-3)
    heavy = rod_loading(_dh(120_000.0, 40_000.0), TAPER, grades="K", service_factor=0.9)
    assert heavy.overloaded and heavy.tapers[0].loading > 1
    with pytest.raises(AnalysisError):
        rod_loading(_dh(70_000.0, 20_000.0), TAPER, grades=["D", "K"])
    with pytest.raises(AnalysisError):
        rod_loading(_dh(70_000.0, 20_000.0), TAPER, grades="Z")


def test_goodman_plot_draws_every_taper(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rl = rod_loading(_dh(70_000.0, 20_000.0), TAPER, grades=["D", "D", "K"])
    ax = plot_goodman(rl)
    texts = [t.get_text() for t in ax.texts]
    assert sum(t.startswith("taper ") for t in texts) == 3
    assert "ksi" in ax.get_xlabel() and "ksi" in ax.get_ylabel()
    ax.figure.savefig(tmp_path / "g.png")
    plt.close(ax.figure)


def test_fibreglass_tapers_get_no_steel_goodman_and_say_so():
    mixed = rod_string([("1", 2000, "fiberglass"), ("7/8", 2500)], units="oilfield",
                       fluid_sg=1.0)
    rl = rod_loading(_dh(30_000.0, 8_000.0), mixed)
    assert rl.tapers[0].goodman is None and math.isnan(rl.tapers[0].loading)
    assert rl.tapers[1].goodman is not None and rl.worst is rl.tapers[1]
    assert any("fiberglass rods" in a and "not computed" in a for a in rl.assumptions)
