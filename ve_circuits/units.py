"""Units: SI inside, oilfield and SI at the edges -- the one table of the project.

Every factor is an exact definition, the value :mod:`scipy.constants` gives (inch,
pound-force, barrel of 42 US gallons, standard gravity, ...; foot and pound as exact
decimals, where scipy's floats are one ulp off), written out so that importing this
module imports no scipy (a command's start-up); ``tests/test_units.py`` checks each
against its legal definition and against scipy.constants.  Everything
inside ve_circuits is SI (m, s, kg, N, Pa, Pa*s, m^3/s, N*m, W); a number a user
types or reads is converted here and nowhere else.

``parse_quantity("1.75in", "length")`` reads a number with its unit;
``to_unit(value, "force", "klbf")`` expresses an SI value in a unit;
``UNITS[dimension]`` is the table (lower-case unit name -> SI factor).

Examples
--------
>>> round(parse_quantity("2500 psi", "pressure") / 1e6, 4)
17.2369
>>> round(to_unit(4448.2216152605, "force", "klbf"), 12)
1.0
>>> G == 9.80665 and LBF == 4.4482216152605
True
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

__all__ = [
    "BBL",
    "BBL_PER_DAY",
    "CP",
    "FT",
    "HP",
    "IN",
    "KGF",
    "KLBF",
    "KSI",
    "LB",
    "LBF",
    "LB_FT3",
    "PSI",
    "SPM",
    "STANDARD_ATMOSPHERE",
    "SYSTEMS",
    "UNITS",
    "WATER_DENSITY",
    "G",
    "UnitSystem",
    "parse_quantity",
    "to_unit",
    "unit_factor",
    "unit_system",
]


def _exact(value: float, scale: float) -> float:
    """``value * scale`` of two decimal definitions (each read from its shortest repr),
    rounded once: ``1e3 * PSI`` in floats is one ulp off 6894757.293168361."""
    return float(Fraction(repr(value)) * Fraction(repr(scale)))


G: float = 9.80665  #: standard gravity [m/s^2] (9.80665, exact)
IN: float = 0.0254  #: m (0.0254, exact)
FT: float = 0.3048  #: m (exact; scipy's foot, 12 * inch in floats, is one ulp below)
LB: float = 0.45359237  #: kg (exact; scipy's pound is one ulp below)
LBF: float = 4.4482216152605  #: N (4.4482216152605, exact)
KLBF: float = 1e3 * LBF  #: N
KGF: float = G  #: N (9.80665, exact)
PSI: float = LBF / IN**2  #: Pa (6894.757...)
KSI: float = _exact(PSI, 1e3)  #: Pa
STANDARD_ATMOSPHERE: float = 101325.0  #: Pa: absolute = gauge + this (the gas laws)
CP: float = 1e-3  #: Pa*s (one centipoise)
BBL: float = 42 * (231 * IN**3)  #: m^3 (42 US gal, 0.158987...)
BBL_PER_DAY: float = BBL / 86400.0  #: m^3/s
SPM: float = 1.0 / 60.0  #: Hz (one stroke a minute)
HP: float = 550 * (12 * IN) * LBF  #: W (550 ft*lbf/s, mechanical horsepower)
LB_FT3: float = LB / FT**3  #: kg/m^3 per lb/ft^3 (16.018...)
#: Density of fresh water for specific gravity 1 [kg/m^3] (999.0, at 60 F / 15.6 C).
WATER_DENSITY: float = 999.0

_TABLE: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "km": 1e3, "in": IN,
               "ft": FT, "mil": 1e-3 * IN, "thou": 1e-3 * IN},
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0, "d": 86400.0},
    "mass": {"kg": 1.0, "g": 1e-3, "t": 1e3, "lb": LB},
    "force": {"n": 1.0, "dan": 10.0, "kn": 1e3, "mn": 1e6, "lbf": LBF, "klbf": KLBF, "kip": KLBF,
              "kgf": KGF, "tf": 1e3 * KGF},
    "pressure": {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "gpa": 1e9, "bar": 1e5, "psi": PSI,
                 "ksi": KSI},
    "modulus": {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "gpa": 1e9, "psi": PSI, "ksi": KSI,
                "mpsi": 1e6 * PSI},
    "viscosity": {"pa*s": 1.0, "pas": 1.0, "pa.s": 1.0, "mpa*s": 1e-3, "mpas": 1e-3,
                  "mpa.s": 1e-3, "cp": CP, "p": 0.1},
    "rate": {"spm": SPM, "hz": 1.0, "1/s": 1.0, "1/min": SPM, "rpm": SPM},
    "density": {"kg/m3": 1.0, "kg/m^3": 1.0, "g/cm3": 1000.0, "lb/ft3": LB_FT3},
    "flow": {"m3/s": 1.0, "m^3/s": 1.0, "m3/d": 1.0 / 86400.0, "bbl/d": BBL_PER_DAY,
             "bpd": BBL_PER_DAY, "l/s": 1e-3},
    "velocity": {"m/s": 1.0, "ft/s": FT, "in/s": IN},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0, "ft/s^2": FT, "ft/s2": FT, "in/s^2": IN,
                     "in/s2": IN},
    "torque": {"n*m": 1.0, "nm": 1.0, "kn*m": 1e3, "in*lbf": IN * LBF, "in-lb": IN * LBF,
               "in*klbf": IN * KLBF, "in-klb": IN * KLBF, "ft*lbf": FT * LBF},
    "energy": {"j": 1.0, "kj": 1e3, "kwh": 3.6e6, "in*lbf": IN * LBF, "ft*lbf": FT * LBF},
    "power": {"w": 1.0, "kw": 1e3, "hp": HP},
    "weight_per_length": {"n/m": 1.0, "lbf/ft": LBF / FT, "lb/ft": LBF / FT},
}

#: dimension -> unit (lower case) -> SI factor; read-only.
UNITS: Mapping[str, Mapping[str, float]] = MappingProxyType(
    {dim: MappingProxyType(table) for dim, table in _TABLE.items()})

_EXAMPLE = {"length": "in", "time": "s", "mass": "kg", "force": "lbf", "pressure": "psi",
            "modulus": "psi", "viscosity": "cP", "rate": "spm", "density": "kg/m3",
            "flow": "bbl/d", "velocity": "m/s", "acceleration": "ft/s^2", "torque": "in-klb",
            "energy": "J", "power": "hp", "weight_per_length": "lb/ft"}

#: a field fraction of a length: "7/8in", "1-1/4in", "1 1/4 in"
_FRACTION = re.compile(r"^\s*(?:(\d+)[\s-]+)?(\d+)\s*/\s*(\d+)\s*([A-Za-z]+)\s*$")
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/*.^0-9-]*)\s*$")


def unit_factor(dimension: str, unit: str) -> float:
    """The SI value of one ``unit`` of ``dimension``.

    Raises ``KeyError`` naming the accepted units for an unknown dimension or unit.

    >>> unit_factor("force", "klbf")
    4448.2216152605
    >>> unit_factor("length", "furlong")
    Traceback (most recent call last):
    ...
    KeyError: "'furlong' is not a length unit (one of m, mm, cm, um, km, in, ft, mil, thou)"
    """
    if dimension not in _TABLE:
        raise KeyError(f"{dimension!r} is not a dimension (one of {', '.join(_TABLE)})")
    table = _TABLE[dimension]
    try:
        return table[unit.strip().lower()]
    except KeyError:
        raise KeyError(f"{unit!r} is not a {dimension.replace('_', ' ')} unit "
                       f"(one of {', '.join(table)})") from None


def parse_quantity(text: str, dimension: str, *, default_unit: str | None = None) -> float:
    """The SI value of ``text`` (a number with a unit of ``dimension``).

    Raises ``ValueError`` naming the accepted units when the text is not a
    finite number followed by one of them (a bare number needs ``default_unit``).

    Examples
    --------
    >>> round(parse_quantity("1.75in", "length"), 6)
    0.04445
    >>> round(parse_quantity("2500 psi", "pressure") / 1e6, 4)
    17.2369
    >>> parse_quantity("1cP", "viscosity")
    0.001
    >>> parse_quantity("7/8in", "length") == 0.875 * IN, parse_quantity("1-1/4in", "length")
    (True, 0.03175)
    >>> parse_quantity("3", "pressure")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: '3': expected a pressure with a unit (one of pa, kpa, ..., psi, ksi), e.g. 3psi
    """
    table = _TABLE[dimension]
    accepted = ", ".join(table)
    fraction = _FRACTION.match(text) if dimension == "length" else None
    if fraction and fraction.group(4).lower() in table and int(fraction.group(3)) > 0:
        whole, num, den, unit = fraction.groups()
        return (int(whole or 0) + int(num) / int(den)) * table[unit.lower()]
    match = _NUMBER.match(text)
    unit = (match.group(2) if match else "").lower() or (default_unit or "").lower()
    if match is None or unit not in table:
        example = f"{match.group(1) if match else '1'}{_EXAMPLE[dimension]}"
        raise ValueError(f"{text!r}: expected a {dimension.replace('_', ' ')} with a unit "
                         f"(one of {accepted}), e.g. {example}")
    value = float(match.group(1)) * table[unit]
    if not math.isfinite(value):
        raise ValueError(f"{text!r}: expected a finite {dimension.replace('_', ' ')}")
    return value


def to_unit(value: float, dimension: str, unit: str) -> float:
    """An SI value expressed in ``unit``.

    >>> round(to_unit(1e-5, "flow", "bbl/d"), 3)
    5.434
    >>> round(to_unit(1.0, "torque", "in-klb"), 6)
    0.008851
    """
    return value / unit_factor(dimension, unit)


#: The named systems of ``--units``: name -> (force unit, length unit), seconds always.
SYSTEMS: Mapping[str, tuple[str, str]] = MappingProxyType(
    {"si": ("N", "m"), "paper": ("klbf", "in"), "field": ("lbf", "in")})

# How a unit of the table is written in a header or on an axis (the table is lower case).
_SPELLED = {"n": "N", "dan": "daN", "kn": "kN", "mn": "MN", "um": "µm"}

# The SI unit of a mechanical quantity -> its (force, length) exponents (time in s).
_MECHANICAL = {"N": (1, 0), "m": (0, 1), "m/s": (0, 1), "m/s^2": (0, 1), "m/s²": (0, 1),
               "N/m": (1, -1), "N*s/m": (1, -1), "kg": (1, -1), "J": (1, 1), "W": (1, 1)}


@dataclass(frozen=True)
class UnitSystem:
    """A coherent mechanical unit system: a force unit, a length unit and the second.

    Every mechanical quantity has its unit in it: stiffness force/length, damping
    force*s/length, mass force*s^2/length, velocity length/s.  A netlist whose numbers
    are in one system gives its responses in that system, with no factor applied (the
    laws are the same in every coherent system); the factors below convert a series
    read in SI into it, and name the outputs' units.

    Examples
    --------
    >>> paper = unit_system("paper")
    >>> paper.label("N/m"), paper.label("m/s"), paper.label("kg")
    ('klbf/in', 'in/s', 'klbf*s^2/in')
    >>> round(paper.factor("N/m"), 3)  # one klbf/in in N/m
    175126.835
    """

    name: str
    force: str  #: as the header spells it, e.g. ``klbf``
    length: str  #: e.g. ``in``

    def _exponents(self, si_unit: str) -> tuple[int, int]:
        try:
            return _MECHANICAL[si_unit]
        except KeyError:
            raise KeyError(f"{si_unit!r} is not a mechanical unit (one of "
                           f"{', '.join(_MECHANICAL)})") from None

    def factor(self, si_unit: str) -> float:
        """The SI value of one unit of this system for a quantity whose SI unit is
        ``si_unit`` (``"N"``, ``"m"``, ``"m/s"``, ``"N/m"``, ``"kg"``, ``"J"`` ...)."""
        fe, le = self._exponents(si_unit)
        return (unit_factor("force", self.force) ** fe) * (unit_factor("length", self.length)
                                                           ** le)

    def label(self, si_unit: str) -> str:
        """How the unit of the quantity whose SI unit is ``si_unit`` is written here."""
        if self.name == "si":  # every SI unit, hydraulic and electrical ones too
            return si_unit
        self._exponents(si_unit)  # a quantity this system has
        f, length = self.force, self.length
        return {"N": f, "m": length, "m/s": f"{length}/s", "m/s^2": f"{length}/s^2",
                "m/s²": f"{length}/s²", "N/m": f"{f}/{length}", "N*s/m": f"{f}*s/{length}",
                "kg": f"{f}*s^2/{length}", "J": f"{f}*{length}", "W": f"{f}*{length}/s",
                }[si_unit]


def unit_system(text: str) -> UnitSystem:
    """The unit system named ``text``: ``si`` (N, m), ``paper`` (klbf, in: the seed
    paper's reading), ``field`` (lbf, in) or ``FORCE/LENGTH`` with units of the table
    (``kN/mm``).

    Raises ``ValueError`` naming what is accepted.

    >>> unit_system("kN/mm")
    UnitSystem(name='kN/mm', force='kN', length='mm')
    >>> unit_system("furlong")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: 'furlong' is not a unit system: expected si, paper, field or FORCE/LENGTH ...
    """
    key = text.strip().lower()
    if key in SYSTEMS:
        force, length = SYSTEMS[key]
        return UnitSystem(key, force, length)
    force, slash, length = key.partition("/")
    accepted = (f"expected {', '.join(SYSTEMS)} or FORCE/LENGTH with FORCE one of "
                f"{', '.join(_TABLE['force'])} and LENGTH one of {', '.join(_TABLE['length'])} "
                "(e.g. klbf/in)")
    if not slash or force.strip() not in _TABLE["force"] or length.strip() not in _TABLE["length"]:
        raise ValueError(f"{text!r} is not a unit system: {accepted}")
    force, length = (_SPELLED.get(u.strip(), u.strip()) for u in (force, length))
    return UnitSystem(f"{force}/{length}", force, length)


def whole_text(value: float) -> str:
    """``value`` rounded to a whole number with thousands separators, or in exponent form
    when it is too large to read that way (a report never prints 300 digits).

    >>> whole_text(1561.3), whole_text(-55.0), whole_text(1e300)
    ('1,561', '-55', '1e+300')
    """
    return f"{value:,.0f}" if abs(value) < 1e9 else f"{value:.4g}"
