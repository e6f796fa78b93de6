"""Predicted dynamometer cards: rod string + plunger + gap + two valves + chamber, to steady state.

The model (SI inside, positions up positive, pressures gauge):

* **rod string** -- the package's one rod string
  (:class:`ve_circuits.wells.rodstring.RodString`) lumped as its netlist
  generator lumps it (:func:`rod_ladder`): ``n`` segments, springs ``E A_r n / L``, segment masses
  ``rho_s A_r L / n`` lumped on the nodes (half a segment at the polished rod
  and at the pump), viscous damping ``nu * m`` to the tubing on every node,
  each node pulled down by its weight in fluid ``m g (1 - rho_f / rho_s)``.
  The top node is the polished rod, whose position is imposed (harmonic or
  slider-crank); its half-segment's weight, damping and inertia are added to
  the polished-rod load.
* **plunger** -- the bottom mass; the pump chamber below it pushes up with
  ``(p_c - p_d) A_p``, the discharge (tubing) pressure ``p_d = p_head + rho_f g H``
  above it; the annular gap (:mod:`ve_circuits.pump.gap`) adds ``a (p_c - p_d) - c v``
  and leaks ``g (p_c - p_d) + a v`` up the gap.  The plunger is a transformer of
  area ``A_p`` between the mechanical and hydraulic sides (``F = A_p dp``,
  ``Q = A_p v``).
* **pump chamber** -- compliance ``C = V_ch ((1 - phi) / K_l + phi / p_gas)``
  (liquid bulk modulus ``K_l`` plus a free-gas volume fraction ``phi``,
  isothermal and linearised at the intake pressure); its state is the stored
  volume ``w = C (p_c - p_void)``.  It can empty: while ``w < 0`` the chamber
  holds a void at ``p_void`` (incomplete fillage, fluid pound).
* **valves** -- standing valve (intake -> chamber) and travelling valve
  (chamber -> tubing), ideal check valves with an open resistance and an
  opening pressure; a leaking travelling valve has a finite resistance when shut.
  The standing valve's open resistance stands for the whole inflow path
  (formation, perforations, valve): it limits how fast the chamber fills.

Three switches (standing valve, travelling valve, void), eight LTI networks,
simulated by :mod:`ve_circuits.timedomain.switching` until one stroke repeats.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.motion import (
    HarmonicMotion,
    Motion,
    SliderCrankMotion,
    motion_function,
    rod_kinematics,
)
from ve_circuits.pump.gap import AnnularGap
from ve_circuits.pump.handcalc import HandEstimate
from ve_circuits.timedomain.switching import (
    SwitchedMode,
    SwitchedResponse,
    SwitchedSystem,
    periodic_switched,
    tabulate,
)
from ve_circuits.units import (
    FT,
    HP,
    IN,
    LB,
    LBF,
    PSI,
    STANDARD_ATMOSPHERE,
    G,
    whole_text,
)
from ve_circuits.wells.wellinputs import PLUNGER_RANGE, check_plunger

if TYPE_CHECKING:
    from ve_circuits.wells.rodstring import RodString as WellsRodString

#: One standard atmosphere [Pa]: a gauge intake pressure cannot be below -1 atm.
ATMOSPHERE = STANDARD_ATMOSPHERE

__all__ = [
    "GAS_FLOOR",
    "HP",
    "OPEN_VALVE_RESISTANCE",
    "PLUNGER_RANGE",
    "STROKE_RANGE",
    "CardEnergy",
    "G",
    "PredictedCard",
    "PumpWell",
    "RodLadder",
    "TaperedRods",
    "bar_rods",
    "card_energy",
    "check_gas_fraction",
    "check_predicted",
    "check_prediction_size",
    "check_pump_size",
    "check_tv_leak",
    "example_well",
    "fastest_rod_period",
    "hand_estimate",
    "plot_cards",
    "polished_rod_motion",
    "predict_card",
    "pump_system",
    "resized_well",
    "rod_ladder",
    "well_hand_estimate",
    "well_motion",
    "well_rods",
]

STEEL_E = 30.5e6 * PSI  #: Young's modulus of steel rods [Pa]
STEEL_DENSITY = 490 * LB / FT**3  #: 490 lb/ft^3 [kg/m^3]


@dataclass(frozen=True)
class TaperedRods:
    """The rods of a predicted card: ``string``, the package's one
    :class:`~ve_circuits.wells.rodstring.RodString` (a rods file read by
    :func:`~ve_circuits.wells.rodstring.read_rods`, or :func:`bar_rods`), lumped into
    ``segments`` cells per section.

    The tapers may be of different materials (a fiberglass string over steel sinker
    bars): each node's weight in the fluid is that of the half cells it holds, each cell
    buoyed by its own material's density (with couplings the masses are heavier, the
    buoyancy is the bar's: :func:`rod_ladder`).

    Examples
    --------
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = TaperedRods(rod_string([("1", 1200), ("7/8", 1400), ("3/4", 1900)],
    ...                               units="oilfield", fluid_sg=1.0), segments=5)
    >>> round(rods.length / FT), rods.cells, round(rods.diameter / IN, 3)
    (4500, 15, 1.0)
    """

    string: WellsRodString
    segments: int

    def __post_init__(self) -> None:
        # numbers.Integral: numpy integers are whole numbers too (not True, not 2.0)
        if isinstance(self.segments, bool) or not isinstance(self.segments, numbers.Integral) \
                or self.segments < 1:
            raise AnalysisError(f"segments per section must be an integer >= 1, got "
                             f"{self.segments!r}")

    @property
    def length(self) -> float:
        return self.string.length

    @property
    def weight(self) -> float:
        """Weight in air [N]."""
        return self.string.weight_in_air

    @property
    def density(self) -> float:
        """The rod material's density [kg/m^3]: what the fluid buoys (the masses, with
        couplings for API sizes, are the string's own), when every taper is of one
        material.

        Raises
        ------
        AnalysisError
            The tapers are of materials of different densities (each node's buoyancy is
            then its own: :attr:`RodLadder.displaced`).
        """
        densities = {sec.bar_density for sec in self.string.sections}
        if len(densities) > 1:
            raise AnalysisError("the tapers are of materials of different densities ("
                                + ", ".join(f"{d:.6g}" for d in sorted(densities))
                                + " kg/m^3): no one density buoys them all")
        return self.string.sections[0].bar_density

    @property
    def diameter(self) -> float:
        """The top taper's [m]."""
        return self.string.sections[0].diameter

    @property
    def area(self) -> float:
        """The top taper's cross-section [m^2]."""
        return self.string.sections[0].area

    @property
    def modulus(self) -> float:
        """The top taper's Young's modulus [Pa]."""
        return self.string.sections[0].modulus

    @property
    def cells(self) -> int:
        return self.segments * len(self.string.sections)


