"""The downhole (pump) card: the surface card pushed through the rod string's inverse chain matrix.

Gibbs' method (1963) for a tapered, damped string, harmonic by harmonic.  The
measured polished-rod position ``u0(t)`` and load ``F0(t)`` over one stroke
are resampled on a uniform grid and expanded in a Fourier series
``u0 = sum U0_k exp(i w_k t)``, ``w_k = 2 pi k / T``.  For each harmonic
``k = 1 .. K`` the pump end follows from the chain matrix ``M(s)`` of
:mod:`ve_circuits.wells.line` at ``s = i w_k`` (``det M = 1``)::

    [U_pump, F_pump] = M^-1 [U0, F0] = [[D, -B], [-C, A]] [U0, F0]

with the exact damped line (``method="exact"``) or the lumped ladder's own
matrix (``method="lumped"``, ``segments`` per section).  The mean
(``k = 0``) is statics: the pump load's mean is the surface load's mean less
the **buoyant rod weight** (rods in air less the displaced fluid), so the
pump load is the *effective* load on the plunger (zero with the travelling
valve open, the fluid load with the standing valve open); the pump position
is reported from the bottom of its stroke.

Energy per stroke, computed per harmonic (Parseval):
``W = T sum_k 2 Re(F_k conj(i w_k U_k))`` at the surface and at the pump, and
independently the damping's dissipation along the string from the field
``U(x)``: ``T sum_k 2 int (rho A c w^2 |U|^2 + A E w Im f |dU/dx|^2) dx``
(Gauss-Legendre in each section; for the lumped ladder a sum over its
dashpots).  ``W_surface - W_pump = W_damping`` closes to rounding.

Damping given, or found by the hydraulic-work criterion (Gibbs): the viscous
``c`` for which the pump card's area (work per stroke) equals the hydraulic
work of the production, ``rho_w sg g H q T`` (``H`` the net lift, taken as
the pump depth: fluid level at the pump).
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError, NumericalError
from ve_circuits.numerics.stats import median
from ve_circuits.units import IN
from ve_circuits.wells.line import Damping, ladder_chain, string_chain
from ve_circuits.wells.rodstring import WATER, G, RodString

__all__ = [
    "BBL",
    "DEVIATED_METHOD",
    "DRAG_BALANCE",
    "DownholeCard",
    "check_card_for_rods",
    "damping_factor",
    "deviated_card",
    "downhole_card",
    "downhole_cards",
    "downhole_report",
    "hydraulic_work",
    "plot_downhole",
    "solve_damping",
    "surface_card",
    "viscous_from_factor",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: m^3 per barrel.
BBL = 0.158987294928
DEFAULT_HARMONICS = 30
_METHODS = ("exact", "lumped", "fd")
#: Polished-rod strokes a pumping unit makes [in]: the smallest beam units stroke about
#: 16 in, the longest long-stroke units about 360 in.
STROKE_RANGE_IN = (12.0, 400.0)


@dataclass(frozen=True)
class DownholeCard:
    """Surface and pump cards over one stroke (SI), with the energy per stroke.

    Attributes
    ----------
    t : ndarray, shape (n + 1,)
        Uniform time grid over the closed period [s].
    surface_position, surface_load : ndarray
        The measured card on the grid [m], [N].
    pump_position, pump_load : ndarray
        Plunger position from the bottom of its stroke (offset by the surface
        card's minimum position) [m] and the effective pump load [N].
    period : float
        Stroke period [s].
    harmonics : int
        Harmonics used (``K``).
    method : str
        ``"exact"`` (damped wave equation) or ``"lumped"``.
    segments : int or None
        Segments per section for ``"lumped"``.
    damping : Damping
        The damping model and its values.
    buoyant_weight : float
        Rods in the fluid [N], taken off the mean load.
    surface_work, pump_work, damping_work : float
        Work per stroke [J]: polished rod, pump (card areas, harmonics 1..K),
        and the damping's dissipation computed from the field.
    position_unit, load_unit : str
        The card's units (for reports and plots).
    source : str
        The card's file.
    criterion : str
        How the damping was chosen.
    """

    t: FloatArray
    surface_position: FloatArray
    surface_load: FloatArray
    pump_position: FloatArray
    pump_load: FloatArray
    period: float
    harmonics: int
    method: str
    segments: int | None
    damping: Damping
    buoyant_weight: float
    surface_work: float
    pump_work: float
    damping_work: float
    position_unit: str = "m"
    load_unit: str = "N"
    source: str = "<card>"
    criterion: str = "given"
    notes: tuple[str, ...] = field(default=())
    #: The field's dimensionless damping factor ``D = 2 L c / (pi a)`` of a viscous
    #: damping (:func:`damping_factor`), None for the other models.
    damping_factor: float | None = None
    #: With separate upstroke and downstroke damping (``method="fd"``): the downstroke's
    #: viscous c [1/s] (``damping`` holds on the upstroke), else None.
    downstroke_c: float | None = None
    #: In a deviated well (:func:`deviated_card`): the Coulomb drag's work per stroke [J],
    #: the friction coefficient and the survey's file; else None.
    drag_work: float | None = None
    friction: float | None = None
    survey: str | None = None
    #: In a deviated well: the pump's true vertical depth [m] (the fluid column's height).
    tvd: float | None = None
    #: In a deviated well: the rod load at each taper's top over the stroke [N], shape
    #: (tapers, n) on the card's grid (open: without the closing sample), from the march
    #: with drag, the first the measured polished-rod load; None: Gibbs' solution gives
    #: them (:func:`ve_circuits.wells.rodloading.loads_at_depths`).
    taper_loads: FloatArray | None = None

    @property
    def energy_residual(self) -> float:
        """``(W_surface - W_pump - W_damping - W_drag)`` over the largest of the four
        (the surface work on a real card): rounding for Gibbs' method, the march's
        discretization for the finite differences (each term computed on its own)."""
        drag = self.drag_work or 0.0
        terms = (self.surface_work, self.pump_work, self.damping_work, drag)
        scale = max(abs(x) for x in terms)
        return (terms[0] - terms[1] - terms[2] - drag) / scale if scale > 0 else 0.0

    @property
    def balance_caveat(self) -> str:
        """What a deviated card's energy balance says when it closes worse than
        :data:`DRAG_BALANCE` (else ``""``): the drag, a step at each reversal, is cut to
        the card's harmonics, and the cut shows in the drag's work and the card.

        >>> from dataclasses import replace
        >>> from types import SimpleNamespace
        >>> from ve_circuits.wells.rodstring import rod_string
        >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
        >>> t = np.linspace(0, 10, 65)
        >>> card = SimpleNamespace(t=t, position=0.5 * (1 - np.cos(2 * np.pi * t / 10)),
        ...                        period=10.0, load=rods.buoyant_weight * np.ones(65))
        >>> dh = downhole_card(card, rods, damping=Damping("viscous", c=0.2), harmonics=5)
        >>> dh.balance_caveat  # no drag: nothing to say
        ''
        >>> off = replace(dh, drag_work=0.1 * dh.surface_work + 1.0)  # 10 % unbalanced
        >>> off.balance_caveat[:61]
        '; above 1e-03: the drag, a step at each reversal, is cut to 5'
        """
        if self.drag_work is None or abs(self.energy_residual) <= DRAG_BALANCE:
            return ""
        return (f"; above {DRAG_BALANCE:.0e}: the drag, a step at each reversal, is cut to "
                f"{self.harmonics} harmonics on the march while its work is the full law's: "
                f"give --harmonics {2 * self.harmonics} (or more) until the balance closes")

    @property
    def pump_stroke(self) -> float:
        """Gross plunger stroke [m]."""
        return float(np.ptp(self.pump_position))

    def load_levels(self) -> tuple[float, float]:
        """Lower and upper load plateaus [N]: medians of the pump loads below and
        above the middle of their range."""
        load = self.pump_load[:-1]
        mid = 0.5 * (load.max() + load.min())
        return median(load[load <= mid]), median(load[load > mid])

    @property
    def fluid_load(self) -> float:
        """Upper less lower load plateau of the pump card [N]."""
        lower, upper = self.load_levels()
        return upper - lower

    @property
    def net_pump_stroke(self) -> float:
        """Plunger travel from where the upstroke load first reaches half the fluid load
        to the top of the stroke [m] (the gross stroke less the load-transfer travel)."""
        x, f = self.pump_position[:-1], self.pump_load[:-1]
        lower, upper = self.load_levels()
        half = 0.5 * (lower + upper)
        i, top = int(np.argmin(x)), int(np.argmax(x))
        while i != top and f[i] < half:
            i = (i + 1) % x.size
        return float(x[top] - x[i])


# -- harmonics ---------------------------------------------------------------


def uniform_card(card: object) -> tuple[FloatArray, FloatArray, float]:
    """A card's ``(position, load, period)`` on uniform time samples (at least 8)."""
    t, x, f = (np.asarray(getattr(card, k), dtype=float) for k in ("t", "position", "load"))
    period = float(card.period)  # type: ignore[attr-defined]
    n = t.size - 1
    if n < 8:
        raise AnalysisError(f"{getattr(card, 'source', 'card')}: a card needs at least 8 "
                            f"samples per stroke, got {n}")
    grid = t[0] + period * np.arange(n) / n
    if np.max(np.abs(t[:-1] - grid)) <= 1e-9 * period:
        return x[:-1], f[:-1], period
    return (np.interp(grid, t, x, period=period), np.interp(grid, t, f, period=period),
            period)


def check_card_for_rods(card: object, rods: RodString) -> None:
    """Refuse a card that cannot be this string's polished-rod card (a unit mix-up).

    Two facts any surface card of a rod pump obeys: the polished-rod stroke is
    one a pumping unit makes (:data:`STROKE_RANGE_IN`), and the mean load is at
    least about the buoyant rod weight (the mean pump load is the surface mean
    less it, and a plunger does not push the rods up all stroke; 10 % is
    allowed).  Both fail when a unit is wrong (inches read as metres, lbf read
    as newtons, millimetres assumed to be inches) or the rods are not the well's.

    Raises
    ------
    CardError
        Naming the card (and the rods file), the numbers and the likely cause.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> t = np.linspace(0, 10, 65)
    >>> x = 1.27 * (1 - np.cos(2 * np.pi * t / 10))         # a 100 in stroke [m]
    >>> card = SimpleNamespace(t=t, position=x, load=np.full(65, 1.2 * rods.buoyant_weight),
    ...                        period=10.0, source="c.csv", position_unit="in",
    ...                        load_unit="lbf")
    >>> check_card_for_rods(card, rods)                      # plausible: passes
    >>> from ve_circuits.units import LBF
    >>> light = SimpleNamespace(**{**vars(card), "load": card.load / LBF})  # lbf read as N
    >>> try:
    ...     check_card_for_rods(light, rods)
    ... except ValueError as err:
    ...     print(str(err)[:34], "| below the buoyant weight:", "below the buoyant" in str(err))
    c.csv: error: the card's mean load | below the buoyant weight: True
    """
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS, CardError

    source = getattr(card, "source", "<card>")
    pu, lu = getattr(card, "position_unit", "m"), getattr(card, "load_unit", "N")
    px, pf = POSITION_UNITS.get(pu.lower(), 1.0), LOAD_UNITS.get(lu.lower(), 1.0)
    t = np.asarray(card.t, dtype=float)
    x = np.asarray(card.position, dtype=float)
    f = np.asarray(card.load, dtype=float)
    stroke = float(np.ptp(x))
    low, high = STROKE_RANGE_IN
    if not low * IN <= stroke <= high * IN:
        inches = "" if pu.lower() == "in" else f" ({stroke / IN:,.5g} in)"
        raise CardError(
            f"the polished-rod stroke is {stroke / px:,.5g} {pu}{inches}: "
            "not a stroke a pumping unit makes", source=source,
            expected=f"{low:g} to {high:g} in: is the position unit right (inches read as "
            "m, or mm assumed to be in?); give it with --position-unit")
    mean = float(np.sum((f[1:] + f[:-1]) * np.diff(t)) / (2 * (t[-1] - t[0])))
    weight = rods.buoyant_weight
    if mean < 0.9 * weight:
        raise CardError(
            f"the card's mean load {mean / pf:,.5g} {lu} is below the buoyant weight "
            f"{weight / pf:,.5g} {lu} of the rods in {rods.source}: the pump would push the "
            "rods up all stroke", source=source,
            expected="a mean load of at least about the buoyant rod weight: is the load unit "
            "right (lbf read as N?), give it with --load-unit; or are these the well's rods?")


def rod_chain(s: ComplexArray, rods: RodString, damping: Damping, method: str,
              segments: int | None) -> ComplexArray:
    """The rod string's transfer chain at the Laplace points ``s``: exact (wave) or
    lumped (``segments`` per section)."""
    if method == "exact":
        return string_chain(s, rods.sections, damping)
    if method == "lumped":
        if segments is None:
            raise AnalysisError("method 'lumped' needs segments (per section)")
        return ladder_chain(s, rods.sections, damping, segments=segments)
    raise AnalysisError(f"unknown method {method!r} (expected one of {', '.join(_METHODS)})")


def check_wells_call(function: str, card: object, rods: object, damping: object = None) -> None:
    """TypeError for a card, rods or damping of the wrong type (not an AttributeError)."""
    from ve_circuits.checks import check_attributes

    check_attributes(card, ("t", "position", "load", "period"), "card", function,
                     "a Card (from wells.cards.read_card) or an object with t, position, "
                     "load and period")
    check_attributes(rods, ("sections", "buoyant_weight"), "rods", function,
                     "a RodString (from wells.rodstring.read_rods or rod_string)")
    if damping is not None and not isinstance(damping, Damping):
        raise TypeError(f"{function}: damping must be a wells.line.Damping (e.g. from "
                        f"parse_damping('viscous:c=0.4')), got {type(damping).__name__}")


def _check_harmonics(harmonics: int, n: int) -> int:
    from ve_circuits.budget import check_count

    top = (n - 1) // 2
    if isinstance(harmonics, bool) or not isinstance(harmonics, numbers.Integral) \
            or harmonics < 1:
        raise AnalysisError(f"harmonics must be a positive integer, got {harmonics!r}")
    harmonics = int(harmonics)
    # priced before the transforms: harmonics x samples complex values per chain product
    check_count("harmonics", harmonics, detail="downhole")
    check_count("harmonic_work", harmonics * n,
                detail=f"{harmonics:,} harmonics x {n:,} samples")
    if harmonics > top:
        raise AnalysisError(f"{harmonics} harmonics need at least {2 * harmonics + 1} "
                            f"samples per stroke; the card has {n} (at most {top})")
    return harmonics


def _work(period: float, omega: FloatArray, u: ComplexArray, f: ComplexArray) -> FloatArray:
    """Work per stroke ``int F du`` from the harmonics (Parseval), one per row of ``u``."""
    return period * 2 * np.sum(np.real(f * np.conj(1j * omega * u)), axis=-1)


def _sinhc(x: FloatArray) -> FloatArray:
    """``sinh(x) / x`` (real), exact at 0."""
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    return np.where(small, 1 + x * x / 6, np.sinh(safe) / safe)


def _sinc(x: FloatArray) -> FloatArray:
    """``sin(x) / x`` (real, not normalised), exact at 0."""
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    return np.where(small, 1 - x * x / 6, np.sin(safe) / safe)


def _sinh_minus_sin(a: FloatArray, b: FloatArray) -> FloatArray:
    """``(sinhc(2a) - sinc(2b)) / (a^2 + b^2)`` without the cancellation near 0.

    The series ``sum_n 4^n / (2n+1)! (A^n - (-B)^n) / (A + B)`` (``A = a^2``,
    ``B = b^2``; the quotient is ``e_n = A e_(n-1) + (-B)^(n-1)``, ``e_1 = 1``) for
    ``a^2 + b^2 < 1``, where 14 terms leave less than 1e-22; the quotient itself above.
    """
    big, small = a * a, b * b
    r2 = big + small
    direct = (_sinhc(2 * a) - _sinc(2 * b)) / np.where(r2 < 1, 1.0, r2)
    series = np.zeros_like(r2)
    e, power, fact = np.ones_like(r2), np.ones_like(r2), 1.0
    for n in range(1, 15):
        fact *= (2 * n) * (2 * n + 1)
        series += 4.0**n / fact * e
        power = -small * power
        e = big * e + power
    return np.where(r2 < 1, series, direct)


@dataclass(frozen=True)
class _Harmonics:
    """What a rod string and damping give at a set of harmonics: the chain matrix and,
    per section from the bottom up, its chain matrix and the dissipation's weights."""

    omega: FloatArray
    chain: ComplexArray
    sections: tuple[tuple[ComplexArray, ComplexArray, ComplexArray, ComplexArray], ...]


def _section_weights(sec: object, damping: Damping, omega: FloatArray
                     ) -> tuple[ComplexArray, ComplexArray, ComplexArray]:
    """Weights ``(w_uu, w_tt, w_ut)`` of the dissipated power of one uniform section.

    With ``U, T`` the displacement and tension at the section's lower end, the
    field is ``u(y) = U ch(g y) + Q sh(g y) / g``, ``u'(y) = U g sh(g y) + Q ch(g y)``
    (``Q = T / (A E f)``, ``y`` up from the lower end), and the power
    ``int_0^L rho A c w^2 |u|^2 + A E w Im f |u'|^2 dy`` is
    ``w_uu |U|^2 + w_tt |T|^2 + 2 Re(U conj(T) w_ut)`` in closed form: with
    ``g = alpha + i beta``, ``a = alpha L``, ``b = beta L``,
    ``int |ch|^2 = L (sinhc 2a + sinc 2b) / 2``,
    ``int |sh / g|^2 = L^3 (sinhc 2a - sinc 2b) / (2 (a^2 + b^2))``,
    ``int ch conj(sh) = L^2 (alpha sinhc(a)^2 - i beta sinc(b)^2) / 2``.
    """
    s = 1j * omega
    f = damping.modulus_factor(s)
    c = damping.frame()
    inertia = sec.density * sec.area * (s * s + c * s)  # type: ignore[attr-defined]
    stiff = sec.area * sec.modulus * f  # type: ignore[attr-defined]
    gam = np.sqrt(inertia / stiff)
    length = sec.length  # type: ignore[attr-defined]
    a, b = gam.real * length, gam.imag * length
    i_cc = 0.5 * length * (_sinhc(2 * a) + _sinc(2 * b))
    i_ss = 0.5 * length**3 * _sinh_minus_sin(a, b)
    i_cs = 0.5 * length**2 * (gam.real * _sinhc(a) ** 2 - 1j * gam.imag * _sinc(b) ** 2)
    mass_w = sec.density * sec.area * c * omega**2  # type: ignore[attr-defined]
    strain_w = sec.area * sec.modulus * omega * np.imag(f)  # type: ignore[attr-defined]
    w_uu = mass_w * i_cc + strain_w * np.abs(gam) ** 4 * i_ss
    w_tt = (mass_w * i_ss + strain_w * i_cc) / np.abs(stiff) ** 2
    w_ut = (mass_w * i_cs / np.conj(gam) + strain_w * gam * np.conj(i_cs)) / np.conj(stiff)
    return w_uu, w_tt, w_ut


def _harmonics(rods: RodString, damping: Damping, method: str, segments: int | None,
               period: float, k: int) -> _Harmonics:
    """The chain matrices (and the exact line's dissipation weights) once per rod string,
    damping, period and harmonic count (cached; a rods object that cannot be hashed is
    computed afresh each time)."""
    try:
        hash(rods)
    except TypeError:
        return _harmonics_of(rods, damping, method, segments, period, k)
    return _cached_harmonics(rods, damping, method, segments, period, k)


def _harmonics_of(rods: RodString, damping: Damping, method: str, segments: int | None,
                  period: float, k: int) -> _Harmonics:
    """What :func:`_harmonics` returns, computed; the arrays are read-only (the cache
    shares them)."""
    omega = 2 * math.pi * np.arange(1, k + 1) / period
    s = 1j * omega
    chain = rod_chain(s, rods, damping, method, segments)
    parts = []
    if method == "exact":
        for sec in reversed(rods.sections):
            m = rod_chain(s, RodString((sec,), rods.fluid_sg), damping, "exact", None)
            parts.append((m, *_section_weights(sec, damping, omega)))
    for arr in (omega, chain, *(a for p in parts for a in p)):
        arr.flags.writeable = False
    return _Harmonics(omega, chain, tuple(parts))  # type: ignore[arg-type]


_cached_harmonics = functools.lru_cache(maxsize=64)(_harmonics_of)


def _field_dissipation(h: _Harmonics, ub: ComplexArray, tb: ComplexArray) -> FloatArray:
    """Dissipated power summed over harmonics of the exact line, from the bottom up, in
    closed form section by section (:func:`_section_weights`); one value per row."""
    total = np.zeros(ub.shape[:-1])
    for m, w_uu, w_tt, w_ut in h.sections:
        total += np.sum(w_uu * np.abs(ub) ** 2 + w_tt * np.abs(tb) ** 2
                        + 2 * np.real(ub * np.conj(tb) * w_ut), axis=-1)
        ub, tb = m[:, 0, 0] * ub + m[:, 0, 1] * tb, m[:, 1, 0] * ub + m[:, 1, 1] * tb
    return 2 * total


def _ladder_dissipation(rods: RodString, damping: Damping, omega: FloatArray,
                        ub: ComplexArray, tb: ComplexArray, segments: int) -> FloatArray:
    """Dissipated power of the lumped ladder's dashpots, from the bottom up (per row)."""
    s = 1j * omega
    f = damping.modulus_factor(s)
    c = damping.frame()
    total = np.zeros(ub.shape)
    for sec in reversed(rods.sections):
        h = sec.length / segments
        m, k = sec.density * sec.area * h, sec.modulus * sec.area / h
        for _ in range(segments):
            total += 0.5 * m * c * omega**2 * np.abs(ub) ** 2
            tb = tb + 0.5 * m * (s * s + c * s) * ub
            du = tb / (k * f)
            total += k * omega * np.imag(f) * np.abs(du) ** 2
            ub = ub + du
            total += 0.5 * m * c * omega**2 * np.abs(ub) ** 2
            tb = tb + 0.5 * m * (s * s + c * s) * ub
    return 2 * np.sum(total, axis=-1)


# -- the downhole card ------------------------------------------------------------


def downhole_card(card: object, rods: RodString, *, damping: Damping,
                  harmonics: int = DEFAULT_HARMONICS, method: str = "exact",
                  segments: int | None = None, criterion: str = "given",
                  downstroke_c: float | None = None) -> DownholeCard:
    """The pump card from a surface card (Gibbs' method, harmonic by harmonic).

    Parameters
    ----------
    card : a :class:`~ve_circuits.wells.cards.Card` (``t``, ``position``,
        ``load``, ``period``; SI), e.g. from ``read_card``.
    rods : the rod string (:func:`~ve_circuits.wells.rodstring.read_rods`).
    damping : the damping model and values.
    harmonics : harmonics ``K`` of the stroke frequency used (default 30,
        stated in the report); the rest of the card's spectrum is dropped.
    method : ``"exact"`` (damped wave equation), ``"lumped"`` (the ladder
        of ``segments`` cells per section), or ``"fd"``: Everitt and Jennings'
        finite differences (:mod:`ve_circuits.wells.fd`, viscous damping only).

    Raises
    ------
    AnalysisError
        For a card of fewer than 8 samples, more harmonics than it holds, an
        unknown method, or an inverse chain matrix that overflows.

    Examples
    --------
    A card that is only the buoyant rod weight gives a pump card at zero load:

    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> t = np.linspace(0, 10, 65)
    >>> card = SimpleNamespace(t=t, position=np.zeros(65), period=10.0,
    ...                        load=np.full(65, rods.buoyant_weight))
    >>> dh = downhole_card(card, rods, damping=Damping("viscous", c=0.2), harmonics=5)
    >>> float(np.max(np.abs(dh.pump_load))) < 1e-9
    True
    """
    check_wells_call("downhole_card", card, rods, damping)
    if method == "fd":
        return _fd_card(card, rods, damping, harmonics, criterion, downstroke_c)
    if downstroke_c is not None:
        raise AnalysisError("separate upstroke and downstroke damping is for the "
                            "finite-difference method (method 'fd'): Gibbs' harmonics need "
                            "one damping over the stroke")
    return downhole_cards([card], rods, damping=damping, harmonics=harmonics, method=method,
                          segments=segments, criterion=criterion)[0]


def downhole_cards(cards: Sequence[object], rods: RodString, *, damping: Damping,
                   harmonics: int = DEFAULT_HARMONICS, method: str = "exact",
                   segments: int | None = None, criterion: str = "given"
                   ) -> list[DownholeCard]:
    """The pump cards of many surface cards on one rod string, as a batch.

    The same result card by card as :func:`downhole_card` (which calls this),
    faster for a batch: the chain matrices and the dissipation's weights are
    computed once per rod string, damping, period and harmonic count (and
    cached), the cards of one length and period go through one FFT, and the
    damping's dissipation is a closed form per uniform section
    (:func:`_section_weights`) rather than a quadrature.  ``method="fd"`` is
    taken card by card.

    Raises
    ------
    AnalysisError
        As :func:`downhole_card`, naming the card.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([("7/8", 4000)], units="oilfield", fluid_sg=1.0)
    >>> t = np.linspace(0, 10, 65)
    >>> th = 2 * np.pi * t / 10
    >>> cards = [SimpleNamespace(t=t, position=0.5 * (1 - np.cos(th)), period=10.0,
    ...                          load=rods.buoyant_weight * (w + 0.2 * np.sin(th + 1)))
    ...          for w in (1.0, 1.5)]
    >>> dhs = downhole_cards(cards, rods, damping=Damping("viscous", c=0.2), harmonics=5)
    >>> [abs(dh.energy_residual) < 1e-12 for dh in dhs]
    [True, True]
    """
    for c in cards:
        check_wells_call("downhole_cards", c, rods, damping)
    if method == "fd":
        return [_fd_card(c, rods, damping, harmonics, criterion) for c in cards]
    if method not in _METHODS:
        raise AnalysisError(f"unknown method {method!r} (expected one of "
                            f"{', '.join(_METHODS)})")
    groups: dict[tuple[int, float], list[int]] = {}
    uniform = [uniform_card(c) for c in cards]
    for i, (x, _, period) in enumerate(uniform):
        groups.setdefault((x.size, period), []).append(i)
    out: list[DownholeCard | None] = [None] * len(uniform)
    for (n, period), index in groups.items():
        k = _check_harmonics(harmonics, n)
        h = _harmonics(rods, damping, method, segments, period, k)
        x = np.array([uniform[i][0] for i in index])
        f = np.array([uniform[i][1] for i in index])
        for i, dh in zip(index, _batch(x, f, period, h, rods, damping, method, segments,
                                       [cards[i] for i in index], criterion), strict=True):
            out[i] = dh
    return out  # type: ignore[return-value]


def _batch(x: FloatArray, f: FloatArray, period: float, h: _Harmonics, rods: RodString,
           damping: Damping, method: str, segments: int | None, cards: list[object],
           criterion: str) -> list[DownholeCard]:
    """Cards of one length and period, as rows of ``x`` and ``f``."""
    n, k, m = x.shape[1], h.omega.size, h.chain
    ux, fx = np.fft.rfft(x, axis=1) / n, np.fft.rfft(f, axis=1) / n
    u0, f0 = ux[:, 1:k + 1], fx[:, 1:k + 1]
    ub = m[:, 1, 1] * u0 - m[:, 0, 1] * f0
    fb = -m[:, 1, 0] * u0 + m[:, 0, 0] * f0
    bad = ~(np.all(np.isfinite(ub), axis=1) & np.all(np.isfinite(fb), axis=1))
    if np.any(bad):
        where = getattr(cards[int(np.argmax(bad))], "source", "<card>")
        raise AnalysisError(f"{where}: the inverse chain matrix overflows at {k} harmonics "
                            f"with damping {damping.describe()}: use fewer harmonics")
    w_s, w_p = _work(period, h.omega, u0, f0), _work(period, h.omega, ub, fb)
    w_d = period * (_field_dissipation(h, ub, fb) if method == "exact"
                    else _ladder_dissipation(rods, damping, h.omega, ub, fb, segments or 1))
    spec_u = np.zeros((x.shape[0], n // 2 + 1), dtype=complex)
    spec_f = np.zeros_like(spec_u)
    spec_u[:, 1:k + 1], spec_f[:, 1:k + 1] = ub, fb
    weight = rods.buoyant_weight
    spec_f[:, 0] = fx[:, 0] - weight
    pump_x = np.fft.irfft(spec_u * n, n, axis=1)
    pump_x += (x.min(axis=1) - pump_x.min(axis=1))[:, None]
    pump_f = np.fft.irfft(spec_f * n, n, axis=1)
    finite = (np.all(np.isfinite(pump_x), axis=1) & np.all(np.isfinite(pump_f), axis=1)
              & np.isfinite(w_s) & np.isfinite(w_p) & np.isfinite(w_d))
    if not np.all(finite):
        where = getattr(cards[int(np.argmin(finite))], "source", "the card")
        raise NumericalError(f"{where}: the pump card is not finite (its loads or positions "
                             "overflow floating point through the rod model); check the "
                             "card's units")
    closed = [np.concatenate([a, a[:, :1]], axis=1) for a in (x, f, pump_x, pump_f)]
    t = np.arange(n + 1) * period / n
    factor = damping_factor(damping.c, rods) if damping.model == "viscous" else None
    seg = segments if method == "lumped" else None
    return [DownholeCard(t.copy(), closed[0][j], closed[1][j], closed[2][j], closed[3][j],
                         period, k, method, seg, damping, weight,
                         float(w_s[j]), float(w_p[j]), float(w_d[j]),
                         getattr(card, "position_unit", "m"), getattr(card, "load_unit", "N"),
                         getattr(card, "source", "<card>"), criterion,
                         damping_factor=factor)
            for j, card in enumerate(cards)]


def _fd_card(card: object, rods: RodString, damping: Damping, harmonics: int,
             criterion: str, downstroke_c: float | None = None) -> DownholeCard:
    """The downhole card by Everitt and Jennings' finite differences
    (:mod:`ve_circuits.wells.fd`); the damping's work from the march itself."""
    from ve_circuits.wells.fd import fd_pump_card

    if damping.model not in ("viscous", "none"):
        raise AnalysisError(f"the finite-difference method takes viscous damping (or none), "
                            f"not {damping.model}: use Gibbs' method for the other models")
    c = damping.c if damping.model == "viscous" else 0.0
    x, f, period = uniform_card(card)
    k = _check_harmonics(harmonics, x.size)
    if downstroke_c is not None and not (math.isfinite(downstroke_c) and downstroke_c >= 0):
        raise AnalysisError(f"the downstroke damping must be >= 0 1/s, got {downstroke_c!r}")
    march = fd_pump_card(x, f, period, rods, c=c, harmonics=k, c_down=downstroke_c)
    pump_x = march.position - march.position.min() + x.min()
    pump_f = march.tension + float(np.mean(f)) - rods.buoyant_weight

    def close(a: FloatArray) -> FloatArray:
        return np.append(a, a[0])

    def loop(pos: FloatArray, load: FloatArray) -> float:
        pos, load = close(pos), close(load)
        return float(np.sum(0.5 * (load[1:] + load[:-1]) * np.diff(pos)))

    w_s, w_p = loop(x, f), loop(pump_x, pump_f)
    t = np.arange(x.size + 1) * period / x.size
    return DownholeCard(t, close(x), close(f), close(pump_x), close(pump_f), period, k, "fd",
                        None, damping, rods.buoyant_weight, w_s, w_p, march.damping_work,
                        getattr(card, "position_unit", "m"), getattr(card, "load_unit", "N"),
                        getattr(card, "source", "<card>"), criterion,
                        damping_factor=damping_factor(c, rods) if c > 0 else None,
                        downstroke_c=downstroke_c)


#: The downhole method for deviated wells, as the report states it.
#: A deviated card's energy balance (surface = pump + damping + drag) closes to the
#: march's discretization (~1e-4) when the drag's harmonics suffice; past this the report
#: says what the cut to harmonics costs (:attr:`DownholeCard.balance_caveat`)
DRAG_BALANCE = 1e-3

DEVIATED_METHOD = ("Everitt-Jennings finite differences in depth with Coulomb drag: mu times "
                   "the soft-string side force per length (the tension at that depth and time: "
                   "static less the axial weight above, plus the march's own, from the step "
                   "above), against the rod velocity, reduced at each depth to its mean and "
                   "the card's harmonics; the axial buoyant weight along the hole taken off "
                   "the mean load")


def deviated_card(card: object, rods: RodString, *, damping: Damping, survey: object,
                  friction: float, harmonics: int = DEFAULT_HARMONICS,
                  criterion: str = "given") -> DownholeCard:
    """The pump card of a deviated well: :data:`DEVIATED_METHOD`
    (:func:`ve_circuits.wells.fd.fd_drag_card`), with the drag's work per stroke.

    The damping's work is computed on the march (:mod:`ve_circuits.wells.fd`), so the
    card's energy balance (surface = pump + damping + drag) is a check of the march.
    A vertical survey with ``friction = 0`` gives the ``method="fd"`` card to rounding.

    Raises
    ------
    AnalysisError
        A damping other than viscous (or none), a friction coefficient outside 0..1, a
        survey that does not cover the rods from the surface, or as :func:`downhole_card`.
    """
    from ve_circuits.wells.fd import fd_drag_card
    from ve_circuits.wells.survey import tvd_at

    check_wells_call("deviated_card", card, rods, damping)
    if damping.model not in ("viscous", "none"):
        raise AnalysisError(f"the deviated-well method (finite differences) takes viscous "
                            f"damping (or none), not {damping.model}")
    if not (isinstance(friction, float | int) and math.isfinite(friction)
            and 0 <= friction <= 1):
        raise AnalysisError(f"the friction coefficient must be within 0..1 (rods on tubing "
                            f"0.05-0.4), got {friction!r}")
    if survey.md[0] > 1e-9 * rods.length or survey.md[-1] < rods.length * (1 - 1e-9):
        raise AnalysisError(f"{survey.source}: the survey covers MD {survey.md[0]:.1f} to "
                            f"{survey.md[-1]:.1f} m; it must run from the surface to the pump "
                            f"({rods.length:.1f} m)")
    c = damping.c if damping.model == "viscous" else 0.0
    x, f, period = uniform_card(card)
    k = _check_harmonics(harmonics, x.size)
    r = fd_drag_card(x, f, period, rods, c=c, harmonics=k, survey=survey, mu=friction)
    pump_x = r.position - r.position.min() + x.min()
    pump_f = r.tension + float(np.mean(f)) - r.axial_weight

    def loop(pos: FloatArray, load: FloatArray) -> float:
        pos, load = np.append(pos, pos[0]), np.append(load, load[0])
        return float(np.sum(0.5 * (load[1:] + load[:-1]) * np.diff(pos)))

    w_s, w_p = loop(x, f), loop(pump_x, pump_f)
    t = np.arange(x.size + 1) * period / x.size
    # each taper's top: its tension harmonics on the march, and the statics down the hole
    tops = np.array([top + float(np.mean(f)) - axial
                     for top, axial in zip(r.tops, r.axial_tops, strict=True)])
    tops[0] = f  # the top taper's top: the measured polished-rod load itself
    return DownholeCard(t, np.append(x, x[0]), np.append(f, f[0]), np.append(pump_x, pump_x[0]),
                        np.append(pump_f, pump_f[0]), period, k, "fd-drag", None, damping,
                        r.axial_weight, w_s, w_p, r.damping_work,
                        getattr(card, "position_unit", "m"), getattr(card, "load_unit", "N"),
                        getattr(card, "source", "<card>"), criterion,
                        damping_factor=damping_factor(c, rods) if c > 0 else None,
                        drag_work=r.drag_work, friction=float(friction),
                        survey=getattr(survey, "source", "<survey>"),
                        tvd=tvd_at(survey, rods.length), taper_loads=tops)


def surface_card(t: FloatArray, surface_position: FloatArray, pump_load: FloatArray, *,
                 period: float, rods: RodString, damping: Damping, method: str = "exact",
                 segments: int | None = None,
                 harmonics: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Forward problem: the polished-rod load and the pump position over one stroke.

    The polished rod follows ``surface_position`` (a displacement source) and
    the plunger carries ``pump_load`` (effective load, N); the first
    ``harmonics`` harmonics of the uniform grid ``t`` (one open period,
    ``t[i] = i T / n``) are kept (default all below the Nyquist frequency; a
    lumped ladder is only meaningful below its cut-off ``2 c / h``).
    Returns ``(surface_load, pump_position)`` on the same grid, the load with
    the buoyant rod weight added; the pump position's mean follows the
    surface position's (statics not modelled).
    """
    x = np.asarray(surface_position, dtype=float)
    fp = np.asarray(pump_load, dtype=float)
    n = x.size
    if np.asarray(t).size != n or fp.size != n:
        raise AnalysisError("t, surface_position and pump_load need the same length")
    k = (n - 1) // 2 if harmonics is None else _check_harmonics(harmonics, n)
    omega = 2 * math.pi * np.arange(1, k + 1) / period
    m = rod_chain(1j * omega, rods, damping, method, segments)
    ux, fx = np.fft.rfft(x) / n, np.fft.rfft(fp) / n
    u0, fb = ux[1:k + 1], fx[1:k + 1]
    ub = (u0 - m[:, 0, 1] * fb) / m[:, 0, 0]
    f0 = m[:, 1, 0] * ub + m[:, 1, 1] * fb
    spec_f = np.zeros(n // 2 + 1, dtype=complex)
    spec_u = np.zeros_like(spec_f)
    spec_f[0], spec_u[0] = fx[0] + rods.buoyant_weight, ux[0]
    spec_f[1:k + 1], spec_u[1:k + 1] = f0, ub
    return np.fft.irfft(spec_f * n, n), np.fft.irfft(spec_u * n, n)


# -- the dimensionless damping factor ------------------------------------------


def damping_factor(c: float, rods: RodString) -> float:
    """The field's dimensionless damping factor ``D = 2 L c / (pi a)`` of a viscous ``c`` [1/s].

    From ``c = pi a D / (2 L)`` (Gibbs' damping per unit mass written against the
    string's first free-end mode ``pi a / (2 L)``: ``D`` is the fraction of critical
    damping of that mode).  ``L`` the string's length, ``a = L / t`` its mean wave speed
    (``t`` the wave's travel time top to pump).  Typical 0.05-0.3.

    >>> from ve_circuits.wells.rodstring import rod_string
    >>> rods = rod_string([(0.0254, 1000.0)], units="si", fluid_sg=0.0)
    >>> a = rods.sections[0].wave_speed
    >>> round(damping_factor(math.pi * a * 0.1 / 2000.0, rods), 12)
    0.1
    """
    length = rods.length
    speed = length / rods.travel_time()
    return 2 * length * c / (math.pi * speed)


def viscous_from_factor(factor: float, rods: RodString) -> float:
    """The viscous ``c = pi a D / (2 L)`` [1/s] of a damping factor ``D`` (see
    :func:`damping_factor`)."""
    if not (math.isfinite(factor) and factor > 0):
        raise AnalysisError(f"the damping factor must be a positive number, got {factor!r}")
    return math.pi * (rods.length / rods.travel_time()) * factor / (2 * rods.length)


# -- damping from the production ----------------------------------------------


def hydraulic_work(*, production_bbl_d: float, pump_depth: float, fluid_sg: float,
                   period: float) -> float:
    """Hydraulic work per stroke [J]: ``rho_w sg g H q T`` (``H`` the net lift [m]).

    >>> round(hydraulic_work(production_bbl_d=100, pump_depth=1500, fluid_sg=1.0,
    ...                      period=10.0))
    27041
    """
    for name, value in (("production", production_bbl_d), ("pump depth", pump_depth),
                        ("fluid sg", fluid_sg), ("period", period)):
        if not (math.isfinite(value) and value > 0):
            raise AnalysisError(f"{name} must be a positive number, got {value!r}")
    q = production_bbl_d * BBL / 86400.0
    return WATER * fluid_sg * G * pump_depth * q * period


def solve_damping(card: object, rods: RodString, *, target_work: float,
                  harmonics: int = DEFAULT_HARMONICS, method: str = "exact",
                  segments: int | None = None) -> DownholeCard:
    """The viscous damping ``c`` whose pump card area equals ``target_work`` [J].

    Gibbs' criterion: the damping dissipates the difference between the
    polished-rod work and the hydraulic work.  Searched on ``1e-4 .. 20`` 1/s
    (brentq on ``log c``); raises :class:`AnalysisError` if no ``c`` there does.
    """
    from scipy.optimize import brentq

    def card_for(logc: float) -> DownholeCard:
        return downhole_card(card, rods, damping=Damping("viscous", c=math.exp(logc)),
                             harmonics=harmonics, method=method, segments=segments)

    lo, hi = math.log(1e-4), math.log(20.0)
    g_lo, g_hi = card_for(lo).pump_work - target_work, card_for(hi).pump_work - target_work
    if g_lo * g_hi > 0:
        surface = card_for(lo).surface_work
        raise AnalysisError(
            f"no viscous damping 1e-4..20 1/s gives a pump card area of {target_work:.6g} J "
            f"per stroke (the surface card's is {surface:.6g} J; pump card area "
            f"{g_lo + target_work:.6g} J at c = 1e-4, {g_hi + target_work:.6g} J at c = 20): "
            "check the production, pump depth and fluid gravity")
    logc = brentq(lambda v: card_for(v).pump_work - target_work, lo, hi, xtol=1e-10,
                  rtol=1e-12)
    result = card_for(logc)
    return DownholeCard(**{**result.__dict__, "criterion":
                           f"found: pump card area = hydraulic work {target_work:.6g} J "
                           "per stroke, Gibbs' criterion"})


# -- report and plot -------------------------------------------------------------


def _units(card: DownholeCard) -> tuple[float, float]:
    from ve_circuits.wells.cards import LOAD_UNITS, POSITION_UNITS

    return (POSITION_UNITS.get(card.position_unit.lower(), 1.0),
            LOAD_UNITS.get(card.load_unit.lower(), 1.0))


def downhole_report(card: DownholeCard) -> str:
    """The downhole card's figures in the card's units (and J for energy).

    Examples
    --------
    >>> from pathlib import Path
    >>> import ve_circuits
    >>> from ve_circuits.wells.cards import read_card
    >>> from ve_circuits.wells.rodstring import read_rods
    >>> data = Path(ve_circuits.__file__).parents[1] / "netlists" / "data"
    >>> card = read_card(data / "cards" / "rodstring_20seg.csv")
    >>> rods = read_rods(data / "rods" / "rodstring_20seg.toml")
    >>> dh = downhole_card(card, rods, damping=Damping("viscous", c=0.4))
    >>> print(downhole_report(dh).splitlines()[7])
      fluid load : 3,729.55 lbf (upper 3,745.78 less lower 16.2379 lbf plateau)
    """
    px, pf = _units(card)
    pu, lu = card.position_unit, card.load_unit
    lower, upper = card.load_levels()
    how = {"exact": "Gibbs, exact damped wave equation",
           "fd": "Everitt-Jennings finite differences in depth (damping work: surface less "
                 "pump card area)",
           "fd-drag": f"deviated well ({card.survey}, friction coefficient "
                      f"{card.friction}): {DEVIATED_METHOD}"}.get(
        card.method, f"Gibbs, lumped ladder, {card.segments} segments per section")

    def work(j: float) -> str:
        return f"{j / (px * pf):,.6g} {lu}*{pu} ({j:,.6g} J)"

    lines = [
        f"downhole card of {card.source} ({60 / card.period:.4g} SPM, "
        f"{card.t.size - 1} samples/stroke)",
        f"  method     : {how}, {card.harmonics} harmonics",
        f"  damping    : {card.damping.describe()} ({card.criterion})",
        *([f"               damping factor D = {card.damping_factor:.4g} (c = pi a D / (2 L), "
           "a = L / wave travel time; field range 0.05-0.3)"]
          if card.damping_factor is not None else []),
        *([f"               on the upstroke; downstroke c = {card.downstroke_c:.4g} 1/s "
           f"(D = {card.damping_factor * card.downstroke_c / card.damping.c:.4g}), the string "
           "switching with the polished rod's direction"]
          if card.downstroke_c is not None and card.damping_factor else []),
        f"  rod weight : buoyant {card.buoyant_weight / pf:,.6g} {lu} "
        f"{'along the hole ' if card.drag_work is not None else ''}taken off the mean "
        "load (pump load is the effective plunger load)",
        f"  pump stroke: {card.pump_stroke / px:.4g} {pu} gross, "
        f"{card.net_pump_stroke / px:.4g} {pu} net (upstroke travel above half the fluid load)",
        f"  pump load  : peak {card.pump_load.max() / pf:,.6g} {lu}, "
        f"min {card.pump_load.min() / pf:,.6g} {lu}",
        f"  fluid load : {card.fluid_load / pf:,.6g} {lu} (upper {upper / pf:,.6g} less lower "
        f"{lower / pf:,.6g} {lu} plateau)",
        f"  work/stroke: surface {work(card.surface_work)}, pump {work(card.pump_work)}",
        f"               damping {work(card.damping_work)}; balance closes to "
        f"{card.energy_residual:.1e} of the largest term{card.balance_caveat}",
        *([f"  drag/stroke: {work(card.drag_work)} (Coulomb drag on the tubing, on the march "
           "as the damping)"]
          if card.drag_work is not None else []),
    ]
    return "\n".join(lines)


def plot_downhole(card: DownholeCard, *, ax=None, title: str | None = None):
    """Surface and pump cards together, in the card's units; returns the axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.5))
    px, pf = _units(card)
    ax.plot(card.surface_position / px, card.surface_load / pf, color="C0", lw=1.6,
            label="surface (polished rod)")
    ax.plot(card.pump_position / px, card.pump_load / pf, color="C3", lw=1.6,
            label=f"pump ({card.method}, {card.harmonics} harmonics)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(f"position [{card.position_unit}]")
    ax.set_ylabel(f"load [{card.load_unit}]")
    from ve_circuits.wells.survey import hole_label

    hole = "" if card.survey is None else "\n" + hole_label(card.survey, card.tvd,
                                                            card.friction, card.drag_work)
    ax.set_title(title or f"{card.source}: {card.damping.describe()}{hole}", fontsize=10)
    ax.grid(True, alpha=0.3)
    low, high = ax.get_ylim()  # headroom: the legend above the cards, not on them
    ax.set_ylim(low, high + 0.15 * (high - low))
    ax.legend(loc="upper center", ncol=2, fontsize=9)
    return ax
