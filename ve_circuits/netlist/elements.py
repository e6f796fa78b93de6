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
mech      B inerter       A_STORE     f = b * (a(a) - a(b))        [kg]
elec      C capacitor     A_STORE     = C                          [F]
elec      L inductor      T_STORE     = 1 / L                      [H]
elec      R resistor      DISSIPATOR  = 1 / R                      [ohm]
elec      V voltage       A_SOURCE    v(a) - v(b) = V              [V]
elec      I current       T_SOURCE    SPICE: flows a -> b inside   [A]
hyd       C compliance    A_STORE     = C  (volume / bulk modulus) [m^3/Pa]
hyd       L inertance     T_STORE     = 1 / I  (I = rho L / A)     [Pa*s^2/m^3]
hyd       R resistance    DISSIPATOR  = 1 / R  (laminar)           [Pa*s/m^3]
hyd       P pressure      A_SOURCE    p(a) - p(b) = P              [Pa]
hyd       Q flow          T_SOURCE    delivers Q into node a       [m^3/s]
mech      Y friction      FRICTION    Coulomb: |f| <= Fs stuck, Fk slipping [N]
mech      G stop          STOP        contact stiffness past a gap [N/m]
mech+hyd  A plunger       GYRATOR     area A: F = A dp, Q = A v    [m^2]
hyd       V check valve   SWITCH      open resistance Ron (0: ideal) [Pa*s/m^3]
========  ==============  ==========  ========================================

A check valve ``V1 IN OUT [Ron=R] [Popen=P] [Roff=R]`` (``HV1`` in a mechanical
netlist) is one-way: open while ``p(IN) - p(OUT) > Popen`` (open: flow
``(dp - Popen)/Ron``, or a short at ``dp = Popen`` when ``Ron`` is 0 or absent),
shut otherwise (no flow, or ``dp/Roff`` when ``Roff`` is given).  It is not
linear: the state space and transfer functions refuse it, and ``simulate``
runs the piecewise-linear engine (:mod:`ve_circuits.timedomain.netswitches`).  Its
``Popen`` and ``1/Roff`` (0 for no leak) ride in ``Element.source`` as a
``SourceSpec("VALVE", (Popen, 1/Roff))``.

The hydraulic domain has pressure as its across variable and flow as its
through variable; its signs follow the mechanical ones (a flow source, like a
force source, delivers into node a; a compliance, like a mass, is referenced
to node 0, the reservoir).  In a ``.domain hydraulic`` netlist the hydraulic
letters stand alone (``R1 a b 1e9``); in a mechanical netlist they carry the
prefix ``H`` (``HR1 a b 1e9``), and the plunger ``HA1 MA MB HA HB AREA``
couples the mechanical node pair (MA, MB) to the hydraulic pair (HA, HB).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import sympy as sp


__all__ = ["KINDS", "NONLINEAR_ROLES", "PLUNGER", "Domain", "ElementKind", "Role", "kind_for",
           "kind_of_name", "node_domains", "refuse_nonlinear", "refuse_switches", "smooth_kind"]


class Domain(StrEnum):
    MECHANICAL = "mechanical"
    ELECTRICAL = "electrical"
    HYDRAULIC = "hydraulic"


