"""The pumping unit: four-bar kinematics against an independent solution, torque, balance.

The independent solution (written here, not the package's): the vector loop
``O + R e(phi) + P (cos g, sin g) - C (cos b, sin b) = 0`` solved by Newton's method
for the pitman angle ``g`` and the equalizer angle ``b``; velocities and
accelerations from the differentiated loop (two 2x2 linear systems per angle);
the torque factor also by the classical closed form ``A R sin(alpha) / (C sin(beta))``.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from ve_circuits.unit import (
    LinkageMotion,
    PumpingUnit,
    UnitError,
    beam_angle,
    example_unit,
    polished_rod,
    torque_factor,
    unit_from_table,
    unit_stroke,
)
from ve_circuits.unit.torque import (
    counterbalance_basis,
    counterbalance_from_effect,
    torque_analysis,
)
from ve_circuits.units import IN, LBF

CONVENTIONAL = example_unit()
#: a class III unit with Mark II-like proportions (illustrative dimensions, in)
MARK_II = PumpingUnit(geometry="M", A=210 * IN, C=120.5 * IN, I=120 * IN, K=179 * IN,
                      P=148.5 * IN, R=47 * IN, tau=math.radians(-24), rotation="CCW")
AIR = replace(MARK_II, geometry="A", tau=0.0)
BEAM = replace(CONVENTIONAL, geometry="B")
UNITS = {"conventional CW": CONVENTIONAL, "conventional CCW": replace(CONVENTIONAL,
         rotation="CCW"), "Mark II CCW": MARK_II, "air-balanced CW": replace(AIR,
         rotation="CW"), "beam-balanced": BEAM}


def newton_loop(u: PumpingUnit, theta: float) -> tuple[float, float, float]:
    """(beam angle psi, d psi/d theta, d2 psi/d theta2) by Newton on the vector loop."""
    side = -1 if u.geometry in "CB" else 1
    ox, oy = side * u.I, -math.sqrt(u.K**2 - u.I**2)
    sign = 1 if u.rotation == "CW" else -1
    phi = sign * theta
    qx, qy = ox + u.R * math.sin(phi), oy + u.R * math.cos(phi)
    b = math.pi if side == -1 else 0.0  # beam level: the equalizer at the rear / front
    g = math.pi / 2  # the pitman up
    for _ in range(60):
        r = np.array([qx + u.P * math.cos(g) - u.C * math.cos(b),
                      qy + u.P * math.sin(g) - u.C * math.sin(b)])
        jac = np.array([[-u.P * math.sin(g), u.C * math.sin(b)],
                        [u.P * math.cos(g), -u.C * math.cos(b)]])
        step = np.linalg.solve(jac, -r)
        g, b = g + step[0], b + step[1]
        if np.max(np.abs(step)) < 1e-15:
            break
    # velocity loop: R phi' e'(phi) + P g' (-sin g, cos g) - C b' (-sin b, cos b) = 0
    dq = sign * u.R * np.array([math.cos(phi), -math.sin(phi)])
    jac = np.array([[-u.P * math.sin(g), u.C * math.sin(b)],
                    [u.P * math.cos(g), -u.C * math.cos(b)]])
    dg, db = np.linalg.solve(jac, -dq)
    # acceleration loop
    d2q = u.R * np.array([-math.sin(phi), -math.cos(phi)])
    rest = (d2q - u.P * dg**2 * np.array([math.cos(g), math.sin(g)])
            + u.C * db**2 * np.array([math.cos(b), math.sin(b)]))
    _, d2b = np.linalg.solve(jac, -rest)
    psi = b + math.pi if side == -1 else b
    psi = (psi + math.pi) % (2 * math.pi) - math.pi
    return psi, db, d2b


def classical_tf(u: PumpingUnit, theta: float) -> float:
    """|TF| = A R sin(alpha) / (C sin(beta)): alpha crank-pitman, beta pitman-beam angles."""
    side = -1 if u.geometry in "CB" else 1
    ox, oy = side * u.I, -math.sqrt(u.K**2 - u.I**2)
    phi = (1 if u.rotation == "CW" else -1) * theta
    q = np.array([ox + u.R * math.sin(phi), oy + u.R * math.cos(phi)])
    psi, _, _ = newton_loop(u, theta)
    b = psi - math.pi if side == -1 else psi
    e = u.C * np.array([math.cos(b), math.sin(b)])
    crank, pitman, beam = q - np.array([ox, oy]), e - q, e

    def sin_between(a, c):
        return abs(a[0] * c[1] - a[1] * c[0]) / (np.linalg.norm(a) * np.linalg.norm(c))

    return u.A * u.R * sin_between(crank, pitman) / (u.C * sin_between(pitman, beam))


@pytest.mark.parametrize("name", list(UNITS))
def test_kinematics_match_newton_vector_loop(name):
    u = UNITS[name]
    theta = np.radians(np.arange(0.0, 360.0, 7.5))
    psi, d1, d2 = beam_angle(u, theta)
    ref = np.array([newton_loop(u, th) for th in theta])
    assert np.max(np.abs(psi - ref[:, 0])) < 1e-12
    assert np.max(np.abs(d1 - ref[:, 1])) < 1e-9 * np.max(np.abs(ref[:, 1]))
    assert np.max(np.abs(d2 - ref[:, 2])) < 1e-9 * np.max(np.abs(ref[:, 2]))
    tf = torque_factor(u, theta)
    classical = np.array([classical_tf(u, th) for th in theta])
    assert np.max(np.abs(np.abs(tf) - classical)) < 1e-9 * np.max(classical)


@pytest.mark.parametrize("name", list(UNITS))
def test_stroke_ends_and_motion_protocol(name):
    u = UNITS[name]
    k = unit_stroke(u)
    assert abs(newton_loop(u, k.theta_bottom)[1]) < 1e-9
    assert abs(newton_loop(u, k.theta_top)[1]) < 1e-9
    grid = np.radians(np.linspace(0, 360, 20001))
    psi = np.array([newton_loop(u, th)[0] for th in grid[::50]])
    assert k.stroke == pytest.approx(u.A * (psi.max() - psi.min()), rel=1e-4)
    m = LinkageMotion(u)
    p = np.linspace(0, 1, 101)
    x, tf, dtf = polished_rod(u, m.theta(p))
    assert np.allclose(m.fraction(p) * k.stroke, x, atol=1e-12)
    d1, d2 = m.derivatives(p)
    assert np.allclose(d1 * k.stroke / (2 * math.pi), tf, rtol=1e-12, atol=1e-14)
    assert np.allclose(d2 * k.stroke / (2 * math.pi) ** 2, dtf, rtol=1e-12, atol=1e-14)


def test_the_example_is_a_86_in_unit_and_mirrors_under_rotation():
    assert unit_stroke(CONVENTIONAL).stroke / IN == pytest.approx(86.0, abs=0.05)
    ccw = replace(CONVENTIONAL, rotation="CCW")
    # seen from the other side, CCW is a mirror: TF(theta) CW = TF(-theta) CCW ... of
    # the mirrored unit, i.e. the same unit turned the other way: TF_ccw(theta) =
    # -TF_cw(-theta)
    th = np.radians(np.arange(0, 360, 10.0))
    assert np.allclose(torque_factor(ccw, th), -torque_factor(CONVENTIONAL, -th), atol=1e-12)


def table(**changes):
    base = {"geometry": "conventional", "A": "111in", "C": "96.05in", "I": "96in",
            "K": "149in", "P": "114in", "R": "36.2in", "gearbox_rating": "228in-klb",
            "structure_rating": "21300lbf", "stroke": "86in", "rotation": "CW",
            "structural_unbalance": "450lbf"}
    base.update(changes)
    return {k: v for k, v in base.items() if v is not None}


def test_unit_table_reads_the_example():
    u = unit_from_table(table(), source="w.toml")
    assert u == replace(CONVENTIONAL, designation="", source="w.toml")


@pytest.mark.parametrize(("changes", "words"), [
    ({"P": "30in"}, "cannot close"),
    ({"P": "400in"}, "cannot close"),
    ({"R": "160in"}, "R = 160"),
    ({"K": "90in"}, "K = 90"),
    ({"A": "111"}, "with a unit"),
    ({"A": "-5in"}, "positive"),
    ({"geometry": "hexagonal"}, "geometry"),
    ({"rotation": "up"}, "rotation"),
    ({"torque": "1in-klb"}, "unknown key"),
    ({"gearbox_rating": "228lbf"}, "gearbox_rating"),
    ({"K": None}, "needs K"),
])
def test_unit_table_refusals_name_the_key(changes, words):
    with pytest.raises(UnitError) as err:
        unit_from_table(table(**changes), source="w.toml")
    assert "w.toml" in str(err.value) and words in str(err.value)


def test_a_stroke_setting_the_geometry_does_not_give_is_refused():
    from ve_circuits.unit import check_stroke

    with pytest.raises(UnitError, match="geometry gives 86"):
        check_stroke(replace(CONVENTIONAL, stroke=100 * IN))


# ----------------------------------------------------------------------------------
# torque: a card with a known torque by construction
# ----------------------------------------------------------------------------------

M_CB = 400e3 * IN * LBF  # counterweight moment, 400 in-klb


@pytest.fixture(scope="module")
def predicted():
    """A predicted card of the example well driven by the example unit's linkage."""
    from ve_circuits.pump.predict import example_well, predict_card

    k = unit_stroke(CONVENTIONAL)
    well = example_well(motion=LinkageMotion(CONVENTIONAL), stroke=k.stroke, spm=7.0,
                        intake_pressure=300 * 6894.757)
    return predict_card(well, steps=720)


