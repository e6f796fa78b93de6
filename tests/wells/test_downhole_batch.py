"""The batch downhole path: chain matrices cached, one FFT a batch, the dissipation in closed form.

References written here, independent of the library's closed form: the pump end of every
harmonic by inverting the string's chain matrix (``det M = 1``), and the damping's
dissipation by Gauss-Legendre quadrature of the field ``[u(y), T(y)] = M_y [U, T]`` of
each section, ``M_y`` the chain matrix of its lowest ``y`` metres
(``rho A c w^2 |u|^2 + A E w Im f |u'|^2``, ``u' = T / (A E f)``).
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from ve_circuits.wells.downhole import downhole_card, downhole_cards, surface_card
from ve_circuits.wells.line import Damping, section_chain, string_chain
from ve_circuits.wells.rodstring import rod_string

IN, LBF = 0.0254, 4.4482216152605
T, N = 7.5, 240
# a 25 ft sinker bar: short sections take the small-|gamma L| series of the closed form
RODS = rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900), (1.5, 25)], units="oilfield",
                  fluid_sg=1.0)
MODELS = [Damping("viscous", c=0.35), Damping("kelvin-voigt", tau=0.02),
          Damping("maxwell", tau=2.0), Damping("sls", ratio=0.4, tau=0.3),
          Damping("viscous", c=4.0)]


def card(seed: int = 0, *, n: int = N, period: float = T) -> SimpleNamespace:
    t = np.arange(n) * period / n
    th = 2 * np.pi * t / period
    x = 43 * IN * (1 - np.cos(th)) + 5 * IN * np.sin(2 * th)
    fp = np.interp(t / period, [0, 0.08, 0.2, 0.55, 0.7, 1], [0, 0, 1, 1, 0, 0])
    fp = fp * (5000 + 100 * seed) * LBF
    load, _ = surface_card(t, x, fp, period=period, rods=RODS, damping=MODELS[0])
    load = load + 30 * LBF * np.random.default_rng(seed).standard_normal(n)
    return SimpleNamespace(t=np.append(t, period), position=np.append(x, x[0]),
                           load=np.append(load, load[0]), period=period, source=f"c{seed}")


def reference(c: SimpleNamespace, damping: Damping, k: int) -> tuple[np.ndarray, float]:
    """Pump-end harmonics and the damping work per stroke, by inversion and quadrature."""
    n = c.t.size - 1
    omega = 2 * np.pi * np.arange(1, k + 1) / c.period
    s = 1j * omega
    m = string_chain(s, RODS.sections, damping)
    u0 = np.fft.rfft(c.position[:-1])[1:k + 1] / n
    f0 = np.fft.rfft(c.load[:-1])[1:k + 1] / n
    u, t = m[:, 1, 1] * u0 - m[:, 0, 1] * f0, -m[:, 1, 0] * u0 + m[:, 0, 0] * f0
    pump = t.copy()
    fac = damping.modulus_factor(s)
    y01, w01 = np.polynomial.legendre.leggauss(160)
    power = np.zeros(k)
    for sec in reversed(RODS.sections):
        kw = {"area": sec.area, "modulus": sec.modulus, "density": sec.density,
              "damping": damping}
        for y, w in zip(0.5 * (y01 + 1) * sec.length, 0.5 * w01 * sec.length, strict=True):
            my = section_chain(s, length=y, **kw)
            uy = my[:, 0, 0] * u + my[:, 0, 1] * t
            strain = (my[:, 1, 0] * u + my[:, 1, 1] * t) / (sec.area * sec.modulus * fac)
            power += w * (sec.density * sec.area * damping.frame() * omega**2 * abs(uy) ** 2
                          + sec.area * sec.modulus * omega * fac.imag * abs(strain) ** 2)
        top = section_chain(s, length=sec.length, **kw)
        u, t = top[:, 0, 0] * u + top[:, 0, 1] * t, top[:, 1, 0] * u + top[:, 1, 1] * t
    return pump, float(c.period * 2 * np.sum(power))


@pytest.mark.parametrize("damping", MODELS, ids=lambda d: d.describe())
def test_closed_form_dissipation_and_pump_card_agree_with_quadrature(damping):
    c = card(3)
    k = 30
    dh = downhole_cards([c], RODS, damping=damping, harmonics=k)[0]
    pump, work = reference(c, damping, k)
    assert dh.damping_work == pytest.approx(work, rel=1e-12)
    got = np.fft.rfft(dh.pump_load[:-1])[1:k + 1] / N
    assert np.max(np.abs(got - pump)) < 1e-12 * np.ptp(dh.pump_load)
    assert abs(dh.energy_residual) < 1e-12


def test_batch_of_mixed_cards_is_each_card_alone_in_order():
    cards = [card(0), card(1, n=180), card(2, period=6.0), card(3), card(4, n=181)]
    batch = downhole_cards(cards, RODS, damping=MODELS[1], harmonics=25)
    assert [b.source for b in batch] == [c.source for c in cards]
    for c, b in zip(cards, batch, strict=True):
        one = downhole_card(c, RODS, damping=MODELS[1], harmonics=25)
        assert b.period == c.period and b.t.size == c.t.size
        np.testing.assert_array_equal(b.pump_load, one.pump_load)
        _, work = reference(c, MODELS[1], 25)
        assert b.damping_work == pytest.approx(work, rel=1e-12)


def test_the_cache_is_keyed_on_the_rods_and_the_harmonics():
    c = card(5)
    other = rod_string([("7/8", 4525)], units="oilfield", fluid_sg=1.0)
    first = downhole_card(c, RODS, damping=MODELS[0], harmonics=20)
    second = downhole_card(c, other, damping=MODELS[0], harmonics=20)
    third = downhole_card(c, RODS, damping=MODELS[0], harmonics=21)
    assert first.damping_work != second.damping_work != third.damping_work
    assert first.damping_work == pytest.approx(reference(c, MODELS[0], 20)[1], rel=1e-12)
    assert third.damping_work == pytest.approx(reference(c, MODELS[0], 21)[1], rel=1e-12)
    # a caller writing into a result does not spoil the next (the cache's arrays are shared)
    first.pump_load[:] = 0.0
    again = downhole_card(c, RODS, damping=MODELS[0], harmonics=20)
    assert np.ptp(again.pump_load) > 1000 and again.damping_work == first.damping_work


def test_lumped_batch_closes_the_energy_balance_per_card():
    cards = [card(s) for s in range(3)]
    for dh in downhole_cards(cards, RODS, damping=MODELS[3], harmonics=20, method="lumped",
                             segments=6):
        assert abs(dh.energy_residual) < 1e-12 and dh.segments == 6


def test_a_thousand_cards_take_well_under_a_second_of_cpu():
    # the quadrature path took about 4 s of CPU for these 1,000 cards; the target is 0.1 s
    base = [card(s) for s in range(10)]
    cards = [SimpleNamespace(**{**vars(base[i % 10]), "load": base[i % 10].load * (1 + 1e-4 * i)})
             for i in range(1000)]
    downhole_cards(cards[:2], RODS, damping=MODELS[0], harmonics=30)
    t0 = time.process_time()
    out = downhole_cards(cards, RODS, damping=MODELS[0], harmonics=30)
    took = time.process_time() - t0
    assert len(out) == 1000 and max(abs(d.energy_residual) for d in out) < 1e-12
    assert took < 0.5


def test_rods_that_cannot_be_hashed_are_computed_without_the_cache():
    c = card(6)
    loose = SimpleNamespace(sections=list(RODS.sections), fluid_sg=RODS.fluid_sg,
                            buoyant_weight=RODS.buoyant_weight, length=RODS.length,
                            travel_time=RODS.travel_time)
    dh = downhole_card(c, loose, damping=MODELS[0], harmonics=20)
    assert dh.damping_work == pytest.approx(reference(c, MODELS[0], 20)[1], rel=1e-12)
