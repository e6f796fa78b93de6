"""The one table of units (ve_circuits/units.py): its factors against their legal
definitions, computed here in exact rational arithmetic, and the rule that no other
module defines a unit factor or g of its own."""

from __future__ import annotations

import ast
import importlib
import math
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ve_circuits import units

PACKAGE = Path(units.__file__).parent

# The definitions (exact decimals): the international yard and pound agreement of 1959,
# standard gravity (CGPM 1901), the US gallon of 231 cubic inches, 550 ft*lbf/s.
INCH = Fraction("0.0254")
FOOT = 12 * INCH
POUND = Fraction("0.45359237")
GRAVITY = Fraction("9.80665")
POUND_FORCE = POUND * GRAVITY


def ulps(value: float, exact: Fraction) -> float:
    """How many units in the last place ``value`` is from ``exact``."""
    return abs(Fraction(value) - exact) / Fraction(math.ulp(float(exact)))


@pytest.mark.parametrize(("name", "exact", "tolerance"), [
    ("IN", INCH, 0.5), ("FT", FOOT, 0.5), ("LB", POUND, 0.5), ("G", GRAVITY, 0.5),
    ("LBF", POUND_FORCE, 0.5), ("KLBF", 1000 * POUND_FORCE, 0.5), ("KGF", GRAVITY, 0.5),
    ("PSI", POUND_FORCE / INCH**2, 1), ("KSI", 1000 * POUND_FORCE / INCH**2, 1),
    ("CP", Fraction(1, 1000), 0.5), ("BBL", 42 * 231 * INCH**3, 1),
    ("BBL_PER_DAY", 42 * 231 * INCH**3 / 86400, 1), ("SPM", Fraction(1, 60), 0.5),
    ("HP", 550 * FOOT * POUND_FORCE, 1), ("LB_FT3", POUND / FOOT**3, 0.5),
])
def test_each_factor_is_its_definition(name, exact, tolerance):
    # 0.5 ulp: correctly rounded; 1 ulp: the value the package has always used (scipy's)
    assert ulps(getattr(units, name), exact) <= tolerance


def test_the_factors_the_old_tables_had_are_kept_to_the_last_bit():
    # the values the modules defined before the one table (behaviour unchanged)
    assert units.FT == 0.3048 and units.IN == 0.0254 and units.LBF == 4.4482216152605
    assert units.PSI == 6894.757293168361 and units.KSI == 6894757.293168361
    assert units.LB_FT3 == 16.018463373960138 and units.G == 9.80665
    assert units.BBL_PER_DAY == 42 * 231 * 0.0254**3 / 86400.0


def test_the_table_holds_the_named_factors():
    table = units.UNITS
    assert table["length"]["ft"] == units.FT and table["force"]["klbf"] == units.KLBF
    assert table["pressure"]["psi"] == units.PSI and table["flow"]["bbl/d"] == units.BBL_PER_DAY
    assert table["force"]["dan"] == 10.0 and table["time"]["min"] == 60.0
    with pytest.raises(TypeError):
        table["length"]["furlong"] = 201.168  # read-only


@given(st.floats(min_value=1e-6, max_value=1e6, allow_nan=False),
       st.sampled_from([("length", "in"), ("length", "ft"), ("force", "klbf"),
                        ("pressure", "psi"), ("viscosity", "cP"), ("flow", "bbl/d"),
                        ("rate", "spm"), ("density", "lb/ft3")]))
def test_parse_then_express_is_the_number_typed(x, dim_unit):
    dimension, unit = dim_unit
    si = units.parse_quantity(f"{x!r}{unit}", dimension)
    assert si == x * units.unit_factor(dimension, unit)
    assert math.isclose(units.to_unit(si, dimension, unit), x, rel_tol=1e-15)


def test_field_fractions_and_refusals():
    assert units.parse_quantity("1 1/4 in", "length") == 1.25 * 0.0254
    with pytest.raises(ValueError, match="expected a length with a unit"):
        units.parse_quantity("7/8", "length")
    with pytest.raises(ValueError, match="finite"):
        units.parse_quantity("1e400psi", "pressure")


def test_the_old_pump_units_module_is_gone():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("ve_circuits.pump.units")


@pytest.mark.parametrize(("module", "name"), [
    ("ve_circuits.timedomain.timeresponse", "LBF"), ("ve_circuits.wells.rodstring", "G"),
    ("ve_circuits.pump.predict", "G"), ("ve_circuits.pump.predict", "HP"),
    ("ve_circuits.pump.handcalc", "G"), ("ve_circuits.figures", "KLBF"),
])
def test_public_names_are_the_tables_own(module, name):
    assert getattr(importlib.import_module(module), name) is getattr(units, name)


