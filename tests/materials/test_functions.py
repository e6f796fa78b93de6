"""Material functions of the library models against textbook closed forms.

The expected forms are written here from the textbooks (Findley, Lai & Onaran,
*Creep and relaxation of nonlinear viscoelastic materials*, ch. 5; Tschoegl,
*The phenomenological theory of linear viscoelastic behavior*, ch. 3), not
from the code: each model's relaxation modulus G(t) after a unit strain step,
creep compliance J(t) after a unit stress step, and storage/loss moduli.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.materials.functions import Geometry, material_functions
from ve_circuits.materials.library import LIBRARY_PATH, library_text
from ve_circuits.netlist.parser import parse_netlist

t = sp.Symbol("t", positive=True)
w = sp.Symbol("omega", positive=True)
s = sp.Symbol("s")
E, eta, E0, E1, E2, eta1, eta2, Einf = sp.symbols("E eta E0 E1 E2 eta1 eta2 Einf")


def model(name: str, args: str, port: str = "a,0"):
    net = parse_netlist(f".lib ve:models.lib {name}\nX1 a 0 {name} {args}")
    return material_functions(net, port)


def same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.simplify(sp.expand(a - b)) == 0


def test_shipped_library_file_is_the_generated_text():
    assert LIBRARY_PATH.read_text() == library_text()


def test_spring():
    m = model("SPRING", "E=E")
    assert m.relaxation() == E and m.creep() == 1 / E
    assert m.complex_modulus() == (E, 0)


def test_dashpot_has_an_impulsive_relaxation_and_creeps_linearly():
    m = model("DASHPOT", "eta=eta")
    assert m.relaxation() == eta * sp.DiracDelta(t)
    assert same(m.creep(), t / eta)
    assert m.complex_modulus() == (0, eta * w)
    assert m.glassy_modulus == sp.oo and m.rubbery_modulus == 0


def test_kelvin_voigt():
    m = model("KELVIN", "E=E eta=eta")
    assert same(m.relaxation(), E + eta * sp.DiracDelta(t))
    assert same(m.creep(), (1 - sp.exp(-E * t / eta)) / E)
    assert m.complex_modulus() == (E, eta * w)
    assert same(m.loss_tangent(), w * eta / E)
    spec = m.retardation_spectrum()
    assert spec.times == (eta / E,) and spec.weights == (1 / E,) and spec.constant == 0


def test_maxwell():
    m = model("MAXWELL", "E=E eta=eta")
    tau = eta / E
    assert same(m.relaxation(), E * sp.exp(-t / tau))
    assert same(m.creep(), 1 / E + t / eta)
    e1, e2 = m.complex_modulus()
    assert same(e1, E * w**2 * tau**2 / (1 + w**2 * tau**2))
    assert same(e2, E * w * tau / (1 + w**2 * tau**2))
    assert same(m.loss_tangent(), 1 / (w * tau))
    assert m.glassy_modulus == E and m.rubbery_modulus == 0
    p, q = m.operator  # sigma + tau sigma' = eta eps'
    assert same(p, 1 + tau * s) and same(q, eta * s)


def test_zener_standard_linear_solid():
    m = model("ZENER", "E0=E0 E1=E1 eta1=eta1")
    tau = eta1 / E1
    lam = eta1 * (E0 + E1) / (E0 * E1)  # retardation time
    assert same(m.relaxation(), E0 + E1 * sp.exp(-t / tau))
    assert same(m.creep(), 1 / E0 - E1 / (E0 * (E0 + E1)) * sp.exp(-t / lam))
    e1, e2 = m.complex_modulus()
    assert same(e1, E0 + E1 * w**2 * tau**2 / (1 + w**2 * tau**2))
    assert same(e2, E1 * w * tau / (1 + w**2 * tau**2))
    assert same(m.glassy_modulus, E0 + E1) and m.rubbery_modulus == E0
    rs, js = m.relaxation_spectrum(), m.retardation_spectrum()
    assert same(rs.times[0], tau) and rs.weights == (E1,) and rs.constant == E0
    assert same(js.times[0], lam) and same(js.constant, 1 / (E0 + E1))


def test_poynting_thomson_standard_linear_solid():
    m = model("PTH", "E1=E1 E2=E2 eta2=eta2")
    lam = eta2 / E2
    tau = eta2 / (E1 + E2)
    assert same(m.creep(), 1 / E1 + (1 - sp.exp(-t / lam)) / E2)
    assert same(m.relaxation(), E1 * E2 / (E1 + E2) + E1**2 / (E1 + E2) * sp.exp(-t / tau))
    e1, e2 = m.complex_modulus()
    # E* = E1 (E2 + i w eta2) / (E1 + E2 + i w eta2), real and imaginary parts by hand
    assert same(e1, E1 * ((E1 + E2) * E2 + w**2 * eta2**2) / ((E1 + E2) ** 2 + w**2 * eta2**2))
    assert same(e2, E1**2 * w * eta2 / ((E1 + E2) ** 2 + w**2 * eta2**2))
    assert m.glassy_modulus == E1 and same(m.rubbery_modulus, E1 * E2 / (E1 + E2))


def test_burgers_operator_creep_and_relaxation():
    m = model("BURGERS", "E1=E1 eta1=eta1 E2=E2 eta2=eta2")
    assert same(m.creep(), 1 / E1 + t / eta1 + (1 - sp.exp(-E2 * t / eta2)) / E2)
    # Findley et al. (5.37): sigma + p1 sigma' + p2 sigma'' = q1 eps' + q2 eps''
    p1 = eta1 / E1 + eta1 / E2 + eta2 / E2
    p2 = eta1 * eta2 / (E1 * E2)
    q1, q2 = eta1, eta1 * eta2 / E2
    p, q = m.operator
    assert same(p, 1 + p1 * s + p2 * s**2) and same(q, q1 * s + q2 * s**2)
    # Findley (5.39): G(t) = [(q1 - q2 r1) e^{-r1 t} - (q1 - q2 r2) e^{-r2 t}] / A
    A = sp.sqrt(p1**2 - 4 * p2)
    r1, r2 = (p1 - A) / (2 * p2), (p1 + A) / (2 * p2)
    textbook_rates = (r1, r2)
    textbook_weights = ((q1 - q2 * r1) / A, -(q1 - q2 * r2) / A)
    # symbolically, for positive parameters (sqrt((x y)^2) = x y needs the signs)
    pos = {x: sp.Symbol(x.name, positive=True) for x in (E1, E2, eta1, eta2)}
    spec = m.relaxation_spectrum()
    assert spec.constant == 0 and spec.linear == 0
    rates = [(1 / tau).xreplace(pos) for tau in spec.times]
    weights = [wt.xreplace(pos) for wt in spec.weights]
    order = [next(j for j, r in enumerate(textbook_rates) if sp.simplify(rate - r.xreplace(pos))
                  == 0) for rate in rates]
    assert sorted(order) == [0, 1]
    for wt, j in zip(weights, order, strict=True):
        assert sp.simplify(wt - textbook_weights[j].xreplace(pos)) == 0
    # and the whole G(t) at 30-digit points
    textbook = sum(wt * sp.exp(-r * t) for wt, r in zip(textbook_weights, textbook_rates,
                                                          strict=True))
    got = m.relaxation()
    rng = np.random.default_rng(3)
    for _ in range(3):
        point = {x: sp.Rational(int(rng.integers(1, 50)), int(rng.integers(1, 20)))
                 for x in (E1, E2, eta1, eta2)}
        point[t] = sp.Rational(int(rng.integers(1, 30)), 7)
        assert abs(sp.N((got - textbook).subs(point), 30)) < 1e-25


def test_generalized_maxwell_three_arms():
    E3, eta3 = sp.symbols("E3 eta3")
    m = model("GMAXWELL3", "Einf=Einf E1=E1 eta1=eta1 E2=E2 eta2=eta2 E3=E3 eta3=eta3")
    arms = [(E1, eta1 / E1), (E2, eta2 / E2), (E3, eta3 / E3)]
    assert same(m.relaxation(), Einf + sum(Ei * sp.exp(-t / tau) for Ei, tau in arms))
    e1, e2 = m.complex_modulus()
    assert same(e1, Einf + sum(Ei * (w * tau) ** 2 / (1 + (w * tau) ** 2) for Ei, tau in arms))
    assert same(e2, sum(Ei * w * tau / (1 + (w * tau) ** 2) for Ei, tau in arms))
    spec = m.relaxation_spectrum()
    assert sorted(map(str, spec.times)) == sorted(map(str, [eta1 / E1, eta2 / E2, eta3 / E3]))
    assert spec.constant == Einf
    # its creep compliance needs the roots of a cubic with symbolic coefficients
    with pytest.raises(AnalysisError, match="no closed form"):
        m.creep()


def test_generalized_kelvin_two_units():
    m = model("GKELVIN2", "E0=E0 E1=E1 eta1=eta1 E2=E2 eta2=eta2")
    assert same(m.creep(), 1 / E0 + sum((1 - sp.exp(-Ei * t / ei)) / Ei
                                        for Ei, ei in ((E1, eta1), (E2, eta2))))
    # J*(w) = 1/E0 + sum 1/(Ei + i w etai) = 1/E*(w), so E* J* - 1 = 0 (real parameters)
    jstar = 1 / E0 + 1 / (E1 + sp.I * w * eta1) + 1 / (E2 + sp.I * w * eta2)
    e1, e2 = m.complex_modulus()
    pos = {x: sp.Symbol(x.name, positive=True) for x in (E0, E1, E2, eta1, eta2)}
    assert sp.cancel(sp.together(((e1 + sp.I * e2) * jstar).xreplace(pos) - 1)) == 0
    assert m.glassy_modulus == E0


def test_kelvin_with_mass_port_at_the_mass():
    from ve_circuits.netlist.parser import read_netlist

    net = read_netlist("netlists/kelvin.net")
    m = material_functions(net, "top,0")
    mm, k, k0, c0 = sp.symbols("m k k0 c0")
    assert same(m.modulus, mm * s**2 + k * (k0 + c0 * s) / (k + k0 + c0 * s))
    assert m.relaxation_spectrum().inertia == mm


def test_floating_network_between_two_nodes_is_held_at_b():
    net = parse_netlist("K1 a m E\nD1 m b eta")  # touches no frame
    m = material_functions(net, "a,b")
    assert same(m.modulus, E * eta * s / (E + eta * s))


def test_series_of_two_kelvin_instances_between_a_and_b():
    net = parse_netlist(".include ve:models.lib\nX1 a m KELVIN E=E1 eta=eta1\n"
                        "X2 m 0 KELVIN E=E2 eta=eta2")
    m = material_functions(net, ("a", "0"))
    assert same(m.creep(), sum((1 - sp.exp(-Ei * t / ei)) / Ei
                               for Ei, ei in ((E1, eta1), (E2, eta2))))


def test_geometry_reports_pascal():
    net = parse_netlist(".include ve:models.lib\nX1 a 0 SPRING E=2000")
    m = material_functions(net, "a,0", geometry=Geometry(area=1e-4, length=0.05))
    assert m.unit == "Pa" and m.relaxation() == 2000 * sp.Rational(5, 100) / sp.Rational(1, 10**4)
    with pytest.raises(AnalysisError, match="area must be a positive"):
        Geometry(area=0, length=1)


def test_bad_ports_and_library_names():
    net = parse_netlist(".include ve:models.lib\nX1 a 0 SPRING")
    with pytest.raises(AnalysisError, match="port node 'q' is not a node"):
        material_functions(net, "q,0")
    with pytest.raises(AnalysisError, match="bad port"):
        material_functions(net, "a")
    with pytest.raises(NetlistError, match="has no subcircuit NOPE"):
        parse_netlist(".lib ve:models.lib NOPE\nK1 a 0 1")
    with pytest.raises(NetlistError, match=r"no shipped file 'x\.lib'"):
        parse_netlist(".include ve:x.lib\nK1 a 0 1")
    # .lib reads a file once: two .lib lines for one file are fine
    parse_netlist(".lib ve:models.lib ZENER\n.lib ve:models.lib PTH\nX1 a 0 PTH")


def test_numeric_network_with_an_irreducible_cubic():
    net = parse_netlist(".include ve:models.lib\nX1 a 0 GKELVIN3 E0=7 E1=2 eta1=1 E2=3 "
                        "eta2=10 E3=5 eta3=100")
    m = material_functions(net, "a,0")
    spec = m.relaxation_spectrum()
    assert len(spec.times) == 3 and all(float(x) > 0 for x in spec.times)
    G, J, _ = m.numeric_functions()
    # G(0+) is the glassy modulus E0; G(oo) the series of all springs
    assert G(0.0) == pytest.approx(7, rel=1e-12)
    assert G(1e6) == pytest.approx(1 / (1 / 7 + 1 / 2 + 1 / 3 + 1 / 5), rel=1e-12)
    assert J(1e6) == pytest.approx(1 / 7 + 1 / 2 + 1 / 3 + 1 / 5, rel=1e-12)


# -- laws: G^(s) J^(s) = 1/s^2 and int_0^t G(t-u) J(u) du = t ------------------

_pos = st.floats(min_value=0.2, max_value=5.0)


def _random_solid(kind: str, n: int, vals: list[float]) -> str:
    names = ["Einf" if kind == "GMAXWELL" else "E0"]
    for i in range(1, n + 1):
        names += [f"E{i}", f"eta{i}"]
    args = " ".join(f"{k}={v:.6g}" for k, v in zip(names, vals, strict=False))
    return f".include ve:models.lib\nX1 a 0 {kind}{n} {args}"


@settings(max_examples=12, deadline=None)
@given(kind=st.sampled_from(["GMAXWELL", "GKELVIN"]), n=st.integers(1, 3),
       vals=st.lists(_pos, min_size=7, max_size=7), sv=st.floats(0.3, 3.0))
def test_laplace_transforms_of_G_and_J_multiply_to_one_over_s_squared(kind, n, vals, sv):
    m = material_functions(parse_netlist(_random_solid(kind, n, vals)), "a,0")
    G, J, _ = m.numeric_functions()
    # Laplace transforms of the time functions by quadrature (not from E(s))
    gh = quad(lambda x: G(x) * math.exp(-sv * x), 0, np.inf, limit=200)[0]
    jh = quad(lambda x: J(x) * math.exp(-sv * x), 0, np.inf, limit=200)[0]
    assert gh * jh == pytest.approx(1 / sv**2, rel=1e-6)


@settings(max_examples=10, deadline=None)
@given(kind=st.sampled_from(["GMAXWELL", "GKELVIN"]), n=st.integers(1, 3),
       vals=st.lists(_pos, min_size=7, max_size=7), tt=st.floats(0.1, 5.0))
def test_convolution_of_G_and_J_is_t(kind, n, vals, tt):
    m = material_functions(parse_netlist(_random_solid(kind, n, vals)), "a,0")
    G, J, _ = m.numeric_functions()
    conv = quad(lambda u: G(tt - u) * J(u), 0, tt, limit=200)[0]
    assert conv == pytest.approx(tt, rel=1e-7)


def test_complex_modulus_is_the_fourier_transform_of_G():
    # E*(w) = i w int_0^oo G(t) e^{-i w t} dt for a solid with G(oo) = Ee:
    # E*(w) = Ee + i w int_0^oo (G - Ee) e^{-i w t} dt
    net = parse_netlist(_random_solid("GKELVIN", 2, [3, 1, 0.5, 2, 4]))
    m = material_functions(net, "a,0")
    G, _, Estar = m.numeric_functions()
    ee = float(m.rubbery_modulus)
    for om in (0.1, 1.0, 7.0):
        re = quad(lambda x, om=om: (G(x) - ee) * math.cos(om * x), 0, 200, limit=400)[0]
        im = quad(lambda x, om=om: (G(x) - ee) * math.sin(om * x), 0, 200, limit=400)[0]
        expected = ee + 1j * om * (re - 1j * im)
        assert Estar(om) == pytest.approx(expected, rel=1e-6)


def test_creep_and_relaxation_as_an_instrument_writes_them_strain_and_stress():
    """Instruments write time, strain and stress.  Creep holds the stress: J = strain /
    stress; relaxation holds the strain: G = stress / strain (by hand here, % strain)."""
    from ve_circuits.materials.data import parse_material_data

    t = [1.0, 2.0, 4.0, 8.0, 16.0]
    strain = [0.10, 0.14, 0.17, 0.19, 0.20]  # %
    creep = "Time [s]\tStrain [%]\tStress [MPa]\n" + "".join(
        f"{a}\t{e}\t{2.0 + 0.001 * i}\n" for i, (a, e) in enumerate(zip(t, strain, strict=True)))
    d = parse_material_data(creep, source="creep.txt")
    assert d.kind == "creep" and d.stress_unit == "mpa"
    expected = [e / 100 / ((2.0 + 0.001 * i) * 1e6) for i, e in enumerate(strain)]
    np.testing.assert_allclose(d.y, expected, rtol=1e-12)
    stress = [3.0, 2.6, 2.3, 2.1, 2.0]  # MPa, strain held at 0.5 %
    relax = "t [min], sigma [MPa], eps [-]\n" + "".join(
        f"{a}, {s}, 0.005\n" for a, s in zip(t, stress, strict=True))
    d = parse_material_data(relax, source="relax.csv")
    assert d.kind == "relaxation"
    np.testing.assert_allclose(d.x, [60 * a for a in t])
    np.testing.assert_allclose(d.y, [s * 1e6 / 0.005 for s in stress], rtol=1e-12)


def test_strain_and_stress_that_both_vary_are_neither_test():
    from ve_circuits.materials.data import MaterialDataError, parse_material_data

    text = "t [s], strain [%], stress [MPa]\n" + "".join(
        f"{i + 1}, {0.1 * (i + 1)}, {1.0 + 0.5 * i}\n" for i in range(5))
    with pytest.raises(MaterialDataError, match="neither is held"):
        parse_material_data(text, source="ramp.csv")


@pytest.mark.slow
def test_fit_material_recovers_a_standard_solid_from_strain_and_stress_columns(tmp_path):
    """A creep test of the standard linear solid (E0 10 MPa, E1 990 MPa, eta1 99 MPa s)
    written as time, strain [%], stress [MPa], 2 MPa held; its compliance in closed form
    J = 1/E0 - (1/E0 - 1/(E0 + E1)) exp(-t/tau), tau = eta1 (E0 + E1) / (E0 E1)."""
    import subprocess
    import sys

    E0, E1, eta = 10e6, 990e6, 99e6
    tau = eta * (E0 + E1) / (E0 * E1)
    t = np.logspace(-1, 3, 40)
    J = 1 / E0 - (1 / E0 - 1 / (E0 + E1)) * np.exp(-t / tau)
    path = tmp_path / "creep.txt"
    path.write_text("# creep, 2 MPa\nTime [s]\tStrain [%]\tStress [MPa]\n" + "".join(
        f"{a:.10g}\t{100 * 2e6 * j:.10g}\t2\n" for a, j in zip(t, J, strict=True)))
    run = subprocess.run([sys.executable, "-m", "ve_circuits", "fit-material", str(path),
                          "--model", "zener", "--json"], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    import json

    values = {p["name"]: p["value"] for p in json.loads(run.stdout)["parameters"]}
    assert values["E0"] == pytest.approx(E0, rel=1e-5)
    assert values["E1"] == pytest.approx(E1, rel=1e-5)
    assert values["eta1"] == pytest.approx(eta, rel=1e-5)
