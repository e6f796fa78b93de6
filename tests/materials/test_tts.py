"""Time-temperature superposition: shift factors from synthetic sweeps made here with known WLF
constants, and from pyvisco's example temperature sweeps against pyvisco's own shift factors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ve_circuits.errors import AnalysisError
from ve_circuits.materials.tts import (
    Sweep,
    fit_arrhenius,
    fit_polynomial,
    fit_wlf,
    read_sweeps,
    shift_factors,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "pyvisco"
C1, C2, TREF = 8.86, 101.6, 20.0  # the "universal" WLF constants, shifted to 20 C


def wlf(temp):
    return -C1 * (temp - TREF) / (C2 + temp - TREF)


def reference_modulus(t):
    """A broad relaxation spectrum: 25 arms a decade apart, Gaussian in log tau."""
    taus = 10.0 ** np.arange(-12, 13)
    mods = 1e8 * np.exp(-0.5 * (np.log10(taus) / 6) ** 2)
    return 1e6 + (mods * np.exp(-np.asarray(t)[:, None] / taus)).sum(axis=1)


def sweeps(domain="time", noise=0.002, seed=3):
    rng = np.random.default_rng(seed)
    x = np.logspace(0, 4, 25)
    out = []
    for temp in np.arange(-20.0, 61.0, 10.0):
        a = 10.0 ** wlf(temp)
        if domain == "time":
            y = reference_modulus(x / a)  # G_T(t) = G_ref(t / a_T)
        else:  # E'_T(w) = E'_ref(w a_T), E' of the same spectrum
            taus = 10.0 ** np.arange(-12, 13)
            mods = 1e8 * np.exp(-0.5 * (np.log10(taus) / 6) ** 2)
            u = (x * a)[:, None] * taus
            y = 1e6 + (mods * u**2 / (1 + u**2)).sum(axis=1)
        out.append(Sweep(temp, x, y * np.exp(noise * rng.standard_normal(x.size))))
    return out


@pytest.mark.parametrize("domain", ["time", "freq"])
def test_wlf_constants_are_recovered_within_their_uncertainty(domain):
    sf = shift_factors(sweeps(domain), reference=TREF, domain=domain)
    truth = wlf(sf.temperatures)
    assert np.all(np.abs(sf.log_at - truth) <= 3 * sf.stderr + 1e-12)
    fit = fit_wlf(sf)
    for value, se, true in zip(fit.values, fit.stderr, (C1, C2), strict=True):
        assert abs(value - true) <= 2 * se, (fit, true)
        assert se < 0.05 * true  # and the uncertainty is a useful one
    assert fit(TREF + 30.0) == pytest.approx(wlf(TREF + 30.0), abs=0.05)


def test_arrhenius_and_polynomial_fit_their_own_laws():
    # Arrhenius data: log a_T = Ea/(R ln 10) (1/T - 1/Tref), Ea = 150 kJ/mol
    ea, r = 150e3, 8.314462618
    x = np.logspace(0, 4, 25)
    out = []
    for temp in np.arange(0.0, 81.0, 10.0):
        la = ea / (r * np.log(10)) * (1 / (temp + 273.15) - 1 / (TREF + 273.15))
        out.append(Sweep(temp, x, reference_modulus(x / 10.0**la)))
    sf = shift_factors(out, reference=TREF)
    arr = fit_arrhenius(sf)
    assert arr.values[0] == pytest.approx(ea, rel=0.01)
    poly = fit_polynomial(sf, degree=3)
    assert np.allclose(poly(sf.temperatures), sf.log_at, atol=0.05)


def test_pyvisco_sweeps_against_pyvisco_shift_factors():
    domain, sw = read_sweeps(DATA / "time_raw.csv")
    assert domain == "time" and len(sw) == 21
    theirs = np.loadtxt(DATA / "time_raw_shift_factors.csv", delimiter=",", comments="#",
                        skiprows=4)
    ref_t = theirs[np.argmin(np.abs(theirs[:, 1])), 0]  # their reference: log a_T = 0 (3 C)
    reference = min((s.temperature for s in sw), key=lambda temp: abs(temp - ref_t))
    sf = shift_factors(sw, reference=reference, domain=domain)
    for temp, ours in zip(sf.temperatures, sf.log_at, strict=True):
        k = int(np.argmin(np.abs(theirs[:, 0] - temp)))
        # the same 29 decades of shift to 0.6 decade (their shifts are by power-law fits
        # of neighbouring sweeps, ours by interpolation; the sweep temperatures differ from
        # their nominal ones by up to 0.5 C)
        assert abs(ours - theirs[k, 1]) < 0.65, (temp, ours, theirs[k, 1])
    ours_wlf = fit_wlf(sf)
    assert ours_wlf.values[0] > 0 and ours_wlf.values[1] > 0


def pyvisco_file(name: str, head: str) -> Path:
    """Our copy of a pyvisco example rebuilt with pyvisco's own two-row header."""
    import tempfile

    rows = [ln for ln in (DATA / name).read_text().splitlines() if ln and not ln.startswith("#")]
    out = Path(tempfile.mkdtemp()) / name
    out.write_text(head + "\n".join(rows[1:]) + "\n")
    return out


