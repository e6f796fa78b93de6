"""Measured time series: the CSV reader of a source's values over time.

:func:`load_series` reads ``time, value`` rows with units from the header (``t [s]``,
``load [lbf]``) or the file's ``# units:`` / ``# spm:`` comments (read by
:mod:`ve_circuits.comments`, as card files are), converted to SI.  Moved out of
:mod:`ve_circuits.timedomain.timeresponse`, which re-exports it.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ve_circuits.comments import read_comments
from ve_circuits.errors import NetlistError
from ve_circuits.numerics.stats import median
from ve_circuits.timedomain import waveforms as wf
from ve_circuits.units import UNITS

if TYPE_CHECKING:
    from ve_circuits.units import UnitSystem

__all__ = ["load_series", "load_series_in"]

#: The quantity of each kind of source, by its SI unit: a value column's header may give
#: any unit of it (units.UNITS), and a voltage or current source's own V or A.
_SOURCE_QUANTITIES = {"N": "force", "m": "length", "m/s": "velocity",
                      "m/s^2": "acceleration", "Pa": "pressure", "m^3/s": "flow"}
_VALUE_UNITS = {**{u: f for dim in _SOURCE_QUANTITIES.values() for u, f in UNITS[dim].items()},
                "v": 1.0, "a": 1.0}
#: The SI unit each value unit above converts to (checked against the source's own).
_VALUE_SI = {**{u: si for si, dim in _SOURCE_QUANTITIES.items() for u in UNITS[dim]},
             "v": "V", "a": "A"}
_TIME_UNITS = {u: UNITS["time"][u] for u in ("s", "ms", "min")}
_UNIT_RE = re.compile(r"(?:\[\s*([^\]]+?)\s*\]|\(\s*([^)]+?)\s*\)|_([A-Za-z/]+))\s*$")


def _unit(header: str) -> str | None:
    match = _UNIT_RE.search(header.strip())
    if not match:
        return None
    return next(g for g in match.groups() if g is not None).strip().lower()


def _cells(text: str, source: str, number: int) -> list[str]:
    """The cells of a CSV row; they keep their place: '0,,5' is an empty value, not 5."""
    fields = [f.strip() for f in re.split(r"[,;\t]|\s{2,}", text)]
    if len(fields) == 1:
        fields = text.split()
    if any(not f for f in fields[:2]):
        raise NetlistError("empty cell in the first two columns", source=source, line=number,
                           text=text, expected="'time, value' numbers")
    return fields


def _declared(lines: list[str], name: str) -> tuple[dict[str, str], float | None]:
    """What the comments declare, read as the package's card files are (the one reader,
    :func:`ve_circuits.comments.read_comments`, loose: any column name): ``# units:
    time=s, position=in, load=lbf`` (column name -> unit, lower case) and ``# spm: 6.4``.
    A declaration that cannot be read is refused, not dropped: the period or a unit
    would be a guess."""
    found = read_comments(lines, source=name, strict=False)
    for unread in found.warnings:
        expected = ("strokes per minute, e.g. '# spm: 6.4'" if unread.key == "spm" else
                    "'# units: NAME=UNIT, ...', e.g. '# units: t=s, load=lbf'")
        raise NetlistError(unread.message, source=name, line=unread.line, text=unread.text,
                           expected=expected)
    units = {key: unit.lower() for key, (unit, _) in found.units.items()}
    return units, None if found.spm is None else found.spm[0]


def _column_units(fields: list[str], declared: dict[str, str]) -> tuple[str | None, str | None]:
    """The header's units of the first two columns; a ``# units:`` entry for a column's
    name stands in for a unit the header does not give."""
    out = []
    for cell in fields[:2]:
        unit = _unit(cell)
        name = re.sub(r"[\[(].*$", "", cell).strip().lower()
        out.append(unit if unit is not None else declared.get(name))
    return out[0], out[1]


def _units_expected(unit: str | None) -> str:
    """The value units a header may give for a source in SI unit ``unit`` (all, if None).

    >>> _units_expected("Pa")
    'a pressure unit: pa, kpa, mpa, gpa, bar, psi, ksi'
    """
    dims = [_SOURCE_QUANTITIES[unit]] if unit in _SOURCE_QUANTITIES else \
        list(_SOURCE_QUANTITIES.values())
    if unit in ("V", "A"):
        return f"{unit} (the source's own unit)"
    listed = "; ".join(f"{'an' if d[0] in 'aeiou' else 'a'} {d} unit: {', '.join(UNITS[d])}"
                       for d in dims)
    return listed + ("; V or A" if len(dims) > 1 else "")


def _header_scales(fields: list[str], declared: dict[str, str], unit: str | None,
                   name: str, number: int, raw: str, *, bare: float = 1.0
                   ) -> tuple[float, float]:
    """Time and value scales to SI from a header row (and the declared units); a value
    column without a unit is in ``bare`` (the SI value of one of its units)."""
    tu, vu = _column_units(fields, declared) if len(fields) >= 2 else (None, None)
    t_scale, v_scale = 1.0, bare
    if tu is not None:
        if tu not in _TIME_UNITS:
            raise NetlistError(f"unknown time unit {tu!r} in the header", source=name,
                               line=number, text=raw, expected="s, ms or min")
        t_scale = _TIME_UNITS[tu]
    if vu is not None:
        if vu not in _VALUE_UNITS:
            raise NetlistError(f"unknown unit {vu!r} in the header", source=name, line=number,
                               text=raw, expected=_units_expected(unit))
        if unit is not None and _VALUE_SI[vu] != unit:
            raise NetlistError(
                f"the value column {fields[1]!r} is in {vu!r}, a quantity in "
                f"{_VALUE_SI[vu]}, but the source it drives is in {unit}",
                source=name, line=number, text=raw,
                expected=f"'time, value' with the value in {unit} (or a unit "
                "converting to it); only the first two columns are read")
        v_scale = _VALUE_UNITS[vu]
    return t_scale, v_scale


def _close_period(times: list[float], vals: list[float], spm: float, name: str) -> None:
    """One stroke sampled without its closing sample (``# spm:`` says the period): add it,
    the first value at ``t0 + 60/spm`` (the series repeats)."""
    period = 60.0 / spm
    span = times[-1] - times[0]
    step = median(np.diff(times))
    if abs(span - period) <= 1e-9 * period:
        return
    if span < period and period - span <= 1.5 * step:
        times.append(times[0] + period)
        vals.append(vals[0])
        return
    raise NetlistError(f"the series spans {span:.6g} s but '# spm: {spm:g}' makes the stroke "
                       f"{period:.6g} s", source=name,
                       expected="one stroke of samples (the last within one sample of 60/spm)")


def load_series(path: str | Path, *, periodic: bool = False,
                unit: str | None = None, bare: float = 1.0) -> wf.Series:
    """Read a CSV time series (time, value) into a
    :class:`~ve_circuits.timedomain.waveforms.Series`.

    Lines starting with ``#`` are comments.  The first other line may be a
    header; units in it (``t [s]``, ``load [lbf]``, ``load_lbf``,
    ``F (kN)``) convert the columns to SI: time ``s``/``ms``/``min``; value
    ``N``/``kN``/``lbf``/``klbf``/``kip`` (and ``m``/``mm``/``in``/``ft`` for
    displacements).  A comment ``# units: time=s, position=in, load=lbf`` (the
    package's card files) gives the unit of a header column named there.  Without a
    unit the numbers are taken as SI.  Only the
    first two columns are read: a row may have more cells (ignored), but fewer
    than two, or an empty one among the first two, is an error naming the row.
    ``periodic`` repeats the series with period ``times[-1] - times[0]``; with a
    ``# spm: N`` comment the period is ``60/N``, and a stroke sampled without its
    closing sample (the last within one sample of ``60/N``) is closed with the first.
    ``unit``: the SI unit of the source it drives (``"N"`` for a force source): a header
    unit of another kind (a position in ``in`` driving a force) is an error.
    ``bare``: the SI value of one unit of a value column whose unit is not given (1: SI;
    ``simulate --units paper`` passes one klbf for a force, so bare numbers are klbf).

    Raises
    ------
    NetlistError
        ``FILE:LINE: error: ...`` for a missing file, a bad number, NaN,
        times that do not increase, fewer than two rows, an unknown unit, a value
        unit of another quantity than ``unit``, a ``# spm:`` or ``# units:`` comment
        that cannot be read (:mod:`ve_circuits.comments`), or (periodic) a span that is
        not the declared stroke.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "f.csv")
    ...     _ = open(p, "w").write("t [s],load [lbf]\\n0,1\\n1,2\\n")
    ...     load_series(p).values
    (4.4482216152605, 8.896443230521)
    """
    name = str(path)
    from ve_circuits.safeio import read_input

    data = read_input(path, what="a CSV file 'time, value'")
    try:
        lines = data.decode("utf-8-sig").splitlines()
    except UnicodeDecodeError as err:
        raise NetlistError(f"not UTF-8 text (byte {err.start})", source=name,
                           expected="a CSV file 'time, value'") from None
    declared, spm = _declared(lines, name)
    times: list[float] = []
    vals: list[float] = []
    t_scale, v_scale = 1.0, bare
    header_seen = False
    for number, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        fields = _cells(text, name, number)
        try:
            if len(fields) < 2:
                raise ValueError
            t_value, v_value = float(fields[0]), float(fields[1])
        except ValueError:
            if not times and not header_seen:
                header_seen = True
                t_scale, v_scale = _header_scales(fields, declared, unit, name, number, raw,
                                                  bare=bare)
                continue
            raise NetlistError("bad data row", source=name, line=number, text=raw,
                               expected="'time, value' numbers") from None
        if not (math.isfinite(t_value) and math.isfinite(v_value)):
            raise NetlistError("NaN or infinite number", source=name, line=number, text=raw,
                               expected="finite numbers")
        if times and t_value * t_scale <= times[-1]:
            raise NetlistError(f"time {fields[0]} does not increase (previous row has "
                               f"{times[-1] / t_scale:g})", source=name, line=number, text=raw,
                               expected="strictly increasing times")
        times.append(t_value * t_scale)
        vals.append(v_value * v_scale)
    if len(times) < 2:
        raise NetlistError(f"fewer than two data rows ({len(times)})", source=name,
                           line=len(lines) or None, expected="at least two 'time, value' rows")
    if periodic and spm is not None and spm > 0:
        _close_period(times, vals, spm, name)
    return wf.Series(tuple(times), tuple(vals), periodic=periodic)


def load_series_in(path: str | Path, system: UnitSystem, *, unit: str,
                   periodic: bool = False) -> wf.Series:
    """A CSV series (:func:`load_series`) expressed in a unit system: the values in the
    system's unit of the quantity whose SI unit is ``unit`` (a force in klbf for
    ``unit_system("paper")``).  A header unit converts as always; a value column without
    one is already in the system's unit.

    Examples
    --------
    >>> import tempfile, os
    >>> from ve_circuits.units import unit_system
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "f.csv")
    ...     _ = open(p, "w").write("t [s],load [lbf]\\n0,1000\\n1,2500\\n")
    ...     load_series_in(p, unit_system("paper"), unit="N").values
    (1.0, 2.5)
    """
    factor = system.factor(unit)
    si = load_series(path, periodic=periodic, unit=unit, bare=factor)
    return wf.Series(si.times, tuple(v / factor for v in si.values), periodic=si.periodic)