@dataclass(frozen=True)
class RodLadder:
    """The lumped rod string of :func:`rod_ladder` (SI), top first.

    ``masses[i]`` [kg] and ``damping[i]`` [N s/m] belong to node ``i + 1`` (the
    last node is the pump), ``springs[i]`` [N/m] joins node ``i`` to node
    ``i + 1`` (node 0 is the polished rod, mass ``top_mass``, damping
    ``top_damping``); ``displaced[i]`` [m^3] is the rod material's volume at node
    ``i + 1`` (each half cell's mass over its bar density: what the fluid buoys),
    ``top_displaced`` the polished rod's (None: not known, no buoyancy).
    """

    masses: np.ndarray
    springs: np.ndarray
    damping: np.ndarray
    top_mass: float
    top_damping: float
    displaced: np.ndarray | None = None
    top_displaced: float | None = None

    def weights(self, fluid_density: float) -> tuple[np.ndarray, float]:
        """Each node's weight in a fluid of ``fluid_density`` [N], ``g (m - rho_f V)``,
        and the polished rod's.

        >>> lad = rod_ladder(bar_rods(length=1000.0, diameter=0.02, segments=2), damping=0.0)
        >>> w, top = lad.weights(0.0)  # in air: the masses' weight
        >>> bool(np.allclose(w, lad.masses * G)), bool(np.isclose(top, lad.top_mass * G))
        (True, True)
        """
        if self.displaced is None or self.top_displaced is None:
            raise AnalysisError("this ladder has no rod volumes: its buoyancy is not known")
        return (G * (self.masses - fluid_density * self.displaced),
                G * (self.top_mass - fluid_density * self.top_displaced))


def fastest_rod_period(ladder: RodLadder) -> float:
    """Period [s] of the fastest undamped mode of the rod ladder, the polished rod held.

    The sampled polished-rod motion is linear between grid samples, so its velocity steps
    at every sample; a grid step that is not short against this period kicks that mode
    at every step (a card with many rod segments on a coarse grid).

    >>> lad = RodLadder(np.array([2.0]), np.array([800.0]), np.zeros(1), 1.0, 0.0)
    >>> round(fastest_rod_period(lad), 12) == round(2 * math.pi * math.sqrt(2.0 / 800.0), 12)
    True
    """
    from scipy.linalg import eigvalsh_tridiagonal

    m, k = ladder.masses, ladder.springs
    below = np.append(k[1:], 0.0)  # the spring under each node (none under the pump)
    scale = 1.0 / np.sqrt(m)
    diag = (k + below) * scale * scale
    off = -k[1:] * scale[:-1] * scale[1:]
    top = eigvalsh_tridiagonal(diag, off, select="i", select_range=(m.size - 1, m.size - 1))
    return 2 * math.pi / math.sqrt(float(top[0]))


def bar_rods(*, length: float, diameter: float, segments: int, modulus: float = STEEL_E,
             density: float = STEEL_DENSITY) -> TaperedRods:
    """One section of bare bar (its own density: no couplings) in ``segments`` cells.

    The example well's rods; a rods file (:func:`~ve_circuits.wells.rodstring.read_rods`)
    gives API sizes their weights with couplings.

    Raises
    ------
    ValueError
        If a size is not positive (or not a sucker rod's: RodsError, a ValueError).

    >>> rods = bar_rods(length=1000.0, diameter=0.02, segments=4)
    >>> rods.cells, round(rods.weight / G, 3)  # kg: rho A L
    (4, 2465.851)
    """
    from ve_circuits.wells.rodstring import rod_string

    for name, value in (("length", length), ("diameter", diameter), ("modulus", modulus),
                        ("density", density)):
        if not value > 0:
            raise AnalysisError(f"rod string {name} must be > 0, got {value!r}")
    string = rod_string([{"diameter": diameter, "length": length, "modulus": modulus,
                          "density": density, "material": "steel"}], units="si",
                        fluid_sg=0.0, source="<bare bar>")
    return TaperedRods(string, segments=segments)


