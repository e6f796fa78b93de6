"""Time-temperature superposition: sweeps at several temperatures shifted onto one master curve.

A thermorheologically simple material measured at temperature ``T`` is its
reference-temperature self on a shifted axis: ``G_T(t) = G_ref(t / a_T)`` (time) and
``E*_T(w) = E*_ref(w a_T)`` (frequency), ``a_T > 1`` below the reference.

* :func:`shift_factors` -- ``log10 a_T`` of every sweep: each pair of neighbouring
  temperatures is matched where the two overlap (least squares of ``ln`` modulus against
  ``log10`` of the axis, one shift per pair, the colder curve interpolated), the shifts
  added up from the reference; each shift's standard error from its fit (linearised:
  residual variance over the sum of squared slopes), the errors added in quadrature;
* :func:`fit_wlf` -- ``log10 a_T = -C1 (T - T_ref) / (C2 + T - T_ref)``;
  :func:`fit_arrhenius` -- ``log10 a_T = E_a / (R ln 10) (1/T - 1/T_ref)`` (kelvin);
  :func:`fit_polynomial` -- ``log10 a_T = sum c_k (T - T_ref)^k``; each weighted by the shift
  factors' standard errors, with the constants' standard errors from the covariance.

Temperatures are in degrees Celsius (Arrhenius converts to kelvin).

Examples
--------
>>> import numpy as np
>>> t = np.logspace(0, 3, 30)
>>> ref = lambda x: 1e6 + 1e7 * np.exp(-x / 30.0)
>>> sweeps = [Sweep(20.0, t, ref(t)), Sweep(30.0, t, ref(t * 10.0))]   # a_T(30) = 0.1
>>> round(float(shift_factors(sweeps, reference=20.0).log_at[1]), 3)
-1.0
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError

__all__ = ["SHIFT_KINDS", "ShiftFactors", "ShiftFit", "Sweep", "fit_arrhenius", "fit_polynomial",
           "fit_shift", "fit_wlf", "master_axis", "master_curve", "master_curve_text",
           "nearest_reference", "read_shift", "read_sweeps", "shift_factors", "shift_line"]

FloatArray = NDArray[np.float64]
GAS_CONSTANT = 8.314462618  # J/(mol K)


@dataclass(frozen=True)
class Sweep:
    """One temperature's data: ``x`` times [s] or angular frequencies [rad/s], ``y`` the
    modulus [Pa] (G, or E' for a frequency sweep; the shift is found on it)."""

    temperature: float
    x: FloatArray
    y: FloatArray
    y2: FloatArray | None = None  # E'' of a frequency sweep (shifted with E', not matched)


@dataclass(frozen=True)
class ShiftFactors:
    """``log10 a_T`` per temperature (ascending), with standard errors (0 at the reference)."""

    temperatures: FloatArray
    log_at: FloatArray
    stderr: FloatArray
    reference: float
    domain: str


@dataclass(frozen=True)
class ShiftFit:
    """A fitted shift function: ``kind`` (WLF, Arrhenius, polynomial), constants with standard
    errors, the reference temperature."""

    kind: str
    names: tuple[str, ...]
    values: tuple[float, ...]
    stderr: tuple[float, ...]
    reference: float
    #: chi-square per degree of freedom of the weighted fit: about 1 when the function
    #: follows the shift factors within their errors; above 1 the standard errors have been
    #: widened by its square root (the function's own misfit counted as noise)
    misfit: float = 1.0

    @property
    def note(self) -> str:
        """What the standard errors include (empty when the function fits within the errors)."""
        if self.misfit <= 1.0:
            return ""
        return (f"the {self.kind} function misses the shift factors by more than their errors "
                f"(chi-square per degree of freedom {self.misfit:.3g}): the standard errors are "
                f"widened by its square root ({math.sqrt(self.misfit):.3g}x)")

    def __call__(self, temperature) -> FloatArray:
        """``log10 a_T`` at ``temperature`` [C]."""
        return _FUNCTIONS[self.kind](np.asarray(temperature, dtype=float) - self.reference,
                                     self.reference, *self.values)


def _pair_shift(lo_x, lo_y, hi_x, hi_y, domain: str) -> tuple[float, float]:
    """``d`` with the warmer sweep (hi) on the colder's (lo) curve at ``log10 x + d``, and
    its standard error; the colder's ln y interpolated in log10 x."""
    from scipy.optimize import minimize_scalar  # here: reading the sweeps does not wait on it

    lx, ly = np.log10(lo_x), np.log(lo_y)
    hx, hy = np.log10(hi_x), np.log(hi_y)
    order = np.argsort(lx)
    lx, ly = lx[order], ly[order]

    def residual(d: float) -> FloatArray:
        z = hx + d
        inside = (z >= lx[0]) & (z <= lx[-1])
        if inside.sum() < 3:
            return np.full(hx.size, 10.0)  # no overlap: a large cost
        return np.interp(z[inside], lx, ly) - hy[inside]

    width = (lx[-1] - lx[0]) + (hx.max() - hx.min())
    # the moduli fall with time and rise with frequency: warmer is later (time) or higher
    # (frequency) on the colder's axis, so d > 0 for time, d < 0 for frequency
    grid = np.linspace(-width, width, 801)
    costs = [float(np.mean(residual(d) ** 2)) for d in grid]
    best = grid[int(np.argmin(costs))]
    step = grid[1] - grid[0]
    sol = minimize_scalar(lambda d: float(np.mean(residual(d) ** 2)),
                          bounds=(best - step, best + step), method="bounded",
                          options={"xatol": 1e-10})
    d = float(sol.x)
    r = residual(d)
    z = hx + d
    inside = (z >= lx[0]) & (z <= lx[-1])
    slope = np.interp(z[inside], lx, np.gradient(ly, lx))  # d residual / d d
    dof = max(r.size - 1, 1)
    se = math.sqrt(float(r @ r) / dof / max(float(slope @ slope), 1e-300))
    return d, se


def shift_factors(sweeps: list[Sweep], *, reference: float, domain: str = "time"
                  ) -> ShiftFactors:
    """``log10 a_T`` of each sweep relative to the one at ``reference`` [C].

    ``domain``: ``"time"`` (reduced time ``t / a_T``) or ``"freq"`` (``w a_T``).
    """
    if domain not in ("time", "freq"):
        raise AnalysisError(f"domain must be 'time' or 'freq', got {domain!r}")
    if len(sweeps) < 2:
        raise AnalysisError("time-temperature superposition needs sweeps at two or more "
                            "temperatures")
    sweeps = sorted(sweeps, key=lambda sw: sw.temperature)
    temps = np.array([sw.temperature for sw in sweeps])
    if np.unique(temps).size != temps.size:
        raise AnalysisError("two sweeps at the same temperature: merge them")
    if not np.any(np.isclose(temps, reference)):
        raise AnalysisError(f"the reference temperature {reference:g} C is not one of the "
                            f"sweeps' ({', '.join(f'{t:g}' for t in temps)})")
    steps, errs = [], []
    for lo, hi in itertools.pairwise(sweeps):
        d, se = _pair_shift(lo.x, lo.y, hi.x, hi.y, domain)
        steps.append(d)
        errs.append(se)
    # the warmer sweep sits at log10 x + d on the colder's axis: log a_T(hi) = log a_T(lo) - d
    # (time: x_ref = x / a_T); for frequency (x_ref = x a_T) the sign turns
    sign = -1.0 if domain == "time" else 1.0
    cum = np.concatenate([[0.0], np.cumsum(sign * np.array(steps))])
    var = np.concatenate([[0.0], np.cumsum(np.array(errs) ** 2)])
    k = int(np.argmin(np.abs(temps - reference)))
    log_at = cum - cum[k]
    stderr = np.sqrt(np.abs(var - var[k]))
    return ShiftFactors(temps, log_at, stderr, float(reference), domain)


def master_axis(sweep: Sweep, log_at: float, domain: str) -> FloatArray:
    """The sweep's axis at the reference temperature: ``t / a_T`` or ``w a_T``."""
    return sweep.x / 10.0**log_at if domain == "time" else sweep.x * 10.0**log_at


def _wlf(dt, ref, c1, c2):
    return -c1 * dt / (c2 + dt)


def _arrhenius(dt, ref, ea):
    return ea / (GAS_CONSTANT * math.log(10)) * (1 / (dt + ref + 273.15) - 1 / (ref + 273.15))


def _poly(dt, ref, *c):
    return sum(ck * dt ** (k + 1) for k, ck in enumerate(c))


_FUNCTIONS = {"WLF": _wlf, "Arrhenius": _arrhenius, "polynomial": _poly}


def _fit(kind: str, names, shifts: ShiftFactors, p0) -> ShiftFit:
    dt = shifts.temperatures - shifts.reference
    keep = ~np.isclose(dt, 0)  # the reference is 0 by definition
    sigma = np.maximum(shifts.stderr[keep], 1e-6)
    if int(keep.sum()) <= len(p0):
        raise AnalysisError(
            f"the {kind} shift function has {len(p0)} constant(s): it needs shift factors at "
            f"{len(p0) + 1} or more temperatures besides the reference (got "
            f"{int(keep.sum())}) to be fitted with an uncertainty; measure more temperatures" +
            ("" if len(p0) == 1 else " or choose a function with fewer constants (arrhenius "
             "has one)"))
    import warnings

    from scipy.optimize import OptimizeWarning, curve_fit

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", OptimizeWarning)
            popt, pcov = curve_fit(lambda x, *p: _FUNCTIONS[kind](x, shifts.reference, *p),
                                   dt[keep], shifts.log_at[keep], p0=p0, sigma=sigma,
                                   absolute_sigma=True, maxfev=20000)
    except (RuntimeError, ValueError, TypeError, OptimizeWarning) as err:
        raise AnalysisError(f"the {kind} shift function does not fit these shift factors "
                            f"({err})") from None
    if not (np.all(np.isfinite(popt)) and np.all(np.isfinite(pcov))):
        raise AnalysisError(f"the {kind} shift function's constants or their uncertainty "
                            "could not be determined from these shift factors")
    fitted = _FUNCTIONS[kind](dt[keep], shifts.reference, *popt)
    dof = int(keep.sum()) - len(popt)
    chi2 = float(np.sum(((fitted - shifts.log_at[keep]) / sigma) ** 2))
    misfit = chi2 / dof if dof > 0 else 1.0
    # a function that misses the factors by more than their errors: its misfit is noise
    # the errors did not carry (Birge ratio); never narrowed below the propagated errors
    se = np.sqrt(np.abs(np.diag(pcov)) * max(misfit, 1.0))
    return ShiftFit(kind, tuple(names), tuple(float(v) for v in popt),
                    tuple(float(v) for v in se), shifts.reference, misfit)


def fit_wlf(shifts: ShiftFactors) -> ShiftFit:
    """WLF constants ``C1``, ``C2`` [C] at the shift factors' reference temperature."""
    return _fit("WLF", ("C1", "C2"), shifts, (10.0, 100.0))


def fit_arrhenius(shifts: ShiftFactors) -> ShiftFit:
    """The activation energy ``Ea`` [J/mol]."""
    return _fit("Arrhenius", ("Ea",), shifts, (1e5,))


def fit_polynomial(shifts: ShiftFactors, degree: int = 2) -> ShiftFit:
    """``c_1 .. c_degree`` of ``log10 a_T = sum c_k (T - T_ref)^k``."""
    if not 1 <= degree <= 6:
        raise AnalysisError(f"polynomial degree must be 1..6, got {degree}")
    return _fit("polynomial", tuple(f"c{k}" for k in range(1, degree + 1)), shifts,
                (-0.1,) + (0.0,) * (degree - 1))


def read_sweeps(path) -> tuple[str, list[Sweep]]:
    """Sweeps at several temperatures from one file with a temperature column (grouped by a
    ``set`` column when there is one, else by runs of rows within 1 C), or from a folder of
    single-temperature files.  Returns ``(domain, sweeps)``; each group is read by
    :func:`~ve_circuits.materials.data.parse_material_data` (units, checks, SI), with the
    file's own line numbers in its errors."""
    from pathlib import Path

    from ve_circuits.materials.data import MaterialDataError, read_material_data
    from ve_circuits.safeio import decode_text, read_input

    path = Path(path)
    if path.is_dir():
        files = sorted(f for f in path.glob("*.csv") if f.is_file())
        if not files:
            raise MaterialDataError("a folder of sweeps without a *.csv file", source=str(path),
                                    expected="one CSV file per temperature, each with a "
                                    "'# T = ... C' comment")
        datas = [read_material_data(f) for f in files]
        return _sweeps_of(datas, [_temperature_of(f, d) for f, d in zip(files, datas,
                                                                         strict=True)],
                          str(path))
    try:
        text = decode_text(read_input(path, what="material data", error=MaterialDataError))
    except UnicodeDecodeError:
        raise MaterialDataError("not UTF-8 text", source=str(path),
                                expected="a CSV text file") from None
    lines = text.splitlines()
    head_at, t_col, s_col = _sweep_header(lines, str(path))
    groups = _group_rows(lines, head_at, t_col, s_col, str(path))
    keep = [i for i in range(len(lines[head_at].split(","))) if i != s_col]
    parsed = [_parse_group(lines, head_at, rows, keep, str(path)) for rows in groups.values()]
    return _sweeps_of([g.data for g in parsed], [float(np.mean(g.temperature)) for g in parsed],
                      str(path))


@dataclass(frozen=True)
class _Group:
    data: object
    temperature: FloatArray


def _sweep_header(lines: list[str], source: str) -> tuple[int, int, int | None]:
    """The header's line index, the temperature column and the ``set`` column (or None)."""
    from ve_circuits.materials.data import MaterialDataError

    head_at = next((i for i, ln in enumerate(lines) if ln.strip()
                    and not ln.lstrip().startswith("#")), None)
    if head_at is None:
        raise MaterialDataError("no header and no data", source=source, line=1,
                                expected="a header such as 't [s], G [MPa], temperature [C]'")
    names = [f.strip().split("[")[0].strip().lower() for f in lines[head_at].split(",")]
    if not any(n in ("temp", "temperature") for n in names):
        raise MaterialDataError("no temperature column to group the sweeps by", source=source,
                                line=head_at + 1, text=lines[head_at],
                                expected="a column 'temperature [C]' (and optionally 'set'), "
                                "comma-separated")
    t_col = next(i for i, n in enumerate(names) if n in ("temp", "temperature"))
    return head_at, t_col, (names.index("set") if "set" in names else None)


def _group_rows(lines: list[str], head_at: int, t_col: int, s_col: int | None,
                source: str) -> dict[str, list[int]]:
    """Line indices of each sweep: by the ``set`` column, else by runs within 1 C."""
    from ve_circuits.materials.data import MaterialDataError

    width = len(lines[head_at].split(","))
    groups: dict[str, list[int]] = {}
    last_t, key = None, 0
    for i in range(head_at + 1, len(lines)):
        ln = lines[i]
        if not ln.strip() or ln.lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in ln.split(",")]
        if len(fields) != width:
            raise MaterialDataError(f"{len(fields)} values, the header has {width}",
                                    source=source, line=i + 1, text=ln,
                                    expected="one value per column")
        try:
            temp = float(fields[t_col])
        except ValueError:
            raise MaterialDataError("the temperature is not a number", source=source,
                                    line=i + 1, text=ln, expected="degrees C") from None
        if not math.isfinite(temp) or not -273.15 < temp < 1e4:
            raise MaterialDataError(f"temperature {temp:g} C is not a temperature",
                                    source=source, line=i + 1, text=ln,
                                    expected="a finite temperature above -273.15 C")
        if s_col is not None:
            gkey = fields[s_col]
        else:
            if last_t is not None and abs(temp - last_t) > 1.0:
                key += 1
            last_t, gkey = temp, str(key)
        groups.setdefault(gkey, []).append(i)
    if not groups:
        raise MaterialDataError("a header and no data rows", source=source,
                                line=head_at + 1, expected="rows of numbers")
    return groups


