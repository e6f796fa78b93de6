"""Fitting cards: the periodic model against an independent solution, recovery of
known parameters within the reported intervals, and the identifiability verdicts.

The reference cards are made here by harmonic balance, not by the code under
test: the load is piecewise linear between uniform samples, so its Fourier
coefficients are the DFT times sinc^2(k/N) (the triangle kernel), and the
periodic response is the sum over harmonics of the exact transfer function,
written out by hand below (Kelvin: x(top)/F = (k + k0 + c0 s) /
(m s^2 (k + k0 + c0 s) + k (k0 + c0 s))).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.stats as st

from ve_circuits.netlist.parser import read_netlist
from ve_circuits.wells.cards import Card, read_card
from ve_circuits.wells.fit import (
    FitError,
    PeriodicModel,
    compare_models,
    fit_card,
    kelvin_to_maxwell,
)

ROOT = Path(__file__).resolve().parents[2]
KELVIN = read_netlist(ROOT / "netlists" / "kelvin.net")
MAXWELL = read_netlist(ROOT / "netlists" / "maxwell.net")
GENERALIZED = read_netlist(ROOT / "netlists" / "generalized.net")
TRUE = {"m": 0.5, "k": 4.0, "c0": 2.0, "k0": 3.0}
N, PERIOD = 240, 9.375


def kelvin_h(s, m, k, c0, k0):
    return (k + k0 + c0 * s) / (m * s**2 * (k + k0 + c0 * s) + k * (k0 + c0 * s))


def maxwell_h(s, m, k, c0, k0):
    arm = k0 * c0 * s / (k0 + c0 * s)  # spring k0 in series with dashpot c0
    return 1.0 / (m * s**2 + k + arm)


def harmonic_balance(load: np.ndarray, h, period: float, aliases: int = 200) -> np.ndarray:
    """Exact periodic response at the samples to the PWL interpolant of ``load``."""
    n = load.size
    U = np.fft.fft(load)
    w0 = 2 * np.pi / period
    r = np.fft.fftfreq(n, 1.0 / n)  # -n/2 .. n/2 as integers
    acc = np.zeros(n, dtype=complex)
    for a in range(-aliases, aliases + 1):
        k = r + a * n
        with np.errstate(divide="ignore", invalid="ignore"):
            H = np.where(k == 0, h(0.0), h(1j * k * w0))
        acc += H * np.sinc(k / n) ** 2
    return np.fft.ifft(U * acc).real


def test_load() -> np.ndarray:
    """A rich periodic load [N] (12 harmonics), N uniform samples over one stroke."""
    t = np.arange(N) * PERIOD / N
    w = 2 * np.pi / PERIOD
    load = np.full(N, 40000.0)
    for j in range(1, 13):
        load += 6000.0 / j * np.sin(j * w * t + 0.7 * j)
    return load


test_load.__test__ = False  # a helper, not a test


def make_card(x: np.ndarray, load: np.ndarray, *, noise: float, seed: int,
              scale: float | None = None, origin: float = 0.01) -> tuple[Card, float]:
    """Card with position ``scale * x + origin`` (stroke 2.54 m) plus white noise."""
    scale = 2.54 / np.ptp(x) if scale is None else scale
    rng = np.random.default_rng(seed)
    pos = scale * x + origin + rng.normal(0.0, noise * 2.54, x.size)
    t = np.arange(N + 1) * PERIOD / N
    return Card(t=t, position=np.append(pos, pos[0]), load=np.append(load, load[0]),
                period=PERIOD, position_unit="in", load_unit="lbf"), scale


def test_periodic_model_matches_harmonic_balance():
    load = test_load()
    t = np.arange(N + 1) * PERIOD / N
    for net, h in ((KELVIN, kelvin_h), (MAXWELL, maxwell_h)):
        model = PeriodicModel(net, ["m", "c0", "k0"])
        y = model.response({"m": 0.5, "c0": 2.0, "k0": 3.0}, t, np.append(load, load[0]))
        ref = harmonic_balance(load, lambda s, h=h: h(s, 0.5, 4.0, 2.0, 3.0), PERIOD)
        np.testing.assert_allclose(y[:-1], ref, rtol=0, atol=1e-9 * np.ptp(ref))
        assert model.static_compliance({"m": 0.5, "c0": 2.0, "k0": 3.0}) == pytest.approx(
            h(0.0, 0.5, 4.0, 2.0, 3.0))


@pytest.mark.parametrize("noise", [0.001, 0.003, 0.01])
def test_recovery_within_reported_intervals(noise):
    """3 seeds x 3 noise levels x 5 parameters: true values inside the 99% CIs.

    Tolerance: at most one of the 15 checks per noise level may miss (at 99%
    about 0.15 misses are expected); with these fixed seeds none does.
    """
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    misses = 0
    for seed in (1, 2, 3):
        card, scale = make_card(x, load, noise=noise, seed=seed)
        res = fit_card(KELVIN, card, free=["m", "c0", "k0"], confidence=0.99)
        assert res.identifiable, res.verdict
        truth = {**TRUE, "scale": scale, "x0": 0.01}
        for name in ("m", "c0", "k0", "scale", "x0"):
            p = res.parameter(name)
            misses += not (p.ci_low <= truth[name] <= p.ci_high)
        assert res.nrmse == pytest.approx(noise, rel=0.2)
        assert res.r2 > 0.99
    assert misses <= 1


def test_confidence_intervals_have_their_coverage():
    """40 noisy cards: the 95% intervals of m cover the truth 85-100% of the time."""
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    model = PeriodicModel(KELVIN, ["m", "c0", "k0"])
    covered = 0
    z = []
    for seed in range(40):
        card, _ = make_card(x, load, noise=0.01, seed=100 + seed)
        res = fit_card(KELVIN, card, free=["m", "c0", "k0"], start=TRUE_FREE, screen=False,
                       errors="white", model=model, n_starts=1)
        p = res.parameter("m")
        covered += p.ci_low <= TRUE["m"] <= p.ci_high
        z.append(np.log(p.value / TRUE["m"]) / p.log_stderr)
    assert 34 <= covered <= 40
    # and the standardised errors look standard normal
    assert abs(np.mean(z)) < 0.5 and 0.7 < np.std(z) < 1.4
    assert st.kstest(z, "norm").pvalue > 0.01


TRUE_FREE = {"m": 0.5, "c0": 2.0, "k0": 3.0}


def test_scale_with_every_element_free_is_not_identifiable():
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    card, _ = make_card(x, load, noise=0.003, seed=5)
    res = fit_card(KELVIN, card, free=["m", "k", "c0", "k0"], start=TRUE)
    assert not res.identifiable
    for name in ("m", "k", "c0", "k0", "scale"):
        assert res.parameter(name).stderr == np.inf
    assert res.parameter("x0").stderr < np.inf  # the origin is still determined
    assert "Multiplying every free mass, stiffness and damping" in res.verdict
    assert "+1 log m +1 log k +1 log c0 +1 log k0 +1 log scale" in res.verdict
    assert res.n_effective_parameters == 5  # six free, one direction missing
    assert res.singular_values[-1] < 1e-6
    # fixing the level (k) makes the rest identifiable again
    assert fit_card(KELVIN, card, free=["m", "c0", "k0"]).identifiable


def test_static_load_and_origin_are_confounded_but_static_load_alone_is_not():
    load = test_load()
    f_static = 30000.0
    x = harmonic_balance(load - f_static, lambda s: kelvin_h(s, **TRUE), PERIOD)
    card, _ = make_card(x, load, noise=0.003, seed=6, origin=0.0)
    both = fit_card(KELVIN, card, free=["m", "c0", "k0"], fit_static_load=True)
    assert not both.identifiable
    assert both.parameter("x0").stderr == np.inf
    assert both.parameter("F_static").stderr == np.inf
    assert "the free origin x0 absorbs" in both.verdict
    alone = fit_card(KELVIN, card, free=["m", "c0", "k0"], fit_static_load=True,
                     fit_origin=False, confidence=0.99)
    assert alone.identifiable, alone.verdict
    p = alone.parameter("F_static")
    assert p.ci_low <= f_static <= p.ci_high and p.stderr < 0.01 * f_static


def test_kelvin_and_maxwell_fit_a_card_equally():
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    card, _ = make_card(x, load, noise=0.003, seed=7)
    cmp = compare_models(card, [("kelvin", KELVIN, ["m", "c0", "k0"]),
                                ("maxwell", MAXWELL, ["m", "c0", "k0"])])
    assert [tuple(sorted(e[:2])) for e in cmp.equivalent] == [("kelvin", "maxwell")]
    assert "fit this card equally" in cmp.table()
    kel = next(r.result for r in cmp.rows if r.name == "kelvin")
    mx = next(r.result for r in cmp.rows if r.name == "maxwell")
    assert kel.rss == pytest.approx(mx.rss, rel=1e-6)
    assert abs(kel.aic - mx.aic) < 1e-3
    # the Maxwell values are the Kelvin ones mapped, up to the overall level
    # (k is fixed at 4 in both, so Maxwell's K = 4 fixes the factor)
    v = kel.values
    mapped = kelvin_to_maxwell(v["m"], 4.0, v["c0"], v["k0"])
    alpha = 4.0 / mapped["k"]
    for name in ("m", "c0", "k0"):
        assert mx.values[name] == pytest.approx(alpha * mapped[name], rel=1e-4)
    assert mx.values["scale"] == pytest.approx(alpha * v["scale"], rel=1e-4)


@pytest.mark.slow
def test_generalized_model_in_a_comparison():
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    card, _ = make_card(x, load, noise=0.003, seed=8)
    cmp = compare_models(card, [("kelvin", KELVIN, ["m", "c0", "k0"]),
                                ("generalized", GENERALIZED, ["m", "k1", "c1", "k2", "c2"])],
                         n_starts=2)
    gen = next(r.result for r in cmp.rows if r.name == "generalized")
    kel = next(r.result for r in cmp.rows if r.name == "kelvin")
    assert gen.rss <= kel.rss * (1 + 1e-6)  # it contains the standard linear solid
    assert "AIC" in cmp.table() and cmp.rows[0].delta_aic == 0.0


def test_shipped_cards_fit():
    card = read_card(ROOT / "netlists" / "data" / "cards" / "kelvin_known.csv")
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"], confidence=0.99)
    assert res.identifiable, res.verdict
    for name, value in TRUE_FREE.items():  # the values the card was made with
        p = res.parameter(name)
        assert p.ci_low <= value <= p.ci_high, (name, p)
    rod = read_card(ROOT / "netlists" / "data" / "cards" / "rodstring_20seg.csv")
    res = fit_card(KELVIN, rod, free=["m", "c0", "k0"])
    assert res.nrmse < 0.03 and res.r2 > 0.99
    assert res.residual_autocorrelation > 0.9  # model mismatch, and the report says so
    assert "model mismatch" in res.verdict
    obj = res.to_json()
    assert {"parameters", "correlation", "nrmse", "r2", "iterations", "seconds",
            "identifiable", "verdict"} <= set(obj)


def test_setup_errors():
    card = read_card(ROOT / "netlists" / "data" / "cards" / "kelvin_known.csv")
    with pytest.raises(FitError, match=r"no parameter 'mass'.*parameters: W0, c0, k, k0, m"):
        fit_card(KELVIN, card, free=["mass"])
    with pytest.raises(FitError, match="only sets a source value"):
        fit_card(KELVIN, card, free=["W0"])
    with pytest.raises(FitError, match="outside its bounds"):
        fit_card(KELVIN, card, free=["m"], bounds={"m": (2.0, 3.0)})
    with pytest.raises(FitError, match="not free"):
        fit_card(KELVIN, card, free=["m"], start={"k": 2.0})
    with pytest.raises(FitError, match="not a force source"):
        fit_card(KELVIN, card, free=["m"], source="K1")


def test_plots_take_axes_and_return_them(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from ve_circuits.wells.fit_plots import fit_figure, plot_card_overlay, plot_residuals

    card = read_card(ROOT / "netlists" / "data" / "cards" / "kelvin_known.csv")
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"], start=TRUE_FREE, screen=False)
    ax1, ax2 = Figure().subplots(1, 2)
    assert plot_card_overlay(card, [("kelvin", res.position)], ax=ax1) is ax1
    assert plot_residuals(card, [("kelvin", res.residuals)], ax=ax2) is ax2
    assert ax1.get_xlabel() == "polished-rod position [in]"
    assert ax1.get_ylabel() == "polished-rod load [lbf]"
    fig = fit_figure(card, [("kelvin", res.position, res.residuals)], path=tmp_path / "f.png")
    assert len(fig.axes) == 2 and (tmp_path / "f.png").stat().st_size > 10_000


def test_wide_intervals_are_called_poorly_determined():
    """Noise of half the stroke leaves every interval wide: the verdict must say so;
    at 0.1 % noise (recovery test level) it must not."""
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    noisy, _ = make_card(x, load, noise=0.5, seed=4)
    res = fit_card(KELVIN, noisy, free=["m", "c0", "k0"])
    wide = [p.name for p in res.parameters if p.free and p.log_stderr is not None
            and p.ci_high / p.ci_low > 100]
    assert wide, "half-stroke noise should leave some interval wider than a factor 100"
    assert "Poorly determined" in res.verdict
    for name in wide:
        assert name in res.verdict.split("Poorly determined:")[1].split("(")[0]
    clean, _ = make_card(x, load, noise=0.001, seed=4)
    assert "Poorly determined" not in fit_card(KELVIN, clean, free=["m", "c0", "k0"]).verdict


# ---------------------------------------------------------------------------
# when a fit is not to be believed (each warning: a card that triggers it, one that does not)
# ---------------------------------------------------------------------------


def true_card(seed: int = 11, noise: float = 0.003):
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **TRUE), PERIOD)
    return make_card(x, load, noise=noise, seed=seed)[0]


def test_a_resonance_tuned_to_a_harmonic_is_not_to_be_believed():
    """A Kelvin model with a nearly rigid dashpot is an almost undamped m-k oscillator;
    tuned to the 2nd harmonic (m = k / (2 w0)^2), its card fits well and is flagged."""
    w0 = 2 * np.pi / PERIOD
    tuned = {"m": 4.0 / (2 * w0) ** 2, "k": 4.0, "c0": 400.0, "k0": 3.0}
    load = test_load()
    x = harmonic_balance(load, lambda s: kelvin_h(s, **tuned), PERIOD)
    card, _ = make_card(x, load, noise=1e-4, seed=12)
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"], start={"m": tuned["m"], "c0": 400.0,
                                                              "k0": 3.0})
    assert any("tuned a resonance to the pumping rate" in w and "harmonic 2" in w
               for w in res.warnings), res.warnings
    assert not res.believable and res.nrmse < 1e-3
    pole = max(res.poles, key=lambda p: p.imag)
    assert abs(abs(pole) / (2 * w0) - 1) < 0.03 and -pole.real / abs(pole) < 0.05
    plain = fit_card(KELVIN, true_card(), free=["m", "c0", "k0"])
    assert plain.warnings == () and plain.believable


def test_a_single_sinusoid_position_is_not_to_be_believed():
    t = np.arange(N + 1) * PERIOD / N
    load = np.append(test_load(), test_load()[0])
    pos = 1.27 * (1 - np.cos(2 * np.pi * t / PERIOD))
    card = Card(t=t, position=pos, load=load, period=PERIOD, position_unit="in",
                load_unit="lbf")
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"], n_starts=1)
    assert any(w.startswith("the position is one sinusoid") for w in res.warnings)
    rich = pos + 0.02 * 1.27 * np.sin(4 * np.pi * t / PERIOD)  # 2 % second harmonic
    res = fit_card(KELVIN, Card(t=t, position=rich, load=load, period=PERIOD), free=["m"],
                   n_starts=1)
    assert not any("sinusoid" in w for w in res.warnings)


def test_a_negative_scale_is_not_to_be_believed():
    card = true_card()
    flipped = Card(t=card.t, position=-card.position, load=card.load, period=card.period)
    res = fit_card(KELVIN, flipped, free=["m", "c0", "k0"])
    assert res.values["scale"] < 0
    assert any("scale factor is negative" in w for w in res.warnings) and not res.believable
    assert all(v < 0 for _, v, *_ in res.per_card_unit)
    good = fit_card(KELVIN, card, free=["m", "c0", "k0"])
    assert good.values["scale"] > 0 and not good.warnings


def test_a_parameter_at_its_bound_is_in_the_verdict():
    card = true_card()
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"], bounds={"m": (0.6, 10.0)},
                   start={"m": 1.0})
    assert res.parameter("m").at_bound and res.values["m"] == pytest.approx(0.6)
    assert "m ended on its bound" in res.verdict and not res.believable
    assert "bound" not in fit_card(KELVIN, card, free=["m", "c0", "k0"]).verdict


def test_spm_unknown_is_refused_and_the_values_scale_with_the_period():
    """No spm and no time: refused.  Same samples, two periods given: the NRMSE is the same
    and m scales as T^2 (time scaling t -> a t maps m s^2 to m s^2 / a^2)."""
    card = true_card()
    body = "".join(f"{k},{x / 0.0254:.9f},{f / 4.4482216152605:.6f}\n" for k, (x, f) in
                   enumerate(zip(card.position[:-1], card.load[:-1], strict=True)))
    text = "# units: position=in, load=lbf\nindex,position,load\n" + body
    with pytest.raises(ValueError, match="no strokes per minute"):
        read_card_text(text)  # no silent period: refused
    res = fit_card(KELVIN, read_card_text(text, spm=10.0), free=["m", "c0", "k0"])
    slow = fit_card(KELVIN, read_card_text(text, spm=5.0), free=["m", "c0", "k0"])
    assert slow.warnings == () and res.warnings == ()
    assert slow.nrmse == pytest.approx(res.nrmse, rel=1e-6)
    # k = 4 is fixed, so the time scaling shows up in m relative to k: m ~ T^2
    assert slow.values["m"] / res.values["m"] == pytest.approx((12.0 / 6.0) ** 2, rel=1e-4)


def read_card_text(text: str, **kw):
    from ve_circuits.wells.cards import parse_card

    return parse_card(text, source="index.csv", **kw)


def test_the_papers_model_per_unit_of_the_real_card():
    """Dividing every mass, stiffness and damping by the scale gives the model whose
    displacement is the card's: check it by simulating that model with scale 1."""
    card = true_card()
    res = fit_card(KELVIN, card, free=["m", "c0", "k0"])
    per = {n: v for n, v, *_ in res.per_card_unit}
    s = res.values["scale"]
    assert per["m"] == pytest.approx(res.values["m"] / s) and per["k"] == pytest.approx(4 / s)
    direct = harmonic_balance(card.load[:-1], lambda z: kelvin_h(z, per["m"], per["k"],
                                                                per["c0"], per["k0"]), PERIOD)
    fitted = res.position[:-1] - res.values["x0"]
    np.testing.assert_allclose(direct - direct.mean(), fitted - fitted.mean(),
                               atol=1e-6 * card.stroke)
    lbf_per_in = 4.4482216152605 / 0.0254
    k_card = next(cv for n, _, _, cv, cu in res.per_card_unit if n == "k")
    assert k_card == pytest.approx(4 / s / lbf_per_in) and "lbf/in" in res.report()