def card_of(t, x, f, period, *, timed):
    from ve_circuits.wells.cards import parse_card

    rows = zip(t[:-1], x[:-1], f[:-1], strict=True)
    if timed:
        body = "t,position,load\n" + "".join(
            f"{float(a)!r},{float(b) / IN!r},{float(c) / LBF!r}\n" for a, b, c in rows)
        return parse_card(f"# spm: {60 / period!r}\n" + body, source="timed.csv")
    body = "position,load\n" + "".join(
        f"{float(b) / IN!r},{float(c) / LBF!r}\n" for _, b, c in rows)
    return parse_card(f"# spm: {60 / period!r}\n" + body, source="by-position.csv",
                      kinematics=LinkageMotion(CONVENTIONAL))


@pytest.mark.parametrize("timed", [True, False])
def test_net_torque_recovered_from_a_card_of_known_torque(predicted, timed):
    card = card_of(predicted.t, predicted.surface_position, predicted.surface_load,
                   predicted.well.period, timed=timed)
    a = torque_analysis(card, CONVENTIONAL, counterbalance=M_CB)
    # by construction: the predicted card's sample k is at theta_b + 2 pi t_k / T
    k = unit_stroke(CONVENTIONAL)
    t = predicted.t[:-1]
    theta = k.theta_bottom + 2 * math.pi * t / predicted.well.period
    tf = np.array([CONVENTIONAL.A * newton_loop(CONVENTIONAL, th)[1] for th in theta])
    truth = tf * (predicted.surface_load[:-1] - CONVENTIONAL.structural_unbalance) \
        - M_CB * np.sin(theta)
    # the analysis's samples: in the card's order (the by-position card is rolled)
    truth_at = np.interp(np.mod(a.theta - k.theta_bottom, 2 * math.pi),
                         np.mod(theta - k.theta_bottom, 2 * math.pi), truth,
                         period=2 * math.pi)
    assert np.max(np.abs(a.net - truth_at)) < 0.01 * np.max(np.abs(truth))
    # energy: polished-rod work per stroke = closed integral of T_rod d theta
    assert a.rod_work == pytest.approx(card.work, rel=2e-3)