def _parse_group(lines: list[str], head_at: int, rows: list[int], keep: list[int],
                 source: str) -> _Group:
    """One sweep parsed with every other line blanked, so errors carry the file's lines."""
    from ve_circuits.materials.data import parse_material_data

    chosen = set(rows)
    out = []
    for i, ln in enumerate(lines):
        if i == head_at or i in chosen:
            fields = ln.split(",")
            out.append(",".join(fields[j] for j in keep))
        elif i < head_at and ln.lstrip().startswith("#"):
            out.append(ln)
        else:
            out.append("")
    data = parse_material_data("\n".join(out) + "\n", source=source)
    t_col = next(j for j, k in enumerate(keep) if lines[head_at].split(",")[k].strip()
                 .lower().startswith("temp"))
    temps = np.array([float(lines[i].split(",")[keep[t_col]]) for i in rows])
    return _Group(data, temps)


def _temperature_of(path, data) -> float:
    import re

    from ve_circuits.materials.data import MaterialDataError

    m = re.search(r"T\s*=\s*([-+0-9.eE]+)\s*C", " ".join(data.notes))
    try:
        temp = float(m.group(1)) if m else math.nan
    except ValueError:
        temp = math.nan
    if not math.isfinite(temp) or not -273.15 < temp < 1e4:
        raise MaterialDataError("no '# T = ... C' comment giving the sweep's temperature",
                                source=str(path), line=1,
                                expected="a comment such as '# T = 25 C'")
    return temp


