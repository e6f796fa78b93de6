"""Predicted cards: laws the lumped model must obey, the classical hand estimates, the shapes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.pump.predict import (
    RodLadder,
    bar_rods,
    check_pump_size,
    example_well,
    fastest_rod_period,
    hand_estimate,
    polished_rod_position,
    predict_card,
    resized_well,
    rod_ladder,
    well_hand_estimate,
)
from ve_circuits.units import FT, IN, LBF, PSI


@pytest.fixture(scope="module")
def full():
    return predict_card(example_well(), steps=1000)


def _buoyant_rod_weight(well):
    return well.rods.weight * (1 - well.fluid_density / well.rods.density)


def test_mean_polished_rod_load_is_rod_weight_in_fluid_plus_mean_pump_load(full):
    # periodic steady state: mean inertia and mean damping force vanish, so the mean of the
    # top-spring force is the buoyant rod weight plus the mean load on the plunger
    w = full.well
    mean = np.trapezoid(full.surface_load - full.pump_load, full.t) / w.period
    assert mean == pytest.approx(_buoyant_rod_weight(w), rel=1e-5)


def test_steady_state_repeats(full):
    x = full.response.x
    assert np.max(np.abs(x[-1] - x[0]) / (np.ptp(x, axis=0) + 1e-30)) < 1e-6


def test_the_weights_are_those_of_7_8_in_steel_rods():
    w = example_well()
    # 7/8 in rod: area 0.6013 in^2, steel 490 lb/ft^3 -> 2.046 lb/ft, 4000 ft
    per_foot = 490 * math.pi * 0.875**2 / 4 / 144
    assert w.rods.weight / LBF == pytest.approx(per_foot * 4000, rel=1e-3)


@pytest.mark.parametrize("segments", [1, 4, 20])
def test_the_ladder_is_the_rod_string_generators_and_agrees_with_the_hand_lumping(segments):
    """The pump's ladder now comes from wells/rodstring.py's generator.  Against the
    formulas of the ladder it replaced (segment mass rho A L/n, spring E A n/L, damping
    nu m on each mass): the springs and the damping per unit mass agree exactly; the
    masses agree on every interior node; the generator puts half a segment at each end
    (the polished rod and the pump) where the old ladder put a whole one at the pump and
    none at the top -- the same total, a second-order lumping (its card is checked
    against a finite-difference solution of the wave equation in tests/pump/test_rod_wave.py)."""
    w = example_well()
    rods = replace(w.rods, segments=segments)
    lad = rod_ladder(rods, damping=0.4)
    seg = rods.density * rods.area * rods.length / segments
    k = rods.modulus * rods.area * segments / rods.length
    np.testing.assert_allclose(lad.springs, np.full(segments, k), rtol=1e-11)
    assert lad.top_mass == pytest.approx(seg / 2, rel=1e-11)
    np.testing.assert_allclose(lad.masses[:-1], np.full(segments - 1, seg), rtol=1e-11)
    assert lad.masses[-1] == pytest.approx(seg / 2, rel=1e-11)
    assert lad.masses.sum() + lad.top_mass == pytest.approx(segments * seg, rel=1e-11)
    np.testing.assert_allclose(lad.damping, 0.4 * lad.masses, rtol=1e-11)
    assert lad.top_damping == pytest.approx(0.4 * lad.top_mass, rel=1e-11)
    assert not rod_ladder(rods, damping=0.0).damping.any()


def test_slow_pumping_matches_the_classical_hand_estimate_within_a_few_percent():
    """At 1 SPM the rods are nearly quasi-static: Mills' estimate should hold."""
    w = example_well(spm=1.0)
    card = predict_card(w, steps=1000)
    peak, low = hand_estimate(w)
    assert card.surface_load.max() == pytest.approx(peak, rel=0.04)
    assert card.surface_load.min() == pytest.approx(low, rel=0.04)
    # the upstroke plateau of the pump card is the fluid load (p_d - p_in) A_p
    fluid = (w.discharge_pressure - w.intake_pressure) * w.plunger_area
    plateau = np.median(card.pump_load[card.response.on[:, 0]])
    assert plateau == pytest.approx(fluid, rel=0.02)


