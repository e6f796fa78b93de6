"""The plunger–barrel annular gap: Poiseuille and Couette flow, the forces on the plunger.

Narrow-gap (``delta << D``) laminar flow in the clearance between a plunger of
diameter ``D`` and its barrel, radial gap ``delta``, plunger length ``L``,
viscosity ``mu``, eccentricity ratio ``eps = e / delta`` (0 concentric, 1
touching).  Axis: from the pump chamber towards the tubing ("up");
``dp = p_below - p_above`` (pressure drop along the gap in the up direction)
and ``v`` the plunger velocity, up positive.  Then

* Poiseuille flow  ``Q_p = pi D delta^3 dp / (12 mu L) * (1 + 1.5 eps^2)``
* Couette flow     ``Q_c = pi D delta v / 2``              (dragged by the plunger)
* shear force      ``F_c = pi L mu D v / delta / sqrt(1 - eps^2)`` (on the plunger, against v)
* pressure force   ``F_p = pi D delta dp / 2``               (the Poiseuille drag on it)

so the gap is a reciprocal two-port, ``Q = g dp + a v`` and ``F = a dp - c v``
(force on the plunger, up positive) with ``g = pi D delta^3 (1 + 1.5 eps^2) /
(12 mu L)``, ``c = pi L mu D / (delta sqrt(1 - eps^2))`` and one coupling
``a = pi D delta / 2``.  Its dissipation ``Q dp - F v = g dp^2 + c v^2`` is
never negative: the cross terms cancel (Onsager reciprocity).

The seed paper prints the same four leading terms (its ``Q_p``, ``F_p``,
``Q_c``, ``F_c``).  Where it differs: it names the gap ``d`` and then uses
``delta``; it calls ``eps = 2 delta / D_i`` (a relative clearance) what the
eccentricity factor needs as ``e / delta``; it has no eccentricity factor on the
shear force (``1 / sqrt(1 - eps^2)``, which follows from averaging the local
shear ``mu v / h`` over ``h = delta (1 + eps cos theta)``); and its text puts the
Poiseuille flow both "to the left" and "from chamber A to chamber B" with A the
higher pressure on the side the plunger moves towards, which cannot both hold.
Here every sign follows from the velocity profile (see tests/pump/test_leakage.py
for the independent sympy derivation from the annular Navier–Stokes solution).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ve_circuits.errors import AnalysisError
from ve_circuits.units import IN

__all__ = ["LAMINAR_REYNOLDS", "AnnularGap", "GapFlow", "gap_flow"]

#: Reynolds number (mean velocity, hydraulic diameter ``2 delta``) below which
#: flow in a narrow annulus stays laminar; 2000 is the usual engineering value.
LAMINAR_REYNOLDS = 2000.0
#: Above this ``delta / D`` the narrow-gap forms are off by more than ~5 %.
NARROW_GAP_LIMIT = 0.05


@dataclass(frozen=True)
class AnnularGap:
    """The clearance between plunger and barrel (SI units).

    Attributes
    ----------
    diameter : plunger outside diameter ``D`` [m].
    gap : radial gap ``delta`` = half the diametral clearance [m]; ``0 < delta < D/2``.
    length : plunger (seal) length ``L`` [m].
    viscosity : dynamic viscosity ``mu`` [Pa s].
    eccentricity : ``e / delta`` in ``[0, 1)`` (0: concentric).

    Examples
    --------
    >>> g = AnnularGap(diameter=0.04445, gap=3.81e-5, length=1.2192, viscosity=1e-3)
    >>> f"{g.conductance:.4g} m^3/(s Pa)"
    '5.279e-13 m^3/(s Pa)'
    """

    diameter: float
    gap: float
    length: float
    viscosity: float
    eccentricity: float = 0.0

    def __post_init__(self) -> None:
        for name in ("diameter", "gap", "length", "viscosity"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise AnalysisError(f"annular gap: {name} must be a finite number > 0, "
                                    f"got {value!r}")
        if self.gap >= self.diameter / 2:
            raise AnalysisError(f"annular gap: radial gap {self.gap:g} m "
                                f"({self.gap / IN:.4g} in) "
                             f"must be smaller than the plunger radius {self.diameter / 2:g} m "
                             f"({self.diameter / 2 / IN:.4g} in) (clearance >= radius)")
        if not (0 <= self.eccentricity < 1):
            raise AnalysisError(f"annular gap: eccentricity e/delta must be in [0, 1), got "
                             f"{self.eccentricity!r}")

    @property
    def eccentricity_factor(self) -> float:
        """``1 + 1.5 eps^2`` on the Poiseuille flow (2.5 when touching)."""
        return 1.0 + 1.5 * self.eccentricity**2

    @property
    def conductance(self) -> float:
        """``g = Q_p / dp = pi D delta^3 (1 + 1.5 eps^2) / (12 mu L)`` [m^3/(s Pa)]."""
        d, h, mu, L = self.diameter, self.gap, self.viscosity, self.length
        return math.pi * d * h**3 * self.eccentricity_factor / (12 * mu * L)

    @property
    def coupling(self) -> float:
        """``a = Q_c / v = F_p / dp = pi D delta / 2`` [m^2]."""
        return math.pi * self.diameter * self.gap / 2

    @property
    def drag(self) -> float:
        """``c = F_c / v = pi L mu D / (delta sqrt(1 - eps^2))`` [N s/m]."""
        d, h, mu, L = self.diameter, self.gap, self.viscosity, self.length
        return math.pi * L * mu * d / (h * math.sqrt(1 - self.eccentricity**2))

    @property
    def narrow(self) -> bool:
        """Whether ``delta / D`` is small enough for the narrow-gap forms (< 0.05)."""
        return self.gap / self.diameter < NARROW_GAP_LIMIT


@dataclass(frozen=True)
class GapFlow:
    """Flows, forces and power of the gap at one ``(dp, v)`` (SI, up positive).

    ``poiseuille`` and ``couette`` add to ``flow`` (up the gap); ``pressure_force``
    and ``shear_force`` are the paper's ``F_p`` and ``F_c`` (magnitudes with
    sign: ``force = pressure_force - shear_force`` on the plunger);
    ``dissipation = flow * dp - force * v >= 0``; ``reynolds`` uses the mean
    gap velocity and the hydraulic diameter ``2 delta``.
    """

    poiseuille: float
    couette: float
    flow: float
    pressure_force: float
    shear_force: float
    force: float
    dissipation: float
    reynolds: float
    laminar: bool


def gap_flow(gap: AnnularGap, dp: float, v: float, *, density: float) -> GapFlow:
    """The gap's flow and force on the plunger at pressure drop ``dp`` and velocity ``v``.

    Parameters
    ----------
    gap : AnnularGap
    dp : float
        ``p_below - p_above`` [Pa] (positive: pushes fluid up the gap).
    v : float
        Plunger velocity [m/s], up positive.
    density : float
        Fluid density [kg/m^3], for the Reynolds number.

    Examples
    --------
    A 1.75 in plunger, 0.003 in diametral clearance, 48 in long, water at 2500
    psi (leakage runs down the gap, so ``dp < 0`` here):

    >>> g = AnnularGap(diameter=0.04445, gap=3.81e-5, length=1.2192, viscosity=1e-3)
    >>> r = gap_flow(g, -17.237e6, 0.0, density=1000.0)
    >>> f"{-r.flow * 86400 / 0.158987:.2f} bbl/d, Re {r.reynolds:.0f}, laminar {r.laminar}"
    '4.94 bbl/d, Re 130, laminar True'
    """
    q_p = gap.conductance * dp
    q_c = gap.coupling * v
    f_p = gap.coupling * dp
    f_c = gap.drag * v
    flow, force = q_p + q_c, f_p - f_c
    mean_velocity = abs(flow) / (math.pi * gap.diameter * gap.gap)
    reynolds = density * mean_velocity * 2 * gap.gap / gap.viscosity
    return GapFlow(q_p, q_c, flow, f_p, f_c, force, flow * dp - force * v, reynolds,
                   reynolds < LAMINAR_REYNOLDS)
