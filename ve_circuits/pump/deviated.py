"""Predicted cards in a deviated well: Coulomb drag of the rods on the tubing at every node.

The well of :mod:`ve_circuits.pump.predict` (the rod ladder, plunger, gap, valves
and chamber), its rod string laid along a directional survey
(:mod:`ve_circuits.wells.survey`):

* **side loads** -- the soft-string model on every rod segment
  (:func:`~ve_circuits.wells.survey.side_loads`) under the segment's static
  tension: the axial buoyant weight of the rods below (``w cos I`` along the hole)
  plus half the fluid load ``F_o = (p_d - p_in) A_p`` (its mean over a full-pump
  stroke); each node takes half of each segment beside it, as the masses are lumped;
* **drag** -- a Coulomb friction element (kind ``Y``, :mod:`ve_circuits.timedomain.friction`)
  from every rod node to the tubing with ``Fs = Fk = mu N``: the exact stick/slip
  event engine, the valves joined to it as switches, run stroke after stroke to the
  periodic steady state.  The polished rod's own half segment drags with the sign of
  its imposed velocity (added to the polished-rod load);
* **gravity** -- each node's weight in fluid along the hole, ``m g (1 - rho_f/rho_s) cos I``;
  the discharge pressure from the true vertical depth of the pump, ``p_head + rho_f g TVD``.

The drag energy per stroke is what the friction elements dissipate over the last
stroke (``Fk`` times the distance slid, exact) plus the polished rod's ``mu N_0 2 S``.
With no drag (``mu = 0``, or a vertical hole: no side load) it is the vertical
model with the weights along the hole, run by the switching engine as
:func:`~ve_circuits.pump.predict.predict_card` runs it (a vertical survey gives
today's card to rounding).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.pump.predict import (
    G,
    PredictedCard,
    PumpWell,
    check_prediction_size,
    polished_rod_motion,
    polished_rod_position,
    pump_system,
    rod_ladder,
)
from ve_circuits.timedomain.switching import (
    SwitchedMode,
    SwitchedResponse,
    SwitchedSystem,
    SwitchEvent,
    periodic_switched,
)
from ve_circuits.units import FT, PSI, whole_text
from ve_circuits.wells.survey import Survey, side_loads, survey_at, tvd_at

__all__ = ["FRICTION_FLOOR", "METHOD", "METHOD_NO_DRAG", "DeviatedCard", "DeviatedHand",
           "deviated_hand_estimate", "node_side_loads", "predict_deviated", "pump_tvd"]

#: The smallest friction coefficient but 0 the event engine takes.  Below ~1e-12 here the
#: drag of a node (mu N, N ~ 100 N) is under the engine's zero of a guard (1e-13 of the
#: state's size, ~1e-9 N of ~3e4 N rod loads): rounding decides stick or slip, and the
#: events chatter without end.  No rods on tubing come near: 0.05-0.4.
FRICTION_FLOOR = 1e-6

#: What the output says of the method without drag (a friction coefficient of 0, or a
#: survey that loads no node).
METHOD_NO_DRAG = ("deviated well without drag (friction 0, or no side load on any node): the "
                  "rods' weights along the hole and the discharge pressure from the pump's "
                  "TVD, on the switching engine as plain predict")

#: What the output says of the method.
METHOD = ("deviated well: soft-string side loads (static tension: axial buoyant weight below "
          "plus half the fluid load) on every rod segment, Coulomb drag mu*N at every rod node "
          "by the exact stick/slip event engine (sign from the rod velocity), weights along the "
          "hole, discharge pressure from the pump's TVD")


@dataclass(frozen=True)
class DeviatedCard:
    """A predicted card in a deviated well (SI).

    ``card`` the predicted card (its ``pump_load`` is the fluid and gap force on the
    plunger, its ``surface_load`` includes the drag); ``depths`` [m] MD of the ladder's
    nodes (0: the polished rod); ``side_load`` [N] on each node; ``inclination`` [rad]
    at each node; ``drag_energy`` [J] per stroke, ``node_drag`` [J] per node;
    ``events`` the stick/slip and valve events of the last stroke; ``tvd`` [m] of the pump;
    ``rod_weight`` [N] the rods' buoyant weight along the hole (each node's times the
    cosine of its inclination: what the polished rod carries at rest); ``cache`` what the
    event engine kept built and dropped for room over the run (its bound shapes the time,
    never the numbers).
    """

    card: PredictedCard
    friction: float
    depths: np.ndarray
    side_load: np.ndarray
    inclination: np.ndarray
    drag_energy: float
    node_drag: np.ndarray
    events: int
    tvd: float
    rod_weight: float
    method: str = METHOD
    #: Mills' rigid-rod loads of this well along the hole, with the drag
    #: (:func:`deviated_hand_estimate`)
    hand: DeviatedHand | None = None
    #: what the event engine kept built (``EventResponse.cache`` of
    #: :mod:`ve_circuits.timedomain.friction`: phase tuples built, dropped for room,
    #: bytes, rebuilt after a drop), None without drag
    cache: dict | None = None


@dataclass(frozen=True)
class DeviatedHand:
    """Mills' rigid-rod polished-rod loads in a deviated well, with the drag (SI, N).

    Rigid rods move with the polished rod, so every node slips as it does: just after
    the bottom reversal the drag ``mu sum N`` adds to the load, just after the top it
    takes from it.  ``rod_weight`` the buoyant weight along the hole (each node's
    times the cosine of its inclination), ``fluid_load`` ``(p_d - p_in) A_p`` with the
    discharge pressure from the pump's TVD, ``inertia`` ``W_r alpha`` (``W_r`` the rods'
    weight in air, ``alpha = (S/2) omega^2 / g``: harmonic motion, as Mills'), ``drag``
    the side loads of every node (the polished rod's half segment too) times ``mu``.
    """

    rod_weight: float
    fluid_load: float
    inertia: float
    drag: float

    @property
    def pprl(self) -> float:
        """Peak polished-rod load ``W_rf + F_o + W_r alpha + mu sum N`` [N]."""
        return self.rod_weight + self.fluid_load + self.inertia + self.drag

    @property
    def mprl(self) -> float:
        """Minimum polished-rod load ``W_rf - W_r alpha - mu sum N`` [N]."""
        return self.rod_weight - self.inertia - self.drag


def deviated_hand_estimate(well: PumpWell, survey: Survey, *, friction: float
                           ) -> DeviatedHand:
    """Mills' rigid-rod loads of ``well`` along ``survey`` with drag coefficient
    ``friction`` (:class:`DeviatedHand`; the side loads of :func:`node_side_loads`).

    Raises
    ------
    AnalysisError
        As :func:`predict_deviated` refuses the well, survey or coefficient.

    Examples
    --------
    A straight hole at 30 deg from the surface: the side loads add up to the buoyant
    weight times ``sin I``, the weight along the hole is it times ``cos I``:

    >>> from ve_circuits.pump.predict import example_well
    >>> s = Survey(np.array([0.0, 5000 * FT]), np.full(2, np.radians(30)), np.zeros(2))
    >>> h = deviated_hand_estimate(example_well(), s, friction=0.2)
    >>> print(f"{h.drag / h.rod_weight:.12f} {0.2 * math.tan(math.radians(30)):.12f}")
    0.115470053838 0.115470053838
    """
    _check(well, survey, friction)
    _check_lift(well, survey)
    _, normal, inc = node_side_loads(well, survey)
    return _hand(well, survey, friction, normal, inc)


def _hand(well: PumpWell, survey: Survey, friction: float, normal: np.ndarray,
          inc: np.ndarray) -> DeviatedHand:
    """:class:`DeviatedHand` from the nodes' side loads and inclinations."""
    masses = _node_masses(well)
    omega = 2 * math.pi / well.period
    return DeviatedHand(_weight_along(well, inc), _fluid_load(well, survey),
                        float(masses.sum()) * (well.stroke / 2) * omega ** 2,
                        float(friction * normal.sum()))


def _node_masses(well: PumpWell) -> np.ndarray:
    """The ladder's masses [kg], the polished rod's half segment first."""
    ladder = rod_ladder(well.rods, damping=0.0)
    return np.concatenate([[ladder.top_mass], ladder.masses])


def _node_weights(well: PumpWell, ladder=None) -> np.ndarray:
    """Each node's weight in the well's fluid [N], the polished rod's first: its half cells
    each buoyed by their own material (:meth:`~ve_circuits.pump.predict.RodLadder.weights`;
    ``ladder``: the well's, when the caller has it)."""
    ladder = rod_ladder(well.rods, damping=0.0) if ladder is None else ladder
    weight, top = ladder.weights(well.fluid_density)
    return np.concatenate([[top], weight])


def _weight_along(well: PumpWell, inc: np.ndarray) -> float:
    """The rods' buoyant weight along the hole [N]: each node's times ``cos I``."""
    return float(_node_weights(well) @ np.cos(inc))


def _discharge(well: PumpWell, survey: Survey) -> float:
    """The discharge pressure at the pump [Pa]: the tubing head plus the fluid over its
    TVD."""
    return well.head_pressure + well.fluid_density * G * pump_tvd(survey, well.rods.length)


def _fluid_load(well: PumpWell, survey: Survey) -> float:
    """``(p_d - p_in) A_p`` [N], the discharge pressure from the pump's TVD."""
    return (_discharge(well, survey) - well.intake_pressure) * well.plunger_area


def _check_lift(well: PumpWell, survey: Survey) -> None:
    """Refuse an intake pressure at or above the discharge pressure at the pump's TVD (the
    well would flow), naming the TVD (the vertical check would name the MD)."""
    tvd, discharge = pump_tvd(survey, well.rods.length), _discharge(well, survey)
    if not well.intake_pressure < discharge:
        raise AnalysisError(
            f"the intake pressure {whole_text(well.intake_pressure / PSI)} psi is not below the "
            f"discharge pressure {whole_text(discharge / PSI)} psi at the pump (tubing head "
            f"{whole_text(well.head_pressure / PSI)} psi + the fluid over the pump's "
            f"{tvd / FT:,.0f} ft TVD, at {well.rods.length / FT:,.0f} ft MD along "
            f"{survey.source}): the well would flow and the pump lift nothing; give a lower "
            "intake pressure or a deeper pump")


def _nodes(well: PumpWell) -> np.ndarray:
    """MD [m] of the ladder's nodes, the polished rod first."""
    ends = [0.0]
    for sec in well.rods.string.sections:
        h = sec.length / well.rods.segments
        ends += [ends[-1] + h * (k + 1) for k in range(well.rods.segments)]
    return np.array(ends)


def _check(well: PumpWell, survey: Survey, friction: float) -> None:
    if not (isinstance(friction, float | int) and math.isfinite(friction)
            and 0 <= friction <= 1):
        raise AnalysisError(f"the friction coefficient must be within 0..1 (rods on tubing "
                            f"0.05-0.4), got {friction!r}")
    if 0 < friction < FRICTION_FLOOR:
        raise AnalysisError(f"a friction coefficient of {friction:g} is below {FRICTION_FLOOR:g}: "
                            "its drag is within rounding of the rod loads, where the event "
                            "engine cannot tell stick from slip (give 0 for no friction; rods "
                            "on tubing 0.05-0.4)")
    if well.gas_fraction > 0:
        raise AnalysisError("a deviated well with free gas in the chamber: the drag engine "
                            "takes a liquid-filled chamber only (gas_fraction 0); the gas "
                            "chamber is not joined to it yet")
    if survey.md[-1] < well.rods.length * (1 - 1e-9):
        raise AnalysisError(f"{survey.source}: the survey ends at {survey.md[-1] / FT:.0f} ft "
                            f"MD, above the pump at {well.rods.length / FT:.0f} ft: it must "
                            "cover the rod string")
    if survey.md[0] > 1e-9 * well.rods.length:
        raise AnalysisError(f"{survey.source}: the survey starts at {survey.md[0] / FT:.0f} ft "
                            "MD: it must start at the surface (MD 0)")


def pump_tvd(survey: Survey, depth: float) -> float:
    """True vertical depth [m] at measured depth ``depth``
    (:func:`~ve_circuits.wells.survey.tvd_at`).

    >>> s = Survey(np.array([0.0, 1000.0]), np.zeros(2), np.zeros(2))
    >>> pump_tvd(s, 800.0)
    800.0
    """
    return tvd_at(survey, depth)


def node_side_loads(well: PumpWell, survey: Survey) -> tuple[np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """``(depths, side load [N], inclination [rad])`` at every node of the well's ladder.

    Segment loads by :func:`~ve_circuits.wells.survey.side_loads` under the static
    tension of the module notes; a node takes half of each adjacent segment's load.
    """
    depths = _nodes(well)
    inc, _ = survey_at(survey, depths)
    axial = _node_weights(well) * np.cos(inc)
    fo = _fluid_load(well, survey)
    # tension in segment k (nodes k, k+1): everything hanging from node k+1 down
    below = np.cumsum(axial[::-1])[::-1]
    tension = below[1:] + fo / 2
    # each segment's weight in the fluid per length, of its own section's material
    weight = np.array([sec.density * sec.area * G * (1 - well.fluid_density / sec.bar_density)
                       for sec in well.rods.string.sections for _ in range(well.rods.segments)])
    seg = side_loads(survey, depths, tension=tension, weight=weight)
    node = np.zeros(depths.size)
    node[:-1] += seg / 2
    node[1:] += seg / 2
    return depths, node, inc


def predict_deviated(well: PumpWell, survey: Survey, *, friction: float, steps: int = 2000,
                     tol: float = 1e-7, max_strokes: int = 200,
                     on_stroke: Callable[[int, float, int], None] | None = None
                     ) -> DeviatedCard:
    """The periodic steady-state card of ``well`` along ``survey`` with drag coefficient
    ``friction`` (module notes).  ``on_stroke(stroke, change, events)``: called after each
    stroke of the event engine (with drag), as
    :func:`~ve_circuits.timedomain.friction.periodic_events`'s ``on_period``.

    Raises
    ------
    AnalysisError
        A friction coefficient outside 0..1 or below :data:`FRICTION_FLOOR` but not 0,
        a survey that does not cover the rods
        from the surface, free gas in the chamber (not joined yet), a well
        :func:`~ve_circuits.pump.predict.pump_system` refuses, or no steady state.
    ChatteringError, ResourceError
        From the event engine (events that do not settle; the event budget); the
        prediction's size budgets first
        (:func:`~ve_circuits.pump.predict.check_prediction_size`).

    Examples
    --------
    A vertical hole has no side load, and no drag:

    >>> from ve_circuits.pump.predict import example_well
    >>> from ve_circuits.units import FT
    >>> s = Survey(np.array([0.0, 5000 * FT]), np.zeros(2), np.zeros(2))
    >>> d = predict_deviated(example_well(), s, friction=0.2, steps=200)
    >>> d.drag_energy, d.events
    (0.0, 0)
    """
    _check(well, survey, friction)
    if steps < 50:
        raise AnalysisError("need at least 50 steps per stroke")
    check_prediction_size(well, steps)
    _check_lift(well, survey)
    tvd = pump_tvd(survey, well.rods.length)
    depths, normal, inc = node_side_loads(well, survey)
    # the discharge pressure of the system from the TVD: p_head + rho g L -> rho g TVD
    system_well = replace(well, head_pressure=well.head_pressure
                          - well.fluid_density * G * (well.rods.length - tvd))
    base = pump_system(system_well)
    n = depths.size - 1
    ladder = rod_ladder(well.rods, damping=well.damping)
    weights = _node_weights(well, ladder)
    # the weight across the hole, off each node (per unit mass: the mode's input rows)
    lift = weights[1:] / ladder.masses * (1 - np.cos(inc[1:]))
    modes = {}
    for on, mode in base.modes.items():
        B = mode.B.copy()
        B[n + np.arange(n), 1] += lift
        modes[on] = SwitchedMode(mode.A, B, mode.C, mode.D, mode.S, mode.T)
    system = SwitchedSystem(base.names, modes)
    t = np.linspace(0.0, well.period, steps + 1)
    u = np.column_stack((polished_rod_position(well, t), np.ones_like(t)))
    u[-1, 0] = u[0, 0]
    still = modes[(False, True, False)]
    x0 = np.linalg.solve(still.A, -still.B @ u[0])
    drag = friction * normal
    method = METHOD
    if np.any(drag[1:] > 0):
        r, periods, node_drag, count, kept = _with_drag(system, ladder, drag, t, u, x0,
                                                        tol, max_strokes, on_stroke)
        engine = ("event engine: exact stick/slip and valve instants (Coulomb drag at every "
                  "rod node, valves as switches)")
    else:
        r, periods = periodic_switched(system, t, u, x0=x0, tol=tol, max_periods=max_strokes,
                                       advice="max_strokes= in Python")
        node_drag, count, engine, kept = np.zeros(n + 1), 0, PredictedCard.engine, None
        method = METHOD_NO_DRAG
    velocity, acceleration = polished_rod_motion(well, t)
    top = (weights[0] * math.cos(inc[0]) + ladder.top_mass * acceleration
           + ladder.top_damping * velocity + drag[0] * np.sign(velocity))
    node_drag[0] = drag[0] * 2 * well.stroke
    plunger = r.y[:, 1]
    card = PredictedCard(well, t, u[:, 0], r.y[:, 0] + top, plunger - plunger.min(),
                         r.y[:, 2], r.y[:, 3], r, periods, engine)
    return DeviatedCard(card, float(friction), depths, normal, inc, float(node_drag.sum()),
                        node_drag, count, tvd, _weight_along(well, inc),
                        method=method, hand=_hand(well, survey, friction, normal, inc),
                        cache=kept)


def _with_drag(system: SwitchedSystem, ladder, drag: np.ndarray, t, u, x0, tol: float,
               max_strokes: int, on_stroke=None):
    """The event engine's periodic run with a friction on every dragging node and the
    three valves as switches; returns the card's response in the switching engine's form."""
    from ve_circuits.timedomain.friction import (
        EventSystem,
        Nonlinear,
        SwitchTable,
        periodic_events,
    )

    N = system.order
    n = ladder.masses.size
    nodes = [i for i in range(n) if drag[i + 1] > 0]  # mass i is node i + 1
    q = len(nodes) + len(system.names)
    Bf, Cw = np.zeros((N, q)), np.zeros((q, N))
    for j, i in enumerate(nodes):
        Bf[n + i, j] = 1.0 / ladder.masses[i]
        Cw[j, n + i] = 1.0
    elements = tuple(Nonlinear(f"drag at node {i + 1}", "friction", fs=float(drag[i + 1]),
                               fk=float(drag[i + 1])) for i in nodes) + tuple(
        Nonlinear(name, "switch", sides=k) for k, name in enumerate(system.names))
    table = SwitchTable({on: (m.A, m.B, m.S, m.T) for on, m in system.modes.items()})
    off = system.modes[(False, False, False)]
    events = EventSystem(off.A, off.B, Bf, Cw, np.zeros((q, 2)), off.C, off.D,
                         np.zeros((off.C.shape[0], q)), elements, switches=table)
    phases0 = [0] * len(nodes) + [0, 1, 0]
    raw, periods = periodic_events(events, t, u, z0=np.concatenate([x0, np.zeros(q)]),
                                   phases0=phases0, tol=tol, max_periods=max_strokes,
                                   on_period=on_stroke, advice="max_strokes= in Python")
    x = raw.z[:, :N]
    on = raw.phases[:, len(nodes):].astype(bool)
    y = np.empty((t.size, off.C.shape[0]))
    for state in {tuple(bool(b) for b in row) for row in on}:
        rows = np.flatnonzero(np.all(on == np.array(state), axis=1))
        mode = system.modes[state]
        y[rows] = x[rows] @ mode.C.T + u[rows] @ mode.D.T
    switches = tuple(SwitchEvent(e.time, system.names.index(e.name), e.name, e.after == "on")
                     for e in raw.events if e.name in system.names)
    node_drag = np.zeros(n + 1)
    for j, i in enumerate(nodes):
        node_drag[i + 1] = raw.dissipated[-1, j] - raw.dissipated[0, j]
    return (SwitchedResponse(t, x, y, on, switches), periods, node_drag, len(raw.events),
            raw.cache)