def test_typical_well_against_mills_hand_estimate(full):
    """4,000 ft of 7/8 in rods, 1.75 in plunger, 6.4 SPM, 100 in: PPRL = W_rf + F_o + W_r a.

    Mills' rigid-rod estimate misses the rod string's elastic response to the fluid-load
    transfer and the rod friction: the model's peak is 14 % above it and its minimum 21 %
    below (docs/pump.md).  This test pins those figures so that a change shows.
    """
    w = full.well
    peak, low = hand_estimate(w)
    wr = w.rods.weight
    alpha = (50 * IN) * (2 * math.pi * 6.4 / 60) ** 2 / 9.80665  # field form S N^2 / 70471.2
    assert alpha == pytest.approx(100 * 6.4**2 / 70471.2, rel=1e-3)  # (g = 32.2 ft/s^2 there)
    wrf = wr * (1 - 900 / w.rods.density)
    fo = (900 * 9.80665 * 4000 * FT - 500 * PSI) * math.pi * (1.75 * IN) ** 2 / 4
    assert peak == pytest.approx(wrf + fo + wr * alpha, rel=1e-12)
    assert peak / LBF == pytest.approx(10273, abs=2)
    assert low / LBF == pytest.approx(6770, abs=2)
    assert full.surface_load.max() / peak - 1 == pytest.approx(0.142, abs=0.01)
    assert full.surface_load.min() / low - 1 == pytest.approx(-0.214, abs=0.01)


def _rod_wave_loads_field_units(*, depth_ft, rod_in, stroke_in, spm, fo_lbf, c, sg):
    """Mills plus the rod-wave term, by hand in oilfield units (lbf, ft, s, psi).

    Steel 30.5e6 psi and 490 lb/ft^3; g = 32.174 ft/s^2.  The plunger is held while the
    rods stretch by F_o L / (E A); harmonic motion reaches that stretch at theta_r; the
    rods' velocity deficit (v_r at the top, 0 at the pump) reaches the polished rod as a
    stress wave of Z v_r one transit L/a later (Z = E A / a), attenuated by exp(-c tau/2)
    and on top of the rod inertia W_r alpha cos(theta) and the viscous drag c W_r/g v.
    """
    e_psi, gamma, g = 30.5e6, 490.0, 32.174
    area = math.pi * rod_in**2 / 4  # in^2
    wr = gamma * area / 144 * depth_ft  # lbf
    wrf = wr * (1 - 62.428 * sg / gamma)  # 62.428 lb/ft^3 of water
    a = math.sqrt(e_psi * 144 * g / gamma)  # ft/s
    z = e_psi * area / a  # lbf s/ft
    omega = 2 * math.pi * spm / 60
    half = stroke_in / 2 / 12  # ft
    stretch = fo_lbf * depth_ft / (e_psi * area)  # ft
    theta_r = math.acos(1 - stretch / half)
    v_r = half * omega * math.sin(theta_r)  # ft/s
    tau = depth_ft / a
    theta_p = theta_r + omega * tau
    inertia = wr * half * omega**2 / g * math.cos(theta_p)
    drag = c * wr / g * half * omega * math.sin(theta_p)
    dyn = inertia + drag + z * v_r * math.exp(-c * tau / 2)
    return wrf + fo_lbf + dyn, wrf - dyn


def test_typical_well_against_the_rod_wave_hand_estimate(full):
    """The Done-when point: 4,000 ft of 7/8 in rods, 1.75 in plunger, 6.4 SPM, 100 in.

    Hand estimate: rod weight in fluid + fluid load +- the dynamic term, the dynamic term
    being Mills' rigid-rod inertia plus the rods' wave term (above; docs/pump.md).  The
    model's peak and minimum are within 2 % of it (measured +0.1 % / -0.9 %), where Mills
    alone is 12.7 % / 27.6 % off; the package's ``wave_pprl`` is the same algebra in SI.
    """
    w = full.well
    fo = (w.discharge_pressure - w.intake_pressure) * w.plunger_area / LBF
    assert fo == pytest.approx((0.9 * 0.433 * 4000 - 500) * math.pi * 1.75**2 / 4, rel=2e-3)
    peak, low = _rod_wave_loads_field_units(depth_ft=4000, rod_in=0.875, stroke_in=100,
                                            spm=6.4, fo_lbf=fo, c=w.damping, sg=0.9)
    assert full.surface_load.max() / LBF == pytest.approx(peak, rel=0.02)
    assert full.surface_load.min() / LBF == pytest.approx(low, rel=0.02)
    h = well_hand_estimate(w)
    assert h.wave_pprl / LBF == pytest.approx(peak, rel=2e-3)
    assert h.wave_mprl / LBF == pytest.approx(low, rel=2e-3)


@pytest.mark.parametrize("depth_ft, spm", [(2000, 6.4), (4000, 2), (4000, 10), (6000, 6.4),
                                           (8000, 8)])
