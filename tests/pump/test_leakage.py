"""The annular gap and leakage: checked against an independent derivation and published numbers.

Independent derivation: the exact laminar axial flow in a concentric annulus
(Navier-Stokes in cylindrical coordinates, solved here by sympy), expanded in
the narrow-gap limit delta -> 0; the eccentric factors from averaging the local
plane-channel flow over the gap h(theta) = delta (1 + eps cos theta).
Published numbers: the ARCO/Hydro-F slippage calculator's table.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.pump.gap import AnnularGap, gap_flow
from ve_circuits.pump.leakage import arco_hf, leakage, patterson, patterson_workbook
from ve_circuits.units import BBL_PER_DAY, IN, PSI

a, t, mu, G, v, L, r = sp.symbols("a t mu G v L r", positive=True)


def _annulus_exact():
    """Flow and force on the inner (moving) cylinder of an annulus a < r < a(1+t)."""
    b = a * (1 + t)
    A, B = sp.symbols("A B")
    u = -G * r**2 / (4 * mu) + A * sp.log(r) + B  # mu (1/r)(r u')' = -G
    sol = sp.solve([u.subs(r, a) - v, u.subs(r, b)], [A, B], dict=True)[0]
    u = u.subs(sol)
    # it solves the ODE and meets the boundary conditions (checked at a numeric point)
    point = {a: 0.7, t: 0.3, mu: 1.3, G: 2.1, v: 0.4, r: 0.8}
    residual = (mu * sp.diff(r * sp.diff(u, r), r) / r + G).subs(point)
    assert abs(float(residual)) < 1e-12
    assert abs(float(u.subs(r, a).subs(point) - 0.4)) < 1e-12
    assert abs(float(u.subs(r, b).subs(point))) < 1e-12
    flow = sp.expand_log(sp.integrate(sp.expand(2 * sp.pi * r * u), (r, a, b)), force=True)
    force = sp.expand_log(2 * sp.pi * a * L * mu * sp.diff(u, r).subs(r, a), force=True)
    return flow, force


def _leading(expr, order):
    return sp.simplify(sp.series(expr, t, 0, order).removeO())


@pytest.mark.slow
def test_narrow_gap_limit_of_the_exact_annulus_gives_the_papers_four_terms():
    flow, force = _annulus_exact()
    delta = a * t
    D = 2 * a
    dp = G * L
    q_poiseuille = _leading(sp.diff(flow, G), 4) * G  # O(delta^3)
    q_couette = _leading(sp.diff(flow, v), 2) * v  # O(delta)
    f_pressure = _leading(sp.diff(force, G), 2) * G  # O(delta)
    f_shear = -_leading(sp.diff(force, v) * t, 1) * v / t  # O(1/delta)
    assert sp.simplify(q_poiseuille - sp.pi * D * delta**3 * dp / (12 * mu * L)) == 0
    assert sp.simplify(q_couette - sp.pi * D * delta * v / 2) == 0
    assert sp.simplify(f_pressure - sp.pi * dp * D * delta / 2) == 0
    assert sp.simplify(f_shear - sp.pi * L * mu * D * v / delta) == 0
    # and the package's numbers are those terms
    vals = {a: 0.02, t: 1e-3, mu: 0.05, G: 1e6, v: 0.7, L: 1.2}
    gap = AnnularGap(diameter=0.04, gap=0.02e-3, length=1.2, viscosity=0.05)
    got = gap_flow(gap, 1e6 * 1.2, 0.7, density=900.0)
    assert got.poiseuille == pytest.approx(float(q_poiseuille.subs(vals)), rel=1e-12)
    assert got.couette == pytest.approx(float(q_couette.subs(vals)), rel=1e-12)
    assert got.pressure_force == pytest.approx(float(f_pressure.subs(vals)), rel=1e-12)
    assert got.shear_force == pytest.approx(float(f_shear.subs(vals)), rel=1e-12)
    # the exact annulus differs from the narrow-gap form by O(delta/D) only
    exact = float(flow.subs(vals))
    assert got.flow == pytest.approx(exact, rel=3e-3)


def test_the_docs_case_is_the_four_forms_by_hand_and_the_packages():
    """docs/pump.md's evaluated case, read from the page: the paper's four forms by hand
    (narrow gap: Q_p = pi D d^3 dp / (12 mu L), Q_c = pi D d v / 2, F_p = pi dp D d / 2,
    F_c = pi L mu D v / d) and the package, to the digits printed."""
    import re
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "pump.md")
                    .read_text(encoding="utf-8").split())
    case = re.search(r"Evaluated at one case \(([\d.]+) in, ([\d.]+) in radial gap, (\d+) in, "
                     r"(\d+) cP, (\d+) psi, (\d+) m/s\).*?`Q_p = ([\d.e-]+) m³/s`, "
                     r"`Q_c = ([\d.e-]+) m³/s`, `F_p = ([\d.]+) N`, `F_c = ([\d.]+) N`", text)
    assert case, "docs/pump.md: the evaluated leakage case changed: update this test"
    dia, gap_in, length, cp, psi, vel, *said = (float(g) for g in case.groups())
    d, delta, ell, mu, dp = dia * IN, gap_in * IN, length * IN, cp * 1e-3, psi * PSI
    hand = (math.pi * d * delta**3 * dp / (12 * mu * ell), math.pi * d * delta * vel / 2,
            math.pi * dp * d * delta / 2, math.pi * ell * mu * d * vel / delta)
    got = gap_flow(AnnularGap(diameter=d, gap=delta, length=ell, viscosity=mu), dp, vel,
                   density=900.0)
    package = (got.poiseuille, got.couette, got.pressure_force, got.shear_force)
    for value, by_hand, ours in zip(said, hand, package, strict=True):
        assert value == pytest.approx(by_hand, rel=6e-5)  # five significant digits
        assert ours == pytest.approx(by_hand, rel=1e-12)


def test_eccentric_factors_from_averaging_the_local_channel_flow():
    theta, eps, delta = sp.symbols("theta epsilon delta", positive=True)
    h = delta * (1 + eps * sp.cos(theta))
    mean_h3 = sp.integrate(h**3, (theta, 0, 2 * sp.pi)) / (2 * sp.pi)
    assert sp.simplify(mean_h3 / delta**3 - (1 + sp.Rational(3, 2) * eps**2)) == 0
    for e in (0.3, 0.9):
        mean_inv_h = sp.Integral(1 / h.subs({eps: e, delta: 1}), (theta, 0, 2 * sp.pi)).evalf()
        concentric = AnnularGap(diameter=0.05, gap=1e-4, length=1.0, viscosity=1e-3)
        eccentric = AnnularGap(diameter=0.05, gap=1e-4, length=1.0, viscosity=1e-3,
                               eccentricity=e)
        assert eccentric.drag / concentric.drag == pytest.approx(
            float(mean_inv_h) / (2 * math.pi), rel=1e-10)
        assert eccentric.conductance / concentric.conductance == pytest.approx(1 + 1.5 * e**2)
        assert eccentric.coupling == concentric.coupling  # mean of h is delta


@settings(max_examples=60, deadline=None)
@given(dp=st.floats(-5e7, 5e7), vel=st.floats(-5.0, 5.0),
       gap=st.floats(5e-6, 3e-4), ecc=st.floats(0.0, 0.99), visc=st.floats(1e-4, 1.0))
def test_viscous_dissipation_is_never_negative(dp, vel, gap, ecc, visc):
    g = AnnularGap(diameter=0.0445, gap=gap, length=1.2, viscosity=visc, eccentricity=ecc)
    f = gap_flow(g, dp, vel, density=900.0)
    assert f.dissipation >= -1e-12 * (abs(f.flow * dp) + abs(f.force * vel))
    # the cross terms cancel exactly: what is left is g dp^2 + c v^2
    expected = g.conductance * dp**2 + g.drag * vel**2
    assert f.dissipation == pytest.approx(expected, rel=1e-9, abs=1e-300)


# The ARCO/Hydro-F calculator's published table (bbl/d at 2351 psi, 1 cP, 48 in plunger),
# rows clearance [in], columns plunger diameter [in].
_ARCO_TABLE = {
    (0.003, 1.25): 7.8, (0.003, 1.75): 10.9, (0.003, 2.75): 17.1,
    (0.005, 1.5): 20.3, (0.007, 2.0): 45.2, (0.010, 2.25): 87.4, (0.012, 2.75): 141.0,
}


@pytest.mark.parametrize(("clearance", "diameter"), sorted(_ARCO_TABLE))
def test_arco_hf_form_reproduces_the_published_table(clearance, diameter):
    got = arco_hf(diameter_in=diameter, dp_psi=2351, clearance_in=clearance, viscosity_cp=1.0,
                  length_in=48)
    assert got == pytest.approx(_ARCO_TABLE[clearance, diameter], abs=0.06)


def test_typical_pump_correlations_fall_inside_the_eccentricity_range():
    r = leakage(diameter=1.75 * IN, clearance=0.003 * IN, length=48 * IN, dp=2500 * PSI,
                viscosity=1e-3, spm=6.4, stroke=100 * IN)
    low, high = r.rate / BBL_PER_DAY, r.rate_eccentric / BBL_PER_DAY
    # hand: pi * 0.04445 * (3.81e-5)^3 * 17.2369e6 / (12e-3 * 1.2192) m^3/s
    hand = math.pi * 0.04445 * (0.0015 * IN) ** 3 * 2500 * PSI / (12e-3 * 48 * IN)
    assert r.rate == pytest.approx(hand, rel=1e-12)
    for value in r.correlations.values():
        assert low < value / BBL_PER_DAY < high
    assert r.regime.startswith("laminar")
    s = r.stroke
    assert s.couette == pytest.approx(math.pi * 1.75 * IN * 0.0015 * IN * 100 * IN / 2)
    assert s.poiseuille == pytest.approx(r.rate * 60 / 6.4 / 2)


def test_patterson_reduces_to_arco_hf_at_its_fitted_speed():
    field = dict(diameter_in=1.75, dp_psi=2000, clearance_in=0.004, viscosity_cp=3.0,
                 length_in=60)
    spm = (870 / 453 - 1) / 0.14
    assert patterson(**field, spm=spm) == pytest.approx(arco_hf(**field), rel=1e-12)


def test_patterson_readings_agree_at_1_cp_and_part_by_mu_to_the_0_48():
    field = dict(diameter_in=1.75, dp_psi=2000, clearance_in=0.004, length_in=60, spm=8.0)
    one = patterson(**field, viscosity_cp=1.0)
    assert patterson_workbook(**field, viscosity_cp=1.0) == pytest.approx(one * 452 / 453)
    for mu_cp in (3.0, 10.0):
        ratio = patterson_workbook(**field, viscosity_cp=mu_cp) / patterson(**field,
                                                                           viscosity_cp=mu_cp)
        assert ratio == pytest.approx(452 / 453 * mu_cp**-0.48, rel=1e-12)


def test_headline_is_the_touching_plunger_less_the_couette_drag_on_the_upstroke():
    """Hand: 2.5 x the concentric Poiseuille rate, less pi D delta S / 2 per half period."""
    r = leakage(diameter=1.75 * IN, clearance=0.003 * IN, length=48 * IN, dp=2500 * PSI,
                viscosity=1e-3, spm=6.4, stroke=100 * IN)
    d, delta, length = 1.75 * 0.0254, 0.0015 * 0.0254, 48 * 0.0254
    poiseuille = 2.5 * math.pi * d * delta**3 * 2500 * 6894.757293168361 / (12e-3 * length)
    half_period = 60 / 6.4 / 2
    couette = math.pi * d * delta / 2 * 100 * 0.0254 / half_period
    assert r.headline == pytest.approx(poiseuille - couette, rel=1e-12)
    assert r.headline / BBL_PER_DAY == pytest.approx(11.58, abs=0.01)
    low, high = (f(r.correlations.values()) for f in (min, max))
    assert low <= r.headline <= high  # the typical pump: inside the spread (11.43..11.60)
    # the regime is judged where the touching gap is widest (h = 2 delta): Re 8x concentric
    assert r.reynolds_widest == pytest.approx(8 * r.reynolds, rel=1e-12)
    assert r.regime.startswith("laminar, Re 1.04e+03")
    at_rest = leakage(diameter=1.75 * IN, clearance=0.003 * IN, length=48 * IN,
                      dp=2500 * PSI, viscosity=1e-3)
    assert at_rest.headline == pytest.approx(poiseuille, rel=1e-12)
    assert "at rest" in at_rest.basis


def _field_grid():
    for d in (1.25, 1.75, 2.25, 2.75):
        for c in (0.002, 0.003, 0.004, 0.005):
            for dp in (500, 1500, 3000):
                for mu_cp in (1.0, 3.0, 10.0):
                    for spm in (5.0, 10.0, 15.0):
                        yield d, c, dp, mu_cp, spm


def test_field_range_where_the_headline_meets_the_correlations_and_why_not_elsewhere():
    """Typical pumps: plunger 1.25-2.75 in, clearance 0.002-0.005 in, 500-3000 psi, 1-10 cP.

    The headline lies within the spread of the three correlations only near their fitted
    conditions; elsewhere it does not, and the reason is the exponents: the laminar gap
    scales as C^3 / mu, the correlations as C^1.52 / mu^0.52 (or mu^1).  Hand algebra:
    touching at rest / ARCO-HF = 2.5 (pi / 96) k_units C^1.48 mu^-0.48 / 870, with
    k_units the conversion of in^3 psi / cP to bbl/d (D and L cancel).
    """
    k_units = 0.0254**3 * 6894.757293168361 / 1e-3 * 86400 / (0.158987294928)
    inside, count, turbulent = 0, 0, set()
    for d, c, dp, mu_cp, spm in _field_grid():
        r = leakage(diameter=d * IN, clearance=c * IN, length=48 * IN, dp=dp * PSI,
                    viscosity=mu_cp * 1e-3, spm=spm, stroke=100 * IN)
        arco = arco_hf(diameter_in=d, dp_psi=dp, clearance_in=c, viscosity_cp=mu_cp,
                       length_in=48)
        hand = 2.5 * math.pi / 96 * k_units * c**1.48 * mu_cp**-0.48 / 870
        assert r.rate_eccentric / BBL_PER_DAY / arco == pytest.approx(hand, rel=1e-9)
        if not r.regime.startswith("laminar"):  # Re >= 2000 where the touching gap is widest
            turbulent.add((c, mu_cp))
        values = r.correlations.values()
        inside += min(values) <= r.headline <= max(values)
        count += 1
    # pinned so that a change shows (docs/pump.md): 72 of the 432 grid points are inside
    assert (inside, count) == (72, 432)
    # and the laminar formula itself fails at the widest point of a touching gap only for
    # water-thin fluid at the wide clearances (high pressure, fast strokes)
    assert turbulent == {(0.004, 1.0), (0.005, 1.0)}
    # where it fails and by how much: the wide-clearance thin-fluid corner lies far above
    # every correlation, the tight-clearance viscous corner far below (net flow even goes
    # up the gap: the plunger drags more fluid up than the pressure pushes down)
    wide = leakage(diameter=1.75 * IN, clearance=0.005 * IN, length=48 * IN, dp=2500 * PSI,
                   viscosity=1e-3, spm=10, stroke=100 * IN)
    assert wide.headline > 1.7 * max(wide.correlations.values())  # 1.75x
    tight = leakage(diameter=1.75 * IN, clearance=0.002 * IN, length=48 * IN, dp=1500 * PSI,
                    viscosity=10e-3, spm=10, stroke=100 * IN)
    assert tight.headline < 0 < min(tight.correlations.values())


def test_turbulent_gap_is_reported_not_laminar():
    r = leakage(diameter=2.75 * IN, clearance=0.03 * IN, length=24 * IN, dp=3000 * PSI,
                viscosity=0.5e-3)
    assert r.reynolds > 2000 and r.regime.startswith("NOT laminar")


@pytest.mark.parametrize(("kwargs", "words"), [
    (dict(gap=0.03), "clearance >= radius"),
    (dict(gap=0.0), "gap must be"),
    (dict(diameter=-1.0), "diameter must be"),
    (dict(eccentricity=1.0), "eccentricity"),
])
def test_bad_gap_is_refused(kwargs, words):
    base = dict(diameter=0.05, gap=1e-4, length=1.0, viscosity=1e-3)
    with pytest.raises(ValueError, match=words):
        AnnularGap(**(base | kwargs))


def test_cli_leakage_in_oilfield_units(cli):
    run = cli("leakage", "--plunger", "1.75in", "--clearance", "0.003in", "--length", "48in",
               "--dp", "2500psi", "--viscosity", "1cP", "--spm", "6.4", "--stroke", "100in")
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert "4.94 bbl/d (9.1e-06 m^3/s)" in out  # the hand value in test_typical_pump...
    assert "laminar" in out and "ARCO/Hydro-F" in out and "Patterson" in out
    assert "headline: 11.6 bbl/d" in out  # the hand value in test_headline_is_...
    assert "headline inside the correlations' spread" in out


def test_cli_leakage_without_a_pumping_speed_says_the_plunger_is_at_rest(cli):
    run = cli("leakage", "--plunger", "1.75in", "--clearance", "0.003in", "--length", "48in",
               "--dp", "2500psi", "--viscosity", "1cP")
    assert run.returncode == 0, run.stderr
    # touching at rest 12.4 against ARCO-HF's 11.6 (hand values in the tests above)
    assert "headline: 12.4 bbl/d" in run.stdout and "touching plunger at rest" in run.stdout
    assert "7% above the correlations' value (11.6 bbl/d)" in run.stdout
    assert "give --spm and --stroke" in run.stdout


@pytest.mark.parametrize(("args", "words"), [
    (["--clearance", "2in"], "clearance"),
    (["--dp", "2500"], "unit"),
    (["--dp", "-5psi"], "differential pressure"),
    (["--spm", "6"], "both"),
])
def test_cli_leakage_bad_input_exits_2(args, words, capsys):
    from ve_circuits.cli.app import main  # in-process: the subprocess path is tested above

    base = {"--plunger": "1.75in", "--clearance": "0.003in", "--length": "48in",
            "--dp": "2500psi", "--viscosity": "1cP"}
    for k, val in zip(args[::2], args[1::2], strict=True):
        base[k] = val
    assert main(["leakage", *[f"{k}={val}" for k, val in base.items()]]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and words in err and "Traceback" not in err
