"""The energy balance of a netlist with smooth nonlinear elements (``simulate --energy``).

Over a run of the smooth engine (:func:`~ve_circuits.timedomain.netsmooth.simulate_smooth`),
each term on its own:

* **stored**, in closed form at each time: a mass ``m v^2 / 2``, a linear spring ``f^2 /
  (2 k)``, a compliance ``C p^2 / 2``, an inertance ``I q^2 / 2``; a nonlinear spring its
  potential ``E(e) - E(0)``, ``E = int f de`` (a polynomial's by its terms, a table's from
  the PCHIP cubics and their straight ends); a gas chamber the work done on its gas,
  ``int p dw`` (gauge ``p``, volume taken in ``w``: ``P0a V0 ln(V0 / (V0 - w)) - atm w``
  isothermal, ``P0a V0^n ((V0 - w)^(1-n) - V0^(1-n)) / (n - 1) - atm w`` else, ``P0a`` the
  absolute start pressure);
* **dissipated**, integrated over time: a dashpot ``c w^2``, a resistance ``dp^2 / R``, a
  nonlinear dashpot ``f w``, an orifice ``Q dp``;
* **work** of each source, integrated over time: a force ``F v(a,b)``, a velocity source
  ``U f(V)``, a flow ``Q p(a,b)``, a pressure source ``P q(P)``.  A plunger stores and
  loses nothing.

The integrals over time are taken by the three-point rule (each step from the quadratic
through it and a neighbour: third order in the step) on the output grid with
:data:`SUBSTEPS` equal steps inside each of its steps (the integrator's dense output
there: its steps are its own), so the balance ``work = stored - stored(0) +
dissipated`` closes to that quadrature's error (``SUBSTEPS^3`` times smaller than on
the output grid alone) plus the integrator's; its residual is reported, relative to
the largest energy of the run, on the output grid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.elements import Domain, Role
from ve_circuits.netlist.parser import FRAME, Element, Netlist
from ve_circuits.units import STANDARD_ATMOSPHERE

__all__ = ["CLOSES", "SUBSTEPS", "SmoothEnergy", "cumulative_integral",
           "simulate_smooth_energy"]

CLOSES = 1e-4  #: a balance whose residual is larger (of the largest energy) does not close
#: Equal steps inside each output step for the balance's time integrals (module notes):
#: a stiff spring's power on the default grid of 1,000 steps took 4e-4 to 6e-4 of the
#: largest energy off the balance by the quadrature alone; 4 take it 64 times lower
#: (fewer where the output times would pass 1e7: the method line says how many).
SUBSTEPS = 4


@dataclass(frozen=True)
class SmoothEnergy:
    """Energies [J] on the grid ``t``: ``work``, ``stored`` and ``dissipated`` by element
    name, ``residual`` (work less stored change less dissipated less taken) and
    ``relative`` (its largest size over the largest energy of the run); ``method`` says
    how they were got.  The friction engine's balance has the same form: its ``taken``
    is the energy into each friction (dissipated) and stop (stored in the contact plus
    dissipated), and ``advice`` what a balance that does not close means there."""

    t: np.ndarray
    work: dict[str, np.ndarray]
    stored: dict[str, np.ndarray]
    dissipated: dict[str, np.ndarray]
    residual: np.ndarray
    relative: float
    method: str
    taken: dict[str, np.ndarray] = field(default_factory=dict)
    advice: str = "the output grid is too coarse for its quadrature, or a source jumps: a " \
        "smaller --dt"

    def report(self) -> str:
        """The balance over the run, one term a line."""
        lines = [f"energy balance over 0..{self.t[-1]:g} s [J] ({self.method}):"]
        lines += [f"  work of {k}: {v[-1]:.9g}" for k, v in self.work.items()]
        lines += [f"  stored in {k}: {v[-1] - v[0]:+.9g} (change)"
                  for k, v in self.stored.items()]
        lines += [f"  dissipated in {k}: {v[-1]:.9g}" for k, v in self.dissipated.items()]
        lines += [f"  energy into {k} over the run: {v[-1]:.9g} (friction: dissipated; stop: "
                  "stored in the contact plus dissipated)" for k, v in self.taken.items()]
        if self.closes:
            lines.append(f"  balance closes to {self.relative:.2g} of the largest energy")
        else:
            lines.append(f"  balance DOES NOT CLOSE: residual {self.relative:.2g} of the largest "
                         f"energy (more than {CLOSES:g}; {self.advice})")
        return "\n".join(lines)

    @property
    def closes(self) -> bool:
        """The residual is within :data:`CLOSES` of the largest energy (not NaN)."""
        return self.relative <= CLOSES


def cumulative_integral(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``int_0^t y`` on a uniform grid, each step by the quadratic through it and its next
    (the last: its previous) sample; exact for quadratics.

    >>> t = np.linspace(0.0, 1.0, 5)
    >>> float(cumulative_integral(t ** 2, t)[-1])
    0.3333333333333333
    """
    y = np.asarray(y, dtype=float)
    if y.size < 3:
        return np.concatenate(([0.0], np.cumsum(np.diff(t) * (y[1:] + y[:-1]) / 2)))
    h = float(t[1] - t[0])
    steps = h / 12 * (5 * y[:-2] + 8 * y[1:-1] - y[2:])
    last = h / 12 * (-y[-3] + 8 * y[-2] + 5 * y[-1])
    return np.concatenate(([0.0], np.cumsum(np.append(steps, last))))


