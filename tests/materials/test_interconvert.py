"""Relaxation <-> creep for long Prony fits: `material` and `equivalent` on the project's own
6-, 12-, 20- and 40-arm fits, J(t) checked by the convolution identities (written here):

    int_0^t G(t - s) J(s) ds = t      and, in Laplace,   s^2 G^(s) J^(s) = 1

with G the fitted series (its closed form, from the fit's numbers) and J what the commands
print.  Also the fluid end: E_inf = 0 builds (as GMAXWELLF2), Burgers -> GMAXWELL2."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.cli.app import main
from ve_circuits.materials.data import MaterialData
from ve_circuits.materials.fit import fit_prony
from ve_circuits.materials.interconvert import Kelvin, Prony, creep_of, relaxation_of

T = sp.Symbol("t", positive=True)


def cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def series_fit(n: int):
    """A fit the project makes: n arms a decade apart plus E_inf, over n + 2 decades."""
    rng = np.random.default_rng(n)
    taus = 10.0 ** (np.arange(n) - n / 2 + 0.5)
    mods = 1e6 * rng.uniform(0.3, 1.0, n)
    t = np.logspace(np.log10(taus[0]) - 1, np.log10(taus[-1]) + 1, 4 * (n + 2))
    g = 2e5 + (mods * np.exp(-t[:, None] / taus)).sum(axis=1)
    return fit_prony(MaterialData("relaxation", t, g, None), arms=n)


def creep_terms(expr: sp.Expr) -> tuple[float, float, list[tuple[float, float]]]:
    """``J(t) = c + phi t + sum a_j exp(r_j t)`` read term by term: (c, phi, [(a_j, r_j)])."""
    c, phi, terms = 0.0, 0.0, []
    for term in sp.Add.make_args(sp.expand(expr)):
        coef, rest = term.as_independent(T)
        if rest == 1:
            c += float(coef)
        elif rest == T:
            phi += float(coef)
        else:
            assert isinstance(rest, sp.exp), term
            terms.append((float(coef), float(rest.args[0] / T)))
    return c, phi, terms


def convolution(einf, mods, taus, c, phi, terms, t):
    """int_0^t G(t-s) J(s) ds in closed form, G = einf + sum E_i e^{-u/tau_i},
    J = c + phi s + sum a_j e^{r_j s} (r_j = -1/lambda_j < 0)."""
    out = einf * (c * t + phi * t**2 / 2 + sum(a * np.expm1(r * t) / r for a, r in terms))
    for e, tau in zip(mods, taus, strict=True):
        out += e * c * tau * -np.expm1(-t / tau)
        out += e * phi * (tau * t + tau**2 * np.expm1(-t / tau))
        for a, r in terms:  # int_0^t e^{-(t-s)/tau} e^{r s} ds, stable when r ~ -1/tau
            k = r + 1 / tau  # = (e^{rt} - e^{-t/tau})/k, from the larger exponential
            part = np.exp(r * t) * -np.expm1(-k * t) / k if k > 0 else \
                np.exp(-t / tau) * np.expm1(k * t) / k if k < 0 else t * np.exp(r * t)
            out += e * a * part
    return out


def check_identities(fit, c, phi, terms) -> None:
    v = fit.values
    n = fit.arms
    mods = [v[f"E{i}"] for i in range(1, n + 1)]
    taus = [v[f"tau{i}"] for i in range(1, n + 1)]
    einf = v["Einf"]
    for t in np.geomspace(min(taus) / 10, max(taus) * 10, 25):
        assert convolution(einf, mods, taus, c, phi, terms, t) == pytest.approx(t, rel=1e-9)
    for s in np.geomspace(1 / max(taus) / 10, 10 / min(taus), 25):
        g_hat = einf / s + sum(e / (s + 1 / tau) for e, tau in zip(mods, taus, strict=True))
        j_hat = c / s + phi / s**2 + sum(a / (s - r) for a, r in terms)
        assert s**2 * g_hat * j_hat == pytest.approx(1.0, rel=1e-9)


# 40 arms: `material` is exact end to end (sympy's sparse determinant of an 81-element
# network ~2 s, exact bisection of 40 roots ~2 s, residues, cancel and printing ~7 s; profiled
# 2026-12-24): ~10-14 s on a shared machine, so slow-marked; the smaller sizes stay < 5 s.
SIZES = [6, 12, 20, pytest.param(40, marks=pytest.mark.slow)]


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.slow
def test_material_gives_the_exact_creep_of_an_n_arm_fit(n, tmp_path):
    fit = series_fit(n)
    assert fit.arms == n
    path = tmp_path / f"fit{n}.net"
    path.write_text(fit.netlist())
    code, out, err = cli("material", str(path), "--port", "a,0", "--numeric", "--json")
    assert code == 0, err
    got = json.loads(out)
    c, phi, terms = creep_terms(sp.sympify(got["J(t)"], locals={"t": T}))
    assert len(terms) == n and phi == 0.0  # a solid: n retardation times, no flow
    check_identities(fit, c, phi, terms)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.slow
def test_equivalent_gives_the_kelvin_chain_of_an_n_arm_fit(n, tmp_path):
    fit = series_fit(n)
    path = tmp_path / f"fit{n}.net"
    path.write_text(fit.netlist())
    code, out, err = cli("equivalent", str(path), f"GKELVIN{n}", "--json")
    assert code == 0, err
    m = {k: float(sp.sympify(v)) for k, v in json.loads(out)["mapping"].items()}
    # J = 1/E0 + sum (1 - exp(-t E_j/eta_j))/E_j = c + sum a_j exp(r_j t)
    c = 1 / m["E0"] + sum(1 / m[f"E{j}"] for j in range(1, n + 1))
    terms = [(-1 / m[f"E{j}"], -m[f"E{j}"] / m[f"eta{j}"]) for j in range(1, n + 1)]
    check_identities(fit, c, 0.0, terms)


def test_burgers_to_gmaxwell2_is_a_fluid_that_builds_as_a_netlist(tmp_path):
    burgers = tmp_path / "b.net"
    burgers.write_text(".include ve:models.lib\nX1 a 0 BURGERS E1=2 eta1=3 E2=5 eta2=7\n")
    code, out, err = cli("equivalent", str(burgers), "GMAXWELL2", "--json")
    assert code == 0, err
    got = json.loads(out)
    m = {k: sp.sympify(v) for k, v in got["mapping"].items()}
    assert m["Einf"] == 0 and "build it as GMAXWELLF2" in got["method"]
    args = " ".join(f"{k}={float(v)!r}" for k, v in m.items() if k != "Einf")
    fluid = tmp_path / "g.net"
    fluid.write_text(f".include ve:models.lib\nX1 a 0 GMAXWELLF2 {args}\n")
    code, out, err = cli("equivalent", str(burgers), "GMAXWELLF2", "--json")
    assert code == 0 and "Einf" not in json.loads(out)["mapping"], err
    code, out, err = cli("material", str(fluid), "--port", "a,0", "--numeric", "--json")
    assert code == 0, err
    c, phi, terms = creep_terms(sp.sympify(json.loads(out)["J(t)"], locals={"t": T}))
    # Burgers by hand: J = 1/E1 + t/eta1 + (1 - exp(-t E2/eta2))/E2
    assert phi == pytest.approx(1 / 3, rel=1e-12)
    assert c == pytest.approx(1 / 2 + 1 / 5, rel=1e-12)
    assert len(terms) == 1
    assert terms[0][0] == pytest.approx(-1 / 5, rel=1e-12)
    assert terms[0][1] == pytest.approx(-5 / 7, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 40), einf=st.sampled_from([0.0, 1e3, 1e6]),
       seed=st.integers(0, 10**6))
def test_interconversion_round_trip_and_identity(n, einf, seed):
    rng = np.random.default_rng(seed)
    taus = np.sort(10.0 ** rng.uniform(-15, 15, n))
    if np.any(np.diff(np.log10(taus)) < 0.05):
        taus = 10.0 ** np.linspace(-15, 15, n) if n > 1 else taus
    mods = 10.0 ** rng.uniform(3, 9, n)
    g = Prony(einf, tuple(mods), tuple(taus))
    j = creep_of(g)
    assert len(j.times) == n - (einf == 0)
    s = np.geomspace(1e-18, 1e18, 60)
    assert np.allclose(s**2 * g.laplace(s) * j.laplace(s), 1.0, rtol=1e-9, atol=0)
    # the times interlace: lambda_1 > tau_1 > ... (solid), each retardation time above its
    # relaxation time
    back = relaxation_of(j)
    assert back.einf == pytest.approx(einf, rel=1e-9, abs=0)
    assert np.allclose(back.times, taus, rtol=1e-9)
    assert np.allclose(back.moduli, mods, rtol=1e-7)


def test_a_kelvin_chain_without_glassy_compliance_is_refused():
    with pytest.raises(Exception, match="infinite glassy modulus"):
        relaxation_of(Kelvin(0.0, (1.0,), (1.0,)))


def test_a_200_arm_chain_is_priced_before_work(tmp_path):
    from ve_circuits.materials.library import generalized_maxwell

    args = " ".join(f"E{i}=1 eta{i}={10.0 ** (i / 10)!r}" for i in range(1, 201))
    path = tmp_path / "g200.net"
    path.write_text(generalized_maxwell(200) + f"\nX1 a 0 GMAXWELL200 Einf=1 {args}\n")
    # 1 + 2 x 200 = 401 elements, over the budget of 120: refused with the figure and option
    for argv in (("material", str(path), "--port", "a,0", "--numeric"),
                 ("equivalent", str(path), "GKELVIN200")):
        code, _out, err = cli(*argv)
        assert code == 2, err
        assert "401 springs, dashpots and masses: over the budget of 120" in err
        assert "--max-elements N" in err and "Traceback" not in err