def rod_ladder(rods: TaperedRods, *, damping: float) -> RodLadder:
    """The rod string lumped as :func:`ve_circuits.wells.rodstring.rodstring_netlist`
    lumps it, built from the string's sections directly.

    Per section of length ``L`` in ``N`` cells of ``h = L / N``: springs ``E A / h``,
    cell masses ``rho A h`` on the nodes (half a cell at each end of a section, the halves
    of adjacent sections added), and a frame dashpot ``damping * m`` on every node.

    Raises
    ------
    AnalysisError
        If the damping is negative.

    Examples
    --------
    >>> lad = rod_ladder(bar_rods(length=1000.0, diameter=0.02, segments=4), damping=0.5)
    >>> round(float(lad.masses.sum() + lad.top_mass), 3), round(float(lad.springs[0] / 4), 1)
    (2465.851, 66064.6)
    >>> [round(float(x / lad.masses[0]), 6) for x in (lad.top_mass, lad.masses[-1])]
    [0.5, 0.5]
    """
    if not damping >= 0:
        raise AnalysisError(f"damping must be >= 0, got {damping!r}")
    masses: list[float] = [0.0]
    volumes: list[float] = [0.0]
    springs: list[float] = []
    for sec in rods.string.sections:
        h = sec.length / rods.segments
        m = sec.density * sec.area * h
        v = m / sec.bar_density  # the material's volume (couplings counted as the bar)
        masses[-1] += m / 2
        volumes[-1] += v / 2
        masses += [m] * (rods.segments - 1) + [m / 2]
        volumes += [v] * (rods.segments - 1) + [v / 2]
        springs += [sec.modulus * sec.area / h] * rods.segments
    mass, volume = np.array(masses), np.array(volumes)
    dash = damping * mass
    return RodLadder(mass[1:], np.array(springs), dash[1:], float(mass[0]), float(dash[0]),
                     volume[1:], float(volume[0]))


@dataclass(frozen=True)
class PumpWell:
    """Everything a predicted card depends on (SI; pressures gauge).

    See :func:`example_well` for a typical 4,000 ft well with every field set.
    ``tv_leak_resistance = inf`` is a sound travelling valve; ``gas_fraction``
    is the free-gas volume fraction in the chamber at intake pressure.
    """

    rods: TaperedRods
    plunger_diameter: float
    plunger_length: float
    clearance: float  # diametral
    viscosity: float
    fluid_density: float
    head_pressure: float
    intake_pressure: float
    chamber_volume: float
    bulk_modulus: float
    gas_fraction: float
    inflow_resistance: float  # intake -> chamber with the standing valve open [Pa s/m^3]
    valve_resistance: float  # chamber -> tubing with the travelling valve open [Pa s/m^3]
    valve_opening: float
    tv_leak_resistance: float
    damping: float  # nu [1/s]: damping force nu * m * v on every rod mass
    spm: float
    stroke: float
    motion: str | Motion  # "harmonic", "crank" or a ve_circuits.motion.Motion
    crank_ratio: float = 0.3  # crank radius / connecting rod (motion="crank")
    void_pressure: float = -STANDARD_ATMOSPHERE  # a void holds vacuum (gauge)
    gas_exponent: float = 1.0  # n of the free gas's p V^n = const (1 isothermal, 1.4 adiabatic)

    @property
    def dead_volume(self) -> float:
        """The chamber's volume left with the plunger at the bottom [m^3]: ``chamber_volume``
        less the swept volume ``A_p S``."""
        return self.chamber_volume - self.plunger_area * self.stroke

    @property
    def plunger_area(self) -> float:
        return math.pi * self.plunger_diameter**2 / 4

    @property
    def discharge_pressure(self) -> float:
        return self.head_pressure + self.fluid_density * G * self.rods.length

    @property
    def period(self) -> float:
        return 60.0 / self.spm

    @property
    def gap(self) -> AnnularGap:
        return AnnularGap(diameter=self.plunger_diameter, gap=self.clearance / 2,
                          length=self.plunger_length, viscosity=self.viscosity)

    @property
    def compliance(self) -> float:
        gas = self.gas_fraction / max(self.intake_pressure - self.void_pressure, 1.0)
        return self.chamber_volume * ((1 - self.gas_fraction) / self.bulk_modulus + gas)


def example_well(**changes: object) -> PumpWell:
    """4,000 ft of 7/8 in steel rods (20 segments), 1.75 in pump, 6.4 SPM, 100 in stroke.

    The rods are bare bar (490 lb/ft^3, 2.046 lb/ft: the figures docs/pump.md was made
    with); ``rods=TaperedRods(rod_string([("7/8", 4000)], ...), segments=20)`` gives the
    API weight with couplings (2.224 lb/ft).

    Water-cut light oil (900 kg/m^3, 5 cP), 500 psi intake, 0.003 in clearance,
    48 in plunger, chamber 1.2 x the swept volume, harmonic motion; ``changes``
    replace fields (``example_well(intake_pressure=20 * PSI)``).

    >>> w = example_well()
    >>> round(w.discharge_pressure / PSI), round(w.plunger_area / IN**2, 3)
    (1561, 2.405)
    """
    area = math.pi * (1.75 * IN) ** 2 / 4
    well = PumpWell(
        rods=bar_rods(length=4000 * FT, diameter=0.875 * IN, segments=20),
        plunger_diameter=1.75 * IN, plunger_length=48 * IN, clearance=0.003 * IN,
        viscosity=5e-3, fluid_density=900.0, head_pressure=0.0,
        intake_pressure=500 * PSI, chamber_volume=1.2 * area * 100 * IN,
        bulk_modulus=1.5e9, gas_fraction=0.0, inflow_resistance=3e8,
        valve_resistance=OPEN_VALVE_RESISTANCE,
        valve_opening=5 * PSI, tv_leak_resistance=math.inf, damping=0.4,
        spm=6.4, stroke=100 * IN, motion="harmonic",
    )
    return replace(well, **changes)