def _across(e: Element) -> str:
    letter = "p" if e.kind.domain is Domain.HYDRAULIC else "v"
    return f"{letter}({e.a})" if e.b == FRAME else f"{letter}({e.a},{e.b})"


def _float(x) -> float:
    import sympy as sp

    return float(sp.sympify(x))


def _spring_potential(e: Element):
    """``e -> E(e) - E(0)`` of a nonlinear spring (its ``int f de``)."""
    args = [_float(a) for a in e.source.args]
    if e.source.kind == "POLY":
        return lambda x: sum(c * x ** (i + 2) / (i + 2) for i, c in enumerate(args))
    from ve_circuits.timedomain.smooth import table_curve

    pts = np.asarray(args).reshape(-1, 2)
    lo, hi = pts[0, 0], pts[-1, 0]
    pchip = table_curve(args)
    area = pchip.antiderivative()

    def potential(x):
        x = np.asarray(x, dtype=float)
        inside = area(np.clip(x, lo, hi))
        below = np.minimum(x - lo, 0.0)
        above = np.maximum(x - hi, 0.0)
        ends = (pchip(lo) * below + 0.5 * pchip(lo, 1) * below ** 2
                + pchip(hi) * above + 0.5 * pchip(hi, 1) * above ** 2)
        return inside + ends - float(area(np.clip(0.0, lo, hi))) - _outside(0.0)

    def _outside(x0):  # the straight ends' part of E at x0 (0 when 0 lies in the table)
        b, a = min(x0 - lo, 0.0), max(x0 - hi, 0.0)
        return float(pchip(lo) * b + 0.5 * pchip(lo, 1) * b ** 2
                     + pchip(hi) * a + 0.5 * pchip(hi, 1) * a ** 2)

    return potential


def _gas_energy(e: Element):
    volume = _float(e.value)
    p0, n = (_float(a) for a in e.source.args)
    absolute = p0 + STANDARD_ATMOSPHERE
    if n == 1:
        return lambda w: absolute * volume * np.log(volume / (volume - w)) \
            - STANDARD_ATMOSPHERE * w
    return lambda w: absolute * volume ** n * ((volume - w) ** (1 - n) - volume ** (1 - n)) \
        / (n - 1) - STANDARD_ATMOSPHERE * w


def _terms(numeric: Netlist) -> list[tuple[str, str, tuple[str, ...], object]]:
    """``(kind, element, outputs, law)``: each term, the outputs it needs and how it is
    made from them (a number for the quadratic ones, a function for the nonlinear)."""
    out = []
    for e in numeric.elements:
        mech, letter = e.kind.domain is Domain.MECHANICAL, e.kind.letter
        if e.role is Role.SMOOTH:
            noun = e.kind.noun
            if noun == "nonlinear spring":
                out.append(("stored", e.name, (f"x({e.name})",), _spring_potential(e)))
            elif noun == "gas chamber":
                out.append(("stored", e.name, (), _gas_energy(e)))  # of its state w(C)
            elif noun == "nonlinear dashpot":
                out.append(("dissipated", e.name, (f"f({e.name})", f"v({e.name})"), None))
            else:
                out.append(("dissipated", e.name, (f"q({e.name})", f"p({e.name})"), None))
        elif e.role is Role.GYRATOR:
            continue
        elif letter in ("M", "C") and e.role is Role.A_STORE:
            out.append(("stored", e.name, (_across(e),), 0.5 * _float(e.value)))
        elif letter == "K" and mech:
            out.append(("stored", e.name, (f"f({e.name})",), 0.5 / _float(e.value)))
        elif letter == "L" and not mech:
            out.append(("stored", e.name, (f"q({e.name})",), 0.5 * _float(e.value)))
        elif letter in ("D", "R") and e.role is Role.DISSIPATOR:
            value = _float(e.value)
            if value:
                out.append(("dissipated", e.name, (_across(e),), value if mech else 1 / value))
        elif letter in ("F", "Q") and e.kind.is_source:
            out.append(("work", e.name, (_across(e),), "input"))
        elif letter in ("V", "P") and e.kind.is_source:
            out.append(("work", e.name, (f"{'f' if mech else 'q'}({e.name})",), "input"))
        else:
            raise AnalysisError(f"the energy balance of smooth kinds covers masses, springs, "
                                "dashpots, the hydraulic C, L, R, plungers, force, velocity, "
                                f"flow and pressure sources; {e.kind.noun} {e.name} is not "
                                "covered (simulate without --energy)")
    return out