def test_optimal_counterbalance_by_brute_force(predicted):
    card = card_of(predicted.t, predicted.surface_position, predicted.surface_load,
                   predicted.well.period, timed=True)
    a = torque_analysis(card, CONVENTIONAL)
    basis = counterbalance_basis(CONVENTIONAL, a.theta)
    grid = np.linspace(0, 2 * a.optimal, 40001)
    peaks = np.array([np.max(np.abs(a.rod + c * basis)) for c in grid])
    best = grid[int(np.argmin(peaks))]
    assert a.optimal == pytest.approx(best, abs=2 * (grid[1] - grid[0]))
    assert a.optimal_peak == pytest.approx(peaks.min(), rel=1e-6)
    assert a.existing is None and a.peak == a.optimal_peak  # shown at the optimum, said
    assert any("no counterbalance given" in s for s in a.assumptions)
    # the equal-peaks counterbalance equalises the up and down peaks
    up = a.tf > 0
    net = a.rod + a.equal_peaks * basis
    assert np.max(net[up]) == pytest.approx(np.max(net[~up]), rel=1e-9)
    assert a.gearbox_loading == pytest.approx(a.peak / CONVENTIONAL.gearbox_rating)
    assert a.structure_loading == pytest.approx(card.load.max() / (21300 * LBF))