def _sweeps_of(datas, temps, source: str) -> tuple[str, list[Sweep]]:
    from ve_circuits.materials.data import MaterialDataError

    kinds = {d.kind for d in datas}
    if len(kinds) != 1 or kinds & {"creep"}:
        raise MaterialDataError(f"the sweeps must all be relaxation or all DMA (got "
                                f"{', '.join(sorted(kinds))})", source=source,
                                expected="G(t) sweeps or E', E'' sweeps")
    if len(datas) < 2:
        raise MaterialDataError(f"one temperature only ({temps[0]:g} C): nothing to shift",
                                source=source, expected="sweeps at two or more temperatures")
    ordered = sorted(temps)
    close = [(a, b) for a, b in itertools.pairwise(ordered) if b - a < 0.5]
    if close:
        raise MaterialDataError(
            f"two sweeps at the same temperature ({close[0][0]:g} and {close[0][1]:g} C)",
            source=source, expected="one sweep per temperature (merge them, or number the "
            "sets apart by at least 0.5 C)")
    domain = "time" if kinds == {"relaxation"} else "freq"
    return domain, [Sweep(temp, d.x, d.y, d.y2) for d, temp in zip(datas, temps, strict=True)]


SHIFT_KINDS = ("wlf", "arrhenius", "poly")


