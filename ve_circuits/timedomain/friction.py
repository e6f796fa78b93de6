"""Coulomb friction and stops with exact events: the stick/slip/contact engine.

The linear rest of the network is ``x' = A x + Bu u + Bf f`` with the
relative velocity of every nonlinear element ``w = Cw x + Dw u``; ``f`` are the
forces the nonlinear elements put on their node a (node b gets ``-f``).  Each
element also carries its stretch ``e = x(a) - x(b)`` as a state (``e' = w``), so
the whole state is ``z = [x, e]``.  The inputs are linear between grid samples;
the extended input ``nu = [u, du/dt, 1]`` is then affine in time inside a step.

Every element is in one of a few *phases*, and in each tuple of phases (a *mode*)
the system is linear, ``z' = Am z + Bm nu``:

* **friction** ``Y`` (static force ``Fs``, kinetic ``Fk <= Fs``, viscous ``c``):
  slip+ (``w > 0``, ``f = -Fk - c w``), slip- (``w < 0``, ``f = +Fk - c w``) or
  stick (``w = 0`` held: ``f = lambda`` is the force that keeps ``w' = 0``,
  solved from the constraint, valid while ``|lambda| <= Fs``).  With a normal force
  from the network (``mu``, ``normal``: ``N = Nz z + Nnu nu``, another element's force),
  ``Fs = Fk = mu N`` follow the state: the stick band's guards read ``mu N`` and a
  slipping force is ``-+ mu N - c w``, linear in the state (slip+ and slip- then have
  their own ``Am``); where ``N`` falls to 0 the contact opens (phase *open*: no force)
  until ``N`` presses again, when it sticks or slips as its relative velocity says;
* **stop** ``G`` (stiffness ``k``, damping ``d``, ``gap``; one- or two-sided):
  free, pushing (``f = -k (e +- gap) - d w``, valid while it pushes, never
  pulls) or penetrated-but-released (the damping force would pull; ``f = 0``
  until the stretch is back past the gap or the law pushes again).

Each phase has linear *guards* ``g = Gz z + Gnu nu >= 0``.  A guard that is
negative at the end of a step is a crossing: its instant is the root of the
exactly propagated ``g(t)`` (the matrix exponential of the mode: no step-size
error, no smoothing), found to ``time_tol`` seconds by Brent's method (large systems:
Newton's method on the guard's closed form and its exact derivative, bracketed).  The state
is carried across unchanged, except that an element entering stick has its
relative velocity set exactly to zero (a projection along its own force
direction, of the size of the root's residual).  The phases are then made
consistent at the instant (a stick whose force exceeds ``Fs`` slips at once the
other way, and so on).  Refusals, each with a message: more transitions at one
instant than the elements can make (no consistent phase: chattering); events
piling up faster than ``zeno_span`` (Zeno); more than ``max_events`` in all (the
event budget, counted before each event is spent).

Large systems (more than ``_REDUCED_STATES`` states, a mode with a trusted
held/ramp/modal form, :mod:`ve_circuits.timedomain.reducedmodes`): every guard
is bounded over each grid step (its closed form along the piece and bounds on
its first and second derivatives), so a guard that goes negative and back
inside one step is found; where the bounds cannot rule a dip out, it is sampled
down to ``h / _DIP_SAMPLES`` (a graze shallower than the bound between such
samples is not an event).  Limitation elsewhere (small systems, a mode without
that form): a guard that goes negative and back within one grid step is not
seen; the grid ``dt`` must resolve the guards' wiggles (not the stiff decays,
which the exponential handles exactly): a step longer than half a period of a
mode's fastest oscillation is refused as the mode is first built.
"""

from __future__ import annotations

import itertools
import math
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ve_circuits._gc import paused_gc
from ve_circuits._lazy import lazy_module
from ve_circuits.budget import EVENT_BUDGET, check_events
from ve_circuits.errors import AnalysisError
from ve_circuits.numerics.expm_small import expm_small
from ve_circuits.numerics.flowintegrals import quadratic_integrals
from ve_circuits.numerics.kernels import eigen_form, phi12
from ve_circuits.timedomain.guardsearch import columns_dot, entered, padded_dot
from ve_circuits.timedomain.leanevents import LEAN_STATES, lean_loop
from ve_circuits.timedomain.modelibrary import ModeLibrary, guard_moduli, one_mass_frictions
from ve_circuits.timedomain.quietsteps import FIRST_BLOCK, LAST_BLOCK, MOST_SKIPPED, quiet_steps

__all__ = ["ChatteringError", "EventResponse", "EventSystem", "Nonlinear", "PhaseEvent",
           "SwitchTable", "periodic_events", "simulate_events"]

sla = lazy_module("scipy.linalg")  # loaded when used: every simulate imports this module

STICK, FREE = 0, 0
#: A friction whose normal force comes from the network, with that force at or below 0.
OPEN = 2
#: A guard's target for an open contact that presses again: stick or slip, as ``w`` is.
_CLOSE = 3
PHASE_NAMES = {("friction", 0): "stick", ("friction", 1): "slip+", ("friction", -1): "slip-",
               ("friction", OPEN): "open (no normal force)",
               ("stop", 0): "free", ("stop", -1): "contact (closing side)",
               ("stop", 1): "contact (opening side)", ("stop", -2): "released (closing side)",
               ("stop", 2): "released (opening side)", ("switch", 0): "off",
               ("switch", 1): "on"}


class ChatteringError(AnalysisError):
    """Events that do not settle: no consistent phase, or events piling up (Zeno)."""


@dataclass(frozen=True)
class Nonlinear:
    """One nonlinear element: ``kind`` "friction" (fs, fk, c; or mu with its ``normal``
    force's rows), "stop" (k, d, gap, sides) or "switch" (a check valve of
    :attr:`EventSystem.switches`, its index in ``sides``; its columns of ``Bf`` and rows
    of ``Cw`` are zero)."""

    name: str
    kind: str
    fs: float = 0.0
    fk: float = 0.0
    c: float = 0.0
    #: a friction's coefficient when its normal force is ``normal`` (else 0)
    mu: float = 0.0
    #: the normal force's rows ``(Nz, Nnu)``: ``N = Nz z + Nnu nu`` (tuples), or None
    normal: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    k: float = 0.0
    d: float = 0.0
    gap: float = 0.0
    sides: int = 1


@dataclass(frozen=True)
class EventSystem:
    """The linear rest of the network and its nonlinear elements (see the module docstring).

    ``A`` (n, n), ``Bu`` (n, m), ``Bf`` (n, q), ``Cw`` (q, n), ``Dw`` (q, m); outputs
    ``y = Cy x + Dyu u + Dyf f``.
    """

    A: np.ndarray
    Bu: np.ndarray
    Bf: np.ndarray
    Cw: np.ndarray
    Dw: np.ndarray
    Cy: np.ndarray
    Dyu: np.ndarray
    Dyf: np.ndarray
    elements: tuple[Nonlinear, ...]
    #: power terms ``c * y_i * y_j`` over the outputs (an index ``-1 - j`` is input ``j``),
    #: integrated on the exact solution into :attr:`EventResponse.port_work` (a source's
    #: work, a dashpot's dissipation)
    power_pairs: tuple[tuple[int, int, float], ...] = ()
    #: switches (check valves) joined to the engine, or None: see :class:`SwitchTable`
    switches: SwitchTable | None = None


@dataclass(frozen=True)
class SwitchTable:
    """Switches whose states change the linear part: for each tuple ``on`` of their
    states (True: on), ``modes[on] = (A, Bu, S, T)`` replaces the system's ``A`` and
    ``Bu``; switch ``k`` turns on when ``S[k] x + T[k] u`` turns positive and off when
    it turns negative (a check valve: ``S x + T u`` the pressure across it less its
    opening pressure).  The elements of kind "switch" carry the states, in order."""

    modes: Mapping[tuple[bool, ...], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class PhaseEvent:
    """Element ``name`` went from phase ``before`` to ``after`` at ``time`` [s]."""

    time: float
    name: str
    before: str
    after: str


@dataclass(frozen=True)
class EventResponse:
    """Grid ``t``; states ``z`` (N, n+q: x then the stretches e); outputs ``y``; the
    element forces ``f`` (N, q) and relative velocities ``w`` (N, q); the phases (N, q);
    the events; the energy each element dissipated up to each grid time (N, q) [J]."""

    t: np.ndarray
    z: np.ndarray
    y: np.ndarray
    f: np.ndarray
    w: np.ndarray
    phases: np.ndarray
    events: tuple[PhaseEvent, ...]
    dissipated: np.ndarray
    port_work: np.ndarray | None = None  # (N, len(power_pairs)) [J] since t[0]
    #: what the run kept built (:data:`MODE_CACHE_BYTES`): ``modes``, ``forms`` (reduced
    #: forms, large systems), ``moduli`` -- each ``(built, dropped for room, bytes kept,
    #: rebuilt after a drop)`` since the run began (all periods of :func:`periodic_events`)
    cache: dict | None = None


@dataclass(frozen=True)
class _Mode:
    Am: np.ndarray | None  # None once a large system's reduced form holds what it needs
    Bm: np.ndarray
    # Fz of the element forces f = Fz z + Fnu nu, or what makes it when asked (a gathered
    # mode of a large network: (q, n + q), a few rows of it not zero, is not kept)
    forces: np.ndarray | Callable[[], np.ndarray]
    Fnu: np.ndarray
    # Gz of the guards g = Gz z + Gnu nu >= 0, one row per (element, target phase), or
    # what gathers it when asked (a gathered mode of a large network: its rows are rows
    # of the library's, a few entries each, not kept dense mode by mode)
    guard_rows: np.ndarray | Callable[[], np.ndarray]
    Gnu: np.ndarray
    targets: tuple[tuple[int, int], ...]
    #: the mode's guard rows as rows of its library's (a gathered mode), or None
    rows: np.ndarray | None = None

    @property
    def Fz(self) -> np.ndarray:
        """The element forces' rows on the state, ``f = Fz z + Fnu nu``."""
        f = self.forces
        return f if isinstance(f, np.ndarray) else f()

    @property
    def Gz(self) -> np.ndarray:
        """The guards' rows on the state, ``g = Gz z + Gnu nu``."""
        g = self.guard_rows
        return g if isinstance(g, np.ndarray) else g()

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.Am, self.Bm, self.forces, self.Fnu,
                                      self.guard_rows, self.Gnu, self.rows)
                   if isinstance(a, np.ndarray))


