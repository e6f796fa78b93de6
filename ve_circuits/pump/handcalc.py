"""Hand estimates for a sucker-rod well: Mills' rigid rods, the rod-wave term, the plunger stroke.

SI inside (inputs and results); the classical field-unit forms are quoted for
reference.  Single-taper steel string, tubing anchored (no tubing stretch: the
predicted-card model has none), harmonic polished-rod motion.

* **Mills (rigid rods).**  ``PPRL = W_rf + F_o + W_r alpha``,
  ``MPRL = W_rf - W_r alpha``, with ``W_r`` the rod weight in air,
  ``W_rf = W_r (1 - rho_f / rho_s)`` in fluid, ``F_o = dp_pump A_p`` the fluid
  load on the plunger and ``alpha = (S / 2) omega^2 / g`` the peak acceleration of
  harmonic motion in g (field form ``S N^2 / 70471.2``, S in inches, N in SPM).
  The rods move as a rigid body: valid only while the pumping speed is far below
  the rods' first longitudinal mode, ``N / N_o -> 0``.
* **Mills plus the rod-wave term (elastic rods; the package's derivation,
  docs/pump.md).**  Mills has no term for the rods' elasticity, and at field
  speeds that term is as large as the inertia one.  On the upstroke the plunger
  is held while the rods stretch by ``e_r = F_o L / (E A_r)``; harmonic motion
  ``x = (S/2)(1 - cos theta)`` gets there at ``theta_r = arccos(1 - 2 e_r / S)``,
  with the polished rod moving at ``v_r = (S/2) omega sin theta_r``.  When the
  plunger is let go the rods' velocity falls from ``v_r`` at the top to 0 at the
  pump, linearly; the deficit against rigid motion travels up at the bar speed
  ``a = sqrt(E / rho_s)`` (d'Alembert), doubles its stress at the position-driven
  top and is cancelled by its own reflection from the pump end, so the load rises
  by ``Z v_r`` over one transit ``tau = L / a`` and falls back over the next,
  ``Z = E A_r / a`` the rods' mechanical impedance.  Viscous damping ``c`` (per
  unit mass, 1/s) attenuates a wave by ``exp(-c tau / 2)`` and drags the rods by
  ``c (W_r / g) v``.  At ``theta_p = theta_r + omega tau``::

      D    = W_r alpha cos(theta_p) + c (W_r/g)(S/2) omega sin(theta_p) + Z v_r exp(-c tau/2)
      PPRL = W_rf + F_o + D,        MPRL = W_rf - D

  the downstroke being the mirror of the upstroke under harmonic motion.  As
  ``F_o -> 0`` and ``c -> 0`` it is Mills' estimate.  It ignores the ringing left
  by the load pick-up itself and by earlier strokes, so it holds while the
  pick-up takes longer than a transit (``N / N_o`` up to about 0.3; measured
  against the package's model over 2,000-8,000 ft and 2-12 SPM in docs/pump.md,
  five of those points tested in tests/pump/test_predict.py).
* **Plunger stroke (elastic rods, quasi-static inertia; Marsh, Coberly).**
  ``S_p = S - e_r + e_o``: the fluid load stretches the rods by
  ``e_r = F_o L / (E A_r)`` when it is picked up and released, and the rods'
  own inertia at the stroke ends (acceleration ``alpha g`` spread along a
  uniform rod) stretches them by ``rho_s g alpha L^2 / (2 E)`` at the bottom and
  compresses them by as much at the top: overtravel
  ``e_o = rho_s g alpha L^2 / E`` (field form ``40.8 L^2 alpha / E``, L in ft, E
  in psi, inches).  Same validity: ``N / N_o`` small.
* **API RP 11L dimensionless groups.**  ``N / N_o`` with ``N_o = a / (4 L)``,
  ``a = 16,300 ft/s`` (the RP's field value of the rod wave speed, couplings
  included; the RP rounds ``60 a / 4`` to 245,000 ft/min), ``N/N_o' = (N/N_o) / F_c``
  with ``F_c = 1`` for a single taper, and ``F_o / (S k_r)`` with
  ``k_r = E A_r / L``.  The RP's load factors (``F_1/S k_r``, ``F_2/S k_r``,
  ``2T/S^2 k_r``, ``F_3/S k_r``, ``S_p/S``) are read from its charts, which were
  made on an electrical analog computer; no public statement of the chart values
  or of a worked example's chart readings could be found for this package, so the
  RP 11L loads are **not** computed here -- only the groups, which say how far
  from the rigid-rod limit a well is.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ve_circuits.errors import AnalysisError
from ve_circuits.motion import HarmonicMotion, motion_function
from ve_circuits.units import FT, G

__all__ = ["RP11L_WAVE_SPEED", "HandEstimate", "Motion", "hand_estimate"]

#: A polished-rod motion: ``t -> (position, velocity, acceleration)`` (m, m/s, m/s^2).
Motion = Callable[[float], tuple[float, float, float]]

#: API RP 11L's rod wave speed, 16,300 ft/s [m/s].
RP11L_WAVE_SPEED = 16300 * FT
#: Largest ``N / N_o`` for which the rigid-rod and quasi-static forms are reported
#: without a warning.  The package's choice, not the RP's: one tenth of the first
#: longitudinal mode, where a harmonic term is amplified by ``1 / (1 - 0.1^2)``, 1 %.
RIGID_LIMIT = 0.1
#: Largest ``N / N_o`` at which the rod-wave estimate was checked against the package's
#: model (tests/pump/test_predict.py; 2,000-8,000 ft, 2-12 SPM): peak within 2.5 %.
WAVE_LIMIT = 0.3


@dataclass(frozen=True)
class HandEstimate:
    """Classical estimates for one well (SI: N, m).

    ``pprl``/``mprl``: Mills' peak and minimum polished-rod loads;
    ``wave_pprl``/``wave_mprl``: the same with the rod-wave term (module notes), with
    ``impedance`` ``Z = E A_r / a`` [N s/m], ``transit`` ``L / a`` [s] and
    ``pickup_velocity`` ``v_r`` [m/s] (both loads NaN when the fluid load stretches the
    rods by the whole stroke: the plunger would not move);
    ``plunger_stroke = stroke - rod_stretch + overtravel``; ``alpha`` the peak
    acceleration in g; ``rod_weight`` (air) and ``rod_weight_fluid``;
    ``fluid_load``; ``n_over_no`` and ``fo_over_skr`` the RP 11L groups;
    ``rigid`` whether ``n_over_no <= RIGID_LIMIT``; ``notes`` what holds.
    """

    pprl: float
    mprl: float
    plunger_stroke: float
    rod_stretch: float
    overtravel: float
    alpha: float
    rod_weight: float
    rod_weight_fluid: float
    fluid_load: float
    n_over_no: float
    fo_over_skr: float
    rigid: bool
    notes: str
    wave_pprl: float
    wave_mprl: float
    impedance: float
    transit: float
    pickup_velocity: float


def hand_estimate(*, rod_length: float, rod_area: float, rod_modulus: float,
                  rod_density: float, fluid_density: float, fluid_load: float, stroke: float,
                  spm: float, damping: float,
                  motion: Motion | None = None,
                  buoyancy_density: float | None = None) -> HandEstimate:
    """Mills' loads, with the rod-wave term, the plunger stroke and the RP 11L groups.

    See the module notes for each formula and where it holds.

    Parameters
    ----------
    rod_length, rod_area, rod_modulus, rod_density : float
        Single-taper rod string: m, m^2, Pa, kg/m^3.
    fluid_density : float
        Well fluid [kg/m^3] (buoyancy of the rods).
    fluid_load : float
        ``F_o`` [N]: the differential pressure across the plunger times its area.
    stroke : float
        Polished-rod stroke [m].
    spm : float
        Strokes per minute.
    damping : float
        Viscous damping of the rods per unit mass [1/s] (``c``: a drag ``c m v`` on
        each piece of rod of mass ``m``); 0 for none.  Enters the rod-wave loads only.
    buoyancy_density : float, optional
        The rod material's density [kg/m^3] for the buoyancy when ``rod_density`` is a
        string's effective density with couplings (mass per length over the bar's area);
        default ``rod_density``: ``W_rf = W_r (1 - rho_f / buoyancy_density)``.
    motion : callable, optional
        ``t -> (x, v, a)``: the polished rod's position above the bottom of its stroke
        [m], velocity and acceleration, over one stroke of ``60 / spm`` s with the
        bottom at ``t = 0`` and the top (``x = stroke``) at half the period (a crank
        does this).  The rod-wave term then uses this motion: the pick-up and release
        instants where ``x = e_r`` and ``x = stroke - e_r``, the speeds there, and the
        acceleration and speed one transit later.  Default: harmonic motion, in closed
        form.  Mills' ``alpha`` is the harmonic one either way.

    Returns
    -------
    HandEstimate

    Raises
    ------
    AnalysisError
        If a size, load or speed is not positive, the damping is negative, or the fluid is
        denser than the rods.

    Examples
    --------
    4,000 ft of 7/8 in steel rods, 100 in stroke at 6.4 SPM, 2,552 lbf fluid load:

    >>> from ve_circuits.units import IN as inch, LBF as lbf, PSI
    >>> h = hand_estimate(rod_length=1219.2, rod_area=math.pi * (0.875 * inch) ** 2 / 4,
    ...                   rod_modulus=30.5e6 * PSI, rod_density=7849.0,
    ...                   fluid_density=900.0, fluid_load=2552 * lbf, stroke=100 * inch,
    ...                   spm=6.4, damping=0.4)
    >>> round(h.plunger_stroke / inch, 2), round(h.overtravel / inch, 3), round(h.n_over_no, 3)
    (94.57, 1.246, 0.105)
    >>> round(h.pprl / lbf), round(h.wave_pprl / lbf), round(h.mprl / lbf), round(h.wave_mprl / lbf)
    (10274, 11784, 6770, 5261)
    """
    values = dict(rod_length=rod_length, rod_area=rod_area, rod_modulus=rod_modulus,
                  rod_density=rod_density, fluid_density=fluid_density, fluid_load=fluid_load,
                  stroke=stroke, spm=spm)
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise AnalysisError(f"hand estimate: {name} must be a finite number > 0, got {value!r}")
    if not (math.isfinite(damping) and damping >= 0):
        raise AnalysisError(f"hand estimate: damping must be a finite number >= 0, got {damping!r}")
    if fluid_density >= rod_density:
        raise AnalysisError("hand estimate: the fluid is denser than the rods (they would float)")
    omega = 2 * math.pi * spm / 60
    alpha = stroke / 2 * omega**2 / G
    wr = rod_density * G * rod_area * rod_length
    wrf = wr * (1 - fluid_density / (buoyancy_density or rod_density))
    stretch = fluid_load * rod_length / (rod_modulus * rod_area)
    overtravel = rod_density * G * alpha * rod_length**2 / rod_modulus
    n_over_no = spm / (60 * RP11L_WAVE_SPEED / (4 * rod_length))
    kr = rod_modulus * rod_area / rod_length
    rigid = n_over_no <= RIGID_LIMIT
    notes = ("rigid-rod and quasi-static forms" + (
        f" within their range (N/No {n_over_no:.3g} <= {RIGID_LIMIT:g})" if rigid else
        f" OUTSIDE their range: N/No {n_over_no:.3g} > {RIGID_LIMIT:g}, the rods' elastic "
        "response is not small"))
    if stretch >= stroke:
        notes += ("; no rod-wave estimate: the fluid load stretches the rods by more than "
                  "the stroke, the plunger would not move")
    elif n_over_no > WAVE_LIMIT:
        notes += f"; rod-wave term OUTSIDE its checked range (N/No <= {WAVE_LIMIT:g})"
    else:
        notes += f"; rod-wave term within its checked range (N/No <= {WAVE_LIMIT:g})"
    speed = math.sqrt(rod_modulus / rod_density)
    impedance, transit = rod_modulus * rod_area / speed, rod_length / speed
    up = down = v_r = math.nan  # no pick-up inside the stroke
    if stretch < stroke:
        period = 2 * math.pi / omega
        motion = motion or motion_function(HarmonicMotion(), stroke=stroke, period=period)
        up, down, v_r = _rod_wave(motion, period=period, stretch=stretch, stroke=stroke,
                                  impedance=impedance, transit=transit, damping=damping,
                                  rod_mass=wr / G)
    return HandEstimate(
        pprl=wrf + fluid_load + wr * alpha, mprl=wrf - wr * alpha,
        plunger_stroke=stroke - stretch + overtravel, rod_stretch=stretch,
        overtravel=overtravel, alpha=alpha, rod_weight=wr, rod_weight_fluid=wrf,
        fluid_load=fluid_load, n_over_no=n_over_no, fo_over_skr=fluid_load / (stroke * kr),
        rigid=rigid, notes=notes, wave_pprl=wrf + fluid_load + up,
        wave_mprl=wrf + down, impedance=impedance, transit=transit, pickup_velocity=v_r)


def _rod_wave(motion: Motion, *, period: float, stretch: float, stroke: float,
              impedance: float, transit: float, damping: float,
              rod_mass: float) -> tuple[float, float, float]:
    """The dynamic terms of the upstroke and the downstroke, and the pick-up speed ``v_r``.

    Upstroke: released where ``x = e_r``, peak a transit later; downstroke: released
    where ``x = S - e_r`` (the rods have given the load back), low a transit later.  Each
    term is ``M a + c M v`` a transit after the release plus ``Z v_r exp(-c tau / 2)``.
    """
    from scipy.optimize import brentq

    def crossing(level: float, a: float, b: float) -> float:
        def f(t: float) -> float:
            return motion(t)[0] - level

        fa, fb = f(a), f(b)
        if fa == 0 or fb == 0:  # at a stroke end (a vanishing fluid load)
            return a if fa == 0 else b
        if fa * fb > 0:
            raise AnalysisError(f"hand estimate: the motion does not pass {level:.6g} m between "
                             f"t = {a:.6g} and {b:.6g} s (bottom at t = 0, top at T/2?)")
        return brentq(f, a, b, xtol=1e-12 * period)

    terms, speeds = [], []
    for level, a, b in ((stretch, 0.0, period / 2), (stroke - stretch, period / 2, period)):
        released = crossing(level, a, b)
        speeds.append(motion(released)[1])
        _, v, acc = motion(released + transit)
        terms.append(rod_mass * acc + damping * rod_mass * v
                     + impedance * speeds[-1] * math.exp(-damping * transit / 2))
    return terms[0], terms[1], speeds[0]