def test_the_rod_wave_estimate_holds_over_the_field_range(depth_ft, spm):
    """Across depths and speeds (N/N_o 0.03-0.26) the model stays within 2.5 % (peak) and
    4 % (minimum) of the rod-wave hand estimate, while Mills' rigid-rod estimate misses the
    peak by 4-17 % and the minimum by 7-56 %: the elastic term is what the card is made of.
    Where it does not hold (measured, left out of this test): a shallow well pumped fast,
    2,000 ft at 10 and 12 SPM, where the minimum load is small and the ringing left by the
    pick-up itself counts, misses the minimum by -3.9 % and -11 %."""
    area = math.pi * (1.75 * IN) ** 2 / 4
    w = example_well(spm=spm, chamber_volume=1.2 * area * 100 * IN,
                     rods=bar_rods(length=depth_ft * FT, diameter=0.875 * IN, segments=20))
    card = predict_card(w, steps=1000)
    fo = (w.discharge_pressure - w.intake_pressure) * w.plunger_area / LBF
    peak, low = _rod_wave_loads_field_units(depth_ft=depth_ft, rod_in=0.875, stroke_in=100,
                                            spm=spm, fo_lbf=fo, c=w.damping, sg=0.9)
    assert card.surface_load.max() / LBF == pytest.approx(peak, rel=0.025)
    assert card.surface_load.min() / LBF == pytest.approx(low, rel=0.04)
    mills_peak, mills_low = hand_estimate(w)
    assert abs(mills_peak / card.surface_load.max() - 1) > 0.035
    assert abs(mills_low / card.surface_load.min() - 1) > 0.06


def test_the_rod_wave_estimate_of_a_crank_uses_the_crank_motion():
    """Given the motion as a function, the estimate finds the release instants by root
    finding: with harmonic motion written out here it is the default (harmonic) estimate,
    which the typical-well test checks against the closed form by hand; with a crank
    (x = S/2 (1 - cos) + S/(2r) (1 - sqrt(1 - r^2 sin^2)), written out here too) the
    model's peak and minimum are within 2 % of it at 4 and 6.4 SPM (measured 0.5-1.6 %)."""
    from ve_circuits.pump.handcalc import hand_estimate as classical

    w = example_well()
    rods = w.rods
    fo = (w.discharge_pressure - w.intake_pressure) * w.plunger_area
    base = dict(rod_length=rods.length, rod_area=rods.area, rod_modulus=rods.modulus,
                rod_density=rods.density, fluid_density=w.fluid_density, fluid_load=fo,
                stroke=w.stroke, damping=w.damping)
    half = w.stroke / 2

    def harmonic(spm):
        om = 2 * math.pi * spm / 60
        return lambda t: (half * (1 - math.cos(om * t)), half * om * math.sin(om * t),
                          half * om**2 * math.cos(om * t))

    closed = classical(**base, spm=6.4)
    general = classical(**base, spm=6.4, motion=harmonic(6.4))
    assert general.wave_pprl == pytest.approx(closed.wave_pprl, rel=1e-9)
    assert general.wave_mprl == pytest.approx(closed.wave_mprl, rel=1e-9)

    r = w.crank_ratio

    def crank(spm):
        om = 2 * math.pi * spm / 60

        def x(t):
            return (half * (1 - math.cos(om * t))
                    + half / r * (1 - math.sqrt(1 - (r * math.sin(om * t)) ** 2)))

        def motion(t, h=1e-5):  # derivatives by central differences of the hand formula
            return x(t), (x(t + h) - x(t - h)) / (2 * h), (x(t + h) - 2 * x(t) + x(t - h)) / h**2
        return motion

    for spm in (4.0, 6.4):
        h = classical(**base, spm=spm, motion=crank(spm))
        card = predict_card(example_well(spm=spm, motion="crank"), steps=1000)
        assert card.surface_load.max() == pytest.approx(h.wave_pprl, rel=0.02)
        assert card.surface_load.min() == pytest.approx(h.wave_mprl, rel=0.02)
    with pytest.raises(ValueError, match="does not pass"):
        classical(**base, spm=6.4, motion=lambda t: (0.0, 0.0, 0.0))


