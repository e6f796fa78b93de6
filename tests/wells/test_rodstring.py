"""Rod strings from rod data: the exact damped line, the lumped ladder and its netlist.

Expected values come from closed forms written here (c = sqrt(E/rho), c/(4L),
F L/(A E)), or from the netlist engine (an independent assembly of the same
ladder) -- never from the chain-matrix code itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.wells.line import Damping, ladder_chain, parse_damping, string_chain
from ve_circuits.wells.rodstring import (
    RodsError,
    parse_rods,
    rod_string,
    rodstring_netlist,
)

IN, FT, LBF, PSI = 0.0254, 0.3048, 4.4482216152605, 6894.757293168361
E_STEEL = 30.5e6 * PSI
RHO_STEEL = 490.0 * 0.45359237 / FT**3  # lb/ft^3 -> kg/m^3

MODELS = [Damping("none"), Damping("viscous", c=0.5), Damping("kelvin-voigt", tau=0.01),
          Damping("maxwell", tau=2.0), Damping("sls", ratio=0.3, tau=0.05)]
TAPER = [("1", 1200), ("7/8", 1400), ("3/4", 1900)]


def taper():
    return rod_string(TAPER, units="oilfield", fluid_sg=1.0)


def engine_two_port(rods, damping, segments, s_values):
    """x(pump) and f(S1) per unit S1 and F1 from the netlist engine's state space."""
    text = rodstring_netlist(rods, segments=segments, damping=damping)
    net = parse_netlist(text + "X1 top pump rodstring\nS1 top 0 0\nF1 pump 0 0\n")
    ss = numeric_state_space(net, outputs=["x(pump)", "f(S1)"])
    assert ss.inputs == ("S1", "F1")
    out = []
    for s in s_values:
        h = ss.C @ np.linalg.solve(s * np.eye(len(ss.A)) - ss.A, ss.B) + ss.D
        h = h + sum(dk * s ** (k + 1) for k, dk in enumerate(ss.D_derivatives))
        out.append(h)
    return np.array(out)


def test_steel_wave_speed_is_the_field_figure():
    rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    # with couplings: a = sqrt(E A / m'), m' = 2.224 lbf/ft / g (API), the bar's E A
    area = math.pi * (0.875 * IN) ** 2 / 4
    c = math.sqrt(E_STEEL * area / (2.224 * LBF / FT / 9.80665)) / FT
    assert rods.sections[0].wave_speed / FT == pytest.approx(c, rel=1e-12)
    assert 16_250 < c < 16_350  # the field's ~16,300 ft/s
    # bare bar: 30.5e6 psi and 490 lb/ft^3 give 16,982 ft/s
    bare = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0, bare_steel=True)
    assert bare.sections[0].wave_speed / FT == pytest.approx(
        math.sqrt(E_STEEL / RHO_STEEL) / FT, rel=1e-12)


@pytest.mark.parametrize("damping", MODELS, ids=lambda d: d.model)
def test_ladder_converges_to_the_exact_line_at_second_order(damping):
    rods = taper()
    s = np.array([0.3j, 0.1 + 2j, 5j])
    exact = string_chain(s, rods.sections, damping)
    errors = []
    for n in (5, 10, 20, 40):
        lumped = ladder_chain(s, rods.sections, damping, segments=n)
        scale = np.abs(exact).max(axis=(-1, -2), keepdims=True)
        errors.append(np.max(np.abs(lumped - exact) / scale))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-5
    np.testing.assert_allclose(orders, 2.0, atol=0.02)


@pytest.mark.parametrize("damping", MODELS, ids=lambda d: d.model)
def test_netlist_through_the_engine_matches_the_ladder_chain_matrix(damping):
    rods = taper()
    s_values = np.array([0.3j, 0.1 + 2j, 5j, 1.0])
    got = engine_two_port(rods, damping, 3, s_values)
    chain = ladder_chain(s_values, rods.sections, damping, segments=3)
    a, b, c = chain[:, 0, 0], chain[:, 0, 1], chain[:, 1, 0]
    # U0 = A Ub + B Tb, T0 = C Ub + D Tb, with F1 = -Tb (the pump pulls the rods down)
    want = np.stack([np.stack([1 / a, b / a], -1), np.stack([c / a, -1 / a], -1)], -2)
    np.testing.assert_allclose(got, want, rtol=1e-9)