def nearest_reference(sweeps: list[Sweep], temperature: float, *, within: float = 1.0
                      ) -> float:
    """The sweep temperature nearest ``temperature`` [C] (the reference must be a sweep's),
    refused when none is ``within`` degrees.

    >>> nearest_reference([Sweep(2.51, np.ones(1), np.ones(1)), Sweep(10.0, np.ones(1),
    ...                    np.ones(1))], 2.5)
    2.51
    """
    temps = np.array([sw.temperature for sw in sweeps])
    k = int(np.argmin(np.abs(temps - temperature)))
    if not math.isfinite(temperature) or abs(temps[k] - temperature) > within:
        raise AnalysisError(f"reference temperature {temperature:g} C: no sweep within "
                            f"{within:g} C (the sweeps are at "
                            f"{', '.join(f'{t:.4g}' for t in sorted(temps))} C)")
    return float(temps[k])


def fit_shift(shifts: ShiftFactors, kind: str, *, degree: int = 3) -> ShiftFit:
    """The shift function ``kind`` (one of :data:`SHIFT_KINDS`) fitted to ``shifts``."""
    if kind == "wlf":
        return fit_wlf(shifts)
    if kind == "arrhenius":
        return fit_arrhenius(shifts)
    if kind == "poly":
        return fit_polynomial(shifts, degree)
    raise AnalysisError(f"unknown shift function {kind!r}: expected one of "
                        f"{', '.join(SHIFT_KINDS)}")