def test_the_rod_wave_estimate_at_its_edges():
    """No fluid load and no damping: Mills' estimate, but for the inertia's phase, which moves
    by omega L / a (a cosine: second order).  A fluid load that stretches the rods by more
    than the stroke: no estimate (NaN) and the notes say why.  Negative damping: refused."""
    from ve_circuits.pump.handcalc import hand_estimate as classical

    rods = example_well().rods
    base = dict(rod_length=rods.length, rod_area=rods.area, rod_modulus=rods.modulus,
                rod_density=rods.density, fluid_density=900.0, stroke=100 * IN, spm=6.4)
    h = classical(**base, fluid_load=1e-12, damping=0.0)  # (Z v_r grows as sqrt(F_o))
    phase = 2 * math.pi * 6.4 / 60 * rods.length / math.sqrt(rods.modulus / rods.density)
    inertia = h.rod_weight * h.alpha
    assert h.wave_pprl - h.pprl == pytest.approx(inertia * (math.cos(phase) - 1), rel=1e-4)
    assert h.wave_mprl - h.mprl == pytest.approx(-inertia * (math.cos(phase) - 1), rel=1e-4)
    # stretch F_o L / (E A) = 101 in > 100 in stroke
    heavy = 101 * IN * rods.modulus * rods.area / rods.length
    h = classical(**base, fluid_load=heavy, damping=0.4)
    assert math.isnan(h.wave_pprl) and math.isnan(h.wave_mprl)
    assert "plunger would not move" in h.notes
    with pytest.raises(ValueError, match="damping must be"):
        classical(**base, fluid_load=1000.0, damping=-0.1)


@pytest.mark.parametrize("change", [{}, {"intake_pressure": 10 * PSI}, {"gas_fraction": 0.2},
                                    {"tv_leak_resistance": 1e10}, {"motion": "crank"}])
def test_energy_per_stroke_balances(change):
    """At periodic steady state the energy stored in the rods returns to its start, so the
    polished rod's work (the surface card's area) is the work done on the plunger (the pump
    card's area) plus what the rods' damping dissipates -- for every card shape.  The sums
    are trapezoidal on the grid: at 1000 steps the balance closes to 3.6e-6 (full pump) and
    1.2e-4 (fluid pound: the impact falls between grid points), and it converges -- the
    pound's 2.6e-5, 4.1e-6, 1.4e-7 at 2000, 4000, 8000 steps (checked here at 4000)."""
    from ve_circuits.pump.predict import card_energy

    card = predict_card(example_well(**change), steps=1000)
    e = card_energy(card)
    assert abs(e.imbalance) < 2e-4
    if change.get("intake_pressure"):
        finer = card_energy(predict_card(example_well(**change), steps=4000))
        assert abs(finer.imbalance) < abs(e.imbalance) / 10
    assert e.rod_dissipation > 0 and e.surface_work > e.pump_work > 0
    # and the surface work is the area inside the surface card, by the shoelace formula
    x, f = card.surface_position, card.surface_load
    area = 0.5 * abs(np.dot(x, np.roll(f, -1)) - np.dot(f, np.roll(x, -1)))
    assert e.surface_work == pytest.approx(area, rel=2e-3)


def test_pump_work_of_a_full_pump_is_about_the_fluid_load_times_the_plunger_stroke(full):
    """A full pump's card is nearly the rectangle F_o x S_p; the valves' and the intake's
    pressure drops (some 100 psi on 1061 psi) make it larger, not smaller."""
    from ve_circuits.pump.predict import card_energy

    w = full.well
    rectangle = (w.discharge_pressure - w.intake_pressure) * w.plunger_area * \
        full.pump_position.max()
    e = card_energy(full)
    assert 1.0 < e.pump_work / rectangle < 1.15


def test_grid_refinement_does_not_change_the_card(full):
    fine = predict_card(example_well(), steps=4000)
    np.testing.assert_allclose(fine.surface_load[::4], full.surface_load, rtol=2e-4)
    assert len(fine.response.events) == len(full.response.events) == 4


def _event(card, name, on):
    return [e.time for e in card.response.events if e.name == name and e.on == on]


def test_four_textbook_shapes_each_from_one_input(full):
    pound = predict_card(example_well(intake_pressure=10 * PSI), steps=2000)
    gas = predict_card(example_well(gas_fraction=0.2), steps=1000)
    leak = predict_card(example_well(tv_leak_resistance=1e10), steps=1000)
    half = full.well.period / 2
    # full pump: no void; the travelling valve opens within 5 % of the downstroke
    assert not _event(full, "void", True)
    tv_open = _event(full, "travelling valve", True)[0]
    assert np.interp(tv_open, full.t, full.pump_position) > 0.9 * full.pump_position.max()
    # fluid pound: a void forms on the upstroke; the load stays on the plunger well into the
    # downstroke and then drops within a few hundredths of the stroke
    assert _event(pound, "void", True)
    opened = _event(pound, "travelling valve", True)[0]
    where = np.interp(opened, pound.t, pound.pump_position) / pound.pump_position.max()
    assert opened > half and 0.3 < where < 0.8
    # gas interference (a gas chamber, tests/pump/test_gas_chamber.py): the standing valve
    # opens only after the dead volume's gas has expanded, and the travelling valve only
    # after the chamber's gas has been compressed -- both later than the full pump's
    gas_sv = np.interp(_event(gas, "standing valve", True)[0], gas.t, gas.pump_position)
    full_sv = np.interp(_event(full, "standing valve", True)[0], full.t, full.pump_position)
    assert gas_sv > full_sv + 2 * IN
    gas_open = _event(gas, "travelling valve", True)[0]
    assert np.interp(gas_open, gas.t, gas.pump_position) < 0.9 * gas.pump_position.max()
    # leaking travelling valve: the standing valve shuts well before the top of the stroke
    assert _event(leak, "standing valve", False)[0] < _event(full, "standing valve", False)[0] - 0.5