@pytest.mark.parametrize("unit", [CONVENTIONAL, MARK_II, AIR, BEAM])
def test_counterbalance_effect_holds_the_rods_at_90_degrees(unit):
    effect = 9000 * LBF
    c = counterbalance_from_effect(unit, effect)
    th = np.array([math.pi / 2])
    tf = unit.A * newton_loop(unit, math.pi / 2)[1]
    net = tf * (effect - unit.structural_unbalance) + c * counterbalance_basis(unit, th)[0]
    assert abs(net) < 1e-9 * abs(tf * effect)
    assert c > 0


def test_a_card_by_position_timed_by_the_unit_gives_the_timed_downhole_card(tmp_path):
    """Shipped card: predicted through the example unit (time column). Drop the time,
    re-time it by the linkage (and by the harmonic guess) and compare the pump cards."""
    from pathlib import Path

    from ve_circuits.wells.cards import read_card
    from ve_circuits.wells.downhole import downhole_card
    from ve_circuits.wells.line import parse_damping
    from ve_circuits.wells.wellfile import read_well

    data = Path(__file__).resolve().parents[2] / "netlists" / "data"
    well = read_well(data / "wells" / "example_unit.toml")
    unit = unit_from_table(well.unit, source="example_unit.toml")
    source = data / "cards" / "unit_example.csv"
    timed = read_card(source)
    lines = source.read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    rows = [ln.split(",") for ln in lines if ln[:1].isdigit()]
    by_position = tmp_path / "by_position.csv"
    by_position.write_text("\n".join(head) + "\nposition,load\n"
                           + "".join(f"{r[1]},{r[2]}\n" for r in rows))
    damping = parse_damping("viscous:0.4")
    ref = downhole_card(timed, well.rods, damping=damping)
    span = np.ptp(ref.pump_load)

    def errors(kinematics):
        card = read_card(by_position, kinematics=kinematics)
        dh = downhole_card(card, well.rods, damping=damping)
        gap = np.interp(ref.t, dh.t, dh.pump_load, period=ref.period) - ref.pump_load
        return np.max(np.abs(gap)) / span, np.sqrt(np.mean(gap**2)) / span

    linkage, harmonic = errors(LinkageMotion(unit)), errors("harmonic")
    assert linkage[0] < 0.005
    assert harmonic[0] > 0.03  # what the harmonic guess costs on this card
    # docs/unit.md states the three numbers: they are these, to the digits it gives
    root = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
    doc = " ".join((root / "docs" / "unit.md").read_text(encoding="utf-8").split())
    said = re.search(r"matches the timed one to \*\*([\d.]+) % of the pump-load range\*\*; the "
                     r"harmonic guess misses by ([\d.]+) % \(max; ([\d.]+) % rms\)", doc)
    assert said, "docs/unit.md's sentence on the card timed by the unit changed"
    for text, value in zip(said.groups(), (linkage[0], *harmonic), strict=True):
        digits = len(text.partition(".")[2])
        assert abs(100 * value - float(text)) <= 10.0 ** -digits, (text, 100 * value)


