"""Dynamometer cards: polished-rod load and position over one pump stroke.

A card is read from CSV and converted to SI (m, N, s).  The file holds one
stroke: either a time column, or a sample index together with the strokes
per minute (``spm``).  Units are declared in the header, in the column names
or as options; nothing is guessed.

File format
-----------
::

    # ve_circuits dynamometer card
    # units: time=s, position=in, load=lbf
    # spm: 6.4
    t,position,load
    0.0000,0.21,8123.4
    0.0333,0.25,8140.9
    ...

* Comment lines start with ``#``.  ``# units: position=in, load=lbf`` and
  ``# spm: 6.4`` are read; other comments are kept as the card's notes.
* Column names (case-insensitive): time ``t``/``time``; sample index
  ``index``/``sample``/``i``/``n``; position ``position``/``pos``/``x``/
  ``displacement``; load ``load``/``force``/``f``.  A unit may follow the
  name in brackets or parentheses: ``position [in]``, ``load (lbf)``.
* Units: position ``m``, ``cm``, ``mm``, ``in``, ``ft``; load ``N``, ``kN``,
  ``lbf``, ``klbf``/``kip``; time ``s``, ``ms``, ``min``.

Closing the period
------------------
The model response is the periodic steady state under the measured load,
so the card must be one closed period ``[t0, t0 + T]``.

* With ``spm``, ``T = 60 / spm``.  Without it (time column only) the samples
  are taken as one stroke of uniform sampling, ``T = t[-1] - t[0] + dt``
  with ``dt`` the median step, unless the file is *closed*: its last row
  repeats the first row's load and position exactly, and then
  ``T = t[-1] - t[0]``.
* An open card gets a closing sample at ``t0 + T`` that repeats the first
  sample (``Card.closed_by_reader`` says so).  A card longer than ``T`` is an
  error.
* With a sample index, ``t = (index - index[0]) * T / N`` where ``N`` is the
  number of samples (``N - 1`` for a closed file).

Errors name the file and the line: :class:`CardError` is a
:class:`~ve_circuits.errors.NetlistError`, so the command line reports it
with exit status 2.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import NetlistError

__all__ = [
    "LOAD_UNITS",
    "MIN_SAMPLES",
    "POSITION_UNITS",
    "TIME_UNITS",
    "Card",
    "CardError",
    "parse_card",
    "read_card",
    "write_card",
]

FloatArray = NDArray[np.float64]

#: Metres per unit of position.
POSITION_UNITS: Mapping[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254,
                                       "ft": 0.3048}
#: Newtons per unit of load (lbf: the international avoirdupois pound-force).
LOAD_UNITS: Mapping[str, float] = {"n": 1.0, "kn": 1000.0, "lbf": 4.4482216152605,
                                   "klbf": 4448.2216152605, "kip": 4448.2216152605}
#: Seconds per unit of time.
TIME_UNITS: Mapping[str, float] = {"s": 1.0, "ms": 0.001, "min": 60.0}
#: Fewest samples a card may have (one stroke needs a shape, not two points).
MIN_SAMPLES = 16

_ALIASES = {
    "time": ("t", "time"),
    "index": ("index", "sample", "i", "n", "k"),
    "position": ("position", "pos", "x", "displacement", "u"),
    "load": ("load", "force", "f"),
}
_UNIT_TABLES = {"time": TIME_UNITS, "position": POSITION_UNITS, "load": LOAD_UNITS}
_DISPLAY = {"n": "N", "kn": "kN"}
_HEADER_RE = re.compile(r"^\s*([A-Za-z_]+)\s*(?:[\[(]\s*([A-Za-z]+)\s*[\])])?\s*$")


class CardError(NetlistError):
    """A file that is not a usable dynamometer card (names the file and the row)."""


@dataclass(frozen=True)
class Card:
    """One stroke of a dynamometer card, in SI units, closed over its period.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Time [s], from 0; ``t[-1] == period``.
    position : ndarray, shape (N + 1,)
        Polished-rod position [m]; ``position[-1] == position[0]``.
    load : ndarray, shape (N + 1,)
        Polished-rod load [N]; ``load[-1] == load[0]``.
    period : float
        Stroke period ``T`` [s].
    source : str
        The file the card was read from.
    position_unit, load_unit : str
        The units of the file (used again to report in them).
    closed_by_reader : bool
        True if the reader appended the closing sample.
    notes : tuple of str
        The file's other comment lines.

    Examples
    --------
    >>> text = "# units: position=in, load=lbf\\n# spm: 6\\nn,position,load\\n" + "".join(
    ...     f"{k},{50 - 50 * math.cos(2 * math.pi * k / 20):.6f},{9000 + k}\\n"
    ...     for k in range(20))
    >>> card = parse_card(text, source="demo.csv")
    >>> card.period, card.n_samples, card.closed_by_reader
    (10.0, 20, True)
    >>> round(card.stroke / 0.0254, 6)
    100.0
    """

    t: FloatArray
    position: FloatArray
    load: FloatArray
    period: float
    source: str = "<card>"
    position_unit: str = "m"
    load_unit: str = "N"
    closed_by_reader: bool = False
    notes: tuple[str, ...] = field(default=())

    @property
    def n_samples(self) -> int:
        """Number of distinct samples (the closing sample not counted)."""
        return int(self.t.size - 1)

    @property
    def spm(self) -> float:
        """Strokes per minute."""
        return 60.0 / self.period

    @property
    def stroke(self) -> float:
        """Position range [m]."""
        return float(np.ptp(self.position))

    @property
    def position_factor(self) -> float:
        """Metres per unit of the file's position."""
        return POSITION_UNITS[self.position_unit.lower()]

    @property
    def load_factor(self) -> float:
        """Newtons per unit of the file's load."""
        return LOAD_UNITS[self.load_unit.lower()]