#: Polished-rod strokes a surface unit gives [m]: beam units 16-240 in, long-stroke and
#: tower units to ~360 in and a few beyond; outside it a value is a unit slip.
STROKE_RANGE = (1.0 * IN, 1200.0 * IN)


def check_pump_size(*, plunger_diameter: float | None = None, stroke: float | None = None
                    ) -> None:
    """Refuse a plunger diameter or a stroke [m] (each when given) outside
    :data:`PLUNGER_RANGE` and :data:`STROKE_RANGE` (a unit slip: a plunger in metres given
    as inches, a stroke of 1e300), naming the value in inches and millimetres.

    >>> check_pump_size(plunger_diameter=1.75 * IN, stroke=100 * IN)
    >>> check_pump_size(plunger_diameter=1.75)  # 1.75 m
    Traceback (most recent call last):
    ...
    ve_circuits.errors.AnalysisError: plunger diameter 68.9 in (1,750 mm) is not a pump's: ...
    """
    if plunger_diameter is not None:
        check_plunger(plunger_diameter)  # the plunger's bound is the wells' (command options)
    low, high = STROKE_RANGE
    if stroke is not None and not low <= stroke <= high:
        shown = (f"{stroke / IN:,.4g} in ({stroke * 1000:,.4g} mm)" if math.isfinite(stroke)
                 else repr(stroke))
        raise AnalysisError(f"stroke {shown} is not a pump's: expected {low / IN:g} to "
                            f"{high / IN:,g} in (beam units 16-240 in, long-stroke units to "
                            "~360 in); a unit slip?")


#: The least free-gas fraction a chamber may hold but 0: below it the gas-chamber engine's
#: step shrinks with the gas (1e-4 ran past 30 s on a 4-segment, 100-step card; 1e-3 took
#: ~10 s, 0.05 2 s), while 0 is the exact liquid-full chamber (its compressibility the
#: liquid's).
GAS_FLOOR = 1e-3


def check_gas_fraction(gas_fraction: float) -> None:
    """Refuse a free-gas fraction outside ``[0, 1)`` or in ``(0, GAS_FLOOR)``.

    >>> check_gas_fraction(0.0); check_gas_fraction(0.2)
    >>> check_gas_fraction(1e-300)
    Traceback (most recent call last):
    ...
    ve_circuits.errors.AnalysisError: a free-gas fraction of 1e-300 is below 0.001: ...
    """
    if not 0 <= gas_fraction < 1:
        raise AnalysisError(f"a free-gas fraction of {gas_fraction!r} is not in [0, 1) (a "
                            "volume fraction of the inflow)")
    if 0 < gas_fraction < GAS_FLOOR:
        raise AnalysisError(f"a free-gas fraction of {gas_fraction:g} is below {GAS_FLOOR:g}: "
                            "so little gas makes the gas-chamber engine's steps vanish (it "
                            f"runs past any time budget); give 0 (no free gas, the liquid's "
                            f"compressibility) or at least {GAS_FLOOR:g}")


#: The example well's travelling valve open [Pa s/m^3] (:func:`example_well`).
OPEN_VALVE_RESISTANCE = 2e8


def check_tv_leak(*, tv_leak_resistance: float,
                  open_resistance: float = OPEN_VALVE_RESISTANCE) -> None:
    """Refuse a shut travelling valve's leak resistance below the open valve's: a valve
    that passes more shut than open is an open valve, not a leak.

    >>> check_tv_leak(tv_leak_resistance=1e10)
    >>> check_tv_leak(tv_leak_resistance=1e-300)
    Traceback (most recent call last):
    ...
    ve_circuits.errors.AnalysisError: a travelling-valve leak resistance of 1e-300 Pa s/m^3 ...
    """
    if not tv_leak_resistance >= open_resistance:
        raise AnalysisError(
            f"a travelling-valve leak resistance of {tv_leak_resistance:.4g} Pa s/m^3 is "
            f"below the open valve's {open_resistance:.4g} Pa s/m^3: a shut valve that "
            "passes more than an open one is an open valve, not a leak; give at least the "
            "open resistance (inf: no leak)")


