"""Element kinds as data: one row per kind, for both domains.

The analysis engine sees every network as *across* / *through* variables
(velocity / force in the mechanical domain, voltage / current in the
electrical one) and every element as one of five roles.  A row says which role
a letter plays and how its value becomes the engine's coefficient.

========  ==============  ==========  ========================================
domain    letter          role        engine coefficient from the value
========  ==============  ==========  ========================================
mech      M mass          A_STORE     capacitance-like  = m        [kg]
mech      K spring        T_STORE     through' = k * across        [N/m]
mech      D dashpot       DISSIPATOR  through = c * across         [N s/m]
mech      F force         T_SOURCE    pushes node a by +F          [N]
mech      V velocity      A_SOURCE    v(a) - v(b) = U              [m/s]
mech      S displacement  A_SOURCE    x(a) - x(b) = X              [m]
mech      A acceleration  A_SOURCE    a(a) - a(b) = U (from rest)  [m/s^2]
elec      C capacitor     A_STORE     = C                          [F]
elec      L inductor      T_STORE     = 1 / L                      [H]
elec      R resistor      DISSIPATOR  = 1 / R                      [ohm]
elec      V voltage       A_SOURCE    v(a) - v(b) = V              [V]
elec      I current       T_SOURCE    SPICE: flows a -> b inside   [A]
========  ==============  ==========  ========================================
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import sympy as sp

__all__ = ["KINDS", "Domain", "ElementKind", "Role", "kind_for"]


class Domain(StrEnum):
    MECHANICAL = "mechanical"
    ELECTRICAL = "electrical"


class Role(StrEnum):
    A_STORE = "across store"  # mass, capacitor: stores energy in the across variable
    T_STORE = "through store"  # spring, inductor: stores energy in the through variable
    DISSIPATOR = "dissipator"  # dashpot, resistor
    A_SOURCE = "across source"  # velocity/displacement source, voltage source
    T_SOURCE = "through source"  # force source, current source


@dataclass(frozen=True)
class ElementKind:
    """One row of the element table.

    Attributes
    ----------
    letter : first letter of the element name.
    domain : the netlist domain this letter belongs to.
    noun : what users call it (``"spring"``).
    role : the engine role.
    value_name : what the value means (``"stiffness k"``).
    unit : SI unit of the value.
    positive : the value must be > 0 when numeric.
    invert : the engine coefficient is ``1/value`` (L and R), else the value itself.
    through_sign : for through sources, passive through variable = sign * value.
    output_sign : sign between the passive through variable and the reported
        ``f(...)``/``i(...)``; mechanical sources report the force on node a.
    integrated : an across source whose value is the integral of the across
        variable (displacement source: v = dX/dt).
    accelerating : an across source whose value is the derivative of the across
        variable (acceleration source: v = integral of U from rest; the velocity it
        imposes is a state).
    zero_allowed : a zero value is accepted (zero damping: the element carries no
        through variable and is left out of the network, if it stays well posed).
    """

    letter: str
    domain: Domain
    noun: str
    role: Role
    value_name: str
    unit: str
    positive: bool = True
    invert: bool = False
    through_sign: int = 1
    output_sign: int = 1
    integrated: bool = False
    accelerating: bool = False
    zero_allowed: bool = False

    @property
    def is_source(self) -> bool:
        return self.role in (Role.A_SOURCE, Role.T_SOURCE)

    def coefficient(self, value: sp.Expr) -> sp.Expr:
        """The engine coefficient (capacitance, inverse inductance or conductance)."""
        return 1 / value if self.invert else value


_M, _E = Domain.MECHANICAL, Domain.ELECTRICAL

KINDS: tuple[ElementKind, ...] = (
    ElementKind("M", _M, "mass", Role.A_STORE, "mass m", "kg"),
    ElementKind("K", _M, "spring", Role.T_STORE, "stiffness k", "N/m"),
    ElementKind("D", _M, "dashpot", Role.DISSIPATOR, "damping c", "N*s/m", zero_allowed=True),
    ElementKind(
        "F", _M, "force source", Role.T_SOURCE, "force", "N",
        positive=False, through_sign=-1, output_sign=-1,
    ),
    ElementKind(
        "V", _M, "velocity source", Role.A_SOURCE, "velocity", "m/s",
        positive=False, output_sign=-1,
    ),
    ElementKind(
        "S", _M, "displacement source", Role.A_SOURCE, "displacement", "m",
        positive=False, output_sign=-1, integrated=True,
    ),
    ElementKind(
        "A", _M, "acceleration source", Role.A_SOURCE, "acceleration", "m/s^2",
        positive=False, output_sign=-1, accelerating=True,
    ),
    ElementKind("C", _E, "capacitor", Role.A_STORE, "capacitance", "F"),
    ElementKind("L", _E, "inductor", Role.T_STORE, "inductance", "H", invert=True),
    ElementKind("R", _E, "resistor", Role.DISSIPATOR, "resistance", "ohm", invert=True),
    ElementKind("V", _E, "voltage source", Role.A_SOURCE, "voltage", "V", positive=False),
    ElementKind("I", _E, "current source", Role.T_SOURCE, "current", "A", positive=False),
)

_BY_KEY = {(k.domain, k.letter): k for k in KINDS}


def kind_for(domain: Domain, letter: str) -> ElementKind | None:
    """The kind of an element letter in a domain, or ``None``.

    >>> kind_for(Domain.MECHANICAL, "k").noun
    'spring'
    >>> kind_for(Domain.ELECTRICAL, "K") is None
    True
    """
    return _BY_KEY.get((domain, letter.upper()))


def letters(domain: Domain) -> str:
    """The element letters of a domain, for error messages."""
    return " ".join(k.letter for k in KINDS if k.domain is domain)