def test_crank_motion_is_a_slider_crank():
    w = example_well(motion="crank")
    x = polished_rod_position(w, np.array([0.0, w.period / 2]))
    assert x[0] == pytest.approx(0.0) and x[1] == pytest.approx(100 * IN)


@pytest.mark.parametrize(("change", "words"), [
    (dict(plunger_diameter=0.0), "plunger_diameter must be > 0"),
    (dict(plunger_diameter=-1.0), "plunger_diameter must be > 0"),
    (dict(clearance=1.75 * IN), "clearance >= radius"),
    (dict(gas_fraction=1.0), "free-gas fraction"),
    (dict(motion="sine"), "motion"),
    # unit slips: a plunger in metres read as inches, a stroke of 1e300 or 1e-300
    (dict(plunger_diameter=30 * IN), r"plunger diameter 30 in \(762 mm\) is not a pump's"),
    (dict(plunger_diameter=1e300), "plunger diameter 3.937e\\+301 in"),
    (dict(stroke=1e-300), "stroke 3.937e-299 in"),
    (dict(stroke=1500 * IN), r"stroke 1,500 in \(3.81e\+04 mm\) is not a pump's: expected 1 to "
                             "1,200 in"),
])
def test_bad_wells_are_refused(change, words):
    with pytest.raises(ValueError, match=words):
        predict_card(example_well(**change), steps=100)


@pytest.mark.slow
def test_cli_predict_prints_loads_beside_the_hand_estimate(tmp_path, cli):
    png = tmp_path / "card.png"
    run = cli("predict", "--steps", "1000", "--plot", str(png))
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert ("peak polished-rod load 11768 lbf (hand: Mills rigid rods 10274 lbf, with the "
            "rod-wave term 11783 lbf)") in out
    assert "rod-wave term within its checked range" in out
    assert "polished-rod power 4.96 hp" in out and "to the pump 4.23 hp" in out
    assert "= 94.6 in)" in out and "N/No 0.105" in out and "OUTSIDE their range" in out
    # 9.375 s / 1000 steps; 20 segments of 200 ft at 16,300 ft/s: the fastest mode ~37 ms
    assert "grid: 1000 steps per stroke (9.38 ms each)" in out and "does not resolve" not in out
    assert png.stat().st_size > 10_000
    again = cli("predict", "--steps", "1000", "--plot", str(png))
    assert again.returncode == 2 and "--force" in again.stderr