def simulate_smooth_energy(netlist: Netlist, *, outputs: Sequence[str] | None = None,
                           t_end: float, dt: float | None = None,
                           values: Mapping[str, object] | None = None,
                           initial: Mapping[str, float] | None = None,
                           z0: Sequence[float] | None = None,
                           inputs: Mapping[str, object] | None = None):
    """:func:`~ve_circuits.timedomain.netsmooth.simulate_smooth` and its energy balance.

    Returns ``(response, balance)``: the response with ``outputs`` only, and a
    :class:`SmoothEnergy`.  ``z0``, ``inputs``: the whole initial state, and waveforms
    replacing the sources' own (as ``simulate_smooth``; a source's work is that of the
    waveform that drove it).

    Raises
    ------
    AnalysisError
        As ``simulate_smooth``; a kind the balance does not cover (an inerter, a
        displacement or acceleration source).

    Examples
    --------
    A released Duffing mass with a drag dashpot: the spring's and the mass's energy
    go into the dashpot.

    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 1\\nK1 a 0 poly=100,0,1e4\\nD1 a 0 poly=0.5,2\\n"
    ...                     ".ic x(K1)=0.1")
    >>> r, e = simulate_smooth_energy(net, outputs=["x(K1)"], t_end=2.0, dt=1e-3)
    >>> e.relative < 1e-6, round(float(e.stored["K1"][0]), 6)
    (True, 0.75)
    """
    from ve_circuits.timedomain.netsmooth import SmoothResponse, simulate_smooth
    from ve_circuits.timedomain.sources import source_waves

    numeric = netlist.numeric(values)
    waves = source_waves(numeric, [e.name for e in numeric.sources], inputs,
                         t_end=float(t_end), dt=dt)
    terms = _terms(numeric)
    wanted = list(outputs) if outputs is not None else None
    if wanted is None:
        from ve_circuits.timedomain.netsmooth import smooth_system

        wanted = list(smooth_system(numeric).names)
    hidden = [o for _, _, needs, _ in terms for o in needs]
    r = simulate_smooth(numeric, outputs=[*wanted, *hidden], t_end=t_end, dt=dt,
                        initial=initial, z0=z0, substeps=SUBSTEPS, inputs=waves)
    col = {name: r.y[:, len(wanted) + k] for k, name in enumerate(hidden)}
    work, stored, dissipated = {}, {}, {}
    k = 0
    for kind, name, needs, law in terms:
        ys = [col[hidden[k + j]] for j in range(len(needs))]
        k += len(needs)
        if kind == "stored" and not needs:  # a gas chamber: the volume it took in, a state
            stored[name] = np.asarray(law(r.z[:, r.states.index(f"w({name})")]), dtype=float)
        elif kind == "stored":
            stored[name] = law * ys[0] ** 2 if isinstance(law, float) else law(ys[0])
            stored[name] = np.asarray(stored[name], dtype=float) + 0.0 * r.t
        elif kind == "dissipated":
            power = law * ys[0] ** 2 if law is not None else ys[0] * ys[1]
            dissipated[name] = cumulative_integral(power, r.t)
        else:
            work[name] = cumulative_integral(np.asarray(waves[name].evaluate(r.t)) * ys[0],
                                             r.t)
    grid = slice(None, None, r.substeps)  # the output grid's times
    response = SmoothResponse(r.t[grid], r.y[grid, :len(wanted)], r.names[:len(wanted)],
                              r.states, r.z[grid], r.engine)
    return response, _balance(r.t[grid], *({name: x[grid] for name, x in group.items()}
                                            for group in (work, stored, dissipated)),
                              substeps=r.substeps)


def _balance(t, work, stored, dissipated, *, substeps: int) -> SmoothEnergy:
    zero = np.zeros(t.size)
    total = sum(stored.values(), zero)
    residual = sum(work.values(), zero) - (total - total[0]) - sum(dissipated.values(), zero)
    scale = max([float(np.max(np.abs(v))) for group in (work, stored, dissipated)
                 for v in group.values()] + [1e-300])
    method = ("stored energies in closed form, work and dissipation integrated by the "
              f"three-point rule on {substeps} equal step{'s' if substeps > 1 else ''} in "
              "each output step (third order in dt)")
    return SmoothEnergy(t, work, stored, dissipated, residual,
                        float(np.max(np.abs(residual))) / scale if math.isfinite(scale)
                        else float("inf"), method)
