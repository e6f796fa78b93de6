"""The downhole card by finite differences (Everitt and Jennings, 1992), beside Gibbs' method.

The damped wave equation ``u_tt + c u_t = a^2 u_xx`` (``u`` up positive, ``x``
the depth, tension ``T = -E A u_x``; Gibbs' viscous ``c`` [1/s]) is marched
*down the string in space*, the measured card giving both boundary values at
the top: ``u(0, t)`` the polished-rod position and ``u_x(0, t) = -F(t) / (E A)``
the load.  Central differences in time (periodic: one stroke) and in depth::

    u[i+1, j] = 2 u[i, j] - u[i-1, j]
                + (dx / a)^2 ((u[i, j+1] - 2 u[i, j] + u[i, j-1]) / dt^2
                              + c (u[i, j+1] - u[i, j-1]) / (2 dt))

with the first step from the top by Taylor's series,
``u[1] = u[0] - dx F / (E A) + dx^2 / 2 u_xx`` (``u_xx`` from the equation), and
the tension at a taper's bottom by the second-order one-sided difference
``T = -E A (3 u[m] - 4 u[m-1] + u[m-2]) / (2 dx)``, which starts the next taper.
Marching in space is stable for ``dx <= a dt``; each taper is cut into
``m = ceil(L / (a dt))`` (at least 2) steps.  As for Gibbs, the card is first
reduced to its first ``K`` harmonics (the same ``harmonics``) and sampled on at
least ``16 K`` points per stroke; the statics are the same (the mean pump load
is the mean surface load less the buoyant rod weight).  The damping's work per
stroke is computed on the march itself, ``sum c rho A u_t^2 dx dt`` over its nodes
(trapezoids in depth, the stroke's samples in time), independently of the two cards'
areas: the report's energy balance (surface = pump + damping [+ drag]) is then a check
of the march, closing to its discretization, not zero by construction.

Examples
--------
A card that is the buoyant rod weight only gives a pump card at zero load:

>>> from types import SimpleNamespace
>>> from ve_circuits.wells.line import Damping
>>> from ve_circuits.wells.rodstring import rod_string
>>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
>>> t = np.linspace(0, 10, 65)
>>> card = SimpleNamespace(t=t, position=np.zeros(65), period=10.0,
...                        load=np.full(65, rods.buoyant_weight))
>>> from ve_circuits.wells.downhole import downhole_card
>>> dh = downhole_card(card, rods, damping=Damping("viscous", c=0.2), harmonics=5,
...                    method="fd")
>>> float(np.max(np.abs(dh.pump_load))) < 1e-6
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ve_circuits.errors import AnalysisError

__all__ = ["DragResult", "FdCard", "fd_drag_card", "fd_pump_card"]


def _march(u0: np.ndarray, t0: np.ndarray, sec: object, c: float | np.ndarray, dt: float,
           drag: _Drag | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Position and tension at the bottom of one taper from those at its top, and the
    damping's work in the taper over the stroke (with ``drag``: the Coulomb drag term of
    :func:`fd_drag_card`, the taper's top at ``drag.depth``)."""
    a, ea = sec.wave_speed, sec.modulus * sec.area
    m = max(2, math.ceil(sec.length / (a * dt)))
    dx = sec.length / m
    r2 = (dx / a) ** 2
    mass = sec.density * sec.area  # per length
    damping = [0.0]

    def velocity(u: np.ndarray) -> np.ndarray:  # u_t by central differences (periodic)
        return (np.roll(u, -1) - np.roll(u, 1)) / (2 * dt)

    def dissipated(k: int, ut: np.ndarray) -> None:  # c rho A u_t^2, trapezoids in depth
        damping[0] += (0.5 if k in (0, m) else 1.0) * dx * mass * float(np.sum(c * ut * ut)) * dt

    def force(k: int, u: np.ndarray, tension: np.ndarray) -> np.ndarray:
        # (u_tt + c u_t) by central differences, and the drag
        ut = velocity(u)
        dissipated(k, ut)
        out = (np.roll(u, -1) - 2 * u + np.roll(u, 1)) / dt**2 + c * ut
        if drag is not None:
            out += drag.term(sec, k, dx, ut, tension, dt, ends=k in (0, m))
        return out

    prev, cur = u0, u0 - dx * t0 / ea + 0.5 * r2 * force(0, u0, t0)
    nodes = [prev, cur]
    for k in range(1, m):
        tension = -ea * (cur - prev) / dx
        prev, cur = cur, 2 * cur - prev + r2 * force(k, cur, tension)
        nodes.append(cur)
    tension = -ea * (3 * nodes[-1] - 4 * nodes[-2] + nodes[-3]) / (2 * dx)
    ut = velocity(nodes[-1])  # the bottom's energy
    dissipated(m, ut)
    if drag is not None:
        drag.term(sec, m, dx, ut, tension, dt, ends=True)
        drag.depth += sec.length
    return nodes[-1], tension, damping[0]