@pytest.mark.slow
def test_a_bigger_model_is_started_from_the_smaller_ones_optimum():
    """Generalized Maxwell contains Kelvin (arm 2 off, Kelvin -> Maxwell mapped); from
    poor defaults and one start it stalls far worse, and must be restarted."""
    text = (ROOT / "netlists" / "generalized.net").read_text().replace(
        ".param m=1 k=4 k1=4 c1=0.2 k2=4 c2=2", ".param m=30 k=4 k1=0.01 c1=300 k2=0.01 c2=300")
    from ve_circuits.netlist.parser import parse_netlist

    poor = parse_netlist(text, source="poor_start.net")
    card = read_card(ROOT / "netlists" / "data" / "cards" / "kelvin_known.csv")
    alone = fit_card(poor, card, free=["m", "k1", "c1", "k2", "c2"], n_starts=1)
    kel = fit_card(KELVIN, card, free=["m", "c0", "k0"], n_starts=1)
    assert alone.rss > 10 * kel.rss  # the trigger: on its own it fits far worse
    cmp = compare_models(card, [("kelvin", KELVIN, ["m", "c0", "k0"]),
                                ("generalized", poor, ["m", "k1", "c1", "k2", "c2"])],
                         n_starts=1)
    gen = next(r for r in cmp.rows if r.name == "generalized")
    kr = next(r for r in cmp.rows if r.name == "kelvin")
    assert gen.result.rss <= kr.result.rss * (1 + 1e-6)
    assert any("generalized contains kelvin" in n for n in cmp.notes)
    assert gen.rank == kr.rank and gen.tied  # the same response: not ranked apart
    # good defaults: it already fits as well, no restart is needed or said
    plain = compare_models(card, [("kelvin", KELVIN, ["m", "c0", "k0"]),
                                  ("generalized", GENERALIZED, ["m", "k1", "c1", "k2", "c2"])],
                           n_starts=1)
    assert not any("started from" in n for n in plain.notes)


