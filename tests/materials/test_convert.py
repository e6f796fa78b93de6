"""Parameter maps between equivalent networks, checked by hand algebra and by the functions."""

from __future__ import annotations

import pytest
import sympy as sp

from ve_circuits.materials.convert import ConversionError, equivalent
from ve_circuits.materials.functions import material_functions
from ve_circuits.netlist.parser import parse_netlist, read_netlist

E0, E1, eta1, P1, P2, Q2 = sp.symbols("E0 E1 eta1 P1 P2 Q2")
LIB = ".include ve:models.lib\n"


def test_zener_to_poynting_thomson_by_hand():
    zener = parse_netlist(LIB + "X1 a 0 ZENER E0=E0 E1=E1 eta1=eta1")
    pth = parse_netlist(LIB + "X1 a 0 PTH E1=P1 E2=P2 eta2=Q2")
    got = equivalent(zener, pth).mapping
    # by hand: glassy E0+E1 is PTH's series spring; equal rubbery moduli
    # 1/E0 = 1/(E0+E1) + 1/P2; equal retardation times eta1 (E0+E1)/(E0 E1) = Q2/P2
    p2 = E0 * (E0 + E1) / E1
    assert sp.simplify(got["P1"] - (E0 + E1)) == 0
    assert sp.simplify(got["P2"] - p2) == 0
    assert sp.simplify(got["Q2"] - eta1 * (E0 + E1) / (E0 * E1) * p2) == 0


def test_poynting_thomson_to_zener_and_back_is_the_identity():
    pth = parse_netlist(LIB + "X1 a 0 PTH E1=P1 E2=P2 eta2=Q2")
    zener = parse_netlist(LIB + "X1 a 0 ZENER E0=E0 E1=E1 eta1=eta1")
    there = equivalent(pth, zener).mapping
    back = equivalent(zener, pth).mapping
    sub = {E0: there["E0"], E1: there["E1"], eta1: there["eta1"]}
    for name, original in (("P1", P1), ("P2", P2), ("Q2", Q2)):
        assert sp.simplify(back[name].subs(sub) - original) == 0


def test_the_papers_kelvin_and_maxwell_pair_matches_kelvin_to_maxwell():
    from ve_circuits.wells.fit import kelvin_to_maxwell

    eq = equivalent(read_netlist("netlists/kelvin.net"), read_netlist("netlists/maxwell.net"),
                    port_a="top,0", port_b="top,0")
    m, k, c0, k0 = sp.symbols("m k c0 k0")
    assert eq.mapping["m"] == m
    assert sp.simplify(eq.mapping["k"] - k * k0 / (k + k0)) == 0
    nums = eq.numbers({m: 1, k: 4, c0: sp.Rational(1, 5), k0: 4})
    assert nums == pytest.approx(kelvin_to_maxwell(1, 4, 0.2, 4))


def test_generalized_kelvin_to_maxwell_by_partial_fractions_gives_the_same_functions():
    kel = parse_netlist(LIB + "X1 a 0 GKELVIN3 E0=7 E1=2 eta1=1 E2=3 eta2=10 E3=5 eta3=100")
    eq = equivalent(kel, "GMAXWELL3")
    args = " ".join(f"{k}={float(v):.17g}" for k, v in eq.mapping.items())
    wie = parse_netlist(LIB + f"X1 a 0 GMAXWELL3 {args}")
    Ga, Ja, _ = material_functions(kel, "a,0").numeric_functions()
    Gb, Jb, _ = material_functions(wie, "a,0").numeric_functions()
    import numpy as np

    tt = np.logspace(-3, 4, 30)
    assert Gb(tt) == pytest.approx(Ga(tt), rel=1e-12)
    assert Jb(tt) == pytest.approx(Ja(tt), rel=1e-12)
    # and back to the Kelvin chain: the original units (in some order)
    back = equivalent(wie, "GKELVIN3").numbers()
    units = sorted((back[f"E{i}"], back[f"eta{i}"]) for i in (1, 2, 3))
    flat = [x for unit in units for x in unit]
    assert flat == pytest.approx([2, 1, 3, 10, 5, 100], rel=1e-10)
    assert back["E0"] == pytest.approx(7, rel=1e-12)


def test_generalized_maxwell_two_arms_symbolic_glassy_modulus():
    g2 = parse_netlist(LIB + "X1 a 0 GMAXWELL2 Einf=Einf E1=E1 eta1=eta1 E2=E2 eta2=eta2")
    got = equivalent(g2, "GKELVIN2").mapping
    assert sp.expand(got["E0"] - sp.Symbol("Einf") - E1 - sp.Symbol("E2")) == 0


def test_refusals_say_why():
    zener = parse_netlist(LIB + "X1 a 0 ZENER E0=E0 E1=E1 eta1=eta1")
    burgers = parse_netlist(LIB + "X1 a 0 BURGERS E1=a1 eta1=b1 E2=a2 eta2=b2")
    with pytest.raises(ConversionError, match=r"operator order .* \(1, 1\) .* \(2, 2\)"):
        equivalent(zener, burgers)
    maxwell = parse_netlist(LIB + "X1 a 0 MAXWELL E=a1 eta=b1")
    with pytest.raises(ConversionError, match="no positive values of a1, b1"):
        equivalent(zener, maxwell)
    with pytest.raises(ConversionError, match="1 relaxation time"):
        equivalent(zener, "GMAXWELL2")
    fluid = parse_netlist(LIB + "X1 a 0 MAXWELL E=a1 eta=b1")
    with pytest.raises(ConversionError, match="grows without bound"):
        equivalent(fluid, "GKELVIN1")
    two_springs = parse_netlist("K1 a m k1\nK2 m 0 k2")
    one = parse_netlist("K1 a 0 q")
    k1, k2 = sp.symbols("k1 k2")
    assert sp.simplify(equivalent(two_springs, one).mapping["q"] - k1 * k2 / (k1 + k2)) == 0
    with pytest.raises(ConversionError, match="no unique map"):
        equivalent(one, two_springs)
    from ve_circuits.materials.library import model_netlist

    kel3 = parse_netlist(LIB + "X1 a 0 GKELVIN3 E0=7 E1=2 eta1=1 E2=3 eta2=10 E3=5 eta3=100")
    with pytest.raises(ConversionError, match=r"7 parameters: too many .* GMAXWELLn"):
        equivalent(kel3, parse_netlist(model_netlist("GMAXWELL3")))