def test_cli_predict_says_when_a_hand_estimate_does_not_exist(capsys):
    """10,000 ft of 7/8 in rods on a 30 in stroke: the fluid load F_o = (0.9 * 0.433 * 10000
    - 500 psi) * 2.405 in^2 = 8,170 lbf stretches the rods by F_o L / (E A) = 8170 * 120000 /
    (30.5e6 * 0.6013) = 53.5 in, more than the stroke; no rod-wave estimate and no hand
    plunger stroke, said in words, not 'nan'."""
    from ve_circuits.cli.app import main

    assert main(["predict", "--steps", "300", "--depth", "10000ft", "--stroke", "30in"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out
    assert "with the rod-wave term none (see the notes below)" in out
    assert "none: the stretch exceeds stroke plus overtravel" in out
    assert "plunger would not move" in out


@pytest.mark.parametrize(("args", "words"), [
    (["--plunger", "0in"], "plunger diameter 0 in (0 mm) is not a pump's"),
    (["--clearance", "2in"], "argument --clearance"),  # past the leakage model's 0.5 in
    (["--plunger", "0.3in", "--clearance", "0.4in"], "clearance >= radius"),  # 0.2 > 0.15
    (["--gas", "1.5"], "--gas"),
    (["--depth", "4000"], "unit"),
])
def test_cli_predict_bad_input_exits_2(args, words, capsys):
    from ve_circuits.cli.app import main  # in-process: the subprocess path is tested above

    assert main(["predict", "--steps", "100", *args]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and words in err and "Traceback" not in err


def test_engine_reproduces_the_runge_kutta_card_in_the_repository():
    """netlists/data/cards/rodstring_20seg.csv was made by a hand-written RK4 loop (an
    independent integrator, g = 9.81); make_cards.py now builds the same well for the engine."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location(
        "make_cards", root / "netlists" / "data" / "cards" / "make_cards.py")
    make_cards = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_cards)
    t, pos, load = make_cards.rod_string_card()
    old = np.loadtxt(root / "netlists" / "data" / "cards" / "rodstring_20seg.csv",
                     delimiter=",", comments="#", skiprows=8)
    np.testing.assert_allclose(t, old[:, 0], atol=1e-6)
    np.testing.assert_allclose(pos / IN, old[:, 1], atol=1e-6)
    # The CSV was made with the older ladder (a whole segment mass at the bottom of each
    # spring, none at the polished rod); the engine now uses the rod-string generator's
    # lumping (half segments at the ends).  Same model otherwise: the mean load agrees to
    # 0.1 % of the range and the range to 2 %; pointwise the rod string's ringing after the
    # load transfer shifts in phase, by up to 6.2 % of the range.  With the old ladder
    # the two integrators agreed to 0.16 % (11 lbf).  Against the continuum the engine is
    # the closer of the two (1.6 % against 5.9 %: tests/pump/test_rod_wave.py).
    diff = load / LBF - old[:, 2]
    assert abs(diff.mean()) < 0.001 * np.ptp(old[:, 2])
    assert np.ptp(load / LBF) == pytest.approx(np.ptp(old[:, 2]), rel=0.02)
    assert np.max(np.abs(diff)) < 0.065 * np.ptp(old[:, 2])


def _taper_86(segments):
    from ve_circuits.pump.predict import TaperedRods
    from ve_circuits.wells.rodstring import rod_string

    string = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield",
                        fluid_sg=0.9)
    return TaperedRods(string, segments=segments)


def test_a_taper_of_identical_sections_is_the_single_taper_string():
    """Two 2,000 ft sections of 7/8 in, 10 cells each, lump exactly as 4,000 ft in 20."""
    from ve_circuits.pump.predict import TaperedRods
    from ve_circuits.wells.rodstring import rod_string

    w = example_well()
    r = w.rods
    string = rod_string([{"diameter": r.diameter, "length": r.length / 2, "modulus": r.modulus,
                          "density": r.density}] * 2, units="si", fluid_sg=0.9)
    tapered = predict_card(replace(w, rods=TaperedRods(string, segments=10)), steps=500)
    single = predict_card(w, steps=500)
    np.testing.assert_allclose(tapered.surface_load, single.surface_load, rtol=1e-9)


def test_tapered_string_obeys_the_mean_load_law_and_the_quasi_static_hand_values():
    """API 86 taper (1 in 1,200 ft, 7/8 in 1,400 ft, 3/4 in 1,900 ft), 1.75 in pump, 100 in.
    Mean polished-rod load = the rods' weight in fluid + the mean pump load (periodic steady
    state); at 1 SPM the loads are Mills' within 4 % and the plunger stroke is the stroke
    less the tapers' stretch F_o sum(L_i / (E A_i)) within 0.5 in -- all by hand here."""
    rods = _taper_86(segments=8)
    w = example_well(rods=rods, spm=1.0)
    card = predict_card(w, steps=1000)
    areas = [math.pi * d**2 / 4 for d in (1.0, 0.875, 0.75)]  # in^2
    lengths = (1200, 1400, 1900)  # ft
    # API weights with couplings (1 in 2.904, 7/8 in 2.224, 3/4 in 1.634 lb/ft)
    wr = sum(w * L for w, L in zip((2.904, 2.224, 1.634), lengths, strict=True)) * LBF  # N
    wrf = wr * (1 - 900 / w.rods.density)
    mean = np.trapezoid(card.surface_load - card.pump_load, card.t) / w.period
    assert mean == pytest.approx(wrf, rel=1e-4)
    fo = (w.discharge_pressure - w.intake_pressure) * w.plunger_area
    alpha = 100 * 1.0**2 / 70471.2
    assert card.surface_load.max() == pytest.approx(wrf + fo + wr * alpha, rel=0.04)
    assert card.surface_load.min() == pytest.approx(wrf - wr * alpha, rel=0.04)
    stretch = fo / LBF * sum(12 * L / (30.5e6 * a) for a, L in zip(areas, lengths, strict=True))
    assert card.pump_position.max() / IN == pytest.approx(100 - stretch, abs=0.5)
    with pytest.raises(ValueError, match="single-taper"):
        well_hand_estimate(w)


@pytest.mark.slow
def test_cli_predict_takes_a_tapered_string_from_a_rods_file(tmp_path, cli):
    from pathlib import Path

    rods = Path(__file__).resolve().parents[2] / "netlists" / "data" / "rods" / "taper_86.toml"
    run = cli("predict", "--rods", str(rods), "--steps", "500")
    assert run.returncode == 0, run.stderr
    assert "4500 ft of rods (1 in steel, 1200 ft; 7/8 in steel, 1400 ft; 3/4 in steel, " \
        "1900 ft; 7 segments per taper)" in run.stdout
    assert "fluid 999 kg/m^3" in run.stdout and "no hand estimates" in run.stdout
    both = cli("predict", "--rods", str(rods), "--rod", "0.875in")
    assert both.returncode == 2 and "drop --depth and --rod" in both.stderr
    missing = cli("predict", "--rods", str(tmp_path / "none.toml"))
    assert missing.returncode == 2 and "none.toml" in missing.stderr
    assert "Traceback" not in both.stderr + missing.stderr


def test_rod_ladder_is_the_rod_string_generators_lumping():
    """The ladder the predicted card uses, built from the sections, is the netlist the
    rodstring command writes (parsed back by the netlist parser: another path), to the
    netlist's 12 digits; a taper of API sizes, couplings included."""
    import itertools

    from ve_circuits.netlist.parser import parse_netlist
    from ve_circuits.pump.predict import TaperedRods, rod_ladder
    from ve_circuits.wells.line import Damping
    from ve_circuits.wells.rodstring import rod_string, rodstring_netlist

    string = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)], units="oilfield",
                        fluid_sg=1.0)
    lad = rod_ladder(TaperedRods(string, segments=3), damping=0.4)
    net = parse_netlist(rodstring_netlist(string, segments=3, damping=Damping("viscous", c=0.4))
                        + "X1 pr pump rodstring\n.end\n", source="<test>")
    nodes = ["pr", *(f"x1.n{i}" for i in range(1, 9)), "pump"]
    mass = {e.nodes[0]: float(e.value) for e in net.elements if e.kind.letter == "M"}
    dash = {e.nodes[0]: float(e.value) for e in net.elements if e.kind.letter == "D"}
    spring = {e.nodes: float(e.value) for e in net.elements if e.kind.letter == "K"}
    np.testing.assert_allclose(lad.masses, [mass[n] for n in nodes[1:]], rtol=1e-11)
    np.testing.assert_allclose(lad.springs, [spring[p] for p in itertools.pairwise(nodes)],
                               rtol=1e-11)
    np.testing.assert_allclose(lad.damping, [dash[n] for n in nodes[1:]], rtol=1e-11)
    assert lad.top_mass == pytest.approx(mass["pr"], rel=1e-11)
    # the total is the string's mass with couplings: sum of w L / g
    total = (1200 * 2.904 + 1400 * 2.224 + 1900 * 1.634) * LBF / 9.80665
    assert lad.masses.sum() + lad.top_mass == pytest.approx(total, rel=1e-12)