def test_card_and_material_tables_are_read_from_the_one_table():
    from ve_circuits.materials.data import STRESS_UNITS
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS

    assert LOAD_UNITS["lb"] == LOAD_UNITS["lbf"] == 0.45359237 * 9.80665
    assert LOAD_UNITS["kips"] == 1000 * 4.4482216152605 and LOAD_UNITS["dan"] == 10.0
    assert ulps(POSITION_UNITS["ft"], FOOT) <= 0.5 and STRESS_UNITS["ksi"] == 6894757.293168361


#: Unit factors and g as floats: a module that writes one of these has its own table.
_FACTORS = {0.0254, 0.3048, 4.4482216152605, 4448.2216152605, 9.80665, 6894.757293168361,
            6894757.293168361, 16.018463373960138, 0.45359237, 745.6998715822701}


def _constants(tree: ast.AST) -> list[tuple[int, float]]:
    """Float literals outside docstrings (doctests may check a value independently).

    One walk of the tree: a docstring is its owner's first statement, and ``ast.walk``
    is breadth-first, so every owner is met before its docstring's constant."""
    docstrings: set[int] = set()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.FunctionDef | ast.ClassDef | ast.AsyncFunctionDef) \
                and node.body and isinstance(node.body[0], ast.Expr):
            docstrings.add(id(node.body[0].value))
        elif isinstance(node, ast.Constant) and isinstance(node.value, float) \
                and id(node) not in docstrings:
            found.append((node.lineno, node.value))
    return found


def test_no_module_but_units_defines_a_unit_factor_or_g():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "units.py" and path.parent == PACKAGE:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [f"{path.relative_to(PACKAGE)}:{line}: {value!r}"
                  for line, value in _constants(tree) if value in _FACTORS]
    assert found == []


def test_the_scan_sees_a_factor_where_there_is_one():
    # the test above can fail: the same scan finds the factors in the table itself
    tree = ast.parse("FT = 0.3048\nG = 9.80665\ndef f():\n    '''0.0254'''\n")
    assert [v for _, v in _constants(tree) if v in _FACTORS] == [0.3048, 9.80665]


def test_factors_are_scipy_constants():
    # the same floats scipy.constants has, where its float is the exact definition
    from scipy import constants as c

    for name, value in (("G", c.g), ("IN", c.inch), ("LBF", c.pound_force), ("KGF", c.kgf),
                        ("PSI", c.psi), ("BBL", c.barrel), ("HP", c.hp),
                        ("BBL_PER_DAY", c.barrel / c.day), ("SPM", 1 / c.minute)):
        assert getattr(units, name) == value, name


def test_field_figures_by_hand():
    # 1 in-klb = 0.0254 m x 4448.2216152605 N; 0.1166 D^2 S N bbl/d is pi/4 in^2 in / min
    assert units.unit_factor("torque", "in-klb") == pytest.approx(112.984829027617, rel=1e-12)
    per = math.pi / 4 * units.IN**3 / 60 / units.BBL_PER_DAY
    assert per == pytest.approx(0.1166, abs=5e-5)


def test_units_import_no_scipy():
    # a command's start-up reads the table: it must not pull in scipy
    done = subprocess.run([sys.executable, "-c", "import sys, ve_circuits.units; "
                           "print('scipy' in sys.modules)"], capture_output=True, text=True,
                          check=True, timeout=60)
    assert done.stdout.strip() == "False"


def test_unit_systems_are_coherent_by_the_definitions():
    """One klbf/in is 4448.2216152605 N / 0.0254 m; mass in klbf*s^2/in has the same factor
    (F = m a with a in in/s^2); the named systems and FORCE/LENGTH; bad names list the table."""
    from ve_circuits.units import unit_system

    paper = unit_system("paper")
    assert paper.factor("N/m") == pytest.approx(4448.2216152605 / 0.0254, rel=1e-15)
    assert paper.factor("kg") == paper.factor("N*s/m") == paper.factor("N/m")
    assert paper.factor("m/s") == paper.factor("m") == 0.0254
    assert paper.factor("N") == 4448.2216152605
    assert paper.label("m/s²") == "in/s²" and paper.label("N*s/m") == "klbf*s/in"
    assert unit_system(" Field ").factor("N") == 4.4482216152605
    assert unit_system("kN/mm").factor("N/m") == pytest.approx(1e6, rel=1e-15)
    assert unit_system("si").label("Pa") == "Pa"
    for bad in ("klbf", "in/klbf", "furlong/in", "paperr"):
        with pytest.raises(ValueError, match="FORCE/LENGTH with FORCE one of n, dan"):
            unit_system(bad)
    with pytest.raises(KeyError, match="not a mechanical unit"):
        paper.label("Pa")