# ----------------------------------------------------------------------------------
# published geometries: the stroke against the closed-form swing of the rocker
# ----------------------------------------------------------------------------------

#: Guo, Lyons & Ghalambor, Petroleum Production Engineering (2007), Table 12.1
#: (conventional units, API dimensions in inches: A, C, I, P, H, G, longest crank hole)
GUO_TABLE_12_1 = {
    "C-114D-133-54": (72, 64, 64, 74.5, 116, 41, 24, 54),
    "C-P57D-76-54": (64, 51, 51, 64, 103, 39, 21, 54),
    "C-80D-109-48": (64, 56.05, 56, 65.63, 105, 37, 21, 48),
    "C-40D-76-48": (64, 48.17, 48, 57.5, 98.5, 37, 18, 48),
    "C-25D-67-30": (45, 36.22, 36, 49.5, 84.5, 31, 12, 30),
}


@pytest.mark.parametrize("name", list(GUO_TABLE_12_1))
def test_published_units_stroke_is_the_rockers_closed_form_swing(name):
    a, c, i, p, h, g, r, nominal = GUO_TABLE_12_1[name]
    k = math.hypot(i, h - g)
    unit = unit_from_table({"geometry": "C", "A": f"{a}in", "C": f"{c}in", "I": f"{i}in",
                            "H": f"{h}in", "G": f"{g}in", "P": f"{p}in", "R": f"{r}in",
                            "stroke": f"{nominal}in", "designation": name}, source=name)
    # the stroke ends are the two collinear positions of crank and pitman
    swing = (math.acos((c**2 + k**2 - (p + r) ** 2) / (2 * c * k))
             - math.acos((c**2 + k**2 - (p - r) ** 2) / (2 * c * k)))
    assert unit_stroke(unit).stroke / IN == pytest.approx(a * swing, rel=1e-10)
    # the nominal stroke is the API rating, a little under the exact arc
    assert 1.0 < unit_stroke(unit).stroke / IN / nominal < 1.05


# ----------------------------------------------------------------------------------
# power: closed forms on constructed torque curves
# ----------------------------------------------------------------------------------


def test_power_chain_and_cyclic_load_factor_closed_forms():
    from types import SimpleNamespace

    from ve_circuits.unit.power import nema_size, power_analysis
    from ve_circuits.units import HP

    theta = np.linspace(0, 2 * math.pi, 3601)[:-1]
    t0, period = 200e3 * IN * LBF, 7.5
    ripple = SimpleNamespace(theta=theta, net=t0 * (1 + 0.5 * np.sin(theta)), period=period)
    p = power_analysis(ripple, card_work=1e5, run_time=20, eta_gearbox=0.9, eta_belts=1.0,
                       eta_motor=0.8)
    omega = 2 * math.pi / period
    assert p.gearbox_output == pytest.approx(t0 * omega, rel=1e-9)
    assert p.motor_output == pytest.approx(t0 * omega / 0.9, rel=1e-9)
    assert p.motor_input == pytest.approx(t0 * omega / 0.9 / 0.8, rel=1e-9)
    assert p.cyclic_load_factor == pytest.approx(math.sqrt(1 + 0.5**2 / 2), rel=1e-9)
    assert p.energy_per_day == pytest.approx(p.motor_input * 20 * 3600, rel=1e-12)
    assert p.polished_rod == pytest.approx(1e5 / period)
    assert p.nema_d_hp == nema_size(p.motor_thermal / HP) and p.nema_d_hp >= p.motor_thermal / HP
    assert nema_size(7.5) == 7.5 and nema_size(7.6) == 10.0 and nema_size(1e4) is None