def _check_well(well: PumpWell) -> None:
    positive = ("plunger_diameter", "plunger_length", "viscosity", "fluid_density",
                "chamber_volume", "bulk_modulus", "inflow_resistance", "valve_resistance",
                "tv_leak_resistance",
                "spm", "stroke")
    for name in positive:
        if not getattr(well, name) > 0:
            raise AnalysisError(f"{name} must be > 0, got {getattr(well, name)!r}")
    check_pump_size(plunger_diameter=well.plunger_diameter, stroke=well.stroke)
    if not 1e-3 <= well.spm <= 1000:  # a unit slip (strokes per hour, Hz, 1e-300 ...)
        raise AnalysisError(f"spm {well.spm:g} is not a pumping speed (1e-3 to 1000 strokes "
                            "per minute)")
    check_gas_fraction(well.gas_fraction)
    check_tv_leak(tv_leak_resistance=well.tv_leak_resistance,
                  open_resistance=well.valve_resistance)
    if not 1.0 <= well.gas_exponent <= 5 / 3:
        raise AnalysisError(f"gas_exponent n must be in [1, 1.67] (1 isothermal, 1.4 adiabatic "
                            f"air, 5/3 monatomic), got {well.gas_exponent!r}")
    if well.gas_fraction > 0 and not well.dead_volume > 0:
        raise AnalysisError(f"a chamber with free gas needs a dead volume: chamber_volume "
                            f"{well.chamber_volume:.6g} m^3 is not above the swept volume "
                            f"{well.plunger_area * well.stroke:.6g} m^3")
    if well.damping < 0 or well.valve_opening < 0:
        raise AnalysisError("damping and valve_opening must be >= 0")
    if not isinstance(well.motion, Motion) and well.motion not in ("harmonic", "crank"):
        raise AnalysisError(f"motion must be 'harmonic', 'crank' or a Motion, got "
                            f"{well.motion!r}")
    if not well.intake_pressure > -ATMOSPHERE:  # gauge: below vacuum is a sign or unit slip
        raise AnalysisError(f"the intake pressure {well.intake_pressure / PSI:.4g} psi (gauge) "
                            f"is below vacuum ({-ATMOSPHERE / PSI:.3g} psi gauge)")
    if not well.intake_pressure < well.discharge_pressure:  # the pump would lift nothing
        raise AnalysisError(
            f"the intake pressure {whole_text(well.intake_pressure / PSI)} psi is not below the "
            f"discharge pressure {whole_text(well.discharge_pressure / PSI)} psi (tubing head "
            f"{whole_text(well.head_pressure / PSI)} psi + {well.rods.length / FT:.0f} ft of "
            "fluid over the pump): the well would flow and the pump lift nothing; give a lower "
            "intake pressure or a deeper pump")


def check_prediction_size(well: PumpWell, steps: int) -> None:
    """The budgets of a prediction, checked before anything is allocated: rod segments (the
    modes cost segments^3) and grid steps x segments (the response is steps x 2 segments);
    every engine that predicts a card (:func:`predict_card`,
    :func:`~ve_circuits.pump.deviated.predict_deviated`) checks them first.

    Raises
    ------
    ResourceError
        Over the ``predict_segments`` or ``predict_work`` budget (:mod:`ve_circuits.budget`).

    Examples
    --------
    >>> check_prediction_size(example_well(), 2000)  # 20 segments x 2,000 steps: within
    >>> check_prediction_size(example_well(), 10**8)
    Traceback (most recent call last):
    ...
    ve_circuits.errors.ResourceError: 100,000,000 steps x 20 segments: ...
    """
    from ve_circuits.budget import check_count

    string = getattr(well.rods, "string", None)
    segments = well.rods.segments * (len(string.sections) if string is not None else 1)
    check_count("predict_segments", segments, detail="predict")
    check_count("predict_work", steps * segments,
                detail=f"{steps:,} steps x {segments:,} segments")


# state: u_1..u_n, v_1..v_n, w ; inputs: x_pr, 1 ; outputs below
OUTPUTS = ("polished-rod load", "plunger position", "pump load", "chamber pressure",
           "standing-valve flow", "travelling-valve flow")


def pump_system(well: PumpWell) -> SwitchedSystem:
    """The eight LTI networks (standing valve, travelling valve, void) of a well."""
    _check_well(well)
    return _system_of(well, rod_ladder(well.rods, damping=well.damping))


def _system_of(well: PumpWell, ladder: RodLadder) -> SwitchedSystem:
    return tabulate(("standing valve", "travelling valve", "void"),
                    lambda on: _mode(well, ladder, on))