def test_engine_and_exact_line_agree_with_enough_segments():
    rods = taper()
    damping = Damping("viscous", c=0.4)
    s_values = np.array([0.67j, 2j])  # the stroke frequency at 6.4 SPM and a harmonic
    got = engine_two_port(rods, damping, 20, s_values)
    exact = string_chain(s_values, rods.sections, damping)
    np.testing.assert_allclose(got[:, 1, 0], exact[:, 1, 0] / exact[:, 0, 0], rtol=2e-3)
    np.testing.assert_allclose(got[:, 0, 0], 1 / exact[:, 0, 0], rtol=2e-3)


def test_first_natural_frequency_of_a_fixed_free_steel_string_is_c_over_4l():
    length_ft = 4000.0
    rods = rod_string([("7/8", length_ft)], units="oilfield", fluid_sg=1.0)
    # couplings: the mass per length 2.224 lbf/ft / g on the bar's E A
    c = math.sqrt(E_STEEL * math.pi * (0.875 * IN) ** 2 / 4 / (2.224 * LBF / FT / 9.80665))
    f1 = c / (4 * length_ft * FT)  # Hz: about 1.02 Hz
    # the lumped ladder through the engine: top fixed, pump free
    n = 40
    net = parse_netlist(rodstring_netlist(rods, segments=n, damping=Damping("none"))
                        + "X1 top pump rodstring\nS1 top 0 0\n")
    poles = np.linalg.eigvals(numeric_state_space(net, outputs=["x(pump)"]).A)
    lowest = np.min(np.abs(poles.imag[poles.imag > 1e-9])) / (2 * math.pi)
    # lumped string: f = (2/pi) N f1' sin(pi/(4N)) form; error O(1/N^2) ~ (pi/4N)^2/6
    assert lowest == pytest.approx(f1, rel=2e-4)
    # the exact line: cos(omega L / c) = 0 -> A(i omega) changes sign at f1
    w = 2 * math.pi * np.array([f1 * (1 - 1e-9), f1 * (1 + 1e-9)])
    a = string_chain(1j * w, rods.sections, Damping("none"))[:, 0, 0].real
    assert a[0] > 0 > a[1]


def test_static_stretch_under_a_fluid_load_is_sum_of_f_l_over_a_e():
    rods = taper()
    load = 10_000 * LBF
    hand = sum(load * ft * FT / (math.pi * (d * IN) ** 2 / 4 * E_STEEL)
               for d, ft in [(1.0, 1200), (0.875, 1400), (0.75, 1900)])
    # 10,000 lbf / 30.5e6 psi * (14400/0.7854 + 16800/0.6013 + 22800/0.4418) in^-1 = 32.1 in
    assert hand / IN == pytest.approx(32.09, abs=0.01)
    assert rods.static_stretch(load) == pytest.approx(hand, rel=1e-12)
    chain0 = string_chain(np.array([0.0]), rods.sections, Damping("viscous", c=0.5))[0]
    assert chain0[0, 1].real * load == pytest.approx(hand, rel=1e-12)
    net = parse_netlist(rodstring_netlist(rods, segments=4, damping=Damping("kelvin-voigt",
                                                                            tau=0.01))
                        + f"X1 top pump rodstring\nS1 top 0 0\nF1 pump 0 {-load}\n")
    ss = numeric_state_space(net, outputs=["x(pump)"])
    dc = -ss.C @ np.linalg.solve(ss.A, ss.B) + ss.D
    assert dc[0, 1] * -load == pytest.approx(-hand, rel=1e-9)


def test_buoyant_weight_is_the_weight_less_the_displaced_fluid():
    rods = rod_string([("1", 1000), ("3/4", 2000)], units="oilfield", fluid_sg=0.9)
    # API weights with couplings: 1,000 ft x 2.904 + 2,000 ft x 1.634 lb/ft = 6,172 lbf;
    # the fluid displaced is the steel's volume, W / (rho_steel g)
    weight = (1000 * 2.904 + 2000 * 1.634) * LBF
    assert rods.weight_in_air == pytest.approx(weight, rel=1e-12)
    assert rods.buoyant_weight == pytest.approx(weight * (1 - 0.9 * 999.0 / RHO_STEEL),
                                                rel=1e-12)
    # bare bar: the volume of the bars
    bare = rod_string([("1", 1000), ("3/4", 2000)], units="oilfield", fluid_sg=0.9,
                      bare_steel=True)
    vol = math.pi / 4 * ((1 * IN) ** 2 * 1000 * FT + (0.75 * IN) ** 2 * 2000 * FT)
    g = 9.80665
    assert bare.weight_in_air == pytest.approx(RHO_STEEL * vol * g, rel=1e-12)
    assert bare.buoyant_weight == pytest.approx((RHO_STEEL - 0.9 * 999.0) * vol * g,
                                                rel=1e-12)