def _unit(kind: str, unit: str, where: str, *, source: str, line: int | None,
          text: str | None = None) -> str:
    table = _UNIT_TABLES[kind]
    if unit.lower() not in table:
        raise CardError(f"unknown {kind} unit {unit!r} {where}", source=source, line=line,
                        text=text, expected="one of " + ", ".join(_DISPLAY.get(u, u)
                                                                  for u in table))
    return unit


def _fmt_number(value: float) -> str:
    return f"{value:.10g}"


def parse_card(
    text: str,
    *,
    source: str = "<card>",
    position_unit: str | None = None,
    load_unit: str | None = None,
    time_unit: str | None = None,
    spm: float | None = None,
) -> Card:
    """Parse the text of a card (see the module for the format).

    Parameters
    ----------
    text : str
        CSV text.
    source : str, keyword-only
        Name used in error messages.
    position_unit, load_unit, time_unit : str, optional, keyword-only
        Units when the file does not declare them; a file that declares a
        different unit is an error.  ``time_unit`` defaults to seconds.
    spm : float, optional, keyword-only
        Strokes per minute, when the file does not declare them.

    Raises
    ------
    CardError
        Naming the file and line: no header, unknown or missing columns,
        a row with the wrong number of fields, a value that is not a finite
        number, time not strictly increasing, too few samples, a position
        that does not move (no stroke) or a constant load, undeclared units.
    """
    declared: dict[str, tuple[str, int]] = {}
    declared_spm: tuple[float, int] | None = None
    notes: list[str] = []
    rows: list[tuple[int, str]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped.lstrip("#").strip()
            key, sep, value = body.partition(":")
            key = key.strip().lower()
            if sep and key == "units":
                for item in value.split(","):
                    name, eq, unit = item.partition("=")
                    name = name.strip().lower()
                    if not eq or name not in _UNIT_TABLES:
                        raise CardError(f"cannot read units item {item.strip()!r}",
                                        source=source, line=number, text=raw,
                                        expected="'# units: time=s, position=in, load=lbf'")
                    declared[name] = (_unit(name, unit.strip(), "in the header", source=source,
                                            line=number, text=raw), number)
            elif sep and key in ("spm", "strokes per minute"):
                try:
                    declared_spm = (float(value), number)
                except ValueError:
                    raise CardError(f"spm {value.strip()!r} is not a number", source=source,
                                    line=number, text=raw) from None
            elif body:
                notes.append(body)
            continue
        rows.append((number, raw))
    if not rows:
        raise CardError("no header and no data: not a card", source=source,
                        expected="a header such as 't,position,load' and one row per sample")
    header_line, header_text = rows[0]
    names = next(csv.reader(io.StringIO(header_text)))
    columns: dict[str, int] = {}
    for col, name in enumerate(names):
        match = _HEADER_RE.match(name)
        kind = None
        if match:
            word = match.group(1).lower()
            kind = next((k for k, words in _ALIASES.items() if word in words), None)
        if kind is None:
            try:
                float(name)
            except ValueError:
                pass
            else:
                raise CardError("the first row is numbers, not column names", source=source,
                                line=header_line, text=header_text,
                                expected="a header such as 't,position,load'")
            raise CardError(f"unknown column {name.strip()!r}", source=source,
                            line=header_line, text=header_text,
                            expected="columns time (t) or sample index, position, load")
        if kind in columns:
            raise CardError(f"two {kind} columns", source=source, line=header_line,
                            text=header_text)
        columns[kind] = col
        if match.group(2) and kind != "index":
            unit = _unit(kind, match.group(2), f"in column {name.strip()!r}", source=source,
                         line=header_line, text=header_text)
            if kind in declared and declared[kind][0].lower() != unit.lower():
                raise CardError(f"column {name.strip()!r} says {kind} is in {unit}, the header "
                                f"says {declared[kind][0]}", source=source, line=header_line,
                                text=header_text)
            declared[kind] = (unit, header_line)
    for need in ("position", "load"):
        if need not in columns:
            raise CardError(f"no {need} column", source=source, line=header_line,
                            text=header_text, expected="columns time (t) or sample index, "
                            "position, load")
    if "time" in columns and "index" in columns:
        raise CardError("both a time and a sample-index column; give one", source=source,
                        line=header_line, text=header_text)
    if "time" not in columns and "index" not in columns:
        raise CardError("no time column and no sample index", source=source, line=header_line,
                        text=header_text, expected="a column 't' [s], or 'index' with spm")

    units: dict[str, str] = {}
    for kind, option in (("position", position_unit), ("load", load_unit),
                         ("time", time_unit)):
        if option is not None:
            _unit(kind, option, "(option)", source=source, line=None)
        if kind in declared:
            unit, line = declared[kind]
            if option is not None and option.lower() != unit.lower():
                raise CardError(f"the file declares {kind} in {unit} but {option} was given",
                                source=source, line=line)
            units[kind] = unit
        elif option is not None:
            units[kind] = option
        elif kind == "time":
            units[kind] = "s"
        else:
            raise CardError(f"the {kind} unit is not declared", source=source,
                            line=header_line, text=header_text,
                            expected=f"'# units: position=in, load=lbf', a column name such as "
                            f"'{kind} [{'in' if kind == 'position' else 'lbf'}]', or an option")
    if declared_spm is not None:
        value, line = declared_spm
        if spm is not None and not math.isclose(spm, value, rel_tol=1e-12):
            raise CardError(f"the file declares spm {value:g} but {spm:g} was given",
                            source=source, line=line)
        spm = value
    if spm is not None and not (math.isfinite(spm) and spm > 0):
        raise CardError(f"spm must be a positive number, got {spm!r}", source=source,
                        line=declared_spm[1] if declared_spm else None)

    width = len(names)
    data = np.empty((len(rows) - 1, width))
    lines = np.empty(len(rows) - 1, dtype=int)
    for r, (number, raw) in enumerate(rows[1:]):
        fields = next(csv.reader(io.StringIO(raw)))
        if len(fields) != width:
            raise CardError(f"{len(fields)} fields, the header has {width}", source=source,
                            line=number, text=raw)
        for c, item in enumerate(fields):
            try:
                value = float(item)
            except ValueError:
                raise CardError(f"{names[c].strip()!r} value {item.strip()!r} is not a number",
                                source=source, line=number, text=raw) from None
            if not math.isfinite(value):
                raise CardError(f"{names[c].strip()!r} value {item.strip()!r} is not finite "
                                "(NaN or inf)", source=source, line=number, text=raw)
            data[r, c] = value
        lines[r] = number
    n = data.shape[0]
    if n < MIN_SAMPLES:
        raise CardError(f"{n} samples; a card needs at least {MIN_SAMPLES}", source=source,
                        line=int(lines[-1]) if n else header_line)

    def row_text(r: int) -> str:
        return rows[r + 1][1]

    pos_factor = POSITION_UNITS[units["position"].lower()]
    load_factor = LOAD_UNITS[units["load"].lower()]
    position = data[:, columns["position"]] * pos_factor
    load = data[:, columns["load"]] * load_factor
    closed = bool(position[-1] == position[0] and load[-1] == load[0])

    if "time" in columns:
        t = data[:, columns["time"]] * TIME_UNITS[units["time"].lower()]
        steps = np.diff(t)
        if np.any(steps <= 0):
            r = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise CardError(f"time {data[r, columns['time']]:g} does not increase (the row "
                            f"before has {data[r - 1, columns['time']]:g})", source=source,
                            line=int(lines[r]), text=row_text(r),
                            expected="strictly increasing time")
        t = t - t[0]
        span = float(t[-1])
        if spm is not None:
            period = 60.0 / spm
            if closed and not math.isclose(span, period, rel_tol=1e-6):
                closed = False
            if span > period * (1 + 1e-9):
                r = int(np.flatnonzero(t > period * (1 + 1e-9))[0])
                raise CardError(f"the card spans {span:.6g} s, longer than one stroke "
                                f"(60/spm = {period:.6g} s); this row is past the stroke",
                                source=source, line=int(lines[r]), text=row_text(r),
                                expected="one stroke")
        elif closed:
            period = span
        else:
            period = span + float(np.median(steps))
    else:
        if spm is None:
            raise CardError("a card with a sample index needs the strokes per minute",
                            source=source, line=header_line, text=header_text,
                            expected="'# spm: 6.4' or the spm option")
        index = data[:, columns["index"]]
        steps = np.diff(index)
        if np.any(steps <= 0):
            r = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise CardError(f"sample index {index[r]:g} does not increase", source=source,
                            line=int(lines[r]), text=row_text(r),
                            expected="strictly increasing sample index")
        period = 60.0 / spm
        intervals = (index[-1] - index[0]) if closed else (index[-1] - index[0] + 1)
        t = (index - index[0]) * period / intervals

    if np.ptp(position) <= 1e-9 * max(1.0, float(np.max(np.abs(position)))):
        raise CardError("the position does not move: no stroke", source=source,
                        line=int(lines[0]), text=row_text(0), expected="one pump stroke")
    if np.ptp(load) <= 1e-12 * max(1.0, float(np.max(np.abs(load)))):
        raise CardError("the load is constant: nothing drives the model", source=source,
                        line=int(lines[0]), text=row_text(0))
    closed_by_reader = not closed
    if closed_by_reader:
        t = np.append(t, period)
        position = np.append(position, position[0])
        load = np.append(load, load[0])
    else:
        t[-1] = period
        position[-1], load[-1] = position[0], load[0]
    return Card(t=t, position=position, load=load, period=float(period), source=source,
                position_unit=units["position"], load_unit=units["load"],
                closed_by_reader=closed_by_reader, notes=tuple(notes))


def read_card(
    path: str | Path,
    *,
    position_unit: str | None = None,
    load_unit: str | None = None,
    time_unit: str | None = None,
    spm: float | None = None,
) -> Card:
    """Read a card from a CSV file (see :func:`parse_card`)."""
    path = Path(path)
    from ve_circuits.safeio import read_input

    def refused(message: str, **where: str) -> CardError:
        return CardError(f"cannot read the card: {message}", **where)

    data = read_input(path, what="a dynamometer card (CSV)", error=refused)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise CardError(f"not UTF-8 text (byte {err.start}): not a CSV card",
                        source=str(path)) from None
    return parse_card(text, source=str(path), position_unit=position_unit,
                      load_unit=load_unit, time_unit=time_unit, spm=spm)


def write_card(
    path: str | Path,
    t: FloatArray,
    position: FloatArray,
    load: FloatArray,
    *,
    position_unit: str = "in",
    load_unit: str = "lbf",
    spm: float | None = None,
    notes: tuple[str, ...] = (),
) -> None:
    """Write one stroke (SI arrays, without the closing sample) as a card file.

    ``t`` [s], ``position`` [m] and ``load`` [N] are converted to the units
    given; ``notes`` become comment lines.
    """
    pf = POSITION_UNITS[position_unit.lower()]
    lf = LOAD_UNITS[load_unit.lower()]
    out = [f"# {note}" for note in notes]
    out.append(f"# units: time=s, position={position_unit}, load={load_unit}")
    if spm is not None:
        out.append(f"# spm: {spm:.10g}")
    out.append("t,position,load")
    for ti, xi, fi in zip(t, position, load, strict=True):
        out.append(f"{ti:.6f},{_fmt_number(xi / pf)},{_fmt_number(fi / lf)}")
    Path(path).write_text("\n".join(out) + "\n", encoding="utf-8")