def _mode(well: PumpWell, ladder: RodLadder, on: tuple[bool, ...]) -> SwitchedMode:
    m, k, c = ladder.masses, ladder.springs, ladder.damping
    n = m.size
    N = 2 * n + 1
    sv, tv, void = on
    gap, Ap, C = well.gap, well.plunger_area, well.compliance
    pd, pv = well.discharge_pressure, well.void_pressure
    # chamber pressure p_c = Pw * w + P1 (a row over the state, a constant)
    Pw, P1 = (0.0, pv) if void else (1.0 / C, pv)
    A, B = np.zeros((N, N)), np.zeros((N, 2))
    iu, iv, iw = np.arange(n), n + np.arange(n), 2 * n
    A[iu, iv] = 1.0
    weight, _ = ladder.weights(well.fluid_density)  # each node's own buoyancy
    for i in range(n):  # spring i joins node i-1 (the polished rod for i = 0) to mass i
        if i == 0:
            B[iv[0], 0] += k[0] / m[0]
        else:
            A[iv[i], iu[i - 1]] += k[i] / m[i]
            A[iv[i - 1], iu[i]] += k[i] / m[i - 1]
            A[iv[i - 1], iu[i - 1]] -= k[i] / m[i - 1]
        A[iv[i], iu[i]] -= k[i] / m[i]
        A[iv[i], iv[i]] -= c[i] / m[i]
        B[iv[i], 1] -= weight[i] / m[i]
    # plunger force (Ap + a)(p_c - p_d) - c v on the bottom mass
    bottom = iv[-1]
    A[bottom, iw] += (Ap + gap.coupling) * Pw / m[-1]
    B[bottom, 1] += (Ap + gap.coupling) * (P1 - pd) / m[-1]
    A[bottom, bottom] -= gap.drag / m[-1]
    # chamber volume balance: w' = q_sv - q_tv - Q_gap - Ap v
    g_sv = 1 / well.inflow_resistance if sv else 0.0
    g_tv = 1 / well.valve_resistance if tv else 1 / well.tv_leak_resistance
    crack_tv = well.valve_opening if tv else 0.0
    # q_sv = g_sv (p_in - p_c - crack); q_tv = g_tv (p_c - p_d - crack_tv)
    A[iw, iw] -= (g_sv + g_tv + gap.conductance) * Pw
    B[iw, 1] += (g_sv * (well.intake_pressure - P1 - well.valve_opening)
                 - g_tv * (P1 - pd - crack_tv) - gap.conductance * (P1 - pd))
    A[iw, bottom] -= Ap + gap.coupling
    # switching functions: s_sv = p_in - p_c - crack; s_tv = p_c - p_d - crack; s_void = -w
    S, T = np.zeros((3, N)), np.zeros((3, 2))
    S[0, iw], T[0, 1] = -Pw, well.intake_pressure - P1 - well.valve_opening
    S[1, iw], T[1, 1] = Pw, P1 - pd - well.valve_opening
    S[2, iw] = -1.0
    Cout, Dout = np.zeros((len(OUTPUTS), N)), np.zeros((len(OUTPUTS), 2))
    Cout[0, iu[0]], Dout[0, 0] = -k[0], k[0]  # top spring tension
    Cout[1, iu[-1]] = 1.0
    Cout[2, iw], Dout[2, 1] = -(Ap + gap.coupling) * Pw, -(Ap + gap.coupling) * (P1 - pd)
    Cout[2, bottom] = gap.drag
    Cout[3, iw], Dout[3, 1] = Pw, P1
    Cout[4, iw], Dout[4, 1] = -g_sv * Pw, g_sv * (well.intake_pressure - P1 - well.valve_opening)
    Cout[5, iw], Dout[5, 1] = g_tv * Pw, g_tv * (P1 - pd - crack_tv)
    return SwitchedMode(A, B, Cout, Dout, S, T)


def well_motion(well: PumpWell) -> Motion:
    """The polished-rod motion of ``well`` (:mod:`ve_circuits.motion`).

    ``"harmonic"``, ``"crank"`` (slider crank of ratio ``crank_ratio``) or the motion
    itself (e.g. a pumping unit's :class:`ve_circuits.unit.LinkageMotion`).
    """
    if isinstance(well.motion, Motion):
        return well.motion
    return HarmonicMotion() if well.motion == "harmonic" else SliderCrankMotion(well.crank_ratio)


def polished_rod_position(well: PumpWell, t: np.ndarray) -> np.ndarray:
    """Polished-rod position [m] above the bottom of its stroke."""
    return rod_kinematics(well_motion(well), t, stroke=well.stroke, period=well.period)[0]