def test_compare_ranks_only_real_differences():
    card = true_card()
    cmp = compare_models(card, [("kelvin", KELVIN, ["m", "c0", "k0"]),
                                ("maxwell", MAXWELL, ["m", "c0", "k0"]),
                                ("mass only", KELVIN, ["m"])], n_starts=1)
    ranks = {r.name: (r.rank, r.tied) for r in cmp.rows}
    assert ranks["kelvin"] == ranks["maxwell"] == (1, True)
    assert ranks["mass only"] == (2, False)
    table = cmp.table().splitlines()
    assert table[1].startswith("1=") and table[2].startswith("1=")
    assert table[3].startswith("2 ") and "mass only" in table[3]


@pytest.mark.slow
def test_a_fit_worse_than_the_mean_is_not_to_be_believed():
    # R^2 < 0: the model's position is further from the card's than the card's own mean
    # is -- no fit, however well its intervals are determined.  The paper's Kelvin model
    # (seed-paper units, scale fixed at 1) against a real rod-string card is one: it used
    # to print 'identifiable: yes' and exit 0 with R^2 = -5e7.
    import subprocess
    import sys
    from pathlib import Path

    import numpy as np

    from ve_circuits.wells.cards import Card
    from ve_circuits.wells.fit import not_to_be_believed

    t = np.linspace(0, 10, 41)
    x = 1 - np.cos(2 * np.pi * t / 10) + 0.3 * np.sin(6 * np.pi * t / 10)
    card = Card(t=t, position=x, load=1e4 + 1e3 * np.sin(2 * np.pi * t / 10), period=10.0,
                spm_known=True)
    assert not not_to_be_believed(card, 1.0, [], r2=0.5)
    assert any("worse than its mean" in w for w in not_to_be_believed(card, 1.0, [], r2=-0.1))
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "fit", "netlists/kelvin.net",
                           "--card", "netlists/data/cards/rodstring_20seg.csv"], cwd=root,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    assert "worse than its mean" in done.stdout and "NOT TO BE BELIEVED" in done.stdout