# ----------------------------------------------------------------------------------
# export and design
# ----------------------------------------------------------------------------------


def test_surface_unit_block_maps_onto_the_unit_table():
    from ve_circuits.unit import find_surface_unit, unit_from_export

    block = {"Model": "C-228D-213-86", "UnitType": "Conventional", "A": 111, "C": 96.05,
             "I": 96, "K": 149, "P": 114, "R": 36.2, "Structural_Unbalance": 450,
             "Rotation": "Counter-Clockwise", "CrankOffset": 0, "Gearbox Rating": 228000,
             "Color": "green"}
    unit, notes = unit_from_export(find_surface_unit({"well": {"SurfaceUnit": block}}),
                                   source="x.json")
    assert unit == replace(CONVENTIONAL, rotation="CCW", designation="C-228D-213-86",
                           source="x.json")
    assert "gearbox rating 228000 read as in-lb" in notes
    assert "SurfaceUnit key 'Color' not used" in notes
    with pytest.raises(UnitError, match=r"SurfaceUnit.*cannot close"):
        unit_from_export({**block, "P": 30}, source="x.json")


def test_design_setting_against_hand_checks():
    from ve_circuits.unit.design import (
        DesignProblem,
        design_grid,
        evaluate_setting,
        rank_designs,
        unit_for_stroke,
    )
    from ve_circuits.wells.roddata import GRADES
    from ve_circuits.wells.rodstring import rod_string

    assert unit_stroke(unit_for_stroke(CONVENTIONAL, 64 * IN)).stroke == pytest.approx(
        64 * IN, rel=1e-10)
    rods = rod_string([("7/8", 2000), ("3/4", 2000)], units="oilfield", fluid_sg=1.0)
    problem = DesignProblem(rods=rods, unit=CONVENTIONAL, max_stroke=86 * IN,
                            fluid_density=999.0, head_pressure=100 * 6894.757,
                            intake_pressure=150 * 6894.757,
                            tensile_strength=GRADES["D"].tensile_strength, run_time=24.0,
                            segments=3, steps=200)
    ok, beyond = (evaluate_setting(problem, s)
                  for s in design_grid([6.0], [64 * IN, 100 * IN], [1.5 * IN]))
    assert not beyond.feasible and "longest" in beyond.reasons[0]
    # production at most the plunger's swept volume x SPM
    swept = math.pi * (1.5 * IN) ** 2 / 4 * 64 * IN * 6 / 60
    assert 0.5 * swept < ok.production < swept
    # the top taper's modified Goodman loading by hand from the peak and minimum loads:
    # (Smax - Smin) / (Sa - Smin), Sa = T/4 + 0.5625 Smin (service factor 1)
    area = math.pi * (0.875 * IN) ** 2 / 4
    smax, smin = ok.pprl / area, ok.mprl / area
    allowed = GRADES["D"].tensile_strength / 4 + 0.5625 * smin
    assert ok.rod_loading[0] == pytest.approx((smax - smin) / (allowed - smin), rel=1e-12)
    assert rank_designs([ok, beyond]) == ([ok] if ok.feasible else [])