def polished_rod_motion(well: PumpWell, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polished-rod velocity [m/s] and acceleration [m/s^2], the exact derivatives.

    >>> w = example_well()
    >>> v, a = polished_rod_motion(w, np.array([0.0]))
    >>> round(float(a[0]), 6) == round((w.stroke / 2) * (2 * math.pi / w.period) ** 2, 6)
    True
    """
    _, v, a = rod_kinematics(well_motion(well), t, stroke=well.stroke, period=well.period)
    return v, a


@dataclass(frozen=True)
class PredictedCard:
    """One stroke in periodic steady state (SI).

    ``surface_position``/``surface_load``: polished rod; ``pump_position`` (from
    the bottom of the plunger's travel) / ``pump_load`` (fluid and gap force
    down on the plunger); ``response`` holds every state and switch event.
    """

    well: PumpWell
    t: np.ndarray
    surface_position: np.ndarray
    surface_load: np.ndarray
    pump_position: np.ndarray
    pump_load: np.ndarray
    chamber_pressure: np.ndarray
    response: SwitchedResponse
    periods: int
    engine: str = "switching engine: exact LTI modes, valve instants to 1e-9 s"


def _static_state(system: SwitchedSystem, u0: np.ndarray) -> np.ndarray:
    """Rods hanging at rest with the travelling valve open (the plunger at the bottom)."""
    mode = system.modes[(False, True, False)]
    return np.linalg.solve(mode.A, -mode.B @ u0)


def predict_card(well: PumpWell, *, steps: int = 2000, tol: float = 1e-7,
                 max_strokes: int = 200) -> PredictedCard:
    """Simulate ``well`` to periodic steady state; ``steps`` grid steps per stroke.

    Examples
    --------
    >>> card = predict_card(example_well(), steps=1000)
    >>> f"{card.surface_load.max() / LBF:.0f} lbf peak, {card.surface_load.min() / LBF:.0f} min"
    '11768 lbf peak, 5307 min'
    """
    if steps < 50:
        raise AnalysisError("need at least 50 steps per stroke")
    _check_well(well)
    check_prediction_size(well, steps)
    ladder = rod_ladder(well.rods, damping=well.damping)  # once: the modes and the top node
    system = _system_of(well, ladder)
    t = np.linspace(0.0, well.period, steps + 1)
    u = np.column_stack((polished_rod_position(well, t), np.ones_like(t)))
    u[-1, 0] = u[0, 0]
    x0 = _static_state(system, u[0])
    if well.gas_fraction > 0:
        r, periods, engine = _gas_chamber_stroke(well, ladder, t, x0, tol=tol,
                                                 max_strokes=max_strokes)
    else:
        r, periods = periodic_switched(system, t, u, x0=x0, tol=tol, max_periods=max_strokes,
                                       advice="max_strokes= in Python")
        engine = PredictedCard.engine
    plunger = r.y[:, 1]
    # the polished rod carries the top node too: its weight in fluid, damping and inertia
    velocity, acceleration = polished_rod_motion(well, t)
    _, weight = ladder.weights(well.fluid_density)
    top = weight + ladder.top_mass * acceleration + ladder.top_damping * velocity
    return PredictedCard(well, t, u[:, 0], r.y[:, 0] + top, plunger - plunger.min(),
                         r.y[:, 2], r.y[:, 3], r, periods, engine)


def _gas_chamber_stroke(well: PumpWell, ladder: RodLadder, t: np.ndarray, x0: np.ndarray, *,
                        tol: float, max_strokes: int):
    """The stroke of a chamber with free gas (:mod:`ve_circuits.pump.gaschamber`): the
    rods of the all-shut void mode (chamber at ``p_void``) plus the gas chamber's force."""
    from ve_circuits.pump.gaschamber import GasChamber, LinearRods, periodic_gas_chamber

    n = ladder.masses.size
    mode = _mode(well, ladder, (False, False, True))
    rods = LinearRods(mode.A[:2 * n, :2 * n], mode.B[:2 * n], mode.C[:, :2 * n], mode.D,
                      bottom=n - 1, mass=float(ladder.masses[-1]), p_ref=well.void_pressure,
                      u0=float(x0[n - 1]))
    gap = well.gap
    chamber = GasChamber(
        area=well.plunger_area, dead_volume=well.dead_volume, gas_fraction=well.gas_fraction,
        exponent=well.gas_exponent, intake_pressure=well.intake_pressure,
        discharge_pressure=well.discharge_pressure,
        inflow_conductance=1 / well.inflow_resistance,
        valve_conductance=1 / well.valve_resistance,
        leak_conductance=1 / well.tv_leak_resistance, gap_conductance=gap.conductance,
        coupling=gap.coupling, crack=well.valve_opening)

    def drive(times: np.ndarray) -> np.ndarray:
        return polished_rod_position(well, times)

    return periodic_gas_chamber(rods, chamber, t, drive, x0=x0[:2 * n], tol=tol,
                                max_periods=max_strokes)


@dataclass(frozen=True)
class CardEnergy:
    """Work per stroke of a predicted card (J) and the powers at its pumping speed (W).

    ``surface_work``: the polished rod's, ``∮ F dx`` over the surface card (its area);
    ``pump_work``: what the rods do on the plunger, ``∮ F_pump dx_plunger`` (the pump
    card's area); ``rod_dissipation``: the rods' viscous damping, ``∫ Σ c_i v_i² dt``
    (the polished rod's own node included).  At periodic steady state the stored
    energy returns to its start, so ``surface_work = pump_work + rod_dissipation``;
    ``imbalance`` is what the grid leaves of that, relative to ``surface_work``.
    """

    surface_work: float
    pump_work: float
    rod_dissipation: float
    period: float

    @property
    def surface_power(self) -> float:
        """Polished-rod power [W] (PRHP in W)."""
        return self.surface_work / self.period

    @property
    def pump_power(self) -> float:
        return self.pump_work / self.period

    @property
    def imbalance(self) -> float:
        return (self.surface_work - self.pump_work - self.rod_dissipation) / self.surface_work


def card_energy(card: PredictedCard) -> CardEnergy:
    """Work and power of the polished rod, of the pump, and lost in the rods, per stroke.

    Trapezoidal sums on the card's grid (second order in the step).

    Raises
    ------
    AnalysisError
        If the card does not cover exactly one stroke.

    Examples
    --------
    >>> e = card_energy(predict_card(example_well(), steps=1000))
    >>> round(e.surface_power / HP, 2), round(e.pump_power / HP, 2), abs(e.imbalance) < 1e-3
    (4.96, 4.23, True)
    """
    well, t = card.well, card.t
    if not math.isclose(float(t[-1] - t[0]), well.period, rel_tol=1e-9):
        raise AnalysisError(f"the card covers {t[-1] - t[0]:.6g} s, not one stroke of "
                         f"{well.period:.6g} s")
    ladder = rod_ladder(well.rods, damping=well.damping)
    n = ladder.masses.size
    v_top, _ = polished_rod_motion(well, t)
    v = card.response.x[:, n:2 * n]
    surface = np.trapezoid(card.surface_load * v_top, t)
    pump = np.trapezoid(card.pump_load * v[:, -1], t)
    lost = np.trapezoid(v**2 @ ladder.damping + ladder.top_damping * v_top**2, t)
    return CardEnergy(float(surface), float(pump), float(lost), well.period)


def well_rods(well: PumpWell):
    """The well's rods as a :class:`ve_circuits.wells.rodstring.RodString`, in its fluid.

    >>> rods = well_rods(example_well())
    >>> round(rods.length / FT), round(rods.fluid_sg * 999.0)
    (4000, 900)
    """
    from ve_circuits.units import WATER_DENSITY
    from ve_circuits.wells.rodstring import RodString as Taper

    sg = well.fluid_density / WATER_DENSITY
    return Taper(well.rods.string.sections, sg, well.rods.string.source)


def check_predicted(card: PredictedCard, *, deviated: object | None = None):
    """The plausibility verdict (:mod:`ve_circuits.wells.plausibility`) on a predicted card.

    The well's pump depth, fluid, plunger and tubing head pressure bound it; a
    card the model predicts for an impossible well (rods in compression, a
    plunger stroke beyond what the rods can give) is not a result.  ``deviated``
    (a :class:`~ve_circuits.pump.deviated.DeviatedCard` of this card): the rods'
    weight is the model's own along the hole (its ``rod_weight``) and the fluid column
    the pump's true vertical depth.

    >>> check_predicted(predict_card(example_well(), steps=400)).plausible
    True
    """
    from ve_circuits.wells.plausibility import check_card

    well = card.well
    energy = card_energy(card)
    rods = well_rods(well)
    along = {} if deviated is None else {"rod_weight": deviated.rod_weight,
                                         "tvd": deviated.tvd}
    return check_card(surface_position=card.surface_position[:-1],
                      surface_load=card.surface_load[:-1],
                      pump_position=card.pump_position[:-1], pump_load=card.pump_load[:-1],
                      pump_work=energy.pump_work, surface_work=energy.surface_work,
                      period=well.period, rods=rods, pump_depth=rods.length,
                      fluid_density=well.fluid_density,
                      plunger_diameter=well.plunger_diameter,
                      tubing_pressure=well.head_pressure, **along)


def well_hand_estimate(well: PumpWell) -> HandEstimate:
    """The classical hand estimates of :mod:`ve_circuits.pump.handcalc` for ``well``.

    Fluid load ``F_o = (p_d - p_in) A_p``; rods, fluid, stroke, speed and the rods'
    damping from the well.  For a crank-driven well the rod-wave term uses the crank's
    motion (Mills' estimate stays the harmonic one).

    Raises
    ------
    AnalysisError
        As :func:`ve_circuits.pump.handcalc.hand_estimate`; or the string has several
        tapers (the hand estimates are for one).
    """
    from ve_circuits.pump.handcalc import hand_estimate as classical

    if len(well.rods.string.sections) > 1:
        raise AnalysisError("the hand estimates are for a single-taper string; this one has "
                         f"{len(well.rods.string.sections)} tapers")
    sec = well.rods.string.sections[0]
    fo = (well.discharge_pressure - well.intake_pressure) * well.plunger_area

    return classical(rod_length=sec.length, rod_area=sec.area, rod_modulus=sec.modulus,
                     rod_density=sec.density, buoyancy_density=sec.bar_density,
                     fluid_density=well.fluid_density, fluid_load=fo,
                     stroke=well.stroke, spm=well.spm, damping=well.damping,
                     motion=None if well.motion == "harmonic" else motion_function(
                         well_motion(well), stroke=well.stroke, period=well.period))


def hand_estimate(well: PumpWell) -> tuple[float, float]:
    """Classical peak and minimum polished-rod loads [N] (Mills' acceleration factor).

    ``PPRL = W_rf + F_o + W_r alpha`` and ``MPRL = W_rf - W_r alpha`` with
    ``W_r`` the rod weight in air, ``W_rf = W_r (1 - rho_f / rho_s)`` in fluid,
    ``F_o = (p_d - p_in) A_p`` the fluid load and ``alpha = (S/2) omega^2 / g``
    (field form ``S N^2 / 70471.2``, ``S`` stroke [in], ``N`` [SPM]); see
    :func:`well_hand_estimate` for the plunger stroke and the RP 11L groups.

    Raises
    ------
    AnalysisError
        As :func:`well_hand_estimate`.
    """
    h = well_hand_estimate(well)
    return h.pprl, h.mprl


def plot_cards(card: PredictedCard, *, ax=None, label: str | None = None):
    """Surface and pump cards in oilfield units (in, klbf) on one axes; returns it."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.5))
    kl = 1000 * LBF
    sp = ax.plot(card.surface_position / IN, card.surface_load / kl,
                 label=f"surface{' — ' + label if label else ''}")
    ax.plot(card.pump_position / IN, card.pump_load / kl, "--", color=sp[0].get_color(),
            label=f"pump{' — ' + label if label else ''}")
    ax.set_xlabel("position [in] (polished rod; plunger from its lowest point)")
    ax.set_ylabel("load [klbf]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def resized_well(well: PumpWell, **changes: object) -> PumpWell:
    """``well`` with ``changes`` (fields of :class:`PumpWell`); a new ``stroke`` or
    ``plunger_diameter`` resizes the pump chamber to 1.2 x the swept volume (as
    :func:`example_well` sizes it), unless ``chamber_volume`` is given too.

    >>> w = resized_well(example_well(), stroke=50 * IN)
    >>> round(w.chamber_volume / (math.pi * w.plunger_diameter**2 / 4 * w.stroke), 12)
    1.2
    """
    if ("stroke" in changes or "plunger_diameter" in changes) and "chamber_volume" not in changes:
        d = float(changes.get("plunger_diameter", well.plunger_diameter))  # type: ignore[arg-type]
        stroke = float(changes.get("stroke", well.stroke))  # type: ignore[arg-type]
        check_pump_size(plunger_diameter=d, stroke=stroke)  # before sizing from them
        changes["chamber_volume"] = 1.2 * math.pi * d**2 / 4 * stroke
    return replace(well, **changes)