class _Gathered:
    """A mode's guard rows ``Gz`` made when first read (:attr:`array`; indexing and
    products read it): a gathered mode's dense rows are a gather of its library's, which
    most pieces do not need (their products go through the padded rows, and the modal
    rows are kept by the reduced form)."""

    __slots__ = ("_array", "_mode")

    def __init__(self, mode: _Mode) -> None:
        self._mode, self._array = mode, None

    @property
    def array(self) -> np.ndarray:
        if self._array is None:
            self._array = self._mode.Gz
        return self._array

    @property
    def shape(self) -> tuple[int, int]:
        return (self._mode.Gnu.shape[0], self._mode.Bm.shape[0])

    def __getitem__(self, key) -> np.ndarray:
        return self.array[key]

    def __matmul__(self, other: np.ndarray) -> np.ndarray:
        return self.array @ other

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        return self.array if dtype is None else self.array.astype(dtype)


class _Modes:
    """The linear mode of every tuple of phases met, built on first use."""

    def __init__(self, system: EventSystem) -> None:
        self.s = system
        n, q = system.A.shape[0], len(system.elements)
        m = system.Bu.shape[1]
        self.n, self.q, self.m = n, q, m
        self.p = 2 * m + 1  # nu = [u, du/dt, 1]
        self.Z0, self.N0 = self._base(system.A, system.Bu)
        self.switch_of = [j for j, el in enumerate(system.elements) if el.kind == "switch"]
        self.bases: dict[tuple[bool, ...], tuple] = {}  # 2^switches at most
        self.Bzf = np.vstack([system.Bf, np.zeros((q, q))])
        self.Wz = np.hstack([system.Cw, np.zeros((q, q))])  # w = Wz z + Wnu nu
        self.Wnu = np.hstack([system.Dw, np.zeros((q, m + 1))])
        self.cache = _Kept(MODE_CACHE_BYTES)
        self.forms: dict | None = None  # a large run's reduced forms (then no Am is kept)
        # frictions each on one mass of their own: modes gathered from per-element rows
        self.one = one_mass_frictions(system.elements, system.Bf, system.Cw)
        #: the normal force's rows of each friction that has one from the network
        self.normal = {j: (np.array(el.normal[0], dtype=float), np.array(el.normal[1],
                                                                        dtype=float))
                       for j, el in enumerate(system.elements)
                       if el.kind == "friction" and el.normal is not None}
        self.libraries: dict[tuple[bool, ...], ModeLibrary] = {}  # 2^switches at most
        #: the grid's longest step, when each mode's oscillation must be resolved by it (a
        #: small system: its guards are checked at the steps' ends only), else None
        self.step_limit: float | None = None

    def _check_resolved(self, phases: tuple[int, ...], Am: np.ndarray) -> None:
        """Refuse a grid whose step is longer than half a period of the mode's fastest
        oscillation: a guard's half-period lobe (a velocity through 0: a stick) could then
        open and close inside one step, unseen."""
        lam = np.linalg.eigvals(Am) if Am.size and np.all(np.isfinite(Am)) else np.zeros(0)
        omega = float(np.max(np.abs(lam.imag), initial=0.0))
        if omega * self.step_limit <= math.pi:
            return
        phase = ", ".join(f"{el.name} {PHASE_NAMES[(el.kind, ph)]}" for el, ph in
                          zip(self.s.elements, phases, strict=True) if el.kind != "switch")
        raise AnalysisError(
            f"the grid step {self.step_limit:.3g} s (--dt) is longer than half a period "
            f"({math.pi / omega:.3g} s) of the fastest oscillation ({omega:.4g} rad/s) with "
            f"{phase}: a stick, slip or contact inside one step could be missed; give --dt "
            f"{math.pi / omega:.2g} or less")

    def _base(self, A: np.ndarray, Bu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, q, m, s = self.n, self.q, self.m, self.s
        return (np.block([[A, np.zeros((n, q))], [s.Cw, np.zeros((q, q))]]),
                np.hstack([np.vstack([Bu, s.Dw]), np.zeros((n + q, m + 1))]))

    def switched(self, phases: tuple[int, ...]):
        """The linear part ``(Z0, N0, S, T)`` under the switch states of ``phases``."""
        on = tuple(bool(phases[j]) for j in self.switch_of)
        if on not in self.bases:
            A, Bu, S, T = self.s.switches.modes[on]
            self.bases[on] = (*self._base(A, Bu), S, T)
        return self.bases[on]

    def __call__(self, phases: tuple[int, ...]) -> _Mode:
        mode = self.cache.get(phases)
        if mode is None:
            form = _ABSENT if self.forms is None else self.forms.get(phases, _ABSENT)
            # a large run's mode needs no Am once its reduced form is (or will be) made:
            # only a mode whose form is None (no trusted eigen form) is propagated by it
            mode = self._build(phases, am=self.forms is None or form is None)
            if self.step_limit is not None and mode.Am is not None:
                self._check_resolved(phases, mode.Am)
            if mode.Am is not None and form is not _ABSENT and form is not None:
                mode = replace(mode, Am=None)  # its reduced form propagates it
            self.cache.put(phases, mode, mode.nbytes)  # bounded: rebuilt on demand past it
        return mode

    def _forces(self, phases: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Forces of the non-stuck elements (stuck rows zero): ``f = Fz z + Fnu nu``."""
        nz, q = self.n + self.q, self.q
        Fz, Fnu = np.zeros((q, nz)), np.zeros((q, self.p))
        for j, (el, ph) in enumerate(zip(self.s.elements, phases, strict=True)):
            if el.kind == "friction" and ph == OPEN:
                continue  # no normal force, no friction
            if el.kind == "friction" and ph != STICK:
                Fz[j], Fnu[j] = -el.c * self.Wz[j], -el.c * self.Wnu[j]
                if j in self.normal:  # -+ mu N: the state's own
                    Nz, Nnu = self.normal[j]
                    Fz[j] -= ph * el.mu * Nz
                    Fnu[j] -= ph * el.mu * Nnu
                else:
                    Fnu[j, -1] -= ph * el.fk
            elif el.kind == "stop" and ph in (-1, 1):
                Fz[j], Fnu[j] = -el.d * self.Wz[j], -el.d * self.Wnu[j]
                Fz[j, self.n + j] -= el.k
                Fnu[j, -1] += ph * el.k * el.gap
        return Fz, Fnu

    def library(self, phases: tuple[int, ...]) -> ModeLibrary | None:
        """The per-element rows of the linear part under ``phases``' switch states
        (:mod:`ve_circuits.timedomain.modelibrary`), or None: not that structure."""
        if self.one is None:
            return None
        on = tuple(bool(phases[j]) for j in self.switch_of)
        lib = self.libraries.get(on)
        if lib is None:
            Z0, N0, S, T = self.switched(phases) if self.switch_of else (self.Z0, self.N0,
                                                                          None, None)
            lib = self.libraries[on] = ModeLibrary(
                self.one, Z0, N0, self.Wz, self.Wnu, self.s.Dw, S, T,
                [el.sides for el in self.s.elements], self.n, self.m, key=on)
        return lib

    def _build(self, phases: tuple[int, ...], *, general: bool = False,
               am: bool = True) -> _Mode:
        """The mode of ``phases``: gathered from its library when the network has that
        structure (the same numbers), else solved (``general``: always solved).  Not
        ``am``: without ``Am`` when the library's pattern gives the reduced form."""
        lib = None if general else self.library(phases)
        if lib is not None:
            # a large run without power terms reads Fz once a stroke (the grid's forces):
            # made when asked, not kept
            lazy = self.forms is not None and not self.s.power_pairs
            return _Mode(*lib.parts(phases, am=am or lib.pattern is None, lazy=lazy),
                         rows=lib.guard_rows(phases) if lazy else None)
        Fz, Fnu = self._forces(phases)
        Z0, N0, S, T = self.switched(phases) if self.switch_of else (self.Z0, self.N0, None,
                                                                      None)
        # products on the nonzero rows and columns only: Bzf and Wz have a few entries a
        # column / row (a dense product through threaded BLAS on the shared machine cost
        # ~60 ms at 150 states; scipy.sparse slicing ~1 ms a call)
        Bz = self.Bzf
        live = np.flatnonzero(np.any(Fz != 0, axis=1))  # no viscous part: Fz is zero
        Az = Z0.copy()
        if live.size:
            Az += _product(Bz[:, live], Fz[live])
        Anu = N0 + _product(Bz, Fnu)
        stuck = [j for j, (el, ph) in enumerate(zip(self.s.elements, phases, strict=True))
                 if el.kind == "friction" and ph == STICK]
        if stuck:
            G = Bz[:, stuck]
            P = self.Wz[stuck]
            Q = np.zeros((len(stuck), self.p))
            Q[:, self.m:2 * self.m] = self.s.Dw[stuck]  # d/dt of Dw u is Dw du/dt
            PG = _product(P, G)
            if np.linalg.cond(PG) > 1e12:
                names = ", ".join(self.s.elements[j].name for j in stuck)
                raise AnalysisError(f"friction {names}: stuck, its relative velocity does not "
                                    "respond to its force (no mass on its nodes, or two "
                                    "frictions across the same pair of nodes): the stick "
                                    "constraint is singular; put a mass on a friction's node")
            Lz = -np.linalg.solve(PG, _product(P, Az))
            Lnu = -np.linalg.solve(PG, _product(P, Anu) + Q)
            _add_product(Az, G, Lz)  # the stuck rows only: G has a few rows
            _add_product(Anu, G, Lnu)
            Fz[stuck], Fnu[stuck] = Lz, Lnu
        Gz, Gnu, targets = self._guards(phases, Fz, Fnu, S, T)
        return _Mode(Az, Anu, Fz, Fnu, Gz, Gnu, targets)

    def _guards(self, phases, Fz, Fnu, S=None, T=None):
        """Guard rows ``g = Gz z + Gnu nu >= 0`` of the mode and the (element, target phase)
        of each, in element order: the friction rows filled at once (a rod string has a
        friction at every node), the switches' and stops' one by one."""
        nz, p = self.n + self.q, self.p
        targets: list[tuple[int, int]] = []
        stick_lo, stick_hi, stick_j, slip_r, slip_j, other = [], [], [], [], [], []
        for j, (el, ph) in enumerate(zip(self.s.elements, phases, strict=True)):
            if el.kind == "friction" and j not in self.normal:
                if ph == STICK:  # f > Fs: slips backwards; f < -Fs: forwards
                    stick_lo.append(len(targets))
                    stick_hi.append(len(targets) + 1)
                    stick_j.append(j)
                    targets += [(j, -1), (j, 1)]
                else:
                    slip_r.append(len(targets))
                    slip_j.append(j)
                    targets.append((j, STICK))
                continue
            for gz, gnu, target in self._other_guards(j, el, ph, S, T, Fz, Fnu):
                other.append((len(targets), gz, gnu))
                targets.append((j, target))
        Gz, Gnu = np.zeros((len(targets), nz)), np.zeros((len(targets), p))
        if stick_j:
            fs = np.array([self.s.elements[j].fs for j in stick_j])
            Gz[stick_lo], Gz[stick_hi] = -Fz[stick_j], Fz[stick_j]
            Gnu[stick_lo], Gnu[stick_hi] = -Fnu[stick_j], Fnu[stick_j]
            Gnu[stick_lo, -1] += fs
            Gnu[stick_hi, -1] += fs
        if slip_j:
            sign = np.array([phases[j] for j in slip_j], dtype=float)[:, None]
            Gz[slip_r], Gnu[slip_r] = sign * self.Wz[slip_j], sign * self.Wnu[slip_j]
        for r, gz, gnu in other:
            Gz[r], Gnu[r] = gz, gnu
        return Gz, Gnu, tuple(targets)

    def _other_guards(self, j: int, el: Nonlinear, ph: int, S, T, Fz=None, Fnu=None):
        """The guard rows ``(gz, gnu, target)`` of a switch, a stop or a friction whose
        normal force is the network's (``Fz``, ``Fnu``: the mode's forces)."""
        if el.kind == "friction":
            return self._normal_guards(j, el, ph, Fz, Fnu)
        one = np.zeros(self.p)
        one[-1] = 1.0
        if el.kind == "switch":  # on while s = S x + T u > 0
            sign = 1.0 if ph else -1.0
            gz = np.zeros(self.n + self.q)
            gz[:self.n] = sign * S[el.sides]
            gnu = np.zeros(self.p)
            gnu[:self.m] = sign * T[el.sides]
            return [(gz, gnu, 0 if ph else 1)]
        w_z, w_nu = self.Wz[j], self.Wnu[j]
        e_z = np.zeros(self.n + self.q)
        e_z[self.n + j] = 1.0
        # the stop: free, contact (-1 closing, +1 opening side), released (-2, +2)
        cand_z = {s: -el.d * w_z - el.k * e_z for s in (-1, 1)}
        cand_nu = {s: -el.d * w_nu + s * el.k * el.gap * one for s in (-1, 1)}
        if ph == FREE:
            rows = [(e_z, el.gap * one, -1)]  # e >= -gap
            if el.sides == 2:
                rows.append((-e_z, el.gap * one, 1))  # e <= gap
            return rows
        if ph in (-1, 1):  # pushes only: -ph * f >= 0
            return [(-ph * cand_z[ph], -ph * cand_nu[ph], 2 * ph)]
        s = ph // 2
        # still penetrated: s * e > gap (back past the gap: free); the law pushes again
        return [(s * e_z, -el.gap * one, FREE), (s * cand_z[s], s * cand_nu[s], s)]


    def _normal_guards(self, j: int, el: Nonlinear, ph: int, Fz, Fnu):
        """A friction pressed by the network's force ``N``: stuck while ``|f| <= mu N``;
        slipping while ``w`` keeps its sign and ``N >= 0``; open while ``N <= 0``."""
        Nz, Nnu = self.normal[j]
        if ph == OPEN:
            return [(-Nz, -Nnu, _CLOSE)]
        if ph == STICK:  # f > mu N: slips backwards; f < -mu N: forwards
            return [(el.mu * Nz - Fz[j], el.mu * Nnu - Fnu[j], -1),
                    (el.mu * Nz + Fz[j], el.mu * Nnu + Fnu[j], 1)]
        return [(ph * self.Wz[j], ph * self.Wnu[j], STICK), (Nz, Nnu, OPEN)]


def _add_product(out: np.ndarray, X: np.ndarray, Y: np.ndarray) -> None:
    """``out += X @ Y`` in place, through ``X``'s nonzero rows and columns only (``X`` has a
    few entries a row or column: a friction's force acts on its nodes, its velocity reads
    them), with no full-size temporary."""
    nonzero = X != 0
    rows = np.flatnonzero(np.any(nonzero, axis=1))
    cols = np.flatnonzero(np.any(nonzero, axis=0))
    if rows.size and cols.size:
        out[rows] += X[np.ix_(rows, cols)] @ Y[cols]


def _product(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``X @ Y`` through ``X``'s nonzero rows and columns only (:func:`_add_product`)."""
    out = np.zeros((X.shape[0], Y.shape[1]))
    _add_product(out, X, Y)
    return out


# Systems of more states than this propagate every mode in its held/ramp/modal-core form
# (timedomain/reducedmodes.py); smaller ones by the block exponential and the eigen form.
_REDUCED_STATES = 16
# Small systems' eigen forms and exponentials: at most this many kept (few phase tuples).
_CACHE_LIMIT = 256
_EVICTIONS = itertools.count(1)
#: What is kept built for the phase tuples met, at most, in bytes: each of the caches of
#: modes, of their reduced forms (large systems) and of their guard rows' moduli (a
#: network with many frictions meets hundreds of phase tuples a stroke).  Past it entries
#: are dropped (:class:`_Kept`) and rebuilt on demand (the same numbers, more time):
#: :attr:`EventResponse.cache` says how many were.
MODE_CACHE_BYTES = 320 * 2**20
#: The energy's exact integrals (:meth:`_Run.work`): a flow ``[z; nu; dnu]`` of at most this
#: many states is integrated exactly (its products cost ``(2 N)^3`` a halving); a larger
#: one by Gauss-Legendre panels.
EXACT_WORK_STATES = 48
#: Their power forms and grid-step integrals, kept at most (bytes).
WORK_CACHE_BYTES = 64 * 2**20
#: The guard moduli cache, of the same phase tuples, at most (bytes).
MODULI_CACHE_BYTES = 160 * 2**20
#: The modes' modal input matrices (large systems: ``W`` of a core times its input and,
#: when they are few, its held and ramp columns: ReducedForm.modal_inputs), at most (bytes).
INPUTS_CACHE_BYTES = 96 * 2**20


_ABSENT = object()


#: How many dropped keys' hashes a :class:`_Kept` remembers to count rebuilds (past it
#: they are forgotten: a rebuild of one of them counts as a new entry).
_GONE_KEPT = 1 << 16


class _Kept(dict):
    """A cache bounded in bytes: :meth:`put` gives each entry's size; past ``limit`` entries
    are dropped until the new one fits -- the least recently used one when it has not been
    asked for during the last ``len(self)`` look-ups (a periodic run's phase tuples of
    strokes gone by), otherwise a scattered one, picked by a multiplicative hash of a
    running count (when a stroke meets more than fit, dropping the oldest would keep none
    of them for the next stroke; a scattered one keeps most).
    ``built`` counts the entries put, ``dropped`` those dropped for room, ``rebuilt`` the
    puts of a key dropped for room before (what the bound cost: an entry dropped and
    never asked for again cost nothing; the keys of at most :data:`_GONE_KEPT` drops
    are remembered for it at a time)."""

    def __init__(self, limit: int) -> None:
        super().__init__()
        self.limit, self.used, self.built, self.dropped = limit, 0, 0, 0
        self.rebuilt = 0
        self.gone: set = set()  # hashes of the keys dropped for room (a count's, not kept)
        self.sizes: dict = {}
        self.last: dict = {}  # key -> the look-up count when it was last asked for
        self.tick = 0

    def get(self, key, default=None):
        got = super().get(key, _ABSENT)
        if got is _ABSENT:
            return default
        self.tick += 1
        self.last[key] = self.tick  # (one hash of the key: a look-up is on every piece)
        return got

    def _touch(self, key) -> None:
        """``key`` used now: its tick."""
        self.last[key] = self.tick

    def _victim(self):
        last = self.last
        # the least recently used: the smallest tick of a key kept (a search, made only
        # when the bound is reached; keys dropped outside _room are not in self)
        oldest = min((k for k in last if k in self), key=last.__getitem__, default=_ABSENT)
        if oldest is _ABSENT:
            return next(iter(self))
        if self.tick - last[oldest] > len(self):
            return oldest
        at = (next(_EVICTIONS) * 2654435761) % len(self)
        return next(itertools.islice(self, at, None))

    def _room(self, nbytes: int, keep=_ABSENT) -> list:
        """Drop entries (not ``keep``) until ``nbytes`` more fit; the keys dropped."""
        gone = []
        while len(self) > (keep in self) and self.used + nbytes > self.limit:
            old = self._victim()
            if old == keep:
                old = next(k for k in self if k != keep)
            del self[old]
            self.used -= self.sizes.pop(old)
            self.last.pop(old, None)
            gone.append(old)
        self.dropped += len(gone)
        if len(self.gone) > _GONE_KEPT:  # bounded: the count is of the drops since
            self.gone.clear()
        self.gone.update(map(hash, gone))
        return gone

    def put(self, key, value, nbytes: int) -> list:
        """Keep ``value`` (``nbytes``) under ``key``; returns the keys dropped for it (an
        entry larger than the bound alone is kept alone)."""
        if key in self:
            self.used -= self.sizes.pop(key)
            del self[key]
        gone = self._room(nbytes)
        self.built += 1
        if self.gone and hash(key) in self.gone:
            self.gone.discard(hash(key))
            self.rebuilt += 1
        self.tick += 1
        self[key] = value
        self.sizes[key] = nbytes
        self.used += nbytes
        self._touch(key)
        return gone

    def charge(self, key, nbytes: int) -> list:
        """The entry under ``key`` is now ``nbytes`` (its own memo filled, or a part let
        go): others are dropped while the bound is passed; returns their keys."""
        if key not in self.sizes:
            return []
        self.used -= self.sizes[key]
        gone = self._room(nbytes, keep=key)
        self.used += nbytes
        self.sizes[key] = nbytes
        return gone


# Partial steps use the eigen form of a mode when cond(V) of its balanced form is below
# this (error ~ cond * eps); otherwise the matrix exponential.
_EIGEN_LIMIT = 1e3
_GAUSS = np.polynomial.legendre.leggauss(6)
# At most this many Gauss-Legendre panels a piece for the work of viscous parts and power
# terms (a piece of ~130 of its fastest mode's radians at most is integrated to ~1e-12).
_WORK_PANELS = 64
# A library's guard rows of at most this many entries each have padded moduli (_padded).
_PADDED_ENTRIES = 16
# Large systems: where the bounds of a guard over a step cannot rule out a dip below zero,
# it is sampled down to this many parts of the step (a graze shallower than the bound
# between samples this close is not an event).
_DIP_SAMPLES = 64


def _padded_rows(lib: ModeLibrary) -> tuple | None:
    """:meth:`_Run._padded` of a library, made: ``(idx, val, aval, aGnu, mz, mnu)``, or
    None past :data:`_PADDED_ENTRIES` entries a row."""
    G = lib.guard_z
    nonzero = G != 0
    width = max(int(nonzero.sum(axis=1).max(initial=0)), 1)
    if width > _PADDED_ENTRIES:
        return None
    # each row's columns with an entry first, in column order (padding after)
    idx = np.argsort(~nonzero, axis=1, kind="stable")[:, :width]
    val = np.ascontiguousarray(np.take_along_axis(G, idx, axis=1).T)
    _, _, aGnu, mz, mnu = lib.moduli
    return np.ascontiguousarray(idx.T), val, np.abs(val), aGnu, mz, mnu


class _Run:
    """One simulation: propagation inside a mode, event location and the phase logic."""

    def __init__(self, system: EventSystem, *, time_tol: float, max_events: int,
                 zeno_count: int, zeno_span: float) -> None:
        self.modes = _Modes(system)
        self.elements = system.elements
        self.time_tol, self.max_events = time_tol, max_events
        self.zeno_count, self.zeno_span = zeno_count, zeno_span
        self.events: list[tuple[float, int, int, int]] = []
        self.full: dict[tuple[tuple[int, ...], float], np.ndarray] = {}
        self.eigen: dict[tuple[bool, ...], tuple | None] = {}
        self.modal_b: dict[tuple[int, ...], tuple | None] = {}
        self.u: np.ndarray | None = None  # the input samples (set by simulate_events)
        # large systems: stick modes split into held, ramp and modal core states
        self.large = system.A.shape[0] + len(system.elements) > _REDUCED_STATES
        self.reduced = _Kept(MODE_CACHE_BYTES)
        if self.large:
            self.modes.forms = self.reduced
        self.phis: dict[tuple[int, ...], dict] = {}
        self.blocks: dict = {}
        self.abs_guards = _Kept(MODULI_CACHE_BYTES)
        self.padded: dict[int, tuple] = {}  # by library (2^switches at most): _padded
        # the per-piece work's own: each mode's modal input matrices (met twice or more)
        self.inputs = _Kept(INPUTS_CACHE_BYTES)
        self.inputs_seen: set = set()
        self.settled: tuple | None = None  # (phases, z, nu, guards, tolerance) of settle
        self.work_of: dict = {}  # by phases: what _exact_work needs of them (bounded)
        self.power_rows = _Kept(WORK_CACHE_BYTES)  # by phases: the power's linear forms
        self.power_forms = _Kept(WORK_CACHE_BYTES)  # by phases: the power's forms
        self.work_integrals = _Kept(WORK_CACHE_BYTES)  # by (phases, tau): a grid step's
        self.exact_work = system.A.shape[0] + len(system.elements) + 2 * (
            2 * system.Bu.shape[1] + 1) <= EXACT_WORK_STATES
        self.last_rows: tuple | None = None  # _guard_rows of the last phases asked
        self.flagged = False  # the last piece's bounds left a guard to search
        self.at_start: tuple | None = None  # the last step's state after an event at its start
        kinds = [el.kind for el in system.elements]
        self.is_friction = np.array([k == "friction" for k in kinds], dtype=bool)
        self.is_stop = np.array([k == "stop" for k in kinds], dtype=bool)
        self.fk = np.array([el.fk for el in system.elements], dtype=float)
        self.stiff = np.array([el.k for el in system.elements], dtype=float)
        self.gap = np.array([el.gap for el in system.elements], dtype=float)
        # (a normal force from the network makes a friction's work a product of the state
        # and its velocity, as a viscous part's: the power's exact integral takes it)
        self.viscous = bool(system.power_pairs) or any(
            el.c > 0 or el.normal is not None if el.kind == "friction" else el.d > 0
            for el in system.elements)

    def _block(self, mode: _Mode, tau: float) -> np.ndarray:
        nz, p = mode.Am.shape[0], mode.Bm.shape[1]
        M = np.zeros((nz + 2 * p, nz + 2 * p))
        M[:nz, :nz], M[:nz, nz:nz + p] = mode.Am, mode.Bm
        M[nz:nz + p, nz + p:] = np.eye(p)
        return expm_small(M * tau)[:nz]

    def structure(self, phases: tuple[int, ...]) -> tuple[bool, ...]:
        """What a mode's matrix ``Am`` depends on: which frictions stick and which stops
        push (slip+ and slip-, a stop's two sides, free and released share ``Am``; a
        friction pressed by the network's force has its slip sign in ``Am``)."""
        return tuple((ph if el.normal is not None else ph == STICK) if el.kind == "friction"
                     else ph in (-1, 1) if el.kind == "stop" else bool(ph)
                     for el, ph in zip(self.elements, phases, strict=True))

    def _eigen_of(self, phases):
        """The balanced eigen form ``(lam, V, W)`` of the mode's ``Am``, cached by its
        :meth:`structure`, or None when ``cond(V) > _EIGEN_LIMIT`` (or defective)."""
        key = self.structure(phases)
        if key not in self.eigen:
            import scipy.linalg as sla

            if len(self.eigen) >= _CACHE_LIMIT:
                self.eigen.clear()
            mode = self.modes(phases)
            Ab, (scale, _) = sla.matrix_balance(mode.Am, permute=False, separate=True)
            form = eigen_form(Ab)
            if form is None or form[3] > _EIGEN_LIMIT or not np.all(np.isfinite(form[0])):
                self.eigen[key] = None
            else:
                lam, Vb, Wb, _ = form
                self.eigen[key] = (lam, scale[:, None] * Vb, Wb / scale[None, :])
        return self.eigen[key]

    def _modal(self, phases):
        """The mode's balanced eigen form ``(lam, V, W, W Bm)`` when it is well conditioned
        (``cond(V) <= _EIGEN_LIMIT``: error a few hundred ulps), else None."""
        if phases not in self.modal_b:
            if len(self.modal_b) >= _CACHE_LIMIT:
                self.modal_b.clear()
            form = self._eigen_of(phases)
            self.modal_b[phases] = None if form is None else (
                *form, form[2] @ self.modes(phases).Bm)
        return self.modal_b[phases]

    def _reduced(self, phases):
        """The held/ramp/core form of a large mode (:mod:`ve_circuits.timedomain.reducedmodes`),
        or None (a small system, or a core block without a trusted eigen form)."""
        red = self.reduced.get(phases, _ABSENT)
        if red is _ABSENT:
            from ve_circuits.timedomain.reducedmodes import reduced_form

            mode = self.modes(phases)
            lib = self.modes.library(phases)
            if lib is not None and lib.pattern is not None:  # the split from the rows
                red = lib.reduced(phases, mode.Bm, self.blocks)
                if red is None and mode.Am is None:  # the block exponential needs Am
                    mode = self.modes._build(phases)
                    if phases in self.modes.cache:
                        self.modes.cache[phases] = mode
                        self.modes.cache.charge(phases, mode.nbytes)
            else:
                if mode.Am is None:  # its form was dropped for room, the mode kept: Am again
                    mode = self.modes._build(phases)
                red = reduced_form(mode.Am, mode.Bm, self.modes.m, cache=self.blocks)
            if red is not None and phases in self.modes.cache and mode.Am is not None:
                self.modes.cache[phases] = replace(mode, Am=None)  # propagation needs no Am
                self.modes.cache.charge(phases, mode.nbytes - mode.Am.nbytes)
            for gone in self.reduced.put(phases, red, 0 if red is None else red.nbytes):
                self.phis.pop(gone, None)
            self.phis[phases] = {}
        return red

    def propagate(self, phases, z, nu0, dnu, tau, *, cache: bool = False,
                  start: tuple | None = None) -> np.ndarray:
        """``z(tau)`` from ``z`` in the mode of ``phases`` with ``nu(t) = nu0 + t dnu``
        (``start``: the reduced form's start of the piece, when the caller has it)."""
        if tau <= 0:
            return z
        if self.large:
            red = self._reduced(phases)
            if red is not None:
                return red.propagate(z, nu0, dnu, tau, self.phis[phases] if cache else None,
                                     start)
        if not cache:
            modal = self._modal(phases)
            if modal is not None:  # exact in modal coordinates: phi1, phi2 of lam tau
                lam, V, W, WB = modal
                p1, p2 = phi12(lam * tau)
                xi = np.exp(lam * tau) * (W @ z) + tau * p1 * (WB @ nu0) \
                    + tau * tau * p2 * (WB @ dnu)
                return (V @ xi).real
        mode = self.modes(phases)
        key = (phases, tau)
        E = self.full.get(key) if cache else None
        if E is None:
            E = self._block(mode, tau)
            if cache:
                if len(self.full) >= 8 * _CACHE_LIMIT:  # 7 exponentials per mode and step
                    self.full.clear()
                self.full[key] = E
        nz, p = mode.Am.shape[0], mode.Bm.shape[1]
        return E[:, :nz] @ z + E[:, nz:nz + p] @ nu0 + E[:, nz + p:] @ dnu

    def _guard_rows(self, phases) -> tuple:
        """The mode's guard rows (:class:`_Gathered`: a gathered mode's dense rows made
        when first read), their rows on the inputs and their moduli (:meth:`_moduli`);
        the last phases' kept: a piece asks for them several times."""
        got = self.last_rows
        if got is None or got[0] is not phases:
            mode = self.modes(phases)
            got = self.last_rows = (phases, _Gathered(mode), mode.Gnu, self._moduli(phases))
        return got

    def guards(self, phases, z, nu) -> np.ndarray:
        """The mode's guards at ``z``, ``nu`` (vectors, or matrices of columns): a gathered
        mode's from its padded rows (:meth:`_moduli`), else ``Gz z + Gnu nu``."""
        _, Gz, Gnu, moduli = self._guard_rows(phases)
        if moduli[6] is not None:  # (bit for bit the same for a state and for columns)
            return padded_dot(moduli[0], moduli[6], z) + columns_dot(Gnu, nu)
        return Gz @ z + Gnu @ nu

    def _moduli(self, phases) -> tuple:
        """The moduli of the mode's guard rows on the columns they read, each row's
        largest, and the rows they are of those moduli (kept: every step asks; built once
        per mode).  A gathered mode's are its rows of its library's padded rows
        (:meth:`_padded`: ``cols`` then the ``(K, rows)`` columns, ``aGz`` their moduli, and
        last the rows' values), or of its library's every row (None: the mode's own)."""
        got = self.abs_guards.get(phases)
        if got is None:
            mode = self.modes(phases)
            lib = self.modes.library(phases) if mode.rows is not None else None
            padded = None if lib is None else self._padded(lib)
            if padded is not None:  # the library's padded rows: the mode's of them
                idx, val, aval, aGnu, mz, mnu = padded
                rows = mode.rows
                got = (idx[:, rows], aval[:, rows], aGnu[rows], mz[rows], mnu[rows], None,
                       val[:, rows])
                nbytes = sum(a.nbytes for a in got if a is not None)
            elif lib is not None:
                cols, aGz, aGnu, mz, mnu = lib.moduli
                got = (cols, aGz, aGnu, mz[mode.rows], mnu[mode.rows], mode.rows, None)
                nbytes = sum(a.nbytes for a in got[3:6])
            else:
                got = (*guard_moduli(mode.Gz, mode.Gnu), None, None)
                nbytes = sum(a.nbytes for a in got[:5])
            self.abs_guards.put(phases, got, nbytes)
        return got

    def _padded(self, lib: ModeLibrary) -> tuple | None:
        """The library's guard rows on the state as padded rows (each row's few entries,
        ``(K, rows)``: their columns ``idx``, values ``val`` and moduli ``aval``, a padding
        entry a zero), their moduli on the inputs and each row's largest of both (kept by
        library: a mode's are its rows of them); None when a row has more than
        :data:`_PADDED_ENTRIES` entries (then the dense moduli)."""
        got = self.padded.get(id(lib))
        if got is None or got[0] is not lib:
            got = self.padded[id(lib)] = (lib, _padded_rows(lib))
        return got[1]

    def tolerance(self, phases, z, nu) -> np.ndarray:
        """How near zero a guard counts as zero: rounding of its terms' sizes (of each
        column, when ``z`` and ``nu`` are matrices)."""
        cols, aGz, aGnu, mz, mnu, rows, _ = self._guard_rows(phases)[3]
        az, anu = np.abs(z), np.abs(nu)
        if cols.ndim == 2:  # a gathered mode: its padded rows (a few entries each)
            terms = aGz * az[cols] if az.ndim == 1 else aGz[:, :, None] * az[cols]
            size = np.add.reduce(terms, axis=0) + columns_dot(aGnu, anu)
        else:
            size = aGz @ az[cols] + aGnu @ anu
            if rows is not None:  # (a gathered mode: its rows of the library's)
                size = size[rows]
        # a guard that is zero by cancellation (a velocity just projected to 0) has tiny
        # terms of its own: rounding at the scale of the whole state counts as zero too
        # (``z``, ``nu`` may be matrices of columns: quiet steps many at once)
        top_z = np.maximum.reduce(az, axis=0, initial=0.0)
        top_nu = np.maximum.reduce(anu, axis=0, initial=0.0)
        if az.ndim == 1:  # (a state: the outer products are products by numbers)
            whole = mz * float(top_z) + mnu * float(top_nu)
        else:
            whole = np.multiply.outer(mz, top_z) + np.multiply.outer(mnu, top_nu)
        size *= 1e-10
        whole *= 1e-13
        size += whole
        size += 1e-300
        return size

    def first_crossing(self, phases, z, nu0, dnu, h, g_end) -> tuple[float, int] | None:
        """The earliest guard root in ``[0, h]`` (time, guard row), or None."""
        mode = self.modes(phases)
        g0 = self.guards(phases, z, nu0)
        tol0 = self.tolerance(phases, z, nu0)
        best: tuple[float, int] | None = None
        red = self._reduced(phases) if self.large else None
        for r in np.flatnonzero(g_end < 0):
            def g(tau: float, r: int = int(r)) -> float:
                zt = self.propagate(phases, z, nu0, dnu, tau)
                return float(mode.Gz[r] @ zt + mode.Gnu[r] @ (nu0 + tau * dnu))

            if red is not None:  # the guard itself along the piece: exponentials + a polynomial
                g = red.guard(z, nu0, dnu, mode.Gz[r], mode.Gnu[r], h)

            lo, f = 0.0, g
            if g0[r] <= tol0[r]:  # at zero (just entered): look for where it is positive
                band = float(tol0[r])
                got = None if g0[r] < -tol0[r] else entered(g, 0.0, h, band)
                if got is None:
                    return 0.0, int(r)  # violated at once: a transition at this instant
                lo = got[0]
                if got[1] <= 0:  # within its band at every probe: where it leaves it
                    if not g(h) < -band:
                        continue

                    def f(tau: float, g=g, band: float = band) -> float:
                        return g(tau) + band
            from scipy.optimize import brentq  # lazily: every simulate reaches this module

            root = brentq(f, lo, h, xtol=self.time_tol, rtol=4 * np.finfo(float).eps)
            if best is None or root < best[0]:
                best = (root, int(r))
        return best

    def first_dip(self, red, phases, z, nu0, dnu, h, start=None, *,
                  columns=None) -> tuple[float, int] | None:
        """The earliest instant in ``[0, h]`` where any guard goes below zero (time, guard
        row), or None: each guard along the piece in closed form
        (:meth:`~ve_circuits.timedomain.reducedmodes.ReducedForm.guard_piece`), the guards
        at the end its value there and their rounding band the start's (a piece that ends
        at an event never needs the state at the step's end: only one that reaches it
        propagates there); the guards whose derivative bounds
        cannot rule a dip out over the whole piece searched down to ``h / _DIP_SAMPLES``
        (a guard just at zero from where it is positive, :func:`~ve_circuits.timedomain.
        guardsearch.entered`), the instant by
        Newton's method on the closed form, bracketed
        (:func:`~ve_circuits.timedomain.guardsearch.first_root`: the bracket the row by
        row bisection, :func:`~ve_circuits.timedomain.guardsearch.earliest_dip`, finds).
        ``columns``: the guards' held and ramp columns, when kept (:meth:`_start`)."""
        from ve_circuits.timedomain.guardsearch import dip_flags, first_root

        _, Gz, Gnu, moduli = self._guard_rows(phases)
        kept = len(red.memo)
        piece = red.guard_piece(z, nu0, dnu, Gz, Gnu, h, memo=True, start=start,
                                columns=columns,
                                padded=None if moduli[6] is None else (moduli[0], moduli[6]))
        if len(red.memo) != kept:  # its modal guard rows kept: counted against the bound
            for gone in self.reduced.charge(phases, red.nbytes):
                self.phis.pop(gone, None)
        got = self.settled  # a piece after an event starts where settle looked last
        if got is not None and got[1] is z and got[2] is nu0 and got[0] == phases:
            g0, tol0 = got[3], got[4]
        else:
            g0, tol0 = self.guards(phases, z, nu0), self.tolerance(phases, z, nu0)
        g_end = piece(h)
        rows = dip_flags(g0, g_end, piece.slope, piece.curve, h, tol0, tol0).nonzero()[0]
        self.flagged = bool(rows.size)  # (the loop's cue to go step by step a while)
        if not rows.size:
            return None
        a, ga = np.zeros(rows.size), g0[rows]
        for i in (g0[rows] <= tol0[rows]).nonzero()[0]:  # at zero (just entered): where
            r = int(rows[i])  # is it positive?
            got = None if g0[r] < -tol0[r] else entered(
                lambda tau, r=r: piece.value(tau, r), 0.0, h, float(tol0[r]))
            if got is None:
                return 0.0, r  # violated at once: a transition at this instant
            a[i], ga[i] = got
        return first_root(piece, rows, a, ga, g_end[rows], tol0[rows], h, self.time_tol,
                          _DIP_SAMPLES)

    def _name(self, j: int, phase: int) -> str:
        return PHASE_NAMES[(self.elements[j].kind, phase)]

    def _record(self, when: float, j: int, before: int, after: int) -> None:
        """Count the event against the budget (before it is spent), watch for Zeno, keep it
        (as a plain tuple: :meth:`phase_events` names them at the end)."""
        events = self.events
        count = len(events)
        if count >= self.max_events:
            check_events(count + 1, limit=self.max_events,
                         what=f"the stick/slip/contact events (at t = {when:.9g} s)",
                         advice="shorten --t-end (the library call takes a larger "
                         "max_events; the command line keeps this budget)")
        events.append((when, j, before, after))
        n = self.zeno_count
        if count >= n - 1 and when - events[-n][0] < self.zeno_span:
            names = sorted({self.elements[e[1]].name for e in events[-n:]})
            raise ChatteringError(
                f"chattering (Zeno): {n} events of {', '.join(names)} within "
                f"{when - events[-n][0]:.3g} s up to t = {when:.9g} s (the events pile "
                f"up faster than the Zeno span {self.zeno_span:.3g} s); the phases do not "
                "settle: add viscous friction c=, contact damping d=, or a mass")

    @paused_gc  # 10^5 records and no cycles: no collector passes over the heap
    def phase_events(self, first: int = 0) -> tuple[PhaseEvent, ...]:
        names = {}  # each (element, before, after) named once
        out = []
        add, new = out.append, object.__new__
        for when, j, before, after in self.events[first:]:
            key = (j, before, after)
            named = names.get(key)
            if named is None:
                named = names[key] = {"name": self.elements[j].name,
                                      "before": self._name(j, before),
                                      "after": self._name(j, after)}
            # the frozen record's fields set as its __init__ would (without its four
            # object.__setattr__ calls: 10^5 events are read back in half the time)
            event = new(PhaseEvent)
            fields = event.__dict__
            fields["time"] = when
            fields.update(named)
            add(event)
        return tuple(out)

    def settle(self, phases, z, nu, when: float) -> tuple[tuple[int, ...], np.ndarray]:
        """Apply violated guards at one instant until none is violated (bounded)."""
        seen = {phases}
        limit = 4 * len(phases) + 4
        for _ in range(limit):
            g = self.guards(phases, z, nu)
            tol = self.tolerance(phases, z, nu)
            bad = (g < -tol).nonzero()[0]
            if bad.size == 0:
                self.settled = (phases, z, nu, g, tol)  # the next piece starts from these
                return phases, z
            r = int(bad[np.argmin(g[bad])])
            phases, z = self.switch(phases, r, z, nu, when)
            if phases in seen and len(seen) > 2 * len(phases) + 2:
                break
            seen.add(phases)
        self.no_consistent_phase(when)

    def no_consistent_phase(self, when: float):
        """Raise: the phases keep switching each other at one instant."""
        raise ChatteringError(
            f"no consistent stick/slip/contact phase at t = {when:.9g} s: the elements "
            f"{', '.join(e.name for e in self.elements)} keep switching each other at one "
            "instant (chattering); check Fk <= Fs, the masses on the friction nodes, and the "
            "stop directions")

    def switch(self, phases, r: int, z, nu, when: float, *, root: bool = False):
        """Take guard row ``r`` of the mode: its element goes to the row's target phase
        (``root``: at the root of that row, as the piece search located it)."""
        j, target = self.modes(phases).targets[r]
        before = phases[j]
        if root and self.elements[j].kind == "stop":
            z = self._stop_projection(phases, r, j, z, nu)
        if target == _CLOSE:  # pressed again: stuck if it does not move, else slipping
            M = self.modes
            w = float(M.Wz[j] @ z + M.Wnu[j] @ nu)
            scale = float(np.abs(M.Wz[j]) @ np.abs(z) + np.abs(M.Wnu[j]) @ np.abs(nu))
            target = STICK if abs(w) <= 1e-12 * scale else int(np.sign(w))
        new = (*phases[:j], target, *phases[j + 1:])
        self._record(when, j, before, target)
        if j in self.modes.normal and OPEN in (before, target):
            z = self._normal_projection(j, z, nu)  # opens or closes where N is 0
        if self.elements[j].kind == "friction" and target == STICK:
            z = self._stick_projection(new, j, z, nu)
        return new, z

    def _stop_projection(self, phases, r: int, j: int, z, nu) -> np.ndarray:
        """Set guard row ``r`` of stop ``j`` exactly to zero at its root, along the stop's
        own stretch: the root's residual (``time_tol`` times the guard's rate) would
        otherwise be left.  A stop's guards meet there in pairs that must agree in sign
        -- a contact releases where its force is zero, and the released phase presses
        again where that same force pushes -- and where the residual outgrows the guards'
        rounding band (a gap of 0 without damping: the force's terms vanish with the
        penetration) the two phases handed the instant back and forth until the Zeno watch
        refused the run.  The stretch moves by the residual alone (``|g| / k``); a guard
        further from zero than 1000 times its rounding band is not a residual (a start
        inside the stop is a penetration) and is left as it is."""
        mode = self.modes(phases)
        row = mode.Gz[r]
        at = self.modes.n + j
        slope = float(row[at])
        g = float(row @ z + mode.Gnu[r] @ nu)
        if slope == 0.0 or not abs(g) <= 1e3 * float(self.tolerance(phases, z, nu)[r]):
            return z
        out = np.array(z, dtype=float)
        out[at] -= g / slope
        return out

    def _normal_projection(self, j: int, z, nu) -> np.ndarray:
        """Set the normal force of friction ``j`` exactly to 0 (along its own row) as the
        contact opens or closes: the root's residual (``time_tol`` times ``N'``) would
        otherwise leave the guard of the new phase violated, and the two phases would
        hand the instant back and forth."""
        Nz, Nnu = self.modes.normal[j]
        norm = float(Nz @ Nz)
        if norm == 0.0:
            return z
        return z - Nz * (float(Nz @ z + Nnu @ nu) / norm)

    def _stick_projection(self, phases, j: int, z, nu) -> np.ndarray:
        """Set ``w_j`` exactly to zero along the element's own force direction."""
        M = self.modes
        b = M.Bzf[:, j]
        wb = float(M.Wz[j] @ b)
        if wb == 0.0:
            return z
        w = float(M.Wz[j] @ z + M.Wnu[j] @ nu)
        return z - b * (w / wb)

    def _exact_work(self, phases, z0, z1) -> np.ndarray:
        """Energy into each element between states ``z0`` and ``z1`` of one piece (no
        viscous parts): ``Fk |e1 - e0|`` a slipping friction, the change of ``k p^2 / 2``
        a stop in contact, nothing otherwise."""
        n, q = self.modes.n, len(phases)
        got = self.work_of.get(phases)
        if got is None:  # each mode's slipping frictions' Fk and its contacts, once
            if len(self.work_of) >= 4096:
                self.work_of.clear()
            ph = np.fromiter(phases, dtype=int, count=q)
            contact = self.is_stop & (np.abs(ph) == 1)
            got = self.work_of[phases] = (
                ph, np.where(self.is_friction & (ph != STICK), self.fk, 0.0), contact,
                bool(contact.any()))
        ph, fk, contact, any_contact = got
        e0, e1 = z0[n:n + q], z1[n:n + q]
        out = fk * np.abs(e1 - e0)
        if any_contact:
            p0, p1 = e0 - ph * self.gap, e1 - ph * self.gap  # +- the penetration
            out = np.where(contact, 0.5 * self.stiff * (p1 * p1 - p0 * p0), out)
        return out

    def power(self, phases, z, nu) -> np.ndarray:
        """Power into each element, ``-f w`` [W] (friction: all of it dissipated), then the
        power terms: :meth:`_power_rows`' products at ``[z; nu]``."""
        a, b = self._power_rows(phases)
        x = np.concatenate([z, nu])
        return (a @ x) * (b @ x)

    def _power_rows(self, phases) -> tuple[np.ndarray, np.ndarray]:
        """Each power entry as the product of two linear forms on ``[z; nu]``, rows of
        ``A`` and ``B``: ``-f_j w_j`` of each element, then ``c b_i b_j`` of each power
        pair (``b = [y; the inputs, the last first]``, ``y = Cy z[:n] + Dyu u + Dyf f``);
        kept (bounded: :data:`WORK_CACHE_BYTES`)."""
        got = self.power_rows.get(phases)
        if got is None:
            mode, M = self.modes(phases), self.modes
            f = np.hstack([mode.Fz, mode.Fnu])
            left, right = [-f], [np.hstack([M.Wz, M.Wnu])]
            if M.s.power_pairs:
                s, n, m = M.s, M.n, M.m
                nz = f.shape[1] - M.p
                y = s.Dyf @ f
                y[:, :n] += s.Cy
                y[:, nz:nz + m] += s.Dyu
                u = np.zeros((m, f.shape[1]))
                u[np.arange(m), nz + m - 1 - np.arange(m)] = 1.0  # input j from the end
                both = np.vstack([y, u])
                left.append(np.array([c * both[i] for i, _, c in s.power_pairs]))
                right.append(np.array([both[j] for _, j, _ in s.power_pairs]))
            got = (np.vstack(left), np.vstack(right))
            self.power_rows.put(phases, got, got[0].nbytes + got[1].nbytes)
        return got

    def work(self, phases, z, nu0, dnu, tau, *, cache: bool = False) -> np.ndarray:
        """Energy into each element over ``[0, tau]``.

        Without viscous parts it is exact from the states: a slipping friction takes
        ``Fk |e1 - e0|`` (``w`` keeps its sign), a stuck one nothing, a stop in contact
        the change of ``k p^2 / 2``.  With ``c`` or ``d`` (or power terms) the power is a
        quadratic form in ``[z; nu; dnu]``: when that flow has at most
        :data:`EXACT_WORK_STATES` states its integral along the piece is exact
        (:func:`~ve_circuits.numerics.flowintegrals.quadratic_integrals`, stiff modes
        too; kept for a grid step's ``tau``).  A larger one is 6-point Gauss-Legendre on
        the exact solution, on panels short enough for the mode's fastest eigenvalue
        (``|lam| tau_panel <= 2``: error ~1e-12 of the integrand; at most
        ``_WORK_PANELS``: past that a stiff viscous part's energy is approximate, and
        the energy balance says so by not closing).
        """
        size = len(phases) + len(self.modes.s.power_pairs)
        if tau <= 0:
            return np.zeros(size)
        if not self.viscous and size == len(phases):
            return self._exact_work(phases, z, self.propagate(phases, z, nu0, dnu, tau,
                                                              cache=cache))
        if self.exact_work:
            return self._exact_power_work(phases, np.concatenate([z, nu0, dnu]), tau, cache)
        panels = self._panels(phases, tau)
        cache = cache and panels == 1  # the per-tau cache keeps a grid step's few taus
        nodes, weights = _GAUSS
        total = np.zeros(size)
        span = tau / panels
        for k in range(panels):
            for x, wgt in zip(nodes, weights, strict=True):
                t = span * (k + 0.5 * (x + 1))
                zt = self.propagate(phases, z, nu0, dnu, t, cache=cache)
                total += wgt * self.power(phases, zt, nu0 + t * dnu)
        return 0.5 * span * total

    def _exact_power_work(self, phases, x0: np.ndarray, tau: float, cache: bool) -> np.ndarray:
        """:meth:`work` of a flow of at most :data:`EXACT_WORK_STATES`, exact: each power
        entry is ``a(s) b(s)`` with
        ``a = A x``, ``b = B x`` along the flow ``x' = F x`` from ``x0``.  Written as
        ``x(s) = x0 + Psi(s) y0`` (``y0 = F x0``, ``Psi(s) = int_0^s e^(F r) dr``), the
        integral is ``tau a0 b0 + a0 B c + b0 A c + y0^T K y0`` with ``c = (int Psi) y0``
        and ``K = int Psi^T sym(A^T B) Psi``: every term at the size of the power itself.
        (The same integral as one quadratic form in ``x0`` cancels terms of the size of
        ``k e^2``: a contact at rest, ``e`` at its gap, gained 1e-3 of the balance.)"""
        flow, A, B, _ = self._power_forms(phases)
        K, Lint = self._work_integrals(phases, tau, cache)
        a0, b0, y0 = A @ x0, B @ x0, flow @ x0
        c = Lint @ y0
        return tau * a0 * b0 + a0 * (B @ c) + b0 * (A @ c) + (K @ y0) @ y0

    def _work_integrals(self, phases, tau: float, cache: bool) -> tuple[np.ndarray, np.ndarray]:
        """``K`` and ``int_0^tau Psi`` of :meth:`_exact_power_work`, from one
        :func:`~ve_circuits.numerics.flowintegrals.quadratic_integrals` of the flow of
        ``[chi; y]``, ``chi' = F chi + y``, ``y' = 0`` (so ``chi(s) = Psi(s) y``); kept
        by ``(phases, tau)`` for a grid step (its ``tau`` recurs)."""
        key = (phases, tau)
        got = self.work_integrals.get(key) if cache else None
        if got is None:
            flow, _, _, forms = self._power_forms(phases)
            N = flow.shape[0]
            big = np.zeros((2 * N, 2 * N))
            big[:N, :N], big[:N, N:] = flow, np.eye(N)
            padded = np.zeros((forms.shape[0], 2 * N, 2 * N))
            padded[:, :N, :N] = forms
            integral, _, linear = quadratic_integrals(big, padded, tau)
            got = (integral[:, N:, N:], linear[:N, N:])
            if cache:
                self.work_integrals.put(key, got, got[0].nbytes + got[1].nbytes)
        return got

    def _power_forms(self, phases) -> tuple[np.ndarray, ...]:
        """The mode's flow ``F`` on ``x = [z; nu; dnu]`` (``nu' = dnu``, ``dnu' = 0``),
        :meth:`_power_rows` on ``x`` and the quadratic forms ``sym(A_e^T B_e)``; kept
        (bounded: :data:`WORK_CACHE_BYTES`)."""
        got = self.power_forms.get(phases)
        if got is None:
            mode, M = self.modes(phases), self.modes
            if mode.Am is None:  # a large run's mode propagated by its reduced form
                mode = M._build(phases)
            nz, p = mode.Am.shape[0], mode.Bm.shape[1]
            N = nz + 2 * p
            flow = np.zeros((N, N))
            flow[:nz, :nz], flow[:nz, nz:nz + p] = mode.Am, mode.Bm
            flow[nz:nz + p, nz + p:] = np.eye(p)
            rows = self._power_rows(phases)  # on [z; nu]: no dnu column
            a, b = (np.hstack([r, np.zeros((r.shape[0], p))]) for r in rows)
            forms = 0.5 * (a[:, :, None] * b[:, None, :] + b[:, :, None] * a[:, None, :])
            got = (flow, a, b, forms)
            self.power_forms.put(phases, got, sum(x.nbytes for x in got))
        return got

    def _panels(self, phases, tau: float) -> int:
        """Gauss-Legendre panels over ``tau`` for the mode's fastest eigenvalue."""
        red = self._reduced(phases) if self.large else None
        if red is not None:
            lam = red.lam
        else:
            modal = None if self.large else self._modal(phases)
            lam = modal[0] if modal is not None else np.zeros(0)
        fastest = float(np.abs(lam).max(initial=0.0))
        return int(min(_WORK_PANELS, max(1, np.ceil(fastest * tau / 2.0))))

    def _piece_work(self, phases, z, z_end, nu0, dnu, tau, cache: bool) -> np.ndarray:
        """:meth:`work` over a piece whose end state ``z_end`` is known (no viscous parts:
        from the two states, not a second propagation)."""
        if not self.viscous and not self.modes.s.power_pairs:
            return self._exact_work(phases, z, z_end) if tau > 0 else np.zeros(len(phases))
        return self.work(phases, z, nu0, dnu, tau, cache=cache)

    def _start(self, red, phases, z, nu0, dnu) -> tuple[tuple, tuple | None]:
        """:meth:`ReducedForm.start` of a piece, with the mode's modal input matrices once
        it is met a second time, and its guards' held and ramp columns for
        :meth:`ReducedForm.guard_piece` (kept, bounded: :data:`INPUTS_CACHE_BYTES`)."""
        got = self.inputs.get(phases)
        if got is not None and got[0]() is not red:  # (its form was made again)
            got = None
        if got is None and phases in self.inputs_seen:
            inputs = red.modal_inputs()
            cols = None
            if inputs[2]:  # few held and ramp states: the guards' columns of them too
                Gz = self._guard_rows(phases)[1].array
                cols = (np.ascontiguousarray(Gz[:, red.held]),
                        np.ascontiguousarray(Gz[:, red.ramp]))
            got = (weakref.ref(red), inputs, cols)  # (not keeping a dropped form alive)
            self.inputs.put(phases, got, inputs[0].nbytes + inputs[1].nbytes + (
                0 if cols is None else cols[0].nbytes + cols[1].nbytes))
        elif got is None:
            if len(self.inputs_seen) >= 4096:
                self.inputs_seen.clear()
            self.inputs_seen.add(phases)
        if got is None:
            return red.start(z, nu0, dnu), None
        return red.start(z, nu0, dnu, inputs=got[1]), got[2]

    def step(self, phases, z, t0: float, h: float, nu0, dnu):
        """One grid step with every event inside it; returns (phases, z, work).

        An event at the step's very start (a guard that reached zero at the grid time
        and turns negative at once) leaves the phases and state settled there in
        :attr:`at_start` (else None): the grid sample at ``t0`` is their right limit."""
        work = np.zeros(len(phases) + len(self.modes.s.power_pairs))
        left, t = h, t0
        full = True
        self.at_start = None
        while True:
            red = self._reduced(phases) if self.large else None
            if red is not None:  # every guard bounded over the step: a dip inside is found
                start, cols = self._start(red, phases, z, nu0, dnu)
                hit = self.first_dip(red, phases, z, nu0, dnu, left, start, columns=cols)
                if hit is None:  # (the end's state only for a piece that reaches it)
                    z_end = self.propagate(phases, z, nu0, dnu, left, cache=full, start=start)
            else:
                start = None
                z_end = self.propagate(phases, z, nu0, dnu, left, cache=full)
                nu_end = nu0 + left * dnu
                g_end = self.guards(phases, z_end, nu_end)
                tol = self.tolerance(phases, z_end, nu_end)
                hit = None
                if np.any(g_end < -tol):
                    hit = self.first_crossing(phases, z, nu0, dnu, left,
                                              np.where(g_end < -tol, g_end, 1.0))
            if hit is None:
                return phases, z_end, work + self._piece_work(phases, z, z_end, nu0, dnu, left,
                                                              full)
            tau, r = hit
            z_tau = self.propagate(phases, z, nu0, dnu, tau, start=start)
            work += self._piece_work(phases, z, z_tau, nu0, dnu, tau, False)
            z = z_tau
            nu0 = nu0 + tau * dnu
            t, left, full = t + tau, left - tau, False
            phases, z = self.switch(phases, r, z, nu0, t, root=True)
            phases, z = self.settle(phases, z, nu0, t)
            if t == t0:  # at the grid time itself: its sample is the state after it
                self.at_start = (phases, z)
            if left <= self.time_tol * 1e-3:
                return phases, z, work


def _check(system: EventSystem, t: np.ndarray, u: np.ndarray, z0: np.ndarray) -> None:
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
        raise AnalysisError("t must be a finite, strictly increasing grid of at least 2 times")
    m = system.Bu.shape[1]
    if u.shape != (t.size, m) or not np.all(np.isfinite(u)):
        raise AnalysisError(f"u must be finite with shape (len(t), {m}), got {u.shape}")
    nz = system.A.shape[0] + len(system.elements)
    if z0.shape != (nz,) or not np.all(np.isfinite(z0)):
        raise AnalysisError(f"the initial state must be finite with {nz} entries")


def _initial_phases(run: _Run, z: np.ndarray, nu: np.ndarray,
                    phases0: Sequence[int] | None, t0: float) -> tuple[int, ...]:
    """Stuck where the relative velocity is zero, else slipping its way; stops free."""
    if phases0 is not None:
        phases = tuple(int(p) for p in phases0)
    else:
        w = run.modes.Wz @ z + run.modes.Wnu @ nu
        phases = tuple(int(np.sign(w[j])) if el.kind == "friction" else 0
                       for j, el in enumerate(run.elements))
    count = len(run.events)
    phases, _ = run.settle(phases, z, nu, t0)
    del run.events[count:]  # the phases at the start are not events
    return phases


def simulate_events(system: EventSystem, t: np.ndarray, u: np.ndarray, *, z0: np.ndarray,
                    phases0: Sequence[int] | None = None, time_tol: float = 1e-12,
                    max_events: int = EVENT_BUDGET, zeno_count: int = 1000,
                    zeno_span: float | None = None,
                    u_left: np.ndarray | None = None) -> EventResponse:
    """Simulate a network with Coulomb friction and stops on grid ``t`` with exact events.

    Parameters
    ----------
    system : EventSystem
    t : ndarray, shape (N,)
        Strictly increasing output grid [s]; inputs are linear between its samples.
    u : ndarray, shape (N, m)
        Input samples.
    z0 : ndarray, shape (n + q,)
        Initial state: the linear states, then each element's stretch ``e`` [m].
    phases0 : optional initial phases (friction 0 stick, +-1 slip; stop 0 free, +-1
        contact); by default stuck where ``w = 0``, stops free, made consistent.
    time_tol : the event instants are located to this many seconds.
    max_events : the event budget (counted before each event is spent).
    zeno_count, zeno_span : ``zeno_count`` events within ``zeno_span`` seconds is
        chattering (default span: 1e-9 of the simulated time).
    u_left : optional left limits of the inputs at the grid times (where an input
        jumps, the step before it ends on the left limit).

    Raises
    ------
    ChatteringError
        No consistent phase at an instant, or Zeno events.
    ResourceError
        More events than ``max_events``.

    Examples
    --------
    A 1 kg mass on a 100 N/m spring (states: velocity, spring force) with 1 N of
    Coulomb friction, released 0.1 m out: each half cycle (pi/10 s) ends 2 F/k =
    0.02 m nearer the centre, at 0.08, 0.06, 0.04, 0.02 and 0 m, each time with
    the spring force above Fs except the last, where it sticks for good.

    >>> m, k, F = 1.0, 100.0, 1.0
    >>> sys = EventSystem(np.array([[0.0, -1 / m], [k, 0.0]]), np.zeros((2, 0)),
    ...                   np.array([[1 / m], [0.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 0)),
    ...                   np.eye(2), np.zeros((2, 0)), np.zeros((2, 1)),
    ...                   (Nonlinear("Y1", "friction", fs=F, fk=F),))
    >>> t = np.linspace(0.0, 3.0, 301)
    >>> r = simulate_events(sys, t, np.zeros((301, 0)), z0=np.array([0.0, 10.0, 0.0]))
    >>> [e.after for e in r.events][:4], len(r.events), r.events[-1].after
    (['stick', 'slip+', 'stick', 'slip-'], 9, 'stick')
    >>> print(f"{r.events[-1].time:.12f} {5 * np.pi / 10:.12f}")
    1.570796326795 1.570796326795
    """
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    z = np.asarray(z0, dtype=float).copy()
    _check(system, t, u, z)
    if not (time_tol > 0):
        raise AnalysisError("time_tol must be > 0")
    span = 1e-9 * float(t[-1] - t[0]) if zeno_span is None else float(zeno_span)
    run = _Run(system, time_tol=time_tol, max_events=max_events, zeno_count=zeno_count,
               zeno_span=span)
    return _simulate(run, t, u, z, phases0, u_left)


def _simulate(run: _Run, t, u, z, phases0, u_left, *, start: bool = True,
              offset: float = 0.0) -> EventResponse:
    """One run over grid ``t`` on ``run`` (its caches kept from any run before); the
    events are timed on ``t + offset`` (the steps are those of ``t``)."""
    return _assemble(run, *_march(run, t, u, z, phases0, u_left, start=start, offset=offset))


def _march(run: _Run, t, u, z, phases0, u_left, *, start: bool = True,
           offset: float = 0.0) -> tuple:
    """:func:`_simulate`'s run without the grid's forces and outputs: ``(t + offset,
    slopes, Z, PH, W, first)`` (the states, phases and work on the grid; ``first``, the
    run's first event in ``run.events``), for :func:`_assemble`."""
    m = u.shape[1]
    steps = np.diff(t)
    if offset:
        t = t + offset
    if np.ptp(steps) <= 1e-12 * steps.mean():  # a uniform grid: one exponential per mode
        steps[:] = steps.mean()
    ends = u[1:] if u_left is None else np.asarray(u_left, dtype=float)[1:]
    slopes = (ends - u[:-1]) / steps[:, None]

    def nu(i: int, slope: np.ndarray) -> np.ndarray:
        return np.concatenate([u[i], slope, [1.0]])

    first = len(run.events)
    # a small system's guards are looked at the steps' ends: each mode's oscillation must be
    # resolved (a large one's are bounded over every step: a dip inside is found); modes
    # built by an earlier run on this grid were checked then
    run.modes.step_limit = None if run.large else float(np.max(steps))
    if start:
        phases = _initial_phases(run, z, nu(0, slopes[0] if m else np.zeros(0)), phases0,
                                 float(t[0]))
    else:
        phases = tuple(int(p) for p in phases0)
    run.u = u
    if not run.viscous and z.size <= LEAN_STATES:
        got = lean_loop(run, t, steps, u, slopes, z, phases)
        if got is not None:
            return (t, slopes, *got, first)
        # its terms cancelled (leanevents.cancelled): the general loop, from the start
        del run.events[first:]
    return (t, slopes, *_loop(run, t, steps, slopes, nu, z, phases), first)


def periodic_events(system: EventSystem, t: np.ndarray, u: np.ndarray, *, z0: np.ndarray,
                    phases0: Sequence[int] | None = None, tol: float = 1e-8,
                    max_periods: int = 200, time_tol: float = 1e-12,
                    max_events: int = EVENT_BUDGET,
                    on_period: Callable[[int, float, int], None] | None = None,
                    u_left: np.ndarray | None = None,
                    advice: str = "max_periods= in Python") -> tuple[EventResponse, int]:
    """Periodic steady state: the period ``t[0]..t[-1]`` repeated until the state repeats.

    As :func:`ve_circuits.timedomain.switching.periodic_switched`: ``u`` periodic;
    converged when the state at the end of a period differs from its start by less than
    ``tol`` times each state's range over the period.  One run's caches (modes, eigen
    forms, exponentials) serve every period; the event budget counts all periods.
    Returns the last period's response (its events only) and the periods run.
    ``on_period(period, change, events)``, when given, is called after each period
    (its number from 1, its change as above, its events): a caller's progress or timing.
    ``u_left``: the inputs' left limits at the grid times, as :func:`simulate_events`
    takes them (an input's jump inside the period).  ``advice``: how the caller gives
    more periods, in the refusal
    (:func:`~ve_circuits.timedomain.periodicity.no_steady_state`).

    Raises
    ------
    AnalysisError
        ``u`` not periodic, or no steady state after ``max_periods``.
    ChatteringError, ResourceError
        As :func:`simulate_events`.
    """
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    z = np.asarray(z0, dtype=float).copy()
    _check(system, t, u, z)
    if not np.allclose(u[-1], u[0], rtol=1e-12, atol=1e-12 * (np.abs(u).max() + 1)):
        raise AnalysisError("a periodic steady state needs u[-1] == u[0]")
    run = _Run(system, time_tol=time_tol, max_events=max_events, zeno_count=1000,
               zeno_span=1e-9 * float(t[-1] - t[0]))
    from ve_circuits.timedomain.periodicity import check_max_periods, period_change

    max_periods = check_max_periods(max_periods)
    phases, change, changes = phases0, np.inf, []
    span = float(t[-1] - t[0])
    for period in range(1, max_periods + 1):
        # each period on its own stretch of time: the event record (and the Zeno watch)
        # sees one clock; the response is given back on t
        offset = (period - 1) * span
        # the grid's forces and outputs are assembled for the period that repeats only
        marched = _march(run, t, u, z, phases, u_left, start=period == 1, offset=offset)
        Z, PH = marched[2], marched[3]
        if not np.all(np.isfinite(Z[-1])):  # no period can repeat it: say so, do not go on
            raise AnalysisError(f"no periodic steady state: the state left floating point's "
                                f"range (inf or nan) in period {period}")
        change = period_change(Z)
        changes.append(change)
        z, phases = Z[-1].copy(), tuple(int(p) for p in PH[-1])
        if on_period is not None:
            on_period(period, change, len(run.events) - marched[-1])
        if change < tol:
            r = _assemble(run, *marched)
            events = tuple(replace(e, time=e.time - offset) for e in r.events)
            return replace(r, t=t, events=events), period
    from ve_circuits.timedomain.periodicity import no_steady_state

    raise no_steady_state(changes, tol, advice=advice)


def _loop(run: _Run, t, steps, slopes, nu, z, phases) -> tuple[np.ndarray, ...]:
    """The grid steps of the general loop: ``(Z, PH, W)``, the states, phases and the
    elements' work at the grid times."""
    N, q = t.size, len(run.elements)
    Z = np.empty((N, z.size))
    PH = np.empty((N, q), dtype=int)
    W = np.zeros((N, q + len(run.modes.s.power_pairs)))
    Z[0], PH[0] = z, phases
    # large systems without viscous parts on a uniform grid: the steps between events
    # many at once (timedomain/quietsteps.py), each proved free of events as step by step
    quiet = run.large and not run.viscous and bool(np.all(steps == steps[0]))
    i, block, wait = 0, FIRST_BLOCK, False
    skip = left = 0  # quiet tries left out after tries that kept no step (MOST_SKIPPED)
    while i < N - 1:
        if quiet and not wait and left:
            left -= 1
        elif quiet and not wait:
            done = quiet_steps(run, phases, z, float(steps[0]), run.u, slopes, i,
                               min(block, N - 1 - i), Z, W)
            if done:
                PH[i + 1:i + 1 + done] = phases
                block = min(2 * block, LAST_BLOCK) if done == block else FIRST_BLOCK
                skip = 0
                i += done
                z = Z[i].copy()
                if i == N - 1:
                    break
            else:  # the step needs the search
                block = FIRST_BLOCK
                skip = left = min(2 * skip, MOST_SKIPPED) if skip else 1
        n0 = nu(i, slopes[i])
        dnu = np.concatenate([slopes[i], np.zeros_like(slopes[i]), [0.0]])
        run.flagged = False
        phases, z, work = run.step(phases, z, float(t[i]), float(steps[i]), n0, dnu)
        if run.at_start is not None:  # an event at t[i] itself: the sample its right limit
            PH[i], Z[i] = run.at_start
        Z[i + 1], PH[i + 1], W[i + 1] = z, phases, W[i] + work
        # a step whose search looked at a guard is likely followed by another: the
        # quiet run is tried again after a step with nothing to look at
        wait = run.flagged
        i += 1
    return Z, PH, W


def _rows_by_phases(PH: np.ndarray) -> list[np.ndarray]:
    """The grid rows of each distinct tuple of phases (phases are -2..2: a row is one
    base-5 number while that fits, a 1-D unique instead of a slow row-wise one)."""
    q = PH.shape[1]
    if q <= 26:
        keys = (PH + 2) @ (5 ** np.arange(q, dtype=np.int64))
    else:
        keys = np.unique(PH, axis=0, return_inverse=True)[1].ravel()
    order = np.argsort(keys, kind="stable")
    cuts = np.flatnonzero(np.diff(keys[order])) + 1
    return np.split(order, cuts)


def _assemble(run: _Run, t, slopes, Z, PH, W, first: int = 0) -> EventResponse:
    """The forces, relative velocities and outputs on the grid, one product per mode met."""
    N, q = t.size, len(run.elements)
    s, M = run.modes.s, run.modes
    n, m = s.A.shape[0], s.Bu.shape[1]
    u = np.asarray(run.u)
    NU = np.hstack([u, slopes[np.minimum(np.arange(N), N - 2)], np.ones((N, 1))])
    F = np.empty((N, q))
    for rows in _rows_by_phases(PH):
        mode = M(tuple(int(p) for p in PH[rows[0]]))
        F[rows] = Z[rows] @ mode.Fz.T + NU[rows] @ mode.Fnu.T
    Wv = Z @ M.Wz.T + NU @ M.Wnu.T
    Y = Z[:, :n] @ s.Cy.T + NU[:, :m] @ s.Dyu.T + F @ s.Dyf.T
    kept = {name: (c.built, c.dropped, c.used, c.rebuilt) for name, c in
            (("modes", M.cache), ("forms", run.reduced), ("moduli", run.abs_guards))}
    return EventResponse(t, Z, Y, F, Wv, PH, run.phase_events(first), W[:, :q], W[:, q:],
                         kept)