def moved_wlf(c1: float, c2: float, delta: float) -> tuple[float, float]:
    """WLF constants at T_ref + delta (by hand: log a_T relative to the new reference is
    -C1 (T - T1)/(C2 + T - T1) + C1 delta/(C2 + delta) = -C1' (T - T1')/(C2' + T - T1') with
    C2' = C2 + delta and C1' = C1 C2 / (C2 + delta))."""
    return c1 * c2 / (c2 + delta), c2 + delta


def our_wlf_on_pyvisco_sweeps():
    """Our shift factors of pyvisco's time sweeps (weighted WLF fit at the sweep's own
    2.51 C) and the reference they are at."""
    domain, sw = read_sweeps(DATA / "time_raw.csv")
    reference = min((x.temperature for x in sw), key=lambda temp: abs(temp - PYVISCO_REF))
    sf = shift_factors(sw, reference=reference, domain=domain)
    return sf, fit_wlf(sf)


PYVISCO_REF = 3.0  # pyvisco's reference: the set at 2.51 C, its temperature rounded as it does


def test_wlf_constants_against_pyvisco_wlf_fit_of_its_published_shift_factors():
    visco = pytest.importorskip("pyvisco")
    import pandas as pd

    from ve_circuits.materials.tts import ShiftFactors

    pub = np.loadtxt(DATA / "time_raw_shift_factors.csv", delimiter=",", comments="#",
                     skiprows=4)
    _, c1_theirs, c2_theirs = visco.shift.fit_WLF(
        PYVISCO_REF, pd.DataFrame({"T": pub[:, 0], "log_aT": pub[:, 1]})).values[0]
    # the same least squares (their factors, unweighted) in our code: the same constants
    same = fit_wlf(ShiftFactors(pub[:, 0], pub[:, 1], np.ones(len(pub)), PYVISCO_REF, "time"))
    assert same.values == pytest.approx((c1_theirs, c2_theirs), rel=1e-4)
    sf, ours = our_wlf_on_pyvisco_sweeps()
    c1, c2 = moved_wlf(*ours.values, PYVISCO_REF - sf.reference)
    # within our errors before they are widened for the WLF form's misfit (chi2/dof ~ 26)
    narrow = np.array(ours.stderr) / math.sqrt(ours.misfit)
    assert ours.misfit > 4 and "widened" in ours.note
    assert abs(c1 - c1_theirs) <= narrow[0], (c1, c1_theirs, ours)
    assert abs(c2 - c2_theirs) <= narrow[1], (c2, c2_theirs, ours)


@pytest.mark.slow  # pyvisco's own shift routine (master.get_aT) takes ~11 s on these sweeps
def test_wlf_constants_against_pyvisco_own_shift_and_wlf_fit():
    visco = pytest.importorskip("pyvisco")
    import warnings

    import pandas as pd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = visco.load.file(str(pyvisco_file("time_raw.csv", "t,E_relax,T,Set\ns,MPa,C,-\n")))
        df_raw, _temps, _units = visco.load.user_raw(raw, "time", "E")
        df_at, _ = visco.master.get_aT(df_raw, PYVISCO_REF)
        _, c1_theirs, c2_theirs = visco.shift.fit_WLF(PYVISCO_REF, df_at).values[0]
    sf, ours = our_wlf_on_pyvisco_sweeps()
    c1, c2 = moved_wlf(*ours.values, PYVISCO_REF - sf.reference)
    # its current shift routine gives factors up to 0.7 decade from its published ones, and
    # C1, C2 ~10 % higher: inside two of our (widened) errors, not inside the narrow ones
    assert abs(c1 - c1_theirs) <= 2 * ours.stderr[0], (c1, c1_theirs, ours)
    assert abs(c2 - c2_theirs) <= 2 * ours.stderr[1], (c2, c2_theirs, ours)
    # the difference is in the shift factors, not the weighting: pyvisco's own unweighted
    # WLF fit of our factors is within one of our errors of our weighted one
    _, c1_on_ours, c2_on_ours = visco.shift.fit_WLF(
        sf.reference, pd.DataFrame({"T": sf.temperatures, "log_aT": sf.log_at})).values[0]
    assert abs(c1_on_ours - ours.values[0]) <= ours.stderr[0]
    assert abs(c2_on_ours - ours.values[1]) <= ours.stderr[1]


def test_refusals():
    one = sweeps()[:1]
    with pytest.raises(AnalysisError, match="two or more temperatures"):
        shift_factors(one, reference=-20.0)
    with pytest.raises(AnalysisError, match="not one of the sweeps"):
        shift_factors(sweeps(), reference=21.0)


def test_the_plots_draw_raw_shifted_and_shift_factors():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ve_circuits.materials.plots import plot_shift_factors, plot_sweeps

    sw = sweeps()
    sf = shift_factors(sw, reference=TREF)
    fig, axs = plt.subplots(1, 3)
    assert plot_sweeps(sw, ax=axs[0]) is axs[0]
    shifted = plot_sweeps(sw, shifts=sf, ax=axs[1])
    # the shifted points span the sweeps' 4 decades plus the 8.3 decades of shift (by hand:
    # wlf(-20) - wlf(60) = 5.75 + 2.50)
    xs = np.concatenate([line.get_xdata() for line in shifted.get_lines()])
    assert np.log10(xs.max() / xs.min()) == pytest.approx(4 + wlf(-20.0) - wlf(60.0), abs=0.1)
    assert "20 C" in shifted.get_xlabel()
    assert plot_shift_factors(sf, fits=[fit_wlf(sf)], ax=axs[2]) is axs[2]
    plt.close(fig)