def test_the_fastest_rod_mode_of_a_two_mass_ladder_is_the_hand_eigenvalue():
    # masses m1, m2 under springs k1 (polished rod - node 1) and k2 (node 1 - node 2):
    # omega^2 are the eigenvalues of M^-1 K, K = [[k1 + k2, -k2], [-k2, k2]]
    m1, m2, k1, k2 = 3.0, 2.0, 500.0, 700.0
    a, b, c = k1 + k2, -k2, k2
    tr, det = a / m1 + c / m2, (a * c - b * b) / (m1 * m2)
    fastest = (tr + math.sqrt(tr * tr - 4 * det)) / 2
    lad = RodLadder(np.array([m1, m2]), np.array([k1, k2]), np.zeros(2), 1.0, 0.0)
    assert fastest_rod_period(lad) == pytest.approx(2 * math.pi / math.sqrt(fastest), rel=1e-12)


def test_a_coarse_grid_for_many_segments_is_flagged(cli):
    # 30 segments of 133 ft: a uniform chain's fastest mode is about 2 c / h = 2 * 16,300
    # ft/s / 133 ft ~ 245 rad/s, a period near 25.7 ms, under one 31.2 ms step of 300
    run = cli("predict", "--segments", "30", "--steps", "300")
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stdout.splitlines() if x.strip().startswith("grid:"))
    period = float(line.split("period of ")[1].split(" ms")[0])
    assert 22.0 < period < 28.0 and "the grid does not resolve it" in line