def test_design_runs_on_a_dask_cluster_as_locally():
    distributed = pytest.importorskip("dask.distributed")
    from ve_circuits.unit.design import DesignProblem, design_grid, run_design
    from ve_circuits.wells.roddata import GRADES
    from ve_circuits.wells.rodstring import rod_string

    rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    problem = DesignProblem(rods=rods, unit=CONVENTIONAL, max_stroke=86 * IN,
                            fluid_density=999.0, head_pressure=0.0,
                            intake_pressure=100 * 6894.757,
                            tensile_strength=GRADES["D"].tensile_strength, run_time=24.0,
                            segments=2, steps=100)
    settings = design_grid([5.0, 7.0], [64 * IN], [1.5 * IN])
    ticks = []
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None) as c:
        remote = run_design(problem, settings, scheduler=c.scheduler_address,
                            progress=lambda done, total: ticks.append((done, total)))
    local = run_design(problem, settings)
    assert [r.production for r in remote] == [r.production for r in local]
    assert ticks[-1] == (2, 2)


# ----------------------------------------------------------------------------------
# laws over random geometries (hypothesis)
# ----------------------------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def upper_equalizer_angle(c, ox, oy, reach, class_one):
    """Beam angle [deg] with the equalizer at the upper intersection of |E| = C and
    |E - O| = reach (circle-circle intersection, written out)."""
    d = math.hypot(ox, oy)
    along = (c**2 - reach**2 + d**2) / (2 * d)
    h = math.sqrt(max(c**2 - along**2, 0.0))
    mx, my = along * ox / d, along * oy / d
    points = [(mx + h * oy / d, my - h * ox / d), (mx - h * oy / d, my + h * ox / d)]
    ex, ey = max(points, key=lambda q: q[1])
    psi = math.atan2(ey, ex) + (math.pi if class_one else 0.0)
    return math.degrees((psi + math.pi) % (2 * math.pi) - math.pi)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(40, 250), c=st.floats(30, 150), i=st.floats(20, 150),
       vertical=st.floats(40, 200), p=st.floats(30, 250), r=st.floats(5, 60),
       geometry=st.sampled_from("CMAB"), rotation=st.sampled_from(["CW", "CCW"]))
def test_laws_of_any_geometry(a, c, i, vertical, p, r, geometry, rotation):
    k = math.hypot(i, vertical)
    mu_far = (c**2 + p**2 - (k + r) ** 2) / (2 * c * p)
    mu_near = (c**2 + p**2 - (k - r) ** 2) / (2 * c * p)
    accepted = r < k and max(abs(mu_far), abs(mu_near)) < math.sqrt(1 - 0.05**2)
    class_one = geometry in "CB"
    ox = -i if class_one else i
    if accepted:  # the beam within 60 deg of level at both stroke ends
        accepted = all(abs(upper_equalizer_angle(c, ox, -vertical, reach, class_one)) <= 60
                       for reach in (p + r, p - r))
    table = {"geometry": geometry, "A": f"{a!r}in", "C": f"{c!r}in", "I": f"{i!r}in",
             "K": f"{k!r}in", "P": f"{p!r}in", "R": f"{r!r}in", "rotation": rotation}
    if not accepted:  # refused exactly when it cannot close or is no pumping unit
        with pytest.raises(UnitError):
            unit_from_table(table, source="h.toml")
        return
    unit = unit_from_table(table, source="h.toml")
    stroke = unit_stroke(unit)
    swing = (math.acos((c**2 + k**2 - (p + r) ** 2) / (2 * c * k))
             - math.acos((c**2 + k**2 - (p - r) ** 2) / (2 * c * k)))
    assert stroke.stroke / IN == pytest.approx(a * swing, rel=1e-9)
    theta = np.linspace(0, 2 * math.pi, 2001)
    tf = torque_factor(unit, theta)
    # one crank turn returns the beam: the closed integral of TF d theta is zero
    assert abs(np.trapezoid(tf, theta)) < 1e-6 * np.max(np.abs(tf)) * 2 * math.pi
    # the stroke ends agree with the upper intersections (the assembly the unit is built in)
    psi = np.degrees(beam_angle(unit, [stroke.theta_bottom, stroke.theta_top])[0])
    ends = sorted(upper_equalizer_angle(c, ox, -vertical, reach, class_one)
                  for reach in (p + r, p - r))
    assert psi == pytest.approx(ends, abs=1e-7)