def master_curve(sweeps: list[Sweep], shifts: ShiftFactors
                 ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Every sweep on the reference axis, merged and sorted: ``(x, y, y2)`` (``y2`` E'' of
    frequency sweeps); a point that lands on another's axis value exactly is dropped."""
    xs, ys, y2s = [], [], []
    for sw in sweeps:
        k = int(np.argmin(np.abs(shifts.temperatures - sw.temperature)))
        xs.append(master_axis(sw, float(shifts.log_at[k]), shifts.domain))
        ys.append(sw.y)
        y2s.append(sw.y2 if sw.y2 is not None else np.full(sw.y.shape, np.nan))
    x, y, y2 = np.concatenate(xs), np.concatenate(ys), np.concatenate(y2s)
    x, first = np.unique(x, return_index=True)
    y, y2 = y[first], y2[first]
    return x, y, (None if np.all(np.isnan(y2)) else y2)


def shift_line(fit: ShiftFit) -> str:
    """The shift function as one comment line (17 digits: :func:`read_shift` reads it back).

    >>> line = shift_line(ShiftFit("WLF", ("C1", "C2"), (8.86, 101.6), (0.1, 2.0), 20.0))
    >>> line
    'shift function: WLF, T_ref = 20 C, C1 = 8.8599999999999994, C2 = 101.59999999999999'
    >>> read_shift([line]).values == (8.86, 101.6)
    True
    """
    return (f"shift function: {fit.kind}, T_ref = {fit.reference:.17g} C, " +
            ", ".join(f"{n} = {v:.17g}" for n, v in zip(fit.names, fit.values, strict=True)))


_SHIFT_RE = r"shift function:\s*(WLF|Arrhenius|polynomial),\s*T_ref\s*=\s*(\S+)\s*C,(.*)"


def read_shift(notes) -> ShiftFit | None:
    """The shift function of a master-curve file's comments (:func:`shift_line`), or None."""
    import re

    for note in notes:
        m = re.fullmatch(_SHIFT_RE, note.strip())
        if not m:
            continue
        pairs = [p.split("=") for p in m.group(3).split(",")]
        try:
            names = tuple(p[0].strip() for p in pairs)
            values = tuple(float(p[1]) for p in pairs)
            reference = float(m.group(2))
        except (IndexError, ValueError):
            raise AnalysisError(f"a shift-function comment that does not read: {note!r}"
                                ) from None
        if not all(math.isfinite(v) for v in (*values, reference)):
            raise AnalysisError(f"a shift-function comment with a non-finite number: {note!r}")
        return ShiftFit(m.group(1), names, values, (math.nan,) * len(values), reference)
    return None


def master_curve_text(sweeps: list[Sweep], shifts: ShiftFactors, fit: ShiftFit | None, *,
                      source: str) -> str:
    """The master curve as a material data file (SI units, sorted), its origin and shift
    function in comments; ``fit-material`` reads it and its ``--export`` writes the shift."""
    x, y, y2 = master_curve(sweeps, shifts)
    notes = [f"master curve at T_ref = {shifts.reference:.6g} C from {source} "
             f"({len(sweeps)} sweeps, {shifts.temperatures.min():g} to "
             f"{shifts.temperatures.max():g} C; shifted by ve-circuits master-curve)"]
    if fit is not None:
        notes.append(shift_line(fit))
    if shifts.domain == "time":
        head, cols = "t [s], G [Pa]", [x, y]
    elif y2 is None:
        head, cols = "omega [rad/s], E' [Pa]", [x, y]
    else:
        head, cols = "omega [rad/s], E' [Pa], E'' [Pa]", [x, y, y2]
    lines = [f"# {n}" for n in notes] + [head]
    lines += [", ".join(f"{v:.12g}" for v in row) for row in zip(*cols, strict=True)]
    return "\n".join(lines) + "\n"