def _fiberglass_over_sinkers(fluid_sg: float):
    """3,500 ft of 1 in fiberglass (7.2e6 psi, 2,500 kg/m^3) over 500 ft of 1 1/2 in steel
    sinker bars: a combination string, two materials."""
    from ve_circuits.wells.rodstring import rod_string

    return rod_string([{"diameter": 1.0, "length": 3500, "material": "fiberglass"},
                       {"size": "1 1/2", "sinker": True, "length": 500}], units="oilfield",
                      fluid_sg=fluid_sg)


def test_a_combination_string_obeys_the_mean_load_law_with_each_material_buoyed():
    """Mean polished-rod load less mean pump load = each taper's weight in the fluid, each
    buoyed by its own material: ``g sum rho_i A_i L_i (1 - rho_f / rho_i)``, by hand (the
    fiberglass keeps 64 % of its weight in a 900 kg/m^3 fluid, the steel 89 %)."""
    from ve_circuits.pump.predict import TaperedRods

    w = example_well(rods=TaperedRods(_fiberglass_over_sinkers(0.9), segments=10))
    card = predict_card(w, steps=1000)
    a1, a2 = math.pi * (1.0 * IN) ** 2 / 4, math.pi * (1.5 * IN) ** 2 / 4
    steel = 490 * 0.45359237 / FT**3
    hand = 9.80665 * (2500 * a1 * 3500 * FT * (1 - 900 / 2500)
                      + steel * a2 * 500 * FT * (1 - 900 / steel))
    mean = np.trapezoid(card.surface_load - card.pump_load, card.t) / w.period
    assert mean == pytest.approx(hand, rel=1e-4)
    with pytest.raises(ValueError, match="different densities"):
        _ = w.rods.density  # no one density buoys both


def test_a_combination_strings_predicted_card_is_gibbs_pump_card_of_its_surface_card():
    """An independent model: Gibbs' continuous wave equation, section by section, takes the
    predicted surface card down the same fiberglass-over-steel string; its pump card is
    the lumped ladder's to 2 % of the load range at the median sample (the corners ring
    in its 30 harmonics), the plunger stroke to 0.2 % and the mean pump load to 0.05 %."""
    from types import SimpleNamespace

    from ve_circuits.pump.predict import TaperedRods
    from ve_circuits.wells.downhole import downhole_card
    from ve_circuits.wells.line import Damping
    from ve_circuits.wells.rodstring import WATER

    w = example_well(rods=TaperedRods(_fiberglass_over_sinkers(0.9), segments=20))
    card = predict_card(w, steps=1000)
    surface = SimpleNamespace(t=card.t, position=card.surface_position,
                              load=card.surface_load, period=w.period)
    dh = downhole_card(surface, _fiberglass_over_sinkers(w.fluid_density / WATER),
                       damping=Damping("viscous", c=w.damping), harmonics=30)
    span = np.ptp(card.pump_load)
    assert np.median(np.abs(dh.pump_load[:-1] - card.pump_load[:-1])) < 0.02 * span
    assert dh.pump_stroke == pytest.approx(np.ptp(card.pump_position), rel=2e-3)
    assert np.mean(dh.pump_load[:-1]) == pytest.approx(np.mean(card.pump_load[:-1]),
                                                       rel=5e-4)


def test_cli_predict_takes_a_fiberglass_combination_string(cli):
    from pathlib import Path

    rods = Path(__file__).resolve().parents[2] / "netlists" / "data" / "rods" / \
        "fiberglass_combo.toml"
    run = cli("predict", "--rods", str(rods), "--steps", "400")
    assert run.returncode == 0, run.stderr
    assert "1 in fiberglass, 3500 ft; 1.5 in steel, 500 ft" in run.stdout
    assert "verdict: plausible" in run.stdout and "Traceback" not in run.stderr


@pytest.mark.parametrize("change", [dict(plunger_diameter=1e300), dict(plunger_diameter=1e-300),
                                    dict(stroke=1e300), dict(stroke=0.5 * IN)])
def test_resizing_refuses_a_unit_slip_before_sizing_the_chamber_from_it(change):
    # the chamber is 1.2 x the swept volume: a 1e300 m plunger overflowed it before
    with pytest.raises(AnalysisError, match="is not a pump's"):
        resized_well(example_well(), **change)


def test_the_bounds_hold_the_field_sizes():
    # API pumps 1-1/16 to 3-3/4 in, tubing pumps to 4-3/4 in; beam strokes 16-240 in,
    # long-stroke units to 360 in and more: every one is a pump
    for d in (1.0625, 1.25, 2.75, 3.75, 4.75):
        for stroke in (16, 54, 100, 168, 240, 306, 360):
            check_pump_size(plunger_diameter=d * IN, stroke=stroke * IN)