def test_rods_file_and_units():
    text = """
units = "oilfield"
fluid_sg = 1.0
[[section]]
size = "1"
length = 1200
[[section]]
diameter = 0.875
length = 1400
material = "steel"
[[section]]
size = "3/4"
length = 1900
material = "fibreglass"
"""
    rods = parse_rods(text, source="r.toml")
    assert [s.diameter / IN for s in rods.sections] == pytest.approx([1, 0.875, 0.75])
    assert rods.length / FT == pytest.approx(4500)
    assert rods.sections[2].material == "fiberglass"
    si = parse_rods('units = "si"\nfluid_sg = 0\n[[section]]\ndiameter = 0.0254\n'
                    'length = 1000\nmodulus = 2e11\ndensity = 7800\n')
    assert si.sections[0].modulus == 2e11 and si.sections[0].density == 7800


@pytest.mark.parametrize(("text", "message"), [
    ('units = "oilfield"\nfluid_sg = 1\n[[section]]\nsize = "5/16"\nlength = 100\n',
     "unknown API rod size '5/16'"),
    ('fluid_sg = 1\n[[section]]\nsize = "1"\nlength = 100\n', "must say units"),
    ('units = "oilfield"\nfluid_sg = 1\n[[section]]\ndiameter = 0.022\nlength = 100\n',
     "is not a sucker rod"),
    ('units = "oilfield"\nfluid_sg = 1\n[[section]]\nsize = "1"\nlength = -5\n',
     "length must be a positive number"),
    ('units = "oilfield"\nfluid_sg = 1\n[[section]]\nsize = "1"\nlength = 10\n'
     'material = "wood"\n', "unknown material 'wood'"),
    ('units = "oilfield"\nfluid_sg = 1\n', "no sections"),
    ('units = "oilfield"\nfluid_sg = 1\n[[section]]\nsize = "1"\nlenght = 10\n',
     "unknown key 'lenght'"),
    ('units = "oilfield"\nfluid_sg = [1\n', "not a valid TOML rods file"),
])
def test_bad_rods_files_are_refused_with_the_file_named(text, message):
    with pytest.raises(RodsError, match=r"rods\.toml") as err:
        parse_rods(text, source="rods.toml")
    assert message in str(err.value)


@pytest.mark.parametrize(("text", "message"), [
    ("viscose:1", "unknown damping model"), ("viscous", "needs c"),
    ("viscous:c=-1", "c must be a positive number"), ("sls:0.1,0.2,0.3", "takes 2 value"),
    ("kv:eta=1", "has no parameter 'eta'"), ("maxwell:tau=abc", "is not a number"),
])
def test_bad_damping_specs(text, message):
    with pytest.raises(AnalysisError, match=message):
        parse_damping(text)


@settings(max_examples=40, deadline=None)
@given(model=st.sampled_from(MODELS), re=st.floats(-0.5, 0.5), im=st.floats(0.01, 40),
       length=st.floats(10, 3000))
def test_chain_matrix_is_reciprocal_det_one(model, re, im, length):
    rods = rod_string([("7/8", length), ("3/4", length / 2)], units="oilfield", fluid_sg=1.0)
    m = string_chain(np.array([re + 1j * im]), rods.sections, model)[0]
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    assert abs(det - 1) < 1e-12 * (abs(m[0, 0] * m[1, 1]) + abs(m[0, 1] * m[1, 0]))


def test_rods_file_that_is_a_device_or_folder_is_refused_before_reading(tmp_path):
    # /dev/zero never ends: read whole, it would fill memory before any size check.
    from ve_circuits.wells.rodstring import RodsError, read_rods

    for path, why in (("/dev/zero", "character device"), (tmp_path, "folder")):
        with pytest.raises(RodsError, match=f"cannot read rods file: is a {why}"):
            read_rods(path)