class Role(StrEnum):
    A_STORE = "across store"  # mass, capacitor: stores energy in the across variable
    T_STORE = "through store"  # spring, inductor: stores energy in the through variable
    DISSIPATOR = "dissipator"  # dashpot, resistor
    A_SOURCE = "across source"  # velocity/displacement source, voltage source
    T_SOURCE = "through source"  # force source, current source
    GYRATOR = "gyrator"  # plunger: each side's through set by the other side's across
    SWITCH = "one-way switch"  # check valve: piecewise linear, open or shut
    FRICTION = "Coulomb friction"  # stick / slip+ / slip-: a state-dependent constraint
    STOP = "stop"  # elasto-gap: a spring-damper that engages past a gap
    SMOOTH = "smooth nonlinear"  # a force/flow/pressure law of one variable (netlist/smooth.py)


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
    grounded : an across store with one node, referenced to node 0 (mass,
        hydraulic compliance).
    prefix : the letters before ``letter`` in a mechanical netlist (``"H"``
        for the hydraulic elements and the plunger).
    analogue : a mechanical kind's electrical letter in the force-voltage and the
        force-current analogy (``("L", "C")`` for the mass); ``("", "")`` for a kind
        the analogues do not translate.
    analogue_inverted : whether the analogue's value is ``1/value`` in each analogy
        (a spring's capacitance is ``1/k`` in force-voltage).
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
    grounded: bool = False
    prefix: str = ""
    analogue: tuple[str, str] = ("", "")
    analogue_inverted: tuple[bool, bool] = (False, False)

    @property
    def spelling(self) -> str:
        """How the kind's names start in a mechanical netlist (``"HR"``)."""
        return self.prefix + self.letter

    @property
    def is_source(self) -> bool:
        return self.role in (Role.A_SOURCE, Role.T_SOURCE)

    def across_state(self, name: str, a: str, b: str) -> str:
        """The state an across store of this kind gives when it is in the normal tree.

        Mechanical: the velocity of its node when it stands on the frame
        (``v(a)``, a mass), else the velocity across it (``v(a,b)``); electrical and
        hydraulic: ``v(NAME)``.

        >>> kind_for(Domain.MECHANICAL, "M").across_state("M1", "top", "0")
        'v(top)'
        """
        if self.domain is Domain.MECHANICAL:
            return f"v({a})" if b == "0" else f"v({a},{b})"
        return f"v({name})"

    def coefficient(self, value: sp.Expr) -> sp.Expr:
        """The engine coefficient (capacitance, inverse inductance or conductance)."""
        return 1 / value if self.invert else value


#: Roles run by the exact-event engine (friction, stops): refused where an LTI network is
#: needed.  The smooth kinds (Role.SMOOTH) are refused there too, by :func:`refuse_nonlinear`.
NONLINEAR_ROLES = (Role.FRICTION, Role.STOP)

_M, _E, _H = Domain.MECHANICAL, Domain.ELECTRICAL, Domain.HYDRAULIC

KINDS: tuple[ElementKind, ...] = (
    ElementKind("M", _M, "mass", Role.A_STORE, "mass m", "kg", grounded=True,
                analogue=("L", "C")),
    ElementKind("K", _M, "spring", Role.T_STORE, "stiffness k", "N/m",
                analogue=("C", "L"), analogue_inverted=(True, True)),
    ElementKind("D", _M, "dashpot", Role.DISSIPATOR, "damping c", "N*s/m", zero_allowed=True,
                analogue=("R", "R"), analogue_inverted=(False, True)),
    ElementKind(
        "F", _M, "force source", Role.T_SOURCE, "force", "N",
        positive=False, through_sign=-1, output_sign=-1, analogue=("V", "I"),
    ),
    ElementKind(
        "V", _M, "velocity source", Role.A_SOURCE, "velocity", "m/s",
        positive=False, output_sign=-1, analogue=("I", "V"),
    ),
    ElementKind(
        "S", _M, "displacement source", Role.A_SOURCE, "displacement", "m",
        positive=False, output_sign=-1, integrated=True,
    ),
    ElementKind(
        "A", _M, "acceleration source", Role.A_SOURCE, "acceleration", "m/s^2",
        positive=False, output_sign=-1, accelerating=True,
    ),
    # The inerter: force = b (a1 - a2) between its two nodes -- the mass's law without
    # the frame (an across store between two nodes, as a capacitor is).
    ElementKind("B", _M, "inerter", Role.A_STORE, "inertance b", "kg", analogue=("L", "C")),
    ElementKind("C", _E, "capacitor", Role.A_STORE, "capacitance", "F"),
    ElementKind("L", _E, "inductor", Role.T_STORE, "inductance", "H", invert=True),
    ElementKind("R", _E, "resistor", Role.DISSIPATOR, "resistance", "ohm", invert=True),
    ElementKind("V", _E, "voltage source", Role.A_SOURCE, "voltage", "V", positive=False),
    ElementKind("I", _E, "current source", Role.T_SOURCE, "current", "A", positive=False),
    ElementKind("C", _H, "compliance", Role.A_STORE, "compliance", "m^3/Pa", grounded=True,
                prefix="H"),
    ElementKind("L", _H, "inertance", Role.T_STORE, "inertance rho*L/A", "Pa*s^2/m^3",
                invert=True, prefix="H"),
    ElementKind("R", _H, "hydraulic resistance", Role.DISSIPATOR, "laminar resistance",
                "Pa*s/m^3", invert=True, prefix="H"),
    ElementKind("P", _H, "pressure source", Role.A_SOURCE, "pressure", "Pa", positive=False,
                output_sign=-1, prefix="H"),
    ElementKind("Q", _H, "flow source", Role.T_SOURCE, "flow", "m^3/s", positive=False,
                through_sign=-1, output_sign=-1, prefix="H"),
    ElementKind("V", _H, "check valve", Role.SWITCH, "open resistance Ron", "Pa*s/m^3",
                zero_allowed=True, prefix="H"),
    # Nonlinear kinds, run by the event engine (timedomain/friction.py; docs/nonlinear.md).
    # Y: Coulomb friction between two nodes, value = the static force Fs; Fk and the
    # viscous part c ride in SourceSpec("FRICTION", (Fk, c)).
    ElementKind("Y", _M, "Coulomb friction", Role.FRICTION, "static friction force Fs", "N"),
    # G: a stop (elasto-gap), value = the contact stiffness k; the gap, the contact
    # damping d and the sides (1 or 2) ride in SourceSpec("STOP", (gap, d, sides)).
    ElementKind("G", _M, "stop", Role.STOP, "contact stiffness k", "N/m"),
    # Smooth nonlinear kinds: a K, D, HR or HC line with key=value options instead of a
    # value (netlist/smooth.py); run by the implicit integrator (timedomain/smooth.py).
    # They share their letter with the linear row, so they are found by smooth_kind().
    ElementKind("K", _M, "nonlinear spring", Role.SMOOTH, "force law f(stretch)", "N"),
    ElementKind("D", _M, "nonlinear dashpot", Role.SMOOTH, "force law f(velocity)", "N"),
    ElementKind("R", _H, "quadratic orifice", Role.SMOOTH, "orifice coefficient k",
                "Pa*s^2/m^6", prefix="H"),
    ElementKind("C", _H, "gas chamber", Role.SMOOTH, "gas volume V at t = 0", "m^3",
                grounded=True, prefix="H"),
)

# The plunger: a two-port, not a row of one domain (its first node pair is
# mechanical, its second hydraulic).  Only mechanical netlists spell it (HA).
PLUNGER = ElementKind("A", _M, "plunger", Role.GYRATOR, "area A", "m^2", prefix="H")

_BY_KEY = {(k.domain, k.letter): k for k in KINDS if k.role is not Role.SMOOTH}
_BY_SPELLING = {k.spelling: k for k in (*KINDS, PLUNGER) if k.prefix and k.role is not Role.SMOOTH}
_SMOOTH = {(k.domain, k.letter): k for k in KINDS if k.role is Role.SMOOTH}


def smooth_kind(kind: ElementKind) -> ElementKind | None:
    """The smooth nonlinear kind that a line of ``kind`` with options is, or ``None``.

    >>> smooth_kind(kind_for(Domain.MECHANICAL, "K")).noun
    'nonlinear spring'
    >>> smooth_kind(kind_for(Domain.MECHANICAL, "M")) is None
    True
    """
    return _SMOOTH.get((kind.domain, kind.letter))


def kind_for(domain: Domain, letter: str) -> ElementKind | None:
    """The kind of an element letter in a domain, or ``None``.

    >>> kind_for(Domain.MECHANICAL, "k").noun
    'spring'
    >>> kind_for(Domain.ELECTRICAL, "K") is None
    True
    """
    return _BY_KEY.get((domain, letter.upper()))


def kind_of_name(domain: Domain, name: str) -> ElementKind | None:
    """The kind of an element named ``name`` in a netlist of ``domain``, or ``None``.

    A mechanical netlist also takes the hydraulic kinds and the plunger, spelled
    with their prefix (``HR1`` is a hydraulic resistance).

    >>> kind_of_name(Domain.MECHANICAL, "hr1").noun
    'hydraulic resistance'
    >>> kind_of_name(Domain.MECHANICAL, "HA1").noun
    'plunger'
    >>> kind_of_name(Domain.HYDRAULIC, "R1").unit
    'Pa*s/m^3'
    """
    if domain is Domain.MECHANICAL and len(name) >= 2:
        kind = _BY_SPELLING.get(name[:2].upper())
        if kind is not None:
            return kind
    return kind_for(domain, name[0])


def letters(domain: Domain) -> str:
    """The element letters of a domain, for error messages."""
    own = [k.letter for k in KINDS if k.domain is domain and k.role is not Role.SMOOTH]
    if domain is Domain.MECHANICAL:
        own += sorted(_BY_SPELLING)
    return " ".join(own)


def node_domains(elements: Iterable[Any]) -> tuple[dict[str, Domain], dict[str, Any]]:
    """The domain of every node (node 0 belongs to all), and the element that set it.

    ``elements`` are parsed elements (``.kind``, ``.nodes``); a plunger's first
    node pair is mechanical and its second hydraulic.  Raises ``ValueError``
    with ``(node, first element, domain, second element, domain)`` when an
    element joins a node already in another domain.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 top 1\\nHA1 top 0 h 0 0.01\\nHR1 h 0 1e9")
    >>> domains, owner = node_domains(net.elements)
    >>> {n: d.value for n, d in domains.items()}, owner["h"].name
    ({'top': 'mechanical', 'h': 'hydraulic'}, 'HA1')
    """
    domains: dict[str, Domain] = {}
    owner: dict[str, Any] = {}
    for element in elements:
        kind = element.kind
        if kind.role is Role.GYRATOR:
            sides = [(n, Domain.MECHANICAL) for n in element.nodes[:2]]
            sides += [(n, Domain.HYDRAULIC) for n in element.nodes[2:]]
        else:
            sides = [(n, kind.domain) for n in element.nodes]
        for node, domain in sides:
            if node == "0":
                continue
            known = domains.setdefault(node, domain)
            owner.setdefault(node, element)
            if known is not domain:
                raise ValueError(node, owner[node], known, element, domain)
    return domains, owner


def refuse_nonlinear(elements: Iterable[Any], what: str) -> None:
    """Refuse Coulomb friction and stops where only a linear network will do.

    Raises
    ------
    NetlistError
        At the first such element's line, with the reason and what to use instead.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> refuse_nonlinear(parse_netlist("M1 a 1\\nY1 a 0 Fs=2").elements, "a state space")
    Traceback (most recent call last):
    ...
    ve_circuits.errors.NetlistError: <string>:2: error: Coulomb friction Y1 is nonlinear ...
    """
    for element in elements:
        if element.kind.role is Role.SMOOTH:
            raise element.location.error(
                f"{element.kind.noun} {element.name} is nonlinear (a smooth law): {what} "
                "needs a linear network; linearise it about an operating point with --at "
                "(ss and tf), or use simulate, which integrates it (docs/nonlinear.md)",
                expected="a linear netlist, ss/tf --at, or ve-circuits simulate")
        if element.kind.role in NONLINEAR_ROLES:
            raise element.location.error(
                f"{element.kind.noun} {element.name} is nonlinear (stick/slip or contact "
                f"events, no linearisation about an operating point is made): {what} needs "
                "a linear network; use simulate, which runs it with exact events "
                "(docs/nonlinear.md)",
                expected="a netlist without friction (Y) or stops (G), or ve-circuits simulate")


def refuse_switches(elements: Iterable[Any], what: str) -> None:
    """Refuse check valves where only an LTI network will do (state space, transfer functions).

    Raises
    ------
    NetlistError
        At the first valve's line: it is piecewise linear; ``simulate`` runs it.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist(".domain hydraulic\\nP1 a 0 1\\nV1 a b\\nR1 b 0 2")
    >>> refuse_switches(net.elements, "a transfer function")
    Traceback (most recent call last):
    ...
    ve_circuits.errors.NetlistError: <string>:3: error: check valve V1 is piecewise linear ...
    """
    elements = tuple(elements)
    refuse_nonlinear(elements, what)
    for element in elements:
        if element.kind.role is Role.SWITCH:
            raise element.location.error(
                f"check valve {element.name} is piecewise linear (open or shut): {what} needs "
                "a linear network; use simulate, which runs each valve state's LTI network",
                expected="a netlist without check valves (or ve-circuits simulate)")