class _Drag:
    """The Coulomb drag along the hole: per unit length ``mu n(x, t)`` against the rod
    velocity, ``n`` the soft-string side force with the tension there and then (the static
    tension, the surface card's mean less the axial buoyant weight above, plus the march's
    dynamic tension); keeps the drag's work and the axial buoyant weight."""

    def __init__(self, survey, mu: float, fluid_density: float, mean_load: float,
                 harmonics: int | None = None) -> None:
        self.survey, self.mu, self.rho_f = survey, mu, fluid_density
        self.harmonics = harmonics  # the drag's own band (None: the sign's full steps)
        self.depth, self.static, self.work, self.axial = 0.0, mean_load, 0.0, 0.0
        self.at = -1.0
        self.tops: list[float] = []  # the axial weight above each taper's top

    def term(self, sec, k: int, dx: float, ut, tension, dt: float, *, ends: bool):
        """The drag per unit mass at node ``k`` (rod velocity ``ut`` over the stroke),
        its work over the stroke added to :attr:`work`."""
        from ve_circuits.wells.rodstring import G
        from ve_circuits.wells.survey import survey_at

        x = self.depth + k * dx
        inc, azi = survey_at(self.survey, np.array([x - dx / 2, x, x + dx / 2]))
        w = sec.density * sec.area * G * (1 - self.rho_f / sec.bar_density)
        if x > self.at:  # the static tension falls by the axial weight of each step
            step = 0.0 if k == 0 else dx
            self.axial += w * math.cos(inc[1]) * step
            self.static -= w * math.cos(inc[1]) * step
            self.at = x
        d_inc = (inc[2] - inc[0]) / dx
        d_azi = ((azi[2] - azi[0] + math.pi) % (2 * math.pi) - math.pi) / dx
        t = self.static + tension
        n = np.hypot(t * d_azi * math.sin(inc[1]), w * math.sin(inc[1]) - t * d_inc)
        f = self.mu * n
        self.work += (0.5 if ends else 1.0) * dx * float(np.sum(f * np.abs(ut))) * dt
        force = f * np.sign(ut)
        if self.harmonics is not None:  # its mean and harmonics 1..K, as the card's
            spec = np.fft.rfft(force)
            spec[self.harmonics + 1:] = 0.0
            force = np.fft.irfft(spec, force.size)
        return force / (sec.density * sec.area)


@dataclass(frozen=True)
class FdCard:
    """The march's pump end: motion and tension harmonics 1..K (about their means) on the
    card's grid, and the damping's work per stroke [J] on the march (module notes);
    ``tops`` the tension harmonics at each taper's top (the first the surface's), on the
    same grid."""

    position: np.ndarray
    tension: np.ndarray
    damping_work: float
    tops: tuple[np.ndarray, ...] = ()


def fd_pump_card(position: np.ndarray, load: np.ndarray, period: float, rods: object, *,
                 c: float, harmonics: int, c_down: float | None = None,
                 drag: _Drag | None = None) -> FdCard:
    """The pump end's motion and tension harmonics 1..K (about their means) on the card's
    grid and the damping's work, by the march of the module notes.

    ``position`` and ``load`` are one open period on a uniform grid (SI); ``c`` the
    viscous damping [1/s]; with ``c_down``, ``c`` holds while the polished rod moves up
    and ``c_down`` while it moves down (separate upstroke and downstroke damping, the
    whole string switching with the polished rod).
    :func:`~ve_circuits.wells.downhole.downhole_card` with ``method="fd"`` adds the
    statics and builds the card.
    """
    n = position.size
    k = harmonics
    p = max(1, math.ceil(16 * k / n))
    nf = n * p
    keep = np.zeros(nf // 2 + 1, dtype=complex)

    def band(values: np.ndarray) -> np.ndarray:
        out = keep.copy()
        out[1:k + 1] = (np.fft.rfft(values) / n)[1:k + 1]
        return np.fft.irfft(out * nf, nf)

    u, tension = band(position), band(load)
    dt = period / nf
    if c_down is not None:
        rising = np.roll(u, -1) - np.roll(u, 1) > 0
        c = np.where(rising, c, c_down)
    work, tops = 0.0, []
    for sec in rods.sections:
        tops.append(tension[::p])
        if drag is not None:
            drag.tops.append(drag.axial)  # the axial weight above this taper's top
        u, tension, taper = _march(u, tension, sec, c, dt, drag)
        work += taper
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(tension)) and math.isfinite(work)
            and all(np.all(np.isfinite(top)) for top in tops)):
        raise AnalysisError("the finite-difference march overflowed: use fewer harmonics")
    return FdCard(u[::p], tension[::p], work, tuple(tops))


@dataclass(frozen=True)
class DragResult:
    """The march with drag: the pump's motion and tension harmonics (as
    :func:`fd_pump_card`, plus the mean the drag adds), ``drag_work`` and
    ``damping_work`` [J] per stroke, and ``axial_weight`` [N], the buoyant weight along
    the hole (``sum w cos I dx``); ``tops`` the tension at each taper's top as
    ``tension`` is at the pump, and ``axial_tops`` [N] the axial buoyant weight above
    each taper's top (the load there is ``tops[i] + mean surface load - axial_tops[i]``)."""

    position: np.ndarray
    tension: np.ndarray
    drag_work: float
    axial_weight: float
    damping_work: float
    tops: tuple[np.ndarray, ...] = ()
    axial_tops: tuple[float, ...] = ()


def fd_drag_card(position: np.ndarray, load: np.ndarray, period: float, rods: object, *,
                 c: float, harmonics: int, survey: object, mu: float) -> DragResult:
    """The march of :func:`fd_pump_card` in a deviated hole with Coulomb drag.

    The damped wave equation gains the drag per unit length, ``u_tt + c u_t + (mu n /
    (rho A)) sign(u_t) = a^2 u_xx``, ``n`` the soft-string side force per length
    ``sqrt((T A' sin I)^2 + (w sin I - T I')^2)`` (``I'``, ``A'`` the hole's rates of
    inclination and azimuth over the step, ``w`` the buoyant weight per length) under
    the tension at that depth and time: the static tension (the card's mean load less
    the axial buoyant weight above) plus the march's own, from the step above (explicit,
    as the march is).  The sign is the rod velocity's (central differences in time).  At
    each depth the drag force over the stroke is reduced to its mean and harmonics 1..K,
    as the card is: a drag that flips with the velocity is a step at each reversal, and
    the card holds that step only to K harmonics, so the full step taken off it left a
    spike of about half the step at the pump card's corners (a slant hole's card read as
    a pump tagging bottom).  Its work is the full law's, ``mu n |u_t|``.

    Raises
    ------
    AnalysisError
        If the march overflows (too many harmonics).

    Examples
    --------
    In a vertical hole there is no side force and no drag:

    >>> from ve_circuits.wells.rodstring import rod_string
    >>> from ve_circuits.wells.survey import Survey
    >>> rods = rod_string([("7/8", 3000)], units="oilfield", fluid_sg=1.0)
    >>> t = np.linspace(0, 10, 64, endpoint=False)
    >>> hole = Survey(np.array([0.0, 1000.0]), np.zeros(2), np.zeros(2))
    >>> r = fd_drag_card(np.cos(2 * np.pi * t / 10), np.full(64, 1e4), 10.0, rods, c=0.2,
    ...                  harmonics=5, survey=hole, mu=0.3)
    >>> r.drag_work, round(r.axial_weight / rods.buoyant_weight, 12)
    (0.0, 1.0)
    """
    from ve_circuits.wells.rodstring import WATER

    drag = _Drag(survey, mu, rods.fluid_sg * WATER, float(np.mean(load)), harmonics)
    got = fd_pump_card(position, load, period, rods, c=c, harmonics=harmonics, drag=drag)
    return DragResult(got.position, got.tension, drag.work, drag.axial, got.damping_work,
                      got.tops, tuple(drag.tops))
